//! Periodically forced planar systems $\dot x = f(t, x)$ with $f(t + T, x) = f(t, x)$,
//! $T = 2\pi/\omega$: periodic orbits of period $kT$ as fixed points of the stroboscopic
//! (Poincaré) map, with their Floquet multipliers, and the Poincaré section of long
//! trajectories.
//!
//! **The section.** The stroboscopic map $P(x_0) = \varphi(T; 0, x_0)$ takes a state at
//! $t = 0$ to the state one forcing period later (Guckenheimer & Holmes, *Nonlinear
//! Oscillations, Dynamical Systems, and Bifurcations of Vector Fields*, §1.5 and §2.2 on the
//! Duffing equation; Nayfeh & Mook, *Nonlinear Oscillations*, ch. 4 on its harmonic and
//! subharmonic responses). Because $f$ is $T$-periodic in $t$, $P^k$ is the flow from $0$ to
//! $kT$, and a $kT$-periodic orbit is a fixed point $x^*$ of $P^k$ — seen on the section as the
//! $k$ points $x^*, P(x^*), \dots, P^{k-1}(x^*)$.
//!
//! **Shooting.** Newton's method on $G(x) = P^k(x) - x$ with $G'(x) = M - I$, where the
//! monodromy $M = \partial P^k/\partial x_0$ is integrated with the state through the
//! variational equations $\dot\Phi = \partial_x f(t, x)\,\Phi$, $\Phi(0) = I$ (Dormand–Prince
//! 5(4) of `lure-ode`). The Floquet multipliers are the eigenvalues $\mu_{1,2}$ of $M$; the
//! orbit is asymptotically stable when $|\mu_{1,2}| < 1$ and unstable when one exceeds 1
//! (a saddle of $P^k$ when the other is inside the circle). A multiplier through $-1$ is a
//! period doubling: the $kT$ orbit loses stability and a $2kT$ orbit is born.
//!
//! **Falsifiers.** Each reported orbit passes, after Newton has converged:
//! - the *residual* $\lvert P^k(x^*) - x^*\rvert$, recomputed by a fresh integration at the
//!   tight tolerance, at most [`RESIDUAL_TOL`] of the window's diagonal;
//! - *Liouville's formula* $\det M = \exp\int_0^{kT} \operatorname{tr} \partial_x f\,dt$, the
//!   integral carried as an extra component: its discrepancy bounds the error of the
//!   multipliers, and a stability verdict is printed only when every $|\mu_i|$ is farther from
//!   1 than that bound ([`ForcedStability::Undecided`] otherwise);
//! - *isolation*: $\lvert\det(M - I)\rvert = \lvert(1 - \mu_1)(1 - \mu_2)\rvert$ at least
//!   [`ISOLATION_TOL`]; otherwise a multiplier is at $+1$ and the orbit is flagged "not
//!   isolated" (a family or a fold: Newton's answer is not a unique orbit);
//! - *minimal period*: $P^j(x^*) \ne x^*$ for every proper divisor $j$ of $k$ (an orbit of
//!   period $T$ is not also reported as one of period $2T$).
//!
//! lure cannot prove that an expression in $t$ has the period $T$; it takes the stated
//! $\omega$ as the forcing frequency and refuses the file only when a sampled check
//! $f(t + T, x) = f(t, x)$ fails ([`check_periodic`]).
//!
//! **Budgets.** At most [`MAX_K`] for $k$, a seed grid of at most [`MAX_GRID`]$^2$ points,
//! [`MAX_NEWTON`] Newton steps per seed, [`MAX_SIMULATION_PERIODS`] periods per long
//! simulation, and the integrator's step budget per integration: every loop is bounded.

use crate::error::PhaseError;
use crate::system::{Field, Window};
use lure_ode::{integrate, Options};
use num_complex::Complex64;
use rayon::prelude::*;

/// Largest $k$ (orbits of period $kT$).
pub const MAX_K: usize = 5;
/// Largest seed grid side.
pub const MAX_GRID: usize = 16;
/// Newton steps per seed.
pub const MAX_NEWTON: usize = 40;
/// Largest number of forcing periods of one long simulation (transient and section together).
pub const MAX_SIMULATION_PERIODS: usize = 2000;
/// Largest residual $\lvert P^k(x^*) - x^*\rvert$ of a reported orbit, relative to the
/// window's diagonal.
pub const RESIDUAL_TOL: f64 = 1e-8;
/// Smallest $\lvert\det(M - I)\rvert$ of an isolated orbit.
pub const ISOLATION_TOL: f64 = 1e-6;

