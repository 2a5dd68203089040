//! The time response of $\dot x = f(x, u^0, t)$ from $x(0) = x_0$, event-exact at every
//! non-smooth point of $f$.
//!
//! **Method.** Every call of a non-smooth function in $f$ — `sgn` (a jump), `abs`, `sat` (kinks)
//! and `satslope` (a jump) — is a *switch* with a *branch*: the sign of its argument $a$ for
//! `sgn` and `abs`, the region $a < -1$, $|a| \le 1$, $a > 1$ for `sat` and `satslope`. Between
//! events the branches are frozen, so the integrated field is smooth (`abs(a)` is $\pm a$,
//! `sat(a)` is $-1$, $a$ or $1$, `sgn(a)` is $\pm 1$) and the Dormand–Prince steps of `lure-ode`
//! keep their order across the surfaces. The guards are the switching arguments ($a$, or
//! $a \mp 1$ for `sat`), in the one direction that leaves the current branch; a crossing is
//! located on the dense output by Brent's method (a few ulps of $t$), the integration stops
//! there, the branch changes and the integration restarts (the event engine [`lure_ode::drive`]).
//! Identical calls (same function, same argument) are one switch.
//!
//! **Sliding.** When a `sgn` switch is crossed and the field on the new side drives the
//! trajectory straight back, the motion slides along the surface $s = 0$. It is continued with
//! Filippov's convex combination (Filippov, *Differential Equations with Discontinuous
//! Righthand Sides*, 1988, §2.4; Utkin's equivalent control):
//! $\dot x = \lambda f^+ + (1 - \lambda) f^-$ with
//! $\lambda = L^- / (L^- - L^+)$, $L^\pm = \nabla s \cdot f^\pm + \partial_t s$, until $L^+$
//! rises through 0 (the motion leaves to $s > 0$) or $L^-$ falls through 0 (to $s < 0$).
//! Sliding on two surfaces at once, or a point where both sides are tangent
//! ($L^+ \approx L^- \approx 0$), ends the run there with [`Ending::Sliding`] rather than
//! guessing a continuation.
//!
//! **Bounds.** At most `max_switches` events (then [`Ending::Budget`]) and `max_steps`
//! integration steps in all (then [`Ending::Steps`]); samples only at $k\,\Delta t$, at
//! events and at $t_{end}$.

use crate::error::SystemError;
use crate::system::System;
use lure_expr::{Expr, Func, Function};
use lure_ode::{drive, Action, Control, Crossing, Options, Segment, Step, Stop};

/// What [`System::simulate`] integrates and records.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationOptions {
    /// The end time $t_{end} > 0$ (the run starts at $t = 0$).
    pub t_end: f64,
    /// The sampling interval $\Delta t > 0$: samples at $t = k\,\Delta t$, at every event and at
    /// $t_{end}$.
    pub dt: f64,
    /// Most events (switches and sliding exits) the run may cross.
    pub max_switches: usize,
    /// Most integration steps of the whole run (then [`Ending::Steps`]).
    pub max_steps: usize,
    /// Relative tolerance of the integrator.
    pub rtol: f64,
    /// Absolute tolerance of the integrator.
    pub atol: f64,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        SimulationOptions {
            t_end: 10.0,
            dt: 0.01,
            max_switches: 100_000,
            max_steps: 1_000_000,
            rtol: 1e-10,
            atol: 1e-12,
        }
    }
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Ending {
    /// At $t_{end}$.
    Finished,
    /// More than `max_switches` events, at time `t`.
    Budget {
        /// The time of the last event.
        t: f64,
    },
    /// More than `max_steps` integration steps, at time `t`.
    Steps {
        /// The time reached.
        t: f64,
    },
    /// Where the sliding motion cannot be continued uniquely.
    Sliding {
        /// The time.
        t: f64,
        /// Why (`sliding on two surfaces at once`, `both sides of the surface are tangent`).
        reason: &'static str,
    },
}

