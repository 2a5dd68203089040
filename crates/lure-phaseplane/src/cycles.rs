//! Limit cycles in the window.
//!
//! Trajectories from a grid of starts are integrated forward (attracting cycles) and backward
//! (repelling ones) past their transients; an end point that is neither at rest nor outside the
//! window defines a Poincaré section (the line through it normal to the flow), on which the
//! return map $P$ is solved for its fixed point by the secant method. The cycle's period is the
//! return time and its nontrivial Floquet multiplier $\mu = P'(z^*)$; it is stable when
//! $|\mu| < 1$ in forward time (a cycle found backward has $\mu_{\text{forward}} = 1/\mu_{\text{backward}}$).

use crate::error::PhaseError;
use crate::system::{Field, Window};
use crate::trajectory::{trajectory, End, TrajectoryOptions};
use lure_sim::{integrate, Crossing, Options, Stop};
use rayon::prelude::*;

/// A limit cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitCycle {
    /// Period, s.
    pub period: f64,
    /// Stable in forward time.
    pub stable: bool,
    /// The nontrivial Floquet multiplier (forward time).
    pub multiplier: f64,
    /// Half the range of $x_1$ and of $x_2$ on the orbit.
    pub amplitude: [f64; 2],
    /// The orbit as a closed polyline.
    pub orbit: Vec<[f64; 2]>,
}

struct Section {
    p: [f64; 2],
    n: [f64; 2],
    d: [f64; 2],
    scale: f64,
}

/// One return to the section: the coordinate along it and the time, or `None`.
fn ret(
    sys: &dyn Field,
    sec: &Section,
    z: f64,
    dir: f64,
    t_max: f64,
    ode: &Options,
    orbit: Option<&mut Vec<[f64; 2]>>,
) -> Option<(f64, f64)> {
    let x0 = [sec.p[0] + z * sec.d[0], sec.p[1] + z * sec.d[1]];
    let mut pts = Vec::new();
    let want = orbit.is_some();
    let rhs = &mut |t: f64, x: &[f64], dx: &mut [f64]| {
        let f = sys.f(t, [x[0], x[1]]);
        dx[0] = f[0];
        dx[1] = f[1];
    };
    // Leave the section first (a short flight without the guard), so that the start point, on
    // the section to rounding, is not reported as a return.
    let f0 = sys.f(0.0, x0);
    let t_skip = 1e-3 * sec.scale / f0[0].hypot(f0[1]).max(f64::MIN_POSITIVE);
    let mut record = |s: &lure_sim::dopri::Step| {
        if want {
            let mut xs = [0.0; 2];
            for k in 1..=8 {
                s.eval(s.t0 + (s.t1 - s.t0) * k as f64 / 8.0, &mut xs);
                pts.push(xs);
            }
        }
    };
    let first =
        integrate(rhs, 0.0, &x0, dir * t_skip.min(0.01 * t_max), ode, &[], &mut |_, _, _| {}, &mut record).ok()?;
    let out = integrate(
        rhs,
        first.t,
        &first.x,
        dir * t_max,
        ode,
        &[Crossing::Rising],
        &mut |_, x, g| g[0] = dir * ((x[0] - sec.p[0]) * sec.n[0] + (x[1] - sec.p[1]) * sec.n[1]),
        &mut record,
    )
    .ok()?;
    if let Some(o) = orbit {
        o.push(x0);
        o.extend(pts);
    }
    match out.stop {
        Stop::Event { .. } => {
            let x = [out.x[0] - sec.p[0], out.x[1] - sec.p[1]];
            Some((x[0] * sec.d[0] + x[1] * sec.d[1], out.t.abs()))
        }
        Stop::End => None,
    }
}

