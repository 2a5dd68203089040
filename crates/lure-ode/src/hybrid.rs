//! The hybrid event engine: one driver for every mode-switching integration.
//!
//! A hybrid run alternates continuous segments and discrete events. The caller's state `S`
//! (the discrete mode and whatever the vector field of a segment depends on) is fixed during a
//! segment and changed only between segments. For each segment the engine
//!
//! 1. asks [`Control::segment`] for the segment's end time and the directions of its guards
//!    (`None` ends the run),
//! 2. integrates $\dot x = f_S(t, x)$ with [`integrate`] (the same Dormand–Prince steps, step
//!    control and event location as a direct call), stopping at the first guard $g_{S,k}$ that
//!    crosses in its direction, and hands every accepted step to [`Control::step`],
//! 3. hands the end of the segment (the end time, or the guard that fired) to
//!    [`Control::event`], which may switch the mode (change `S`), reset the state (change `x`),
//!    or stop the run ([`Action`]).
//!
//! **Budget.** Guard events after which the run goes on are counted; more than `max_events`
//! of them end the run with [`Ending::Budget`] (after [`Control::event`] has seen the last
//! one), so every run is bounded: by `max_events` events, each segment by
//! [`Options::max_steps`] steps.
//!
//! The engine does not choose steps itself: a loop written directly over [`integrate`] and the
//! same loop driven by [`drive`] make the same floating-point steps.

use crate::dopri::{integrate, Crossing, Options, Step, Stop};
use crate::error::OdeError;

/// The segment to integrate next.
#[derive(Debug, Clone, PartialEq)]
pub struct Segment {
    /// Its end time (forward or backward of the current time; equal to it: an empty segment,
    /// which ends at once with [`Stop::End`]).
    pub t_end: f64,
    /// The crossing direction of each guard (one per value the guard function fills).
    pub directions: Vec<Crossing>,
}

/// What the run does after a segment ends.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Action {
    /// Go on with the next segment (from the state as [`Control::event`] left it).
    Continue,
    /// End the run here ([`Ending::Stopped`]).
    Stop,
}

/// How a run of [`drive`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    /// [`Control::event`] returned [`Action::Stop`].
    Stopped,
    /// [`Control::segment`] returned `None`.
    Finished,
    /// More than `max_events` guard events.
    Budget,
}

/// The end of a run of [`drive`].
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// The final time.
    pub t: f64,
    /// The state there.
    pub x: Vec<f64>,
    /// Guard events after which the run went on.
    pub events: usize,
    /// Why it ended.
    pub ending: Ending,
}

/// The caller's side of a hybrid run: where segments end and what happens at events. The
/// vector field and the guards are separate functions of [`drive`], so that they can borrow
/// what the control records into.
pub trait Control<S> {
    /// The caller's error (the integrator's errors convert into it).
    type Error: From<OdeError>;

    /// The segment to integrate from $(t, x)$ in state `state` (which it may update, e.g. with
    /// data the segment's field depends on), or `None` when the run is over.
    ///
    /// # Errors
    /// The caller's (the run stops with it).
    fn segment(&mut self, state: &mut S, t: f64, x: &[f64]) -> Result<Option<Segment>, Self::Error>;

    /// Each accepted step of the current segment, in order (the last one ends at the event).
    fn step(&mut self, _state: &S, _step: &Step) {}

    /// The segment ended at `t` in state `x`, for `stop` (its end time, or guard `index`):
    /// switch the mode (change `state`), reset `x`, and say whether to go on.
    ///
    /// # Errors
    /// The caller's (the run stops with it).
    fn event(&mut self, state: &mut S, t: f64, x: &mut Vec<f64>, stop: &Stop) -> Result<Action, Self::Error>;
}

/// A mode-dependent vector field or guard function: `(state, t, x, out)`.
pub type ModeFn<'a, S> = dyn FnMut(&S, f64, &[f64], &mut [f64]) + 'a;

/// Drives a hybrid run from $(t_0, x_0)$ in state `state`: segments of $\dot x$ = `field`
/// with guard values `guards` (one per direction of the segment), ends of segments and events
/// decided by `control`, at most `max_events` guard events.
///
/// # Errors
/// The integrator's errors ([`OdeError`], converted), and the control's.
pub fn drive<S, C: Control<S>>(
    state: &mut S,
    (t0, x0): (f64, Vec<f64>),
    opts: &Options,
    max_events: usize,
    field: &mut ModeFn<'_, S>,
    guards: &mut ModeFn<'_, S>,
    control: &mut C,
) -> Result<Run, C::Error> {
    let mut t = t0;
    let mut x = x0;
    let mut events = 0usize;
    loop {
        let Some(seg) = control.segment(state, t, &x)? else {
            return Ok(Run { t, x, events, ending: Ending::Finished });
        };
        let out = {
            let s: &S = state;
            let ctl = &mut *control;
            integrate(
                &mut |tt, xx, dx| field(s, tt, xx, dx),
                t,
                &x,
                seg.t_end,
                opts,
                &seg.directions,
                &mut |tt, xx, gv| guards(s, tt, xx, gv),
                &mut |step| ctl.step(s, step),
            )?
        };
        t = out.t;
        x = out.x;
        let action = control.event(state, t, &mut x, &out.stop)?;
        if action == Action::Stop {
            return Ok(Run { t, x, events, ending: Ending::Stopped });
        }
        if matches!(out.stop, Stop::Event { .. }) {
            events += 1;
            if events > max_events {
                return Ok(Run { t, x, events, ending: Ending::Budget });
            }
        }
    }
}