/// The samples of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// The sample times, increasing.
    pub t: Vec<f64>,
    /// `x[i][k]` $= x_{i+1}(t_k)$: one array per state.
    pub x: Vec<Vec<f64>>,
    /// `y[j][k]` $= y_{j+1}(t_k) = h_{j+1}(x(t_k), u^0, t_k)$: one array per output.
    pub y: Vec<Vec<f64>>,
    /// The number of switches crossed (branch changes, sliding starts and exits included).
    pub switches: usize,
    /// The times of the switches, in order.
    pub switch_times: Vec<f64>,
    /// The times at which sliding motion began.
    pub sliding_starts: Vec<f64>,
    /// How the run ended.
    pub ending: Ending,
}

/// A node of an expression with its non-smooth calls replaced by switches.
#[derive(Debug, Clone, PartialEq)]
enum Tree {
    Num(f64),
    Var(usize),
    Neg(Box<Tree>),
    Bin(Bin, Box<Tree>, Box<Tree>),
    Call(Func, Box<Tree>),
    Switch(usize),
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Bin {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

/// One switch: a non-smooth call and its argument.
#[derive(Debug, Clone)]
struct Switch {
    kind: Func,
    arg: Tree,
    /// $\partial a/\partial x_1 \dots \partial a/\partial x_n$, then $\partial a/\partial t$.
    grad: Vec<Function>,
}

fn is_switch(f: Func) -> bool {
    matches!(f, Func::Sgn | Func::Abs | Func::Sat | Func::SatSlope)
}

/// Replaces the non-smooth calls of `e` by switches (arguments first, so a switch's argument
/// refers to lower-numbered switches only).
fn lower(e: &Expr, switches: &mut Vec<Switch>, vars: &[&str]) -> Tree {
    let bin = |op: Bin, a: &Expr, c: &Expr, sw: &mut Vec<Switch>| {
        let ta = lower(a, sw, vars);
        let tc = lower(c, sw, vars);
        Tree::Bin(op, Box::new(ta), Box::new(tc))
    };
    match e {
        Expr::Num(v) => Tree::Num(*v),
        Expr::Var(i) => Tree::Var(*i),
        Expr::Neg(a) => Tree::Neg(Box::new(lower(a, switches, vars))),
        Expr::Add(a, c) => bin(Bin::Add, a, c, switches),
        Expr::Sub(a, c) => bin(Bin::Sub, a, c, switches),
        Expr::Mul(a, c) => bin(Bin::Mul, a, c, switches),
        Expr::Div(a, c) => bin(Bin::Div, a, c, switches),
        Expr::Pow(a, c) => bin(Bin::Pow, a, c, switches),
        Expr::Call(f, a) if is_switch(*f) => {
            let arg = lower(a, switches, vars);
            if let Some(k) = switches.iter().position(|s| s.kind == *f && s.arg == arg) {
                return Tree::Switch(k);
            }
            let g = Function::from_expr((**a).clone(), vars);
            let n_grad = vars.len();
            let grad = (0..n_grad).map(|j| g.derivative(j)).collect();
            switches.push(Switch { kind: *f, arg, grad });
            Tree::Switch(switches.len() - 1)
        }
        Expr::Call(f, a) => Tree::Call(*f, Box::new(lower(a, switches, vars))),
    }
}

fn eval(t: &Tree, args: &[f64], sw: &[f64]) -> f64 {
    match t {
        Tree::Num(v) => *v,
        Tree::Var(i) => args.get(*i).copied().unwrap_or(0.0),
        Tree::Neg(a) => -eval(a, args, sw),
        Tree::Bin(op, a, c) => {
            let (a, c) = (eval(a, args, sw), eval(c, args, sw));
            match op {
                Bin::Add => a + c,
                Bin::Sub => a - c,
                Bin::Mul => a * c,
                Bin::Div => a / c,
                Bin::Pow => lure_expr::pow(a, c),
            }
        }
        Tree::Call(f, a) => f.apply(eval(a, args, sw)),
        Tree::Switch(k) => sw[*k],
    }
}

/// The value of a switch of kind `kind` on branch `b` at argument `a`.
fn branch_value(kind: Func, b: i8, a: f64) -> f64 {
    match kind {
        Func::Sgn => f64::from(b),
        Func::Abs => f64::from(b) * a,
        Func::Sat => {
            if b == 0 {
                a
            } else {
                f64::from(b)
            }
        }
        _ => {
            if b == 0 {
                1.0
            } else {
                0.0
            }
        }
    }
}

/// The branch an argument value lies on (`sgn`, `abs`: its sign, 0 at 0; `sat`: its region).
fn branch_of(kind: Func, a: f64) -> i8 {
    match kind {
        Func::Sgn | Func::Abs => {
            if a > 0.0 {
                1
            } else if a < 0.0 {
                -1
            } else {
                0
            }
        }
        _ => {
            if a > 1.0 {
                1
            } else if a < -1.0 {
                -1
            } else {
                0
            }
        }
    }
}

/// The guard of a segment.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Guard {
    /// The argument of switch `k` minus `offset` (0, or $\pm 1$ for `sat`).
    Surface { k: usize, offset: f64 },
    /// $L^+$ (`plus`) or $L^-$ of the sliding switch.
    Exit { plus: bool },
    /// Negative until the step budget is spent, then positive.
    Steps,
}

/// The discrete state of a run.
#[derive(Debug, Clone)]
struct Mode {
    branch: Vec<i8>,
    sliding: Option<usize>,
    guards: Vec<Guard>,
}

/// The system with its switches.
struct Switched<'a> {
    n: usize,
    u0: &'a [f64],
    switches: Vec<Switch>,
    f: Vec<Tree>,
    /// Steps taken so far, and the budget.
    steps: std::cell::Cell<usize>,
    max_steps: usize,
}

