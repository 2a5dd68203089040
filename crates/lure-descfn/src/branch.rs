//! Describing-function limit cycles as the loop gain varies: branches, folds and onset.
//!
//! For the loop $K G$ with the element $f$, a predicted cycle solves
//! $$1 + K\\,N(A)\\,G(j\omega) = 0.$$
//!
//! | entry point | what it gives |
//! |---|---|
//! | [`gain_branches`] | [`GainBranches`]: the cycles ([`crate::predict()`] on $KG$) at every gain of a geometric grid $K_1\dots K_2$, the folds in $K$ located exactly, the critical gain |
//!
//! * **Cycles** at each gain: [`crate::predict_with`] on the plant $KG$ (every solution, Loeb's
//!   stability with the quasi-linear check of the other roots).
//! * **Folds**: along a branch, cycles are born or die in pairs where $dK/dA = 0$ (for a
//!   memoryless element at a fixed crossover $\omega_c$, $K(A) = -1/(N(A)G(j\omega_c))$ and the
//!   fold is an extremum of $N$; the relay with dead zone $\delta$ has $N_{\max} = 2M/(\pi\delta)$
//!   at $A = \delta\sqrt2$). Wherever the number of cycles changes between two grid gains, each
//!   cycle at the end with more cycles is continued towards the other end by
//!   [`lure_continuation`] (pseudo-arclength, Keller 1977) on
//!   $$F(\ln A, \ln\omega;\ \lambda = \ln K) = N(A)\\,G(j\omega) + e^{-\lambda} = 0 \in \mathbb C \cong \mathbb R^2$$
//!   with the exact Jacobian ($\partial_{\ln A} = A N'(A) G$, $\partial_{\ln\omega} = N\,\omega\,
//!   dG/d\omega$, $\partial_\lambda = -e^{-\lambda}$); a fold is a sign change of the tangent's
//!   $\lambda$-component, located by Brent on the arclength with every trial point corrected onto
//!   $F = 0$ (so $F = 0$ and $dK/ds = 0$ hold together to rounding). This works for complex $N$
//!   (memory), where $\omega$ moves along the branch. A count change not explained by a fold (a
//!   cycle leaving through the element's threshold or to $A \to \infty$) is left as such; a
//!   pair born and dying within one grid cell is not seen (refine the grid).
//! * **Critical gain**: $\inf\\{K > 0: KG \text{ meets } -1/N\\}$, the onset of the first cycle
//!   ([`crate::Prediction::critical_gain`] of the plant $G$), independent of the grid.

use crate::forced::{dn_da, grid, ForcedError};
use crate::n_of;
use crate::predict::{predict_with, PredictOptions};
use lure_continuation::{continue_curve, Direction, FnSystem, Options};
use lure_lti::Tf;
use lure_nonlinearities::Element;
use nalgebra::{DMatrix, DVector};

/// A predicted cycle at one gain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BranchCycle {
    /// Amplitude $A$ at the element's input.
    pub amplitude: f64,
    /// Frequency $\omega$, rad/s.
    pub frequency: f64,
    /// Loeb's verdict with the quasi-linear check ([`crate::LimitCycle::stable`]).
    pub stable: bool,
}

/// The cycles at one gain, ascending amplitude.
#[derive(Debug, Clone, PartialEq)]
pub struct GainPoint {
    /// $K$.
    pub gain: f64,
    /// The cycles of $1 + KN(A)G(j\omega) = 0$.
    pub cycles: Vec<BranchCycle>,
}

/// A fold in $K$: two cycles born or dying together ($dK/dA = 0$ along the branch).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainFold {
    /// $K$ at the fold.
    pub gain: f64,
    /// $A$ at the fold.
    pub amplitude: f64,
    /// $\omega$ at the fold.
    pub frequency: f64,
}

/// The describing-function branches over a range of gains.
#[derive(Debug, Clone, PartialEq)]
pub struct GainBranches {
    /// The cycles at every grid gain, ascending gain.
    pub df: Vec<GainPoint>,
    /// The folds located in $[K_1, K_2]$, ascending gain.
    pub folds: Vec<GainFold>,
    /// The onset gain $\inf\\{K > 0 : KG \text{ meets } -1/N\\}$ (`None`: no gain gives a cycle).
    pub critical_gain: Option<f64>,
    /// Remarks (folds that could not be located, warnings of the predictions).
    pub warnings: Vec<String>,
}

fn scaled(g: &Tf, k: f64) -> Result<Tf, ForcedError> {
    let t = Tf::from_polys(g.num().scale(k), g.den().clone()).map_err(crate::DfError::from)?;
    Ok(if g.delay() > 0.0 { t.with_delay(g.delay()).map_err(crate::DfError::from)? } else { t })
}

