//! The chapter's worked examples end to end, across crates: the describing-function
//! prediction checked against the exact orbit, the phase plane against the linearisation, and
//! Lyapunov's equation against its residual.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure_descfn::predict;
use lure_lti::Tf;
use lure_nonlinearities::Element;
use lure_phaseplane::{equilibria, ExprSystem, Kind, Window};

#[test]
fn example3_prediction_and_exact_orbit() {
    // DF: A = 2.4754, w = sqrt 2. Exact orbit: A = 2.5265, w = 1.3952 (DF 2.0 % low in
    // amplitude, 1.4 % high in frequency).
    let g = Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
    let e = Element::saturation(1.0, 1.0).unwrap();
    let lc = predict(&g, &e).unwrap().limit_cycles.remove(0);
    let o = lure_orbit::find_orbit(&g, &e, lc.amplitude, lc.frequency, lc.n).unwrap().unwrap();
    assert!(o.stable && lc.stable);
    let da = (lc.amplitude - o.amplitude) / o.amplitude;
    let dw = (lc.frequency - o.frequency) / o.frequency;
    assert!((-0.03..-0.01).contains(&da), "{da}");
    assert!((0.005..0.02).contains(&dw), "{dw}");
}

#[test]
fn example4_prediction_and_exact_orbit() {
    // DF: A = 1.6391, w = 1.2418; exact: A = 1.6911, w = 1.2165 (the true amplitude 1.69 that
    // step-based simulation without events misses).
    let g = Tf::new(&[6.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
    let e = Element::relay(1.0, 0.0, 0.2).unwrap();
    let lc = predict(&g, &e).unwrap().limit_cycles.remove(0);
    let o = lure_orbit::find_orbit(&g, &e, lc.amplitude, lc.frequency, lc.n).unwrap().unwrap();
    assert!(approx::abs_diff_eq!(o.amplitude, 1.69, epsilon = 0.005), "{}", o.amplitude);
    assert!(o.stable);
    let da = (lc.amplitude - o.amplitude) / o.amplitude;
    assert!((-0.04..-0.02).contains(&da), "{da}");
}

#[test]
fn example1_and_example5_phase_plane() {
    let p = ExprSystem::parse("x2", "-x2 - 10*sin(x1)").unwrap();
    let eq = equilibria(&p, &Window::new([-7.0, 7.0], [-6.0, 6.0]).unwrap()).unwrap();
    let kinds: Vec<Kind> = eq.points.iter().map(|e| e.kind).collect();
    assert_eq!(kinds, vec![Kind::StableFocus, Kind::Saddle, Kind::StableFocus, Kind::Saddle, Kind::StableFocus]);
    let s5 = ExprSystem::parse("x2 - x1*(x1^2 + x2^2)", "-x1 - x2*(x1^2 + x2^2)").unwrap();
    let eq5 = equilibria(&s5, &Window::new([-1.0, 1.0], [-1.0, 1.0]).unwrap()).unwrap();
    assert_eq!(eq5.points[0].kind, Kind::Centre);
    // The linearisation's Lyapunov equation has no unique solution (+-j), and V = |x|^2 settles it.
    let a = nalgebra::DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
    assert!(lure_lyapunov::solve_continuous(&a, &nalgebra::DMatrix::identity(2, 2)).is_err());
    let fs = s5.functions();
    let vd =
        lure_lyapunov::vdot(&lure_expr::Function::parse("x1^2 + x2^2", &["x1", "x2", "t"]).unwrap(), [&fs[0], &fs[1]]);
    assert!(lure_lyapunov::check_negative(&vd, [-1.0, 1.0], [-1.0, 1.0]).unwrap().negative_definite);
}

#[test]
fn example6_lyapunov_against_eigenvalues() {
    // P positive definite <=> A Hurwitz; A's eigenvalues are -1 and -2.
    let a = nalgebra::DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -2.0, -3.0]);
    let s = lure_lyapunov::solve_continuous(&a, &nalgebra::DMatrix::identity(2, 2)).unwrap();
    let mut ev: Vec<f64> = s.eigenvalues.iter().map(|z| z.re).collect();
    ev.sort_by(f64::total_cmp);
    assert!((ev[0] + 2.0).abs() < 1e-14 && (ev[1] + 1.0).abs() < 1e-14);
    assert!(lure_lyapunov::definiteness(&s.p).unwrap().positive_definite);
}
