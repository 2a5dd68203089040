//! Exact symmetric oscillations of relay loops with dead time, stable or not.
//!
//! A relay's output is piecewise constant, so on a symmetric orbit the plant's input is a
//! known staircase: over each half-period $\tau$ it holds the levels $v_k$ for the durations
//! $d_k$ ($+M$ for $\tau$ for a two-level relay; $+M$ for $t_1$, then $0$ for $t_2$ with a dead
//! zone), and the next half-period repeats them negated. The plant state where the input steps
//! up to $+M$ is then the solution of $x(\tau) = -x_s$,
//! $$x_s = -\Bigl(I + \prod_k \Phi(d_k)\Bigr)^{-1} \sum_k \Bigl(\prod_{j>k}\Phi(d_j)\Bigr)\Gamma(d_k)v_k,$$
//! with $(\Phi, \Gamma)$ the block exponential of [`crate::relay`]. The relay switches one dead
//! time $L$ before the plant sees it, so the conditions are on the error at those earlier
//! instants: $e(-L) = \delta + h$ (rising), and with a dead zone also
//! $e(t_1 - L) = \delta - h$ (falling). These are the time-domain switching conditions of
//! Tsypkin's method (Tsypkin 1984, ch. 3) with the delay entering only through the instants
//! where $e$ is evaluated.
//!
//! Stability: a delay loop's state includes the last $L$ seconds of input, so the monodromy is
//! an operator, not a matrix. The loop is simulated from the orbit itself (its past over
//! $[-L, 0]$ exact, the plant state perturbed by $10^{-7}$); the orbit is stable when the
//! deviation of the intervals between its crossings shrinks.

use crate::delay_orbit::{attracts, crossings_per_period};
use crate::error::{positive, NotComputed, OrbitError};
use crate::periodic::{OrbitErrors, PeriodicOrbit};
use crate::relay::Mats;
use lure_lti::Tf;
use lure_nonlinearities::{Element, State};
use lure_sim::Start;
use nalgebra::{DMatrix, DVector};

/// A symmetric orbit of a loop whose plant input is piecewise constant: `pieces` (duration,
/// level) over each half-period, negated over the next; $t = 0$ where the input steps to the
/// first level.
pub(crate) struct SymOrbit<'m> {
    m: &'m Mats,
    pieces: Vec<(f64, f64)>,
    /// The half-period $\tau = \sum_k d_k$.
    pub(crate) half: f64,
    /// The plant state at $t = 0$.
    pub(crate) xs: DVector<f64>,
    /// The state at the start of each piece of the first half-period.
    starts: Vec<DVector<f64>>,
}

impl<'m> SymOrbit<'m> {
    /// The orbit for these pieces, `None` when $I + \prod\Phi$ is singular or a duration is not
    /// positive and finite.
    pub(crate) fn new(m: &'m Mats, pieces: &[(f64, f64)]) -> Option<Self> {
        if pieces.iter().any(|(d, _)| !(d.is_finite() && *d >= 0.0)) {
            return None;
        }
        let n = m.a.nrows();
        let (mut phi, mut g) = (DMatrix::<f64>::identity(n, n), DVector::<f64>::zeros(n));
        let mut flows = Vec::with_capacity(pieces.len());
        for &(d, v) in pieces {
            let (p, gam) = m.flow(d);
            phi = &p * &phi;
            g = &p * &g + &gam * v;
            flows.push((p, gam));
        }
        let xs = -(DMatrix::identity(n, n) + phi).lu().solve(&g)?;
        if xs.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let mut starts = Vec::with_capacity(pieces.len());
        let mut x = xs.clone();
        for ((p, gam), &(_, v)) in flows.iter().zip(pieces) {
            starts.push(x.clone());
            x = p * &x + gam * v;
        }
        let half = pieces.iter().map(|p| p.0).sum();
        Some(SymOrbit { m, pieces: pieces.to_vec(), half, xs, starts })
    }

    /// Which piece of which half-period holds at `t`: (sign of the half-period, piece index,
    /// time into the piece).
    fn locate(&self, t: f64) -> (f64, usize, f64) {
        let j = (t / self.half).floor();
        let mut u = t - j * self.half;
        let sign = if (j as i64).rem_euclid(2) == 0 { 1.0 } else { -1.0 };
        let last = self.pieces.len() - 1;
        for (k, &(d, _)) in self.pieces.iter().enumerate() {
            if u < d || k == last {
                return (sign, k, u.min(d));
            }
            u -= d;
        }
        (sign, last, u)
    }

