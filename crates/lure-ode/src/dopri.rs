//! Dormand–Prince 5(4) with dense output and event location.
//!
//! The method of Dormand & Prince (*A family of embedded Runge–Kutta formulae*, J. Comp. Appl.
//! Math. 6, 1980) with the step-size control, initial-step heuristic and fourth-order
//! continuous extension of Hairer, Nørsett & Wanner (*Solving ODEs I*, 2nd ed., §II.4–II.6,
//! code `DOPRI5`). Events are guard functions $g_k(t, x)$ with a crossing direction; a sign
//! change over an accepted step is located on the dense output by Brent's method to a few ulps
//! of $t$, the integration stops there and the caller restarts it (with a switched right-hand
//! side).

use crate::error::OdeError;
use lure_numerics::roots::{brent, Tolerance};

/// Tolerances and bounds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Largest step (default: unbounded).
    pub max_step: f64,
    /// Step budget per call.
    pub max_steps: usize,
    /// A state norm beyond which the solution is declared divergent.
    pub divergence_bound: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options { rtol: 1e-10, atol: 1e-12, max_step: f64::INFINITY, max_steps: 1_000_000, divergence_bound: 1e12 }
    }
}

impl Options {
    /// Checks the options.
    ///
    /// # Errors
    /// A non-positive or non-finite tolerance, step bound or budget.
    pub fn validate(&self) -> Result<(), OdeError> {
        for (field, v) in [("rtol", self.rtol), ("atol", self.atol)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(OdeError::InvalidOption { field, requirement: "a finite number > 0", value: v });
            }
        }
        if !(self.max_step > 0.0) {
            return Err(OdeError::InvalidOption { field: "max_step", requirement: "> 0", value: self.max_step });
        }
        if self.max_steps == 0 {
            return Err(OdeError::InvalidOption { field: "max_steps", requirement: ">= 1", value: 0.0 });
        }
        Ok(())
    }
}

/// Crossing direction of a guard.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Crossing {
    /// From negative to non-negative.
    Rising,
    /// From positive to non-positive.
    Falling,
    /// Either.
    Both,
}

/// One accepted step with its dense output.
#[derive(Debug, Clone)]
pub struct Step {
    /// Start time.
    pub t0: f64,
    /// End time.
    pub t1: f64,
    r: [Vec<f64>; 5],
}

impl Step {
    /// The interpolated state at $t \in [t_0, t_1]$ (fourth order).
    pub fn eval(&self, t: f64, out: &mut [f64]) {
        let h = self.t1 - self.t0;
        let th = if h == 0.0 { 0.0 } else { (t - self.t0) / h };
        let th1 = 1.0 - th;
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.r[0][i] + th * (self.r[1][i] + th1 * (self.r[2][i] + th * (self.r[3][i] + th1 * self.r[4][i])));
        }
    }

    /// The derivative of the interpolant at $t \in [t_0, t_1]$ (third order).
    pub fn eval_derivative(&self, t: f64, out: &mut [f64]) {
        let h = self.t1 - self.t0;
        if h == 0.0 {
            out.iter_mut().for_each(|o| *o = 0.0);
            return;
        }
        let th = (t - self.t0) / h;
        let th1 = 1.0 - th;
        for (i, o) in out.iter_mut().enumerate() {
            // y = r0 + th q, q = r1 + (1 - th) p, p = r2 + th (r3 + (1 - th) r4).
            let p = self.r[2][i] + th * (self.r[3][i] + th1 * self.r[4][i]);
            let dp = self.r[3][i] + (1.0 - 2.0 * th) * self.r[4][i];
            let q = self.r[1][i] + th1 * p;
            let dq = -p + th1 * dp;
            *o = (q + th * dq) / h;
        }
    }

    /// Number of state components.
    pub fn r_len(&self) -> usize {
        self.r[0].len()
    }

    /// The state at the end of the step.
    pub fn end(&self) -> Vec<f64> {
        self.r[0].iter().zip(&self.r[1]).map(|(a, b)| a + b).collect()
    }
}

/// A sequence of accepted steps (ascending and contiguous, as [`integrate`] hands them to
/// `on_step`) evaluated at `t`, clamped to their span: the state, or with `derivative` its
/// rate. `false` (and `out` untouched) when there are no steps.
pub fn eval_steps(steps: &[Step], t: f64, derivative: bool, out: &mut [f64]) -> bool {
    let Some(last) = steps.len().checked_sub(1) else { return false };
    let st = &steps[steps.partition_point(|st| st.t1 < t).min(last)];
    let tc = t.clamp(st.t0, st.t1);
    if derivative {
        st.eval_derivative(tc, out);
    } else {
        st.eval(tc, out);
    }
    true
}

