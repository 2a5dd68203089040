//! A whole phase portrait: equilibria, separatrices, trajectories, nullclines, closed orbits.
//!
//! Every horizon and step bound is a multiple of the field's own time scale $T$
//! ([`time_scale`]), and every distance is in window coordinates, so a portrait of
//! $\dot x = c\\,f(x)$ on any window is the portrait of $\dot x = f(x)$ with times divided by
//! $c$, and that of $f$ rescaled in amplitude with the window is the same picture.

use crate::cycles::{closed_orbits, LimitCycle, OrbitFamily, UnverifiedOrbit};
use crate::equilibria::{equilibria, Equilibria, Kind, Nature};
use crate::error::PhaseError;
use crate::nullclines::nullclines;
use crate::system::{Field, Window};
use crate::trajectory::{trajectory, Trajectory, TrajectoryOptions};
use rayon::prelude::*;

/// Options of [`portrait`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PortraitOptions {
    /// Number of trajectories (started on a square grid, forward and backward).
    pub trajectories: usize,
    /// Integration time of each, s; `None`: $20\\,T$, $T$ the field's [`time_scale`].
    pub duration: Option<f64>,
    /// Whether to search for closed orbits (limit cycles and families).
    pub cycles: bool,
}

impl Default for PortraitOptions {
    fn default() -> Self {
        PortraitOptions { trajectories: 64, duration: None, cycles: true }
    }
}

/// A computed portrait.
#[derive(Debug, Clone, PartialEq)]
pub struct Portrait {
    /// The window.
    pub window: Window,
    /// Equilibria and curves of equilibria.
    pub equilibria: Equilibria,
    /// The field's time scale $T$ ([`time_scale`]).
    pub time_scale: f64,
    /// Separatrices of the saddles (stable manifolds integrated backward, unstable forward).
    pub separatrices: Vec<Trajectory>,
    /// Trajectories from the start grid.
    pub trajectories: Vec<Trajectory>,
    /// Nullclines $f_1 = 0$ and $f_2 = 0$ as segments.
    pub nullclines: [Vec<[[f64; 2]; 2]>; 2],
    /// Verified limit cycles (isolated closed orbits).
    pub limit_cycles: Vec<LimitCycle>,
    /// Families of closed orbits (continua, as around a centre of a conservative system).
    pub families: Vec<OrbitFamily>,
    /// Closed orbits found but neither verified as isolated nor as members of a family.
    pub unverified_orbits: Vec<UnverifiedOrbit>,
}

/// The field's time scale $T$ on the window.
///
/// From the linearisations: the largest $1/|\operatorname{Re}\lambda|$ over the decided real
/// parts and $1/|\lambda|$ over the purely imaginary pairs of the smooth equilibria (the slowest
/// linear decay, growth or rotation); from the field: $T_f = 1/\operatorname{median}\\|f\\|$ over
/// a $40\times40$ grid, $f$ in window coordinates (the time to cross the window at a typical
/// speed). $T$ is the linear one clamped to $[T_f/10, 10\\,T_f]$ (a nearly zero eigenvalue does
/// not make horizons unbounded), or $T_f$ without one. Both scale as $1/c$ under
/// $f \to c f$ and are invariant under rescaling $x$ with the window. A field that vanishes on
/// the grid has $T = 1$.
pub fn time_scale(sys: &dyn Field, w: &Window, eq: &Equilibria) -> f64 {
    let mut speeds: Vec<f64> =
        w.grid(40).iter().map(|p| w.vec_to_unit(sys.f(0.0, *p))).map(|v| v[0].hypot(v[1])).collect();
    speeds.retain(|v| v.is_finite());
    speeds.sort_by(f64::total_cmp);
    let med = speeds.get(speeds.len() / 2).copied().unwrap_or(0.0);
    let top = speeds.last().copied().unwrap_or(0.0);
    let speed = if med > 0.0 { med } else { top };
    if !(speed > 0.0) {
        return 1.0;
    }
    let tf = 1.0 / speed;
    let mut tl: f64 = 0.0;
    for e in eq.points.iter().filter(|e| e.nature == Nature::Smooth) {
        for ((l, tol), zero) in e.eigenvalues.iter().zip(e.eigenvalue_tolerance).zip(e.zero_tolerance) {
            if l.re.abs() > tol {
                tl = tl.max(1.0 / l.re.abs());
            } else if l.norm() > zero {
                tl = tl.max(1.0 / l.norm());
            }
        }
    }
    if tl > 0.0 && tl.is_finite() {
        tl.clamp(tf / 10.0, 10.0 * tf)
    } else {
        tf
    }
}

