//! Trajectories in the window, forward or backward, with Filippov sliding on the switching
//! curves of discontinuous fields.
//!
//! A trajectory stops at the window's edge, near an equilibrium (speed below $10^{-7}$ of the
//! field's scale), or at the time limit. For a field with `sgn` terms each switching curve
//! $s_k(x) = 0$ is a guard; at a crossing the one-sided fields $f^\pm$ decide: if both point into
//! the curve ($\nabla s\cdot f^+ < 0 < \nabla s\cdot f^-$) the state slides along it with
//! Filippov's convex combination $f_s = \alpha f^+ + (1-\alpha)f^-$,
//! $\alpha = \nabla s\cdot f^- / (\nabla s\cdot f^- - \nabla s\cdot f^+)$, until $\alpha$ leaves
//! $[0, 1]$ (Filippov, *Differential Equations with Discontinuous Righthand Sides*, 1988, §2.4).

use crate::error::PhaseError;
use crate::system::{Field, Window};
use lure_ode::{drive, Action, Control, Crossing, Options, Segment, Step, Stop};

/// Why a trajectory ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum End {
    /// It left the window.
    Window,
    /// It came to rest at an equilibrium.
    Equilibrium,
    /// The time limit.
    Time,
    /// Switches accumulated (Zeno behaviour): the trajectory ends at the accumulation time
    /// (the last point), where a Filippov solution arrives in finite time.
    Zeno,
}

/// A computed trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Times (ascending for forward, descending for backward integration).
    pub t: Vec<f64>,
    /// States.
    pub x: Vec<[f64; 2]>,
    /// Why it ended.
    pub end: End,
    /// Intervals $[t_0, t_1]$ of sliding motion.
    pub sliding: Vec<[f64; 2]>,
}

/// Options of [`trajectory`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryOptions {
    /// Time span (negative for backward integration).
    pub duration: f64,
    /// Integrator tolerances.
    pub ode: Options,
    /// Field scale for the rest test ($\max\\|f\\|$ on the window).
    pub field_scale: f64,
    /// Number of dense-output samples per step.
    pub samples_per_step: usize,
    /// Stop when the state leaves the window.
    pub stop_at_window: bool,
    /// Switching budget: more switches end the trajectory as [`End::Zeno`] (default 100 000).
    pub max_switches: usize,
}