/// Why an integration stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum Stop {
    /// The end time was reached.
    End,
    /// Guard `index` crossed at time `t`.
    Event {
        /// Which guard.
        index: usize,
        /// When.
        t: f64,
    },
}

/// Result of [`integrate`]: the final time and state and why it stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Final time (the end time or the event time).
    pub t: f64,
    /// State there.
    pub x: Vec<f64>,
    /// Why it stopped.
    pub stop: Stop,
    /// Accepted steps.
    pub steps: usize,
    /// Right-hand-side evaluations.
    pub evaluations: usize,
}

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// A right-hand side or guard function: `(t, x, out)`.
pub type VectorFn<'a> = dyn FnMut(f64, &[f64], &mut [f64]) + 'a;

/// Integrates $\dot x = f(t, x)$ from `t0` to `t_end` (forward or backward), stopping early at
/// the first guard crossing.
///
/// `guards(t, x, out)` fills one value per guard (`directions.len()` of them); `on_step` sees
/// every accepted step (for sampling the dense output). Guards that are exactly zero at `t0`
/// are not reported at `t0` itself.
///
/// # Errors
/// Invalid options or dimensions, a step size below the time resolution, the step budget,
/// divergence (a non-finite state or one beyond [`Options::divergence_bound`]).
#[allow(clippy::too_many_arguments)]
pub fn integrate(
    f: &mut VectorFn<'_>,
    t0: f64,
    x0: &[f64],
    t_end: f64,
    opts: &Options,
    directions: &[Crossing],
    guards: &mut VectorFn<'_>,
    on_step: &mut dyn FnMut(&Step),
) -> Result<Outcome, OdeError> {
    opts.validate()?;
    if !t0.is_finite() || !t_end.is_finite() {
        return Err(OdeError::InvalidOption { field: "t_end", requirement: "finite", value: t_end });
    }
    let n = x0.len();
    let dir = if t_end >= t0 { 1.0 } else { -1.0 };
    let mut t = t0;
    let mut x = x0.to_vec();
    let mut k = vec![vec![0.0; n]; 7];
    let mut tmp = vec![0.0; n];
    let mut evals = 0usize;
    f(t, &x, &mut k[0]);
    evals += 1;
    let ng = directions.len();
    let mut g0 = vec![0.0; ng];
    let mut g1 = vec![0.0; ng];
    guards(t, &x, &mut g0);
    if t == t_end {
        return Ok(Outcome { t, x, stop: Stop::End, steps: 0, evaluations: evals });
    }
    let sk = |x: &[f64], y: &[f64], i: usize| opts.atol + opts.rtol * x[i].abs().max(y[i].abs());
    // Initial step (Hairer's heuristic).
    let mut h = {
        let d0 = (x.iter().enumerate().map(|(i, v)| (v / sk(&x, &x, i)).powi(2)).sum::<f64>() / n.max(1) as f64).sqrt();
        let d1 =
            (k[0].iter().enumerate().map(|(i, v)| (v / sk(&x, &x, i)).powi(2)).sum::<f64>() / n.max(1) as f64).sqrt();
        let h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
        let h0 = h0.min(opts.max_step).min((t_end - t0).abs());
        for i in 0..n {
            tmp[i] = x[i] + dir * h0 * k[0][i];
        }
        let mut f1 = vec![0.0; n];
        f(t + dir * h0, &tmp, &mut f1);
        evals += 1;
        let d2 = (f1.iter().zip(&k[0]).enumerate().map(|(i, (a, b))| ((a - b) / sk(&x, &x, i)).powi(2)).sum::<f64>()
            / n.max(1) as f64)
            .sqrt()
            / h0;
        let h1 = if d1.max(d2) <= 1e-15 { (h0 * 1e-3).max(1e-6) } else { (0.01 / d1.max(d2)).powf(0.2) };
        // A state that is tiny but not zero with a large derivative (a restart just past an
        // event) makes 0.01 d0/d1 tiny: keep the first trial step above the time resolution;
        // the error control shrinks it if needed.
        let floor = (1e-10 * (t_end - t0).abs()).max(1e3 * f64::EPSILON * t0.abs().max(1.0));
        (100.0 * h0).min(h1).max(floor).min(opts.max_step).min((t_end - t0).abs())
    };
    let mut steps = 0usize;
    let mut y = vec![0.0; n];
    let mut err_prev: f64 = 1e-4;
    let mut reject = false;
    let mut x1 = vec![0.0; n];
    let mut step = Step { t0, t1: t0, r: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]] };
    let mut xs = vec![0.0; n];
    let mut gs = vec![0.0; ng];
    loop {
        if steps >= opts.max_steps {
            return Err(OdeError::TooManySteps { max_steps: opts.max_steps, time: t });
        }
        let remaining = (t_end - t).abs();
        if h >= remaining * (1.0 - 1e-12) {
            h = remaining;
        }
        if h <= 16.0 * f64::EPSILON * t.abs().max(1.0) && remaining > 0.0 && h < remaining {
            return Err(OdeError::StepSizeTooSmall { time: t });
        }
        let hs = dir * h;
        for i in 0..n {
            y[i] = x[i] + hs * A21 * k[0][i];
        }
        f(t + C2 * hs, &y, &mut k[1]);
        for i in 0..n {
            y[i] = x[i] + hs * (A31 * k[0][i] + A32 * k[1][i]);
        }
        f(t + C3 * hs, &y, &mut k[2]);
        for i in 0..n {
            y[i] = x[i] + hs * (A41 * k[0][i] + A42 * k[1][i] + A43 * k[2][i]);
        }
        f(t + C4 * hs, &y, &mut k[3]);
        for i in 0..n {
            y[i] = x[i] + hs * (A51 * k[0][i] + A52 * k[1][i] + A53 * k[2][i] + A54 * k[3][i]);
        }
        f(t + C5 * hs, &y, &mut k[4]);
        for i in 0..n {
            y[i] = x[i] + hs * (A61 * k[0][i] + A62 * k[1][i] + A63 * k[2][i] + A64 * k[3][i] + A65 * k[4][i]);
        }
        let t_new = if h == remaining { t_end } else { t + hs };
        f(t_new, &y, &mut k[5]);
        for i in 0..n {
            x1[i] = x[i] + hs * (A71 * k[0][i] + A73 * k[2][i] + A74 * k[3][i] + A75 * k[4][i] + A76 * k[5][i]);
        }
        f(t_new, &x1, &mut k[6]);
        evals += 6;
        let mut err = 0.0;
        for i in 0..n {
            let e = hs * (E1 * k[0][i] + E3 * k[2][i] + E4 * k[3][i] + E5 * k[4][i] + E6 * k[5][i] + E7 * k[6][i]);
            err += (e / sk(&x, &x1, i)).powi(2);
        }
        let err = (err / n.max(1) as f64).sqrt();
        if !err.is_finite() {
            h *= 0.1;
            reject = true;
            continue;
        }
        if err <= 1.0 {
            // Accepted: dense output coefficients (in a buffer reused across steps).
            step.t0 = t;
            step.t1 = t_new;
            for i in 0..n {
                let dy = x1[i] - x[i];
                let bspl = hs * k[0][i] - dy;
                step.r[0][i] = x[i];
                step.r[1][i] = dy;
                step.r[2][i] = bspl;
                step.r[3][i] = dy - hs * k[6][i] - bspl;
                step.r[4][i] =
                    hs * (D1 * k[0][i] + D3 * k[2][i] + D4 * k[3][i] + D5 * k[4][i] + D6 * k[5][i] + D7 * k[6][i]);
            }

            steps += 1;
            // Events.
            if ng > 0 {
                guards(t_new, &x1, &mut g1);
                let mut first: Option<(f64, usize)> = None;
                for j in 0..ng {
                    let (a, b) = (g0[j], g1[j]);
                    let hit = match directions[j] {
                        Crossing::Rising => a < 0.0 && b >= 0.0,
                        Crossing::Falling => a > 0.0 && b <= 0.0,
                        Crossing::Both => (a < 0.0 && b >= 0.0) || (a > 0.0 && b <= 0.0),
                    };
                    if hit {
                        let mut gfun = |tt: f64| {
                            step.eval(tt, &mut xs);
                            guards(tt, &xs, &mut gs);
                            gs[j]
                        };
                        let te = locate(&mut gfun, t, t_new, a, b);
                        if first.is_none_or(|(tf, _)| dir * (te - tf) < 0.0) {
                            first = Some((te, j));
                        }
                    }
                }
                if let Some((te, j)) = first {
                    let partial = Step { t0: step.t0, t1: step.t1, r: step.r.clone() };
                    let mut xe = vec![0.0; n];
                    partial.eval(te, &mut xe);
                    on_step(&Step { t0: t, t1: te, r: restrict(&partial, t, te) });
                    return Ok(Outcome {
                        t: te,
                        x: xe,
                        stop: Stop::Event { index: j, t: te },
                        steps,
                        evaluations: evals,
                    });
                }
                std::mem::swap(&mut g0, &mut g1);
            }
            on_step(&step);
            x.copy_from_slice(&x1);
            let norm = x.iter().map(|v| v.abs()).fold(0.0, f64::max);
            if !norm.is_finite() || norm > opts.divergence_bound {
                return Err(OdeError::Diverged { time: t_new, bound: opts.divergence_bound });
            }
            k.swap(0, 6);
            t = t_new;
            if t == t_end {
                return Ok(Outcome { t, x, stop: Stop::End, steps, evaluations: evals });
            }
            // PI step control (Hairer: beta = 0.04).
            let fac = 0.9 * err.max(1e-10).powf(-0.2 + 0.08) * err_prev.powf(0.04);
            let fac = fac.clamp(0.2, 10.0);
            let fac = if reject { fac.min(1.0) } else { fac };
            h = (h * fac).min(opts.max_step);
            err_prev = err.max(1e-4);
            reject = false;
        } else {
            let fac = (0.9 * err.powf(-0.2)).clamp(0.2, 1.0);
            h *= fac;
            reject = true;
        }
    }
}