/// The cycles for every gain of the geometric grid of `n` gains from `k1` to `k2`, the folds
/// in $K$ and the critical gain (module documentation).
///
/// # Errors
/// [`ForcedError::InvalidInput`] naming `gain` ($0 < K_1 < K_2$, finite) or `points`
/// ($2 \le N \le 100\\,000$); failures of the predictions; a continuation error.
pub fn gain_branches(g: &Tf, e: &Element, k1: f64, k2: f64, n: usize) -> Result<GainBranches, ForcedError> {
    let ks = grid("gain", k1, k2, n)?;
    let opts = PredictOptions::default();
    let mut df = Vec::with_capacity(n);
    let mut warnings = Vec::new();
    for &k in &ks {
        let p = predict_with(&scaled(g, k)?, e, &opts)?;
        for w in p.warnings {
            if !warnings.contains(&w) {
                warnings.push(w);
            }
        }
        let cycles = p
            .limit_cycles
            .iter()
            .map(|c| BranchCycle { amplitude: c.amplitude, frequency: c.frequency, stable: c.stable })
            .collect();
        df.push(GainPoint { gain: k, cycles });
    }
    let critical_gain = predict_with(g, e, &opts)?.critical_gain;
    // Folds: continue from the cycles at the end of each cell with more cycles.
    let mut folds: Vec<GainFold> = Vec::new();
    let t = e.threshold();
    for i in 0..n - 1 {
        let (a, b) = (&df[i], &df[i + 1]);
        if a.cycles.len() == b.cycles.len() {
            continue;
        }
        let (from, to) = if a.cycles.len() > b.cycles.len() { (a, b) } else { (b, a) };
        for c in &from.cycles {
            let mut f = |u: &DVector<f64>, l: f64| {
                let v = n_of(e, u[0].exp()) * g.freq(u[1].exp()) + (-l).exp();
                DVector::from_vec(vec![v.re, v.im])
            };
            let mut jac = |u: &DVector<f64>, l: f64| {
                let (am, w) = (u[0].exp(), u[1].exp());
                let gw = g.freq(w);
                let da = am * dn_da(e, am) * gw;
                let dw = n_of(e, am) * w * g.freq_derivative(w);
                let dl = -(-l).exp();
                DMatrix::from_row_slice(2, 3, &[da.re, dw.re, dl, da.im, dw.im, 0.0])
            };
            let mut sys = FnSystem::new(2, &mut f).with_jacobian(&mut jac);
            let (lo, hi) = (a.gain.ln(), b.gain.ln());
            let amin = if t > 0.0 { (t * (1.0 + 1e-9)).ln() } else { c.amplitude.ln() - 60.0 };
            let copts = Options {
                lambda_range: (lo - 1e-12, hi + 1e-12),
                domain: Some(vec![(amin, c.amplitude.ln() + 60.0), (c.frequency.ln() - 30.0, c.frequency.ln() + 30.0)]),
                direction: if to.gain < from.gain { Direction::Decreasing } else { Direction::Increasing },
                initial_step: ((hi - lo) / 8.0).clamp(1e-6, 0.05),
                max_step: 0.2,
                max_steps: 400,
                ..Options::default()
            };
            let u0 = DVector::from_vec(vec![c.amplitude.ln(), c.frequency.ln()]);
            let br = match continue_curve(&mut sys, &u0, from.gain.ln(), &copts) {
                Ok(br) => br,
                Err(err) => {
                    warnings.push(format!(
                        "the branch through A = {}, K = {} could not be continued: {err}",
                        c.amplitude, from.gain
                    ));
                    continue;
                }
            };
            for fo in br.folds {
                if !fo.located {
                    warnings.push(format!("a fold near K = {} was detected but not located", fo.point.lambda.exp()));
                    continue;
                }
                let fold = GainFold {
                    gain: fo.point.lambda.exp(),
                    amplitude: fo.point.u[0].exp(),
                    frequency: fo.point.u[1].exp(),
                };
                let known = folds.iter().any(|x| {
                    (x.gain - fold.gain).abs() <= 1e-9 * fold.gain
                        && (x.amplitude - fold.amplitude).abs() <= 1e-6 * fold.amplitude
                        && (x.frequency - fold.frequency).abs() <= 1e-6 * fold.frequency
                });
                if !known && fold.gain >= k1 * (1.0 - 1e-12) && fold.gain <= k2 * (1.0 + 1e-12) {
                    folds.push(fold);
                }
            }
        }
    }
    folds.sort_by(|x, y| x.gain.total_cmp(&y.gain));
    for f in &folds {
        if !(f.gain.is_finite() && f.amplitude.is_finite() && f.frequency.is_finite()) {
            return Err(crate::DfError::NonFinite("a fold of the gain branches").into());
        }
    }
    Ok(GainBranches { df, folds, critical_gain, warnings })
}
