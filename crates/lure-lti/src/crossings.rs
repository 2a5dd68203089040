//! Frequencies where $G(j\omega)$ meets a horizontal line $\operatorname{Im} G = c$, in
//! particular the real axis ($c = 0$) and its negative half (the phase crossovers); more
//! generally where $\operatorname{Im}(e^{j\alpha}G(j\omega)) = c$ (a line at angle $-\alpha$).
//!
//! # Method
//! Every search runs on the non-dimensional problem: $s = \omega_0\sigma$ with $\omega_0$ the
//! plant's [characteristic frequency](Tf::characteristic_frequency) (a power of two, so the change
//! of variable is exact), tolerances relative to the scaled data, frequencies mapped back at the
//! end. Rescaling time by $a$ therefore rescales the crossings by $a$ and leaves $G$ there
//! unchanged.
//!
//! *Factored plants* (given by zeros, poles and gain, with or without dead time) are solved on
//! the phase and magnitude of the factors by a certified subdivision of the frequency axis: on
//! intervals where every factor's phase and log-magnitude (and their derivatives) are monotone,
//! sums of the increasing and of the decreasing terms at the ends enclose the condition and its
//! derivative; an interval is discarded when the enclosure excludes the crossing, solved by
//! bracketing when the derivative's enclosure excludes 0 (one crossing per multiple of $\pi$ of
//! the phase), and bisected otherwise (Moore, *Interval Analysis*, 1966). No polynomial is
//! expanded, so a high order such as $(s+1)^{110}$ is as easy as a low one.
//!
//! *Rational plants given by coefficients*: write $N(j\omega_0\sigma) = N_r + jN_i$ and
//! $D(j\omega_0\sigma) = D_r + jD_i$ (real polynomials in $\sigma$). Then
//! $$\operatorname{Im}\big(e^{j\alpha}G\big) = c \iff P_c(\sigma) = \cos\alpha\\,(N_iD_r - N_rD_i) + \sin\alpha\\,(N_rD_r + N_iD_i) - c\\,(D_r^2 + D_i^2) = 0,$$
//! a real polynomial whose positive roots are found exactly (companion eigenvalues, Newton
//! polish) rather than by scanning a grid. A coefficient of $P_c$ is taken as zero when it is
//! below the rounding level of the terms that formed *that* coefficient (so no legitimate
//! coefficient is lost however widely the coefficients spread). For $c = 0$, $\alpha = 0$,
//! $P_0$ is odd, $P_0(\sigma) = \sigma\\,Q(\sigma^2)$, and the roots are taken from $Q$. Roots where
//! $D(j\omega) = 0$ (poles on the imaginary axis) are not crossings. When $P_c$ vanishes
//! identically (for instance $G = 1/s^2$, whose response is real at every frequency) the result
//! is flagged as degenerate. From order 7 on, a logarithmic scan of the directly evaluated
//! condition adds what the polynomial's conditioning lost.
//!
//! *Plants with dead time given by coefficients* are solved as factored plants with the computed
//! roots of $N$ and $D$ when [their error bounds](Tf::pole_error_bounds) are at rounding level;
//! otherwise a grid fine enough to see every oscillation of $e^{-j\omega T}$
//! ($\Delta\omega \le \pi/(16T)$), logarithmic from $10^{-3}$ of the lowest frequency scale, and
//! dense around every root's imaginary part, brackets each sign change, located by regula falsi.

use crate::error::LtiError;
use crate::phase::{locate, PhaseProblem, Plant, MAX_CROSSINGS};
use crate::poly::{exponent, ldexp, Poly};
use crate::tf::Tf;
use num_complex::Complex64;

/// A frequency $\omega > 0$ where $\operatorname{Im} G(j\omega) = c$, with the value of $G$ there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    /// Frequency in rad/s.
    pub frequency: f64,
    /// $G(j\omega)$ at that frequency.
    pub g: Complex64,
}

/// The crossings of one horizontal line by the Nyquist plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Crossings {
    /// Crossings in ascending frequency.
    pub crossings: Vec<Crossing>,
    /// True when $\operatorname{Im} G(j\omega) - c$ vanishes identically: every frequency is a
    /// crossing and the list is empty.
    pub degenerate: bool,
}

