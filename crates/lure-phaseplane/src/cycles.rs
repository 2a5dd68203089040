//! Closed orbits in the window: isolated limit cycles, and families of closed orbits around a
//! centre.
//!
//! **Return maps.** A closed orbit is a fixed point of a Poincaré return map $P$ on a section
//! (Guckenheimer & Holmes, *Nonlinear Oscillations, Dynamical Systems, and Bifurcations of
//! Vector Fields*, 1983, §1.5). Returns are integrated in window coordinates (the window is
//! $[-\tfrac12, \tfrac12]^2$, so tolerances mean the same at every scale) with the switching
//! curves of a discontinuous field as events: at a transversal crossing the field switches
//! sides; a crossing where the two sides' fields disagree in direction (sliding) ends the
//! return. Along with the orbit the integration accumulates $\int \operatorname{div} f\\,dt$:
//! by Liouville's formula the nontrivial Floquet multiplier of a planar closed orbit is
//! $\mu = \exp\oint \operatorname{div} f\\,dt$, times $\prod (\nabla s\cdot f^{\text{after}})
//! /(\nabla s\cdot f^{\text{before}})$ over its crossings of switching curves (the determinants
//! of the saltation matrices; di Bernardo, Budd, Champneys & Kowalczyk, *Piecewise-smooth
//! Dynamical Systems*, 2008, §2.5). This is far more accurate than differencing $P$: for a
//! Hamiltonian field $\operatorname{div} f \equiv 0$ and $\ln\mu = 0$ exactly.
//!
//! **Accuracy.** Every verdict compares a quantity with its own error, estimated by computing it
//! twice, at relative tolerances $10^{-9}$ and $10^{-11}$ (the difference bounds the error of the
//! cruder one). $\ln\mu$ is *decided* (the orbit is hyperbolic) only when
//! $|\ln\mu| > \max(100\\,\delta_{\ln\mu},\ 10^{-7}\oint|\operatorname{div} f|\\,dt,\ 10^{-12})$.
//!
//! **Limit cycles** (isolated closed orbits). Candidates are the end points of trajectories from
//! a $6\times6$ grid after a transient of $60\\,T$ forward (attracting cycles) and backward
//! (repelling ones), $T$ the field's time scale; on the section through a candidate normal to
//! the flow the secant method solves $P(z) = z$. The fixed point is reported as a limit cycle only
//! when (1) $\ln\mu$ is decided; (2) the return map moves the neighbours $z^* \pm \delta$ (the
//! smallest $\delta$ in $10^{-4}\cdot4^k$ where both displacements exceed ten times the return
//! error) in the directions $\mu$ says, and the difference quotient of $P$ agrees with $\mu$;
//! (3) the secant method started from $z^* + \delta$ finds the same orbit again.
//!
//! **Families.** A closed orbit whose $\ln\mu$ is not decided and whose neighbours on both sides
//! are closed too (return map $\approx$ identity) belongs to a continuum of closed orbits, as in
//! conservative systems (Strogatz, *Nonlinear Dynamics and Chaos*, 1994, §6.5–6.6). From every
//! equilibrium whose linearisation is inconclusive (centre, degenerate, Filippov) 16 orbits are
//! started along a ray to the window's edge; the closed ones from the innermost outward (each
//! closed to its return error, with $\ln\mu$ zero within accuracy, and surrounding the
//! equilibrium) form a family, reported with its centre and the range of periods seen. Closed
//! orbits that are neither (a multiplier 1 within accuracy with neighbours that do not close, a
//! return map contradicting the multiplier) are reported as unverified, with the reason, and
//! never as limit cycles.

use crate::equilibria::Equilibria;
use crate::error::PhaseError;
use crate::system::{Field, Window};
use crate::trajectory::{trajectory, End, TrajectoryOptions};
use lure_ode::{drive, Action, Control, Crossing, OdeError, Options, Segment, Step, Stop};
use rayon::prelude::*;
use std::cell::Cell;

/// A limit cycle: an isolated closed orbit.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitCycle {
    /// Period, s.
    pub period: f64,
    /// Stable in forward time.
    pub stable: bool,
    /// The nontrivial Floquet multiplier (forward time), $\exp$ of [`LimitCycle::log_multiplier`].
    pub multiplier: f64,
    /// $\ln\mu = \oint\operatorname{div} f\\,dt$ (plus the saltation terms).
    pub log_multiplier: f64,
    /// The estimated error of `log_multiplier`.
    pub log_multiplier_error: f64,
    /// Half the range of $x_1$ and of $x_2$ on the orbit.
    pub amplitude: [f64; 2],
    /// The orbit as a closed polyline.
    pub orbit: Vec<[f64; 2]>,
}

