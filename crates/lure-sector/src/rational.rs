//! The exact infimum of a rational function of $\omega$ on $(0, \infty)$.

use lure_lti::{LtiError, Poly};

/// The infimum of $r(\omega) = a(\omega)/b(\omega)$ over $\omega \in (0, \infty)$ where $b > 0$.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Infimum {
    /// The infimum ($\pm\infty$ possible).
    pub value: f64,
    /// Where it is attained (`None` when it is a limit at $0^+$ or $\infty$).
    pub at: Option<f64>,
    /// Whether the infimum is (only) the limit as $\omega \to \infty$.
    pub at_infinity: bool,
}

fn lowest(p: &Poly) -> Option<(usize, f64)> {
    p.coeffs().iter().enumerate().find(|(_, c)| **c != 0.0).map(|(k, c)| (k, *c))
}

/// $\lim_{\omega\to0^+} a/b$ and $\lim_{\omega\to\infty} a/b$.
pub(crate) fn limits(a: &Poly, b: &Poly) -> (f64, f64) {
    let at0 = match (lowest(a), lowest(b)) {
        (None, _) => 0.0,
        (Some(_), None) => f64::NAN,
        (Some((ka, ca)), Some((kb, cb))) => {
            if ka > kb {
                0.0
            } else if ka == kb {
                ca / cb
            } else {
                f64::INFINITY * (ca / cb).signum()
            }
        }
    };
    let at_inf = match (a.degree(), b.degree()) {
        (None, _) => 0.0,
        (Some(_), None) => f64::NAN,
        (Some(da), Some(db)) => {
            if da < db {
                0.0
            } else if da == db {
                a.leading() / b.leading()
            } else {
                f64::INFINITY * (a.leading() / b.leading()).signum()
            }
        }
    };
    (at0, at_inf)
}

/// The exact infimum of $a/b$ over $(0, \infty)$ (points where $b = 0$ are skipped: there the
/// plant has a pole on the imaginary axis).
///
/// # Errors
/// Root-finding failure.
pub fn inf_on_half_line(a: &Poly, b: &Poly) -> Result<Infimum, LtiError> {
    // Even functions of w (every test of the sector criteria is one) are functions of x = w^2:
    // half the degree, and no spurious symmetric structure for the eigenvalue iteration.
    let even = |p: &Poly| p.coeffs().iter().skip(1).step_by(2).all(|c| *c == 0.0);
    if even(a) && even(b) && (a.degree().unwrap_or(0) > 0 || b.degree().unwrap_or(0) > 0) {
        let squash = |p: &Poly| Poly::from_ascending(p.coeffs().iter().step_by(2).copied().collect());
        let r = inf_general(&squash(a), &squash(b))?;
        return Ok(Infimum { at: r.at.map(f64::sqrt), ..r });
    }
    inf_general(a, b)
}

fn inf_general(a: &Poly, b: &Poly) -> Result<Infimum, LtiError> {
    let (l0, linf) = limits(a, b);
    let mut best = Infimum { value: l0, at: None, at_infinity: false };
    if linf < best.value || best.value.is_nan() {
        best = Infimum { value: linf, at: None, at_infinity: true };
    }
    // Critical points: a' b - a b' = 0.
    let crit = a.derivative().mul(b).sub(&a.mul(&b.derivative()));
    if !crit.is_zero() {
        for z in crit.roots()? {
            if z.im.abs() > 1e-8 * z.norm().max(1e-300) || z.re <= 0.0 {
                continue;
            }
            let w = z.re;
            let bw = b.eval(w);
            if bw.abs() <= 1e-12 * b.abs_scale(w) {
                continue;
            }
            let v = a.eval(w) / bw;
            if v < best.value {
                best = Infimum { value: v, at: Some(w), at_infinity: false };
            }
        }
    }
    Ok(best)
}
