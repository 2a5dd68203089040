//! PI(D) control of a plant through a saturating actuator, with and without anti-windup.
//!
//! The controller (Åström & Hägglund, *Advanced PID Control*, 2006, §3.5 and §6.3): with
//! $e = r - y$,
//! $$v = K_p e + I + D,\qquad \dot I = \frac{K_p}{T_i}e + \frac{u - v}{T_t}\ \text{(back-calculation)},
//! \qquad D = -\frac{K_pT_ds}{1 + sT_d/N}\\,y,\qquad u = \operatorname{sat}(v),$$
//! (derivative on the measurement, filtered). Three integrator rules are compared:
//!
//! * [`AntiWindup::None`]: $\dot I = K_pe/T_i$ — the integral winds up while $u$ is saturated;
//! * [`AntiWindup::Clamping`] (conditional integration): $\dot I = 0$ while the actuator is
//!   saturated and $e$ would drive $v$ further into saturation;
//! * [`AntiWindup::BackCalculation`]: the term $(u - v)/T_t$ bleeds the integral back towards
//!   the actuator's limit with the tracking time constant $T_t$ (Åström & Hägglund recommend
//!   $T_t = \sqrt{T_iT_d}$, and $T_t \approx T_i/2$ for PI).
//!
//! The saturation's kinks and the clamping switch are events of the event engine
//! ([`lure_ode::drive`], the one every simulation of lure drives), so each
//! branch is integrated smoothly. Dead time between the actuator and the plant is handled by
//! the method of steps: the plant reads $u(t - L)$ from the stored dense output, segments are at
//! most $L$ long, and the start (the input leaving rest) and each mode change at $t_c$ start a segment at $t_c + L$. A sliding motion of the clamping rule on $v = u_{max}$
//! (integration stops above, restarts below) is resolved by Filippov's convex combination.

use crate::error::{non_negative, positive, DesignError};
use lure_lti::Tf;
use lure_ode::{drive, eval_steps, Action, Control, Crossing, Options, Segment, Step, Stop};
use lure_sim::switched::companion_balance;
use std::cell::RefCell;
use std::collections::VecDeque;

/// PI(D) parameters (parallel ideal form with a filtered derivative).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid {
    /// Proportional gain $K_p$.
    pub kp: f64,
    /// Integral time $T_i > 0$.
    pub ti: f64,
    /// Derivative time $T_d \ge 0$ (0: PI).
    pub td: f64,
    /// Derivative filter ratio $N$ (typically 5–20).
    pub n: f64,
}

impl Pid {
    /// Checks the parameters.
    ///
    /// # Errors
    /// A non-finite or non-positive $K_p$, $T_i$ or $N$, a negative $T_d$.
    pub fn validate(&self) -> Result<(), DesignError> {
        positive("kp", self.kp)?;
        positive("ti", self.ti)?;
        non_negative("td", self.td)?;
        positive("n", self.n)?;
        Ok(())
    }

    /// The tracking time constant Åström & Hägglund recommend: $\sqrt{T_iT_d}$, or $T_i/2$ for PI.
    pub fn default_tracking_time(&self) -> f64 {
        if self.td > 0.0 {
            (self.ti * self.td).sqrt()
        } else {
            0.5 * self.ti
        }
    }
}

/// The integrator rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AntiWindup {
    /// No protection.
    None,
    /// Conditional integration.
    Clamping,
    /// Back-calculation with tracking time constant $T_t$.
    BackCalculation {
        /// $T_t > 0$.
        tracking_time: f64,
    },
}

impl AntiWindup {
    /// A short name for reports.
    pub fn name(&self) -> &'static str {
        match self {
            AntiWindup::None => "none",
            AntiWindup::Clamping => "clamping",
            AntiWindup::BackCalculation { .. } => "back-calculation",
        }
    }
}

/// Step-response figures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepMetrics {
    /// Largest $y$ above the reference, percent of the step.
    pub overshoot_percent: f64,
    /// Time of the largest $y$.
    pub peak_time: f64,
    /// First time $y$ reaches 90 % of the step (`None` if never).
    pub rise_time: Option<f64>,
    /// Last time $|y - r| > 2\\,\\%$ of the step (`None` when it never settles in the run).
    pub settling_time: Option<f64>,
    /// $\int_0^T |e|\\,dt$ (trapezoidal on the samples).
    pub iae: f64,
    /// Fraction of the run with the actuator saturated: $v$ at or beyond a limit (to $10^{-9}$ of
    /// the actuator's range) at two consecutive samples.
    pub saturated_fraction: f64,
    /// Largest $|I|$: how far the integral wound up.
    pub max_integral: f64,
}

