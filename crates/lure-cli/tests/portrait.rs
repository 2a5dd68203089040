//! `lure portrait --json` against CLI.md: closed-orbit families are not limit cycles, every
//! equilibrium is listed once with a kind the linearisation supports, Filippov equilibria are
//! reported, and the work does not depend on the field's time scale. Expected values are closed
//! forms (2 pi for the harmonic oscillator, 4 sqrt(2a) for x'' = -sgn x) and the Van der Pol
//! period 6.66328685932312 (SciPy shooting, see lure-phaseplane's tests/scales.rs).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::process::Command;

fn portrait(x1: &str, x2: &str, w1: [f64; 2], w2: [f64; 2]) -> serde_json::Value {
    let p = std::env::temp_dir().join(format!(
        "lure-portrait-test-{}-{}.toml",
        std::process::id(),
        x2.bytes().map(|b| b as usize).sum::<usize>() + 7 * x1.len()
    ));
    let text = format!(
        "[system]\nx1 = \"{x1}\"\nx2 = \"{x2}\"\n[window]\nx1 = [{}, {}]\nx2 = [{}, {}]\n",
        w1[0], w1[1], w2[0], w2[1]
    );
    std::fs::write(&p, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_lure"))
        .args(["portrait", p.to_str().unwrap(), "--json", "--trajectories", "9"])
        .output()
        .unwrap();
    let _ = std::fs::remove_file(&p);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap()
}

#[test]
fn harmonic_oscillator_family_not_limit_cycles() {
    let v = portrait("x2", "-x1", [-5.0, 5.0], [-5.0, 5.0]);
    assert!(v["limit_cycles"].as_array().unwrap().is_empty(), "{}", v["limit_cycles"]);
    let fam = v["closed_orbit_families"].as_array().unwrap();
    assert_eq!(fam.len(), 1);
    assert_eq!(f(&fam[0]["centre"][0]), 0.0);
    for t in fam[0]["period_range"].as_array().unwrap() {
        approx::assert_abs_diff_eq!(f(t), std::f64::consts::TAU, epsilon = 1e-8);
    }
    let eq = v["equilibria"].as_array().unwrap();
    assert_eq!(eq.len(), 1);
    assert_eq!(eq[0]["kind"], "centre");
    assert_eq!(eq[0]["linearisation"], "inconclusive");
    assert_eq!(eq[0]["eigenvalues"].as_array().unwrap().len(), 2);
}

#[test]
fn degenerate_equilibria_once() {
    for (x1, x2) in [("x2", "-x1^3 - x2"), ("x1^2", "-x2")] {
        let v = portrait(x1, x2, [-2.0, 2.0], [-2.0, 2.0]);
        let eq = v["equilibria"].as_array().unwrap();
        assert_eq!(eq.len(), 1, "{x1}, {x2}: {eq:?}");
        assert_eq!(eq[0]["kind"], "degenerate");
        assert_eq!(eq[0]["linearisation"], "inconclusive");
    }
}

#[test]
fn filippov_centre_of_example2_without_rate_feedback() {
    let v = portrait("x2", "-sgn(x1)", [-2.0, 2.0], [-2.0, 2.0]);
    let eq = v["equilibria"].as_array().unwrap();
    assert_eq!(eq.len(), 1);
    assert_eq!(eq[0]["filippov"], true);
    assert_eq!(eq[0]["nature"], "filippov");
    assert_eq!(eq[0]["kind"], "degenerate");
    assert_eq!(eq[0]["linearisation"], "not_applicable");
    assert!(eq[0]["eigenvalues"].as_array().unwrap().is_empty());
    assert_eq!(eq[0]["switching"][0], "x1");
    assert!(v["limit_cycles"].as_array().unwrap().is_empty());
    let fam = &v["closed_orbit_families"][0];
    let [lo, hi] = [f(&fam["period_range"][0]), f(&fam["period_range"][1])];
    // Periods 4 sqrt(2a) of the innermost and outermost orbits (a = their x1 half-ranges).
    let [a_lo, a_hi] = [f(&fam["amplitude_range"][0][0]), f(&fam["amplitude_range"][1][0])];
    assert!(approx::abs_diff_eq!(lo, 4.0 * (2.0 * a_lo).sqrt(), epsilon = 1e-6 * lo), "{lo} {a_lo}");
    assert!(approx::abs_diff_eq!(hi, 4.0 * (2.0 * a_hi).sqrt(), epsilon = 1e-6 * hi), "{hi} {a_hi}");
}

#[test]
fn fast_van_der_pol_is_quick() {
    // Both equations x 1000: the cycle's period is 6.66328685932312e-3.
    let t0 = std::time::Instant::now();
    let v = portrait("1000*x2", "1000*((1 - x1^2)*x2 - x1)", [-4.0, 4.0], [-4.0, 4.0]);
    let dt = t0.elapsed().as_secs_f64();
    let lc = v["limit_cycles"].as_array().unwrap();
    assert_eq!(lc.len(), 1);
    approx::assert_abs_diff_eq!(f(&lc[0]["period"]) / 6.663_286_859_323_12e-3, 1.0, epsilon = 1e-9);
    assert!(approx::abs_diff_eq!(f(&v["time_scale"]), 2e-3, epsilon = 1e-12), "{}", v["time_scale"]);
    // Before: 33 s and 2.7 GB.
    assert!(dt < 20.0, "{dt} s");
}
