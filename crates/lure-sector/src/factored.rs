//! Plants kept in factored form, $G(s) = g\prod_i (s - z_i)/\prod_k (s - p_k)$.
//!
//! A plant given by its poles is evaluated from them as given: a product of $n$ first-order
//! factors is accurate to a few units in the last place at every $s$, whereas the expanded
//! polynomial of, say, $(s+1)^{110}$ has coefficients up to $\binom{110}{55}\approx 10^{32}$ and
//! loses every digit of $D(j\omega)$ near $\omega = 1$ to cancellation. Hurwitz-ness of $G$ is read
//! off the pole list (no root finding), and the real-axis crossings of the Nyquist plot are
//! isolated from the phase
//! $$\varphi(\omega) = \arg g + \sum_i \theta_{z_i}(\omega) - \sum_k \theta_{p_k}(\omega),\qquad
//! \theta_c(\omega) = \arg(j\omega - c),$$
//! each $\theta_c$ continuous in $\omega$ except at $\omega = \operatorname{Im}c$ for $c$ on the
//! imaginary axis. $G(j\omega)$ is real exactly when $\varphi(\omega) \in \pi\mathbb Z$.
//!
//! # Crossing isolation
//! For $c = a + jb$ with $a \ne 0$, $\theta_c'(\omega) = -a/(a^2 + (\omega - b)^2)$ has a fixed sign
//! and its magnitude on an interval $[u, v]$ lies between its values at the points of $[u, v]$
//! farthest from and nearest to $b$. Summing these gives an enclosure $[L, U]$ of $\varphi'$ on
//! $[u, v]$. If $0 \notin [L, U]$ the phase is strictly monotone there and each multiple of $\pi$
//! between $\varphi(u)$ and $\varphi(v)$ is crossed exactly once (found by bisection). Otherwise
//! $\varphi$ lies within $\tfrac12(\varphi(u) + \varphi(v)) \pm \tfrac12 Mh$ ($M = \max(|L|, |U|)$,
//! $h = v - u$); if that range holds no multiple of $\pi$ there is no crossing, else the interval
//! is halved. Intervals narrower than $10^{-13}$ relative are kept as a crossing at their
//! midpoint (a tangency of the plot and the axis; an extra candidate is harmless where the
//! crossings are used, since every gain interval between candidates is tested directly).
//!
//! On the tail $[\Omega, \infty)$: $\omega^2\theta_c'(\omega) \to -a$, and for $\omega \ge 2R$
//! ($R = \max|c|$), $|\omega^2\theta_c' + a| \le 10|a|R/\omega$. With
//! $S = \sum_k \operatorname{Re}p_k - \sum_i \operatorname{Re}z_i \ne 0$ and $A = \sum|\operatorname{Re} c|$,
//! $\Omega = \max(2R, 24RA/|S|)$ makes $\omega^2\varphi'$ keep the sign of $S$ on the tail: the phase
//! is monotone there and tends to $\varphi(\infty) = \arg g + (m - n)\pi/2$. When $S = 0$ the
//! tail's total variation $\le 2A/\Omega$ is used instead, and crossings it cannot exclude are
//! reported as unresolved beyond the gain $1/\sup_{\text{tail}}|G|$.
//!
//! Every loop has an explicit bound (a budget of $2\cdot10^4$ intervals per window between
//! singular frequencies). The first-order enclosure cannot separate the phase from a level it
//! approaches to higher order over a whole range (at $\omega \to 0$ or $\infty$ when $\varphi'$'s
//! leading term cancels); a window that exhausts its budget is reported as incomplete, and the
//! caller then adds the crossings of the expanded polynomial.

use crate::scale::scale_roots;
use crate::SectorError;
use lure_lti::{Complex64, Tf};
use std::f64::consts::{FRAC_PI_2, PI};

/// A rational plant in factored form $G(s) = g\prod_i (s - z_i)/\prod_k (s - p_k)$.
#[derive(Debug, Clone, PartialEq)]
pub struct Factored {
    gain: f64,
    zeros: Vec<Complex64>,
    poles: Vec<Complex64>,
}

/// The real-axis crossings of the Nyquist plot found by the phase isolation.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PhaseCrossings {
    /// Frequencies $\omega > 0$ where $G(j\omega)$ is real, ascending.
    pub frequencies: Vec<f64>,
    /// Gains $|\kappa|$ beyond which crossings were not resolved (`INFINITY`: all resolved).
    pub resolved_below: f64,
    /// Whether a window ran out of its work budget (crossings there may be missing).
    pub incomplete: bool,
}

const BUDGET: usize = 20_000;