    /// The plant state $x(t)$ on the orbit (any $t$, by the half-period symmetry).
    pub(crate) fn state(&self, t: f64) -> DVector<f64> {
        let (sign, k, u) = self.locate(t);
        let (p, gam) = self.m.flow(u);
        (p * &self.starts[k] + gam * self.pieces[k].1) * sign
    }

    /// The plant input $v(t)$ (right-continuous).
    pub(crate) fn input(&self, t: f64) -> f64 {
        let (sign, k, _) = self.locate(t);
        sign * self.pieces[k].1
    }

    /// $e(t) = -Cx(t)$.
    pub(crate) fn error(&self, t: f64) -> f64 {
        -self.m.c.dot(&self.state(t))
    }

    /// $\dot e(t) = -C(Ax + Bv)$.
    pub(crate) fn error_rate(&self, t: f64) -> f64 {
        let x = self.state(t);
        -self.m.c.dot(&(&self.m.a * &x + &self.m.b * self.input(t)))
    }

    /// Half peak-to-peak of $e$ (the orbit is odd-symmetric, so $\max|e|$, refined by golden
    /// section around the largest of 4000 samples) and the amplitude of its first harmonic
    /// (Simpson's rule on each piece, where $e$ is smooth).
    pub(crate) fn measure(&self) -> (f64, f64) {
        self.measure_at(4000, 2000)
    }

    /// [`SymOrbit::measure`] with `samples` samples for the amplitude and `ns` Simpson
    /// intervals per piece for the fundamental.
    pub(crate) fn measure_at(&self, samples: usize, ns: usize) -> (f64, f64) {
        let tau = self.half;
        let err_at = |t: f64| self.error(t);
        let (mut kmax, mut emax) = (0usize, 0.0f64);
        for k in 0..=samples {
            let v = err_at(tau * k as f64 / samples as f64).abs();
            if v > emax {
                (kmax, emax) = (k, v);
            }
        }
        let (mut a, mut b) = (
            tau * (kmax.saturating_sub(1)) as f64 / samples as f64,
            tau * ((kmax + 1).min(samples)) as f64 / samples as f64,
        );
        let gr = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..80 {
            let (c, d) = (b - gr * (b - a), a + gr * (b - a));
            if err_at(c).abs() > err_at(d).abs() {
                b = d;
            } else {
                a = c;
            }
        }
        let amplitude = emax.max(err_at(0.5 * (a + b)).abs());
        let w = std::f64::consts::PI / tau;
        let mut first = lure_numerics::harmonic::FirstHarmonic::new(w);
        let mut t0 = 0.0;
        for (k, &(d, v)) in self.pieces.iter().enumerate() {
            if d <= 0.0 {
                continue;
            }
            let h = d / ns as f64;
            let (p, gam) = self.m.flow(h);
            let mut x = self.starts[k].clone();
            for i in 0..=ns {
                let t = t0 + h * i as f64;
                let wt = if i == 0 || i == ns {
                    1.0
                } else if i % 2 == 1 {
                    4.0
                } else {
                    2.0
                };
                let ev = -self.m.c.dot(&x);
                first.add(t, wt * h / 3.0, ev);
                x = &p * &x + &gam * v;
            }
            t0 += d;
        }
        // Over a full period the second half doubles the first (odd symmetry), so the
        // coefficient is (2/T) * 2 * integral over [0, tau] = (2/tau) * integral.
        (amplitude, first.amplitude(tau))
    }
}

