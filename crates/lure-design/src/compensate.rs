//! Describing-function compensation: the smallest change of the linear part that removes the
//! intersection of $C(j\omega)G(j\omega)$ with the critical locus $-1/N(A)$, with a margin.
//!
//! The margin is a gain factor $m \ge 1$: the compensated loop $CG$ must not meet the locus
//! even when multiplied by $m$, i.e. its critical gain $\kappa(CG)$ (from
//! [`lure_descfn::predict()`]) is at least $m$ (a margin of 2 is 6 dB). Three families are
//! searched, each from the prediction's hunting frequency $\omega_h$:
//!
//! * a gain $k = \kappa(G)/m$ (the smallest reduction that works);
//! * a lag $C = (1 + s/\omega_z)/(1 + s/\omega_p)$, $\omega_p = \beta\omega_z < \omega_z$,
//!   $\omega_z = \omega_h/10$: unit gain at low frequency (the steady-state accuracy is kept),
//!   the largest $\beta$ that achieves the margin (found by bisection);
//! * a lead $C = (1 + s/\omega_z)/(1 + s/\omega_p)$, $\omega_p = \alpha\omega_z$, centred at
//!   $\sqrt{\omega_z\omega_p} \in \\{\omega_h/2, \omega_h, 2\omega_h\\}$ with
//!   $\alpha \in \\{2, 4, 8, 16\\}$: the best of the grid, reported when it meets the margin.
//!
//! The describing function is an approximation, so each candidate is verified by an
//! event-exact simulation of the compensated loop started on the predicted cycle's amplitude:
//! the hunting must die out (dead time included; only backlash-type elements with dead time
//! cannot be simulated, and their candidates are reported unverified).

use crate::error::{positive, DesignError};
use lure_descfn::{predict, Prediction};
use lure_lti::Tf;
use lure_nonlinearities::Element;
use lure_sim::{simulate, SimOptions};

/// A compensator of the searched families.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Compensator {
    /// A pure gain $k$.
    Gain(f64),
    /// $(1 + s/\omega_z)/(1 + s/\omega_p)$ with $\omega_p < \omega_z$.
    Lag {
        /// Zero $\omega_z$.
        wz: f64,
        /// Pole $\omega_p$.
        wp: f64,
    },
    /// $(1 + s/\omega_z)/(1 + s/\omega_p)$ with $\omega_p > \omega_z$.
    Lead {
        /// Zero $\omega_z$.
        wz: f64,
        /// Pole $\omega_p$.
        wp: f64,
    },
}

impl Compensator {
    /// $C(s)$ as a transfer function.
    ///
    /// # Errors
    /// Non-finite parameters.
    pub fn tf(&self) -> Result<Tf, DesignError> {
        Ok(match *self {
            Compensator::Gain(k) => Tf::new(&[k], &[1.0])?,
            Compensator::Lag { wz, wp } | Compensator::Lead { wz, wp } => Tf::new(&[1.0 / wz, 1.0], &[1.0 / wp, 1.0])?,
        })
    }

    /// A readable form (six decimals, or six significant digits for numbers below $10^{-3}$
    /// or above $10^9$).
    pub fn describe(&self) -> String {
        let f =
            |x: f64| if x == 0.0 || (1e-3..1e9).contains(&x.abs()) { format!("{x:.6}") } else { format!("{x:.5e}") };
        match *self {
            Compensator::Gain(k) => format!("gain {} ({:.2} dB)", f(k), 20.0 * k.log10()),
            Compensator::Lag { wz, wp } => {
                format!("lag (1 + s/{})/(1 + s/{}), high-frequency gain {}", f(wz), f(wp), f(wp / wz))
            }
            Compensator::Lead { wz, wp } => {
                format!("lead (1 + s/{})/(1 + s/{}), ratio {:.3}", f(wz), f(wp), wp / wz)
            }
        }
    }
}