/// A simulated step response.
#[derive(Debug, Clone, PartialEq)]
pub struct StepResponse {
    /// The rule used.
    pub rule: AntiWindup,
    /// Sample times.
    pub t: Vec<f64>,
    /// Plant output.
    pub y: Vec<f64>,
    /// Actuator output $u = \operatorname{sat}(v)$.
    pub u: Vec<f64>,
    /// Controller output $v$ before the actuator.
    pub v: Vec<f64>,
    /// Integral term $I$.
    pub integral: Vec<f64>,
    /// The figures.
    pub metrics: StepMetrics,
}

/// A step experiment: plant, controller, actuator limits.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    plant: Tf,
    /// Controller.
    pub pid: Pid,
    /// Actuator limits $(u_{min}, u_{max})$.
    pub limits: (f64, f64),
    /// Reference step $r$.
    pub step: f64,
    /// End time.
    pub t_end: f64,
}

impl Experiment {
    /// A step experiment.
    ///
    /// # Errors
    /// A plant with direct feed-through; invalid controller parameters;
    /// $u_{min} \ge u_{max}$ or non-finite limits; a zero or non-finite step; $T \le 0$.
    pub fn new(plant: &Tf, pid: Pid, limits: (f64, f64), step: f64, t_end: f64) -> Result<Self, DesignError> {
        if plant.relative_degree() == 0 {
            return Err(DesignError::Plant("the plant must be strictly proper (y = Cx)".into()));
        }
        pid.validate()?;
        if !(limits.0.is_finite() && limits.1.is_finite() && limits.0 < limits.1) {
            return Err(DesignError::InvalidParameter {
                field: "actuator.min",
                requirement: "finite and below actuator.max",
                value: limits.0,
            });
        }
        if !(step.is_finite() && step != 0.0) {
            return Err(DesignError::InvalidParameter {
                field: "step",
                requirement: "finite and non-zero",
                value: step,
            });
        }
        positive("t_end", t_end)?;
        // The loop's fastest rate: the plant's poles and zeros and the controller's corners
        // (1/Ti, 1/Td, N/Td) and its gain through the plant's high-frequency gain.
        let hf = (plant.num().leading() / plant.den().leading()).abs();
        let r = plant.relative_degree().max(1) as f64;
        let mut rates = vec![plant.frequency_scale()?, (pid.kp.abs() * hf).powf(1.0 / r), 1.0 / pid.ti];
        if pid.td > 0.0 {
            rates.extend([1.0 / pid.td, pid.n / pid.td]);
        }
        crate::error::horizon("t_end", t_end, &rates)?;
        Ok(Experiment { plant: plant.clone(), pid, limits, step, t_end })
    }

