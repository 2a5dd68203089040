//! Slow frequency sweeps (`lure forced --sweep`) of the loop itself, simulated, beside the
//! describing-function and exact branches — what a test rig sweeping the forcing frequency
//! would record, jumps included.
//!
//! The forcing is $r = R\sin\varphi(t)$ with $\dot\varphi = \omega(t)$ and the frequency changing
//! by the same factor $e^{\pm\varepsilon}$ over every forcing cycle,
//! $\omega = \omega_0 e^{\pm\varepsilon\varphi/2\pi}$: $\varepsilon$ is the relative change of
//! $\omega$ per period. The sweep follows a stable branch when the loop's transients die out
//! within a few cycles compared with the $1/\varepsilon$ cycles over which $\omega$ changes
//! appreciably, i.e. $\varepsilon \ll -\ln\rho$ with $\rho$ the largest Floquet multiplier
//! modulus of the orbit tracked (checked against the exact orbits, a warning when it fails).
//! Near a fold $\rho \to 1$ and the sweep lags: the passage through a saddle-node at a slowly
//! varying parameter leaves the vanished branch late by $\Delta\omega/\omega = O(\varepsilon^{2/3})$
//! (Haberman, SIAM J. Appl. Math. 37 (1979) 69–106), and the largest envelope change comes a few
//! relaxation cycles after that, $O(\varepsilon)$ more. A finite sweep therefore jumps just past
//! the exact fold, on the side away from the branch it was on.

use super::{ExactForced, ForcedLoop};
use lure_descfn::{ForcedResponse, Sweep};
use lure_lti::Tf;
use lure_nonlinearities::Element;

/// The default relative frequency change per forcing cycle $\varepsilon$.
pub const DEFAULT_SWEEP_RATE: f64 = 1e-3;

/// Largest number of simulated cycles of one sweep ($\ln(\omega_2/\omega_1)/\varepsilon$).
pub const MAX_SWEEP_CYCLES: usize = 200_000;

/// Cycles at the start frequency before a sweep that starts from rest.
const SETTLE_FROM_REST: usize = 1000;

/// The envelope slope $|d\ln a/d\ln\omega|$ above which a cycle belongs to a jump: a cycle
/// changing the envelope by more than this times $\varepsilon$ (a resonance of damping ratio
/// $\zeta$ has slopes up to about $1/(2\zeta)$, 5 at $\zeta = 0.1$).
const JUMP_SLOPE: f64 = 10.0;

/// Runs of fast-changing cycles closer than this are one jump (the ringing after it).
const JUMP_MERGE_CYCLES: usize = 10;

/// Relative span of the envelope over a run of such cycles for the run to count as a jump.
const JUMP_TOTAL_CHANGE: f64 = 0.1;

/// One cycle of a simulated sweep.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepPoint {
    /// $\omega$ at the middle of the cycle.
    pub frequency: f64,
    /// Half the peak-to-peak of $y$ over the cycle.
    pub amplitude: f64,
}

/// A jump of a simulated sweep: a run of cycles whose envelope changes by more than
/// $10\varepsilon$ (relative) per cycle and spans more than 10 % of its largest value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepJump {
    /// $\omega$ at the first cycle of the run whose envelope is halfway from the run's first
    /// value to its last.
    pub frequency: f64,
    /// The sweep's direction.
    pub sweep: Sweep,
    /// The envelope at the start of the run.
    pub from_amplitude: f64,
    /// The mean envelope over the 20 cycles after the run's end (the ringing after the jump
    /// averaged out).
    pub to_amplitude: f64,
}

/// Both simulated sweeps over the grid's frequency range.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SimulatedSweep {
    /// $\varepsilon$, the relative change of $\omega$ per forcing cycle.
    pub rate: f64,
    /// The sweep from the lowest to the highest grid frequency, one point per cycle.
    pub increasing: Vec<SweepPoint>,
    /// The sweep from the highest to the lowest, one point per cycle.
    pub decreasing: Vec<SweepPoint>,
    /// The jumps of both sweeps, ascending frequency.
    pub jumps: Vec<SweepJump>,
    /// Why the sweep was not simulated (`None` when it was).
    pub missing_reason: Option<String>,
    /// Remarks (the rate criterion failing, a start from rest).
    pub warnings: Vec<String>,
}

impl SimulatedSweep {
    fn missing(why: impl Into<String>, rate: f64) -> Self {
        SimulatedSweep { rate, missing_reason: Some(why.into()), ..Default::default() }
    }
}