/// What the tangency tests of a sliding decision count as zero, relative to
/// $|\nabla s| \max(|f^+|, |f^-|)$.
const TANGENT: f64 = 1e-9;

impl Switched<'_> {
    fn args(&self, t: f64, x: &[f64], out: &mut Vec<f64>) {
        out.clear();
        out.extend_from_slice(x);
        out.extend_from_slice(self.u0);
        out.push(t);
    }

    /// The switch values on `branch` and the arguments (`vals`, `argv`).
    fn switch_values(&self, args: &[f64], branch: &[i8], vals: &mut [f64], argv: &mut [f64]) {
        for (k, s) in self.switches.iter().enumerate() {
            let a = eval(&s.arg, args, vals);
            argv[k] = a;
            vals[k] = branch_value(s.kind, branch[k], a);
        }
    }

    /// The smooth field of `branch` at $(t, x)$.
    fn field_on(&self, branch: &[i8], t: f64, x: &[f64], out: &mut [f64]) {
        let mut args = Vec::with_capacity(x.len() + self.u0.len() + 1);
        self.args(t, x, &mut args);
        let ns = self.switches.len();
        let (mut vals, mut argv) = (vec![0.0; ns], vec![0.0; ns]);
        self.switch_values(&args, branch, &mut vals, &mut argv);
        for (o, fi) in out.iter_mut().zip(&self.f) {
            *o = eval(fi, &args, &vals);
        }
    }

    /// $L^\pm$ of `sgn` switch `k` (its rate $\dot s$ with the branch $\pm 1$), and the scale
    /// its tangency is judged against.
    fn rates(&self, branch: &[i8], k: usize, t: f64, x: &[f64]) -> (f64, f64, f64, Vec<f64>, Vec<f64>) {
        let mut b = branch.to_vec();
        let (mut fp, mut fm) = (vec![0.0; self.n], vec![0.0; self.n]);
        b[k] = 1;
        self.field_on(&b, t, x, &mut fp);
        b[k] = -1;
        self.field_on(&b, t, x, &mut fm);
        let mut args = Vec::new();
        self.args(t, x, &mut args);
        let g: Vec<f64> = self.switches[k].grad.iter().map(|d| d.eval(&args)).collect();
        let dot = |f: &[f64]| f.iter().zip(&g).map(|(a, b)| a * b).sum::<f64>() + g[g.len() - 1];
        let norm = |v: &[f64]| v.iter().map(|a| a * a).sum::<f64>().sqrt();
        let scale = norm(&g[..self.n]) * norm(&fp).max(norm(&fm)) + g[g.len() - 1].abs();
        (dot(&fp), dot(&fm), scale, fp, fm)
    }

    /// The field of the mode.
    fn field(&self, mode: &Mode, t: f64, x: &[f64], out: &mut [f64]) {
        match mode.sliding {
            None => self.field_on(&mode.branch, t, x, out),
            Some(k) => {
                let (lp, lm, _, fp, fm) = self.rates(&mode.branch, k, t, x);
                let d = lm - lp;
                let lambda = if d > 0.0 { (lm / d).clamp(0.0, 1.0) } else { 0.5 };
                for (i, o) in out.iter_mut().enumerate() {
                    *o = lambda * fp[i] + (1.0 - lambda) * fm[i];
                }
            }
        }
    }

    /// The guard values of the mode.
    fn guards(&self, mode: &Mode, t: f64, x: &[f64], out: &mut [f64]) {
        let mut args = Vec::new();
        self.args(t, x, &mut args);
        let ns = self.switches.len();
        let (mut vals, mut argv) = (vec![0.0; ns], vec![0.0; ns]);
        self.switch_values(&args, &mode.branch, &mut vals, &mut argv);
        let mut rates = None;
        for (o, g) in out.iter_mut().zip(&mode.guards) {
            *o = match *g {
                Guard::Surface { k, offset } => argv[k] - offset,
                Guard::Steps => {
                    if self.steps.get() > self.max_steps {
                        1.0
                    } else {
                        -1.0
                    }
                }
                Guard::Exit { plus } => {
                    let (lp, lm) = *rates.get_or_insert_with(|| {
                        let k = mode.sliding.unwrap_or(0);
                        let r = self.rates(&mode.branch, k, t, x);
                        (r.0, r.1)
                    });
                    if plus {
                        lp
                    } else {
                        lm
                    }
                }
            };
        }
    }

    /// The arguments of every switch at $(t, x)$ on `branch`.
    fn arguments(&self, branch: &[i8], t: f64, x: &[f64]) -> Vec<f64> {
        let mut args = Vec::new();
        self.args(t, x, &mut args);
        let ns = self.switches.len();
        let (mut vals, mut argv) = (vec![0.0; ns], vec![0.0; ns]);
        self.switch_values(&args, branch, &mut vals, &mut argv);
        argv
    }
}

