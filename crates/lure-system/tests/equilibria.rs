//! Certified equilibria against independent references: closed forms, a cubic's roots from
//! mpmath, and known non-isolated sets.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use approx::assert_relative_eq;
use lure_system::{EquilibriumOptions, Kind, SetShape, System, SystemSpec, Window};
use num_complex::Complex64;

fn opts() -> EquilibriumOptions {
    EquilibriumOptions::default()
}

fn sorted(mut v: Vec<Complex64>) -> Vec<Complex64> {
    v.sort_by(|p, q| p.re.total_cmp(&q.re).then(p.im.total_cmp(&q.im)));
    v
}

fn assert_eigs(got: &[Complex64], want: &[Complex64], tol: f64) {
    let (g, w) = (sorted(got.to_vec()), sorted(want.to_vec()));
    assert_eq!(g.len(), w.len());
    for (a, b) in g.iter().zip(&w) {
        assert!((a - b).norm() <= tol * (1.0 + b.norm()), "eigenvalues {g:?} vs {w:?}");
    }
}

/// Lorenz (sigma = 10, rho = 28, beta = 8/3). References: the equilibria in closed form,
/// (0,0,0) and (±sqrt(beta(rho-1)), ±sqrt(beta(rho-1)), rho-1); at the origin the eigenvalues
/// -beta and the roots of l^2 + (sigma+1) l - sigma(rho-1) = 0, i.e. (-11 ± sqrt(1201))/2; at
/// C± the roots of l^3 + (sigma+beta+1) l^2 + beta(sigma+rho) l + 2 sigma beta (rho-1) = 0,
/// computed by mpmath.polyroots at 30 digits (values typed in below).
#[test]
fn lorenz_three_equilibria_with_closed_form_eigenvalues() {
    let lorenz = System::new(&SystemSpec {
        states: &["sigma*(x2 - x1)", "x1*(rho - x3) - x2", "x1*x2 - beta*x3"],
        parameters: &[("sigma", 10.0), ("rho", 28.0), ("beta", 8.0 / 3.0)],
        ..Default::default()
    })
    .unwrap();
    let window = Window::new(&[(-30.0, 25.0), (-30.0, 25.0), (-10.0, 50.0)]).unwrap();
    let r = lorenz.equilibria(&window, &opts()).unwrap();
    assert!(r.complete, "{:?}", r.undecided);
    assert_eq!(r.equilibria.len(), 3);
    let beta = 8.0f64 / 3.0;
    let q = (beta * 27.0).sqrt();
    let want = [[-q, -q, 27.0], [0.0, 0.0, 0.0], [q, q, 27.0]];
    for (e, w) in r.equilibria.iter().zip(&want) {
        for i in 0..3 {
            assert!(approx::abs_diff_eq!(e.x[i], w[i], epsilon = 1e-13 * (1.0 + w[i].abs())), "{:?} vs {w:?}", e.x);
            assert!(e.enclosure[i].contains(w[i]) || (e.enclosure[i].lo - w[i]).abs() < 1e-14 * (1.0 + w[i].abs()));
        }
        assert!(!e.on_boundary);
    }
    let origin = &r.equilibria[1];
    let d = 1201f64.sqrt();
    assert_eigs(
        &origin.eigenvalues,
        &[Complex64::new(-beta, 0.0), Complex64::new((-11.0 - d) / 2.0, 0.0), Complex64::new((-11.0 + d) / 2.0, 0.0)],
        1e-13,
    );
    assert_eq!(origin.kind, Kind::Saddle);
    assert_eq!(origin.unstable_dimension, 1);
    let (s, u) = (origin.stable_basis.as_ref().unwrap(), origin.unstable_basis.as_ref().unwrap());
    assert_eq!((s.ncols(), u.ncols()), (2, 1));
    // The unstable direction is the eigenvector of (-11 + sqrt 1201)/2 of [[-10, 10], [28, -1]]
    // (x3 decouples): (10, 10 + l) up to scale, l = 0.5*(-11 + sqrt 1201).
    let l = 0.5 * (-11.0 + d);
    let v = nalgebra::DVector::from_vec(vec![10.0, 10.0 + l, 0.0]).normalize();
    assert_relative_eq!((u.column(0).dot(&v)).abs(), 1.0, epsilon = 1e-12);
    // C±: l = -13.854_577_914_596_038, 0.093_955_623_964_685_51 ± 10.194_505_220_927_85 i
    // (mpmath.polyroots, 30 digits): a saddle with a two-dimensional unstable subspace.
    let cubic = [
        Complex64::new(-13.854_577_914_596_038, 0.0),
        Complex64::new(0.093_955_623_964_685_51, 10.194_505_220_927_85),
        Complex64::new(0.093_955_623_964_685_51, -10.194_505_220_927_85),
    ];
    for e in [&r.equilibria[0], &r.equilibria[2]] {
        assert_eigs(&e.eigenvalues, &cubic, 1e-13);
        assert_eq!(e.kind, Kind::Saddle);
        assert_eq!(e.unstable_dimension, 2);
        assert_eq!(e.unstable_basis.as_ref().unwrap().ncols(), 2);
    }
}

