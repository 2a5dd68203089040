//! The catalogue's characteristics, loops traced by triangle waves, sectors and bad input.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use approx::{abs_diff_eq, assert_abs_diff_eq};
use lure_nonlinearities::{Direction, Element, Guard, Kind, NlError, ParamValue, State};
use proptest::prelude::*;

fn el(s: &str) -> Element {
    Element::from_inline(s).unwrap()
}

/// Drives an element with a triangle wave between -a and a (n samples per leg, starting at 0
/// rising), returning (x, y) pairs.
fn triangle(e: &Element, a: f64, legs: usize, n: usize) -> Vec<(f64, f64)> {
    let mut s = e.initial_state(0.0);
    let mut x = 0.0;
    let mut out = vec![(0.0, e.output(&s, 0.0))];
    let mut targets = vec![a];
    for k in 0..legs {
        targets.push(if k % 2 == 0 { -a } else { a });
    }
    for t in targets {
        for i in 1..=n {
            let xi = x + (t - x) * (i as f64 / n as f64);
            let prev = out.last().map(|p| p.0).unwrap_or(0.0);
            e.advance(&mut s, prev, xi);
            out.push((xi, e.output(&s, xi)));
        }
        x = t;
    }
    out
}

#[test]
fn saturation_by_breakpoint_or_output_limit() {
    let a = el("saturation(slope=2, breakpoint=1.5)");
    let b = el("saturation(slope=2, output_limit=3)");
    for x in [-4.0, -1.5, -1.0, 0.0, 0.7, 1.5, 1.5000001, 9.0] {
        assert_eq!(a.eval(x), b.eval(x));
    }
    assert_eq!(a.eval(1.5), Some(3.0));
    assert_eq!(a.eval(-10.0), Some(-3.0));
    assert_eq!(a.eval(0.5), Some(1.0));
    assert_eq!(a.breakpoints(10.0), vec![-1.5, 1.5]);
}

#[test]
fn deadzone_at_and_beyond_its_edge() {
    let d = el("deadzone(slope=2, half_width=0.5)");
    assert_eq!(d.eval(0.5), Some(0.0));
    assert_eq!(d.eval(-0.5), Some(0.0));
    assert_eq!(d.eval(1.5), Some(2.0));
    assert_eq!(d.eval(-1.5), Some(-2.0));
}

#[test]
fn relay_levels_on_both_sides_of_each_jump() {
    let r = el("relay(output=2, deadzone=0.5)");
    assert!(!r.has_memory());
    assert_eq!(r.eval(0.4999999), Some(0.0));
    assert_eq!(r.eval(0.5), Some(2.0));
    assert_eq!(r.eval(-0.5000001), Some(-2.0));
    assert_eq!(r.sector().unwrap().k2, 4.0);
    let ideal = el("relay");
    assert_eq!(ideal.eval(0.0), Some(0.0));
    assert_eq!(ideal.eval(1e-300), Some(1.0));
    assert_eq!(ideal.sector().unwrap().k2, f64::INFINITY);
}

#[test]
fn two_level_hysteresis_loop() {
    // M = 1, h = 0.2: switches up at +0.2 and down at -0.2.
    let r = el("relay(output=1, hysteresis=0.2)");
    assert!(r.has_memory() && r.sector().is_none());
    let tr = triangle(&r, 1.0, 4, 1000);
    for w in tr.windows(2) {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        if y1 != y0 {
            let rising = x1 > x0;
            if rising {
                assert!(y1 == 1.0 && x0 < 0.2 && x1 >= 0.2, "{x0} {x1}");
            } else {
                assert!(y1 == -1.0 && x0 > -0.2 && x1 <= -0.2, "{x0} {x1}");
            }
        }
    }
    // Inside the band the output depends on the direction of travel.
    let mut s = r.initial_state(-1.0);
    r.advance(&mut s, -1.0, 0.1);
    assert_eq!(r.output(&s, 0.1), -1.0);
    r.advance(&mut s, 0.1, 0.3);
    r.advance(&mut s, 0.3, 0.1);
    assert_eq!(r.output(&s, 0.1), 1.0);
}