/// A continuum of closed orbits (a period annulus), as around the centre of a conservative
/// system.
#[derive(Debug, Clone, PartialEq)]
pub struct OrbitFamily {
    /// The equilibrium the orbits surround, when they surround exactly one.
    pub centre: Option<[f64; 2]>,
    /// The equilibria inside the outermost verified orbit.
    pub encloses: Vec<[f64; 2]>,
    /// The least and greatest period of the verified orbits, s.
    pub period_range: [f64; 2],
    /// The half-ranges of $x_1$ and $x_2$ of the smallest and of the largest verified orbit.
    pub amplitude_range: [[f64; 2]; 2],
    /// The verified orbits (closed polylines), innermost first.
    pub orbits: Vec<Vec<[f64; 2]>>,
    /// Their periods.
    pub periods: Vec<f64>,
    /// Their half-ranges of $x_1$ and $x_2$.
    pub amplitudes: Vec<[f64; 2]>,
}

/// A closed orbit that is neither a verified limit cycle nor a verified member of a family.
#[derive(Debug, Clone, PartialEq)]
pub struct UnverifiedOrbit {
    /// Period, s.
    pub period: f64,
    /// $\ln\mu$ and its estimated error.
    pub log_multiplier: [f64; 2],
    /// Half-ranges of $x_1$ and $x_2$.
    pub amplitude: [f64; 2],
    /// Why no verdict is given.
    pub reason: &'static str,
    /// The orbit.
    pub orbit: Vec<[f64; 2]>,
}

/// All closed orbits found in a window.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ClosedOrbits {
    /// Verified limit cycles, by ascending amplitude in $x_1$.
    pub limit_cycles: Vec<LimitCycle>,
    /// Families of closed orbits.
    pub families: Vec<OrbitFamily>,
    /// Closed orbits without a verdict.
    pub unverified: Vec<UnverifiedOrbit>,
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn norm(v: [f64; 2]) -> f64 {
    v[0].hypot(v[1])
}

/// A section through `p` (window coordinates) along the unit vector `d`, crossed in the
/// direction of the unit normal `n`; `ray`: only $z > 0$ counts.
#[derive(Debug, Clone, Copy)]
struct Section {
    p: [f64; 2],
    n: [f64; 2],
    d: [f64; 2],
    ray: bool,
}

/// One return.
#[derive(Debug, Clone)]
struct Hit {
    z: f64,
    t: f64,
    /// Forward-time $\ln\mu$ of the return (meaningful at a fixed point).
    log_mu: f64,
    /// $\int|\operatorname{div} f|\\,dt$ plus $\sum|\ln(\text{saltation})|$.
    abs_div: f64,
    orbit: Vec<[f64; 2]>,
    /// Half-ranges of $x_1$, $x_2$ (with the orbit; extrema located on the dense output).
    amp: [f64; 2],
}

#[derive(Debug, Clone)]
enum Ret {
    Hit(Hit),
    /// Left the window.
    Left,
    /// Came to rest.
    Rest,
    /// No return within the time limit, or the integrator gave up.
    Timeout,
    /// Reached a switching curve where the motion slides (or grazes it).
    Sliding,
}

struct Engine<'a> {
    sys: &'a dyn Field,
    w: Window,
    nsw: usize,
    rest: f64,
    t_max: f64,
}

