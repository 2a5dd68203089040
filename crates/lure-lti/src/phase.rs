//! Crossings of $\operatorname{Im}\big(e^{j\alpha}G(j\omega)\big) = c$ for a plant in factored
//! form $G(s) = k\prod(s - z_i)/\prod(s - p_i)\\,e^{-sT}$, by a certified subdivision of the
//! frequency axis.
//!
//! # Method
//! In the non-dimensional frequency $\sigma = \omega/\omega_0$ each root $r = a + jb$ (scaled)
//! contributes to the phase $\varphi(\sigma) = \alpha + \arg k + \sum \arg(j\sigma - \hat z_i) -
//! \sum \arg(j\sigma - \hat p_i) - \hat T\sigma$ the term $\pm\theta_r$,
//! $\theta_r(\sigma) = \arctan\frac{\sigma - b}{-a}\ (+\pi \text{ if } a > 0)$, which is monotone
//! in $\sigma$, and to $\ln|G|$ the term $\pm\ln|j\sigma - r|$, monotone on either side of $b$.
//! Their derivatives $\theta_r' = -a/(a^2 + (\sigma-b)^2)$ are monotone on either side of $b$,
//! and those of $\ln|j\sigma - r|$ on each side of $b$ and of $b \pm |a|$. Cutting the axis at
//! these points, a sum of monotone terms is enclosed on $[x, y]$ by the sums of its increasing
//! terms and of its decreasing terms taken at the two ends, which gives rigorous (up to a
//! rounding margin) enclosures of $\varphi$, $\varphi'$, $\ln|G|$ and its derivative.
//!
//! For $c = 0$, $\operatorname{Im}(e^{j\alpha}G) = 0 \iff \varphi \equiv 0 \pmod \pi$. An
//! interval whose phase enclosure holds no multiple of $\pi$ has no crossing; one whose
//! derivative enclosure excludes 0 is monotone and has one crossing for each multiple of $\pi$
//! between its end values, located by bracketing; any other is bisected (in $\log\sigma$).
//! For $c \ne 0$ the same is done with $f = e^{\ln|G| - \ln|c|}\sin\varphi - \operatorname{sgn} c$
//! and $f'/|G| \cdot |c| = (\ln|G|)'\sin\varphi + \varphi'\cos\varphi$ in interval arithmetic
//! (Moore, *Interval Analysis*, 1966). Intervals that can be neither excluded nor certified
//! shrink to rounding level only at tangencies, which are reported when the function vanishes
//! there to rounding. Every loop is bounded.
//!
//! Roots on the imaginary axis ($a = 0$) make $\varphi$ jump by $\pi$; the axis is cut there
//! and a relative $10^{-12}$ around them is left out (a pole there is not a crossing).

use crate::error::LtiError;
use num_complex::Complex64;
use std::f64::consts::PI;

/// The most crossings listed by one search.
pub(crate) const MAX_CROSSINGS: usize = 200_000;

/// The most intervals examined by one search.
const MAX_INTERVALS: usize = 4_000_000;

/// A root off the imaginary axis, scaled, with the sign of its exponent ($+1$ zero, $-1$ pole).
#[derive(Debug, Clone, Copy)]
struct Term {
    a: f64,
    b: f64,
    s: f64,
}

/// One crossing problem in the non-dimensional frequency.
#[derive(Debug, Clone)]
pub(crate) struct PhaseProblem {
    terms: Vec<Term>,
    /// Roots on the imaginary axis: (imaginary part, sign).
    axis: Vec<(f64, f64)>,
    tau: f64,
    offset: f64,
    log_gain: f64,
    level_sign: f64,
    /// ln|G| near 0 ~ log_k0 - m ln sigma: (m, log_k0), for the lower end of the search.
    low: (i64, f64),
}

/// Sums at one frequency (see the module documentation): the phase split into its increasing
/// and decreasing terms, its derivative into terms increasing and decreasing on the piece, and
/// the same for $\ln|G|$ and its derivative; and the magnitudes for the rounding margins.
#[derive(Debug, Clone, Copy, Default)]
struct Eval {
    inc: f64,
    dec: f64,
    dup: f64,
    ddn: f64,
    lup: f64,
    ldn: f64,
    pup: f64,
    pdn: f64,
    mag_phi: f64,
    mag_d: f64,
    mag_l: f64,
    mag_p: f64,
}