/// Options of [`forced_portrait`].
#[derive(Debug, Clone, PartialEq)]
pub struct ForcedOptions {
    /// Orbits of period $kT$ for $k = 1, \dots$, `max_k` (at most [`MAX_K`]).
    pub max_k: usize,
    /// The Newton seeds: the cell centres of a `grid` × `grid` grid of the window (at most
    /// [`MAX_GRID`]), besides the attractors of the long simulations.
    pub grid: usize,
    /// Long simulations: from the cell centres of a `simulation_grid` × `simulation_grid`
    /// grid (at most [`MAX_GRID`]).
    pub simulation_grid: usize,
    /// Forcing periods of each long simulation discarded as transient.
    pub transient_periods: usize,
    /// Stroboscopic points kept from each long simulation after the transient.
    pub section_periods: usize,
    /// Long simulations whose section points are kept for the figure.
    pub section_trajectories: usize,
    /// Relative tolerance of every integration.
    pub rtol: f64,
}

impl Default for ForcedOptions {
    fn default() -> Self {
        ForcedOptions {
            max_k: 3,
            grid: 6,
            simulation_grid: 4,
            transient_periods: 300,
            section_periods: 60,
            section_trajectories: 8,
            rtol: 1e-11,
        }
    }
}

impl ForcedOptions {
    /// Checks the bounds.
    ///
    /// # Errors
    /// [`PhaseError::Invalid`] naming the option.
    pub fn validate(&self) -> Result<(), PhaseError> {
        let bad = |field: &'static str, reason: String| Err(PhaseError::Invalid { field, reason });
        if !(1..=MAX_K).contains(&self.max_k) {
            return bad("forcing.periods", format!("must be 1 to {MAX_K} (got {})", self.max_k));
        }
        if !(1..=MAX_GRID).contains(&self.grid) {
            return bad("grid", format!("must be 1 to {MAX_GRID} (got {})", self.grid));
        }
        if !(1..=MAX_GRID).contains(&self.simulation_grid) {
            return bad("simulation_grid", format!("must be 1 to {MAX_GRID} (got {})", self.simulation_grid));
        }
        if self.transient_periods + self.section_periods > MAX_SIMULATION_PERIODS {
            return bad(
                "transient_periods",
                format!("transient and section periods together must be at most {MAX_SIMULATION_PERIODS}"),
            );
        }
        if !(self.rtol.is_finite() && self.rtol >= 1e-13 && self.rtol <= 1e-6) {
            return bad("rtol", format!("must be in [1e-13, 1e-6] (got {})", self.rtol));
        }
        Ok(())
    }
}

/// The stability of a periodic orbit from its Floquet multipliers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ForcedStability {
    /// Both multipliers inside the unit circle.
    Stable,
    /// One multiplier inside, one outside (a saddle of $P^k$).
    Saddle,
    /// Both outside.
    Unstable,
    /// A multiplier on the unit circle to within its error bound: linear stability does not
    /// decide.
    Undecided,
}

impl ForcedStability {
    /// `stable`, `saddle`, `unstable` or `undecided`.
    pub fn name(self) -> &'static str {
        match self {
            ForcedStability::Stable => "stable",
            ForcedStability::Saddle => "saddle",
            ForcedStability::Unstable => "unstable",
            ForcedStability::Undecided => "undecided",
        }
    }
}