impl Engine<'_> {
    fn x_of(&self, y: [f64; 2]) -> [f64; 2] {
        self.w.from_unit(y)
    }

    fn f_unit(&self, x: [f64; 2], signs: &[f64]) -> [f64; 2] {
        let f = if self.nsw > 0 { self.sys.f_signed(0.0, x, signs) } else { self.sys.f(0.0, x) };
        self.w.vec_to_unit(f)
    }

    fn div(&self, x: [f64; 2], signs: &[f64]) -> f64 {
        let j = if self.nsw > 0 { self.sys.jacobian_signed(0.0, x, signs) } else { self.sys.jacobian(0.0, x) };
        j[0][0] + j[1][1]
    }

    /// The sides of the switching curves at a start point (`None`: it starts sliding).
    fn initial_signs(&self, x: [f64; 2], dir: f64) -> Option<Vec<f64>> {
        let sw = self.sys.switching(x);
        let mut signs: Vec<f64> = sw.iter().map(|v| if *v < 0.0 { -1.0 } else { 1.0 }).collect();
        for k in 0..sw.len() {
            if sw[k] == 0.0 {
                let n = self.sys.switching_gradient(k, x);
                signs[k] = 1.0;
                let a = dir * dot(n, self.sys.f_signed(0.0, x, &signs));
                signs[k] = -1.0;
                let b = dir * dot(n, self.sys.f_signed(0.0, x, &signs));
                signs[k] = if a > 0.0 {
                    1.0
                } else if b < 0.0 {
                    -1.0
                } else {
                    return None;
                };
            }
        }
        Some(signs)
    }

    /// The first return to `sec` from $p + z\\,d$ in direction `dir` (+1 forward, -1 backward).
    fn ret(&self, sec: &Section, z: f64, dir: f64, rtol: f64, want_orbit: bool) -> Ret {
        let y0 = [sec.p[0] + z * sec.d[0], sec.p[1] + z * sec.d[1]];
        let Some(mut signs) = self.initial_signs(self.x_of(y0), dir) else { return Ret::Sliding };
        let ode = Options { rtol, atol: 1e-3 * rtol, max_steps: 200_000, divergence_bound: 1e6, ..Default::default() };
        let armed = Cell::new(false);
        let arm = 1e-9;
        let mut dirs = vec![
            Crossing::Rising,
            Crossing::Falling,
            Crossing::Falling,
            Crossing::Rising,
            Crossing::Falling,
            Crossing::Rising,
        ];
        dirs.extend(std::iter::repeat_n(Crossing::Both, self.nsw));
        let m = 0.5 + 1e-9;
        let mut ctl = Returns {
            engine: self,
            sec,
            dir,
            dirs,
            armed: &armed,
            want_orbit,
            orbit: Vec::new(),
            lo: y0,
            hi: y0,
            salt: 0.0,
            salt_abs: 0.0,
            result: None,
        };
        if want_orbit {
            ctl.orbit.push(self.x_of(y0));
        }
        let run = drive(
            &mut signs,
            (0.0, vec![y0[0], y0[1], 0.0, 0.0]),
            &ode,
            MAX_SEGMENTS - 1,
            &mut |s, _, st, ds| {
                let x = self.x_of([st[0], st[1]]);
                let f = self.f_unit(x, s);
                let dv = self.div(x, s);
                ds[0] = f[0];
                ds[1] = f[1];
                ds[2] = dv;
                ds[3] = dv.abs();
            },
            &mut |s, _, st, g| {
                let y = [st[0], st[1]];
                let raw = dir * dot([y[0] - sec.p[0], y[1] - sec.p[1]], sec.n);
                if !armed.get() && raw > arm {
                    armed.set(true);
                }
                g[0] = if armed.get() { raw } else { 1.0 };
                let x = self.x_of(y);
                g[1] = norm(self.f_unit(x, s)) - self.rest;
                g[2] = y[0] + m;
                g[3] = y[0] - m;
                g[4] = y[1] + m;
                g[5] = y[1] - m;
                if self.nsw > 0 {
                    for (k, v) in self.sys.switching(x).iter().enumerate() {
                        g[6 + k] = *v;
                    }
                }
            },
            &mut ctl,
        );
        match run {
            Ok(_) => ctl.result.unwrap_or(Ret::Timeout),
            Err(_) => Ret::Timeout,
        }
    }

    /// A return at two tolerances: the accurate one, and the difference of the returns' $z$ and
    /// $\ln\mu$ (their error estimates).
    fn ret2(&self, sec: &Section, z: f64, dir: f64, want_orbit: bool) -> Result<(Hit, f64, f64), Ret> {
        let b = match self.ret(sec, z, dir, 1e-11, want_orbit) {
            Ret::Hit(h) => h,
            other => return Err(other),
        };
        let a = match self.ret(sec, z, dir, 1e-9, false) {
            Ret::Hit(h) => h,
            other => return Err(other),
        };
        let ez = (a.z - b.z).abs() + 1e-12;
        let el = (a.log_mu - b.log_mu).abs() + 1e-13;
        Ok((b, ez, el))
    }

    /// Secant iteration on $g(z) = P(z) - z$ from $z_0, z_0 + h$ (at most 40 steps).
    fn secant(&self, sec: &Section, z0: f64, dir: f64) -> Option<f64> {
        let h = 1e-4;
        let p = |z: f64| match self.ret(sec, z, dir, 1e-11, false) {
            Ret::Hit(hit) => Some(hit.z),
            _ => None,
        };
        let (mut za, mut zb) = (z0, z0 + h);
        let mut ga = p(za)? - za;
        let mut gb = p(zb)? - zb;
        for _ in 0..40 {
            if gb.abs() <= 1e-11 {
                return Some(zb);
            }
            if gb == ga {
                return None;
            }
            let zc = zb - gb * (zb - za) / (gb - ga);
            if !zc.is_finite() || zc.abs() > 2.0 {
                return None;
            }
            if (zc - zb).abs() <= 1e-12 {
                return Some(zc);
            }
            let gc = p(zc)? - zc;
            za = zb;
            ga = gb;
            zb = zc;
            gb = gc;
        }
        None
    }
}