impl SymOrbit<'_> {
    /// The orbit as reported: measured, its stability from [`orbit_attracts`], and the
    /// conditions' final `residual`; with the error estimates of its measures (the change from
    /// halving the measuring resolution, an overestimate, and `half_error`, the half-period's
    /// uncertainty).
    fn periodic(
        &self,
        g: &Tf,
        e: &Element,
        output: f64,
        residual: f64,
        half_error: f64,
    ) -> Result<(PeriodicOrbit, OrbitErrors), OrbitError> {
        let (amplitude, fundamental) = self.measure();
        let (a2, f2) = self.measure_at(2000, 1000);
        let stable = orbit_attracts(g, e, self, output)?;
        let frequency = std::f64::consts::PI / self.half;
        let errors = OrbitErrors {
            amplitude: (amplitude - a2).abs() + 1e-12 * amplitude,
            fundamental: (fundamental - f2).abs() + 1e-12 * fundamental,
            frequency: frequency * (half_error / self.half + 1e-13),
            bias: 1e-12 * amplitude,
            floquet: 0.0,
        };
        Ok((
            PeriodicOrbit {
                period: 2.0 * self.half,
                frequency: std::f64::consts::PI / self.half,
                amplitude,
                fundamental_amplitude: fundamental,
                floquet: Vec::new(),
                stable,
                state: self.xs.iter().copied().collect(),
                residual,
            },
            errors,
        ))
    }
}

fn rational_mats(g: &Tf) -> Result<Mats, OrbitError> {
    crate::relay::mats(&lure_sim::strictly_proper_part(g)?)
}

/// The symmetric oscillation of a two-level relay loop with dead time $L$ from the exact
/// switching conditions, stable or not (the time-domain conditions of [`crate::relay_orbit`]
/// with the delay): the plant's input switches to $+M$ at $t = 0$ in the state
/// $x_s = -(I + \Phi(\tau))^{-1}\Gamma(\tau)M$, and the relay switched $L$ earlier, where
/// $e(-L) = -Cx(-L) = h$ (rising) with $x(-L)$ from the half-period symmetry. The half-period
/// $\tau$ solves that one equation (secant from `frequency_guess`); the candidate is rejected if
/// the relay would switch before its half-period ends. Stability is decided by simulating the
/// loop from a 1e-7 perturbation of the orbit, with the relay's switches in flight through the
/// delay: the orbit is stable when the deviation of the switching intervals shrinks (a delay
/// loop's Floquet multipliers are not computed). `Ok(None)`: no solution near the guess.
/// For a relay with dead zone see [`delayed_three_level_conditions`].
///
/// # Errors
/// An element other than a two-level relay; a plant that is not strictly proper.
pub fn delayed_relay_conditions(
    g: &Tf,
    e: &Element,
    frequency_guess: f64,
) -> Result<Option<PeriodicOrbit>, OrbitError> {
    Ok(two_level_conditions(g, e, frequency_guess)?.map(|(o, _)| o))
}

/// The orbit of the exact switching conditions with the dead time ([`delayed_relay_conditions`]
/// when `amplitude_guess` is `None`, [`delayed_three_level_conditions`] otherwise) with the
/// error estimates of its measures.
///
/// # Errors
/// As those functions.
pub(crate) fn conditions_with_errors(
    g: &Tf,
    e: &Element,
    amplitude_guess: Option<f64>,
    frequency_guess: f64,
) -> Result<Option<(PeriodicOrbit, OrbitErrors)>, OrbitError> {
    match amplitude_guess {
        None => two_level_conditions(g, e, frequency_guess),
        Some(a) => three_level(g, e, a, frequency_guess),
    }
}