/// A periodic orbit of period $kT$ of a forced system.
#[derive(Debug, Clone, PartialEq)]
pub struct ForcedOrbit {
    /// $k$: the orbit's period is $kT$ (its minimal period among the multiples of $T$).
    pub k: usize,
    /// $kT$.
    pub period: f64,
    /// The $k$ points on the section $t \equiv 0 \pmod T$: $x^*, P(x^*), \dots, P^{k-1}(x^*)$,
    /// starting from the one with the smallest $x_1$.
    pub points: Vec<[f64; 2]>,
    /// The Floquet multipliers: the eigenvalues of the monodromy of $P^k$.
    pub multipliers: [Complex64; 2],
    /// The monodromy $M = \partial P^k / \partial x_0$ at `points[0]`.
    pub monodromy: [[f64; 2]; 2],
    /// The error bound of the multipliers: $\lvert\det M - \exp\int_0^{kT}\operatorname{tr}
    /// \partial_x f\,dt\rvert$ (Liouville), at least $10^{-9}$.
    pub multiplier_error: f64,
    /// The verdict.
    pub stability: ForcedStability,
    /// Half ranges of $x_1$ and $x_2$ over the orbit (the extremes located on the dense output
    /// of the tight-tolerance integration).
    pub amplitude: [f64; 2],
    /// $\lvert P^k(x^*) - x^*\rvert$, by a fresh integration.
    pub residual: f64,
    /// $\det(M - I)$.
    pub det_m_minus_i: f64,
    /// $\lvert\det(M - I)\rvert \ge$ [`ISOLATION_TOL`].
    pub isolated: bool,
    /// The orbit sampled over one period $kT$ (for the figure).
    pub orbit: Vec<[f64; 2]>,
}

/// What [`forced_portrait`] finds.
#[derive(Debug, Clone, PartialEq)]
pub struct ForcedPortrait {
    /// The forcing frequency $\omega$.
    pub omega: f64,
    /// The forcing period $T = 2\pi/\omega$.
    pub period: f64,
    /// The window.
    pub window: Window,
    /// The periodic orbits with their section points in the window, ordered by $k$ and then by
    /// the first point's $x_1$.
    pub orbits: Vec<ForcedOrbit>,
    /// The stroboscopic points of long simulations after their transient (one list per kept
    /// simulation).
    pub section: Vec<Vec<[f64; 2]>>,
    /// Long simulations that left the window's neighbourhood (ten times its size) or failed.
    pub escaped: usize,
    /// Newton seeds tried.
    pub seeds: usize,
    /// Candidates refused by a falsifier (residual or minimal period) or left unconverged.
    pub refused: usize,
}

/// Checks the stated period on samples: $f(t + T, x) = f(t, x)$ at 7 times of $[0, T)$ and
/// the 9 points of a 3 × 3 grid of the window, to $10^{-9}(1 + |f|)$.
///
/// This is a falsifier, not a proof: a field that passes may still not be $T$-periodic.
///
/// # Errors
/// [`PhaseError::Invalid`] naming `forcing.frequency` at the first sample that differs, or
/// when $\omega$ is not a finite positive number.
pub fn check_periodic(sys: &dyn Field, omega: f64, w: &Window) -> Result<(), PhaseError> {
    if !(omega.is_finite() && omega > 0.0) {
        return Err(PhaseError::Invalid {
            field: "forcing.frequency",
            reason: format!("must be a finite number > 0 (got {omega})"),
        });
    }
    let t_period = 2.0 * std::f64::consts::PI / omega;
    for i in 0..7 {
        let t = t_period * (i as f64 + 0.31) / 7.0;
        for x in w.grid(3) {
            let (a, b) = (sys.f(t, x), sys.f(t + t_period, x));
            for c in 0..2 {
                if !(a[c].is_finite() && b[c].is_finite()) {
                    return Err(PhaseError::NotFinite {
                        field: if c == 0 { "x1" } else { "x2" },
                        x1: x[0],
                        x2: x[1],
                        value: if a[c].is_finite() { b[c] } else { a[c] },
                    });
                }
                if (a[c] - b[c]).abs() > 1e-9 * (1.0 + a[c].abs()) {
                    return Err(PhaseError::Invalid {
                        field: "forcing.frequency",
                        reason: format!(
                            "the system is not periodic with the period 2*pi/omega = {t_period}: x{}' differs at t = {t} and t + T, (x1, x2) = ({}, {}) ({} vs {})",
                            c + 1,
                            x[0],
                            x[1],
                            a[c],
                            b[c]
                        ),
                    });
                }
            }
        }
    }
    Ok(())
}

/// The flow of one integration: end state, monodromy and $\int \operatorname{tr}\partial_x f$.
struct Flow {
    x: [f64; 2],
    m: [[f64; 2]; 2],
    trace: f64,
}