impl Crossings {
    /// The crossings where $G(j\omega)$ is real and negative (phase crossovers when $c = 0$).
    pub fn negative_real(&self) -> Vec<Crossing> {
        self.crossings.iter().copied().filter(|c| c.g.re < 0.0).collect()
    }
}

/// Relative error bound below which computed roots stand in for the factors of a plant with
/// dead time given by coefficients.
const ROOTS_AS_FACTORS: f64 = 1e-10;

impl Tf {
    /// The default upper frequency for crossing searches: 100 times the largest magnitude of
    /// the poles, zeros and $1/T$, and at least 100 rad/s.
    ///
    /// # Errors
    /// As [`Tf::poles`].
    pub fn default_max_frequency(&self) -> Result<f64, LtiError> {
        let w = (100.0 * self.frequency_scale()?).max(100.0);
        if !w.is_finite() {
            // Name what overflowed: the plant's own scale, not an option nobody gave.
            return Err(LtiError::InvalidFrequency {
                field: "the plant's frequency range (100 x its largest pole, zero or 1/T)",
                value: w,
            });
        }
        Ok(w)
    }

    /// Every $\omega \in (0, \omega_{\max}]$ where $\operatorname{Im} G(j\omega) = 0$.
    ///
    /// # Errors
    /// An invalid `max_frequency`, non-convergence of the root finder, or (with dead time)
    /// [`LtiError::TooManyCrossings`].
    pub fn real_axis_crossings(&self, max_frequency: f64) -> Result<Crossings, LtiError> {
        self.level_crossings(0.0, max_frequency)
    }

    /// The phase crossovers: crossings of the negative real axis, ascending.
    ///
    /// # Errors
    /// As [`Tf::real_axis_crossings`].
    pub fn phase_crossovers(&self, max_frequency: f64) -> Result<Vec<Crossing>, LtiError> {
        Ok(self.real_axis_crossings(max_frequency)?.negative_real())
    }

    /// Every $\omega \in (0, \omega_{\max}]$ where $\operatorname{Im} G(j\omega) = c$.
    ///
    /// # Errors
    /// An invalid `max_frequency` or level, non-convergence of the root finder, or
    /// [`LtiError::TooManyCrossings`] / [`LtiError::CrossingSearchExhausted`].
    pub fn level_crossings(&self, c: f64, max_frequency: f64) -> Result<Crossings, LtiError> {
        self.rotated_level_crossings(0.0, c, max_frequency)
    }

    /// Every $\omega \in (0, \omega_{\max}]$ where $\operatorname{Im}\big(e^{j\alpha}G(j\omega)\big)
    /// = c$ ($\alpha$ = `rotation` in radians). With $c = 0$ these are the frequencies where
    /// $e^{j\alpha}G$ is real, i.e. where $\arg G \equiv -\alpha \pmod\pi$ — for instance where
    /// $N\\,G$ is real for a complex describing function $N = |N|e^{j\alpha}$. The crossings
    /// report $G$ itself (not rotated).
    ///
    /// # Errors
    /// As [`Tf::level_crossings`], and an invalid (non-finite) `rotation`.
    pub fn rotated_level_crossings(&self, rotation: f64, c: f64, max_frequency: f64) -> Result<Crossings, LtiError> {
        if !(max_frequency.is_finite() && max_frequency > 0.0) {
            return Err(LtiError::InvalidFrequency { field: "max_frequency", value: max_frequency });
        }
        if !c.is_finite() {
            return Err(LtiError::InvalidFrequency { field: "level", value: c });
        }
        if !rotation.is_finite() {
            return Err(LtiError::InvalidFrequency { field: "rotation", value: rotation });
        }
        let rotation = rotation.rem_euclid(2.0 * std::f64::consts::PI);
        if let Some(f) = self.factors() {
            let (zeros, poles, gain) = (f.zeros().to_vec(), f.poles().to_vec(), f.gain());
            return self.level_crossings_factored(&zeros, &poles, gain, rotation, c, max_frequency);
        }
        if self.is_rational() {
            let mut r = self.level_crossings_rational(rotation, c, max_frequency)?;
            if !r.degenerate && self.order() > 6 {
                // High order: the crossing polynomial (degree about 2n) can lose roots whose
                // conditioning is poor — seen for 30 poles spread over eight decades, where
                // the lowest crossings were missed. Every polynomial root has been polished on
                // G itself; a scan of the directly evaluated condition on a fine logarithmic
                // grid from well below the slowest pole adds what the polynomial lost.
                let mut all = r.crossings;
                all.extend(self.level_crossings_log_scan(rotation, c, max_frequency)?);
                r.crossings = dedupe(all);
            }
            return Ok(r);
        }
        // Dead time, given by coefficients: the computed roots as factors when they are
        // accurate to rounding, else a scan.
        let (zeros, poles) = (self.zeros()?, self.poles()?);
        if self.zero_relative_error()? <= ROOTS_AS_FACTORS && self.pole_relative_error()? <= ROOTS_AS_FACTORS {
            let gain = self.num().leading();
            return self.level_crossings_factored(&zeros, &poles, gain, rotation, c, max_frequency);
        }
        self.level_crossings_scan(rotation, c, max_frequency)
    }