/// x1' = x1^2 - 1, x2' = x2^2 - x1 - 3, x3' = x3 - x1 x2, x4' = x4^2 - x3^2 - 1. Reference:
/// the equilibria are x1 = ±1, x2 = ±sqrt(x1 + 3), x3 = x1 x2, x4 = ±sqrt(1 + x3^2): 8
/// points; the Jacobian is lower triangular with diagonal (2x1, 2x2, 1, 2x4).
#[test]
fn four_state_polynomial_has_its_eight_closed_form_equilibria() {
    let sys = System::parse(&["x1^2 - 1", "x2^2 - x1 - 3", "x3 - x1*x2", "x4^2 - x3^2 - 1"]).unwrap();
    let r = sys.equilibria(&Window::cube(4, -6.0, 6.5).unwrap(), &opts()).unwrap();
    assert!(r.complete, "{:?}", r.undecided.count);
    assert_eq!(r.equilibria.len(), 8);
    let mut k = 0;
    for x1 in [-1.0f64, 1.0] {
        for s2 in [-1.0, 1.0] {
            let x2 = s2 * (x1 + 3.0).sqrt();
            let x3 = x1 * x2;
            for s4 in [-1.0, 1.0] {
                let x4 = s4 * (1.0 + x3 * x3).sqrt();
                // Sorted by x1, then x2, ...: the loops enumerate that order.
                let e = &r.equilibria[k];
                k += 1;
                for (a, b) in e.x.iter().zip([x1, x2, x3, x4]) {
                    assert!(
                        approx::abs_diff_eq!(*a, b, epsilon = 1e-15 * (1.0 + b.abs())),
                        "{:?} vs {:?}",
                        e.x,
                        [x1, x2, x3, x4]
                    );
                }
                let diag = [2.0 * x1, 2.0 * x2, 1.0, 2.0 * x4];
                let ev: Vec<Complex64> = diag.iter().map(|&d| Complex64::new(d, 0.0)).collect();
                assert_eigs(&e.eigenvalues, &ev, 1e-14);
                let unstable = diag.iter().filter(|d| **d > 0.0).count();
                assert_eq!(e.unstable_dimension, unstable);
                assert_eq!(e.kind, if unstable == 4 { Kind::Unstable } else { Kind::Saddle });
                assert_eq!(e.stable_basis.as_ref().unwrap().ncols(), 4 - unstable);
            }
        }
    }
}