/// Integration options for a window of diagonal `size`.
fn ode_options(rtol: f64, size: f64) -> Options {
    Options {
        rtol,
        atol: rtol * 1e-2 * size.max(1e-300),
        max_step: f64::INFINITY,
        max_steps: 200_000,
        divergence_bound: 1e6 * (1.0 + size),
    }
}

/// Samples of an orbit on the integrator's dense output: eight points per accepted step (for
/// the figure) and the extremes of each component, located where the interpolant's derivative
/// changes sign (bisection to the time resolution), for the half ranges.
struct Sampler {
    pts: Vec<[f64; 2]>,
    lo: [f64; 2],
    hi: [f64; 2],
}

impl Sampler {
    fn new(x: [f64; 2]) -> Self {
        Sampler { pts: vec![x], lo: x, hi: x }
    }

    fn add(&mut self, y: &[f64]) {
        for c in 0..2 {
            self.lo[c] = self.lo[c].min(y[c]);
            self.hi[c] = self.hi[c].max(y[c]);
        }
    }

    fn step(&mut self, st: &lure_ode::Step) {
        const SUB: usize = 8;
        let (mut y, mut d0, mut d1) = ([0.0; 7], [0.0; 7], [0.0; 7]);
        let at = |i: usize| st.t0 + (st.t1 - st.t0) * i as f64 / SUB as f64;
        st.eval_derivative(st.t0, &mut d0);
        for i in 1..=SUB {
            st.eval(at(i), &mut y);
            self.pts.push([y[0], y[1]]);
            self.add(&y);
            st.eval_derivative(at(i), &mut d1);
            for c in 0..2 {
                if d0[c] * d1[c] < 0.0 {
                    // An extreme of x_c inside (at(i-1), at(i)): bisect on the derivative.
                    let (mut a, mut b, da) = (at(i - 1), at(i), d0[c]);
                    let mut dm = [0.0; 7];
                    for _ in 0..60 {
                        let m = 0.5 * (a + b);
                        if m <= a || m >= b {
                            break;
                        }
                        st.eval_derivative(m, &mut dm);
                        if dm[c] * da > 0.0 {
                            a = m;
                        } else {
                            b = m;
                        }
                    }
                    st.eval(0.5 * (a + b), &mut dm);
                    self.add(&dm);
                }
            }
            d0 = d1;
        }
    }
}

/// The flow from `t0` over `dt` with the variational equations (and, when `samples` is
/// given, the state sampled at every accepted step).
fn flow(
    sys: &dyn Field,
    t0: f64,
    x0: [f64; 2],
    dt: f64,
    opts: &Options,
    mut samples: Option<&mut Sampler>,
) -> Result<Flow, PhaseError> {
    let mut rhs = |t: f64, y: &[f64], out: &mut [f64]| {
        let x = [y[0], y[1]];
        let fx = sys.f(t, x);
        let j = sys.jacobian(t, x);
        out[0] = fx[0];
        out[1] = fx[1];
        // Phi row-major in y[2..6]: dPhi = J Phi.
        for r in 0..2 {
            for c in 0..2 {
                out[2 + 2 * r + c] = j[r][0] * y[2 + c] + j[r][1] * y[4 + c];
            }
        }
        out[6] = j[0][0] + j[1][1];
    };
    let y0 = [x0[0], x0[1], 1.0, 0.0, 0.0, 1.0, 0.0];
    let mut no_guard = |_: f64, _: &[f64], _: &mut [f64]| {};
    let mut on_step = |st: &lure_ode::Step| {
        if let Some(s) = samples.as_deref_mut() {
            s.step(st);
        }
    };
    let out = integrate(&mut rhs, t0, &y0, t0 + dt, opts, &[], &mut no_guard, &mut on_step)?;
    let y = out.x;
    if y.iter().any(|v| !v.is_finite()) {
        return Err(PhaseError::Invalid { field: "system", reason: "the flow is not finite".into() });
    }
    Ok(Flow { x: [y[0], y[1]], m: [[y[2], y[3]], [y[4], y[5]]], trace: y[6] })
}