    /// The crossing condition scaled to the size of its terms,
    /// $h(\omega) = (\operatorname{Im}(e^{j\alpha}G(j\omega)) - c)/\max(|G(j\omega)|, |c|)$.
    /// NaN where $G(j\omega)$ has underflowed (its sign then means nothing).
    fn crossing_residual(&self, rot: Complex64, c: f64, w: f64) -> f64 {
        let g = self.freq(w);
        let scale = g.norm().max(c.abs());
        if !(scale > 1e-250) {
            return f64::NAN;
        }
        ((rot * g).im - c) / scale
    }

    /// From the factors (given, or computed roots of a plant with dead time).
    fn level_crossings_factored(
        &self,
        zeros: &[Complex64],
        poles: &[Complex64],
        gain: f64,
        rotation: f64,
        c: f64,
        wmax: f64,
    ) -> Result<Crossings, LtiError> {
        let w0 = self.characteristic_frequency();
        let plant = Plant { zeros, poles, gain, delay: self.delay(), omega0: w0 };
        let problem = PhaseProblem::new(&plant, rotation, c);
        if c == 0.0 {
            if let Some(phi) = problem.constant_phase() {
                let k = (phi / std::f64::consts::PI).round();
                let degenerate = (phi - k * std::f64::consts::PI).abs() <= 1e-9;
                return Ok(Crossings { crossings: Vec::new(), degenerate });
            }
        }
        let e = exponent(w0);
        let sigmas = problem.solve(ldexp(wmax, -e), wmax)?;
        let mut out = Vec::with_capacity(sigmas.len());
        for s in sigmas {
            let w = ldexp(s, e);
            if !(w > 0.0 && w <= wmax) {
                continue;
            }
            let g = self.freq(w);
            if g.re.is_finite() && g.im.is_finite() && g.norm() >= f64::MIN_POSITIVE {
                out.push(Crossing { frequency: w, g });
            }
        }
        Ok(Crossings { crossings: out, degenerate: false })
    }

    /// Secant polish of a crossing on the directly evaluated $h$; `None` when it does not
    /// converge to a true zero (a lost or spurious polynomial root).
    fn polish_crossing(&self, rot: Complex64, c: f64, w0: f64) -> Option<f64> {
        let h = |w: f64| self.crossing_residual(rot, c, w);
        let (mut a, mut b) = (w0 * (1.0 - 1e-7), w0);
        let (mut ha, mut hb) = (h(a), h(b));
        for _ in 0..30 {
            if hb == 0.0 || (b - a).abs() <= 4.0 * f64::EPSILON * b.abs() {
                break;
            }
            if hb == ha {
                break;
            }
            let next = b - hb * (b - a) / (hb - ha);
            if !(next.is_finite() && next > 0.0) || (next - w0).abs() > 0.01 * w0 {
                return None;
            }
            (a, ha) = (b, hb);
            b = next;
            hb = h(b);
        }
        (hb.abs() <= 1e-9).then_some(b)
    }

