//! A whole phase portrait: equilibria, separatrices, trajectories, nullclines, limit cycles.

use crate::cycles::{limit_cycles, LimitCycle};
use crate::equilibria::{equilibria, Equilibria, Kind};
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
    /// Integration time of each.
    pub duration: f64,
    /// Whether to search for limit cycles.
    pub cycles: bool,
}

impl Default for PortraitOptions {
    fn default() -> Self {
        PortraitOptions { trajectories: 64, duration: 20.0, cycles: true }
    }
}

/// A computed portrait.
#[derive(Debug, Clone, PartialEq)]
pub struct Portrait {
    /// The window.
    pub window: Window,
    /// Equilibria and curves of equilibria.
    pub equilibria: Equilibria,
    /// Separatrices of the saddles (stable manifolds integrated backward, unstable forward).
    pub separatrices: Vec<Trajectory>,
    /// Trajectories from the start grid.
    pub trajectories: Vec<Trajectory>,
    /// Nullclines $f_1 = 0$ and $f_2 = 0$ as segments.
    pub nullclines: [Vec<[[f64; 2]; 2]>; 2],
    /// Limit cycles.
    pub limit_cycles: Vec<LimitCycle>,
}

/// Computes a portrait of an autonomous field.
///
/// # Errors
/// A field that is not finite on the window; integration failures.
pub fn portrait(sys: &dyn Field, w: &Window, opts: &PortraitOptions) -> Result<Portrait, PhaseError> {
    if !(opts.duration.is_finite() && opts.duration > 0.0) {
        return Err(PhaseError::Invalid {
            field: "duration",
            reason: format!("must be a finite number > 0 (got {})", opts.duration),
        });
    }
    let eq = equilibria(sys, w)?;
    let scale = eq.field_scale;
    // A step bound so that drawn trajectories stay smooth where the field is simple (a
    // constant field takes huge steps otherwise, and the polyline shows them).
    let d = TrajectoryOptions::default();
    let topts = TrajectoryOptions {
        duration: opts.duration,
        field_scale: scale,
        ode: lure_sim::Options { max_step: opts.duration / 400.0, ..d.ode },
        ..d
    };
    let mut seps = Vec::new();
    for e in eq.points.iter().filter(|e| e.kind == Kind::Saddle) {
        let eps = 1e-6 * w.size();
        for (k, dir) in [(0usize, -1.0), (1usize, 1.0)] {
            // eigenvalue 0 is the negative (stable) one: integrate backward from it.
            let v = e.eigenvectors[k];
            for s in [1.0, -1.0] {
                let x0 = [e.x[0] + s * eps * v[0], e.x[1] + s * eps * v[1]];
                let o = TrajectoryOptions { duration: dir * opts.duration, ..topts };
                seps.push(trajectory(sys, w, 0.0, x0, &o)?);
            }
        }
    }
    let side = (opts.trajectories as f64).sqrt().ceil().max(1.0) as usize;
    let starts: Vec<[f64; 2]> = w.grid(side).into_iter().take(opts.trajectories).collect();
    let trajs: Vec<Trajectory> =
        starts.par_iter().map(|&x0| trajectory(sys, w, 0.0, x0, &topts)).collect::<Result<_, _>>()?;
    let ncl = nullclines(sys, w, 120);
    let cycles = if opts.cycles {
        let pts: Vec<[f64; 2]> = eq.points.iter().map(|e| e.x).collect();
        limit_cycles(sys, w, scale, &pts)?
    } else {
        Vec::new()
    };
    Ok(Portrait {
        window: *w,
        equilibria: eq,
        separatrices: seps,
        trajectories: trajs,
        nullclines: ncl,
        limit_cycles: cycles,
    })
}