    /// Simulates the step response under `rule`, sampled every $T/2000$.
    ///
    /// # Errors
    /// $T_t \le 0$; the integrator's errors.
    pub fn run(&self, rule: AntiWindup) -> Result<StepResponse, DesignError> {
        if let AntiWindup::BackCalculation { tracking_time } = rule {
            positive("tracking_time", tracking_time)?;
        }
        // The rational part; dead time sits between the actuator and the plant.
        let rational = self.plant.rational_part()?;
        let mut ss = rational.to_state_space()?;
        // Balanced coordinates (the canonical states are successive derivatives; see
        // lure_sim::switched::companion_balance), so that one absolute tolerance suits them all.
        let bal = companion_balance(&ss.a, rational.frequency_scale()?);
        let nb = ss.order();
        ss.a = nalgebra::DMatrix::from_fn(nb, nb, |i, j| ss.a[(i, j)] * bal[j] / bal[i]);
        ss.b = nalgebra::DVector::from_fn(nb, |i, _| ss.b[i] / bal[i]);
        ss.c = nalgebra::RowDVector::from_fn(nb, |_, j| ss.c[j] * bal[j]);
        let lp = Controlled { ss, pid: self.pid, rule, limits: self.limits, r: self.step, delay: self.plant.delay() };
        let n = lp.ss.order();
        // State: plant x (n), integral I, derivative filter w (if td > 0).
        let nz = n + 1 + usize::from(lp.has_d());
        let (umin, umax) = self.limits;
        let r = self.step;
        let mut z = vec![0.0; nz];
        if lp.has_d() {
            z[n + 1] = lp.y_of(&z);
        }
        let mut mode = Mode { region: lp.region_of(lp.v_of(&z)), sliding: false, reg_del: 0, mid: 0.0 };
        let dt = self.t_end / 2000.0;
        // Tolerances relative to the experiment's own sizes: the step (for y and the filter),
        // the step seen through the output map (for the plant's states), the actuator's range
        // (for the integral).
        let (umin_abs, umax_abs) = (umin.abs(), umax.abs());
        let cmax = lp.ss.c.amax();
        let size = [r.abs(), if cmax > 0.0 { r.abs() / cmax } else { r.abs() }, umin_abs.max(umax_abs)]
            .into_iter()
            .filter(|v| *v > 0.0 && v.is_finite())
            .fold(f64::INFINITY, f64::min);
        let size = if size.is_finite() { size } else { 1.0 };
        let defaults = Options::default();
        let opts = Options {
            max_step: dt * 10.0,
            atol: defaults.atol * size,
            divergence_bound: defaults.divergence_bound * size,
            ..defaults
        };
        // Dead time (method of steps): the plant sees u(t - L), read from the stored dense
        // output; segments are at most L long, and a limit crossing of v at t_c starts a
        // segment at t_c + L (a kink of the delayed input). Before t = 0 the loop is at rest, u = 0.
        let history: RefCell<Vec<Step>> = RefCell::new(Vec::new());
        let mut kinks: VecDeque<f64> = VecDeque::new();
        if lp.delay > 0.0 {
            // The actuator's output jumps from rest (u = 0 before t = 0) to sat(v(0)) at t = 0:
            // the plant sees that jump at t = L.
            kinks.push_back(lp.delay);
        }
        let mut control = Recorder {
            lp: &lp,
            history: &history,
            kinks,
            new_steps: Vec::new(),
            out: StepResponse {
                rule,
                t: vec![],
                y: vec![],
                u: vec![],
                v: vec![],
                integral: vec![],
                metrics: StepMetrics {
                    overshoot_percent: 0.0,
                    peak_time: 0.0,
                    rise_time: None,
                    settling_time: None,
                    iae: 0.0,
                    saturated_fraction: 0.0,
                    max_integral: 0.0,
                },
            },
            next_sample: 0,
            dt,
            switches: 0,
            t_end: self.t_end,
            buf: vec![0.0; nz],
        };
        // One buffer each for the history lookups of the field and of the guards.
        let (mut fbuf, mut gbuf) = (vec![0.0; nz], vec![0.0; nz]);
        let mut field =
            |m: &Mode, tt: f64, z: &[f64], out: &mut [f64]| lp.rates(m, &history.borrow(), &mut fbuf, tt, z, out);
        let mut guards =
            |m: &Mode, tt: f64, z: &[f64], out: &mut [f64]| lp.guards(m, &history.borrow(), &mut gbuf, tt, z, out);
        // The controller's mode-change budget is checked by the recorder (an error past
        // MAX_SWITCHES), so the engine's own bound is never the one that ends the run.
        drive(&mut mode, (0.0, z), &opts, MAX_SWITCHES + 1, &mut field, &mut guards, &mut control)?;
        let mut out = control.out;
        out.metrics = metrics(&out, r, umin, umax);
        Ok(out)
    }

    /// The three rules side by side (back-calculation with `tracking_time`, default
    /// [`Pid::default_tracking_time`]).
    ///
    /// # Errors
    /// As [`Experiment::run`].
    pub fn compare(&self, tracking_time: Option<f64>) -> Result<Vec<StepResponse>, DesignError> {
        let tt = tracking_time.unwrap_or_else(|| self.pid.default_tracking_time());
        [AntiWindup::None, AntiWindup::Clamping, AntiWindup::BackCalculation { tracking_time: tt }]
            .into_iter()
            .map(|rule| self.run(rule))
            .collect()
    }
}

/// Controller mode changes a run may have at most.
const MAX_SWITCHES: usize = 100_000;

/// The controlled loop of one run: the balanced plant, the controller and its rule.
struct Controlled {
    ss: lure_lti::StateSpace,
    pid: Pid,
    rule: AntiWindup,
    limits: (f64, f64),
    r: f64,
    delay: f64,
}

/// The hybrid state between events: the actuator's region (−1, 0, 1), whether the clamped
/// integrator slides on a limit (Filippov), and for dead time the region of the delayed input
/// on the current segment and the segment's midpoint minus the dead time.
#[derive(Debug, Clone, Copy)]
struct Mode {
    region: i8,
    sliding: bool,
    reg_del: i8,
    mid: f64,
}