/// The dense output of `s` re-expressed on the sub-interval $[t_a, t_b]$ (sampling only: the
/// interpolant is kept and the end time shortened).
fn restrict(s: &Step, ta: f64, tb: f64) -> [Vec<f64>; 5] {
    // Represent the restriction by sampling the original polynomial: a quartic is fixed by five
    // values, which are reproduced exactly by the same basis on the shorter interval.
    let n = s.r[0].len();
    let h = tb - ta;
    if h == 0.0 {
        return s.r.clone();
    }
    let mut v = [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    let thetas = [0.0, 0.25, 0.5, 0.75, 1.0];
    for (k, th) in thetas.iter().enumerate() {
        s.eval(ta + th * h, &mut v[k]);
    }
    // Solve for r in y(th) = r0 + th (r1 + (1-th)(r2 + th (r3 + (1-th) r4))).
    let mut out = [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    for i in 0..n {
        let r0 = v[0][i];
        let r1 = v[4][i] - r0;
        // Remaining: z(th) = (y - r0 - th r1) / (th (1-th)) = r2 + th r3 + th (1-th) r4 at th = 1/4, 1/2, 3/4.
        let z = |k: usize, th: f64| (v[k][i] - r0 - th * r1) / (th * (1.0 - th));
        let (z1, z2, z3) = (z(1, 0.25), z(2, 0.5), z(3, 0.75));
        // z = r2 + th r3 + (th - th^2) r4.
        // z3 - z1 = 0.5 r3 + (0.1875 - 0.1875) r4 = 0.5 r3.
        let r3 = 2.0 * (z3 - z1);
        // z2 - z1 = 0.25 r3 + (0.25 - 0.1875) r4.
        let r4 = (z2 - z1 - 0.25 * r3) / 0.0625;
        let r2 = z2 - 0.5 * r3 - 0.25 * r4;
        out[0][i] = r0;
        out[1][i] = r1;
        out[2][i] = r2;
        out[3][i] = r3;
        out[4][i] = r4;
    }
    out
}

/// The event time in $[a, b]$, $g(a) = g_a$ and $g(b) = g_b$ of opposite signs (or $g_b = 0$),
/// by lure-numerics' Brent root finder ([`brent`]) to the last place.
fn locate(g: &mut dyn FnMut(f64) -> f64, a: f64, b: f64, ga: f64, gb: f64) -> f64 {
    // Half-width 2 eps |t| + 1e-300: to the last place of the event time; 100 evaluations at
    // most (the bracket at least halves every three).
    const TOL: Tolerance = Tolerance::new(2.0 * f64::EPSILON, 1e-300, 100);
    match brent(g, a, b, ga, gb, TOL) {
        // The bracket end on the far side of the crossing (the guard has changed sign there).
        Ok(r) if r.fx == 0.0 || (r.fx < 0.0) != (ga < 0.0) => r.x,
        Ok(r) => r.other,
        // A NaN guard inside the step, or no sign change: the step's end, where the change
        // was seen.
        Err(_) => b,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn restriction_reproduces_the_interpolant() {
        let s = Step { t0: 0.0, t1: 2.0, r: [vec![1.0], vec![0.5], vec![-0.3], vec![0.2], vec![0.7]] };
        let r = restrict(&s, 0.4, 1.3);
        let sub = Step { t0: 0.4, t1: 1.3, r };
        for t in [0.4, 0.7, 1.0, 1.3] {
            let (mut a, mut b) = ([0.0], [0.0]);
            s.eval(t, &mut a);
            sub.eval(t, &mut b);
            approx::assert_abs_diff_eq!(a[0], b[0], epsilon = 1e-14);
        }
    }
}