/// Whether $\ln\mu$ is decided (distinguishable from 0).
fn decided(log_mu: f64, err: f64, abs_div: f64) -> bool {
    log_mu.abs() > (100.0 * err).max(1e-7 * abs_div).max(1e-12)
}

/// The distance (window coordinates) from `p` to the closed polyline `orbit`.
fn polyline_distance(w: &Window, orbit: &[[f64; 2]], p: [f64; 2]) -> f64 {
    let pu = w.to_unit(p);
    let n = orbit.len();
    let mut best = f64::INFINITY;
    for k in 0..n {
        let a = w.to_unit(orbit[k]);
        let b = w.to_unit(orbit[(k + 1) % n]);
        let ab = [b[0] - a[0], b[1] - a[1]];
        let l2 = ab[0] * ab[0] + ab[1] * ab[1];
        let t = if l2 == 0.0 { 0.0 } else { (((pu[0] - a[0]) * ab[0] + (pu[1] - a[1]) * ab[1]) / l2).clamp(0.0, 1.0) };
        best = best.min(norm([pu[0] - a[0] - t * ab[0], pu[1] - a[1] - t * ab[1]]));
    }
    best
}

/// The winding number of the closed polyline around `p` is nonzero.
pub fn encloses(orbit: &[[f64; 2]], p: [f64; 2]) -> bool {
    let n = orbit.len();
    if n < 3 {
        return false;
    }
    let mut wind = 0.0;
    for k in 0..n {
        let a = [orbit[k][0] - p[0], orbit[k][1] - p[1]];
        let b = [orbit[(k + 1) % n][0] - p[0], orbit[(k + 1) % n][1] - p[1]];
        wind += (a[0] * b[1] - a[1] * b[0]).atan2(a[0] * b[0] + a[1] * b[1]);
    }
    wind.abs() > std::f64::consts::PI
}

/// Whether a closed orbit of return `h` (with errors `ez`, `el`) started at `z` is closed with a
/// multiplier of 1 within accuracy.
fn closed_neutral(h: &Hit, z: f64, ez: f64, el: f64) -> bool {
    (h.z - z).abs() <= 10.0 * ez + 1e-11 && !decided(h.log_mu, el, h.abs_div)
}

enum Verdict {
    Cycle(LimitCycle),
    Member { period: f64, amplitude: [f64; 2], orbit: Vec<[f64; 2]> },
    Unverified(UnverifiedOrbit),
}

