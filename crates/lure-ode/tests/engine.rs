//! The hybrid event engine: resets, mode switches, stops, the event budget, and the same
//! steps as a loop written directly over `integrate`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use approx::assert_abs_diff_eq;
use lure_ode::{drive, integrate, Action, Control, Crossing, Ending, OdeError, Options, Segment, Step, Stop};

/// A ball dropped from height 1 under unit gravity, restitution `e`: $x'' = -1$, at $x = 0$
/// falling the velocity is reset to $-e\,v$.
struct Ball {
    e: f64,
    t_end: f64,
    impacts: Vec<f64>,
}

impl Control<()> for Ball {
    type Error = OdeError;

    fn segment(&mut self, _: &mut (), t: f64, _x: &[f64]) -> Result<Option<Segment>, OdeError> {
        Ok((t < self.t_end).then(|| Segment { t_end: self.t_end, directions: vec![Crossing::Falling] }))
    }

    fn event(&mut self, _: &mut (), t: f64, x: &mut Vec<f64>, stop: &Stop) -> Result<Action, OdeError> {
        match stop {
            Stop::End => Ok(Action::Stop),
            Stop::Event { .. } => {
                self.impacts.push(t);
                x[0] = 0.0;
                x[1] *= -self.e;
                Ok(Action::Continue)
            }
        }
    }
}

fn ball(e: f64, max_events: usize) -> (lure_ode::Run, Vec<f64>) {
    let mut ctl = Ball { e, t_end: 10.0, impacts: Vec::new() };
    let opts = Options { rtol: 1e-12, atol: 1e-14, ..Default::default() };
    let run = drive(
        &mut (),
        (0.0, vec![1.0, 0.0]),
        &opts,
        max_events,
        &mut |_, _, x, dx| {
            dx[0] = x[1];
            dx[1] = -1.0;
        },
        &mut |_, _, x, g| g[0] = x[0],
        &mut ctl,
    )
    .unwrap();
    (run, ctl.impacts)
}

#[test]
fn bouncing_ball_resets_at_the_closed_form_impacts_and_stops_at_the_budget() {
    // Closed form: the first impact at sqrt(2), then flights of 2 e^k sqrt(2) (launch speed
    // e^k sqrt(2) under unit gravity): t_n = sqrt(2) (1 + 2 (e + ... + e^(n-1))).
    let e = 0.5;
    let (run, impacts) = ball(e, 5);
    assert_eq!(run.ending, Ending::Budget);
    // The event that exceeds the budget is handled before the run ends: six impacts.
    assert_eq!((run.events, impacts.len()), (6, 6));
    let s2 = std::f64::consts::SQRT_2;
    let mut expected = s2;
    for (k, t) in impacts.iter().enumerate() {
        assert_abs_diff_eq!(*t, expected, epsilon = 1e-9);
        expected += 2.0 * s2 * e.powi(k as i32 + 1);
    }
    assert_abs_diff_eq!(run.t, impacts[5], epsilon = 0.0);
    // Elastic bounces (e = 1) over t in [0, 10]: impacts at sqrt(2) (1 + 2k), k = 0, 1, 2, 3;
    // the run ends at the end time with the ball in flight.
    let (run, impacts) = ball(1.0, 100);
    assert_eq!(run.ending, Ending::Stopped);
    assert_eq!(impacts.len(), 4);
    for (k, t) in impacts.iter().enumerate() {
        assert_abs_diff_eq!(*t, s2 * (1.0 + 2.0 * k as f64), epsilon = 1e-9);
    }
    assert_abs_diff_eq!(run.t, 10.0, epsilon = 0.0);
    // Height at t = 10: last impact at 7 sqrt(2) with upward speed sqrt(2).
    let tau = 10.0 - 7.0 * s2;
    assert_abs_diff_eq!(run.x[0], s2 * tau - 0.5 * tau * tau, epsilon = 1e-9);
}

/// A relay loop $\dot x = u$, $u = -\operatorname{sgn}(x)$ with hysteresis $h$: switching the
/// mode (the sign of $u$) at $x = \pm h$.
struct Relay {
    t_end: f64,
    switches: Vec<f64>,
    steps: usize,
}

impl Control<f64> for Relay {
    type Error = OdeError;

    fn segment(&mut self, u: &mut f64, t: f64, _x: &[f64]) -> Result<Option<Segment>, OdeError> {
        let dir = if *u < 0.0 { Crossing::Falling } else { Crossing::Rising };
        Ok((t < self.t_end).then(|| Segment { t_end: self.t_end, directions: vec![dir] }))
    }

    fn step(&mut self, _: &f64, _: &Step) {
        self.steps += 1;
    }

    fn event(&mut self, u: &mut f64, t: f64, _x: &mut Vec<f64>, stop: &Stop) -> Result<Action, OdeError> {
        if let Stop::Event { .. } = stop {
            self.switches.push(t);
            *u = -*u;
        }
        Ok(Action::Continue)
    }
}