    /// Sign changes of $h$ on a logarithmic grid (200 points per decade from $10^{-3}$ of the
    /// smallest non-zero pole or zero magnitude), each located to the last bits.
    fn level_crossings_log_scan(&self, rotation: f64, c: f64, wmax: f64) -> Result<Vec<Crossing>, LtiError> {
        let rot = Complex64::from_polar(1.0, rotation);
        let small = self.lowest_frequency_scale()?.unwrap_or(f64::INFINITY);
        let lo = (1e-3 * small).min(1e-7 * wmax);
        if !(lo > 0.0 && lo < wmax) {
            return Ok(Vec::new());
        }
        let decades = (wmax / lo).log10();
        let n = ((200.0 * decades).ceil() as usize).clamp(200, 20_000);
        let h = |w: f64| self.crossing_residual(rot, c, w);
        let mut out = Vec::new();
        let mut prev = (lo, h(lo));
        for k in 1..=n {
            let w = lo * (wmax / lo).powf(k as f64 / n as f64);
            let hw = h(w);
            if prev.1.is_finite() && hw.is_finite() && prev.1 != 0.0 && hw != 0.0 && prev.1.signum() != hw.signum() {
                let r = locate(&h, prev.0, w, prev.1, hw);
                let d = self.den().eval_complex(Complex64::new(0.0, r));
                // A sign change through a pole on the axis (h jumps) is not a crossing.
                if h(r).abs() <= 1e-6 && d.norm() > 1e-9 * self.den().abs_scale(r) {
                    out.push(Crossing { frequency: r, g: self.freq(r) });
                }
            } else if hw == 0.0 && self.freq(w).norm() > 0.0 {
                out.push(Crossing { frequency: w, g: self.freq(w) });
            }
            prev = (w, hw);
        }
        Ok(out)
    }

    fn level_crossings_rational(&self, rotation: f64, level: f64, wmax: f64) -> Result<Crossings, LtiError> {
        // The non-dimensional problem: G(j w0 sigma) = 2^(en - ed) nh(j sigma) / dh(j sigma),
        // both scaled polynomials with largest coefficient in [1, 2).
        let e = exponent(self.characteristic_frequency());
        let (nh, en) = self.num().rescaled(e);
        let (dh, ed) = self.den().rescaled(e);
        if nh.is_zero() {
            return Ok(Crossings { crossings: Vec::new(), degenerate: level == 0.0 });
        }
        let c = ldexp(level, ed - en);
        if !c.is_finite() {
            return Err(LtiError::InvalidFrequency { field: "level", value: level });
        }
        let (ca, sa) = if rotation == 0.0 { (1.0, 0.0) } else { (rotation.cos(), rotation.sin()) };
        let (nr, ni) = nh.split_imaginary_axis();
        let (dr, di) = dh.split_imaginary_axis();
        let mag = dr.mul(&dr).add(&di.mul(&di));
        let q = ni.mul(&dr).sub(&nr.mul(&di));
        let pr = nr.mul(&dr).add(&ni.mul(&di));
        let p = q.scale(ca).add(&pr.scale(sa)).sub(&mag.scale(c));
        // Coefficient-wise size of the terms that were combined: a coefficient below their
        // rounding level is zero.
        let (anr, ani, adr, adi) = (nr.abs(), ni.abs(), dr.abs(), di.abs());
        let size = ani
            .mul(&adr)
            .add(&anr.mul(&adi))
            .scale(ca.abs())
            .add(&anr.mul(&adr).add(&ani.mul(&adi)).scale(sa.abs()))
            .add(&adr.mul(&adr).add(&adi.mul(&adi)).scale(c.abs()));
        let tol = (4.0 * self.order() as f64 + 8.0) * f64::EPSILON;
        let cleaned = Poly::from_ascending(
            p.coeffs()
                .iter()
                .enumerate()
                .map(|(k, &v)| {
                    let sk = size.coeffs().get(k).copied().unwrap_or(0.0);
                    if v.abs() <= tol * sk {
                        0.0
                    } else {
                        v
                    }
                })
                .collect(),
        );
        if cleaned.is_zero() {
            return Ok(Crossings { crossings: Vec::new(), degenerate: true });
        }
        let mut sigmas = Vec::new();
        if c == 0.0 && sa == 0.0 {
            // P(sigma) = sigma Q(sigma^2).
            let q = Poly::from_ascending(cleaned.coeffs().iter().skip(1).step_by(2).copied().collect());
            for x in positive_real_roots(&q)? {
                sigmas.push(x.sqrt());
            }
        } else {
            sigmas = positive_real_roots(&cleaned)?;
        }
        let rot = Complex64::new(ca, sa);
        let mut out = Vec::new();
        for s in sigmas {
            let w = ldexp(s, e);
            if !(w > 0.0 && w <= wmax) {
                continue;
            }
            let d = dh.eval_complex(Complex64::new(0.0, s));
            if d.norm() <= 1e-9 * dh.abs_scale(s) || !d.norm().is_finite() {
                continue; // a pole on the imaginary axis, not a crossing
            }
            // Polish on G itself; a root that does not converge to a true crossing is dropped
            // (for high orders the scan in `rotated_level_crossings` stands behind this).
            let Some(w) = self.polish_crossing(rot, level, w) else { continue };
            let g = self.freq(w);
            if g.re.is_finite() && g.im.is_finite() {
                out.push(Crossing { frequency: w, g });
            }
        }
        Ok(Crossings { crossings: dedupe(out), degenerate: false })
    }

