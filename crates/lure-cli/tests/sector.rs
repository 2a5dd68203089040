//! `lure sector` on loops whose answers are known independently: sectors with k1 < 0, plants
//! in other time units, a 110th-order plant. Expected values: Routh tables and closed forms
//! (named at each case), SymPy at 40 digits where stated.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use serde_json::Value;
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};

static N: AtomicUsize = AtomicUsize::new(0);

/// Runs `lure sector FILE ARGS` on a temporary loop file; (stdout, success).
fn run(plant: &str, args: &[&str]) -> String {
    let path = std::env::temp_dir().join(format!(
        "lure-sector-test-{}-{}.toml",
        std::process::id(),
        N.fetch_add(1, Ordering::SeqCst)
    ));
    std::fs::write(&path, plant).unwrap();
    let mut all = vec!["sector", path.to_str().unwrap()];
    all.extend_from_slice(args);
    let out = Command::new(env!("CARGO_BIN_EXE_lure")).args(&all).output().unwrap();
    let _ = std::fs::remove_file(&path);
    assert!(out.status.success(), "{all:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn sector(plant: &str, args: &[&str]) -> Value {
    let mut a = args.to_vec();
    a.push("--json");
    serde_json::from_str(&run(plant, &a)).unwrap()
}

fn text(plant: &str, args: &[&str]) -> String {
    run(plant, args)
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

const P3: &str = "[plant]\npoles = [-1, -2, -3]\ngain = 24\n[nonlinearity]\nkind = \"saturation\"\nbreakpoint = 1.0\n";

#[test]
fn negative_k1_is_bounded_by_the_disc() {
    // 24/((s+1)(s+2)(s+3)) on [-0.2, 100]: the constant gain 100 is in the sector and
    // s^3 + 6s^2 + 11s + 6 + 2400 fails Routh (66 < 2406): nothing may be proved.
    let v = sector(P3, &["--sector", "-0.2,100"]);
    assert_eq!(v["circle"]["proved"], false);
    assert_eq!(v["popov"]["proved"], false);
    // SymPy (40 digits): sup k2 = 0.84659163818724445317 for k1 = -0.2.
    assert!(approx::abs_diff_eq!(f(&v["circle"]["max_k2"]), 0.846_591_638_187_244_5, epsilon = 1e-9), "{v}");
    // Routh: the stabilising gains are (-1/4, 5/2).
    assert!(
        (f(&v["hurwitz_sector"]["k1"]) + 0.25).abs() < 1e-12 && (f(&v["hurwitz_sector"]["k2"]) - 2.5).abs() < 1e-12
    );
    approx::assert_abs_diff_eq!(f(&v["hurwitz_k"]), 2.5, epsilon = 1e-12);
    assert!(f(&v["popov"]["max_k2"]) <= 2.5);
    // [-1, 1]: -1 is below -1/4.
    let v = sector(P3, &["--sector", "-1,1"]);
    assert_eq!(v["circle"]["proved"], false);
    assert_eq!(v["circle"]["applicable"], false);
    assert_eq!(v["popov"]["proved"], false);
    let t = text(P3, &["--sector", "-0.2,100"]);
    assert!(!t.contains("PROVED"), "{t}");
    assert!(t.contains("(-0.250000000, 2.500000000)"), "{t}");
}

#[test]
fn slow_plant() {
    // 0.01/(s(50s+1)(25s+1)): Routh on 1250s^3 + 75s^2 + s + 0.01k: k < 6.
    let v = sector("[plant]\nnum = [0.01]\nden = [1250, 75, 1, 0]\n", &["--sector", "0,1"]);
    assert!(approx::abs_diff_eq!(f(&v["hurwitz_k"]), 6.0, epsilon = 1e-9), "{v}");
    assert_eq!(f(&v["hurwitz_sector"]["k1"]), 0.0);
    approx::assert_abs_diff_eq!(f(&v["hurwitz_sector"]["k2"]), 6.0, epsilon = 1e-9);
    assert_eq!(v["plant_hurwitz"], false);
    assert_eq!(v["popov"]["proved"], true);
    assert!(f(&v["popov"]["max_k2"]) <= 6.0 && f(&v["popov"]["max_k2"]) > 5.999_999);
}

#[test]
fn fast_plants() {
    // 12/(s(s+1)(s+2)) with time scaled by a: 12a^3/(s^3 + 3a s^2 + 2a^2 s); Routh: k < 1/2.
    for (num, den) in [("1.2e22", "1, 3e7, 2e14, 0"), ("9.6e19", "1, 6e6, 8e12, 0")] {
        let v = sector(&format!("[plant]\nnum = [{num}]\nden = [{den}]\n"), &["--sector", "0,0.4"]);
        assert!(approx::abs_diff_eq!(f(&v["hurwitz_k"]), 0.5, epsilon = 1e-9), "{v}");
        assert!(approx::abs_diff_eq!(f(&v["popov"]["max_k2"]), 0.5, epsilon = 1e-8), "{v}");
        assert_eq!(v["popov"]["proved"], true);
    }
}

#[test]
fn high_order_factored_plant() {
    // (s+1)^-110: Hurwitz exactly for -1 < k < sec(pi/110)^110 (roots of (s+1)^110 + k).
    let poles = vec!["-1.0"; 110].join(", ");
    let v = sector(&format!("[plant]\npoles = [{poles}]\ngain = 1.0\n"), &["--sector", "0,1"]);
    let want = (std::f64::consts::PI / 110.0).cos().powi(-110);
    assert_eq!(v["plant_hurwitz"], true, "{v}");
    assert!(approx::abs_diff_eq!(f(&v["hurwitz_k"]) / want, 1.0, epsilon = 1e-10), "{v}");
    assert!((f(&v["hurwitz_sector"]["k1"]) + 1.0).abs() < 1e-10);
    // The expanded polynomial is beyond double precision: the criteria say so.
    assert_eq!(v["circle"]["decided"], false);
    assert_eq!(v["circle"]["proved"], false);
    assert!(v["circle"]["note"].as_str().unwrap().contains("beyond double precision"));
}

#[test]
fn unstable_plant_has_no_hurwitz_sector_at_zero() {
    // 1/((s-1)(s+2)): Routh on s^2 + s - 2 + k: stabilising for k > 2 only.
    let v = sector("[plant]\nnum = [1.0]\nden = [1.0, 1.0, -2.0]\n", &["--sector", "3,5"]);
    assert!(v["hurwitz_sector"].is_null(), "{v}");
    assert_eq!(f(&v["hurwitz_k"]), 0.0);
    let g = &v["stabilising_gains"][0];
    assert!((f(&g["k1"]) - 2.0).abs() < 1e-12 && g["k2"].is_null(), "{v}");
    assert_eq!(v["circle"]["proved"], true);
    // Closed form (G/(1 + 3G) = 1/(s^2 + s + 1), inf Re = -1/3): max k2 = 6.
    approx::assert_abs_diff_eq!(f(&v["circle"]["max_k2"]), 6.0, epsilon = 1e-12);
}
