//! `lure::roa_states` and the Krasovskii reports through the facade (files as text).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use lure::io::state_system_text;

#[test]
fn five_states_are_refused_naming_the_limit() {
    let text = "[system]\nx1 = \"-x1\"\nx2 = \"-x2\"\nx3 = \"-x3\"\nx4 = \"-x4\"\nx5 = \"-x5\"\n";
    let f = state_system_text(text, "five.toml").unwrap();
    let e = lure::roa_states(&f).unwrap_err().to_string();
    assert!(e.contains("at most 4 states") && e.contains("has 5"), "{e}");
}

#[test]
fn a_given_p_and_the_window() {
    // x' = -x (linear, 3 states) with [lyapunov] p = diag(1, 4, 9) on [-1, 1]^3: dV/dt < 0
    // everywhere, so the window binds: max {V : V <= c inside the box} = min_k p_kk = 1
    // ((P^-1)_kk = 1/p_kk, c_W = min_k 1/(P^-1)_kk).
    let text = "[system]\nx1 = \"-x1\"\nx2 = \"-x2\"\nx3 = \"-x3\"\n[window]\nx1 = [-1.0, 1.0]\nx2 = [-1.0, 1.0]\nx3 = [-1.0, 1.0]\n[lyapunov]\np = [[1.0, 0.0, 0.0], [0.0, 4.0, 0.0], [0.0, 0.0, 9.0]]\n";
    let f = state_system_text(text, "lin.toml").unwrap();
    let r = lure::roa_states(&f).unwrap();
    assert!(r.p_given && r.estimate.certified, "{r:?}");
    assert_eq!(r.estimate.limited_by.name(), "window");
    assert!(r.estimate.c <= 1.0 && r.estimate.c >= 1.0 - 1e-12, "{r:?}");
    // A p of the wrong size names the field.
    let bad = text.replace("p = [[1.0, 0.0, 0.0], [0.0, 4.0, 0.0], [0.0, 0.0, 9.0]]", "p = [[1.0, 0.0], [0.0, 1.0]]");
    let e = state_system_text(&bad, "bad.toml").unwrap_err().to_string();
    assert!(e.contains("lyapunov.p") && e.contains("3x3"), "{e}");
    // A p that is not positive definite is refused where it is used.
    let indefinite = text.replace("[0.0, 0.0, 9.0]]", "[0.0, 0.0, -9.0]]");
    let f = state_system_text(&indefinite, "indef.toml").unwrap();
    let e = lure::roa_states(&f).unwrap_err().to_string();
    assert!(e.contains("positive definite"), "{e}");
}

#[test]
fn krasovskii_in_three_dimensions() {
    // Skew couplings: J + J' = diag(-2 - 6 x1^2, -2 - 6 x2^2, -2 - 6 x3^2) (closed form), negative
    // definite everywhere, and the origin is an equilibrium: asymptotically stable.
    let text = "[system]\nx1 = \"-x1 - x1^3 + x2\"\nx2 = \"-x1 - x2 - x2^3 + x3\"\nx3 = \"-x2 - x3 - x3^3\"\n";
    let f = state_system_text(text, "k.toml").unwrap();
    let r = lure::krasovskii_states(&f).unwrap();
    assert!(r.verdict.negative_definite && r.proves_stability(), "{r:?}");
    // Shifted off the origin (x1' gains + 1): J is the same, but the origin is no equilibrium.
    let shifted = text.replace("x1 = \"-x1 - x1^3 + x2\"", "x1 = \"1 - x1 - x1^3 + x2\"");
    let f = state_system_text(&shifted, "k2.toml").unwrap();
    let r = lure::krasovskii_states(&f).unwrap();
    assert!(r.verdict.negative_definite && !r.proves_stability(), "{r:?}");
}