impl Factored {
    /// A factored plant. Complex zeros and poles must come with their conjugates.
    ///
    /// # Errors
    /// [`SectorError::InvalidPlant`] for non-finite values, a zero or non-finite gain, a complex
    /// value without its conjugate, or more zeros than poles.
    pub fn new(zeros: &[Complex64], poles: &[Complex64], gain: f64) -> Result<Self, SectorError> {
        for (field, list) in [("zeros", zeros), ("poles", poles)] {
            for (i, z) in list.iter().enumerate() {
                if !(z.re.is_finite() && z.im.is_finite()) {
                    return Err(SectorError::InvalidPlant(format!("{field}[{i}] is not finite")));
                }
                if z.im != 0.0 {
                    let same = list.iter().filter(|w| **w == *z).count();
                    let conj = list.iter().filter(|w| **w == z.conj()).count();
                    if same != conj {
                        return Err(SectorError::InvalidPlant(format!("{field}[{i}] = {z} lacks its conjugate")));
                    }
                }
            }
        }
        if !gain.is_finite() || gain == 0.0 {
            return Err(SectorError::InvalidPlant(format!("gain must be finite and nonzero (got {gain})")));
        }
        if zeros.len() > poles.len() {
            return Err(SectorError::InvalidPlant(format!(
                "{} zeros and {} poles: the plant is improper",
                zeros.len(),
                poles.len()
            )));
        }
        Ok(Factored { gain, zeros: zeros.to_vec(), poles: poles.to_vec() })
    }

    /// The gain $g$.
    pub fn gain(&self) -> f64 {
        self.gain
    }

    /// The zeros $z_i$.
    pub fn zeros(&self) -> &[Complex64] {
        &self.zeros
    }

    /// The poles $p_k$.
    pub fn poles(&self) -> &[Complex64] {
        &self.poles
    }

    /// The expanded transfer function (exact only to rounding of the expansion).
    ///
    /// # Errors
    /// As [`Tf::from_zpk`].
    pub fn to_tf(&self) -> Result<Tf, SectorError> {
        Ok(Tf::from_zpk(&self.zeros, &self.poles, self.gain)?)
    }

    /// The same plant with $s = 2^e\sigma$: roots divided by $2^e$, gain times $2^{e(m-n)}$.
    pub(crate) fn scaled(&self, e: i64) -> Result<Self, SectorError> {
        let d = self.zeros.len() as i64 - self.poles.len() as i64;
        let gain = crate::scale::ldexp(self.gain, e * d);
        if !gain.is_finite() || gain == 0.0 {
            return Err(SectorError::BeyondRange("gain: leaves the double range in the plant's own time unit".into()));
        }
        Ok(Factored {
            gain,
            zeros: scale_roots(&self.zeros, e, "zeros")?,
            poles: scale_roots(&self.poles, e, "poles")?,
        })
    }

    /// Whether every pole lies in the open left half-plane (read off the list, exactly).
    pub fn is_hurwitz(&self) -> bool {
        self.poles.iter().all(|p| p.re < 0.0)
    }

    /// $G(s)$, as a product of ratios $(s - z_i)/(s - p_i)$ (no overflow of the separate products).
    pub fn eval(&self, s: Complex64) -> Complex64 {
        let mut g = Complex64::new(self.gain, 0.0);
        for (k, p) in self.poles.iter().enumerate() {
            let f = match self.zeros.get(k) {
                Some(z) => (s - z) / (s - p),
                None => (s - p).inv(),
            };
            g *= f;
        }
        g
    }

    /// $\theta_c$ on an interval whose midpoint is `mid` (for $c$ on the axis: its value there).
    fn theta(c: Complex64, w: f64, mid: f64) -> f64 {
        if c.re < 0.0 {
            (w - c.im).atan2(-c.re)
        } else if c.re > 0.0 {
            PI - (w - c.im).atan2(c.re)
        } else if mid > c.im {
            FRAC_PI_2
        } else {
            -FRAC_PI_2
        }
    }

    fn phase(&self, w: f64, mid: f64) -> f64 {
        let mut f = if self.gain > 0.0 { 0.0 } else { PI };
        for z in &self.zeros {
            f += Self::theta(*z, w, mid);
        }
        for p in &self.poles {
            f -= Self::theta(*p, w, mid);
        }
        f
    }