/// The simulation check of a candidate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verification {
    /// Half peak-to-peak of $e$ over the last quarter of the run (0 when it settles).
    pub final_amplitude: f64,
    /// Whether the hunting stopped (amplitude below 1 % of the starting one).
    pub hunting_stops: bool,
    /// Whether the oscillation is still shrinking at the end: its half peak-to-peak over the
    /// last quarter of the run is below 90 % of that over the third quarter.
    pub decaying: bool,
}

/// A compensator with what it achieves.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// The compensator.
    pub compensator: Compensator,
    /// $\kappa(CG)$ (`None`: $CG$ never meets the locus at any gain).
    pub critical_gain: Option<f64>,
    /// Whether $\kappa(CG) \ge m$.
    pub meets_margin: bool,
    /// Limit cycles still predicted for $CG$.
    pub remaining_cycles: usize,
    /// The simulation check (`None` when the loop cannot be simulated).
    pub verification: Option<Verification>,
}

/// The outcome of [`compensate`].
#[derive(Debug, Clone, PartialEq)]
pub struct Compensation {
    /// The uncompensated prediction.
    pub before: Prediction,
    /// The required margin $m$.
    pub margin: f64,
    /// The uncompensated loop simulated from the predicted amplitude (`None` when it cannot be
    /// simulated).
    pub before_verification: Option<Verification>,
    /// The gain reduction (`None` when no gain works: $\kappa(G) = 0$).
    pub gain: Option<Candidate>,
    /// The lag (`None` when none of the family meets the margin).
    pub lag: Option<Candidate>,
    /// The best lead of the grid (`None` when none meets the margin).
    pub lead: Option<Candidate>,
    /// Remarks for the report.
    pub notes: Vec<String>,
}

fn product(c: &Tf, g: &Tf) -> Result<Tf, DesignError> {
    let t = Tf::from_polys(c.num().mul(g.num()), c.den().mul(g.den()))?;
    Ok(if g.delay() > 0.0 { t.with_delay(g.delay())? } else { t })
}

fn critical(g: &Tf, e: &Element) -> Result<(Option<f64>, usize), DesignError> {
    let p = predict(g, e)?;
    Ok((p.critical_gain, p.limit_cycles.len()))
}

/// Simulates the loop from $y(0) = A_0$ over 80 periods of the predicted cycle and measures
/// the remaining oscillation (tolerances relative to the loop's scale, [`lure_sim::error_scale`],
/// so the verdict is the same at any amplitude).
fn verify(g: &Tf, e: &Element, a0: f64, w: f64) -> Result<Option<Verification>, DesignError> {
    let t_end = 80.0 * 2.0 * std::f64::consts::PI / w;
    let opts = SimOptions { t_end, y0: a0, dt: Some(t_end / 8000.0), ..Default::default() };
    let tr = match simulate(g, e, &opts) {
        Ok(tr) => tr,
        // Not simulable (an element with memory other than a two-level relay, with dead time).
        Err(lure_sim::SimError::Plant(_)) => return Ok(None),
        Err(err) => return Err(err.into()),
    };
    let half_range = |from: f64, to: f64| {
        let (lo, hi) =
            tr.t.iter()
                .zip(&tr.e)
                .filter(|(t, _)| **t >= from && **t <= to)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |a, (_, v)| (a.0.min(*v), a.1.max(*v)));
        if hi >= lo {
            0.5 * (hi - lo)
        } else {
            0.0
        }
    };
    let final_amplitude = half_range(0.75 * t_end, t_end);
    let before = half_range(0.5 * t_end, 0.75 * t_end);
    Ok(Some(Verification {
        final_amplitude,
        hunting_stops: final_amplitude < 0.01 * a0,
        decaying: final_amplitude < 0.9 * before,
    }))
}

fn candidate(g: &Tf, e: &Element, c: Compensator, margin: f64, a0: f64, w: f64) -> Result<Candidate, DesignError> {
    let cg = product(&c.tf()?, g)?;
    let (kappa, n) = critical(&cg, e)?;
    let meets = kappa.is_none_or(|k| k >= margin * (1.0 - 1e-9));
    let verification = if meets { verify(&cg, e, a0, w)? } else { None };
    Ok(Candidate { compensator: c, critical_gain: kappa, meets_margin: meets, remaining_cycles: n, verification })
}