impl Eval {
    fn phase(&self) -> f64 {
        self.inc + self.dec
    }
    fn level(&self, sign: f64) -> f64 {
        let l = (self.lup + self.ldn).clamp(-700.0, 700.0);
        l.exp() * self.phase().sin() - sign
    }
}

/// Input of [`PhaseProblem::new`]: the factored plant in physical units.
pub(crate) struct Plant<'a> {
    pub zeros: &'a [Complex64],
    pub poles: &'a [Complex64],
    pub gain: f64,
    pub delay: f64,
    /// $\omega_0$, a power of two.
    pub omega0: f64,
}

impl PhaseProblem {
    /// The problem $\operatorname{Im}(e^{j\alpha}G(j\omega_0\sigma)) = c$.
    pub(crate) fn new(p: &Plant<'_>, rotation: f64, level: f64) -> Self {
        let inv = 1.0 / p.omega0; // exact: omega0 is a power of two
        let mut zeros: Vec<Complex64> = p.zeros.iter().map(|z| z * inv).collect();
        let mut poles: Vec<Complex64> = p.poles.iter().map(|z| z * inv).collect();
        // Exact pole-zero cancellations contribute nothing.
        let mut i = 0;
        while i < zeros.len() {
            if let Some(j) = poles.iter().position(|q| *q == zeros[i]) {
                poles.swap_remove(j);
                zeros.swap_remove(i);
            } else {
                i += 1;
            }
        }
        let mut terms = Vec::new();
        let mut axis = Vec::new();
        let (mut m_low, mut log_k0) = (0i64, p.gain.abs().ln());
        for (list, s) in [(&zeros, 1.0), (&poles, -1.0)] {
            for r in list.iter() {
                if r.re == 0.0 {
                    axis.push((r.im, s));
                } else {
                    terms.push(Term { a: r.re, b: r.im, s });
                }
                if r.norm() == 0.0 {
                    m_low -= s as i64;
                } else {
                    log_k0 += s * r.norm().ln();
                }
            }
        }
        let degree_gap = p.zeros.len() as f64 - p.poles.len() as f64;
        let log_gain =
            p.gain.abs().ln() + degree_gap * p.omega0.ln() - if level != 0.0 { level.abs().ln() } else { 0.0 };
        let offset = rotation + if p.gain < 0.0 { PI } else { 0.0 };
        PhaseProblem {
            terms,
            axis,
            tau: p.delay * p.omega0,
            offset,
            log_gain,
            level_sign: if level == 0.0 { 0.0 } else { level.signum() },
            low: (m_low, log_k0 + degree_gap * p.omega0.ln() - if level != 0.0 { level.abs().ln() } else { 0.0 }),
        }
    }

    /// Whether the phase is constant (no root off the axis and no delay): then $\operatorname{Im}
    /// (e^{j\alpha}G) \equiv 0$ when the constant is a multiple of $\pi$, and has no isolated
    /// zeros.
    pub(crate) fn constant_phase(&self) -> Option<f64> {
        if !self.terms.is_empty() || self.tau != 0.0 {
            return None;
        }
        // Phase just above 0 (any sigma between 0 and the smallest positive axis root).
        let lowest = self.axis.iter().map(|(b, _)| *b).filter(|b| *b > 0.0).fold(f64::INFINITY, f64::min);
        let probe = if lowest.is_finite() { 0.5 * lowest } else { 1.0 };
        Some(self.eval(probe, probe).phase())
    }

    fn eval(&self, sigma: f64, mid: f64) -> Eval {
        let mut e = Eval { dec: self.offset, mag_phi: self.offset.abs(), lup: self.log_gain, ..Default::default() };
        e.mag_l = self.log_gain.abs();
        for t in &self.terms {
            let x = sigma - t.b;
            let theta = (x / -t.a).atan() + if t.a > 0.0 { PI } else { 0.0 };
            let c = t.s * theta;
            let rising = t.s * -t.a > 0.0;
            if rising {
                e.inc += c;
            } else {
                e.dec += c;
            }
            e.mag_phi += c.abs();
            let h = t.a.hypot(x);
            let d = t.s * (-t.a / h) / h;
            if rising == (mid < t.b) {
                e.dup += d;
            } else {
                e.ddn += d;
            }
            e.mag_d += d.abs();
            let l = t.s * h.ln();
            if t.s * (mid - t.b) > 0.0 {
                e.lup += l;
            } else {
                e.ldn += l;
            }
            e.mag_l += l.abs();
            let pl = t.s * (x / h) / h;
            let w = mid - t.b;
            if t.s * (t.a * t.a - w * w) > 0.0 {
                e.pup += pl;
            } else {
                e.pdn += pl;
            }
            e.mag_p += pl.abs();
        }
        for &(b, s) in &self.axis {
            let side = if mid > b { 1.0 } else { -1.0 };
            let c = s * side * PI / 2.0;
            e.dec += c;
            e.mag_phi += c.abs();
            let x = sigma - b;
            let l = s * x.abs().ln();
            if s * (mid - b) > 0.0 {
                e.lup += l;
            } else {
                e.ldn += l;
            }
            e.mag_l += l.abs();
            let pl = s / x;
            if s < 0.0 {
                e.pup += pl;
            } else {
                e.pdn += pl;
            }
            e.mag_p += pl.abs();
        }
        if self.tau != 0.0 {
            e.dec -= self.tau * sigma;
            e.mag_phi += self.tau * sigma;
            e.dup -= self.tau;
            e.mag_d += self.tau;
        }
        e
    }