    /// An enclosure of $\varphi'$ on $[u, v]$.
    fn phase_slope(&self, u: f64, v: f64) -> (f64, f64) {
        let (mut lo, mut hi, mut size) = (0.0, 0.0, 0.0);
        let mut add = |c: &Complex64, sign: f64| {
            if c.re == 0.0 {
                return;
            }
            let a = c.re.abs();
            let dmin = if c.im >= u && c.im <= v { 0.0 } else { (u - c.im).abs().min((v - c.im).abs()) };
            let dmax = (u - c.im).abs().max((v - c.im).abs());
            let big = a / (a * a + dmin * dmin);
            let small = a / (a * a + dmax * dmax);
            // theta' = -a/(..) has the sign of -Re c; `sign` is +1 for zeros, -1 for poles.
            let s = sign * -c.re.signum();
            if s > 0.0 {
                lo += small;
                hi += big;
            } else {
                lo -= big;
                hi -= small;
            }
            size += big;
        };
        for z in &self.zeros {
            add(z, 1.0);
        }
        for p in &self.poles {
            add(p, -1.0);
        }
        let slack = 1e-12 * size + f64::MIN_POSITIVE;
        (lo - slack, hi + slack)
    }

    fn bisect_level(&self, u: f64, v: f64, mid: f64, level: f64) -> f64 {
        let (mut a, mut b) = (u, v);
        let fa = self.phase(a, mid) - level;
        if fa == 0.0 {
            return a;
        }
        for _ in 0..300 {
            let m = if a > 0.0 && b > 4.0 * a { (a * b).sqrt() } else { 0.5 * (a + b) };
            if !(m > a && m < b) {
                break;
            }
            let fm = self.phase(m, mid) - level;
            if fm == 0.0 {
                return m;
            }
            if (fm > 0.0) == (fa > 0.0) {
                a = m;
            } else {
                b = m;
            }
        }
        0.5 * (a + b)
    }

    /// Every $\omega > 0$ where $G(j\omega)$ is real (see the module notes). The caller has
    /// excluded plants with $\operatorname{Im}G \equiv 0$.
    pub(crate) fn real_axis_crossings(&self) -> Result<PhaseCrossings, SectorError> {
        let all = || self.zeros.iter().chain(self.poles.iter());
        let r_max = all().map(|c| c.norm()).fold(0.0, f64::max).max(1e-300);
        let r_min = all().map(|c| c.norm()).filter(|r| *r > 0.0).fold(f64::INFINITY, f64::min).min(1.0);
        let floor = 1e-13 * r_min;
        let a_sum: f64 = all().map(|c| c.re.abs()).sum();
        let s_sum: f64 = self.poles.iter().map(|p| p.re).sum::<f64>() - self.zeros.iter().map(|z| z.re).sum::<f64>();
        let monotone_tail = s_sum.abs() > 1e-9 * a_sum && a_sum > 0.0;
        let mut singular: Vec<f64> = all().filter(|c| c.re == 0.0 && c.im > 0.0).map(|c| c.im).collect();
        singular.sort_by(f64::total_cmp);
        singular.dedup();
        let last = singular.last().copied().unwrap_or(0.0);
        let omega = if monotone_tail { (2.0 * r_max).max(24.0 * r_max * a_sum / s_sum.abs()) } else { 1e3 * r_max }
            .max(2.0 * last)
            .max(1e-300);
        let mut edges = vec![0.0];
        edges.extend(singular.iter().copied());
        edges.push(omega);
        let mut out = Vec::new();
        let mut incomplete = false;
        for win in edges.windows(2) {
            let mut budget = BUDGET;
            let (u0, v0) = (win[0], win[1]);
            if !(v0 > u0) {
                continue;
            }
            let mid = 0.5 * (u0 + v0);
            let mut stack = vec![(u0, v0)];
            while let Some((u, v)) = stack.pop() {
                if budget == 0 {
                    incomplete = true;
                    break;
                }
                budget -= 1;
                let (fu, fv) = (self.phase(u, mid), self.phase(v, mid));
                let (lo_d, hi_d) = self.phase_slope(u, v);
                if lo_d > 0.0 || hi_d < 0.0 {
                    let (a, b) = (fu.min(fv), fu.max(fv));
                    let (k0, k1) = ((a / PI).ceil() as i64, (b / PI).floor() as i64);
                    for k in k0..=k1 {
                        out.push(self.bisect_level(u, v, mid, k as f64 * PI));
                    }
                    continue;
                }
                let m = lo_d.abs().max(hi_d.abs());
                let h = v - u;
                let (lo, hi) = (0.5 * (fu + fv - m * h), 0.5 * (fu + fv + m * h));
                if (lo / PI).ceil() > (hi / PI).floor() {
                    continue;
                }
                if h <= 1e-13 * v || v <= floor {
                    out.push(0.5 * (u + v));
                    continue;
                }
                let split = if u > 0.0 && v > 4.0 * u { (u * v).sqrt() } else { 0.5 * (u + v) };
                stack.push((u, split));
                stack.push((split, v));
            }
        }
        // The tail [omega, inf).
        let mid = 2.0 * omega;
        let f_omega = self.phase(omega, mid);
        let f_inf = self.phase(f64::INFINITY, mid);
        let mut resolved_below = f64::INFINITY;
        if monotone_tail {
            let (a, b) = (f_omega.min(f_inf), f_omega.max(f_inf));
            let (k0, k1) = ((a / PI).ceil() as i64, (b / PI).floor() as i64);
            for k in k0..=k1 {
                let level = k as f64 * PI;
                if level == f_inf || (level - f_inf).abs() <= 1e-12 * (1.0 + f_inf.abs()) {
                    continue; // approached, never reached (monotone tail)
                }
                let below = f_omega < level;
                let mut hi = 2.0 * omega;
                let mut found = false;
                for _ in 0..2000 {
                    if (self.phase(hi, mid) < level) != below {
                        found = true;
                        break;
                    }
                    hi *= 2.0;
                    if !hi.is_finite() {
                        break;
                    }
                }
                if found {
                    out.push(self.bisect_level(omega, hi, mid, level));
                }
            }
        } else {
            let var = 2.0 * a_sum / omega;
            let (lo, hi) = (f_omega - var, f_omega + var);
            if (lo / PI).ceil() <= (hi / PI).floor() {
                // |G| on the tail is at most its bound at omega (each factor ratio decreases).
                let mut bound = self.gain.abs();
                for (k, p) in self.poles.iter().enumerate() {
                    let num = self.zeros.get(k).map_or(1.0, |z| omega + z.norm());
                    bound *= num / (omega - p.norm()).max(f64::MIN_POSITIVE);
                }
                resolved_below = 1.0 / bound;
            }
        }
        out.retain(|w| *w > floor && w.is_finite());
        out.sort_by(f64::total_cmp);
        out.dedup_by(|b, a| (*b - *a).abs() <= 1e-12 * a.abs());
        Ok(PhaseCrossings { frequencies: out, resolved_below, incomplete })
    }