/// The state only, one period at a time from $t = 0$: the stroboscopic points
/// $P(x_0), \dots, P^n(x_0)$.
fn strobe(sys: &dyn Field, x0: [f64; 2], t_period: f64, n: usize, opts: &Options) -> Result<Vec<[f64; 2]>, PhaseError> {
    let mut rhs = |t: f64, y: &[f64], out: &mut [f64]| {
        let fx = sys.f(t, [y[0], y[1]]);
        out[0] = fx[0];
        out[1] = fx[1];
    };
    let mut no_guard = |_: f64, _: &[f64], _: &mut [f64]| {};
    let mut pts = Vec::with_capacity(n);
    let mut x = x0;
    for i in 0..n {
        let t0 = i as f64 * t_period;
        let out = integrate(&mut rhs, t0, &x, t0 + t_period, opts, &[], &mut no_guard, &mut |_| {})?;
        x = [out.x[0], out.x[1]];
        if !(x[0].is_finite() && x[1].is_finite()) {
            return Err(PhaseError::Invalid { field: "system", reason: "the flow is not finite".into() });
        }
        pts.push(x);
    }
    Ok(pts)
}

fn mat_mul(a: [[f64; 2]; 2], b: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    [
        [a[0][0] * b[0][0] + a[0][1] * b[1][0], a[0][0] * b[0][1] + a[0][1] * b[1][1]],
        [a[1][0] * b[0][0] + a[1][1] * b[1][0], a[1][0] * b[0][1] + a[1][1] * b[1][1]],
    ]
}

/// The eigenvalues of a real 2 × 2 matrix (the one with the larger modulus first).
pub fn eigenvalues2(m: [[f64; 2]; 2]) -> [Complex64; 2] {
    let tr = m[0][0] + m[1][1];
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let disc = 0.25 * tr * tr - det;
    let (a, b) = if disc >= 0.0 {
        let s = disc.sqrt();
        // The root of larger modulus without cancellation, the other from the product.
        let big = 0.5 * tr + s.copysign(tr);
        let small = if big != 0.0 { det / big } else { 0.5 * tr - s.copysign(tr) };
        (Complex64::new(big, 0.0), Complex64::new(small, 0.0))
    } else {
        let s = (-disc).sqrt();
        (Complex64::new(0.5 * tr, s), Complex64::new(0.5 * tr, -s))
    };
    if a.norm() >= b.norm() {
        [a, b]
    } else {
        [b, a]
    }
}

/// The $k$ section points from $x_0$ and the monodromy of $P^k$ (a product of the one-period
/// monodromies), with $\int_0^{kT}\operatorname{tr}\partial_x f$.
fn orbit_map(
    sys: &dyn Field,
    x0: [f64; 2],
    k: usize,
    t_period: f64,
    opts: &Options,
    mut samples: Option<&mut Sampler>,
) -> Result<(Vec<[f64; 2]>, Flow), PhaseError> {
    let mut pts = Vec::with_capacity(k + 1);
    pts.push(x0);
    let mut m = [[1.0, 0.0], [0.0, 1.0]];
    let mut trace = 0.0;
    let mut x = x0;
    for i in 0..k {
        let fl = flow(sys, i as f64 * t_period, x, t_period, opts, samples.as_deref_mut())?;
        m = mat_mul(fl.m, m);
        trace += fl.trace;
        x = fl.x;
        pts.push(x);
    }
    Ok((pts, Flow { x, m, trace }))
}

/// The outcome of Newton's method from one seed.
enum Shot {
    /// A converged fixed point of $P^k$.
    Converged([f64; 2]),
    /// No convergence within the budget, a singular step, or the iterate left the window's
    /// neighbourhood.
    Failed,
}

