//! Frequencies where $G(j\omega)$ meets a horizontal line $\operatorname{Im} G = c$, in
//! particular the real axis ($c = 0$) and its negative half (the phase crossovers).
//!
//! # Method
//! For rational $G = N/D$ write $N(j\omega) = N_r + jN_i$ and $D(j\omega) = D_r + jD_i$ (real
//! polynomials in $\omega$). Then
//! $$\operatorname{Im} G(j\omega) = c \iff P_c(\omega) = N_iD_r - N_rD_i - c\,(D_r^2 + D_i^2) = 0,$$
//! a real polynomial whose positive roots are found exactly (companion eigenvalues, Newton
//! polish) rather than by scanning a grid. For $c = 0$, $P_0$ is odd, $P_0(\omega) = \omega\,Q(\omega^2)$,
//! and the roots are taken from $Q$ in $x = \omega^2$. Roots where $D(j\omega) = 0$ (poles on the
//! imaginary axis) are not crossings. When $P_c$ vanishes identically (for instance $G = 1/s^2$,
//! whose response is real at every frequency) the result is flagged as degenerate.
//!
//! With a dead time the condition is transcendental: a grid fine enough to see every
//! oscillation of $e^{-j\omega T}$ ($\Delta\omega \le \pi/(16T)$, plus a logarithmic grid for the
//! low frequencies) brackets each sign change of $\operatorname{Im} G - c$, and Brent's method
//! (from the `roots` crate, with an explicit iteration bound) locates it. Brackets around a pole
//! are rejected by checking the residual at the located point.

use crate::error::LtiError;
use crate::poly::Poly;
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

impl Tf {
    /// The default upper frequency for crossing searches: 100 times the largest magnitude of
    /// the poles, zeros and $1/T$, and at least 100 rad/s.
    ///
    /// # Errors
    /// As [`Tf::poles`].
    pub fn default_max_frequency(&self) -> Result<f64, LtiError> {
        Ok((100.0 * self.frequency_scale()?).max(100.0))
    }

    /// Every $\omega \in (0, \omega_{\max}]$ where $\operatorname{Im} G(j\omega) = 0$.
    ///
    /// # Errors
    /// An invalid `max_frequency`, or non-convergence of the root finder.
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
    /// An invalid `max_frequency` or level, or non-convergence of the root finder.
    pub fn level_crossings(&self, c: f64, max_frequency: f64) -> Result<Crossings, LtiError> {
        if !(max_frequency.is_finite() && max_frequency > 0.0) {
            return Err(LtiError::InvalidFrequency { field: "max_frequency", value: max_frequency });
        }
        if !c.is_finite() {
            return Err(LtiError::InvalidFrequency { field: "level", value: c });
        }
        if self.is_rational() {
            let mut r = self.level_crossings_rational(c, max_frequency)?;
            if !r.degenerate && self.order() > 6 {
                // High order: the crossing polynomial (degree about 2n) can lose roots whose
                // conditioning is poor — seen for 30 poles spread over eight decades, where
                // the lowest crossings were missed. Every polynomial root has been polished on
                // G itself; a scan of the directly evaluated Im G(jw) on a fine logarithmic
                // grid from well below the slowest pole adds what the polynomial lost.
                let mut all = r.crossings;
                all.extend(self.level_crossings_log_scan(c, max_frequency)?);
                r.crossings = dedupe(all);
            }
            Ok(r)
        } else {
            self.level_crossings_scan(c, max_frequency)
        }
    }

    /// $h(\omega) = (\operatorname{Im}G(j\omega) - c)/\max(|G(j\omega)|, |c|)$, the crossing
    /// condition scaled to the size of its terms.
    /// NaN where $G(j\omega)$ has underflowed (its sign then means nothing).
    fn crossing_residual(&self, c: f64, w: f64) -> f64 {
        let g = self.freq(w);
        let scale = g.norm().max(c.abs());
        if !(scale > 1e-250) {
            return f64::NAN;
        }
        (g.im - c) / scale
    }