    /// Whether $\operatorname{Im}G(j\omega)$ vanishes at a few unrelated frequencies (to rounding):
    /// then $G$ is even, $G(j\omega)$ is real everywhere, and the crossings are a continuum.
    pub(crate) fn looks_real_on_axis(&self) -> bool {
        [0.113, 0.37, 1.31, 2.93, 7.1].iter().all(|w| {
            let g = self.eval(Complex64::new(0.0, *w));
            g.im.abs() <= 1e-12 * g.norm() || !g.norm().is_finite()
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use approx::{abs_diff_eq, assert_abs_diff_eq};

    #[test]
    fn crossings_of_a_repeated_pole() {
        // (s+1)^-n: phase -n atan w, real where w = tan(k pi / n), k = 1 .. ceil(n/2) - 1.
        for n in [3usize, 7, 20, 110] {
            let f = Factored::new(&[], &vec![Complex64::new(-1.0, 0.0); n], 1.0).unwrap();
            let c = f.real_axis_crossings().unwrap();
            let want: Vec<f64> =
                (1..).map(|k| k as f64 * PI / n as f64).take_while(|t| *t < FRAC_PI_2 - 1e-12).map(f64::tan).collect();
            assert_eq!(c.frequencies.len(), want.len(), "n = {n}: {:?}", c.frequencies);
            for (a, b) in c.frequencies.iter().zip(&want) {
                assert!(abs_diff_eq!(a / b, 1.0, epsilon = 1e-12), "n = {n}: {a} vs {b}");
            }
            assert!(c.resolved_below.is_infinite());
        }
    }

    #[test]
    fn crossings_with_an_integrator_and_rhp_pole() {
        // 1/(s (s - 1)): G(jw) = 1/(jw (jw - 1)) = -1/(w^2 + jw) ... Im G = w/(w^4 + w^2) != 0,
        // and (s+2)/(s(s-1)): Im G = 0 where 3w = w^3 - ... checked against the polynomial.
        let f = Factored::new(&[Complex64::new(-2.0, 0.0)], &[Complex64::new(0.0, 0.0), Complex64::new(1.0, 0.0)], 1.0)
            .unwrap();
        let c = f.real_axis_crossings().unwrap();
        // G(jw) = (jw + 2)/(jw (jw - 1)) = (jw + 2)/(-w^2 - jw); real when
        // Im[(jw + 2)(-w^2 + jw)] = -w^3 + 2w = 0: w = sqrt 2.
        assert_eq!(c.frequencies.len(), 1, "{:?}", c.frequencies);
        assert_abs_diff_eq!(c.frequencies[0], 2f64.sqrt(), epsilon = 1e-13);
    }
}