    fn margin(&self, m: f64) -> f64 {
        16.0 * (self.terms.len() + self.axis.len() + 3) as f64 * f64::EPSILON * m
    }

    /// The smallest non-zero scaled root magnitude (and $1/\hat T$), or 1.
    fn lowest_scale(&self) -> f64 {
        let mut m = f64::INFINITY;
        for t in &self.terms {
            m = m.min(t.a.hypot(t.b));
        }
        for (b, _) in &self.axis {
            if *b != 0.0 {
                m = m.min(b.abs());
            }
        }
        if self.tau > 0.0 {
            m = m.min(1.0 / self.tau);
        }
        if m.is_finite() {
            m
        } else {
            1.0
        }
    }

    /// The lower end of the search: $10^{-9}$ of the smallest scale, and for $c \ne 0$ below
    /// where $|G| \approx K_0\sigma^{-m}$ reaches $|c|$.
    fn lower_end(&self, hi: f64) -> f64 {
        let base = self.lowest_scale();
        let mut lo = 1e-9 * base;
        if self.level_sign != 0.0 {
            let (m, lk) = self.low;
            let n = (self.terms.len() + self.axis.len() + 1) as f64;
            if m > 0 {
                for q in 1..=m {
                    lo = lo.min(1e-9 * (lk / q as f64).exp());
                }
            }
            lo = lo.min(1e-9 * base * (-lk).exp().min(1.0) / n);
        }
        lo.min(1e-6 * hi).max(f64::MIN_POSITIVE)
    }

    /// The pieces of $[\sigma_{lo}, \sigma_{hi}]$ between consecutive cut points.
    fn pieces(&self, lo: f64, hi: f64) -> Vec<(f64, f64)> {
        let mut cuts: Vec<(f64, bool)> = vec![(lo, false), (hi, false)];
        for t in &self.terms {
            cuts.push((t.b, false));
            if self.level_sign != 0.0 {
                cuts.push((t.b - t.a.abs(), false));
                cuts.push((t.b + t.a.abs(), false));
            }
        }
        for (b, _) in &self.axis {
            cuts.push((*b, true));
        }
        cuts.retain(|(v, axis)| *v >= lo && *v <= hi && (*v > lo && *v < hi || !axis));
        cuts.sort_by(|a, b| a.0.total_cmp(&b.0).then(b.1.cmp(&a.1)));
        cuts.dedup_by(|b, a| {
            if a.0 == b.0 {
                a.1 |= b.1;
                true
            } else {
                false
            }
        });
        let gap = 1e-12;
        let mut out = Vec::new();
        for w in cuts.windows(2) {
            let (mut x, mut y) = (w[0].0, w[1].0);
            if w[0].1 {
                x *= 1.0 + gap;
            }
            if w[1].1 {
                y *= 1.0 - gap;
            }
            if x < y {
                out.push((x, y));
            }
        }
        out
    }