/// Records the samples and decides the segments and events.
struct Recorder<'a, 'b> {
    sys: &'a Switched<'b>,
    opts: SimulationOptions,
    next: u64,
    t: Vec<f64>,
    x: Vec<Vec<f64>>,
    switches: usize,
    switch_times: Vec<f64>,
    sliding_starts: Vec<f64>,
    ending: Option<Ending>,
    /// The switch whose event ended the last segment (its argument is within ulps of its
    /// surface, on either side).
    fired: Option<usize>,
}

/// Where a `sgn` switch goes from its surface.
enum Settle {
    Side(i8),
    Slide,
    Degenerate,
}

impl Recorder<'_, '_> {
    fn sample(&mut self, t: f64, x: &[f64]) {
        if self.t.last().is_some_and(|&last| last >= t) {
            return;
        }
        self.t.push(t);
        for (col, v) in self.x.iter_mut().zip(x) {
            col.push(*v);
        }
    }

    /// The branch of `sgn` switch `k` from its surface at $(t, x)$: the side `prefer` (or any)
    /// whose field leaves the surface, else sliding, else neither.
    fn settle(&self, mode: &Mode, k: usize, prefer: i8, t: f64, x: &[f64]) -> Settle {
        let (lp, lm, scale, _, _) = self.sys.rates(&mode.branch, k, t, x);
        let tol = TANGENT * scale + 1e-300;
        let (plus_leaves, minus_leaves) = (lp > tol, lm < -tol);
        if prefer == 1 && plus_leaves {
            Settle::Side(1)
        } else if prefer == -1 && minus_leaves {
            Settle::Side(-1)
        } else if plus_leaves {
            Settle::Side(1)
        } else if minus_leaves {
            Settle::Side(-1)
        } else if lm - lp > tol {
            Settle::Slide
        } else {
            Settle::Degenerate
        }
    }