/// Newton's method on $P^k(x) - x = 0$ from `seed`, steps limited to a fifth of the window.
fn newton(sys: &dyn Field, seed: [f64; 2], k: usize, t_period: f64, w: &Window, opts: &Options) -> Shot {
    let mut x = seed;
    let l = w.sides();
    for _ in 0..MAX_NEWTON {
        let Ok((_, fl)) = orbit_map(sys, x, k, t_period, opts, None) else { return Shot::Failed };
        let g = [fl.x[0] - x[0], fl.x[1] - x[1]];
        let a = [[fl.m[0][0] - 1.0, fl.m[0][1]], [fl.m[1][0], fl.m[1][1] - 1.0]];
        let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
        if !(det.is_finite() && det != 0.0) {
            return Shot::Failed;
        }
        let mut dx = [-(a[1][1] * g[0] - a[0][1] * g[1]) / det, -(-a[1][0] * g[0] + a[0][0] * g[1]) / det];
        let u = (dx[0] / l[0]).hypot(dx[1] / l[1]);
        if u > 0.2 {
            dx = [dx[0] * 0.2 / u, dx[1] * 0.2 / u];
        }
        x = [x[0] + dx[0], x[1] + dx[1]];
        let c = w.to_unit(x);
        if !(c[0].abs() <= 1.5 && c[1].abs() <= 1.5) {
            return Shot::Failed;
        }
        if u < 1e-9 {
            return Shot::Converged(x);
        }
    }
    Shot::Failed
}

/// The falsified orbit through a converged fixed point `x` of $P^k$, or `None` when a
/// falsifier refuses it; `Err(j)` when its minimal period is $jT$ with $j < k$.
fn verify(
    sys: &dyn Field,
    x: [f64; 2],
    k: usize,
    t_period: f64,
    w: &Window,
    rtol: f64,
) -> Result<Option<ForcedOrbit>, usize> {
    let size = w.size();
    let tight = ode_options((rtol * 1e-1).max(1e-13), size);
    let mut samples = Sampler::new(x);
    let Ok((pts, fl)) = orbit_map(sys, x, k, t_period, &tight, Some(&mut samples)) else { return Ok(None) };
    let residual = (fl.x[0] - x[0]).hypot(fl.x[1] - x[1]);
    if !(residual <= RESIDUAL_TOL * size) {
        return Ok(None);
    }
    // Minimal period: P^j(x) != x for the proper divisors j of k.
    for j in 1..k {
        if k.is_multiple_of(j) && w.unit_dist(pts[j], x) < 1e-6 {
            return Err(j);
        }
    }
    let mut points: Vec<[f64; 2]> = pts[..k].to_vec();
    if !points.iter().all(|p| w.contains(*p)) {
        return Ok(None);
    }
    let first = (0..k).min_by(|&a, &b| points[a][0].total_cmp(&points[b][0])).unwrap_or(0);
    points.rotate_left(first);
    // The monodromy at the first point: recompute from it (the multipliers do not depend on
    // the starting point; the matrix does).
    let (m, trace) = if first == 0 {
        (fl.m, fl.trace)
    } else {
        // Starting at P^first(x), the section time is first*T: the forcing phase is the same.
        let Ok((_, f2)) = orbit_map(sys, points[0], k, t_period, &tight, None) else { return Ok(None) };
        (f2.m, f2.trace)
    };
    let mu = eigenvalues2(m);
    let det = m[0][0] * m[1][1] - m[0][1] * m[1][0];
    let liouville = (det - trace.exp()).abs();
    let err = liouville.max(1e-9);
    let r: Vec<f64> = mu.iter().map(|z| z.norm()).collect();
    let stability = if r.iter().any(|&a| (a - 1.0).abs() <= err * 10.0) {
        ForcedStability::Undecided
    } else if r.iter().all(|&a| a < 1.0) {
        ForcedStability::Stable
    } else if r.iter().all(|&a| a > 1.0) {
        ForcedStability::Unstable
    } else {
        ForcedStability::Saddle
    };
    let dmi = (m[0][0] - 1.0) * (m[1][1] - 1.0) - m[0][1] * m[1][0];
    let (lo, hi) = (samples.lo, samples.hi);
    Ok(Some(ForcedOrbit {
        k,
        period: k as f64 * t_period,
        points,
        multipliers: mu,
        monodromy: m,
        multiplier_error: err,
        stability,
        amplitude: [0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1])],
        residual,
        det_m_minus_i: dmi,
        isolated: dmi.abs() >= ISOLATION_TOL,
        orbit: samples.pts,
    }))
}

/// Shoots from `seed` for period $kT$, falling back to the minimal period when the fixed point
/// found has a shorter one.
fn shoot(sys: &dyn Field, seed: [f64; 2], k: usize, t_period: f64, w: &Window, rtol: f64) -> Option<ForcedOrbit> {
    let opts = ode_options(rtol, w.size());
    let Shot::Converged(x) = newton(sys, seed, k, t_period, w, &opts) else { return None };
    match verify(sys, x, k, t_period, w, rtol) {
        Ok(o) => o,
        Err(j) => match newton(sys, x, j, t_period, w, &opts) {
            Shot::Converged(y) => verify(sys, y, j, t_period, w, rtol).ok().flatten(),
            Shot::Failed => None,
        },
    }
}

