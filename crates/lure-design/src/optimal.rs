//! Time-optimal (bang-bang) control of the double integrator $\ddot x = u$, $|u| \le U$.
//!
//! By Pontryagin's maximum principle the optimal control takes only the values $\pm U$ and
//! switches at most once, on the switching curve $x = -\dot x|\dot x|/(2U)$ (Pontryagin et al.
//! 1962; Athans & Falb, *Optimal Control*, 1966, §7.2): in feedback form
//! $$u = -U\operatorname{sgn}\\!\Big(x + \frac{\dot x|\dot x|}{2U}\Big),$$
//! with $u = -U\operatorname{sgn}\dot x$ on the curve itself. From a point above the curve
//! ($\sigma > 0$) the minimum time is
//! $$t^* = \frac{\dot x_0 + 2\sqrt{U x_0 + \dot x_0^2/2}}{U},$$
//! and symmetrically below it. [`time_optimal`] gives the closed form; [`simulate_time_optimal`]
//! flies the feedback law event-exactly, so the two can be checked against each other.

use crate::error::{finite, positive, DesignError};
use lure_ode::{drive, Action, Control, Crossing, Options, Segment, Step, Stop};

/// The closed-form time-optimal manoeuvre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BangBang {
    /// The first control value ($+U$ or $-U$; 0 at the origin).
    pub first: f64,
    /// When the control switches (0 when the start is on the switching curve).
    pub switch_time: f64,
    /// The state $(x, \dot x)$ at the switch.
    pub switch_point: (f64, f64),
    /// The minimum time to the origin.
    pub final_time: f64,
}

/// $\sigma = x + \dot x|\dot x|/(2U)$: positive above the switching curve.
pub fn switching_function(x: f64, v: f64, umax: f64) -> f64 {
    x + v * v.abs() / (2.0 * umax)
}

/// The time-optimal manoeuvre from $(x_0, \dot x_0)$ to the origin with $|u| \le U$.
///
/// # Errors
/// Non-finite state; $U \le 0$.
pub fn time_optimal(x0: f64, v0: f64, umax: f64) -> Result<BangBang, DesignError> {
    finite("x0", x0)?;
    finite("v0", v0)?;
    positive("umax", umax)?;
    if x0 == 0.0 && v0 == 0.0 {
        return Ok(BangBang { first: 0.0, switch_time: 0.0, switch_point: (0.0, 0.0), final_time: 0.0 });
    }
    let s = switching_function(x0, v0, umax);
    // Reflect so that the start is above the curve (or on its upper branch): u = -U first.
    let (sg, x, v) = if s > 0.0 || (s == 0.0 && v0 > 0.0) { (1.0, x0, v0) } else { (-1.0, -x0, -v0) };
    // Phase 1 with u = -U until the branch x = v^2/(2U), v < 0: v1 = -sqrt(U x + v^2/2).
    let v1 = -(umax * x + 0.5 * v * v).max(0.0).sqrt();
    let t1 = (v - v1) / umax;
    let x1 = 0.5 * v1 * v1 / umax;
    let t2 = -v1 / umax;
    Ok(BangBang { first: -sg * umax, switch_time: t1, switch_point: (sg * x1, sg * v1), final_time: t1 + t2 })
}

/// A simulated time-optimal flight.
#[derive(Debug, Clone, PartialEq)]
pub struct Flight {
    /// Sample times.
    pub t: Vec<f64>,
    /// Position.
    pub x: Vec<f64>,
    /// Velocity.
    pub v: Vec<f64>,
    /// Control.
    pub u: Vec<f64>,
    /// Located switching instant (`None` without a switch).
    pub switch_time: Option<f64>,
    /// Arrival time: when the velocity returns to zero in the final arc.
    pub arrival_time: f64,
    /// $\sqrt{x^2 + \dot x^2}$ at arrival.
    pub miss: f64,
}

/// Flies the feedback law $u = -U\operatorname{sgn}\sigma$ from $(x_0, \dot x_0)$: the first
/// arc until $\sigma = 0$ (a located event), then the arc along the curve until $\dot x = 0$.
///
/// # Errors
/// As [`time_optimal`]; the integrator's errors.
pub fn simulate_time_optimal(x0: f64, v0: f64, umax: f64) -> Result<Flight, DesignError> {
    let plan = time_optimal(x0, v0, umax)?;
    let fl = Flight {
        t: vec![0.0],
        x: vec![x0],
        v: vec![v0],
        u: vec![plan.first],
        switch_time: None,
        arrival_time: 0.0,
        miss: 0.0,
    };
    if plan.final_time == 0.0 {
        return Ok(fl);
    }
    let horizon = 4.0 * plan.final_time + 1.0;
    let opts = Options { rtol: 1e-12, atol: 1e-14, max_step: plan.final_time / 50.0, ..Options::default() };
    let on_curve = switching_function(x0, v0, umax) == 0.0;
    // Arc 1 ends on the curve; arc 2 ends where the velocity vanishes. A start on the curve
    // has only the second.
    let mut arc = Arc { index: usize::from(on_curve), u: plan.first };
    let mut ctl = Arcs { fl, horizon };
    let run = drive(
        &mut arc,
        (0.0, vec![x0, v0]),
        &opts,
        1,
        &mut |a, _t, z, o| {
            o[0] = z[1];
            o[1] = a.u;
        },
        &mut |a, _t, z, o| {
            o[0] = if a.index == 0 { switching_function(z[0], z[1], umax) } else { z[1] };
        },
        &mut ctl,
    )?;
    let mut fl = ctl.fl;
    fl.arrival_time = run.t;
    fl.miss = run.x[0].hypot(run.x[1]);
    Ok(fl)
}

/// The arc being integrated (0: to the switching curve, 1: to rest) and its input.
struct Arc {
    index: usize,
    u: f64,
}

/// What the time-optimal run records: the samples of each arc and the switching instant.
struct Arcs {
    fl: Flight,
    horizon: f64,
}

impl Control<Arc> for Arcs {
    type Error = DesignError;

    fn segment(&mut self, _arc: &mut Arc, _t: f64, _x: &[f64]) -> Result<Option<Segment>, DesignError> {
        Ok(Some(Segment { t_end: self.horizon, directions: vec![Crossing::Both] }))
    }

    fn step(&mut self, arc: &Arc, s: &Step) {
        let mut b = [0.0; 2];
        for k in 1..=8 {
            let ts = s.t0 + (s.t1 - s.t0) * f64::from(k) / 8.0;
            s.eval(ts, &mut b);
            self.fl.t.push(ts);
            self.fl.x.push(b[0]);
            self.fl.v.push(b[1]);
            self.fl.u.push(arc.u);
        }
    }

    fn event(&mut self, arc: &mut Arc, t: f64, _x: &mut Vec<f64>, stop: &Stop) -> Result<Action, DesignError> {
        if !matches!(stop, Stop::Event { .. }) {
            return Err(DesignError::NoOscillation(format!(
                "the time-optimal arc {} did not end within {} s",
                arc.index + 1,
                self.horizon
            )));
        }
        if arc.index == 0 {
            self.fl.switch_time = Some(t);
            arc.u = -arc.u;
            arc.index = 1;
            return Ok(Action::Continue);
        }
        Ok(Action::Stop)
    }
}