/// The same system in the
/// coordinates z = Q x with Q the symmetric orthogonal Hadamard matrix / 2 (so z' = Q f(Q z)).
/// Reference: in x the equilibria are x1 = ±1, x2 = ±sqrt(x1 + 3), x3 = x1 x2,
/// x4 = ±sqrt(1 + x3^2): 8 points; the Jacobian in x is lower triangular with diagonal
/// (2x1, 2x2, 1, 2x4), and Q J Q has the same eigenvalues.
#[test]
fn four_state_polynomial_in_rotated_coordinates() {
    let x = ["(z1 + z2 + z3 + z4)/2", "(z1 - z2 + z3 - z4)/2", "(z1 + z2 - z3 - z4)/2", "(z1 - z2 - z3 + z4)/2"];
    let f = [
        format!("({0})^2 - 1", x[0]),
        format!("({1})^2 - ({0}) - 3", x[0], x[1]),
        format!("({2}) - ({0})*({1})", x[0], x[1], x[2]),
        format!("({1})^2 - ({0})^2 - 1", x[2], x[3]),
    ];
    // z' = Q f: the rows of Q.
    let signs = [[1.0, 1.0, 1.0, 1.0], [1.0, -1.0, 1.0, -1.0], [1.0, 1.0, -1.0, -1.0], [1.0, -1.0, -1.0, 1.0]];
    let rhs: Vec<String> = signs
        .iter()
        .map(|row| {
            let terms: Vec<String> =
                row.iter().zip(&f).map(|(s, fi)| format!("{}({fi})", if *s > 0.0 { "+" } else { "-" })).collect();
            format!("({})/2", terms.join(" "))
        })
        .map(|s| s.replace('z', "x"))
        .collect();
    let refs: Vec<&str> = rhs.iter().map(|s| s.as_str()).collect();
    let sys = System::parse(&refs).unwrap();
    // Every z* lies in [-3.7, 3.7]^4 (|z_i| <= (1 + 2 + 2 + sqrt 5)/2).
    let budget = EquilibriumOptions { max_boxes: 200_000, ..opts() };
    let r = sys.equilibria(&Window::cube(4, -4.0, 4.2).unwrap(), &budget).unwrap();
    assert!(r.complete, "{:?}", r.undecided);
    let mut want = Vec::new();
    for x1 in [-1.0f64, 1.0] {
        for s2 in [-1.0, 1.0] {
            let x2 = s2 * (x1 + 3.0).sqrt();
            let x3 = x1 * x2;
            for s4 in [-1.0, 1.0] {
                let x4 = s4 * (1.0 + x3 * x3).sqrt();
                let xs = [x1, x2, x3, x4];
                let z: Vec<f64> =
                    signs.iter().map(|row| row.iter().zip(&xs).map(|(a, b)| a * b).sum::<f64>() / 2.0).collect();
                let diag = [2.0 * x1, 2.0 * x2, 1.0, 2.0 * x4];
                want.push((z, diag));
            }
        }
    }
    assert_eq!(r.equilibria.len(), 8);
    for (z, diag) in &want {
        let e = r
            .equilibria
            .iter()
            .find(|e| e.x.iter().zip(z).all(|(a, b)| (a - b).abs() < 1e-12))
            .unwrap_or_else(|| panic!("{z:?} not found"));
        let ev: Vec<Complex64> = diag.iter().map(|&d| Complex64::new(d, 0.0)).collect();
        assert_eigs(&e.eigenvalues, &ev, 1e-12);
        let unstable = diag.iter().filter(|d| **d > 0.0).count();
        assert_eq!(e.unstable_dimension, unstable);
        let kind = if unstable == 4 { Kind::Unstable } else { Kind::Saddle };
        assert_eq!(e.kind, kind);
    }
}

