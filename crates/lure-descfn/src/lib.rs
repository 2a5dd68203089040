//! Describing functions and limit-cycle prediction for lure.
//!
//! | item | defining relation |
//! |---|---|
//! | [`describing_function`] | $N(A) = \dfrac{b_1 + j a_1}{A}$, the fundamental of $f(A\sin\theta)$ over $A$ |
//! | [`analytic`] | closed forms for every catalogue element |
//! | [`numeric`] | Gauss–Legendre on pieces split at breakpoints / switching angles |
//! | [`locus`] | the critical locus $-1/N(A)$ |
//! | [`dual_input`] | $F_0(A, B)$ and $N_1(A, B)$, mean and fundamental for the input $B + A\sin\theta$ |
//! | [`forced_response`] | the forced response to $R\sin\omega t$: every solution of $E\\,\lvert 1 + N(E)G(j\omega)\rvert = R$, stability, jumps (folds located exactly), bands of three solutions |
//! | [`gain_branches`] | the cycles of $1 + KN(A)G(j\omega) = 0$ over a grid of gains $K$, the folds in $K$ (by [`lure_continuation`]), the onset gain |
//! | [`predict()`] | all solutions of $1 + N(A)\\,G(j\omega) = 0$ (with a bias for an element that is not odd), Loeb stability, harmonic check, critical gain, hunting range |
//!
//! ```
//! use lure_descfn::predict;
//! use lure_lti::Tf;
//! use lure_nonlinearities::Element;
//! // The chapter's Example 3: unit saturation before 12 / (s (s+1) (s+2)).
//! let g = Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0])?;
//! let f = Element::saturation(1.0, 1.0)?;
//! let p = predict(&g, &f)?;
//! assert_eq!(p.limit_cycles.len(), 1);
//! let lc = &p.limit_cycles[0];
//! assert!((lc.amplitude - 2.475_414_472_5).abs() < 1e-9);
//! assert!((lc.frequency - 2f64.sqrt()).abs() < 1e-12);
//! assert!(lc.stable);
//! assert!((p.critical_gain.unwrap() - 0.5).abs() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod analytic;
pub mod branch;
pub mod dual;
pub mod error;
pub mod forced;
pub mod numeric;
pub mod predict;
mod scale;
pub mod solve;

pub use branch::{gain_branches, BranchCycle, GainBranches, GainFold, GainPoint};
/// Gauss–Legendre quadrature, from lure-numerics (the rules behind [`numeric`]).
pub use lure_numerics::quadrature;

pub use dual::{dual_input, DualInput};
pub use error::DfError;
pub use forced::{
    forced_response, forced_response_with, frequency_grid, solutions_at, ForcedError, ForcedOptions, ForcedResponse,
    ForcedSolution, FrequencyPoint, Jump, SolutionBand, StabilityBasis, Sweep,
};
pub use predict::{
    predict, predict_with, AmplitudeSearch, GainInterval, Harmonics, LimitCycle, PredictOptions, Prediction,
};

use lure_nonlinearities::Element;
use num_complex::Complex64;
use rayon::prelude::*;

/// How $N(A)$ is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// The closed form ([`analytic`]).
    Analytic,
    /// Quadrature ([`numeric`]).
    Numeric,
}

impl Method {
    /// `"analytic"` or `"numeric"`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Analytic => "analytic",
            Method::Numeric => "numeric",
        }
    }
}

/// The default method for an element: analytic where a closed form exists.
pub fn default_method(e: &Element) -> Method {
    if matches!(e, Element::Custom(_)) {
        Method::Numeric
    } else {
        Method::Analytic
    }
}

/// $N(A)$ by the default method, without validating `a` (internal fast path); NaN when the
/// numeric quadrature does not converge (the callers treat non-finite values as no solution).
#[inline]
pub(crate) fn n_of(e: &Element, a: f64) -> Complex64 {
    analytic::eval(e, a).unwrap_or_else(|| numeric::eval(e, a).unwrap_or_else(|_| Complex64::new(f64::NAN, f64::NAN)))
}

/// The describing function of `e` at amplitude `a` by `method`.
///
/// Below the element's threshold ([`Element::threshold`]) $N = 0$; at the threshold, its limit
/// from above.
///
/// # Errors
/// [`DfError::InvalidAmplitude`] for $A \le 0$ or a non-finite $A$;
/// [`DfError::NoClosedForm`] for `Method::Analytic` on a custom element.
pub fn describing_function(e: &Element, a: f64, method: Method) -> Result<Complex64, DfError> {
    if !(a.is_finite() && a > 0.0) {
        return Err(DfError::InvalidAmplitude(a));
    }
    let n = match method {
        Method::Analytic => analytic::eval(e, a).ok_or(DfError::NoClosedForm(e.kind().name()))?,
        Method::Numeric => numeric::eval(e, a)?,
    };
    if !(n.re.is_finite() && n.im.is_finite()) {
        return Err(DfError::NonFinite("the describing function"));
    }
    Ok(n)
}

/// $N(A)$ at many amplitudes, in parallel for large sweeps (the result does not depend on the
/// thread count). Below 50 000 amplitudes of a memoryless element the serial loop is faster on
/// small machines (measured: 2.6 ms serial against 3–4 ms on 2 threads for 10 000), so it is
/// used there.
///
/// # Errors
/// As [`describing_function`], for the first failing amplitude.
pub fn sweep(e: &Element, amplitudes: &[f64], method: Method) -> Result<Vec<Complex64>, DfError> {
    if amplitudes.len() < 50_000 && !e.has_memory() {
        return amplitudes.iter().map(|&a| describing_function(e, a, method)).collect();
    }
    amplitudes.par_iter().with_min_len(4096).map(|&a| describing_function(e, a, method)).collect()
}

/// A point of the critical locus.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocusPoint {
    /// Amplitude $A$.
    pub amplitude: f64,
    /// $N(A)$.
    pub n: Complex64,
    /// $-1/N(A)$, or `None` where $N(A) = 0$ (below the threshold; the locus is at infinity).
    pub point: Option<Complex64>,
}

/// The critical locus $-1/N(A)$ at the given amplitudes.
///
/// # Errors
/// As [`describing_function`].
pub fn locus(e: &Element, amplitudes: &[f64]) -> Result<Vec<LocusPoint>, DfError> {
    let method = default_method(e);
    amplitudes
        .iter()
        .map(|&a| {
            let n = describing_function(e, a, method)?;
            let point = if n.norm() > 0.0 { Some(-1.0 / n) } else { None };
            Ok(LocusPoint { amplitude: a, n, point })
        })
        .collect()
}
