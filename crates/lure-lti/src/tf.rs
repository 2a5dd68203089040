//! Transfer functions $G(s) = \dfrac{N(s)}{D(s)}\,e^{-sT}$.

use crate::error::LtiError;
use crate::poly::Poly;
use crate::ss::StateSpace;
use num_complex::Complex64;

/// Relative distance from the imaginary axis below which a pole counts as on the axis.
pub const AXIS_TOLERANCE: f64 = 1e-10;

/// A proper single-input single-output transfer function with optional dead time,
/// $G(s) = N(s)/D(s)\cdot e^{-sT}$, $\deg N \le \deg D$, $T \ge 0$.
///
/// The denominator is normalised to be monic on construction (the ratio is unchanged).
#[derive(Debug, Clone, PartialEq)]
pub struct Tf {
    num: Poly,
    den: Poly,
    delay: f64,
}

impl Tf {
    /// From numerator and denominator coefficients in descending powers of $s$.
    ///
    /// # Errors
    /// Non-finite or empty coefficient lists, an all-zero denominator and an improper ratio
    /// (`deg num > deg den`) are rejected with the field named.
    pub fn new(num: &[f64], den: &[f64]) -> Result<Self, LtiError> {
        let n = Poly::try_from_descending("num", num)?;
        let d = Poly::try_from_descending("den", den)?;
        Self::from_polys(n, d)
    }

    /// From numerator and denominator polynomials.
    ///
    /// # Errors
    /// As [`Tf::new`].
    pub fn from_polys(num: Poly, den: Poly) -> Result<Self, LtiError> {
        let Some(dd) = den.degree() else {
            return Err(LtiError::ZeroDenominator);
        };
        if let Some(nd) = num.degree() {
            if nd > dd {
                return Err(LtiError::Improper { num: nd, den: dd });
            }
        }
        let lead = den.leading();
        let (num, den) = (num.scale(1.0 / lead), den.scale(1.0 / lead));
        for (field, p) in [("num", &num), ("den", &den)] {
            if p.coeffs().iter().any(|v| !v.is_finite()) {
                return Err(LtiError::BadlyScaled { field });
            }
        }
        Ok(Tf { num, den, delay: 0.0 })
    }

    /// From zeros, poles and gain: $G(s) = k \prod (s - z_i) / \prod (s - p_i)$.
    ///
    /// Complex zeros and poles must be given together with their conjugates.
    ///
    /// # Errors
    /// Non-finite values, a zero gain, conjugate pairs missing a partner, or more zeros than poles.
    pub fn from_zpk(zeros: &[Complex64], poles: &[Complex64], gain: f64) -> Result<Self, LtiError> {
        for (field, list) in [("zeros", zeros), ("poles", poles)] {
            for (i, z) in list.iter().enumerate() {
                for v in [z.re, z.im] {
                    if !v.is_finite() {
                        return Err(LtiError::NonFinite { field, index: i, value: v });
                    }
                }
                if z.im != 0.0 && !list.iter().any(|w| w.re == z.re && w.im == -z.im) {
                    return Err(LtiError::MissingConjugate { field, index: i });
                }
            }
        }
        if !gain.is_finite() {
            return Err(LtiError::NonFinite { field: "gain", index: 0, value: gain });
        }
        if gain == 0.0 {
            return Err(LtiError::ZeroGain);
        }
        Self::from_polys(Poly::from_roots(zeros).scale(gain), Poly::from_roots(poles))
    }

    /// The same plant with dead time `delay` seconds.
    ///
    /// # Errors
    /// [`LtiError::InvalidDelay`] for a negative or non-finite delay.
    pub fn with_delay(mut self, delay: f64) -> Result<Self, LtiError> {
        if !delay.is_finite() || delay < 0.0 {
            return Err(LtiError::InvalidDelay(delay));
        }
        self.delay = delay;
        Ok(self)
    }

    /// The numerator $N(s)$ (for monic $D$).
    pub fn num(&self) -> &Poly {
        &self.num
    }

    /// The monic denominator $D(s)$.
    pub fn den(&self) -> &Poly {
        &self.den
    }

    /// The dead time $T$ in seconds.
    pub fn delay(&self) -> f64 {
        self.delay
    }

    /// Whether the plant has no dead time.
    pub fn is_rational(&self) -> bool {
        self.delay == 0.0
    }

    /// Order $n = \deg D$.
    pub fn order(&self) -> usize {
        self.den.degree().unwrap_or(0)
    }