/// The same 4-state system (in x, unrotated) with the states scaled by S = diag(1e-6, 1e6,
/// 1, 1e-6) (x = S w) and time by 1e3 (w' = 1e3 S^-1 f(S w)): the equilibria are S^-1 x*
/// and the eigenvalues 1e3 times the closed-form ones.
#[test]
fn rescaled_states_and_time_give_the_scaled_equilibria() {
    let s = [1e-6, 1e6, 1.0, 1e-6];
    let x: Vec<String> = (0..4).map(|i| format!("({:e}*x{})", s[i], i + 1)).collect();
    let f = [
        format!("1e3*({0}^2 - 1)/{1:e}", x[0], s[0]),
        format!("1e3*({1}^2 - {0} - 3)/{2:e}", x[0], x[1], s[1]),
        format!("1e3*({2} - {0}*{1})/{3:e}", x[0], x[1], x[2], s[2]),
        format!("1e3*({1}^2 - {0}^2 - 1)/{2:e}", x[2], x[3], s[3]),
    ];
    let refs: Vec<&str> = f.iter().map(|v| v.as_str()).collect();
    let sys = System::parse(&refs).unwrap();
    let window = Window::new(&[(-6e6, 6.5e6), (-6e-6, 6.5e-6), (-6.0, 6.5), (-6e6, 6.5e6)]).unwrap();
    let r = sys.equilibria(&window, &opts()).unwrap();
    assert!(r.complete, "{:?}", r.undecided);
    assert_eq!(r.equilibria.len(), 8);
    for e in &r.equilibria {
        let xs: Vec<f64> = (0..4).map(|i| e.x[i] * s[i]).collect();
        // Closed form: x1 = ±1, x2 = ±sqrt(x1 + 3), x3 = x1 x2, x4 = ±sqrt(1 + x3^2).
        assert_relative_eq!(xs[0].abs(), 1.0, max_relative = 1e-13);
        assert_relative_eq!(xs[1].abs(), (xs[0] + 3.0).sqrt(), max_relative = 1e-13);
        assert_relative_eq!(xs[2], xs[0] * xs[1], max_relative = 1e-13);
        assert_relative_eq!(xs[3].abs(), (1.0 + xs[2] * xs[2]).sqrt(), max_relative = 1e-13);
        let diag = [2e3 * xs[0], 2e3 * xs[1], 1e3, 2e3 * xs[3]];
        let ev: Vec<Complex64> = diag.iter().map(|&d| Complex64::new(d, 0.0)).collect();
        assert_eigs(&e.eigenvalues, &ev, 1e-11);
        assert_ne!(e.kind, Kind::NonHyperbolic);
    }
}

/// x1' = x1 x2, x2' = x1 x2: the equilibria are the two axes (a cross), not points.
/// And x1' = -x1, x2' = 0: the line x1 = 0.
#[test]
fn curves_of_equilibria_are_reported_as_such() {
    let budget = EquilibriumOptions { max_boxes: 4000, ..opts() };
    let cross = System::parse(&["x1*x2", "x1*x2"]).unwrap();
    let r = cross.equilibria(&Window::cube(2, -1.0, 1.3).unwrap(), &budget).unwrap();
    assert!(!r.complete);
    assert!(r.equilibria.is_empty(), "{:?}", r.equilibria.iter().map(|e| &e.x).collect::<Vec<_>>());
    assert_eq!(r.undecided.sets.len(), 1);
    let set = &r.undecided.sets[0];
    assert_eq!(set.shape, SetShape::Manifold);
    assert_eq!(set.dimension_estimate, Some(1));
    // The hull spans both axes across the window.
    assert!(set.hull[0].lo < -0.95 && set.hull[0].hi > 1.25 && set.hull[1].lo < -0.95 && set.hull[1].hi > 1.25);
    // Every box midpoint is near an axis: |x1 x2| small.
    assert!(set.max_residual < 1e-2, "{}", set.max_residual);

    let line = System::parse(&["-x1", "0"]).unwrap();
    let r = line.equilibria(&Window::cube(2, -1.0, 1.3).unwrap(), &budget).unwrap();
    assert!(!r.complete && r.equilibria.is_empty());
    assert_eq!(r.undecided.sets.len(), 1);
    let set = &r.undecided.sets[0];
    assert_eq!((set.shape, set.dimension_estimate), (SetShape::Manifold, Some(1)));
    assert!(set.hull[0].lo <= 0.0 && set.hull[0].hi >= 0.0 && set.hull[0].width() < 0.1);
    assert!(set.hull[1].lo == -1.0 && set.hull[1].hi == 1.3);
    assert!(set.points.windows(2).all(|w| w[0][1] <= w[1][1]), "points sorted along the line");
}