#[test]
fn three_level_relay_thresholds() {
    // delta = 0.5, h = 0.1: on at 0.6, off at 0.4; -0.6 / -0.4 symmetric.
    let r = el("relay(output=1, deadzone=0.5, hysteresis=0.1)");
    let s0 = r.initial_state(0.0);
    assert_eq!(s0, State::Relay { level: 0 });
    assert_eq!(r.next_switch(&s0, Direction::Rising), Some(0.6));
    assert_eq!(r.next_switch(&s0, Direction::Falling), Some(-0.6));
    let tr = triangle(&r, 1.0, 3, 2000);
    let switches: Vec<(f64, f64, f64)> =
        tr.windows(2).filter(|w| w[0].1 != w[1].1).map(|w| (w[0].0, w[1].0, w[1].1)).collect();
    // 0 -> 1 at 0.6 rising, 1 -> 0 at 0.4 falling, 0 -> -1 at -0.6, -1 -> 0 at -0.4 rising, ...
    let expect = [(0.6, 1.0), (0.4, 0.0), (-0.6, -1.0), (-0.4, 0.0), (0.6, 1.0)];
    for ((x0, x1, y), (lvl, want)) in switches.iter().zip(expect) {
        assert!(x0.min(*x1) <= lvl + 1e-12 && lvl <= x0.max(*x1) + 1e-12 && *y == want, "{x0} {x1} {y}");
    }
    assert_eq!(r.guards(&State::Relay { level: 1 }), vec![Guard::Level { level: 0.4, direction: Direction::Falling }]);
}

#[test]
fn wide_hysteresis_three_level_relay_goes_through_zero() {
    // delta = 0.1 < h = 0.3: leaving +M at delta - h = -0.2 goes to 0, and to -M at -0.4.
    let r = el("relay(deadzone=0.1, hysteresis=0.3)");
    let mut s = State::Relay { level: 1 };
    r.advance(&mut s, 1.0, -0.3);
    assert_eq!(s, State::Relay { level: 0 });
    r.advance(&mut s, -0.3, -0.4);
    assert_eq!(s, State::Relay { level: -1 });
}

#[test]
fn backlash_loop() {
    // K = 1, b = 0.4 (play +-0.2).
    let b = el("backlash(slope=1, gap=0.4)");
    let tr = triangle(&b, 1.0, 4, 4000);
    // After the first rise the output is on the upper branch x - 0.2 when rising in contact,
    // x + 0.2 when falling in contact, constant in the gap.
    let mut rising_contact = 0;
    let mut falling_contact = 0;
    for w in tr.windows(2).skip(4000) {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        if y1 != y0 {
            if x1 > x0 {
                assert_abs_diff_eq!(y1, (x1 - 0.2), epsilon = 1e-12);
                rising_contact += 1;
            } else {
                assert_abs_diff_eq!(y1, (x1 + 0.2), epsilon = 1e-12);
                falling_contact += 1;
            }
        }
        assert!(y1 >= x1 - 0.2 - 1e-12 && y1 <= x1 + 0.2 + 1e-12);
    }
    assert!(rising_contact > 1000 && falling_contact > 1000);
    // After the first rise (to x = 1, output 0.8) the input falls: at x = 0.7 the output still
    // holds 0.8 (it holds for 0.4 of travel, down to x = 0.6).
    let top = tr.iter().skip(4000).find(|(x, _)| (*x - 0.7).abs() < 1e-9).unwrap();
    assert!(abs_diff_eq!(top.1, 0.8, epsilon = 1e-12), "{top:?}");
    assert!(b.sector().is_none());
}

#[test]
fn coulomb_quantizer_polynomials() {
    let c = el("coulomb(force=2, viscous=0.5)");
    assert_eq!(c.eval(0.0), Some(0.0));
    assert_eq!(c.eval(2.0), Some(3.0));
    assert_eq!(c.eval(-2.0), Some(-3.0));
    let q = el("quantizer(step=0.5)");
    assert_eq!(q.eval(0.2499), Some(0.0));
    assert_eq!(q.eval(0.25), Some(0.5));
    assert_eq!(q.eval(-0.75), Some(-1.0));
    assert_eq!(q.eval(0.74), Some(0.5));
    assert_eq!(q.breakpoints(1.0), vec![-0.75, -0.25, 0.25, 0.75]);
    assert_eq!(el("square_law(gain=3)").eval(-2.0), Some(-12.0));
    assert_eq!(el("cubic(gain=0.5)").eval(2.0), Some(4.0));
    let cu = el("custom(expr=\"x - x^3/3\")");
    assert_eq!(cu.eval(3.0), Some(-6.0));
    assert!(cu.is_odd());
    assert!(!el("custom(expr='x^2')").is_odd());
}