    fn level_crossings_scan(&self, rotation: f64, c: f64, wmax: f64) -> Result<Crossings, LtiError> {
        let t = self.delay();
        let rot = Complex64::from_polar(1.0, rotation);
        let step = std::f64::consts::PI / (16.0 * t);
        let estimate = wmax * t / std::f64::consts::PI;
        if estimate > MAX_CROSSINGS as f64 {
            return Err(LtiError::TooManyCrossings { max_frequency: wmax, estimate, limit: MAX_CROSSINGS });
        }
        let small = self.lowest_frequency_scale()?.unwrap_or(1.0 / t);
        let lo = (1e-3 * small).min(1e-7 * wmax);
        let decades = (wmax / lo).log10();
        let n = ((200.0 * decades).ceil() as usize).clamp(200, 20_000);
        let mut grid: Vec<f64> = (0..=n).map(|k| lo * (wmax / lo).powf(k as f64 / n as f64)).collect();
        let count = (wmax / step).floor() as usize;
        grid.extend((1..=count).map(|k| k as f64 * step));
        for r in self.poles()?.iter().chain(self.zeros()?.iter()) {
            if r.im > 0.0 {
                for f in [-4.0, -2.0, -1.0, -0.5, -0.25, 0.0, 0.25, 0.5, 1.0, 2.0, 4.0] {
                    grid.push(r.im + f * r.re.abs());
                }
            }
        }
        grid.retain(|w| *w >= lo && *w <= wmax);
        grid.sort_by(f64::total_cmp);
        grid.dedup();
        let h = |w: f64| self.crossing_residual(rot, c, w);
        let mut out = Vec::new();
        let mut prev = (grid[0], h(grid[0]));
        for &w in &grid[1..] {
            let hw = h(w);
            if hw == 0.0 {
                out.push(w);
            } else if prev.1.is_finite() && hw.is_finite() && prev.1 != 0.0 && prev.1.signum() != hw.signum() {
                out.push(locate(&h, prev.0, w, prev.1, hw));
            }
            prev = (w, hw);
        }
        let crossings = out
            .into_iter()
            .filter_map(|w| {
                let g = self.freq(w);
                (g.re.is_finite() && h(w).abs() <= 1e-8).then_some(Crossing { frequency: w, g })
            })
            .collect();
        Ok(Crossings { crossings: dedupe(crossings), degenerate: false })
    }
}

/// Positive real roots of a real polynomial, polished by real Newton steps, ascending.
fn positive_real_roots(q: &Poly) -> Result<Vec<f64>, LtiError> {
    let dq = q.derivative();
    let mut out = Vec::new();
    for z in q.roots()? {
        if z.im.abs() > 1e-7 * z.norm() {
            continue;
        }
        let mut x = z.re;
        for _ in 0..8 {
            let d = dq.eval(x);
            if d == 0.0 {
                break;
            }
            let next = x - q.eval(x) / d;
            if !(q.eval(next).abs() < q.eval(x).abs()) {
                break;
            }
            x = next;
        }
        // A tangential (double) root arrives as a near-real complex pair: keep it only if the
        // polynomial really vanishes there.
        if z.im != 0.0 && q.eval(x).abs() > 1e-10 * q.abs_scale(x.abs()) {
            continue;
        }
        if x > 0.0 {
            out.push(x);
        }
    }
    out.sort_by(f64::total_cmp);
    Ok(out)
}

