//! The dual-input describing function of a memoryless element: bias plus sinusoid.
//!
//! For the input $x = B + A\sin\theta$ the output $f(B + A\sin\theta)$ has the mean
//! $$F_0(A, B) = \frac{1}{2\pi}\int_0^{2\pi} f(B + A\sin\theta)\\,d\theta$$
//! and the fundamental $N_1(A, B)\\,A\sin\theta$ with
//! $$N_1(A, B) = \frac{1}{\pi A}\int_0^{2\pi} f(B + A\sin\theta)\sin\theta\\,d\theta$$
//! (Gelb & Vander Velde, *Multiple-Input Describing Functions and Nonlinear System Design*,
//! 1968, ch. 6). For a static characteristic the quadrature component
//! $\frac{1}{\pi A}\int f\cos\theta\\,d\theta$ vanishes identically (the integrand is the
//! derivative of $F(B + A\sin\theta)/A$ with $F' = f$), so $N_1$ is real. For an odd element
//! $F_0(A, 0) = 0$ and $N_1(A, 0) = N(A)$, the single-input describing function.
//!
//! The integrals are computed on the pieces of $[-\pi/2, 3\pi/2]$ between the angles where
//! the input meets a breakpoint of the characteristic ($\theta = \sin^{-1}((p - B)/A)$ on the
//! rising half, $\pi$ minus that on the falling half), where the integrand is smooth, by
//! adaptive Gauss–Kronrod (7–15 points; Piessens et al., *QUADPACK*, 1983) to a relative
//! accuracy of $10^{-13}$ of $\int|f|$.

use crate::error::DfError;
use lure_nonlinearities::Element;
// The 15-point Kronrod nodes and weights and the embedded 7-point Gauss weights.
use lure_numerics::quadrature::{GK15_GAUSS_WEIGHTS as WG, GK15_NODES as XGK, GK15_WEIGHTS as WGK};
use std::f64::consts::{FRAC_PI_2, PI};

/// Mean and fundamental of the output for a biased sinusoidal input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DualInput {
    /// $F_0(A, B)$, the mean output.
    pub mean: f64,
    /// $N_1(A, B)$, the fundamental gain (real for a static element).
    pub n1: f64,
}

/// Panels the adaptive quadrature may use for one evaluation.
const BUDGET: usize = 4000;

/// One Gauss–Kronrod panel: the Kronrod sums of $f$, $f\sin\theta$ and $|f|$ over $[a, b]$
/// and the larger of the two Kronrod–Gauss differences.
fn panel(f: &mut dyn FnMut(f64) -> f64, a: f64, b: f64) -> ([f64; 3], f64) {
    let h = 0.5 * (b - a);
    let m = 0.5 * (a + b);
    let mut k = [0.0; 3];
    let mut g = [0.0; 2];
    for i in 0..8 {
        let pts: &[f64] = if i == 7 { &[0.0] } else { &[-1.0, 1.0] };
        for &sgn in pts {
            let t = m + sgn * h * XGK[i];
            let y = f(t);
            let ys = y * t.sin();
            k[0] += WGK[i] * y;
            k[1] += WGK[i] * ys;
            k[2] += WGK[i] * y.abs();
            if i % 2 == 1 {
                let w = WG[i / 2];
                g[0] += w * y;
                g[1] += w * ys;
            }
        }
    }
    let err = ((k[0] - g[0]) * h).abs().max(((k[1] - g[1]) * h).abs());
    (k.map(|v| v * h), err)
}

/// Adaptive bisection of the panel $[a, b]$ (its Kronrod sums `k`, error estimate `err`) to
/// `tol` (absolute), adding into `acc`. A bisection that does not shrink the error estimate
/// (the two halves' estimates add up to more than 0.8 of the whole's) meets the rounding noise
/// of the characteristic itself — a custom expression such as `0.75*sat((x-0.25)/0.75)+0.25`
/// evaluates $x \approx 10^{-6}$ with an absolute error of $10^{-17}$, a relative one of
/// $10^{-11}$ — and is accepted: halving a panel divides the estimate by about $2^{15}$ where
/// the integrand is smooth, by 4 at an unlocated kink and by 2 at an unlocated jump.
#[allow(clippy::too_many_arguments)]
fn refine(
    f: &mut dyn FnMut(f64) -> f64,
    (a, b): (f64, f64),
    (k, err): ([f64; 3], f64),
    tol: f64,
    depth: usize,
    budget: &mut usize,
    acc: &mut [f64; 3],
) -> Result<(), DfError> {
    // Rounding floor: the sums cannot be more accurate than a few ulps of their magnitude.
    let floor = 64.0 * f64::EPSILON * k[2];
    if err <= tol.max(floor) || depth == 0 || b - a <= 4.0 * f64::EPSILON * a.abs().max(b.abs()) {
        for i in 0..3 {
            acc[i] += k[i];
        }
        return Ok(());
    }
    if *budget < 2 {
        return Err(DfError::NotConverged {
            what: "the adaptive quadrature of the dual-input describing function (is the characteristic unbounded?)",
            iterations: BUDGET,
        });
    }
    *budget -= 2;
    let m = 0.5 * (a + b);
    let left = panel(f, a, m);
    let right = panel(f, m, b);
    if left.1 + right.1 > 0.8 * err {
        // Noise, not truncation: the halves are as good as it gets.
        for (kk, _) in [left, right] {
            for i in 0..3 {
                acc[i] += kk[i];
            }
        }
        return Ok(());
    }
    refine(f, (a, m), left, 0.5 * tol, depth - 1, budget, acc)?;
    refine(f, (m, b), right, 0.5 * tol, depth - 1, budget, acc)
}