impl Controlled {
    fn n(&self) -> usize {
        self.ss.order()
    }

    fn has_d(&self) -> bool {
        self.pid.td > 0.0
    }

    fn y_of(&self, z: &[f64]) -> f64 {
        (0..self.n()).map(|i| self.ss.c[i] * z[i]).sum::<f64>()
    }

    fn v_of(&self, z: &[f64]) -> f64 {
        let n = self.n();
        let Pid { kp, n: nf, .. } = self.pid;
        let y = self.y_of(z);
        let d = if self.has_d() { -kp * nf * (y - z[n + 1]) } else { 0.0 };
        kp * (self.r - y) + z[n] + d
    }

    fn region_of(&self, v: f64) -> i8 {
        let (umin, umax) = self.limits;
        if v > umax {
            1
        } else if v < umin {
            -1
        } else {
            0
        }
    }

    fn sat_in(&self, reg: i8, v: f64) -> f64 {
        match reg {
            1 => self.limits.1,
            -1 => self.limits.0,
            _ => v,
        }
    }

    /// The input the plant receives at time `tt` in mode `m`.
    fn u_plant(&self, m: &Mode, hist: &[Step], buf: &mut [f64], tt: f64, z: &[f64]) -> f64 {
        if self.delay == 0.0 {
            return self.sat_in(m.region, self.v_of(z));
        }
        // Before the first input arrives the plant sees the rest value, on the whole
        // segment (its end included: the input jumps there).
        if m.mid < 0.0 || !eval_steps(hist, (tt - self.delay).max(0.0), false, buf) {
            return 0.0;
        }
        self.sat_in(m.reg_del, self.v_of(buf))
    }

    /// The plant and filter rates and the integrator's rate under the rule.
    fn rates(&self, m: &Mode, hist: &[Step], buf: &mut [f64], tt: f64, z: &[f64], out: &mut [f64]) {
        let n = self.n();
        let Pid { kp, ti, td, n: nf } = self.pid;
        let (reg, sl) = (m.region, m.sliding);
        let v = self.v_of(z);
        let u = self.sat_in(reg, v);
        let up = self.u_plant(m, hist, buf, tt, z);
        let y = self.y_of(z);
        lure_sim::linear_rate(&self.ss.a, &self.ss.b, &z[..n], up, out);
        let e = self.r - y;
        out[n] = match self.rule {
            AntiWindup::None => kp / ti * e,
            AntiWindup::BackCalculation { tracking_time } => kp / ti * e + (u - v) / tracking_time,
            AntiWindup::Clamping => {
                if sl {
                    // Filippov: the integral moves so that v stays on the limit:
                    // dv/dt = 0, clipped to the convex hull [0, kp e / ti].
                    let dv_frozen = dv_without_integral(&self.ss, z, up, &self.pid, n);
                    let need = -dv_frozen;
                    let full = kp / ti * e;
                    need.clamp(full.min(0.0), full.max(0.0))
                } else if reg != 0 && e * f64::from(reg) > 0.0 {
                    0.0
                } else {
                    kp / ti * e
                }
            }
        };
        if self.has_d() {
            out[n + 1] = nf / td * (y - z[n + 1]);
        }
    }

    /// The guards: the two limits, and for clamping the sign of e (freezing switches); while
    /// sliding, the Filippov weight reaching 0 or 1.
    fn guards(&self, m: &Mode, hist: &[Step], buf: &mut [f64], tt: f64, z: &[f64], o: &mut [f64]) {
        let n = self.n();
        let Pid { kp, ti, .. } = self.pid;
        let (umin, umax) = self.limits;
        if m.sliding {
            let need = -dv_without_integral(&self.ss, z, self.u_plant(m, hist, buf, tt, z), &self.pid, n);
            o[0] = need;
            o[1] = need - kp / ti * (self.r - self.y_of(z));
            o[2] = 1.0;
            return;
        }
        let v = self.v_of(z);
        o[0] = v - umax;
        o[1] = v - umin;
        o[2] = if matches!(self.rule, AntiWindup::Clamping) && m.region != 0 { self.r - self.y_of(z) } else { 1.0 };
    }
}