/// The falsifiers for the fixed point `zs` of the return map on `sec` (found in direction `dir`).
fn verdict(eng: &Engine<'_>, sec: &Section, zs: f64, dir: f64) -> Option<Verdict> {
    let (mut hb, mut ez, mut el) = eng.ret2(sec, zs, dir, true).ok()?;
    let mut zs = zs;
    if decided(hb.log_mu, el, hb.abs_div) {
        // Newton steps on P(z) - z with the slope mu - 1 from Liouville's formula: the secant
        // method stops at |P(z) - z| <= 1e-11, which for a weakly attracting orbit is still far
        // from the fixed point (for a weakly damped centre, the fixed point is the equilibrium).
        for _ in 0..4 {
            let slope = (dir * hb.log_mu).exp_m1();
            let step = -(hb.z - zs) / slope;
            if !(step.abs() > 1e-10) {
                break;
            }
            if !(step.is_finite() && (zs + step).abs() <= 2.0) {
                return None;
            }
            zs += step;
            (hb, ez, el) = eng.ret2(sec, zs, dir, true).ok()?;
        }
    }
    let amplitude = hb.amp;
    let au = eng.w.vec_to_unit(amplitude);
    let extent = au[0].max(au[1]);
    if !(extent > 1e-6) {
        return None;
    }
    // The fixed point is located to within the return's error over |mu - 1|; an orbit not
    // located to a small fraction of its own size is not claimed at all.
    if decided(hb.log_mu, el, hb.abs_div) {
        let loc = 10.0 * ez / (dir * hb.log_mu).exp_m1().abs();
        if !(loc <= 1e-3 * extent) {
            return None;
        }
    }
    let unverified = |reason: &'static str, hb: Hit| {
        Some(Verdict::Unverified(UnverifiedOrbit {
            period: hb.t,
            log_multiplier: [hb.log_mu, el],
            amplitude,
            reason,
            orbit: hb.orbit,
        }))
    };
    let l = hb.log_mu;
    if decided(l, el, hb.abs_div) {
        // In the direction of integration the multiplier is mu^dir.
        let l_dir = dir * l;
        let mut used = None;
        let mut consistent = false;
        let mut delta = 1e-4;
        for _ in 0..6 {
            let side = |s: f64| match eng.ret(sec, zs + s * delta, dir, 1e-11, false) {
                Ret::Hit(h) => Some(h.z - (zs + s * delta)),
                _ => None,
            };
            if let (Some(dp), Some(dm)) = (side(1.0), side(-1.0)) {
                if dp.abs() > 10.0 * ez && dm.abs() > 10.0 * ez {
                    let mu_int = l_dir.exp();
                    let mu_fd = 1.0 + (dp - dm) / (2.0 * delta);
                    let agree = (mu_fd - mu_int).abs() <= 0.1 * mu_int.max(1e-300) + 20.0 * ez / delta
                        || (mu_fd - mu_int).abs() <= 0.05;
                    consistent = (dp < 0.0) == (l_dir < 0.0) && (dm > 0.0) == (l_dir < 0.0) && agree;
                    used = Some(delta);
                    break;
                }
            }
            delta *= 4.0;
        }
        let Some(delta) = used else {
            return unverified("its neighbours' returns cannot be told from it at the integration accuracy", hb);
        };
        if !consistent {
            return unverified("the return map near it contradicts its Floquet multiplier", hb);
        }
        match eng.secant(sec, zs + delta, dir) {
            Some(z2) if (z2 - zs).abs() <= 1e-7 + 10.0 * ez => {}
            _ => return unverified("the secant method from a perturbed start does not find it again", hb),
        }
        return Some(Verdict::Cycle(LimitCycle {
            period: hb.t,
            stable: l < 0.0,
            multiplier: l.exp(),
            log_multiplier: l,
            log_multiplier_error: el,
            amplitude,
            orbit: hb.orbit,
        }));
    }
    // Multiplier 1 within accuracy: a member of a family if its neighbours close too.
    let mut closed_sides = [false, false];
    let mut open = false;
    for delta in [1e-3, 1e-2] {
        for (i, s) in [1.0, -1.0].into_iter().enumerate() {
            let z = zs + s * delta;
            match eng.ret2(sec, z, dir, false) {
                Ok((h, ez2, el2)) => {
                    if closed_neutral(&h, z, ez2, el2) {
                        closed_sides[i] = true;
                    } else {
                        open = true;
                    }
                }
                Err(Ret::Left) | Err(Ret::Timeout) => {}
                Err(_) => open = true,
            }
        }
    }
    if closed_sides[0] && closed_sides[1] && !open {
        Some(Verdict::Member { period: hb.t, amplitude, orbit: hb.orbit })
    } else {
        unverified("Floquet multiplier 1 within the integration accuracy, but its neighbours are not closed", hb)
    }
}

/// Most segments (between switches) of one return before it is given up as a timeout.
const MAX_SEGMENTS: usize = 10_000;

/// The control of one return to a section: the switches of a discontinuous field, the
/// saltation of the divergence integral at each, the samples and extrema of the orbit.
struct Returns<'e, 's, 'a> {
    engine: &'e Engine<'a>,
    sec: &'s Section,
    dir: f64,
    dirs: Vec<Crossing>,
    armed: &'s Cell<bool>,
    want_orbit: bool,
    orbit: Vec<[f64; 2]>,
    lo: [f64; 2],
    hi: [f64; 2],
    salt: f64,
    salt_abs: f64,
    result: Option<Ret>,
}