    /// Relative degree $\deg D - \deg N$ (the order for $N = 0$).
    pub fn relative_degree(&self) -> usize {
        self.order() - self.num.degree().unwrap_or(0)
    }

    /// $G(s)$ at a complex point (including the delay factor).
    pub fn eval(&self, s: Complex64) -> Complex64 {
        let g = self.num.eval_complex(s) / self.den.eval_complex(s);
        if self.delay == 0.0 {
            g
        } else {
            g * (-s * self.delay).exp()
        }
    }

    /// The frequency response $G(j\omega)$.
    pub fn freq(&self, w: f64) -> Complex64 {
        self.eval(Complex64::new(0.0, w))
    }

    /// $dG(j\omega)/d\omega = j\,G'(j\omega)$ with $G' = (N'D - ND')/D^2 - T\,G$.
    pub fn freq_derivative(&self, w: f64) -> Complex64 {
        let s = Complex64::new(0.0, w);
        let n = self.num.eval_complex(s);
        let d = self.den.eval_complex(s);
        let dn = self.num.derivative().eval_complex(s);
        let dd = self.den.derivative().eval_complex(s);
        let mut gp = (dn * d - n * dd) / (d * d);
        if self.delay != 0.0 {
            let e = (-s * self.delay).exp();
            gp = gp * e - n / d * e * self.delay;
        }
        Complex64::new(0.0, 1.0) * gp
    }

    /// Poles: roots of $D$, sorted by real then imaginary part.
    ///
    /// # Errors
    /// [`LtiError::RootsNotConverged`] if the bounded eigenvalue iteration fails.
    pub fn poles(&self) -> Result<Vec<Complex64>, LtiError> {
        self.den.roots()
    }

    /// Zeros: roots of $N$ (finite zeros only; none for $N$ constant).
    ///
    /// # Errors
    /// [`LtiError::RootsNotConverged`] if the bounded eigenvalue iteration fails.
    pub fn zeros(&self) -> Result<Vec<Complex64>, LtiError> {
        self.num.roots()
    }

    /// Number of poles with positive real part (poles on the imaginary axis are not counted;
    /// see [`Tf::imaginary_axis_poles`]).
    ///
    /// # Errors
    /// As [`Tf::poles`].
    pub fn rhp_poles(&self) -> Result<usize, LtiError> {
        let tol = AXIS_TOLERANCE;
        Ok(self.poles()?.iter().filter(|p| p.re > tol * (1.0 + p.norm())).count())
    }

    /// Poles on the imaginary axis (to a tolerance relative to their size), such as integrators.
    ///
    /// # Errors
    /// As [`Tf::poles`].
    pub fn imaginary_axis_poles(&self) -> Result<Vec<Complex64>, LtiError> {
        let tol = AXIS_TOLERANCE;
        Ok(self.poles()?.into_iter().filter(|p| p.re.abs() <= tol * (1.0 + p.norm())).collect())
    }

    /// Whether every pole has negative real part (an integrator is not Hurwitz).
    ///
    /// # Errors
    /// As [`Tf::poles`].
    pub fn is_hurwitz(&self) -> Result<bool, LtiError> {
        let tol = AXIS_TOLERANCE;
        Ok(self.poles()?.iter().all(|p| p.re < -tol * (1.0 + p.norm())))
    }

    /// Largest magnitude among poles and zeros and $1/T$ (a natural frequency scale).
    ///
    /// # Errors
    /// As [`Tf::poles`].
    pub fn frequency_scale(&self) -> Result<f64, LtiError> {
        let mut m: f64 = 0.0;
        for z in self.poles()?.iter().chain(self.zeros()?.iter()) {
            m = m.max(z.norm());
        }
        if self.delay > 0.0 {
            m = m.max(1.0 / self.delay);
        }
        Ok(m)
    }

    /// A realisation in controllable canonical form, see [`StateSpace::from_tf`].
    ///
    /// # Errors
    /// [`LtiError::DelayNotSupported`] for a plant with dead time.
    pub fn to_state_space(&self) -> Result<StateSpace, LtiError> {
        StateSpace::from_tf(self)
    }

    /// The closed loop $\kappa G/(1 + \kappa G)$'s characteristic polynomial $D + \kappa N$.
    pub fn characteristic(&self, kappa: f64) -> Poly {
        self.den.add(&self.num.scale(kappa))
    }
}