/// The angles in $[-\pi/2, 3\pi/2]$ where $B + A\sin\theta$ meets a breakpoint strictly inside
/// $(B - A, B + A)$, with the ends, sorted.
fn cuts(e: &Element, a: f64, b: f64) -> Vec<f64> {
    let mut v = vec![-FRAC_PI_2, 1.5 * PI];
    for p in e.breakpoints(b.abs() + a) {
        let s = (p - b) / a;
        if s > -1.0 && s < 1.0 {
            let th = s.atan2(((1.0 - s) * (1.0 + s)).sqrt());
            v.push(th);
            v.push(PI - th);
        }
    }
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// $F_0(A, B)$ and $N_1(A, B)$ of a memoryless element.
///
/// # Errors
/// [`DfError::InvalidAmplitude`] for $A \le 0$ or non-finite $A$ or $B$;
/// [`DfError::NotMemoryless`] for an element with memory; [`DfError::NotConverged`] when the
/// quadrature exhausts its budget (an unbounded characteristic); [`DfError::NonFinite`] when the
/// characteristic returns a non-finite value on the way; [`DfError::TooManyPieces`] for a
/// quantiser whose input crosses more than [`crate::numeric::MAX_PIECES`] levels.
pub fn dual_input(e: &Element, a: f64, b: f64) -> Result<DualInput, DfError> {
    if !(a.is_finite() && a > 0.0) {
        return Err(DfError::InvalidAmplitude(a));
    }
    if !b.is_finite() {
        return Err(DfError::InvalidAmplitude(b));
    }
    if e.has_memory() {
        return Err(DfError::NotMemoryless(e.kind().name()));
    }
    // The quadrature runs piece by piece between the breakpoints the input crosses.
    if let Element::Quantizer { step } = e {
        let pieces = ((b.abs() + a) / step + 0.5).floor();
        if pieces > crate::numeric::MAX_PIECES as f64 {
            return Err(DfError::TooManyPieces { pieces, limit: crate::numeric::MAX_PIECES });
        }
    }
    let mut f = |t: f64| e.characteristic(b + a * t.sin());
    let cut = cuts(e, a, b);
    // First pass: the magnitude of the integrals, for the relative tolerance.
    let mut scale = 0.0;
    let mut first = Vec::with_capacity(cut.len());
    for w in cut.windows(2) {
        let (k, err) = panel(&mut f, w[0], w[1]);
        scale += k[2];
        first.push((k, err));
    }
    let tol = 1e-13 * scale;
    let mut acc = [0.0; 3];
    let mut budget = BUDGET;
    for (w, first) in cut.windows(2).zip(first) {
        let share = tol * (w[1] - w[0]) / (2.0 * PI);
        refine(&mut f, (w[0], w[1]), first, share, 40, &mut budget, &mut acc)?;
    }
    let out = DualInput { mean: acc[0] / (2.0 * PI), n1: acc[1] / (PI * a) };
    if !(out.mean.is_finite() && out.n1.is_finite()) {
        return Err(DfError::NonFinite("the dual-input describing function"));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use approx::abs_diff_eq;

    /// At zero bias an odd element's dual-input gain is its describing function and its mean
    /// vanishes; a biased linear element passes the bias and the amplitude through.
    #[test]
    fn reduces_to_the_single_input_describing_function() {
        for e in [
            Element::saturation(1.5, 0.7).unwrap(),
            Element::deadzone(2.0, 0.3).unwrap(),
            Element::relay(1.0, 0.4, 0.0).unwrap(),
            Element::quantizer(0.5).unwrap(),
        ] {
            for a in [0.2, 0.9, 3.0, 40.0] {
                let d = dual_input(&e, a, 0.0).unwrap();
                let n = crate::analytic::eval(&e, a).unwrap().re;
                assert!(abs_diff_eq!(d.n1, n, epsilon = 1e-13 * (1.0 + n.abs())), "{e:?} at {a}: {} vs {n}", d.n1);
                assert!(d.mean.abs() <= 1e-14, "{e:?} at {a}: mean {}", d.mean);
            }
        }
        let lin = Element::custom("2*x + 1").unwrap();
        let d = dual_input(&lin, 0.7, 0.3).unwrap();
        assert!(abs_diff_eq!(d.mean, 1.6, epsilon = 1e-14), "{d:?}");
        assert!(abs_diff_eq!(d.n1, 2.0, epsilon = 1e-14), "{d:?}");
    }
}