impl Control<Vec<f64>> for Returns<'_, '_, '_> {
    type Error = OdeError;

    fn segment(&mut self, _signs: &mut Vec<f64>, _t: f64, _x: &[f64]) -> Result<Option<Segment>, OdeError> {
        Ok(Some(Segment { t_end: self.dir * self.engine.t_max, directions: self.dirs.clone() }))
    }

    fn step(&mut self, _signs: &Vec<f64>, step: &Step) {
        if !self.want_orbit {
            return;
        }
        // Samples for the polyline; the extrema of each coordinate exactly where the dense
        // output's derivative changes sign (a piecewise-polynomial orbit is crossed in a few
        // long steps, and samples miss its extrema).
        let (lo, hi) = (&mut self.lo, &mut self.hi);
        let mut xs = [0.0; 4];
        let mut ds = [0.0; 4];
        let take = |y: [f64; 2], lo: &mut [f64; 2], hi: &mut [f64; 2]| {
            for i in 0..2 {
                lo[i] = lo[i].min(y[i]);
                hi[i] = hi[i].max(y[i]);
            }
        };
        step.eval_derivative(step.t0, &mut ds);
        let (mut tp, mut dp) = (step.t0, [ds[0], ds[1]]);
        for k in 1..=8 {
            let tk = step.t0 + (step.t1 - step.t0) * k as f64 / 8.0;
            step.eval(tk, &mut xs);
            take([xs[0], xs[1]], lo, hi);
            self.orbit.push(self.engine.x_of([xs[0], xs[1]]));
            step.eval_derivative(tk, &mut ds);
            for i in 0..2 {
                if dp[i] * ds[i] < 0.0 {
                    let (mut a, mut b, da) = (tp, tk, dp[i]);
                    for _ in 0..50 {
                        let m = 0.5 * (a + b);
                        step.eval_derivative(m, &mut ds);
                        if (ds[i] < 0.0) == (da < 0.0) {
                            a = m;
                        } else {
                            b = m;
                        }
                    }
                    step.eval(0.5 * (a + b), &mut xs);
                    take([xs[0], xs[1]], lo, hi);
                }
            }
            step.eval_derivative(tk, &mut ds);
            tp = tk;
            dp = [ds[0], ds[1]];
        }
    }

    fn event(&mut self, signs: &mut Vec<f64>, t: f64, state: &mut Vec<f64>, stop: &Stop) -> Result<Action, OdeError> {
        let (sec, en) = (self.sec, self.engine);
        let ret = match *stop {
            Stop::End => Ret::Timeout,
            Stop::Event { index: 0, .. } => {
                let y = [state[0], state[1]];
                let zh = dot([y[0] - sec.p[0], y[1] - sec.p[1]], sec.d);
                if sec.ray && zh <= 0.0 {
                    // The other half of the line: go on, re-armed after leaving it.
                    self.armed.set(false);
                    return Ok(Action::Continue);
                }
                let log_int = state[2] + self.salt;
                let l = en.w.sides();
                Ret::Hit(Hit {
                    z: zh,
                    t: t.abs(),
                    log_mu: self.dir * log_int,
                    abs_div: state[3].abs() + self.salt_abs,
                    orbit: std::mem::take(&mut self.orbit),
                    amp: [0.5 * (self.hi[0] - self.lo[0]) * l[0], 0.5 * (self.hi[1] - self.lo[1]) * l[1]],
                })
            }
            Stop::Event { index: 1, .. } => Ret::Rest,
            Stop::Event { index, .. } if index < 6 => Ret::Left,
            Stop::Event { index, .. } => {
                let k = index - 6;
                let x = en.x_of([state[0], state[1]]);
                let n = en.sys.switching_gradient(k, x);
                let a = dot(n, en.sys.f_signed(0.0, x, signs));
                signs[k] = -signs[k];
                let b = dot(n, en.sys.f_signed(0.0, x, signs));
                if !(a * b > 0.0) {
                    Ret::Sliding
                } else {
                    let r = (b / a).ln();
                    self.salt += r;
                    self.salt_abs += r.abs();
                    return Ok(Action::Continue);
                }
            }
        };
        self.result = Some(ret);
        Ok(Action::Stop)
    }
}

/// A closed sample orbit of a ray scan: its start on the ray, period, half-ranges, polyline.
struct Sample {
    z: f64,
    t: f64,
    amp: [f64; 2],
    orbit: Vec<[f64; 2]>,
}