fn two_level_conditions(
    g: &Tf,
    e: &Element,
    frequency_guess: f64,
) -> Result<Option<(PeriodicOrbit, OrbitErrors)>, OrbitError> {
    let Element::Relay { output, deadzone, hysteresis } = *e else {
        return Err(NotComputed::ConditionsNeedRelay.into());
    };
    if deadzone != 0.0 {
        return Err(NotComputed::ConditionsNeedNoDeadZone.into());
    }
    positive("frequency_guess", frequency_guess)?;
    let m = rational_mats(g)?;
    let l = g.delay();
    let h = hysteresis;
    let orbit = |tau: f64| SymOrbit::new(&m, &[(tau, output)]);
    let residual = |tau: f64| -> Option<f64> { Some(orbit(tau)?.error(-l) - h) };
    let (mut t0, mut t1) =
        (std::f64::consts::PI / frequency_guess, std::f64::consts::PI / frequency_guess * (1.0 + 1e-4));
    let (Some(mut f0), Some(mut f1)) = (residual(t0), residual(t1)) else { return Ok(None) };
    let scale = output * m.c.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(f64::MIN_POSITIVE) + h;
    let mut converged = false;
    for _ in 0..60 {
        if f1.abs() <= 1e-13 * scale {
            converged = true;
            break;
        }
        if f1 == f0 {
            break;
        }
        let t2 = t1 - f1 * (t1 - t0) / (f1 - f0);
        if !(t2.is_finite() && t2 > 0.0) {
            return Ok(None);
        }
        (t0, f0) = (t1, f1);
        t1 = t2;
        let Some(f) = residual(t1) else { return Ok(None) };
        f1 = f;
    }
    if !converged {
        return Ok(None);
    }
    let tau = t1;
    if (tau * frequency_guess / std::f64::consts::PI - 1.0).abs() > 0.5 {
        return Ok(None);
    }
    let Some(o) = orbit(tau) else { return Ok(None) };
    // Valid: e rises through h at -L and stays above -h for the relay's half-period.
    let de = o.error(-l + 1e-6 * tau) - o.error(-l);
    if !(de > 0.0) {
        return Ok(None);
    }
    let grid = 2000;
    for k in 1..grid {
        let t = -l + tau * k as f64 / grid as f64;
        if o.error(t) <= -h - 1e-12 * scale {
            return Ok(None);
        }
    }
    // The half-period's uncertainty: the residual over its slope.
    let hstep = 1e-7 * tau;
    let slope = match (residual(tau + hstep), residual(tau - hstep)) {
        (Some(a), Some(b)) => (a - b) / (2.0 * hstep),
        _ => f64::NAN,
    };
    let half_error = if slope.is_finite() && slope != 0.0 { (f1 / slope).abs() } else { 1e-9 * tau };
    Ok(Some(o.periodic(g, e, output, f1.abs(), half_error)?))
}

/// The symmetric oscillation of a relay with dead zone $\delta > 0$ (and hysteresis $h$) in a
/// loop with dead time $L$, stable or not: over each half-period the plant's input is $+M$ for
/// $t_1$, then $0$ for $t_2$ (negated in the next), and the relay switched $L$ earlier, so
/// $$e(-L) = \delta + h\ \text{(rising)}, \qquad e(t_1 - L) = \delta - h\ \text{(falling)},$$
/// two equations in $(t_1, t_2)$ solved by Newton's method (finite-difference Jacobian, at most
/// 50 steps) from the describing-function prediction $(A, \omega)$: $t_1 + t_2 = \pi/\omega$,
/// and $t_1$ the time $A\sin$ spends above the switching levels. A solution is rejected unless
/// the relay would really follow it: $e > \delta - h$ while on, $|e| < \delta + h$ while off.
/// Stability as in [`delayed_relay_conditions`], by simulation (the method of steps) from the
/// orbit's own past with the plant state perturbed. `Ok(None)`: no solution near the guess.
///
/// # Errors
/// An element other than a relay with dead zone; non-positive guesses; a plant that is not
/// strictly proper.
pub fn delayed_three_level_conditions(
    g: &Tf,
    e: &Element,
    amplitude_guess: f64,
    frequency_guess: f64,
) -> Result<Option<PeriodicOrbit>, OrbitError> {
    Ok(three_level(g, e, amplitude_guess, frequency_guess)?.map(|(o, _)| o))
}

