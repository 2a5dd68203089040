//! Transfer functions $G(s) = \dfrac{N(s)}{D(s)}\\,e^{-sT}$.
//!
//! # Form and scale
//! A plant keeps the form it was given in. Built from coefficients ([`Tf::new`]) it is the ratio
//! of the two polynomials; built from zeros, poles and gain ([`Tf::from_zpk`]) it also keeps those
//! [`Factors`], and then its poles and zeros are the given ones, $G(j\omega)$ is evaluated as the
//! product of the factors (accurate where the expanded polynomials cancel catastrophically, such
//! as $(s+1)^{110}$ near $\omega = 1$), and the stability tests and real-axis crossings use the
//! factors. The expanded coefficients ([`Tf::num`], [`Tf::den`]) exist in both forms.
//!
//! Every computation is done on the non-dimensional problem $s = \omega_0\sigma$, with
//! $\omega_0$ the plant's [characteristic frequency](Tf::characteristic_frequency) (a power of
//! two, so that the change of variable is exact), tolerances relative to the scaled data and
//! answers mapped back: rescaling time by a factor $a$ rescales every frequency by $a$ and leaves
//! the values of $G$ unchanged.

use crate::error::LtiError;
use crate::poly::{exponent, ldexp, Poly};
use crate::ss::StateSpace;
use num_complex::Complex64;

/// Relative distance from the imaginary axis below which a pole counts as on the axis:
/// $|\operatorname{Re} p| \le 10^{-10}\\,|p|$.
pub const AXIS_TOLERANCE: f64 = 1e-10;

/// Relative error bound above which a root of an expanded polynomial counts as not determined
/// to double precision by its coefficients (see [`Tf::pole_error_bounds`]).
pub const ROOT_ACCURACY: f64 = 1e-6;

/// The factored form $k\prod_i (s - z_i)/\prod_i (s - p_i)$ a plant was given in.
#[derive(Debug, Clone, PartialEq)]
pub struct Factors {
    zeros: Vec<Complex64>,
    poles: Vec<Complex64>,
    gain: f64,
}

impl Factors {
    /// The zeros $z_i$ as given, sorted by real then imaginary part.
    pub fn zeros(&self) -> &[Complex64] {
        &self.zeros
    }

    /// The poles $p_i$ as given, sorted by real then imaginary part.
    pub fn poles(&self) -> &[Complex64] {
        &self.poles
    }

    /// The gain $k$.
    pub fn gain(&self) -> f64 {
        self.gain
    }

    /// $k\prod (s - z_i)/\prod (s - p_i)$, formed factor by factor with the binary exponent
    /// kept apart, so that no partial product overflows or underflows when the value itself is
    /// representable.
    pub fn eval(&self, s: Complex64) -> Complex64 {
        let mut acc = Complex64::new(self.gain, 0.0);
        let mut e: i32 = 0;
        let n = self.poles.len().max(self.zeros.len());
        for i in 0..n {
            if let Some(z) = self.zeros.get(i) {
                acc *= s - z;
            }
            if let Some(p) = self.poles.get(i) {
                acc /= s - p;
            }
            let m = acc.re.abs().max(acc.im.abs());
            if !(m.is_finite() && m > 0.0) {
                break;
            }
            let k = exponent(m);
            if !(-400..=400).contains(&k) {
                acc = Complex64::new(ldexp(acc.re, -k), ldexp(acc.im, -k));
                e = e.saturating_add(k);
            }
        }
        Complex64::new(ldexp(acc.re, e), ldexp(acc.im, e))
    }

    /// $G'(s)/G(s) = \sum 1/(s - z_i) - \sum 1/(s - p_i)$.
    pub fn log_derivative(&self, s: Complex64) -> Complex64 {
        let one = Complex64::new(1.0, 0.0);
        self.zeros.iter().map(|z| one / (s - z)).sum::<Complex64>()
            - self.poles.iter().map(|p| one / (s - p)).sum::<Complex64>()
    }
}

fn sort_roots(v: &mut [Complex64]) {
    v.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
}

/// A proper single-input single-output transfer function with optional dead time,
/// $G(s) = N(s)/D(s)\cdot e^{-sT}$, $\deg N \le \deg D$, $T \ge 0$.
///
/// The denominator is normalised to be monic on construction (the ratio is unchanged). A plant
/// built from zeros, poles and gain also keeps its [`Factors`] (see the module documentation).
///
/// Two plants compare equal when their expanded coefficients and delays are equal, whatever
/// form they were given in.
#[derive(Debug, Clone)]
pub struct Tf {
    num: Poly,
    den: Poly,
    delay: f64,
    factors: Option<Factors>,
    scaled: Scaled,
}