#[test]
fn relay_switches_modes_at_the_hysteresis_levels_and_finishes() {
    // From x = 0 with u = -1: x reaches -h at t = h, then climbs to +h in 2h, and so on:
    // switches at h (2k + 1). The run finishes when the segment after the end time is refused.
    let (h, t_end) = (0.25, 3.0);
    let mut ctl = Relay { t_end, switches: Vec::new(), steps: 0 };
    let mut u = -1.0;
    let run = drive(
        &mut u,
        (0.0, vec![0.0]),
        &Options::default(),
        1000,
        &mut |u, _, _, dx| dx[0] = *u,
        &mut |u, _, x, g| g[0] = if *u < 0.0 { x[0] + h } else { x[0] - h },
        &mut ctl,
    )
    .unwrap();
    assert_eq!(run.ending, Ending::Finished);
    assert!(ctl.steps >= ctl.switches.len());
    let expected: Vec<f64> = (0..).map(|k| h * (2 * k + 1) as f64).take_while(|t| *t < t_end).collect();
    assert_eq!(ctl.switches.len(), expected.len());
    for (t, want) in ctl.switches.iter().zip(&expected) {
        assert_abs_diff_eq!(*t, *want, epsilon = 1e-12);
    }
    // Switch n (at (2n - 1) h) leaves u = +1 at x = -h when n is odd, u = -1 at x = +h when
    // it is even; from the last one x moves linearly to the end time.
    let last = expected[expected.len() - 1];
    let sign = if expected.len().is_multiple_of(2) { -1.0 } else { 1.0 };
    let x_last = if expected.len().is_multiple_of(2) { h } else { -h };
    assert_abs_diff_eq!(run.x[0], x_last + sign * (t_end - last), epsilon = 1e-12);
}

#[test]
fn the_engine_makes_the_same_steps_as_a_loop_over_integrate() {
    // A damped oscillator whose damping switches sign with x: the same segments written as a
    // loop over integrate and driven by the engine agree to the last bit.
    let f = |c: f64, x: &[f64], dx: &mut [f64]| {
        dx[0] = x[1];
        dx[1] = -x[0] - c * x[1];
    };
    let opts = Options { rtol: 1e-9, atol: 1e-12, ..Default::default() };
    let (t_end, x0) = (20.0, vec![1.0, 0.3]);
    // By hand.
    let (mut t, mut x, mut c) = (0.0, x0.clone(), 0.2);
    let mut hand = Vec::new();
    while t < t_end {
        let out = integrate(
            &mut |_, xx, dx| f(c, xx, dx),
            t,
            &x,
            t_end,
            &opts,
            &[Crossing::Both],
            &mut |_, xx, g| g[0] = xx[0],
            &mut |s| hand.push((s.t0, s.t1)),
        )
        .unwrap();
        t = out.t;
        x = out.x;
        if out.stop == Stop::End {
            break;
        }
        c *= -0.5;
    }
    // Driven.
    struct Same {
        t_end: f64,
        steps: Vec<(f64, f64)>,
    }
    impl Control<f64> for Same {
        type Error = OdeError;
        fn segment(&mut self, _: &mut f64, t: f64, _: &[f64]) -> Result<Option<Segment>, OdeError> {
            Ok((t < self.t_end).then(|| Segment { t_end: self.t_end, directions: vec![Crossing::Both] }))
        }
        fn step(&mut self, _: &f64, s: &Step) {
            self.steps.push((s.t0, s.t1));
        }
        fn event(&mut self, c: &mut f64, _: f64, _: &mut Vec<f64>, stop: &Stop) -> Result<Action, OdeError> {
            if *stop == Stop::End {
                return Ok(Action::Stop);
            }
            *c *= -0.5;
            Ok(Action::Continue)
        }
    }
    let mut ctl = Same { t_end, steps: Vec::new() };
    let run = drive(
        &mut 0.2,
        (0.0, x0),
        &opts,
        usize::MAX,
        &mut |c, _, xx, dx| f(*c, xx, dx),
        &mut |_, _, xx, g| g[0] = xx[0],
        &mut ctl,
    )
    .unwrap();
    assert!(hand.len() > 20);
    assert_eq!(ctl.steps, hand);
    assert_eq!((run.t, run.x), (t, x));
}

#[test]
fn integrator_errors_reach_the_caller() {
    // x' = x^2 from 1 blows up at t = 1: divergence before the end time.
    struct Once;
    impl Control<()> for Once {
        type Error = OdeError;
        fn segment(&mut self, _: &mut (), _: f64, _: &[f64]) -> Result<Option<Segment>, OdeError> {
            Ok(Some(Segment { t_end: 2.0, directions: vec![] }))
        }
        fn event(&mut self, _: &mut (), _: f64, _: &mut Vec<f64>, _: &Stop) -> Result<Action, OdeError> {
            Ok(Action::Stop)
        }
    }
    let r = drive(
        &mut (),
        (0.0, vec![1.0]),
        &Options::default(),
        10,
        &mut |_, _, x, dx| dx[0] = x[0] * x[0],
        &mut |_, _, _, _| {},
        &mut Once,
    );
    match r {
        Err(OdeError::Diverged { time, .. }) => assert!(time > 0.99 && time <= 1.0, "{time}"),
        Err(OdeError::StepSizeTooSmall { time }) => assert!(time > 0.99 && time <= 1.0, "{time}"),
        other => panic!("{other:?}"),
    }
}