    /// Puts switch `k` on branch `b` (a `sgn` switch through [`Recorder::settle`], preferring
    /// `b`); false when the run must end.
    fn enter(&mut self, mode: &mut Mode, k: usize, b: i8, t: f64, x: &[f64]) -> bool {
        if self.sys.switches[k].kind != Func::Sgn {
            mode.branch[k] = b;
            return true;
        }
        match self.settle(mode, k, b, t, x) {
            Settle::Side(s) => {
                mode.branch[k] = s;
                true
            }
            Settle::Slide => {
                if mode.sliding.is_some_and(|j| j != k) {
                    self.ending = Some(Ending::Sliding { t, reason: "sliding on two surfaces at once" });
                    return false;
                }
                mode.sliding = Some(k);
                self.sliding_starts.push(t);
                true
            }
            Settle::Degenerate => {
                self.ending = Some(Ending::Sliding { t, reason: "both sides of the surface are tangent" });
                false
            }
        }
    }

    /// While sliding on a switch, whether the sliding is still well defined after another
    /// switch changed the field (false, and the run ends, where both sides became tangent).
    fn still_sliding(&mut self, mode: &Mode, t: f64, x: &[f64]) -> bool {
        let Some(k) = mode.sliding else { return true };
        let (lp, lm, scale, _, _) = self.sys.rates(&mode.branch, k, t, x);
        if lm - lp > TANGENT * scale + 1e-300 {
            return true;
        }
        self.ending = Some(Ending::Sliding { t, reason: "both sides of the surface are tangent" });
        false
    }

    /// The branches at the start: each argument's side; on a surface, the side the field
    /// leaves to (the `sgn` switches first: on its surface a kink's branch does not change
    /// the field, a jump's does).
    fn initial(&mut self, mode: &mut Mode, x: &[f64]) -> bool {
        let argv = self.sys.arguments(&mode.branch, 0.0, x);
        let on_surface = |kind: Func, a: f64| match kind {
            Func::Sgn | Func::Abs => a == 0.0,
            _ => a.abs() == 1.0,
        };
        for (k, s) in self.sys.switches.iter().enumerate() {
            mode.branch[k] = branch_of(s.kind, argv[k]);
        }
        // Inner switches come first, so each argument is final when its switch is decided.
        for k in 0..self.sys.switches.len() {
            let kind = self.sys.switches[k].kind;
            let a = self.sys.arguments(&mode.branch, 0.0, x)[k];
            mode.branch[k] = branch_of(kind, a);
            if kind == Func::Sgn && on_surface(kind, a) && !self.enter(mode, k, 1, 0.0, x) {
                return false;
            }
        }
        let mut args = Vec::new();
        self.sys.args(0.0, x, &mut args);
        let mut f = vec![0.0; self.sys.n];
        self.sys.field(mode, 0.0, x, &mut f);
        let argv = self.sys.arguments(&mode.branch, 0.0, x);
        for k in 0..self.sys.switches.len() {
            let kind = self.sys.switches[k].kind;
            let a = argv[k];
            if kind == Func::Sgn || !on_surface(kind, a) {
                continue;
            }
            // A kink: the side the (continuous) field carries the argument to.
            let g: Vec<f64> = self.sys.switches[k].grad.iter().map(|d| d.eval(&args)).collect();
            let rate = f.iter().zip(&g).map(|(a, b)| a * b).sum::<f64>() + g[g.len() - 1];
            mode.branch[k] = match kind {
                Func::Abs => {
                    if rate >= 0.0 {
                        1
                    } else {
                        -1
                    }
                }
                _ if a > 0.0 => i8::from(rate > 0.0),
                _ => -i8::from(rate < 0.0),
            };
        }
        true
    }
}

impl Control<Mode> for Recorder<'_, '_> {
    type Error = SystemError;