    /// Every $\sigma \in [\sigma_{lo}, \sigma_{hi}]$ where the crossing condition holds,
    /// ascending (tangencies included once).
    pub(crate) fn solve(&self, hi: f64, max_frequency: f64) -> Result<Vec<f64>, LtiError> {
        let lo = self.lower_end(hi);
        if self.level_sign == 0.0 && self.tau > 0.0 {
            let estimate = self.tau * hi / PI;
            if estimate > MAX_CROSSINGS as f64 {
                return Err(LtiError::TooManyCrossings { max_frequency, estimate, limit: MAX_CROSSINGS });
            }
        }
        let mut roots = Vec::new();
        let mut budget = MAX_INTERVALS;
        for (x, y) in self.pieces(lo, hi) {
            if self.level_sign == 0.0 {
                self.solve_phase(x, y, &mut roots, &mut budget)?;
            } else {
                self.solve_level(x, y, &mut roots, &mut budget)?;
            }
            if budget == 0 {
                return Err(LtiError::CrossingSearchExhausted { max_frequency });
            }
            if roots.len() > MAX_CROSSINGS {
                return Err(LtiError::TooManyCrossings {
                    max_frequency,
                    estimate: roots.len() as f64,
                    limit: MAX_CROSSINGS,
                });
            }
        }
        roots.sort_by(f64::total_cmp);
        roots.dedup_by(|b, a| (*b - *a).abs() <= 1e-12 * a.abs());
        Ok(roots)
    }

    fn solve_phase(&self, lo: f64, hi: f64, roots: &mut Vec<f64>, budget: &mut usize) -> Result<(), LtiError> {
        let mid = lo * (hi / lo).sqrt();
        let ev = |s: f64| self.eval(s, mid);
        let mut stack = vec![(lo, ev(lo), hi, ev(hi))];
        while let Some((x, ex, y, ey)) = stack.pop() {
            if *budget == 0 || roots.len() > MAX_CROSSINGS {
                return Ok(());
            }
            *budget -= 1;
            let eta = self.margin(ex.mag_phi.max(ey.mag_phi));
            let (plo, phi) = (ex.inc + ey.dec - eta, ey.inc + ex.dec + eta);
            let (kmin, kmax) = ((plo / PI).ceil(), (phi / PI).floor());
            if kmin > kmax {
                continue;
            }
            let etad = self.margin(ex.mag_d.max(ey.mag_d));
            let (dlo, dhi) = (ex.dup + ey.ddn - etad, ey.dup + ex.ddn + etad);
            let (fx, fy) = (ex.phase(), ey.phase());
            let tiny = !(y - x > 8.0 * f64::EPSILON * y);
            if dlo > 0.0 || dhi < 0.0 {
                let (u, v) = (fx.min(fy), fx.max(fy));
                let (k0, k1) = ((u / PI).ceil(), (v / PI).floor());
                if k1 - k0 < 2.0 || tiny {
                    let mut k = k0;
                    while k <= k1 {
                        let target = k * PI;
                        let f = |s: f64| ev(s).phase() - target;
                        roots.push(locate(&f, x, y, fx - target, fy - target));
                        k += 1.0;
                    }
                    continue;
                }
            } else if tiny {
                let m = 0.5 * (x + y);
                let fm = ev(m).phase();
                let k = (fm / PI).round();
                if (fm - k * PI).abs() <= eta {
                    roots.push(m);
                }
                continue;
            }
            let m = x * (y / x).sqrt();
            let m = if m > x && m < y { m } else { 0.5 * (x + y) };
            if !(m > x && m < y) {
                continue;
            }
            let em = ev(m);
            stack.push((m, em, y, ey));
            stack.push((x, ex, m, em));
        }
        Ok(())
    }

    fn solve_level(&self, lo: f64, hi: f64, roots: &mut Vec<f64>, budget: &mut usize) -> Result<(), LtiError> {
        let mid = lo * (hi / lo).sqrt();
        let sign = self.level_sign;
        let ev = |s: f64| self.eval(s, mid);
        let mut stack = vec![(lo, ev(lo), hi, ev(hi))];
        while let Some((x, ex, y, ey)) = stack.pop() {
            if *budget == 0 || roots.len() > MAX_CROSSINGS {
                return Ok(());
            }
            *budget -= 1;
            let eta = self.margin(ex.mag_phi.max(ey.mag_phi));
            let etal = self.margin(ex.mag_l.max(ey.mag_l));
            let phase = (ex.inc + ey.dec - eta, ey.inc + ex.dec + eta);
            let logm = (ex.lup + ey.ldn - etal, ey.lup + ex.ldn + etal);
            let mag = (logm.0.clamp(-700.0, 700.0).exp(), logm.1.clamp(-700.0, 700.0).exp());
            let (slo, shi) = isin(phase);
            let prod = imul(mag, (slo, shi));
            let tol = 4.0 * (eta + etal) * mag.1;
            if prod.0 - sign - tol > 0.0 || prod.1 - sign + tol < 0.0 {
                continue;
            }
            let (fx, fy) = (ex.level(sign), ey.level(sign));
            let etad = self.margin(ex.mag_d.max(ey.mag_d));
            let etap = self.margin(ex.mag_p.max(ey.mag_p));
            let dphi = (ex.dup + ey.ddn - etad, ey.dup + ex.ddn + etad);
            let dl = (ex.pup + ey.pdn - etap, ey.pup + ex.pdn + etap);
            let g = iadd(imul(dl, (slo, shi)), imul(dphi, icos(phase)));
            let tiny = !(y - x > 8.0 * f64::EPSILON * y);
            if g.0 > 0.0 || g.1 < 0.0 {
                if fx == 0.0 || fy == 0.0 || fx.signum() != fy.signum() {
                    let f = |s: f64| ev(s).level(sign);
                    roots.push(locate(&f, x, y, fx, fy));
                }
                continue;
            }
            if tiny {
                let m = 0.5 * (x + y);
                if ev(m).level(sign).abs() <= tol.max(1e-12) {
                    roots.push(m);
                }
                continue;
            }
            let m = x * (y / x).sqrt();
            let m = if m > x && m < y { m } else { 0.5 * (x + y) };
            if !(m > x && m < y) {
                continue;
            }
            let em = ev(m);
            stack.push((m, em, y, ey));
            stack.push((x, ex, m, em));
        }
        Ok(())
    }
}