fn three_level(
    g: &Tf,
    e: &Element,
    amplitude_guess: f64,
    frequency_guess: f64,
) -> Result<Option<(PeriodicOrbit, OrbitErrors)>, OrbitError> {
    let Element::Relay { output, deadzone: d, hysteresis: h } = *e else {
        return Err(NotComputed::ThreeLevelNeedsRelay.into());
    };
    if d == 0.0 {
        return Err(NotComputed::ThreeLevelNeedsDeadZone.into());
    }
    positive("amplitude_guess", amplitude_guess)?;
    positive("frequency_guess", frequency_guess)?;
    let m = rational_mats(g)?;
    let l = g.delay();
    let half = std::f64::consts::PI / frequency_guess;
    let on = (((d + h) / amplitude_guess).clamp(-1.0, 1.0)).asin();
    let off = (((d - h) / amplitude_guess).clamp(-1.0, 1.0)).asin();
    let frac = ((std::f64::consts::PI - on - off) / std::f64::consts::PI).clamp(0.05, 0.95);
    let orbit = |t: [f64; 2]| SymOrbit::new(&m, &[(t[0], output), (t[1], 0.0)]);
    let residual = |t: [f64; 2]| -> Option<[f64; 2]> {
        let o = orbit(t)?;
        Some([o.error(-l) - (d + h), o.error(t[0] - l) - (d - h)])
    };
    let Some(t) = crate::relay::newton2(&residual, [half * frac, half * (1.0 - frac)], 1e-13 * (1.0 + d + h)) else {
        return Ok(None);
    };
    let tau = t[0] + t[1];
    if t[0] <= 0.0 || (tau / half - 1.0).abs() > 0.5 {
        return Ok(None);
    }
    let Some(o) = orbit(t) else { return Ok(None) };
    let scale = 1e-12 * (1.0 + d + h + output * m.c.amax());
    // Directions at the two switches, then the relay's levels between them.
    if !(o.error_rate(-l) > 0.0 && o.error_rate(t[0] - l) < 0.0) {
        return Ok(None);
    }
    let grid = 2000;
    for k in 1..grid {
        let s = -l + tau * k as f64 / grid as f64;
        let ev = o.error(s);
        let ok = if s < t[0] - l { ev > d - h - scale } else { ev.abs() < d + h + scale };
        if !ok {
            return Ok(None);
        }
    }
    let r = residual(t).unwrap_or([f64::NAN; 2]);
    // The half-period's uncertainty: one Newton correction, from a finite-difference Jacobian.
    let mut jac = [[0.0; 2]; 2];
    let mut ok = true;
    for k in 0..2 {
        let hstep = 1e-7 * tau;
        let mut tp = t;
        tp[k] += hstep;
        match residual(tp) {
            Some(rp) => {
                jac[0][k] = (rp[0] - r[0]) / hstep;
                jac[1][k] = (rp[1] - r[1]) / hstep;
            }
            None => ok = false,
        }
    }
    let det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0];
    let half_error = if ok && det.is_finite() && det != 0.0 {
        let d0 = (jac[1][1] * r[0] - jac[0][1] * r[1]) / det;
        let d1 = (-jac[1][0] * r[0] + jac[0][0] * r[1]) / det;
        (d0 + d1).abs()
    } else {
        1e-9 * tau
    };
    Ok(Some(o.periodic(g, e, output, r[0].abs().max(r[1].abs()), half_error)?))
}

/// Whether a symmetric relay orbit with dead time attracts ([`attracts`]): the loop run by the
/// method of steps from the orbit's exact past over $[-L, 0]$, with the relay's switches there,
/// which reach the plant after $t = 0$.
fn orbit_attracts(g: &Tf, e: &Element, o: &SymOrbit<'_>, output: f64) -> Result<bool, OrbitError> {
    let l = g.delay();
    // The relay's switches in input time over (-L, 0): where each piece of the plant input
    // began, L earlier; the one at -L itself is the state at the start.
    let mut switches = Vec::new();
    let mut k = 0usize;
    'outer: loop {
        let mut base = -l + k as f64 * o.half;
        let sign: i8 = if k.is_multiple_of(2) { 1 } else { -1 };
        for (j, &(d, v)) in o.pieces.iter().enumerate() {
            if base >= 0.0 {
                break 'outer;
            }
            if k > 0 || j > 0 {
                switches.push((base, State::Relay { level: sign * (v / output).round() as i8 }));
            }
            base += d;
        }
        k += 1;
    }
    let (state, switches, crossings) = if e.has_memory() {
        (State::Relay { level: 1 }, switches, Vec::new())
    } else {
        (State::Memoryless, Vec::new(), switches.iter().map(|s| s.0).collect())
    };
    // Zero crossings of e per period, counted on the orbit.
    let per_period = crossings_per_period(|t| o.error(t), 2.0 * o.half, 0.0, 4000);
    let past = |s: f64, rate: bool| if rate { o.error_rate(s) } else { o.error(s) };
    let start = Start { x0: o.xs.iter().copied().collect(), past: &past, state, switches, crossings, level: 0.0 };
    let amplitude = (0..64).fold(0.0f64, |a, k| a.max(o.error(o.half * k as f64 / 64.0).abs()));
    attracts(g, e, &start, (2.0 * o.half, amplitude), per_period)
}
