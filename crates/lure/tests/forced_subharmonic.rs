//! Period doubling along the exact forced branch, and the period-2 orbits born there, against
//! an independent long simulation.
//!
//! The loop: $u = e^3$ before $1/(s^2 + 0.1s)$, $e = 5\sin\omega t - y$. Its error obeys
//! Ueda's forced Duffing equation $\ddot e + 0.1\dot e + e^3 = \ddot r + 0.1\dot r$, known for
//! period doubling under strong forcing.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use approx::assert_abs_diff_eq;

const LOOP: &str = r#"
[plant]
num = [1.0]
den = [1.0, 0.1, 0.0]
[nonlinearity]
kind = "cubic"
gain = 1.0
"#;

/// Independent values: SciPy `solve_ivp` (DOP853, rtol = atol = 1e-13) of
/// $\dot x_1 = x_2$, $\dot x_2 = -0.1x_2 + (5\sin\omega t - x_1)^3$, $y = x_1$, at
/// $\omega = 1.0194891981545557$ (the 14th frequency of the grid 0.9–1.2, 31 points), 1500
/// forcing periods from $x(0) = (-1, 2)$ and from rest: the stroboscopic points alternate
/// between two states (a period-2 orbit), one orbit from each start, mirror images under the
/// loop's symmetry $x(t + T/2) \mapsto -x$. Half the peak-to-peak of $y$ over two periods
/// (200001 samples): 7.343341347.
const STROBE: [[(f64, f64); 2]; 2] = [
    [(0.8253287125, 6.9878433561), (0.7293441111, 6.3307105463)],
    [(-1.4091605461, 6.2417929056), (-1.2124975469, 5.6894422173)],
];

#[test]
fn period_doubling_and_the_period_two_orbits_match_a_long_simulation() {
    let lp = lure::io::loop_text(LOOP, "ueda").unwrap();
    let rep = lure::forced(&lp, 5.0, 0.9, 1.2, 31).unwrap();
    assert!(rep.exact.missing_reason.is_none());
    // One multiplier crossing -1 on the branch, the period-1 orbit stable above it.
    assert_eq!(rep.exact.subharmonics.len(), 1, "{:?}", rep.exact.subharmonics);
    let pd = rep.exact.subharmonics[0];
    assert_eq!(pd.period_multiple, 2);
    assert!(pd.stable && pd.frequency > 1.02 && pd.frequency < 1.04, "{pd:?}");
    // Just below it the period-1 orbit has a multiplier beyond -1 and the period-2 orbits are
    // stable (a supercritical doubling), at the grid frequency simulated independently.
    let w = rep.df.response[13].frequency;
    assert_abs_diff_eq!(w, 1.0194891981545557, epsilon = 1e-13);
    let at: Vec<_> = rep.exact.orbits.iter().filter(|o| o.frequency == w).collect();
    let p1: Vec<_> = at.iter().filter(|o| o.period_multiple == 1).collect();
    let p2: Vec<_> = at.iter().filter(|o| o.period_multiple == 2).collect();
    assert_eq!(p1.len(), 1);
    assert!(!p1[0].stable && p1[0].floquet.iter().any(|m| m.re < -1.0 && m.im.abs() < 1e-9), "{:?}", p1[0]);
    assert_eq!(p2.len(), 2, "{p2:?}");
    let ss = lure::lti::StateSpace::from_tf(&lp.plant).unwrap();
    for o in &p2 {
        assert!(o.stable, "{o:?}");
        assert_abs_diff_eq!(o.amplitude, 7.343341347, epsilon = 1e-8);
        let x = lure::nalgebra::DVector::from_column_slice(&o.initial_state);
        let (y0, yd0) = ((&ss.c * &x)[0], (&ss.c * &ss.a * &x)[0]);
        // The orbit's state at t = 0 is one of the simulation's stroboscopic points.
        let d = STROBE.iter().flatten().map(|p| (p.0 - y0).abs().max((p.1 - yd0).abs())).fold(f64::INFINITY, f64::min);
        assert!(d < 1e-9, "period-2 orbit at (y, y') = ({y0}, {yd0}) is {d} from the simulated ones");
    }
    // The two orbits are the two of the simulation (not one orbit twice).
    let which = |o: &&&lure::ForcedOrbit| {
        let x = lure::nalgebra::DVector::from_column_slice(&o.initial_state);
        let y0 = (&ss.c * &x)[0];
        usize::from(y0 < 0.0)
    };
    assert_ne!(which(&p2[0]), which(&p2[1]));
}