/// The event engine's side of a run: segment ends (dead-time kinks), the samples, the
/// history of steps the delayed input is read from, and the mode after each event.
struct Recorder<'a> {
    lp: &'a Controlled,
    history: &'a RefCell<Vec<Step>>,
    kinks: VecDeque<f64>,
    new_steps: Vec<Step>,
    out: StepResponse,
    next_sample: usize,
    dt: f64,
    switches: usize,
    t_end: f64,
    buf: Vec<f64>,
}

impl Recorder<'_> {
    /// The plant's input at the current time `t` with the actuator at `u`: `u` itself, or with
    /// dead time the actuator's output L ago.
    fn plant_input_now(&self, t: f64, u: f64) -> f64 {
        let lp = self.lp;
        let mut b = vec![0.0; self.buf.len()];
        let (umin, umax) = lp.limits;
        if lp.delay == 0.0 {
            u
        } else if t - lp.delay >= 0.0 && eval_steps(&self.history.borrow(), t - lp.delay, false, &mut b) {
            lp.v_of(&b).clamp(umin, umax)
        } else {
            0.0
        }
    }
}

impl Control<Mode> for Recorder<'_> {
    type Error = DesignError;

    fn segment(&mut self, m: &mut Mode, t: f64, _x: &[f64]) -> Result<Option<Segment>, DesignError> {
        let delay = self.lp.delay;
        while self.kinks.front().is_some_and(|&k| k <= t) {
            self.kinks.pop_front();
        }
        let seg_end = if delay > 0.0 {
            (t + delay).min(self.kinks.front().copied().unwrap_or(f64::INFINITY)).min(self.t_end)
        } else {
            self.t_end
        };
        m.mid = 0.5 * (t + seg_end) - delay;
        m.reg_del = if delay > 0.0 && m.mid >= 0.0 && eval_steps(&self.history.borrow(), m.mid, false, &mut self.buf) {
            self.lp.region_of(self.lp.v_of(&self.buf))
        } else {
            0
        };
        Ok(Some(Segment { t_end: seg_end, directions: vec![Crossing::Both; 3] }))
    }

    fn step(&mut self, m: &Mode, s: &Step) {
        let lp = self.lp;
        let (umin, umax) = lp.limits;
        if lp.delay > 0.0 {
            self.new_steps.push(s.clone());
        }
        let n = lp.n();
        let dt = self.dt;
        while (self.next_sample as f64) * dt <= s.t1 + 1e-12 * dt && self.next_sample <= 2000 {
            let ts = ((self.next_sample as f64) * dt).min(s.t1);
            s.eval(ts, &mut self.buf);
            let v = lp.v_of(&self.buf);
            self.out.t.push(ts);
            self.out.y.push(lp.y_of(&self.buf));
            self.out.v.push(v);
            self.out.u.push(lp.sat_in(m.region, v).clamp(umin, umax));
            self.out.integral.push(self.buf[n]);
            self.next_sample += 1;
        }
    }

    fn event(&mut self, m: &mut Mode, t: f64, x: &mut Vec<f64>, stop: &Stop) -> Result<Action, DesignError> {
        let lp = self.lp;
        let n = lp.n();
        let Pid { kp, ti, .. } = lp.pid;
        let (umin, umax) = lp.limits;
        let z: &[f64] = x;
        self.history.borrow_mut().append(&mut self.new_steps);
        match stop {
            Stop::End if t >= self.t_end => return Ok(Action::Stop),
            Stop::End => {
                // A segment boundary (dead time): the delayed input may jump or bend here, and
                // with it the Filippov weight of a sliding motion on the limit; when it has
                // left [0, 1] the mode is decided afresh below, as after an event.
                let leave = m.sliding && {
                    let u = if m.region > 0 { umax } else { umin };
                    let need = -dv_without_integral(&lp.ss, z, self.plant_input_now(t, u), &lp.pid, n);
                    let full = kp / ti * (lp.r - lp.y_of(z));
                    !(need >= full.min(0.0) && need <= full.max(0.0))
                };
                if !leave {
                    return Ok(Action::Continue);
                }
            }
            Stop::Event { .. } => {
                self.switches += 1;
                if lp.delay > 0.0 {
                    // Every mode change may put a kink into u; the plant sees it L later.
                    let kt = t + lp.delay;
                    let pos = self.kinks.partition_point(|k| *k < kt);
                    self.kinks.insert(pos, kt);
                }
                if self.switches > MAX_SWITCHES {
                    return Err(DesignError::Unsupported(format!(
                        "more than {MAX_SWITCHES} controller mode changes before t = {t}"
                    )));
                }
            }
        }
        // Decide the new mode from the rates just after the event (or the boundary).
        let v = lp.v_of(z);
        let tol = 1e-12 * (umax - umin).abs().max(v.abs());
        let near_max = (v - umax).abs() <= tol;
        let near_min = (v - umin).abs() <= tol;
        m.sliding = false;
        if near_max || near_min {
            let lim = if near_max { 1i8 } else { -1 };
            // dv/dt in the saturated (with clamping frozen or not) and the unsaturated branch.
            let e = lp.r - lp.y_of(z);
            let u = if near_max { umax } else { umin };
            // The plant's input now: the actuator output, or with dead time its value L ago.
            let up = self.plant_input_now(t, u);
            let dv0 = dv_without_integral(&lp.ss, z, up, &lp.pid, n);
            let di_inside = match lp.rule {
                AntiWindup::None => kp / ti * e,
                AntiWindup::BackCalculation { tracking_time } => kp / ti * e + (u - v) / tracking_time,
                AntiWindup::Clamping => kp / ti * e,
            };
            let di_outside = match lp.rule {
                AntiWindup::Clamping if e * f64::from(lim) > 0.0 => 0.0,
                _ => di_inside,
            };
            let out_rate = (dv0 + di_outside) * f64::from(lim);
            let in_rate = (dv0 + di_inside) * f64::from(lim);
            if out_rate > 0.0 {
                m.region = lim;
            } else if in_rate < 0.0 {
                m.region = 0;
            } else {
                // Attracted from both sides: slide on the limit (clamping only).
                m.region = lim;
                m.sliding = matches!(lp.rule, AntiWindup::Clamping);
            }
        } else {
            m.region = lp.region_of(v);
        }
        Ok(Action::Continue)
    }
}