/// Computes a portrait of an autonomous field.
///
/// # Errors
/// A field that is not finite on the window; an invalid duration; integration failures.
pub fn portrait(sys: &dyn Field, w: &Window, opts: &PortraitOptions) -> Result<Portrait, PhaseError> {
    if let Some(d) = opts.duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(PhaseError::Invalid {
                field: "duration",
                reason: format!("must be a finite number > 0 (got {d})"),
            });
        }
    }
    let eq = equilibria(sys, w)?;
    let t_scale = time_scale(sys, w, &eq);
    let duration = opts.duration.unwrap_or(20.0 * t_scale);
    let scale = eq.field_scale;
    let l = w.sides();
    // A step bound so that drawn trajectories stay smooth where the field is simple (a
    // constant field takes huge steps otherwise, and the polyline shows them).
    let d = TrajectoryOptions::default();
    let far = w.x1[0].abs().max(w.x1[1].abs()).max(w.x2[0].abs()).max(w.x2[1].abs()) + w.size();
    let topts = TrajectoryOptions {
        duration,
        field_scale: scale,
        ode: lure_ode::Options {
            max_step: duration / 400.0,
            atol: 1e-2 * d.ode.rtol * l[0].min(l[1]),
            divergence_bound: 1e6 * far,
            ..d.ode
        },
        ..d
    };
    let mut seps = Vec::new();
    if !eq.field_vanishes {
        for e in eq.points.iter().filter(|e| e.kind == Kind::Saddle && e.nature == Nature::Smooth) {
            for (k, dir) in [(0usize, -1.0), (1usize, 1.0)] {
                // eigenvalue 0 is the negative (stable) one: integrate backward from it.
                let v = e.eigenvectors[k];
                let eps = 1e-6 / w.vec_to_unit(v)[0].hypot(w.vec_to_unit(v)[1]).max(f64::MIN_POSITIVE);
                for s in [1.0, -1.0] {
                    let x0 = [e.x[0] + s * eps * v[0], e.x[1] + s * eps * v[1]];
                    let o = TrajectoryOptions { duration: dir * duration, ..topts };
                    seps.push(trajectory(sys, w, 0.0, x0, &o)?);
                }
            }
        }
    }
    let side = (opts.trajectories as f64).sqrt().ceil().max(1.0) as usize;
    let starts: Vec<[f64; 2]> = w.grid(side).into_iter().take(opts.trajectories).collect();
    let trajs: Vec<Trajectory> = if eq.field_vanishes {
        Vec::new()
    } else {
        starts.par_iter().map(|&x0| trajectory(sys, w, 0.0, x0, &topts)).collect::<Result<_, _>>()?
    };
    let ncl = nullclines(sys, w, 120);
    let orbits = if opts.cycles { closed_orbits(sys, w, &eq, t_scale)? } else { Default::default() };
    Ok(Portrait {
        window: *w,
        equilibria: eq,
        time_scale: t_scale,
        separatrices: seps,
        trajectories: trajs,
        nullclines: ncl,
        limit_cycles: orbits.limit_cycles,
        families: orbits.families,
        unverified_orbits: orbits.unverified,
    })
}