/// The non-dimensional form of a plant given by coefficients: $N(2^e\sigma) = 2^{e_N}\hat N(\sigma)$,
/// $D(2^e\sigma) = 2^{e_D}\hat D(\sigma)$, with $2^e$ the characteristic frequency.
#[derive(Debug, Clone)]
struct Scaled {
    e: i32,
    num: Poly,
    en: i32,
    den: Poly,
    ed: i32,
}

impl PartialEq for Tf {
    fn eq(&self, other: &Self) -> bool {
        self.num == other.num && self.den == other.den && self.delay == other.delay
    }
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
        let mut g = Tf {
            num,
            den,
            delay: 0.0,
            factors: None,
            scaled: Scaled { e: 0, num: Poly::default(), en: 0, den: Poly::default(), ed: 0 },
        };
        let e = exponent(g.characteristic_frequency());
        let ((sn, en), (sd, ed)) = (g.num.rescaled(e), g.den.rescaled(e));
        g.scaled = Scaled { e, num: sn, en, den: sd, ed };
        Ok(g)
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
        let mut g = Self::from_polys(Poly::from_roots(zeros).scale(gain), Poly::from_roots(poles))?;
        let (mut zeros, mut poles) = (zeros.to_vec(), poles.to_vec());
        sort_roots(&mut zeros);
        sort_roots(&mut poles);
        g.factors = Some(Factors { zeros, poles, gain });
        Ok(g)
    }

    /// The factored form the plant was given in ([`Tf::from_zpk`]); `None` for a plant given by
    /// its coefficients.
    pub fn factors(&self) -> Option<&Factors> {
        self.factors.as_ref()
    }

    /// The plant's characteristic frequency $\omega_0$, the unit of the non-dimensional
    /// frequency $\sigma = \omega/\omega_0$ every algorithm of this crate works with: the
    /// power of two nearest (in $\log$) to the geometric mean of the magnitudes of the non-zero
    /// poles and zeros and of $1/T$; 1 when there are none (a pure integrator chain).
    ///
    /// For a plant given by coefficients the geometric mean is read from them without computing
    /// roots: the product of the non-zero roots of $c_n s^n + \dots + c_l s^l$ ($c_l \ne 0$) has
    /// magnitude $|c_l/c_n|$ (Vieta).
    pub fn characteristic_frequency(&self) -> f64 {
        let mut log_sum = 0.0;
        let mut count = 0usize;
        if let Some(f) = &self.factors {
            for r in f.zeros.iter().chain(&f.poles) {
                if r.norm() > 0.0 {
                    log_sum += r.norm().ln();
                    count += 1;
                }
            }
        } else {
            for p in [&self.num, &self.den] {
                let c = p.coeffs();
                let Some(n) = p.degree() else { continue };
                let l = c.iter().take_while(|v| **v == 0.0).count();
                if n > l {
                    // ln|c_l| - ln|c_n| via exponent and mantissa, safe for extreme coefficients.
                    log_sum += ln_abs(c[l]) - ln_abs(c[n]);
                    count += n - l;
                }
            }
        }
        if self.delay > 0.0 {
            log_sum -= self.delay.ln();
            count += 1;
        }
        if count == 0 {
            return 1.0;
        }
        let e = (log_sum / count as f64 / std::f64::consts::LN_2).round();
        ldexp(1.0, e.clamp(-1000.0, 1000.0) as i32)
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

    /// The rational part $N(s)/D(s)$ of $G(s) = \frac{N(s)}{D(s)}e^{-sT}$: the same plant without
    /// its dead time, rebuilt from the coefficients (so it is evaluated like any plant given by
    /// coefficients).
    ///
    /// # Errors
    /// As [`Tf::from_polys`].
    pub fn rational_part(&self) -> Result<Tf, LtiError> {
        Tf::from_polys(self.num.clone(), self.den.clone())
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

    /// $G(s)$ at a complex point (including the delay factor); from the factors for a plant
    /// given in factored form.
    ///
    /// A plant given by coefficients is evaluated on its non-dimensional form,
    /// $G(s) = 2^{e_N - e_D}\hat N(\sigma)/\hat D(\sigma)$ at $\sigma = s/\omega_0$: the same
    /// floating-point result as Horner's rule on the coefficients themselves wherever that does not
    /// overflow (scaling by powers of two is exact); where it would (high orders far above
    /// $\omega_0$), the ratio is formed from the reversed polynomials at $1/\sigma$ instead.
    pub fn eval(&self, s: Complex64) -> Complex64 {
        let g = match &self.factors {
            Some(f) => f.eval(s),
            None => {
                let sc = &self.scaled;
                let z = Complex64::new(ldexp(s.re, -sc.e), ldexp(s.im, -sc.e));
                let r = ratio(&sc.num, &sc.den, z);
                Complex64::new(ldexp(r.re, sc.en - sc.ed), ldexp(r.im, sc.en - sc.ed))
            }
        };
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

    /// $dG(j\omega)/d\omega = j\\,G'(j\omega)$ with $G' = (N'D - ND')/D^2 - T\\,G$.
    pub fn freq_derivative(&self, w: f64) -> Complex64 {
        let s = Complex64::new(0.0, w);
        if let Some(f) = &self.factors {
            let g = self.eval(s);
            return Complex64::new(0.0, 1.0) * g * (f.log_derivative(s) - self.delay);
        }
        // On the non-dimensional form: G'(s) = 2^(eN - eD - e) (N^' D^ - N^ D^')/D^2 at s / 2^e.
        let sc = &self.scaled;
        let z = Complex64::new(0.0, ldexp(w, -sc.e));
        let n = sc.num.eval_complex(z);
        let d = sc.den.eval_complex(z);
        let dn = sc.num.derivative().eval_complex(z);
        let dd = sc.den.derivative().eval_complex(z);
        let r = (dn * d - n * dd) / (d * d);
        let mut gp = Complex64::new(ldexp(r.re, sc.en - sc.ed - sc.e), ldexp(r.im, sc.en - sc.ed - sc.e));
        if self.delay != 0.0 {
            let q = n / d;
            let g = Complex64::new(ldexp(q.re, sc.en - sc.ed), ldexp(q.im, sc.en - sc.ed));
            let e = (-s * self.delay).exp();
            gp = gp * e - g * e * self.delay;
        }
        Complex64::new(0.0, 1.0) * gp
    }

    /// Poles: the given ones for a plant in factored form, else the roots of $D$; sorted by
    /// real then imaginary part.
    ///
    /// # Errors
    /// [`LtiError::RootsNotConverged`] if the bounded eigenvalue iteration fails.
    pub fn poles(&self) -> Result<Vec<Complex64>, LtiError> {
        match &self.factors {
            Some(f) => Ok(f.poles.clone()),
            None => self.den.roots(),
        }
    }

    /// Zeros: the given ones for a plant in factored form, else the roots of $N$ (finite zeros
    /// only; none for $N$ constant).
    ///
    /// # Errors
    /// [`LtiError::RootsNotConverged`] if the bounded eigenvalue iteration fails.
    pub fn zeros(&self) -> Result<Vec<Complex64>, LtiError> {
        match &self.factors {
            Some(f) => Ok(f.zeros.clone()),
            None => self.num.roots(),
        }
    }

    /// For each pole of [`Tf::poles`] (same order), a radius within which the exact
    /// denominator and every polynomial whose coefficients differ from it by a relative
    /// rounding error have a root; see [`crate::roots::error_bounds`]. All zeros for a plant in
    /// factored form (its poles are data, not results).
    ///
    /// A radius above [`ROOT_ACCURACY`] times the pole's magnitude means the expanded
    /// coefficients do not determine that pole to double precision (a multiple root, a tight
    /// cluster, or a high order such as $(s+1)^{20}$ expanded, whose computed roots scatter by
    /// 0.4).
    ///
    /// # Errors
    /// As [`Tf::poles`].
    pub fn pole_error_bounds(&self) -> Result<Vec<f64>, LtiError> {
        match &self.factors {
            Some(f) => Ok(vec![0.0; f.poles.len()]),
            None => Ok(crate::roots::error_bounds(&self.den, &self.den.roots()?)),
        }
    }

    /// As [`Tf::pole_error_bounds`], for the zeros.
    ///
    /// # Errors
    /// As [`Tf::zeros`].
    pub fn zero_error_bounds(&self) -> Result<Vec<f64>, LtiError> {
        match &self.factors {
            Some(f) => Ok(vec![0.0; f.zeros.len()]),
            None => Ok(crate::roots::error_bounds(&self.num, &self.num.roots()?)),
        }
    }

    /// The largest of [`Tf::pole_error_bounds`] relative to its pole's magnitude (0 for exact
    /// poles, including exact zeros of $D$).
    ///
    /// # Errors
    /// As [`Tf::poles`].
    pub fn pole_relative_error(&self) -> Result<f64, LtiError> {
        let p = self.poles()?;
        let b = self.pole_error_bounds()?;
        Ok(relative_worst(&p, &b))
    }

    /// As [`Tf::pole_relative_error`], for the zeros.
    ///
    /// # Errors
    /// As [`Tf::zeros`].
    pub fn zero_relative_error(&self) -> Result<f64, LtiError> {
        let z = self.zeros()?;
        let b = self.zero_error_bounds()?;
        Ok(relative_worst(&z, &b))
    }

    /// The poles classified by side of the imaginary axis: (left, on, right) counts, each
    /// classification settled by the data. Given poles are classified as they are; the roots of
    /// an expanded denominator by their inclusion discs ([`crate::roots::root_discs`]): a disc
    /// clear of the axis settles the side of all the roots it holds (even when the computed
    /// roots scatter inside it), one whose computed roots are on the axis to
    /// [`AXIS_TOLERANCE`] counts as on the axis, and any other leaves the count undetermined.
    fn pole_sides(&self) -> Result<[usize; 3], LtiError> {
        let poles = self.poles()?;
        let on_axis = |p: &Complex64| p.re.abs() <= AXIS_TOLERANCE * p.norm();
        let side = |p: &Complex64| {
            if on_axis(p) {
                1
            } else if p.re < 0.0 {
                0
            } else {
                2
            }
        };
        let mut sides = [0usize; 3];
        if self.factors.is_some() {
            for p in &poles {
                sides[side(p)] += 1;
            }
            return Ok(sides);
        }
        let (discs, complete) = crate::roots::root_discs(&self.den, &poles);
        let undetermined = || LtiError::StabilityUndetermined {
            field: "den",
            order: self.order(),
            radius: discs.iter().map(|d| d.radius).fold(0.0, f64::max),
        };
        if complete {
            for d in &discs {
                if d.members.len() == d.count && d.members.iter().all(|&i| on_axis(&poles[i])) {
                    sides[1] += d.count;
                } else if d.center.re + d.radius < 0.0 {
                    sides[0] += d.count;
                } else if d.center.re - d.radius > 0.0 {
                    sides[2] += d.count;
                } else {
                    return Err(undetermined());
                }
            }
            return Ok(sides);
        }
        // Discs that overlap or miss roots: each computed root on its own error bound.
        let bounds = crate::roots::error_bounds(&self.den, &poles);
        for (p, r) in poles.iter().zip(&bounds) {
            let k = side(p);
            if k != 1 && *r >= p.re.abs() {
                return Err(undetermined());
            }
            sides[k] += 1;
        }
        Ok(sides)
    }

    /// Number of poles with positive real part (poles on the imaginary axis are not counted;
    /// see [`Tf::imaginary_axis_poles`]).
    ///
    /// # Errors
    /// As [`Tf::poles`]; [`LtiError::StabilityUndetermined`] when a pole of an expanded
    /// denominator lies closer to the imaginary axis than its error bound.
    pub fn rhp_poles(&self) -> Result<usize, LtiError> {
        Ok(self.pole_sides()?[2])
    }

    /// Poles on the imaginary axis (within [`AXIS_TOLERANCE`] relative to their size), such as
    /// integrators.
    ///
    /// # Errors
    /// As [`Tf::poles`].
    pub fn imaginary_axis_poles(&self) -> Result<Vec<Complex64>, LtiError> {
        let tol = AXIS_TOLERANCE;
        Ok(self.poles()?.into_iter().filter(|p| p.re.abs() <= tol * p.norm()).collect())
    }

    /// Whether every pole has negative real part (an integrator is not Hurwitz).
    ///
    /// # Errors
    /// As [`Tf::rhp_poles`].
    pub fn is_hurwitz(&self) -> Result<bool, LtiError> {
        let [left, _, _] = self.pole_sides()?;
        Ok(left == self.order())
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

    /// Smallest non-zero magnitude among poles and zeros and $1/T$; `None` when there is none.
    ///
    /// # Errors
    /// As [`Tf::poles`].
    pub fn lowest_frequency_scale(&self) -> Result<Option<f64>, LtiError> {
        let mut m = f64::INFINITY;
        for z in self.poles()?.iter().chain(self.zeros()?.iter()) {
            if z.norm() > 0.0 {
                m = m.min(z.norm());
            }
        }
        if self.delay > 0.0 {
            m = m.min(1.0 / self.delay);
        }
        Ok(m.is_finite().then_some(m))
    }

    /// The smallest interval of $(0, \omega_{\max}]$ holding every sampled frequency where
    /// $G(j\omega)$, evaluated from the expanded coefficients, has a relative error bound above
    /// `tolerance`; `None` when there is none, and always for a plant in factored form (whose
    /// factors are evaluated directly). Frequencies within $10^{-3}$ (relative) of a root on
    /// the imaginary axis, where $N$ or $D$ vanishes, are left out.
    ///
    /// The bound is Horner's, $(4n + 4)\,\varepsilon\,\big(|N|(\omega)/|N(j\omega)| +
    /// |D|(\omega)/|D(j\omega)|\big)$ with $|p|(x) = \sum |c_k| x^k$ (Higham, *Accuracy and
    /// Stability of Numerical Algorithms*, 2002, §5.1), sampled at 100 points per decade from
    /// $10^{-3}$ of the lowest frequency scale. Where it exceeds about $10^{-9}$, crossings found
    /// from the coefficients may be missing or inaccurate — $(s+1)^{110}$ expanded near
    /// $\omega = 1$, where $|D(j\omega)| = 2^{55}$ and $|D|(\omega) = 2^{110}$.
    ///
    /// # Errors
    /// An invalid `max_frequency`; as [`Tf::poles`].
    pub fn evaluation_error_band(&self, max_frequency: f64, tolerance: f64) -> Result<Option<(f64, f64)>, LtiError> {
        if !(max_frequency.is_finite() && max_frequency > 0.0) {
            return Err(LtiError::InvalidFrequency { field: "max_frequency", value: max_frequency });
        }
        if self.factors.is_some() {
            return Ok(None);
        }
        let small = self.lowest_frequency_scale()?.unwrap_or(max_frequency);
        let lo = (1e-3 * small).min(1e-3 * max_frequency);
        let decades = (max_frequency / lo).log10();
        let count = ((100.0 * decades).ceil() as usize).clamp(100, 20_000);
        let gamma = (4.0 * self.order() as f64 + 4.0) * f64::EPSILON;
        // Roots on the axis make N or D vanish there: not an evaluation problem.
        let on_axis: Vec<f64> = self
            .poles()?
            .iter()
            .chain(self.zeros()?.iter())
            .filter(|p| p.im > 0.0 && p.re.abs() <= AXIS_TOLERANCE * p.norm())
            .map(|p| p.im)
            .collect();
        let mut band: Option<(f64, f64)> = None;
        for k in 0..=count {
            let w = lo * (max_frequency / lo).powf(k as f64 / count as f64);
            if on_axis.iter().any(|b| (w - b).abs() <= 1e-3 * b) {
                continue;
            }
            let s = Complex64::new(0.0, w);
            let rel = |p: &Poly| {
                let v = p.eval_complex(s).norm();
                if v > 0.0 {
                    p.abs_scale(w) / v
                } else {
                    f64::INFINITY
                }
            };
            let err = gamma * (rel(&self.num) + rel(&self.den));
            if err > tolerance {
                band = Some(band.map_or((w, w), |(a, _)| (a, w)));
            }
        }
        Ok(band)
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

/// $\ln|x|$ for a finite non-zero `x`, exact in range for subnormal and huge values.
fn ln_abs(x: f64) -> f64 {
    let e = exponent(x);
    ldexp(x.abs(), -e).ln() + f64::from(e) * std::f64::consts::LN_2
}

fn relative_worst(roots: &[Complex64], bounds: &[f64]) -> f64 {
    roots.iter().zip(bounds).map(|(z, r)| if *r == 0.0 { 0.0 } else { r / z.norm() }).fold(0.0, f64::max)
}

/// $N(z)/D(z)$ by Horner's rule, or, when that overflows, as
/// $z^{n_N - n_D}\\,\tilde N(1/z)/\tilde D(1/z)$ with $\tilde p(w) = w^{\deg p}p(1/w)$ (the
/// reversed coefficients), whose values stay bounded for large $|z|$.
fn ratio(num: &Poly, den: &Poly, z: Complex64) -> Complex64 {
    let r = num.eval_complex(z) / den.eval_complex(z);
    if (r.re.is_finite() && r.im.is_finite()) || z.norm() <= 1.0 || num.is_zero() {
        return r;
    }
    let (Some(dn), Some(dd)) = (num.degree(), den.degree()) else { return r };
    let rev = |p: &Poly| Poly::from_ascending(p.coeffs().iter().rev().copied().collect());
    let w = Complex64::new(1.0, 0.0) / z;
    let q = rev(num).eval_complex(w) / rev(den).eval_complex(w);
    let k = dn as i32 - dd as i32;
    q * Complex64::from_polar(z.norm().powi(k), f64::from(k) * z.arg())
}