#[test]
fn table_and_inline_forms_agree() {
    let params =
        vec![("slope".to_string(), ParamValue::Number(2.0)), ("half_width".to_string(), ParamValue::Number(0.5))];
    assert_eq!(Element::from_params("deadzone", &params).unwrap(), el("deadzone( slope = 2 , half_width=0.5 )"));
    assert_eq!(el("relay").kind(), Kind::Relay);
}

#[test]
fn bad_input_names_the_parameter() {
    let cases: Vec<(&str, &str)> = vec![
        ("deadzone(half_width=-1)", "half_width"),
        ("deadzone(half_width=nan)", "half_width"),
        ("quantizer(step=0)", "step"),
        ("quantizer(step=-0.5)", "step"),
        ("saturation(breakpoint=inf)", "breakpoint"),
        ("saturation(slope=-1, breakpoint=1)", "slope"),
        ("saturation(breakpoint=1, output_limit=2)", "output_limit"),
        ("saturation(slope=1)", "breakpoint"),
        ("relay(hysteresis=-0.1)", "hysteresis"),
        ("relay(output=0)", "output"),
        ("backlash(gap=-0.1)", "gap"),
        ("backlash", "gap"),
        ("relay(width=1)", "width"),
        ("custom(expr=\"x +\")", "expr"),
        ("custom(expr=\"x + y\")", "expr"),
        ("custom", "expr"),
        ("custom(expr=\"1/x\")", "expr"),
        ("cubic(gain=abc)", "gain"),
    ];
    for (text, param) in cases {
        let e = Element::from_inline(text).unwrap_err();
        assert!(e.to_string().contains(param), "{text}: {e}");
    }
    assert!(matches!(Element::from_inline("spring(k=1)"), Err(NlError::UnknownKind(k)) if k == "spring"));
    assert!(matches!(Element::from_inline("relay(output=1"), Err(NlError::Inline { .. })));
    assert!(matches!(Element::from_inline("relay(1)"), Err(NlError::Inline { .. })));
}

fn memoryless() -> impl Strategy<Value = Element> {
    let p = 0.01..10.0f64;
    prop_oneof![
        (p.clone(), p.clone()).prop_map(|(k, s)| Element::saturation(k, s).unwrap()),
        (p.clone(), p.clone()).prop_map(|(k, d)| Element::deadzone(k, d).unwrap()),
        (p.clone(), 0.0..5.0f64).prop_map(|(m, d)| Element::relay(m, d, 0.0).unwrap()),
        (0.0..5.0f64, 0.0..5.0f64)
            .prop_filter("non-zero", |(f, c)| f + c > 0.0)
            .prop_map(|(f, c)| Element::coulomb(f, c).unwrap()),
        p.clone().prop_map(|q| Element::quantizer(q).unwrap()),
        p.clone().prop_map(|c| Element::square_law(c).unwrap()),
        p.prop_map(|c| Element::cubic(c).unwrap()),
    ]
}

proptest! {
    #[test]
    fn outputs_lie_in_the_sector(e in memoryless(), x in -100.0..100.0f64) {
        let s = e.sector().unwrap();
        let y = e.eval(x).unwrap();
        prop_assert!(s.contains(x, y), "{e:?} at {x}: {y} outside {s:?}");
    }

    #[test]
    fn catalogue_elements_are_odd(e in memoryless(), x in -100.0..100.0f64) {
        prop_assert_eq!(e.eval(-x).unwrap(), -e.eval(x).unwrap());
    }

    #[test]
    fn deadzone_plus_saturation_is_linear(k in 0.01..10.0f64, d in 0.01..10.0f64, x in -100.0..100.0f64) {
        let sum = Element::deadzone(k, d).unwrap().eval(x).unwrap() + Element::saturation(k, d).unwrap().eval(x).unwrap();
        prop_assert!(abs_diff_eq!(sum, k * x, epsilon = 1e-12 * (k * x).abs().max(k * d)));
    }

    #[test]
    fn reset_forgets_history(h in 0.01..1.0f64, d in 0.0..1.0f64, gap in 0.01..1.0f64,
                             path in proptest::collection::vec(-3.0..3.0f64, 1..20), x in -3.0..3.0f64) {
        for e in [Element::relay(1.0, d, h).unwrap(), Element::backlash(1.5, gap).unwrap()] {
            let mut s = e.initial_state(0.0);
            let mut prev = 0.0;
            for &p in &path {
                e.advance(&mut s, prev, p);
                prev = p;
            }
            // A reset element sees only its new input.
            let fresh = e.initial_state(x);
            let again = e.initial_state(x);
            prop_assert_eq!(fresh, again);
            prop_assert_eq!(e.output(&fresh, x), e.output(&e.initial_state(x), x));
            // And the state is cloneable: a clone evolves identically.
            let mut c = s;
            e.advance(&mut c, prev, x);
            e.advance(&mut s, prev, x);
            prop_assert_eq!(c, s);
        }
    }
}