/// Scans a ray from a non-hyperbolic equilibrium for a family of closed orbits around it.
fn scan_family(eng: &Engine<'_>, e: [f64; 2], all: &[[f64; 2]]) -> Option<OrbitFamily> {
    let w = &eng.w;
    let yu = w.to_unit(e);
    let signs0: Vec<f64> = vec![1.0; eng.nsw];
    // The axis direction with the longest run to the window's edge.
    let mut best: Option<([f64; 2], f64)> = None;
    for d in [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]] {
        let r = [0usize, 1].iter().filter(|&&i| d[i] != 0.0).map(|&i| 0.5 - d[i] * yu[i]).fold(f64::INFINITY, f64::min);
        if r > 1e-6 && best.is_none_or(|b| r > b.1) {
            best = Some((d, r));
        }
    }
    let (d, reach) = best?;
    let normal = [-d[1], d[0]];
    // One sample orbit: Some(Some(orbit)) closed, Some(None) not closed (or not around e),
    // None undetermined (no return in time, or not transversal to the ray).
    let sample = |z: f64| -> Option<Option<Sample>> {
        let y = [yu[0] + z * d[0], yu[1] + z * d[1]];
        let x = eng.x_of(y);
        let s = eng.initial_signs(x, 1.0).unwrap_or_else(|| signs0.clone());
        let f = eng.f_unit(x, &s);
        let fn_ = dot(f, normal);
        if !(fn_.abs() >= 0.05 * norm(f)) {
            return None;
        }
        let n = if fn_ > 0.0 { normal } else { [-normal[0], -normal[1]] };
        let sec = Section { p: yu, n, d, ray: true };
        match eng.ret2(&sec, z, 1.0, true) {
            Ok((h, ez, el)) => Some((closed_neutral(&h, z, ez, el) && encloses(&h.orbit, e)).then_some(Sample {
                z,
                t: h.t,
                amp: h.amp,
                orbit: h.orbit,
            })),
            Err(Ret::Timeout) => None,
            Err(_) => Some(None),
        }
    };
    let mut orbits: Vec<Sample> = Vec::new();
    let mut bad = None;
    let radii = std::iter::once(1e-3).chain((1..16).map(|k| k as f64 / 16.0));
    for frac in radii {
        let z = frac * reach;
        match sample(z) {
            Some(Some(o)) => orbits.push(o),
            Some(None) => {
                bad = Some(z);
                break;
            }
            None => {}
        }
    }
    // Where the family ends (an orbit that leaves the window, does not close, or slides), the
    // boundary is approached by bisection between the last closed sample and the first bad one.
    if let (Some(mut zb), Some(last)) = (bad, orbits.last().map(|o| o.z)) {
        let mut zg = last;
        for _ in 0..8 {
            let zm = 0.5 * (zg + zb);
            match sample(zm) {
                Some(Some(o)) => {
                    zg = zm;
                    orbits.push(o);
                }
                Some(None) => zb = zm,
                None => break,
            }
        }
    }
    orbits.sort_by(|a, b| a.z.total_cmp(&b.z));
    if orbits.len() < 3 {
        return None;
    }
    let outer = &orbits[orbits.len() - 1].orbit;
    let encl: Vec<[f64; 2]> = all.iter().copied().filter(|p| encloses(outer, *p)).collect();
    let periods: Vec<f64> = orbits.iter().map(|o| o.t).collect();
    let amplitudes: Vec<[f64; 2]> = orbits.iter().map(|o| o.amp).collect();
    Some(OrbitFamily {
        centre: Some(e),
        encloses: encl,
        period_range: [
            periods.iter().copied().fold(f64::INFINITY, f64::min),
            periods.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ],
        amplitude_range: [amplitudes[0], amplitudes[amplitudes.len() - 1]],
        orbits: orbits.into_iter().map(|o| o.orbit).collect(),
        periods,
        amplitudes,
    })
}

/// Adds a verified member orbit to the family around the same equilibria (or starts one).
fn add_member(families: &mut Vec<OrbitFamily>, all: &[[f64; 2]], period: f64, amp: [f64; 2], orbit: Vec<[f64; 2]>) {
    let encl: Vec<[f64; 2]> = all.iter().copied().filter(|p| encloses(&orbit, *p)).collect();
    if let Some(f) = families.iter_mut().find(|f| f.encloses == encl) {
        f.period_range = [f.period_range[0].min(period), f.period_range[1].max(period)];
        // Nested orbits (they do not cross): the new one goes after those it encloses.
        let pos =
            f.orbits.iter().position(|o| !o.first().is_some_and(|p| encloses(&orbit, *p))).unwrap_or(f.orbits.len());
        f.orbits.insert(pos, orbit);
        f.periods.insert(pos, period);
        f.amplitudes.insert(pos, amp);
        f.amplitude_range = [f.amplitudes[0], f.amplitudes[f.amplitudes.len() - 1]];
        return;
    }
    families.push(OrbitFamily {
        centre: (encl.len() == 1).then(|| encl[0]),
        encloses: encl,
        period_range: [period, period],
        amplitude_range: [amp, amp],
        orbits: vec![orbit],
        periods: vec![period],
        amplitudes: vec![amp],
    });
}