    /// Secant polish of a crossing on the directly evaluated $h$; `None` when it does not
    /// converge to a true zero (a lost or spurious polynomial root).
    fn polish_crossing(&self, c: f64, w0: f64) -> Option<f64> {
        let h = |w: f64| self.crossing_residual(c, w);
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
    /// smallest non-zero pole or zero magnitude), each located by bisection to the last bits.
    fn level_crossings_log_scan(&self, c: f64, wmax: f64) -> Result<Vec<Crossing>, LtiError> {
        let mut small = f64::INFINITY;
        for p in self.poles()?.iter().chain(self.zeros()?.iter()) {
            if p.norm() > 0.0 {
                small = small.min(p.norm());
            }
        }
        let lo = (1e-3 * small).min(1e-7 * wmax);
        if !(lo > 0.0 && lo < wmax) {
            return Ok(Vec::new());
        }
        let decades = (wmax / lo).log10();
        let n = ((200.0 * decades).ceil() as usize).clamp(200, 20_000);
        let h = |w: f64| self.crossing_residual(c, w);
        let mut out = Vec::new();
        let mut prev = (lo, h(lo));
        for k in 1..=n {
            let w = lo * (wmax / lo).powf(k as f64 / n as f64);
            let hw = h(w);
            if prev.1.is_finite() && hw.is_finite() && prev.1 != 0.0 && hw != 0.0 && prev.1.signum() != hw.signum() {
                let r = bisect_root(&h, prev.0, w, prev.1);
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

    fn level_crossings_rational(&self, level: f64, wmax: f64) -> Result<Crossings, LtiError> {
        let c = level;
        // Scale numerator and denominator to unit largest coefficient (and the level with
        // them), so that the products below cannot overflow for extreme coefficients.
        let sn = self.num().coeffs().iter().map(|v| v.abs()).fold(0.0, f64::max);
        let sd = self.den().coeffs().iter().map(|v| v.abs()).fold(0.0, f64::max);
        if sn == 0.0 {
            return Ok(Crossings { crossings: Vec::new(), degenerate: c == 0.0 });
        }
        let c = c * sd / sn;
        if !c.is_finite() {
            return Err(LtiError::InvalidFrequency { field: "level", value: c });
        }
        let (nr, ni) = self.num().scale(1.0 / sn).split_imaginary_axis();
        let (dr, di) = self.den().scale(1.0 / sd).split_imaginary_axis();
        let mag = dr.mul(&dr).add(&di.mul(&di));
        let p = ni.mul(&dr).sub(&nr.mul(&di)).sub(&mag.scale(c));
        // Scale of the terms that were combined: a result below rounding level is zero.
        let scale = ni
            .mul(&dr)
            .coeffs()
            .iter()
            .chain(nr.mul(&di).coeffs())
            .map(|v| v.abs())
            .fold(0.0, f64::max)
            .max(c.abs() * mag.coeffs().iter().map(|v| v.abs()).fold(0.0, f64::max));
        let cleaned = Poly::from_ascending(
            p.coeffs().iter().map(|&v| if v.abs() <= 64.0 * f64::EPSILON * scale { 0.0 } else { v }).collect(),
        );
        if cleaned.is_zero() {
            return Ok(Crossings { crossings: Vec::new(), degenerate: true });
        }
        let mut freqs = Vec::new();
        if c == 0.0 {
            // P(w) = w Q(w^2).
            let q = Poly::from_ascending(cleaned.coeffs().iter().skip(1).step_by(2).copied().collect());
            for x in positive_real_roots(&q)? {
                freqs.push(x.sqrt());
            }
        } else {
            freqs = positive_real_roots(&cleaned)?;
        }
        let mut out = Vec::new();
        for w in freqs {
            if !(w > 0.0 && w <= wmax) {
                continue;
            }
            let s = Complex64::new(0.0, w);
            let d = self.den().eval_complex(s);
            if d.norm() <= 1e-9 * self.den().abs_scale(w) || !d.norm().is_finite() {
                continue; // a pole on the imaginary axis, not a crossing
            }
            // Polish on G itself; a root that does not converge to a true crossing is dropped
            // (for high orders the scan in `level_crossings` stands behind this).
            let Some(w) = self.polish_crossing(level, w) else { continue };
            let g = self.freq(w);
            if g.re.is_finite() && g.im.is_finite() {
                out.push(Crossing { frequency: w, g });
            }
        }
        Ok(Crossings { crossings: dedupe(out), degenerate: false })
    }

    fn level_crossings_scan(&self, c: f64, wmax: f64) -> Result<Crossings, LtiError> {
        let t = self.delay();
        let lo = wmax * 1e-7;
        let mut grid: Vec<f64> = (0..=4000).map(|k| lo * (wmax / lo).powf(k as f64 / 4000.0)).collect();
        let step = (std::f64::consts::PI / (16.0 * t)).max(wmax / 200_000.0);
        let mut w = step;
        while w < wmax {
            grid.push(w);
            w += step;
        }
        grid.sort_by(f64::total_cmp);
        grid.dedup();
        let f = |w: f64| self.freq(w).im - c;
        let mut out = Vec::new();
        let mut prev = (grid[0], f(grid[0]));
        for &w in &grid[1..] {
            let fw = f(w);
            if fw == 0.0 {
                out.push(w);
            } else if prev.1.is_finite() && fw.is_finite() && prev.1 != 0.0 && prev.1.signum() != fw.signum() {
                // Tolerance relative to w (an absolute 1e-15 is below the spacing of doubles
                // above w = 8 and made Brent report failure, silently losing the crossing);
                // bisection if Brent still fails.
                let mut conv = roots::SimpleConvergency { eps: 4.0 * f64::EPSILON * w.max(1e-300), max_iter: 200 };
                match roots::find_root_brent(prev.0, w, f, &mut conv) {
                    Ok(r) => out.push(r),
                    Err(_) => out.push(bisect_root(&f, prev.0, w, prev.1)),
                }
            }
            prev = (w, fw);
        }
        let crossings = out
            .into_iter()
            .filter_map(|w| {
                let g = self.freq(w);
                let resid = (g.im - c).abs();
                (g.re.is_finite() && resid <= 1e-8 * (1.0 + g.norm())).then_some(Crossing { frequency: w, g })
            })
            .collect();
        Ok(Crossings { crossings: dedupe(crossings), degenerate: false })
    }
}

/// Bisection of a sign change of `f` on $[a, b]$ ($f(a) = f_a$) to the last bits (at most 200
/// halvings); an exact zero met on the way is returned.
fn bisect_root(f: &dyn Fn(f64) -> f64, a: f64, b: f64, fa: f64) -> f64 {
    let (mut a, mut b, mut fa) = (a, b, fa);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        let fm = f(m);
        if fm == 0.0 {
            return m;
        }
        if fm.signum() == fa.signum() {
            (a, fa) = (m, fm);
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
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

    fn crossover(g: &Tf) -> Vec<Crossing> {
        g.phase_crossovers(g.default_max_frequency().unwrap()).unwrap()
    }

    #[test]
    fn example3_plant_crosses_at_sqrt2() {
        let g = Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
        let pc = crossover(&g);
        assert_eq!(pc.len(), 1);
        assert!((pc[0].frequency - 2f64.sqrt()).abs() < 1e-12);
        assert!((pc[0].g.re + 2.0).abs() < 1e-12);
    }

    #[test]
    fn problem5_plant_crosses_at_sqrt10() {
        let g = Tf::new(&[10.0], &[1.0, 7.0, 10.0, 0.0]).unwrap();
        let pc = crossover(&g);
        assert_eq!(pc.len(), 1);
        assert!((pc[0].frequency - 10f64.sqrt()).abs() < 1e-12);
        assert!((pc[0].g.re + 1.0 / 7.0).abs() < 1e-13);
    }

    #[test]
    fn delay_plant_crossings() {
        // e^{-s}/(s+1): reference values from a 50-digit solve of w + atan(w) = k*pi.
        let g = Tf::new(&[1.0], &[1.0, 1.0]).unwrap().with_delay(1.0).unwrap();
        let all = g.real_axis_crossings(g.default_max_frequency().unwrap()).unwrap();
        let pc = all.negative_real();
        assert!((pc[0].frequency - 2.028_757_838_110_434).abs() < 1e-9);
        assert!((pc[0].g.re + 0.442_121).abs() < 1e-6);
        assert!((pc[1].frequency - 7.978_665_712_413_241).abs() < 1e-9);
        assert!((pc[1].g.re + 0.124_361).abs() < 1e-6);
        let positive: Vec<_> = all.crossings.iter().filter(|c| c.g.re > 0.0).collect();
        assert!((positive[0].frequency - 4.913_180_439_434_884).abs() < 1e-9);
        assert!((positive[0].g.re - 0.199_445).abs() < 1e-6);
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
        assert!((x.frequency - 1.241_777).abs() < 1e-6);
        assert!((x.g.im - level).abs() < 1e-14);
    }
}