/// Finds the compensators of the three families that stop the hunting of $G$ with $f$ with
/// gain margin `margin` against the locus.
///
/// # Errors
/// `margin` below 1 or non-finite; a loop with no predicted limit cycle (nothing to
/// compensate); failures of the prediction or the simulation.
pub fn compensate(g: &Tf, e: &Element, margin: f64) -> Result<Compensation, DesignError> {
    positive("margin", margin)?;
    if margin < 1.0 {
        return Err(DesignError::InvalidParameter { field: "margin", requirement: ">= 1", value: margin });
    }
    let before = predict(g, e)?;
    let Some(hunt) = before.limit_cycles.iter().filter(|c| c.stable).max_by(|a, b| a.amplitude.total_cmp(&b.amplitude))
    else {
        return Err(DesignError::NoOscillation(
            "no stable limit cycle is predicted: there is no hunting to remove".into(),
        ));
    };
    let (a0, wh) = (hunt.amplitude, hunt.frequency);
    let mut notes = Vec::new();
    let before_verification = verify(g, e, a0, wh)?;
    if before_verification.is_none() {
        notes.push(
            "this loop cannot be simulated (dead time with an element with memory): candidates are not verified".into(),
        );
    }
    let gain = match before.critical_gain {
        Some(k) if k > 0.0 => Some(candidate(g, e, Compensator::Gain(k / margin), margin, a0, wh)?),
        Some(_) => {
            notes.push(
                "the critical gain is 0 (the locus starts at the origin or G meets it at every gain): no gain reduction stops the hunting"
                    .into(),
            );
            None
        }
        None => None,
    };
    // Lag: the largest beta in (1e-4, 1) with kappa(CG) >= margin.
    let wz = wh / 10.0;
    let lag_of = |beta: f64| Compensator::Lag { wz, wp: beta * wz };
    let meets = |c: Compensator| -> Result<bool, DesignError> {
        let (k, _) = critical(&product(&c.tf()?, g)?, e)?;
        Ok(k.is_none_or(|k| k >= margin))
    };
    let lag = if meets(lag_of(1e-4))? {
        let (mut lo, mut hi) = (1e-4f64.ln(), 0.0f64);
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if meets(lag_of(mid.exp()))? {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Some(candidate(g, e, lag_of(lo.exp()), margin, a0, wh)?)
    } else {
        notes.push("no lag with high-frequency gain down to 1e-4 meets the margin".into());
        None
    };
    // Lead: the best of a small grid.
    let mut best: Option<(f64, Compensator)> = None;
    for centre in [0.5, 1.0, 2.0] {
        for alpha in [2.0f64, 4.0, 8.0, 16.0] {
            let wm = centre * wh;
            let c = Compensator::Lead { wz: wm / alpha.sqrt(), wp: wm * alpha.sqrt() };
            let (k, _) = critical(&product(&c.tf()?, g)?, e)?;
            let score = k.unwrap_or(f64::INFINITY);
            if best.is_none_or(|(s, _)| score > s) {
                best = Some((score, c));
            }
        }
    }
    let lead = match best {
        Some((score, c)) if score >= margin => Some(candidate(g, e, c, margin, a0, wh)?),
        Some((score, _)) => {
            notes.push(format!(
                "the best lead of the grid reaches a critical gain of {score:.4}, short of the margin {margin}"
            ));
            None
        }
        None => None,
    };
    Ok(Compensation { before, margin, before_verification, gain, lag, lead, notes })
}

/// $C(s)G(s)$ for a compensator (convenience for reports and plots).
///
/// # Errors
/// As [`Compensator::tf`].
pub fn compensated(g: &Tf, c: &Compensator) -> Result<Tf, DesignError> {
    product(&c.tf()?, g)
}