/// Whether two orbits are the same: the same $k$ and a common section point (to $10^{-6}$ of
/// the window).
fn same(w: &Window, a: &ForcedOrbit, b: &ForcedOrbit) -> bool {
    a.k == b.k && b.points.iter().any(|q| w.unit_dist(a.points[0], *q) < 1e-6)
}

/// The periodic orbits of period $kT$, $k = 1, \dots,$ `max_k`, of the $T$-periodic system
/// `sys` ($T = 2\pi/\omega$) with their section points in `w`, and the Poincaré section of long
/// simulations.
///
/// Seeds: the grid, and the last stroboscopic point of each long simulation (an attractor,
/// when the transient has died out). Each seed is shot for every $k$; the orbits found are
/// falsified (see the module documentation) and each is listed once.
///
/// # Errors
/// Invalid options, $\omega$ or window; a field that is not finite on the window or not
/// periodic with the stated period ([`check_periodic`]).
pub fn forced_portrait(
    sys: &dyn Field,
    omega: f64,
    w: &Window,
    opts: &ForcedOptions,
) -> Result<ForcedPortrait, PhaseError> {
    opts.validate()?;
    check_periodic(sys, omega, w)?;
    let t_period = 2.0 * std::f64::consts::PI / omega;
    let ode = ode_options(opts.rtol, w.size());
    // Long simulations.
    let n_sim = opts.transient_periods + opts.section_periods;
    let sims: Vec<Option<Vec<[f64; 2]>>> = w
        .grid(opts.simulation_grid)
        .par_iter()
        .map(|&x0| {
            let pts = strobe(sys, x0, t_period, n_sim, &ode).ok()?;
            let far = pts.iter().any(|p| {
                let u = w.to_unit(*p);
                u[0].abs() > 10.0 || u[1].abs() > 10.0
            });
            (!far).then_some(pts)
        })
        .collect();
    let escaped = sims.iter().filter(|s| s.is_none()).count();
    let mut seeds: Vec<[f64; 2]> = w.grid(opts.grid);
    let mut section = Vec::new();
    for s in sims.iter().flatten() {
        if let Some(last) = s.last() {
            if w.contains(*last) {
                seeds.push(*last);
            }
        }
        if section.len() < opts.section_trajectories {
            section.push(s[opts.transient_periods..].to_vec());
        }
    }
    let jobs: Vec<(usize, [f64; 2])> = (1..=opts.max_k).flat_map(|k| seeds.iter().map(move |s| (k, *s))).collect();
    let found: Vec<Option<ForcedOrbit>> =
        jobs.par_iter().map(|&(k, s)| shoot(sys, s, k, t_period, w, opts.rtol)).collect();
    let refused = found.iter().filter(|o| o.is_none()).count();
    let mut orbits: Vec<ForcedOrbit> = Vec::new();
    for o in found.into_iter().flatten() {
        if !orbits.iter().any(|q| same(w, q, &o)) {
            orbits.push(o);
        }
    }
    orbits.sort_by(|a, b| a.k.cmp(&b.k).then(a.points[0][0].total_cmp(&b.points[0][0])));
    Ok(ForcedPortrait { omega, period: t_period, window: *w, orbits, section, escaped, seeds: jobs.len(), refused })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigenvalues_of_a_rotation_and_a_shear() {
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        let mu = eigenvalues2([[c, -s], [s, c]]);
        approx::assert_abs_diff_eq!(mu[0].norm(), 1.0, epsilon = 1e-15);
        approx::assert_abs_diff_eq!(mu[0].arg().abs(), 0.3, epsilon = 1e-15);
        let mu = eigenvalues2([[-3.0, 1.0], [0.0, 0.5]]);
        assert_eq!(mu[0], Complex64::new(-3.0, 0.0));
        approx::assert_abs_diff_eq!(mu[1].re, 0.5, epsilon = 1e-15);
    }
}
