//! The plant as the sector analysis sees it: in its own time unit, factored when it was given
//! by its poles.

use crate::factored::Factored;
use crate::scale::{characteristic_exponent, scale_tf};
use crate::stability::{factored_closed_loop, poly_closed_loop, Stability};
use crate::SectorError;
use lure_lti::{Complex64, Tf};

/// A plant prepared for the sector analysis: $\tilde G(\sigma) = G(\omega_0\sigma)$ with $\omega_0$ a
/// power of two at the plant's characteristic frequency (see [`crate::scale`]), and, for a
/// plant given by its zeros, poles and gain, the factored form, which is then used for every
/// evaluation of $G$, every Hurwitz test of $D + \kappa N$ and the real-axis crossings.
#[derive(Debug, Clone, PartialEq)]
pub struct SectorPlant {
    original: Tf,
    exponent: i64,
    scaled: Tf,
    factored: Option<Factored>,
}

impl SectorPlant {
    /// From a transfer function (its polynomials as given).
    ///
    /// # Errors
    /// [`SectorError::BeyondRange`] when a coefficient leaves the double range on rescaling.
    pub fn from_tf(g: &Tf) -> Result<Self, SectorError> {
        let exponent = characteristic_exponent(g.num(), g.den());
        Ok(SectorPlant { original: g.clone(), exponent, scaled: scale_tf(g, exponent)?, factored: None })
    }

    /// From zeros, poles and gain (complex values with their conjugates), kept factored.
    ///
    /// # Errors
    /// [`SectorError::InvalidPlant`] (see [`Factored::new`]); errors of the expansion.
    pub fn from_zpk(zeros: &[Complex64], poles: &[Complex64], gain: f64) -> Result<Self, SectorError> {
        let f = Factored::new(zeros, poles, gain)?;
        let g = f.to_tf()?;
        // The characteristic frequency from the poles as given: the geometric mean of the
        // nonzero magnitudes (the expanded coefficients might have lost it).
        let nonzero: Vec<f64> = poles.iter().map(|p| p.norm()).filter(|r| *r > 0.0).collect();
        let exponent = if nonzero.is_empty() {
            characteristic_exponent(g.num(), g.den())
        } else {
            let ln = nonzero.iter().map(|r| r.ln()).sum::<f64>() / nonzero.len() as f64;
            (ln / std::f64::consts::LN_2).round().clamp(-1000.0, 1000.0) as i64
        };
        let scaled = scale_tf(&g, exponent)?;
        Ok(SectorPlant { original: g, exponent, scaled, factored: Some(f.scaled(exponent)?) })
    }

    /// The plant as a transfer function (expanded if it was given factored).
    pub fn tf(&self) -> &Tf {
        &self.original
    }

    /// $\omega_0$ in rad/s: frequencies of the analysis are multiples of it.
    pub fn frequency_scale(&self) -> f64 {
        crate::scale::ldexp(1.0, self.exponent)
    }

    /// The rescaled transfer function $\tilde G$.
    pub(crate) fn scaled(&self) -> &Tf {
        &self.scaled
    }

    /// The rescaled factored form, when the plant was given factored.
    pub(crate) fn factored(&self) -> Option<&Factored> {
        self.factored.as_ref()
    }

    /// Whether the plant is rational (no dead time).
    pub fn is_rational(&self) -> bool {
        self.original.is_rational()
    }

    /// $\tilde G(j\tilde\omega)$.
    pub(crate) fn eval(&self, w: f64) -> Complex64 {
        let s = Complex64::new(0.0, w);
        match &self.factored {
            Some(f) => f.eval(s),
            None => self.scaled.eval(s),
        }
    }

    /// The certified Hurwitz test of $D + \kappa N$ (rational plants).
    pub(crate) fn closed_loop(&self, kappa: f64) -> Stability {
        match &self.factored {
            Some(f) => factored_closed_loop(f, kappa),
            None => poly_closed_loop(self.scaled.den(), self.scaled.num(), kappa),
        }
    }

    /// Whether $G$ is Hurwitz (exact from a pole list; certified from polynomials).
    pub(crate) fn plant_stability(&self) -> Stability {
        self.closed_loop(0.0)
    }

    /// The largest number of decimal digits the expanded, rescaled polynomials lose when
    /// evaluated on the imaginary axis, and where: $\log_{10}\max_\omega \sum_j|c_j|\omega^j/|p(j\omega)|$
    /// over $D + k_1N$ and $N$, and for a factored plant also the relative difference between
    /// the expanded and the factored $D(j\omega)$ divided by $\varepsilon$.
    pub(crate) fn digits_lost(&self, k1: f64) -> (f64, f64) {
        let (num, den) = (self.scaled.num(), self.scaled.den());
        let dk = den.add(&num.scale(k1));
        let mut worst = (0.0, 1.0);
        for i in 0..=600 {
            let w = 10f64.powf(-6.0 + 12.0 * i as f64 / 600.0) * 1.000_173;
            let s = Complex64::new(0.0, w);
            for p in [&dk, num] {
                if p.degree().unwrap_or(0) == 0 {
                    continue;
                }
                let (v, size) = (p.eval_complex(s).norm(), p.abs_scale(w));
                if !size.is_finite() {
                    continue; // overflow of the magnitudes, not a loss of digits
                }
                let cond = if v > 0.0 { size / v } else { f64::INFINITY };
                if cond > worst.0 {
                    worst = (cond, w);
                }
            }
            if let Some(f) = &self.factored {
                let exact: Complex64 = f.poles().iter().map(|p| s - p).product();
                let expanded = den.eval_complex(s);
                if exact.norm() > 0.0 && exact.norm().is_finite() && expanded.norm().is_finite() {
                    let rel = (expanded - exact).norm() / exact.norm() / f64::EPSILON;
                    if rel > worst.0 {
                        worst = (rel, w);
                    }
                }
            }
        }
        (worst.0.max(1.0).log10(), worst.1)
    }
}