    fn segment(&mut self, mode: &mut Mode, t: f64, x: &[f64]) -> Result<Option<Segment>, SystemError> {
        if self.ending.is_some() || t >= self.opts.t_end {
            return Ok(None);
        }
        // A switch whose argument is already past its surface (crossed within ulps of the
        // event just handled) changes branch now.
        let fired = self.fired.take();
        let argv = self.sys.arguments(&mode.branch, t, x);
        for (k, &a) in argv.iter().enumerate() {
            if Some(k) == fired || Some(k) == mode.sliding {
                continue;
            }
            let kind = self.sys.switches[k].kind;
            let b = branch_of(kind, a);
            let past = match kind {
                Func::Sgn | Func::Abs => b != 0 && b != mode.branch[k],
                _ => b != mode.branch[k] && a.abs() != 1.0,
            };
            if past {
                self.switches += 1;
                self.switch_times.push(t);
                if !self.enter(mode, k, b, t, x) {
                    return Ok(None);
                }
            }
        }
        mode.guards.clear();
        let mut directions = Vec::new();
        for (k, s) in self.sys.switches.iter().enumerate() {
            if Some(k) == mode.sliding {
                continue;
            }
            let b = mode.branch[k];
            match s.kind {
                Func::Sgn | Func::Abs => {
                    mode.guards.push(Guard::Surface { k, offset: 0.0 });
                    directions.push(match b {
                        1 => Crossing::Falling,
                        -1 => Crossing::Rising,
                        _ => Crossing::Both,
                    });
                }
                _ => {
                    if b >= 0 {
                        mode.guards.push(Guard::Surface { k, offset: 1.0 });
                        directions.push(if b == 1 { Crossing::Falling } else { Crossing::Rising });
                    }
                    if b <= 0 {
                        mode.guards.push(Guard::Surface { k, offset: -1.0 });
                        directions.push(if b == -1 { Crossing::Rising } else { Crossing::Falling });
                    }
                }
            }
        }
        if mode.sliding.is_some() {
            mode.guards.push(Guard::Exit { plus: true });
            directions.push(Crossing::Rising);
            mode.guards.push(Guard::Exit { plus: false });
            directions.push(Crossing::Falling);
        }
        mode.guards.push(Guard::Steps);
        directions.push(Crossing::Rising);
        Ok(Some(Segment { t_end: self.opts.t_end, directions }))
    }

    fn step(&mut self, _mode: &Mode, step: &Step) {
        self.sys.steps.set(self.sys.steps.get() + 1);
        let mut buf = vec![0.0; step.r_len()];
        loop {
            let tk = self.next as f64 * self.opts.dt;
            if tk > step.t1 || tk > self.opts.t_end {
                break;
            }
            step.eval(tk.max(step.t0), &mut buf);
            self.sample(tk, &buf);
            self.next += 1;
        }
    }

    fn event(&mut self, mode: &mut Mode, t: f64, x: &mut Vec<f64>, stop: &Stop) -> Result<Action, SystemError> {
        let Stop::Event { index, .. } = *stop else {
            self.sample(t, x);
            return Ok(Action::Continue);
        };
        self.sample(t, x);
        let guard = mode.guards[index];
        if guard == Guard::Steps {
            self.ending = Some(Ending::Steps { t });
            return Ok(Action::Stop);
        }
        self.switches += 1;
        self.switch_times.push(t);
        let go_on = match guard {
            Guard::Surface { k, offset } => {
                self.fired = Some(k);
                let old = mode.branch[k];
                let new = match self.sys.switches[k].kind {
                    Func::Sgn | Func::Abs => -old,
                    // sat: leaving the middle through +1 or -1, or entering it.
                    _ if old == 0 => {
                        if offset > 0.0 {
                            1
                        } else {
                            -1
                        }
                    }
                    _ => 0,
                };
                self.enter(mode, k, new, t, x) && self.still_sliding(mode, t, x)
            }
            Guard::Steps => false,
            Guard::Exit { plus } => {
                let k = mode.sliding.take().unwrap_or(0);
                self.fired = Some(k);
                mode.branch[k] = if plus { 1 } else { -1 };
                true
            }
        };
        Ok(if go_on { Action::Continue } else { Action::Stop })
    }
}

