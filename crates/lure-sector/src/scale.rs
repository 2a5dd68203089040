//! Non-dimensionalisation: the plant in the time unit of its own dynamics.
//!
//! Every quantity the sector analysis computes is either invariant under a change of time unit
//! (the gains $\kappa$, $k_1$, $k_2$, the values of $G(j\omega)$) or scales with it (frequencies
//! and the Popov multiplier $q$, which has the unit of time). With $s = \omega_0\sigma$,
//! $$\tilde G(\sigma) = G(\omega_0\sigma),\qquad \tilde D(\sigma) = D(\omega_0\sigma)/\omega_0^{n},\qquad
//! \tilde N(\sigma) = N(\omega_0\sigma)/\omega_0^{n},$$
//! and a frequency $\tilde\omega$ of $\tilde G$ is the frequency $\omega_0\tilde\omega$ of $G$; a
//! multiplier $\tilde q$ is $q = \tilde q/\omega_0$. All polynomial, root and crossing computations
//! are done on $\tilde G$, whose characteristic frequency is 1, so that fixed relative tolerances
//! mean the same thing for a plant in seconds and the same plant in microseconds.
//!
//! $\omega_0$ is the power of two nearest the geometric mean of the magnitudes of the nonzero
//! poles, $|d_k/d_n|^{1/(n-k)}$ for $D = \sum d_j s^j$ with lowest nonzero coefficient $d_k$ (the
//! product of the nonzero roots is $\pm d_k/d_n$): no roots are needed, and multiplying a
//! coefficient or a root by a power of two is exact in binary floating point, so $\tilde G$ is
//! the same plant to the last bit.

use crate::SectorError;
use lure_lti::{Complex64, Poly, Tf};

/// $x\cdot 2^k$ without intermediate overflow or underflow of the power.
pub(crate) fn ldexp(x: f64, k: i64) -> f64 {
    let mut y = x;
    let mut k = k;
    while k > 1000 {
        y *= 2f64.powi(1000);
        k -= 1000;
    }
    while k < -1000 {
        y *= 2f64.powi(-1000);
        k += 1000;
    }
    // |k| <= 1000 here, so the cast is exact.
    y * 2f64.powi(k as i32)
}

/// The binary exponent $e$ of $\omega_0 = 2^e$ for the polynomial pair (see the module notes):
/// from the nonzero roots of `den`, else of `num`, else from $|N/D| = 1$ for $G = c\\,s^{m-n}$.
pub(crate) fn characteristic_exponent(num: &Poly, den: &Poly) -> i64 {
    let geometric = |p: &Poly| -> Option<f64> {
        let c = p.coeffs();
        let n = p.degree()?;
        let k = c.iter().position(|v| *v != 0.0)?;
        (n > k).then(|| (c[k].abs().ln() - c[n].abs().ln()) / (n - k) as f64)
    };
    let ln_w = geometric(den).or_else(|| geometric(num)).or_else(|| {
        let (n, m) = (den.degree()?, num.degree()?);
        (n > m).then(|| (num.leading().abs().ln() - den.leading().abs().ln()) / (n - m) as f64)
    });
    match ln_w {
        Some(l) if l.is_finite() => (l / std::f64::consts::LN_2).round().clamp(-1000.0, 1000.0) as i64,
        _ => 0,
    }
}

/// $p(\omega_0\sigma)\\,\omega_0^{-n}$ for $\omega_0 = 2^e$ (exact unless a coefficient leaves the
/// double range, which is reported).
fn scale_poly(p: &Poly, e: i64, n: usize, field: &'static str) -> Result<Poly, SectorError> {
    let c: Vec<f64> = p.coeffs().iter().enumerate().map(|(j, v)| ldexp(*v, e * (j as i64 - n as i64))).collect();
    for (j, (v, orig)) in c.iter().zip(p.coeffs()).enumerate() {
        if !v.is_finite() || (*v == 0.0 && *orig != 0.0) {
            return Err(SectorError::BeyondRange(format!(
                "{field}: the coefficient of s^{j} leaves the double range in the plant's own time unit"
            )));
        }
    }
    Ok(Poly::from_ascending(c))
}

/// The plant $\tilde G(\sigma) = G(\omega_0\sigma)$ with $\omega_0 = 2^e$, dead time $\omega_0T$.
pub(crate) fn scale_tf(g: &Tf, e: i64) -> Result<Tf, SectorError> {
    let n = g.order();
    let num = scale_poly(g.num(), e, n, "num")?;
    let den = scale_poly(g.den(), e, n, "den")?;
    let t = Tf::from_polys(num, den)?;
    if g.is_rational() {
        Ok(t)
    } else {
        Ok(t.with_delay(ldexp(g.delay(), e))?)
    }
}

/// Roots divided by $\omega_0 = 2^e$ (exact unless they leave the double range).
pub(crate) fn scale_roots(r: &[Complex64], e: i64, field: &'static str) -> Result<Vec<Complex64>, SectorError> {
    r.iter()
        .map(|z| {
            let w = Complex64::new(ldexp(z.re, -e), ldexp(z.im, -e));
            let lost = |a: f64, b: f64| !b.is_finite() || (b == 0.0 && a != 0.0);
            if lost(z.re, w.re) || lost(z.im, w.im) {
                Err(SectorError::BeyondRange(format!(
                    "{field}: a root leaves the double range in the plant's own time unit"
                )))
            } else {
                Ok(w)
            }
        })
        .collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn exponent_and_exact_scaling() {
        // 12/(s(s+1)(s+2)) with time scaled by 2^20: poles 0, -2^20, -2^21; geometric mean of
        // the nonzero ones 2^20.5 -> e = 20 or 21.
        let a = 2f64.powi(20);
        let g = Tf::new(&[12.0 * a * a * a], &[1.0, 3.0 * a, 2.0 * a * a, 0.0]).unwrap();
        let e = characteristic_exponent(g.num(), g.den());
        assert!(e == 20 || e == 21, "{e}");
        let s = scale_tf(&g, 20).unwrap();
        assert_eq!(s.den().coeffs(), &[0.0, 2.0, 3.0, 1.0]);
        assert_eq!(s.num().coeffs(), &[12.0]);
        assert_eq!(ldexp(ldexp(1.0, -1070), 2000), 2f64.powi(930));
        assert_eq!(ldexp(1.5, 1023), 1.5 * 2f64.powi(1023));
    }
}