/// x1' = x1^2, x2' = -x2: one equilibrium, singular (a saddle-node), which Krawczyk cannot
/// isolate: reported as a compact undecided cluster at the origin, not as a point.
/// And the centre x1' = x2, x2' = -x1 - x1^2 x2 ... with eigenvalues ±i at the origin
/// (closed form): non-hyperbolic, with the reason given.
#[test]
fn degenerate_and_non_hyperbolic_equilibria() {
    let sn = System::parse(&["x1^2", "-x2"]).unwrap();
    let r = sn.equilibria(&Window::cube(2, -1.0, 1.3).unwrap(), &opts()).unwrap();
    assert!(!r.complete);
    assert!(r.equilibria.is_empty());
    assert_eq!(r.undecided.sets.len(), 1);
    let set = &r.undecided.sets[0];
    assert_eq!(set.shape, SetShape::Cluster);
    assert!(set.hull.iter().all(|v| v.contains(0.0) && v.width() < 1e-6), "{:?}", set.hull);

    let centre = System::parse(&["x2", "-x1 - x1^2*x2"]).unwrap();
    let r = centre.equilibria(&Window::cube(2, -1.0, 1.3).unwrap(), &opts()).unwrap();
    assert!(r.complete);
    assert_eq!(r.equilibria.len(), 1);
    let e = &r.equilibria[0];
    assert_eq!(e.kind, Kind::NonHyperbolic);
    assert!(e.reason.as_deref().unwrap().contains("linearisation inconclusive"));
    assert_eigs(&e.eigenvalues, &[Complex64::new(0.0, -1.0), Complex64::new(0.0, 1.0)], 1e-15);

    // A barely stable focus, -1e-3 ± i (closed form of [[-1e-3, 1], [-1, -1e-3]]), is proved.
    let weak = System::parse(&["-1e-3*x1 + x2 + x1^3", "-x1 - 1e-3*x2"]).unwrap();
    let r = weak.equilibria(&Window::cube(2, -0.5, 0.6).unwrap(), &opts()).unwrap();
    assert!(r.complete);
    let origin = r.equilibria.iter().find(|e| e.x.iter().all(|v| v.abs() < 1e-12)).unwrap();
    assert_eq!(origin.kind, Kind::Stable);
    assert!(origin.hyperbolicity_margin.unwrap() <= 1e-3);
}

/// An equilibrium exactly on a bisection face and on the window's corner: |x| shaped fields.
/// x1' = -abs(x1) - x1 + 1 ... : x1' = 1 - x1 - abs(x1 - 0.5) has the zero x1 = 0.75 (closed
/// form: for x1 > 0.5, 1 - x1 - x1 + 0.5 = 0), x2' = sat(-x2) has x2 = 0 (stable, slope -1).
#[test]
fn lipschitz_fields_are_certified() {
    let s = System::parse(&["1 - x1 - abs(x1 - 0.5)", "sat(-x2)"]).unwrap();
    let r = s.equilibria(&Window::cube(2, -3.0, 3.0).unwrap(), &opts()).unwrap();
    assert!(r.complete, "{:?}", r.undecided);
    assert_eq!(r.equilibria.len(), 1);
    assert!((r.equilibria[0].x[0] - 0.75).abs() < 1e-15 && r.equilibria[0].x[1].abs() < 1e-15);
    assert_eq!(r.equilibria[0].kind, Kind::Stable);
    // sgn: never certified, only excluded.
    let d = System::parse(&["-sgn(x1) - x1", "-x2"]).unwrap();
    let r = d.equilibria(&Window::cube(2, -1.0, 1.3).unwrap(), &opts()).unwrap();
    assert!(!r.complete && r.equilibria.is_empty());
    assert!(r.undecided.hull.as_ref().unwrap().iter().all(|v| v.contains(0.0) && v.width() < 1e-6));
}

/// Equilibria just outside the window are not listed; none twice although the window is
/// symmetric (x1' = x1 (x1^2 - 4), x2' = -x2 with window [-2.5, 1.9]: closed form -2 and 0).
#[test]
fn only_equilibria_inside_the_window() {
    let s = System::parse(&["x1*(x1^2 - 4)", "-x2"]).unwrap();
    let r = s.equilibria(&Window::new(&[(-2.5, 1.9), (-1.0, 1.0)]).unwrap(), &opts()).unwrap();
    assert!(r.complete);
    let xs: Vec<f64> = r.equilibria.iter().map(|e| e.x[0]).collect();
    assert_eq!(xs, vec![-2.0, 0.0]);
    // Kinds from the closed-form Jacobian diag(3 x1^2 - 4, -1): -2 -> (8, -1) saddle; 0 -> (-4, -1).
    assert_eq!(r.equilibria[0].kind, Kind::Saddle);
    assert_eq!(r.equilibria[1].kind, Kind::Stable);
}