/// A zero of `f` on $[x, y]$ where `fx`, `fy` have opposite signs (or one vanishes), by
/// lure-numerics' Brent root finder ([`lure_numerics::roots::brent`]) to the last place
/// (half-width $2\varepsilon|x|$ plus the smallest normal double, at most 300 evaluations); a
/// non-finite value of `f` inside the bracket ends the search at the bracket's midpoint.
pub(crate) fn locate(f: &dyn Fn(f64) -> f64, x: f64, y: f64, fx: f64, fy: f64) -> f64 {
    use lure_numerics::roots::{brent, Tolerance};
    let mut g = |t: f64| {
        let v = f(t);
        if v.is_finite() {
            v
        } else {
            f64::NAN
        }
    };
    match brent(&mut g, x, y, fx, fy, Tolerance::LAST_PLACE) {
        Ok(r) => r.x,
        Err(_) => 0.5 * (x + y),
    }
}

fn imul(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    let p = [a.0 * b.0, a.0 * b.1, a.1 * b.0, a.1 * b.1];
    (p.iter().copied().fold(f64::INFINITY, f64::min), p.iter().copied().fold(f64::NEG_INFINITY, f64::max))
}

fn iadd(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0 + b.0, a.1 + b.1)
}

/// An enclosure of $\sin$ over $[lo, hi]$.
fn isin((lo, hi): (f64, f64)) -> (f64, f64) {
    if !(hi - lo < 2.0 * PI) {
        return (-1.0, 1.0);
    }
    let (a, b) = (lo.sin(), hi.sin());
    let (mut mn, mut mx) = (a.min(b) - 1e-15, a.max(b) + 1e-15);
    let k = ((lo - PI / 2.0) / (2.0 * PI)).ceil();
    if PI / 2.0 + 2.0 * PI * k <= hi {
        mx = 1.0;
    }
    let k = ((lo + PI / 2.0) / (2.0 * PI)).ceil();
    if -PI / 2.0 + 2.0 * PI * k <= hi {
        mn = -1.0;
    }
    (mn.max(-1.0), mx.min(1.0))
}

/// An enclosure of $\cos$ over $[lo, hi]$.
fn icos((lo, hi): (f64, f64)) -> (f64, f64) {
    isin((lo + PI / 2.0, hi + PI / 2.0))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn interval_sine_contains_extrema() {
        // [0, 4] holds pi/2 (the maximum 1) but not 3 pi/2: the minimum is sin 4 = -0.7568...
        let (lo, hi) = isin((0.0, 4.0));
        assert!(hi == 1.0 && lo <= 4f64.sin() && lo > -0.757, "{lo} {hi}");
        let (lo, hi) = isin((-0.1, 0.1));
        assert!(lo <= (-0.1f64).sin() && hi >= 0.1f64.sin() && hi < 0.2);
        assert_eq!(isin((0.0, 7.0)), (-1.0, 1.0));
    }

    #[test]
    fn locate_converges_to_the_last_bits() {
        let f = |x: f64| x * x - 2.0;
        let r = locate(&f, 1.0, 2.0, -1.0, 2.0);
        assert_abs_diff_eq!(r, 2f64.sqrt(), epsilon = 4.0 * f64::EPSILON);
    }
}