#[test]
fn custom_jumps_and_branches() {
    // sgn(x - 0.5) jumps at 0.5; sgn(x) at 0: the breakpoints a simulator switches on.
    let c = el("custom(expr=\"sgn(x - 0.5) + 0.1*x\")");
    assert_eq!(c.breakpoints(10.0), vec![0.5]);
    // The branch at a point above the jump, continued below it, keeps sgn = +1.
    assert_abs_diff_eq!(c.branch(1.0, 0.4), (1.0 + 0.04), epsilon = 1e-15);
    assert_abs_diff_eq!(c.branch(0.0, 0.6), (-1.0 + 0.06), epsilon = 1e-15);
    let r = el("custom(expr=\"sgn(x)\")");
    assert_eq!(r.breakpoints(1.0), vec![0.0]);
}

#[test]
fn custom_kinks_are_located_from_the_expression() {
    // A dead zone written with sat: kinks where 2x = +-1; abs of its output adds none (its
    // argument is zero on the whole dead band: only the band's ends count).
    let c = el("custom(expr=\"x - 0.5*sat(2*x) + 0.2*abs(x - 0.5*sat(2*x))\")");
    assert_eq!(c.breakpoints(10.0), vec![-0.5, 0.5]);
    if let lure_nonlinearities::Element::Custom(k) = &c {
        assert!(k.jumps().is_empty());
        assert_eq!(k.kinks(), &[-0.5, 0.5]);
    } else {
        panic!("not custom");
    }
    // abs, sqrt and non-integer powers: the zeros of their arguments, to bisection accuracy.
    let c = el("custom(expr=\"abs(x - 0.3) + sqrt(x^2 + 1) - 1 + abs(x + 2)^1.5\")");
    let b = c.breakpoints(10.0);
    assert_eq!(b.len(), 2, "{b:?}");
    assert!(abs_diff_eq!(b[0], -2.0, epsilon = 1e-12), "{b:?}");
    assert!(abs_diff_eq!(b[1], 0.3, epsilon = 1e-12), "{b:?}");
    // Smooth expressions have none; kinks beyond the amplitude are left out.
    assert!(el("custom(expr=\"x - x^3/3\")").breakpoints(10.0).is_empty());
    assert_eq!(el("custom(expr=\"sat(x/4)\")").breakpoints(3.0), Vec::<f64>::new());
    // A jump and a kink at the same input count once.
    let c = el("custom(expr=\"sgn(x) + abs(x)\")");
    assert_eq!(c.breakpoints(1.0), vec![0.0]);
}

/// Non-finite inputs to the state constructors: a typed error from the checked form, a
/// state without panic from the total one.
#[test]
fn initial_states_of_non_finite_inputs() {
    let elements = [
        Element::backlash(1.0, 0.4).expect("valid"),
        Element::relay(1.0, 0.1, 0.2).expect("valid"),
        Element::saturation(1.0, 1.0).expect("valid"),
    ];
    for e in &elements {
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let err = e.try_initial_state(x).expect_err("non-finite input");
            assert!(err.to_string().contains("initial input"), "{err}");
            let _ = e.initial_state(x);
        }
        assert_eq!(e.try_initial_state(0.3).expect("finite"), e.initial_state(0.3));
    }
    // Backlash at rest with input 0.3 and gap 0.4 (half-width 0.2): the output nearest 0 in
    // [slope (x - 0.2), slope (x + 0.2)] = [0.1, 0.5] is 0.1.
    match elements[0].initial_state(0.3) {
        lure_nonlinearities::State::Backlash { y, .. } => assert!(abs_diff_eq!(y, 0.1, epsilon = 1e-15), "{y}"),
        other => panic!("{other:?}"),
    }
}