impl System {
    /// The response of $\dot x = f(x, u^0, t)$ from $x(0) = x_0$ on $0 \le t \le t_{end}$,
    /// event-exact at every switch of $f$ (see the module documentation), sampled every
    /// $\Delta t$, at every event and at $t_{end}$; the outputs $y = h(x, u^0, t)$ at the
    /// samples.
    ///
    /// ```
    /// use lure_system::{simulate::SimulationOptions, System};
    /// // x' = -sgn(x) + 0.5 from x(0) = 1: x = 1 - t/2 reaches 0 at t = 2, then slides there.
    /// let s = System::parse(&["-sgn(x1) + 0.5"])?;
    /// let r = s.simulate(&[1.0], &SimulationOptions { t_end: 3.0, dt: 0.5, ..Default::default() })?;
    /// assert!((r.switch_times[0] - 2.0).abs() < 1e-12);
    /// assert_eq!(r.sliding_starts.len(), 1);
    /// assert!(r.x[0].last().unwrap().abs() < 1e-9);
    /// # Ok::<(), lure_system::SystemError>(())
    /// ```
    ///
    /// # Errors
    /// [`SystemError::WrongCount`] (field `x0`) or [`SystemError::NonFinite`] for the initial
    /// state; [`SystemError::InvalidOption`] for $t_{end}$, $\Delta t$ or a tolerance that is
    /// not a finite number $> 0$; [`SystemError::Integration`] when the integrator fails (a
    /// field that is not finite, divergence beyond $10^{12}$, a step budget).
    pub fn simulate(&self, x0: &[f64], opts: &SimulationOptions) -> Result<Trajectory, SystemError> {
        let n = self.states();
        if x0.len() != n {
            return Err(SystemError::WrongCount { field: "x0", expected: n, got: x0.len() });
        }
        for (i, &v) in x0.iter().enumerate() {
            if !v.is_finite() {
                return Err(SystemError::NonFinite { field: format!("x0 x{}", i + 1), value: v });
            }
        }
        for (field, v) in [("t_end", opts.t_end), ("dt", opts.dt), ("rtol", opts.rtol), ("atol", opts.atol)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(SystemError::InvalidOption { field, requirement: "a finite number > 0", value: v });
            }
        }
        let mut names: Vec<String> = (1..=n).map(|i| format!("x{i}")).collect();
        names.extend((1..=self.inputs()).map(|k| format!("u{k}")));
        names.push("t".into());
        let vars: Vec<&str> = names.iter().map(String::as_str).collect();
        let mut switches = Vec::new();
        let f = self.rhs().iter().map(|fi| lower(fi.expr(), &mut switches, &vars)).collect();
        let ns = switches.len();
        let sys = Switched {
            n,
            u0: self.nominal_inputs(),
            switches,
            f,
            steps: std::cell::Cell::new(0),
            max_steps: opts.max_steps,
        };
        let mut rec = Recorder {
            sys: &sys,
            opts: *opts,
            next: 1,
            t: Vec::new(),
            x: vec![Vec::new(); n],
            switches: 0,
            switch_times: Vec::new(),
            sliding_starts: Vec::new(),
            ending: None,
            fired: None,
        };
        rec.sample(0.0, x0);
        let mut mode = Mode { branch: vec![0; ns], sliding: None, guards: Vec::new() };
        let ode = Options {
            rtol: opts.rtol,
            atol: opts.atol,
            max_steps: opts.max_steps.saturating_add(2),
            ..Options::default()
        };
        let mut ended_at = 0.0;
        if rec.initial(&mut mode, x0) {
            let run = drive(
                &mut mode,
                (0.0, x0.to_vec()),
                &ode,
                opts.max_switches,
                &mut |m: &Mode, t, x, out| sys.field(m, t, x, out),
                &mut |m: &Mode, t, x, out| sys.guards(m, t, x, out),
                &mut rec,
            )?;
            ended_at = run.t;
            if run.ending == lure_ode::Ending::Budget {
                rec.ending = Some(Ending::Budget { t: run.t });
            }
        }
        let ending = rec.ending.clone().unwrap_or(if ended_at >= opts.t_end {
            Ending::Finished
        } else {
            Ending::Budget { t: ended_at }
        });
        let (u0, p) = (self.nominal_inputs(), self.outputs());
        let mut y = vec![Vec::with_capacity(rec.t.len()); p];
        let mut xk = vec![0.0; n];
        for (k, &tk) in rec.t.iter().enumerate() {
            for (v, col) in xk.iter_mut().zip(&rec.x) {
                *v = col[k];
            }
            for (col, v) in y.iter_mut().zip(self.eval_outputs(&xk, u0, tk)) {
                col.push(v);
            }
        }
        Ok(Trajectory {
            t: rec.t,
            x: rec.x,
            y,
            switches: rec.switches,
            switch_times: rec.switch_times,
            sliding_starts: rec.sliding_starts,
            ending,
        })
    }
}