fn dedupe(mut v: Vec<Crossing>) -> Vec<Crossing> {
    v.sort_by(|a, b| a.frequency.total_cmp(&b.frequency));
    v.dedup_by(|b, a| (b.frequency - a.frequency).abs() <= 1e-9 * a.frequency);
    v
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    fn crossover(g: &Tf) -> Vec<Crossing> {
        g.phase_crossovers(g.default_max_frequency().unwrap()).unwrap()
    }

    #[test]
    fn example3_plant_crosses_at_sqrt2() {
        let g = Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
        let pc = crossover(&g);
        assert_eq!(pc.len(), 1);
        assert_abs_diff_eq!(pc[0].frequency, 2f64.sqrt(), epsilon = 1e-12);
        assert_abs_diff_eq!(pc[0].g.re, -2.0, epsilon = 1e-12);
    }

    #[test]
    fn problem5_plant_crosses_at_sqrt10() {
        let g = Tf::new(&[10.0], &[1.0, 7.0, 10.0, 0.0]).unwrap();
        let pc = crossover(&g);
        assert_eq!(pc.len(), 1);
        assert_abs_diff_eq!(pc[0].frequency, 10f64.sqrt(), epsilon = 1e-12);
        assert_abs_diff_eq!(pc[0].g.re, -(1.0 / 7.0), epsilon = 1e-13);
    }

    #[test]
    fn delay_plant_crossings() {
        // e^{-s}/(s+1): reference values from a 50-digit solve of w + atan(w) = k*pi.
        let g = Tf::new(&[1.0], &[1.0, 1.0]).unwrap().with_delay(1.0).unwrap();
        let all = g.real_axis_crossings(g.default_max_frequency().unwrap()).unwrap();
        let pc = all.negative_real();
        assert_abs_diff_eq!(pc[0].frequency, 2.028_757_838_110_434, epsilon = 1e-9);
        assert_abs_diff_eq!(pc[0].g.re, -0.442_121, epsilon = 1e-6);
        assert_abs_diff_eq!(pc[1].frequency, 7.978_665_712_413_241, epsilon = 1e-9);
        assert_abs_diff_eq!(pc[1].g.re, -0.124_361, epsilon = 1e-6);
        let positive: Vec<_> = all.crossings.iter().filter(|c| c.g.re > 0.0).collect();
        assert_abs_diff_eq!(positive[0].frequency, 4.913_180_439_434_884, epsilon = 1e-9);
        assert_abs_diff_eq!(positive[0].g.re, 0.199_445, epsilon = 1e-6);
        // Interleaved: negative, positive, negative.
        assert!(pc[0].frequency < positive[0].frequency && positive[0].frequency < pc[1].frequency);
    }

    #[test]
    fn double_integrator_is_degenerate() {
        let g = Tf::new(&[1.0], &[1.0, 0.0, 0.0]).unwrap();
        let c = g.real_axis_crossings(100.0).unwrap();
        assert!(c.degenerate);
        assert!(c.crossings.is_empty());
    }

    #[test]
    fn poles_on_the_axis_are_not_crossings() {
        // 1/(s (s^2 + 1)): Im G = -1/(w (1 - w^2)) never vanishes.
        let g = Tf::new(&[1.0], &[1.0, 0.0, 1.0, 0.0]).unwrap();
        let c = g.real_axis_crossings(100.0).unwrap();
        assert!(!c.degenerate);
        assert!(c.crossings.is_empty(), "{:?}", c.crossings);
    }

    #[test]
    fn level_crossing_of_example4() {
        // Im G(jw) = -pi h/(4M) for G = 6/(s(s+1)(s+2)), h = 0.2: w = 1.241777 (chapter, Example 4).
        let g = Tf::new(&[6.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
        let level = -std::f64::consts::PI * 0.2 / 4.0;
        let c = g.level_crossings(level, 100.0).unwrap();
        assert_eq!(c.crossings.len(), 1);
        let x = c.crossings[0];
        assert_abs_diff_eq!(x.frequency, 1.241_777, epsilon = 1e-6);
        assert_abs_diff_eq!(x.g.im, level, epsilon = 1e-14);
    }
}