/// The jumps of one sweep's envelope (see [`SweepJump`]): runs of cycles changing by more
/// than 1 % each (runs less than [`JUMP_MERGE_CYCLES`] apart merged, the ringing after a jump
/// belonging to it) whose envelope spans more than 10 % of its largest value.
fn jumps_of(points: &[SweepPoint], sweep: Sweep, eps: f64) -> Vec<SweepJump> {
    let threshold = JUMP_SLOPE * eps;
    let rel = |k: usize| {
        let (a, b) = (points[k].amplitude, points[k + 1].amplitude);
        (b - a).abs() / a.max(b).max(f64::MIN_POSITIVE)
    };
    // Runs [start, end] of changes k (between cycles k and k + 1) above the threshold.
    let mut runs: Vec<(usize, usize)> = Vec::new();
    for k in 0..points.len().saturating_sub(1) {
        if rel(k) <= threshold {
            continue;
        }
        match runs.last_mut() {
            Some(r) if k <= r.1 + JUMP_MERGE_CYCLES => r.1 = k,
            _ => runs.push((k, k)),
        }
    }
    let mut out = Vec::new();
    for (start, end) in runs {
        let span = &points[start..=end + 1];
        let hi = span.iter().map(|p| p.amplitude).fold(f64::NEG_INFINITY, f64::max);
        let lo = span.iter().map(|p| p.amplitude).fold(f64::INFINITY, f64::min);
        if hi - lo <= JUMP_TOTAL_CHANGE * hi {
            continue;
        }
        // After the run: the mean envelope over the next 2 x JUMP_MERGE_CYCLES cycles (the
        // ringing averaged out).
        let settled = (end + 1 + 2 * JUMP_MERGE_CYCLES).min(points.len() - 1);
        let after = &points[end + 1..=settled];
        let a = points[start].amplitude;
        let b = after.iter().map(|p| p.amplitude).sum::<f64>() / after.len() as f64;
        // The first cycle halfway from the run's start to its end (the ringing after the
        // jump may change the envelope faster than the jump itself).
        let mid = 0.5 * (a + b);
        let k = (start..=settled).find(|&k| (points[k].amplitude - a).abs() >= (mid - a).abs()).unwrap_or(settled);
        out.push(SweepJump { frequency: points[k].frequency, sweep, from_amplitude: a, to_amplitude: b });
    }
    out
}

/// Simulates an increasing and a decreasing sweep over the range of `df`'s grid at the
/// relative rate `rate` per cycle, each starting on the stable exact orbit of smallest
/// amplitude at its end of the grid (from rest, after 1000 cycles at the start frequency, when
/// there is none).
pub fn simulate_sweep(g: &Tf, e: &Element, df: &ForcedResponse, exact: &ExactForced, rate: f64) -> SimulatedSweep {
    if !(rate.is_finite() && rate > 0.0 && rate <= 0.1) {
        return SimulatedSweep::missing(format!("the sweep rate {rate} must be in (0, 0.1]"), rate);
    }
    let lp = match ForcedLoop::new(g, e, df.input_amplitude) {
        Ok(lp) => lp,
        Err(why) => return SimulatedSweep::missing(why.replace("exact forced orbits", "sweep"), rate),
    };
    let (Some(first), Some(last)) = (df.response.first(), df.response.last()) else {
        return SimulatedSweep::missing("empty frequency grid", rate);
    };
    let (w1, w2) = (first.frequency, last.frequency);
    let cycles_f = (w2 / w1).ln() / rate;
    if !(cycles_f.is_finite() && cycles_f <= MAX_SWEEP_CYCLES as f64) {
        return SimulatedSweep::missing(
            format!("ln(W2/W1)/rate = {cycles_f:.0} cycles exceeds the budget of {MAX_SWEEP_CYCLES}"),
            rate,
        );
    }
    let cycles = (cycles_f.ceil() as usize).max(1);
    let eps = (w2 / w1).ln() / cycles as f64;
    let mut out = SimulatedSweep { rate: eps, ..Default::default() };
    for (w0, increasing) in [(w1, true), (w2, false)] {
        let start = exact
            .orbits
            .iter()
            .filter(|o| o.frequency == w0 && o.stable)
            .min_by(|a, b| a.amplitude.total_cmp(&b.amplitude));
        let (x0, settle) = match start {
            Some(o) => (o.initial_state.clone(), 0),
            None => {
                out.warnings.push(format!(
                    "no stable exact orbit at w = {w0}: the {} sweep starts from rest after {SETTLE_FROM_REST} cycles at that frequency",
                    if increasing { "increasing" } else { "decreasing" }
                ));
                (vec![0.0; lp.n()], SETTLE_FROM_REST)
            }
        };
        let run = match lp.sweep_run(&x0, w0, eps, increasing, (settle, cycles)) {
            Ok(r) => r,
            Err(why) => return SimulatedSweep::missing(format!("the sweep could not be simulated: {why}"), eps),
        };
        let pts: Vec<SweepPoint> =
            run.cycles.iter().map(|&(frequency, amplitude)| SweepPoint { frequency, amplitude }).collect();
        let sweep = if increasing { Sweep::Increasing } else { Sweep::Decreasing };
        out.jumps.extend(jumps_of(&pts, sweep, eps));
        if increasing {
            out.increasing = pts;
        } else {
            out.decreasing = pts;
        }
    }
    out.jumps.sort_by(|a, b| a.frequency.total_cmp(&b.frequency));
    // The rate criterion: eps small against the relaxation per cycle of the stable orbits
    // (their median, the folds' neighbourhoods aside).
    let mut relax: Vec<f64> = exact
        .orbits
        .iter()
        .filter(|o| o.stable)
        .filter_map(|o| o.floquet.iter().map(|m| m.norm()).reduce(f64::max))
        .map(|r| -r.ln())
        .filter(|v| v.is_finite())
        .collect();
    relax.sort_by(f64::total_cmp);
    if let Some(&med) = relax.get(relax.len() / 2) {
        if eps > 0.05 * med {
            out.warnings.push(format!(
                "the sweep rate {eps:.3e} per cycle is not small against the stable orbits' relaxation per cycle (median -ln|mu| = {med:.3e}): the envelope lags the branches"
            ));
        }
    }
    out
}