/// $dv/dt$ without the integral's contribution: $-K_p\dot y + \dot D$, with
/// $D = -K_pN(y - w)$ and $\dot w = (N/T_d)(y - w)$.
fn dv_without_integral(ss: &lure_lti::StateSpace, z: &[f64], u: f64, pid: &Pid, n: usize) -> f64 {
    let ydot = lure_sim::output_rate(&ss.a, &ss.b, |i| ss.c[i], &z[..n], u);
    let mut dv = -pid.kp * ydot;
    if pid.td > 0.0 {
        let y = (0..n).map(|i| ss.c[i] * z[i]).sum::<f64>();
        let wdot = pid.n / pid.td * (y - z[n + 1]);
        dv += -pid.kp * pid.n * (ydot - wdot);
    }
    dv
}

fn metrics(r: &StepResponse, step: f64, umin: f64, umax: f64) -> StepMetrics {
    let rel: Vec<f64> = r.y.iter().map(|y| y / step).collect();
    let (ipk, pk) = rel.iter().enumerate().fold((0, f64::NEG_INFINITY), |a, (i, v)| if *v > a.1 { (i, *v) } else { a });
    let overshoot_percent = ((pk - 1.0) * 100.0).max(0.0);
    let rise_time = rel.iter().position(|v| *v >= 0.9).map(|i| r.t[i]);
    let last_out = rel.iter().rposition(|v| (v - 1.0).abs() > 0.02);
    let settling_time = match last_out {
        None => Some(0.0),
        Some(i) if i + 1 < rel.len() => Some(r.t[i + 1]),
        Some(_) => None,
    };
    let mut iae = 0.0;
    let mut sat_time = 0.0;
    for i in 1..r.t.len() {
        let h = r.t[i] - r.t[i - 1];
        iae += 0.5 * h * ((step - r.y[i]).abs() + (step - r.y[i - 1]).abs());
        // At a limit counts (a clamped integrator can hold v on it, to rounding), to 1e-9 of
        // the actuator's range.
        let tol = 1e-9 * (umax - umin);
        let s = |k: usize| r.v[k] >= umax - tol || r.v[k] <= umin + tol;
        if s(i) && s(i - 1) {
            sat_time += h;
        }
    }
    let span = r.t.last().copied().unwrap_or(1.0) - r.t.first().copied().unwrap_or(0.0);
    StepMetrics {
        overshoot_percent,
        peak_time: r.t[ipk],
        rise_time,
        settling_time,
        iae,
        saturated_fraction: if span > 0.0 { sat_time / span } else { 0.0 },
        max_integral: r.integral.iter().fold(0.0f64, |m, v| m.max(v.abs())),
    }
}