/// Finds the closed orbits of an autonomous field in the window: limit cycles, families of closed
/// orbits, and closed orbits without a verdict. `time_scale` is the field's time scale
/// ([`crate::portrait::time_scale`]).
///
/// # Errors
/// Integration failures of the search transients other than divergence.
pub fn closed_orbits(
    sys: &dyn Field,
    w: &Window,
    eq: &Equilibria,
    time_scale: f64,
) -> Result<ClosedOrbits, PhaseError> {
    let mut out = ClosedOrbits::default();
    if eq.field_vanishes || !(time_scale.is_finite() && time_scale > 0.0) {
        return Ok(out);
    }
    let grid_speed = w.grid(40).iter().map(|p| norm(w.vec_to_unit(sys.f(0.0, *p)))).fold(0.0, f64::max);
    let transient = 60.0 * time_scale;
    let eng =
        Engine { sys, w: *w, nsw: sys.switching(w.centre()).len(), rest: 1e-7 * grid_speed, t_max: 2.0 * transient };
    let all: Vec<[f64; 2]> = eq.points.iter().map(|e| e.x).collect();
    for e in eq.points.iter().filter(|e| !e.kind.is_hyperbolic()) {
        if let Some(f) = scan_family(&eng, e.x, &all) {
            out.families.push(f);
        }
    }
    let starts = w.grid(6);
    let mut candidates: Vec<(f64, [f64; 2])> = Vec::new();
    let l = w.sides();
    for dir in [1.0, -1.0] {
        let ends: Vec<Option<[f64; 2]>> = starts
            .par_iter()
            .map(|&x0| {
                let opts = TrajectoryOptions {
                    duration: dir * transient,
                    ode: Options {
                        rtol: 1e-9,
                        atol: 1e-12 * l[0].min(l[1]),
                        divergence_bound: 1e6
                            * (w.x1[0].abs().max(w.x1[1].abs()).max(w.x2[0].abs()).max(w.x2[1].abs()) + w.size()),
                        ..Default::default()
                    },
                    field_scale: eq.field_scale,
                    samples_per_step: 1,
                    stop_at_window: true,
                    // A search transient: a field whose switching frequency grows without
                    // bound (a relay with light damping) is not worth more than this.
                    max_switches: 10_000,
                };
                match trajectory(sys, w, 0.0, x0, &opts) {
                    Ok(tr) if tr.end == End::Time => tr.x.last().copied(),
                    _ => None,
                }
            })
            .collect();
        for e in ends.into_iter().flatten() {
            if all.iter().any(|q| w.unit_dist(e, *q) < 1e-3) {
                continue;
            }
            candidates.push((dir, e));
        }
    }
    let near = |orbit: &[[f64; 2]], p: [f64; 2]| polyline_distance(w, orbit, p) < 1e-3;
    // First returns of candidates that led to no closed orbit: a later candidate on one of them
    // (the transients of a slow spiral end on nearly the same loop) would only repeat the search.
    let mut tried: Vec<(f64, Vec<[f64; 2]>)> = Vec::new();
    for (dir, p) in candidates {
        if out.families.iter().any(|f| f.orbits.last().is_some_and(|o| encloses(o, p) || near(o, p)))
            || out.families.iter().any(|f| f.orbits.iter().any(|o| near(o, p)))
            || out.limit_cycles.iter().any(|c| near(&c.orbit, p))
            || out.unverified.iter().any(|c| near(&c.orbit, p))
            || tried.iter().any(|(d, o)| *d == dir && near(o, p))
        {
            continue;
        }
        let f = w.vec_to_unit(sys.f(0.0, p));
        let fl = norm(f);
        if !(fl > 0.0) {
            continue;
        }
        let n = [f[0] / fl, f[1] / fl];
        let sec = Section { p: w.to_unit(p), n, d: [-n[1], n[0]], ray: false };
        let Some(zs) = eng.secant(&sec, 0.0, dir) else {
            if let Ret::Hit(h) = eng.ret(&sec, 0.0, dir, 1e-9, true) {
                tried.push((dir, h.orbit));
            }
            continue;
        };
        // A slowly attracting orbit: the transients end away from it, and their secant
        // iterations converge to an orbit already classified.
        let xs = w.from_unit([sec.p[0] + zs * sec.d[0], sec.p[1] + zs * sec.d[1]]);
        let known = |o: &[[f64; 2]]| polyline_distance(w, o, xs) < 1e-6;
        if out.limit_cycles.iter().any(|c| known(&c.orbit))
            || out.unverified.iter().any(|c| known(&c.orbit))
            || out.families.iter().any(|f| f.orbits.iter().any(|o| known(o)))
        {
            continue;
        }
        let found = verdict(&eng, &sec, zs, dir);
        match found {
            Some(Verdict::Cycle(c)) => out.limit_cycles.push(c),
            Some(Verdict::Member { period, amplitude, orbit }) => {
                add_member(&mut out.families, &all, period, amplitude, orbit)
            }
            Some(Verdict::Unverified(u)) => out.unverified.push(u),
            None => {
                if let Ret::Hit(h) = eng.ret(&sec, 0.0, dir, 1e-9, true) {
                    tried.push((dir, h.orbit));
                }
            }
        }
    }
    out.limit_cycles.sort_by(|a, b| a.amplitude[0].total_cmp(&b.amplitude[0]));
    Ok(out)
}

/// The verified limit cycles of [`closed_orbits`].
///
/// # Errors
/// As [`closed_orbits`].
pub fn limit_cycles(
    sys: &dyn Field,
    w: &Window,
    eq: &Equilibria,
    time_scale: f64,
) -> Result<Vec<LimitCycle>, PhaseError> {
    Ok(closed_orbits(sys, w, eq, time_scale)?.limit_cycles)
}