/// Finds limit cycles of an autonomous field in the window.
///
/// # Errors
/// Integration failures other than divergence.
pub fn limit_cycles(
    sys: &dyn Field,
    w: &Window,
    field_scale: f64,
    equilibria: &[[f64; 2]],
) -> Result<Vec<LimitCycle>, PhaseError> {
    let starts = w.grid(6);
    let ode = Options { rtol: 1e-11, atol: 1e-12, ..Default::default() };
    let mut candidates: Vec<(f64, [f64; 2])> = Vec::new();
    // Transient long enough for many revolutions at the field's speed.
    let transient = 60.0 * w.size() / field_scale.max(1e-12);
    let transient = transient.clamp(20.0, 400.0);
    for dir in [1.0, -1.0] {
        let ends: Vec<Option<[f64; 2]>> = starts
            .par_iter()
            .map(|&x0| {
                let opts = TrajectoryOptions {
                    duration: dir * transient,
                    ode: Options { rtol: 1e-9, atol: 1e-11, ..Default::default() },
                    field_scale,
                    samples_per_step: 1,
                    stop_at_window: true,
                    // A search transient: a field whose switching frequency grows without
                    // bound (a relay with light damping) is not worth 400 s of it.
                    max_switches: 10_000,
                };
                match trajectory(sys, w, 0.0, x0, &opts) {
                    Ok(tr) if tr.end == End::Time => tr.x.last().copied(),
                    _ => None,
                }
            })
            .collect();
        for e in ends.into_iter().flatten() {
            if equilibria.iter().any(|q| (e[0] - q[0]).hypot(e[1] - q[1]) < 1e-3 * w.size()) {
                continue;
            }
            candidates.push((dir, e));
        }
    }
    let mut cycles: Vec<LimitCycle> = Vec::new();
    for (dir, p) in candidates {
        if cycles.iter().any(|c| c.orbit.iter().any(|q| (q[0] - p[0]).hypot(q[1] - p[1]) < 1e-3 * w.size())) {
            continue;
        }
        let f = sys.f(0.0, p);
        let fl = f[0].hypot(f[1]);
        if fl == 0.0 {
            continue;
        }
        let n = [f[0] / fl, f[1] / fl];
        let sec = Section { p, n, d: [-n[1], n[0]], scale: w.size() };
        let t_max = 4.0 * transient;
        // Secant iteration on g(z) = P(z) - z.
        let h = 1e-4 * w.size();
        let (mut z0, mut z1) = (0.0, h);
        let Some((p0, _)) = ret(sys, &sec, z0, dir, t_max, &ode, None) else { continue };
        let Some((p1, _)) = ret(sys, &sec, z1, dir, t_max, &ode, None) else { continue };
        let (mut g0, mut g1) = (p0 - z0, p1 - z1);
        let mut ok = false;
        for _ in 0..40 {
            if g1.abs() <= 1e-12 * w.size() {
                ok = true;
                break;
            }
            if g1 == g0 {
                break;
            }
            let z2 = z1 - g1 * (z1 - z0) / (g1 - g0);
            let Some((p2, _)) = ret(sys, &sec, z2, dir, t_max, &ode, None) else { break };
            z0 = z1;
            g0 = g1;
            z1 = z2;
            g1 = p2 - z2;
        }
        if !ok {
            continue;
        }
        let dz = 1e-6 * w.size();
        let (Some((pp, _)), Some((pm, _))) =
            (ret(sys, &sec, z1 + dz, dir, t_max, &ode, None), ret(sys, &sec, z1 - dz, dir, t_max, &ode, None))
        else {
            continue;
        };
        let mu_dir = (pp - pm) / (2.0 * dz);
        let mut orbit = Vec::new();
        let Some((_, period)) = ret(sys, &sec, z1, dir, t_max, &ode, Some(&mut orbit)) else { continue };
        if !orbit.iter().all(|q| w.contains(*q)) {
            continue;
        }
        let multiplier = if dir > 0.0 { mu_dir } else { 1.0 / mu_dir };
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for q in &orbit {
            for i in 0..2 {
                lo[i] = lo[i].min(q[i]);
                hi[i] = hi[i].max(q[i]);
            }
        }
        // The return map of a planar flow preserves orientation, so a true cycle's multiplier
        // is positive; a non-positive one, or an "orbit" collapsed to a point, is the secant
        // converging on a spiral that winds ever faster into a (pseudo-)equilibrium (seen for
        // x'' = -x' - 10 sgn(x), whose switching frequency grows without bound).
        let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        if !(multiplier > 0.0) || !(extent > 1e-6 * w.size()) {
            continue;
        }
        cycles.push(LimitCycle {
            period,
            stable: multiplier.abs() < 1.0,
            multiplier,
            amplitude: [0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1])],
            orbit,
        });
    }
    cycles.sort_by(|a, b| a.amplitude[0].total_cmp(&b.amplitude[0]));
    Ok(cycles)
}