impl Default for TrajectoryOptions {
    fn default() -> Self {
        TrajectoryOptions {
            duration: 20.0,
            ode: Options { rtol: 1e-8, atol: 1e-10, ..Default::default() },
            field_scale: 1.0,
            samples_per_step: 4,
            stop_at_window: true,
            max_switches: 100_000,
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
enum Mode {
    Signs(Vec<f64>),
    Sliding { signs: Vec<f64>, k: usize },
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn field(sys: &dyn Field, mode: &Mode, t: f64, x: [f64; 2]) -> [f64; 2] {
    match mode {
        Mode::Signs(s) => {
            if s.is_empty() {
                sys.f(t, x)
            } else {
                sys.f_signed(t, x, s)
            }
        }
        Mode::Sliding { signs, k } => {
            let (fp, fm) = one_sided(sys, signs, *k, t, x);
            let n = sys.switching_gradient(*k, x);
            let (a, b) = (dot(n, fp), dot(n, fm));
            let alpha = if b - a != 0.0 { (b / (b - a)).clamp(0.0, 1.0) } else { 0.5 };
            [alpha * fp[0] + (1.0 - alpha) * fm[0], alpha * fp[1] + (1.0 - alpha) * fm[1]]
        }
    }
}

/// $|f|$: the plain square root when the squares neither overflow nor underflow, `hypot`
/// otherwise.
#[inline]
fn norm(f: [f64; 2]) -> f64 {
    let ss = f[0] * f[0] + f[1] * f[1];
    if ss.is_finite() && ss > f64::MIN_POSITIVE / f64::EPSILON {
        ss.sqrt()
    } else {
        f[0].hypot(f[1])
    }
}

/// What counts as zero in $\nabla s\cdot f^\pm$: rounding of the products.
fn tangency(n: [f64; 2], fp: [f64; 2], fm: [f64; 2]) -> f64 {
    1e-10 * n[0].hypot(n[1]) * fp[0].hypot(fp[1]).max(fm[0].hypot(fm[1]))
}

fn one_sided(sys: &dyn Field, signs: &[f64], k: usize, t: f64, x: [f64; 2]) -> ([f64; 2], [f64; 2]) {
    let mut sp = signs.to_vec();
    sp[k] = 1.0;
    let mut sm = signs.to_vec();
    sm[k] = -1.0;
    (sys.f_signed(t, x, &sp), sys.f_signed(t, x, &sm))
}

/// Integrates one trajectory from `x0` at `t0`.
///
/// # Errors
/// Integrator failures (divergence is reported as leaving the window when the window stop is
/// on).
pub fn trajectory(
    sys: &dyn Field,
    w: &Window,
    t0: f64,
    x0: [f64; 2],
    opts: &TrajectoryOptions,
) -> Result<Trajectory, PhaseError> {
    let t_end = t0 + opts.duration;
    let sw0 = sys.switching(x0);
    let dir0 = if opts.duration >= 0.0 { 1.0 } else { -1.0 };
    let mut signs0: Vec<f64> = sw0.iter().map(|v| if *v >= 0.0 { 1.0 } else { -1.0 }).collect();
    let mut slide0 = None;
    // A start exactly on a switching curve: take the side the motion enters (or slide).
    for k in 0..signs0.len() {
        if sw0[k] == 0.0 {
            let (fp, fm) = one_sided(sys, &signs0, k, t0, x0);
            let n = sys.switching_gradient(k, x0);
            let (a, b) = (dir0 * dot(n, fp), dir0 * dot(n, fm));
            if a > 0.0 {
                signs0[k] = 1.0;
            } else if b < 0.0 {
                signs0[k] = -1.0;
            } else if a < 0.0 && b > 0.0 {
                slide0 = Some(k);
            }
        }
    }
    let mode = match slide0 {
        Some(k) => Mode::Sliding { signs: signs0, k },
        None => Mode::Signs(signs0),
    };
    let tr = Trajectory { t: vec![t0], x: vec![x0], end: End::Time, sliding: Vec::new() };
    let mut ctl = Tracer {
        sys,
        opts,
        tr,
        t_end,
        rest: 1e-7 * opts.field_scale.max(f64::MIN_POSITIVE),
        dirn: if opts.duration >= 0.0 { 1.0 } else { -1.0 },
        switches: 0,
        slide_start: slide0.map(|_| t0),
        recent: std::collections::VecDeque::new(),
        pts: Vec::new(),
    };
    let mut st = Segmented { mode, v0: [0.0; 2], last: std::cell::Cell::new((f64::NAN, [f64::NAN; 2], [0.0f64; 2])) };
    let (rest, dirn) = (ctl.rest, ctl.dirn);
    let run = drive(
        &mut st,
        (t0, vec![x0[0], x0[1]]),
        &opts.ode,
        usize::MAX,
        &mut |st, tt, xx, dx| {
            let p = [xx[0], xx[1]];
            let f = field(sys, &st.mode, tt, p);
            st.last.set((tt, p, f));
            dx[0] = f[0];
            dx[1] = f[1];
        },
        &mut |st, tt, xx, g| {
            let p = [xx[0], xx[1]];
            let big = if opts.stop_at_window { 0.0 } else { f64::INFINITY };
            g[0] = if big == 0.0 { p[0] - w.x1[0] } else { 1.0 };
            g[1] = if big == 0.0 { p[0] - w.x1[1] } else { -1.0 };
            g[2] = if big == 0.0 { p[1] - w.x2[0] } else { 1.0 };
            g[3] = if big == 0.0 { p[1] - w.x2[1] } else { -1.0 };
            // The integrator's last evaluation of a step is at the step's end, where the guards
            // are evaluated next: they reuse it instead of evaluating the field again.
            let f = {
                let (lt, lx, lf) = st.last.get();
                if lt == tt && lx == p {
                    lf
                } else {
                    field(sys, &st.mode, tt, p)
                }
            };
            g[4] = norm(f) - rest;
            match &st.mode {
                Mode::Signs(_) => {
                    let s = sys.switching(p);
                    for (k, v) in s.iter().enumerate() {
                        g[5 + k] = *v;
                    }
                }
                Mode::Sliding { signs, k } => {
                    let (fp, fm) = one_sided(sys, signs, *k, tt, p);
                    let n = sys.switching_gradient(*k, p);
                    let tol = tangency(n, fp, fm);
                    g[5] = dirn * dot(n, fp) - tol;
                    g[6] = dirn * dot(n, fm) + tol;
                    g[7] = dot(f, st.v0);
                }
            }
        },
        &mut ctl,
    );
    match run {
        Ok(run) => {
            let mut tr = ctl.tr;
            if let Some(s0) = ctl.slide_start {
                tr.sliding.push([s0, run.t]);
            }
            Ok(tr)
        }
        Err(PhaseError::Ode(lure_ode::OdeError::Diverged { .. })) if opts.stop_at_window => {
            let mut tr = ctl.tr;
            tr.end = End::Window;
            Ok(tr)
        }
        Err(e) => Err(e),
    }
}

/// A trajectory's state between events: the mode, the velocity at the segment's start (the
/// sliding segment's reversal guard), and the last field evaluation (which the guards reuse).
struct Segmented {
    mode: Mode,
    v0: [f64; 2],
    last: std::cell::Cell<(f64, [f64; 2], [f64; 2])>,
}

/// What [`trajectory`] records while the engine drives it.
struct Tracer<'s, 'o> {
    sys: &'s dyn Field,
    opts: &'o TrajectoryOptions,
    tr: Trajectory,
    t_end: f64,
    rest: f64,
    dirn: f64,
    switches: usize,
    slide_start: Option<f64>,
    recent: std::collections::VecDeque<f64>,
    /// The samples of the current segment.
    pts: Vec<(f64, [f64; 2])>,
}

impl Control<Segmented> for Tracer<'_, '_> {
    type Error = PhaseError;

    fn segment(&mut self, st: &mut Segmented, t: f64, x: &[f64]) -> Result<Option<Segment>, PhaseError> {
        let x = [x[0], x[1]];
        let nsw = self.sys.switching(x).len();
        // Guards: 4 window edges, rest, switching curves (or sliding exits).
        let mut dirs =
            vec![Crossing::Falling, Crossing::Rising, Crossing::Falling, Crossing::Rising, Crossing::Falling];
        match &st.mode {
            Mode::Signs(_) => dirs.extend(std::iter::repeat_n(Crossing::Both, nsw)),
            // Sliding exits, and a reversal of the sliding direction (guard 7).
            Mode::Sliding { .. } => dirs.extend([Crossing::Rising, Crossing::Falling, Crossing::Falling]),
        }
        st.v0 = field(self.sys, &st.mode, t, x);
        st.last.set((f64::NAN, [f64::NAN; 2], [0.0f64; 2]));
        self.pts.clear();
        Ok(Some(Segment { t_end: self.t_end, directions: dirs }))
    }

    fn step(&mut self, _st: &Segmented, step: &Step) {
        let nsamp = self.opts.samples_per_step.max(1);
        let mut xs = [0.0; 2];
        for k in 1..=nsamp {
            let tt = step.t0 + (step.t1 - step.t0) * k as f64 / nsamp as f64;
            step.eval(tt, &mut xs);
            self.pts.push((tt, xs));
        }
    }

    fn event(&mut self, st: &mut Segmented, t: f64, xv: &mut Vec<f64>, stop: &Stop) -> Result<Action, PhaseError> {
        let tr = &mut self.tr;
        for (tt, p) in self.pts.drain(..) {
            tr.t.push(tt);
            tr.x.push(p);
        }
        let x = [xv[0], xv[1]];
        if tr.t.last() != Some(&t) {
            tr.t.push(t);
            tr.x.push(x);
        }
        let sys = self.sys;
        match *stop {
            Stop::End => {
                tr.end = End::Time;
                return Ok(Action::Stop);
            }
            Stop::Event { index, .. } if index < 4 => {
                tr.end = End::Window;
                return Ok(Action::Stop);
            }
            Stop::Event { index: 4, .. } => {
                tr.end = End::Equilibrium;
                return Ok(Action::Stop);
            }
            Stop::Event { index: 7, .. } if matches!(st.mode, Mode::Sliding { .. }) => {
                // The sliding velocity turned against its direction at the segment's start.
                // Abruptly (it jumps: the fields on the curve change branch, as at the origin
                // of time-optimal control) the point is a Filippov (pseudo-)equilibrium where
                // the motion ends; smoothly (sliding around a bend) it goes on.
                let v0 = st.v0;
                let fe = field(sys, &st.mode, t, x);
                let (nf, nv) = (fe[0].hypot(fe[1]), v0[0].hypot(v0[1]));
                if dot(fe, v0).abs() > 0.5 * nf * nv {
                    tr.end = End::Equilibrium;
                    return Ok(Action::Stop);
                }
            }
            Stop::Event { index, .. } => {
                self.switches += 1;
                // Zeno: 200 switches within a vanishing time window (relative to the time and the
                // horizon, so that a field's time scale does not matter).
                self.recent.push_back(t);
                if self.recent.len() > 200 {
                    self.recent.pop_front();
                    let span = (self.recent[self.recent.len() - 1] - self.recent[0]).abs();
                    if span <= 1e-9 * (t.abs() + self.opts.duration.abs()) {
                        tr.end = End::Zeno;
                        return Ok(Action::Stop);
                    }
                }
                let dirn = self.dirn;
                let mode = std::mem::replace(&mut st.mode, Mode::Signs(Vec::new()));
                st.mode = match mode {
                    Mode::Signs(mut signs) => {
                        let k = index - 5;
                        let (fp, fm) = one_sided(sys, &signs, k, t, x);
                        let n = sys.switching_gradient(k, x);
                        let (a, b) = (dirn * dot(n, fp), dirn * dot(n, fm));
                        // Attracting from both sides, or from one side with the other field
                        // tangent to the curve (to rounding): the motion follows the curve
                        // (the switching curve of time-optimal control is such a curve).
                        let tol = tangency(n, fp, fm);
                        if (a < 0.0 && b > 0.0) || (a < -tol && b.abs() <= tol) || (b > tol && a.abs() <= tol) {
                            self.slide_start = Some(t);
                            Mode::Sliding { signs, k }
                        } else {
                            signs[k] = -signs[k];
                            Mode::Signs(signs)
                        }
                    }
                    Mode::Sliding { mut signs, k } => {
                        if let Some(s0) = self.slide_start.take() {
                            tr.sliding.push([s0, t]);
                        }
                        // Exit to the side whose field now points away from the curve.
                        signs[k] = if index == 5 { 1.0 } else { -1.0 };
                        Mode::Signs(signs)
                    }
                };
                // The switch budget: a run past it ends as Zeno behaviour.
                if self.switches > self.opts.max_switches {
                    tr.end = End::Zeno;
                    return Ok(Action::Stop);
                }
            }
        }
        Ok(Action::Continue)
    }
}
