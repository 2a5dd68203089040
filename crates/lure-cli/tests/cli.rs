//! The binary against CLI.md: JSON fields, exit codes and one-line errors naming the field.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::io::Write;
use std::process::Command;

fn lure(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_lure")).args(args).output().expect("run lure");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn file(text: &str) -> tempfile_path::TempPath {
    tempfile_path::write(text)
}

mod tempfile_path {
    use super::*;
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);

    pub struct TempPath(pub std::path::PathBuf);
    impl Drop for TempPath {
        fn drop(&mut self) {
            let _ = std::fs::remove_file(&self.0);
        }
    }
    impl TempPath {
        pub fn s(&self) -> &str {
            self.0.to_str().expect("utf-8 path")
        }
    }
    pub fn write(text: &str) -> TempPath {
        let p = std::env::temp_dir().join(format!(
            "lure-cli-test-{}-{}.toml",
            std::process::id(),
            N.fetch_add(1, Ordering::SeqCst)
        ));
        let mut f = std::fs::File::create(&p).expect("create");
        f.write_all(text.as_bytes()).expect("write");
        TempPath(p)
    }
}

fn json(s: &str) -> serde_json::Value {
    serde_json::from_str(s).expect("valid JSON")
}

const EX3: &str =
    "[plant]\nnum=[12.0]\nden=[1.0,3.0,2.0,0.0]\n[nonlinearity]\nkind=\"saturation\"\nslope=1.0\nbreakpoint=1.0\n";

#[test]
fn plant_json_fields() {
    let f = file(EX3);
    let (code, out, _) = lure(&["plant", f.s(), "--json"]);
    assert_eq!(code, 0);
    let v = json(&out);
    assert_eq!(v["poles"].as_array().unwrap().len(), 3);
    assert_eq!(v["zeros"].as_array().unwrap().len(), 0);
    let pc = &v["phase_crossovers"][0];
    approx::assert_abs_diff_eq!(pc["frequency"].as_f64().unwrap(), 2f64.sqrt(), epsilon = 1e-12);
    assert!((pc["g"]["re"].as_f64().unwrap() + 2.0).abs() < 1e-12);
    assert_eq!(v["real_axis_degenerate"], serde_json::Value::Bool(false));
}

/// Example 3 with time scaled by 1e7: the crossover at sqrt(2) 1e7 rad/s with G = -2 (closed
/// form: Im D(jw) = w (2e14 - w^2)); the default range is 100 x the fastest pole, 2e9 rad/s.
#[test]
fn plant_fast_example3() {
    let f = file("[plant]\nnum=[1.2e22]\nden=[1, 3e7, 2e14, 0]\n[nonlinearity]\nkind=\"saturation\"\nbreakpoint=1\n");
    let (code, out, _) = lure(&["plant", f.s(), "--json"]);
    assert_eq!(code, 0);
    let v = json(&out);
    assert_eq!(v["max_frequency"].as_f64().unwrap(), 2e9);
    let pc = v["phase_crossovers"].as_array().unwrap();
    assert_eq!(pc.len(), 1);
    approx::assert_abs_diff_eq!(pc[0]["frequency"].as_f64().unwrap() / (2f64.sqrt() * 1e7), 1.0, epsilon = 1e-12);
    assert!((pc[0]["g"]["re"].as_f64().unwrap() + 2.0).abs() < 1e-12);
    assert_eq!(v["form"], "coefficients");
    assert_eq!(v["poles_accurate"], true);
    assert_eq!(v["notes"].as_array().unwrap().len(), 0);
}

/// 110 poles at -1: given as poles they stay exact (no right-half-plane pole; the crossings
/// tan(k pi/110), k = 1..54, closed form of 110 atan w = k pi); expanded, the report withholds
/// the stability count and says why.
#[test]
fn plant_high_order_forms() {
    let poles = vec!["-1.0"; 110].join(", ");
    let f = file(&format!("[plant]\npoles = [{poles}]\ngain = 1\n"));
    let (code, out, _) = lure(&["plant", f.s(), "--json"]);
    assert_eq!(code, 0);
    let v = json(&out);
    assert_eq!(v["rhp_poles"], 0);
    assert_eq!(v["form"], "zpk");
    assert!(v["poles"].as_array().unwrap().iter().all(|p| p["re"] == -1.0 && p["im"] == 0.0));
    let c = v["real_axis_crossings"].as_array().unwrap();
    assert_eq!(c.len(), 54);
    for (k, x) in (1..=54).zip(c) {
        let want = (k as f64 * std::f64::consts::PI / 110.0).tan();
        approx::assert_abs_diff_eq!(x["frequency"].as_f64().unwrap() / want, 1.0, epsilon = 1e-12);
    }
    let (code, out, _) = lure(&["sector", f.s(), "--sector", "0,1"]);
    assert_eq!(code, 0);
    assert!(!out.contains("not Hurwitz"), "{out}");
    let mut row = vec![1.0f64];
    for _ in 0..110 {
        let mut next = vec![1.0; row.len() + 1];
        for k in 1..row.len() {
            next[k] = row[k - 1] + row[k];
        }
        row = next;
    }
    let den = row.iter().map(|x| format!("{x:e}")).collect::<Vec<_>>().join(", ");
    let f = file(&format!("[plant]\nnum = [1.0]\nden = [{den}]\n"));
    let (code, out, _) = lure(&["plant", f.s(), "--json"]);
    assert_eq!(code, 0);
    let v = json(&out);
    assert!(v["rhp_poles"].is_null());
    assert_eq!(v["poles_accurate"], false);
    assert_eq!(v["crossings_accurate"], false);
    assert_eq!(v["notes"].as_array().unwrap().len(), 3);
    let (code, text, _) = lure(&["plant", f.s()]);
    assert_eq!(code, 0);
    assert!(text.contains("right-half-plane poles: undetermined"), "{text}");
    assert!(text.contains("give the plant as zeros/poles/gain"), "{text}");
}

/// A dead time of 1e6 s with the contract's default range of 100 rad/s would list about 3e7
/// crossings: a bad-input exit naming --max-frequency, not a truncated or garbled list.
#[test]
fn plant_slow_delay_needs_a_range() {
    let f = file("[plant]\nnum=[1e-6]\nden=[1.0, 1e-6]\ndelay=1e6\n");
    let (code, _, err) = lure(&["plant", f.s()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--max-frequency"), "{err}");
    let (code, out, _) = lure(&["plant", f.s(), "--max-frequency", "1e-4", "--json"]);
    assert_eq!(code, 0);
    // The first root of w/a + atan(w/a) = pi, a = 1e-6 (a 50-digit solve: 2.028757838110434 a).
    let v = json(&out);
    let w = v["real_axis_crossings"][0]["frequency"].as_f64().unwrap();
    assert!(approx::abs_diff_eq!(w / 2.028_757_838_110_434e-6, 1.0, epsilon = 1e-12), "{w}");
}

#[test]
fn plant_delay_and_degenerate() {
    let f = file("[plant]\nnum=[1.0]\nden=[1.0,1.0]\ndelay=1.0\n");
    let (code, out, _) = lure(&["plant", f.s(), "--json"]);
    assert_eq!(code, 0);
    let v = json(&out);
    let pc: Vec<f64> =
        v["phase_crossovers"].as_array().unwrap().iter().map(|c| c["frequency"].as_f64().unwrap()).collect();
    let all: Vec<f64> =
        v["real_axis_crossings"].as_array().unwrap().iter().map(|c| c["frequency"].as_f64().unwrap()).collect();
    assert!((pc[0] - 2.028_757_838_110_434).abs() < 1e-9 && (pc[1] - 7.978_665_712_413_241).abs() < 1e-9);
    approx::assert_abs_diff_eq!(all[1], 4.913_180_439_434_884, epsilon = 1e-9);
    let f = file("[plant]\nzeros=[]\npoles=[0.0, 0.0]\ngain=1.0\n");
    let (code, out, _) = lure(&["plant", f.s(), "--json"]);
    assert_eq!(code, 0);
    let v = json(&out);
    assert_eq!(v["real_axis_degenerate"], serde_json::Value::Bool(true));
    assert!(v["real_axis_crossings"].as_array().unwrap().is_empty());
}

#[test]
fn bad_files_exit_2_naming_the_field() {
    let cases = [
        ("[plant]\nnum=[1.0, 2.0, 3.0]\nden=[1.0, 1.0]\n", "improper"),
        ("[plant]\nnum=[1.0]\nden=[0.0, 0.0]\n", "den"),
        ("[plant]\nnum=[1.0]\nden=[]\n", "den"),
        ("[plant]\nnum=[1.0]\nden=[1.0, nan]\n", "den[1]"),
        ("[plant]\nnum=[1.0]\nden=[1.0, inf]\n", "den[1]"),
        ("[plant]\nnum=[1.0]\nden=[1.0, 1.0]\ndelay=-1.0\n", "delay"),
        ("[plant]\nnum=[1.0]\nden=[1.0, \"x\"]\n", "plant.den[1]"),
        ("[plant]\nnum=[1.0]\n", "den"),
        ("[plant]\nnumerator=[1.0]\nden=[1.0]\n", "numerator"),
        ("this is not toml", "TOML"),
        ("[plant]\nnum=[1.0]\nden=[1.0,1.0]\n[nonlinearity]\nkind=\"spring\"\n", "spring"),
        ("[plant]\nnum=[1.0]\nden=[1.0,1.0]\n[nonlinearity]\nkind=\"deadzone\"\nhalf_width=-1.0\n", "half_width"),
        ("[plant]\nnum=[1.0]\nden=[1.0,1.0]\n[nonlinearity]\nkind=\"saturation\"\nbreakpoint=1.0\noutput_limit=2.0\n", "output_limit"),
        ("[plant]\nnum=[1.0]\nden=[1.0,1.0]\n[nonlinearity]\nkind=\"relay\"\nwidth=1.0\n", "width"),
        ("[plant]\nnum=[1.0]\nden=[1.0,1.0]\n[nonlinearity]\nkind=\"custom\"\nexpr=\"x + y\"\n", "expr"),
    ];
    for (text, field) in cases {
        let f = file(text);
        let (code, _, err) = lure(&["analyze", f.s(), "--json"]);
        assert_eq!(code, 2, "{text}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(field), "{text}: `{err}` does not name {field}");
        assert!(!err.contains("panicked"));
    }
    let (code, _, err) = lure(&["plant", "/nonexistent/file.toml"]);
    assert_eq!(code, 2);
    assert!(err.contains("cannot read"));
}

#[test]
fn df_points_and_errors() {
    let (code, out, _) = lure(&["df", "relay(output=1)", "--amplitudes", "0.5,2", "--json"]);
    assert_eq!(code, 0);
    let v = json(&out);
    assert_eq!(v["method"], "analytic");
    approx::assert_abs_diff_eq!(
        v["points"][0]["n"]["re"].as_f64().unwrap(),
        8.0 / std::f64::consts::PI,
        epsilon = 1e-12
    );
    let (code, out, _) = lure(&["df", "custom(expr=\"x^3\")", "--amplitudes", "2", "--json"]);
    assert_eq!(code, 0);
    assert_eq!(json(&out)["method"], "numeric");
    approx::assert_abs_diff_eq!(json(&out)["points"][0]["n"]["re"].as_f64().unwrap(), 3.0, epsilon = 1e-12);
    for (args, needle) in [
        (vec!["df", "relay", "--amplitudes", "0"], "amplitude"),
        (vec!["df", "relay", "--amplitudes", "-1"], "amplitude"),
        (vec!["df", "relay", "--amplitudes", "nan"], "amplitude"),
        (vec!["df", "relay", "--amplitudes", "abc"], "--amplitudes"),
        (vec!["df", "custom(expr=\"x\")", "--amplitudes", "1", "--method", "analytic"], "closed-form"),
        (vec!["df", "relay", "--amplitudes", "1", "--method", "magic"], "--method"),
        (vec!["df", "relay(hysteresis=-1)", "--amplitudes", "1"], "hysteresis"),
    ] {
        let (code, _, err) = lure(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

#[test]
fn analyze_examples() {
    let f = file(EX3);
    let (code, out, _) = lure(&["analyze", f.s(), "--json"]);
    assert_eq!(code, 0);
    let v = json(&out);
    let lc = &v["limit_cycles"][0];
    approx::assert_abs_diff_eq!(lc["amplitude"].as_f64().unwrap(), 2.475_414_472_467_084, epsilon = 1e-9);
    assert_eq!(lc["stable"], true);
    approx::assert_abs_diff_eq!(v["critical_gain"].as_f64().unwrap(), 0.5, epsilon = 1e-12);
    assert_eq!(v["sector"]["k1"], 0.0);
    assert_eq!(v["sector"]["k2"], 1.0);
    // Memory: the sector is null. No crossing: an empty list, exit 0.
    let f = file("[plant]\nnum=[1.0]\nden=[1.0,1.0]\n[nonlinearity]\nkind=\"backlash\"\ngap=0.2\n");
    let (code, out, _) = lure(&["analyze", f.s(), "--json"]);
    assert_eq!(code, 0);
    let v = json(&out);
    assert!(v["sector"].is_null());
    assert!(v["limit_cycles"].as_array().unwrap().is_empty());
    // Unbounded sector: k2 null.
    let f = file("[plant]\nnum=[6.0]\nden=[1.0,3.0,2.0,0.0]\n[nonlinearity]\nkind=\"relay\"\n");
    let (_, out, _) = lure(&["analyze", f.s(), "--json"]);
    let v = json(&out);
    assert!(v["sector"]["k2"].is_null());
    assert_eq!(v["critical_gain"], 0.0);
}

const CLAMP_LOOP: &str = "[plant]\nnum=[12.0]\nden=[1.0,3.0,2.0,0.0]\n[nonlinearity]\nkind=\"custom\"\nexpr=\"0.75*sat((x-0.25)/0.75)+0.25\"\n";

#[test]
fn analyze_balances_the_bias_of_an_element_that_is_not_odd() {
    // The clamp to [-0.5, 1] before 12/(s(s+1)(s+2)). mpmath (30 digits, dual-input balance
    // F0 = 0, N1 = 1/2): A = 1.561590075992816, B = -0.4837322981453162. SciPy (solve_ivp at
    // rtol 1e-13, shooting): exact A = 1.7881917256119384, mean of e -0.5518650724085935.
    let f = file(CLAMP_LOOP);
    let (code, out, _) = lure(&["analyze", f.s(), "--json"]);
    assert_eq!(code, 0);
    let v = json(&out);
    let lc = &v["limit_cycles"][0];
    approx::assert_abs_diff_eq!(lc["amplitude"].as_f64().unwrap(), 1.561_590_075_992_816, epsilon = 1e-9);
    assert!((lc["bias"].as_f64().unwrap() + 0.483_732_298_145_316_2).abs() < 1e-9);
    assert_eq!(lc["harmonics"], serde_json::json!([2, 3, 4, 5]));
    assert!(lc["harmonic_ratio"].as_f64().unwrap() > 0.2);
    assert_eq!(lc["bias_loop_stable"], true);
    let ex = &lc["exact"];
    let err = ex["errors"]["amplitude"].as_f64().unwrap();
    assert!((ex["amplitude"].as_f64().unwrap() - 1.788_191_725_611_938_4).abs() <= err && err < 1e-9);
    assert!((ex["bias"].as_f64().unwrap() + 0.551_865_072_408_593_5).abs() < 1e-9);
    assert_eq!(v["amplitude_search"]["exhaustive"], false);
    let (_, text, _) = lure(&["analyze", f.s()]);
    assert!(text.contains("bias B = -0.48373"), "{text}");
    assert!(text.contains("n = 2..5"), "{text}");
}

/// The number after `key` in `text` (up to the next space or comma).
fn number_after<'a>(text: &'a str, key: &str) -> &'a str {
    let i = text.find(key).unwrap_or_else(|| panic!("`{key}` not in {text}")) + key.len();
    text[i..].split([' ', ',', ')']).next().unwrap()
}

#[test]
fn analyze_prints_only_the_digits_it_guarantees() {
    // Saturation before 8/(s^3 + 2 s^2 + 2 s + 1). SciPy (solve_ivp DOP853 at rtol 1e-13,
    // events at the breakpoints and at de/dt = 0, shooting by fsolve): A = 3.3799086456061866,
    // w = 1.4067018863043699. Every printed digit is right to one unit in the last place, and
    // at least ten are printed.
    let f = file("[plant]\nnum=[8.0]\nden=[1.0,2.0,2.0,1.0]\n[nonlinearity]\nkind=\"saturation\"\nbreakpoint=1.0\n");
    let (code, text, _) = lure(&["analyze", f.s()]);
    assert_eq!(code, 0);
    let line = text.lines().find(|l| l.contains("exact periodic orbit")).unwrap();
    for (key, truth) in [("A = ", 3.379_908_645_606_186_6), ("w = ", 1.406_701_886_304_369_9)] {
        let s = number_after(line, key);
        let decimals = s.split('.').nth(1).unwrap().len();
        let x: f64 = s.parse().unwrap();
        assert!(decimals >= 10, "{s}");
        assert!(approx::abs_diff_eq!(x, truth, epsilon = 10f64.powi(-(decimals as i32))), "{s} vs {truth}");
    }
}

#[test]
fn analyze_pairs_each_cycle_with_its_continuation_or_says_why_not() {
    // A quantiser before 5/(s(s+1)(s+2)): the unstable prediction gets the unstable orbit
    // (A = 0.56099, SciPy switching conditions), the stable one the stable orbit (A = 0.88717).
    let f = file("[plant]\nnum=[5.0]\nden=[1.0,3.0,2.0,0.0]\n[nonlinearity]\nkind=\"quantizer\"\nstep=1.0\n");
    let (_, out, _) = lure(&["analyze", f.s(), "--json"]);
    let v = json(&out);
    let cycles = v["limit_cycles"].as_array().unwrap();
    assert_eq!(cycles.len(), 2);
    assert_eq!((cycles[0]["stable"].clone(), cycles[0]["exact"]["stable"].clone()), (false.into(), false.into()));
    assert_eq!((cycles[1]["stable"].clone(), cycles[1]["exact"]["stable"].clone()), (true.into(), true.into()));
    approx::assert_abs_diff_eq!(
        cycles[0]["exact"]["amplitude"].as_f64().unwrap(),
        0.560_985_096_213_893_6,
        epsilon = 1e-9
    );
    approx::assert_abs_diff_eq!(
        cycles[1]["exact"]["amplitude"].as_f64().unwrap(),
        0.887_174_552_401_873_8,
        epsilon = 1e-9
    );
    assert!(cycles.iter().all(|c| c["exact_missing_reason"].is_null()));
    // The relay before e^{-s}/(s+1): the higher predictions' nearby orbits are unstable, so
    // they are not paired; the reason is given.
    let f = file("[plant]\nnum=[1.0]\nden=[1.0,1.0]\ndelay=1.0\n[nonlinearity]\nkind=\"relay\"\n");
    let (_, out, _) = lure(&["analyze", f.s(), "--json"]);
    let v = json(&out);
    let cycles = v["limit_cycles"].as_array().unwrap();
    let missing: Vec<_> = cycles.iter().filter(|c| c["exact"].is_null()).collect();
    assert_eq!(missing.len(), cycles.len() - 1);
    assert!(missing.iter().all(|c| c["exact_missing_reason"].as_str().unwrap().contains("unstable")));
}

#[test]
fn analyze_states_the_hunting_range() {
    let relay = file("[plant]\nnum=[12.0]\nden=[1.0,3.0,2.0,0.0]\n[nonlinearity]\nkind=\"relay\"\n");
    let (_, out, _) = lure(&["analyze", relay.s(), "--json"]);
    assert_eq!(json(&out)["hunting_range"], serde_json::json!([{"from": 0.0, "to": null}]));
    let (_, text, _) = lure(&["analyze", relay.s()]);
    assert!(text.contains("hunting range: every gain k > 0"), "{text}");
    let f = file(EX3);
    let (_, text, _) = lure(&["analyze", f.s()]);
    assert!(text.contains("hunting range: every gain from k = 0.500000000 up"), "{text}");
    let f = file("[plant]\nnum=[1.0]\nden=[1.0,1.0]\n[nonlinearity]\nkind=\"saturation\"\nbreakpoint=1.0\n");
    let (_, text, _) = lure(&["analyze", f.s()]);
    assert!(text.contains("hunting range: no gain"), "{text}");
}

#[test]
fn analyze_at_the_loops_own_scale() {
    // Relay with hysteresis 1e-6 (mpmath: A = 2.546481210789589, w = 1.4142129733250859) and
    // Example 3 ten million times faster (w = sqrt 2 1e7, A as Example 3).
    let f = file("[plant]\nnum=[12.0]\nden=[1.0,3.0,2.0,0.0]\n[nonlinearity]\nkind=\"relay\"\nhysteresis=1e-6\n");
    let (_, out, _) = lure(&["analyze", f.s(), "--json"]);
    let lc = &json(&out)["limit_cycles"][0];
    approx::assert_abs_diff_eq!(lc["amplitude"].as_f64().unwrap(), 2.546_481_210_789_589, epsilon = 1e-9);
    approx::assert_abs_diff_eq!(lc["frequency"].as_f64().unwrap(), 1.414_212_973_325_085_9, epsilon = 1e-11);
    let f =
        file("[plant]\nnum=[1.2e22]\nden=[1.0,3e7,2e14,0.0]\n[nonlinearity]\nkind=\"saturation\"\nbreakpoint=1.0\n");
    let (_, out, _) = lure(&["analyze", f.s(), "--json"]);
    let lc = &json(&out)["limit_cycles"][0];
    approx::assert_abs_diff_eq!(lc["frequency"].as_f64().unwrap() / (2f64.sqrt() * 1e7), 1.0, epsilon = 1e-10);
    approx::assert_abs_diff_eq!(lc["amplitude"].as_f64().unwrap(), 2.475_414_472_467_084, epsilon = 1e-9);
}

#[test]
fn df_with_a_bias() {
    // mpmath quad (30 digits) for the clamp at A = 1.8, B = -0.3: F0 = 0.096262642008935211763,
    // N1 = 0.48647521554169328157.
    let (code, out, _) = lure(&[
        "df",
        "custom(expr=\"0.75*sat((x-0.25)/0.75)+0.25\")",
        "--amplitudes",
        "1.8",
        "--bias",
        "-0.3",
        "--json",
    ]);
    assert_eq!(code, 0);
    let p = &json(&out)["points"][0];
    approx::assert_abs_diff_eq!(p["mean"].as_f64().unwrap(), 0.096_262_642_008_935_21, epsilon = 1e-12);
    approx::assert_abs_diff_eq!(p["n"]["re"].as_f64().unwrap(), 0.486_475_215_541_693_3, epsilon = 1e-12);
    let (code, _, err) = lure(&["df", "relay(hysteresis=0.1)", "--amplitudes", "1", "--bias", "0.1"]);
    assert_eq!(code, 2);
    assert!(err.contains("--bias"), "{err}");
}

#[test]
fn version_and_help() {
    let (code, out, _) = lure(&["--version"]);
    assert_eq!(code, 0);
    assert!(out.starts_with("lure "));
    let (code, out, _) = lure(&["--help"]);
    assert_eq!(code, 0);
    assert!(out.contains("analyze"));
}

#[test]
fn lyap_json_and_errors() {
    let (code, out, _) = lure(&["lyap", "--a", "0,1;-2,-3", "--json"]);
    assert_eq!(code, 0);
    let v = json(&out);
    approx::assert_abs_diff_eq!(v["p"][0][0].as_f64().unwrap(), 1.25, epsilon = 1e-12);
    assert_eq!(v["positive_definite"], true);
    assert_eq!(v["asymptotically_stable"], true);
    assert!(v["residual"].as_f64().unwrap() < 1e-15);
    // +-j: no unique solution, exit 0 with p null.
    let (code, out, _) = lure(&["lyap", "--a", "0,1;-1,0", "--json"]);
    assert_eq!(code, 0);
    let v = json(&out);
    assert!(
        v["p"].is_null() && v["asymptotically_stable"] == false && v["note"].as_str().unwrap().contains("no unique")
    );
    // Unstable: never "stable".
    let (_, out, _) = lure(&["lyap", "--a", "1,0;0,-2", "--json"]);
    assert_eq!(json(&out)["asymptotically_stable"], false);
    for (args, needle) in [
        (vec!["lyap", "--a", "0,1;-2"], "--a"),
        (vec!["lyap", "--a", "0,1,2;-2,-3,1"], "--a"),
        (vec!["lyap", "--a", "0,nan;-2,-3"], "--a"),
        (vec!["lyap", "--a", "-1,0;0,-1", "--q", "1,2;0,1"], "symmetric"),
        (vec!["lyap", "--a", "-1,0;0,-1", "--q", "1"], "--q"),
    ] {
        let (code, _, err) = lure(&args);
        assert_eq!(code, 2, "{args:?}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

const PEND: &str = "[system]\nx1=\"x2\"\nx2=\"-x2 - 10*sin(x1)\"\n[window]\nx1=[-7.0,7.0]\nx2=[-6.0,6.0]\n";

#[test]
fn portrait_vdot_roa() {
    let f = file(PEND);
    let (code, out, _) = lure(&["portrait", f.s(), "--json", "--trajectories", "9"]);
    assert_eq!(code, 0);
    let v = json(&out);
    assert_eq!(v["equilibria"].as_array().unwrap().len(), 5);
    assert_eq!(v["equilibria"][1]["kind"], "saddle");
    let f5 = file("[system]\nx1=\"x2 - x1*(x1^2 + x2^2)\"\nx2=\"-x1 - x2*(x1^2 + x2^2)\"\n[window]\nx1=[-2.0,2.0]\nx2=[-2.0,2.0]\n");
    let (code, out, _) = lure(&["vdot", f5.s(), "--v", "x1^2 + x2^2", "--json"]);
    assert_eq!(code, 0);
    let v = json(&out);
    assert_eq!(v["negative_definite"], true);
    assert!(v["counterexample"].is_null());
    let (_, out, _) = lure(&["vdot", f5.s(), "--v", "x1^2", "--json"]);
    assert!(json(&out)["counterexample"].is_array());
    let fr = file("[system]\nx1=\"-x2\"\nx2=\"x1 + (x1^2 - 1)*x2\"\n[window]\nx1=[-3.0,3.0]\nx2=[-3.0,3.0]\n");
    let (code, out, _) = lure(&["roa", fr.s(), "--json"]);
    assert_eq!(code, 0);
    let v = json(&out);
    assert_eq!(v["certified"], true);
    assert_eq!(v["limited_by"], "vdot");
    let c = v["c"].as_f64().unwrap();
    assert!(c < 2.3045 && c > 0.99 * 2.3044);
    for (text, needle) in [
        ("[system]\nx1=\"x2 +\"\nx2=\"x1\"\n", "system.x1"),
        ("[system]\nx1=\"x2\"\nx2=\"y\"\n", "system.x2"),
        ("[system]\nx1=\"x2\"\nx2=\"x1\"\n[window]\nx1=[1.0,-1.0]\n", "window.x1"),
        ("[system]\nx1=\"x2\"\nx2=\"x1\"\n[window]\nx2=[0.0,0.0]\n", "window.x2"),
        ("[system]\nx1=\"ln(x1)\"\nx2=\"x1\"\n", "x1"),
        ("[system]\nx1=\"x2\"\n", "system.x2"),
    ] {
        let f = file(text);
        let (code, _, err) = lure(&["portrait", f.s(), "--json"]);
        assert_eq!(code, 2, "{text}: {err}");
        assert!(err.contains(needle), "{text}: {err}");
    }
    let (code, _, err) = lure(&["vdot", f5.s(), "--v", "x1 +", "--json"]);
    assert_eq!(code, 2);
    assert!(err.contains("--v"));
}

#[test]
fn sector_and_simulate() {
    let f = file("[plant]\nnum=[1.0]\nden=[1.0,3.0,3.0,1.0]\n");
    let (code, out, _) = lure(&["sector", f.s(), "--sector", "0,5", "--json"]);
    assert_eq!(code, 0);
    let v = json(&out);
    assert_eq!(v["circle"]["proved"], false);
    approx::assert_abs_diff_eq!(v["circle"]["max_k2"].as_f64().unwrap(), 4.0, epsilon = 1e-9);
    assert_eq!(v["popov"]["proved"], true);
    approx::assert_abs_diff_eq!(v["hurwitz_k"].as_f64().unwrap(), 8.0, epsilon = 1e-12);
    let f2 = file("[plant]\nnum=[1.0]\nden=[1.0,2.0,1.0]\n");
    let (_, out, _) = lure(&["sector", f2.s(), "--sector", "0,inf", "--json"]);
    let v = json(&out);
    assert!(v["popov"]["max_k2"].is_null() && v["sector"]["k2"].is_null() && v["hurwitz_k"].is_null());
    let fm = file("[plant]\nnum=[1.0]\nden=[1.0,1.0]\n[nonlinearity]\nkind=\"backlash\"\ngap=0.1\n");
    let (code, _, err) = lure(&["sector", fm.s()]);
    assert_eq!(code, 2);
    assert!(err.contains("memory"));
    for s in ["2,1", "nan,1", "0,abc", "1"] {
        let (code, _, _) = lure(&["sector", f.s(), "--sector", s]);
        assert_eq!(code, 2, "{s}");
    }
    let f4 = file("[plant]\nnum=[6.0]\nden=[1.0,3.0,2.0,0.0]\n[nonlinearity]\nkind=\"relay\"\nhysteresis=0.2\n");
    let (code, out, _) = lure(&["simulate", f4.s(), "--t-end", "10", "--dt", "0.5", "--json"]);
    assert_eq!(code, 0);
    let v = json(&out);
    let t = v["t"].as_array().unwrap();
    assert!(t.len() >= 21 && v["switches"].as_u64().unwrap() >= 2);
    assert_eq!(t.len(), v["e"].as_array().unwrap().len());
    for args in [
        vec!["simulate", f4.s(), "--t-end", "0"],
        vec!["simulate", f4.s(), "--dt", "-1"],
        vec!["simulate", f4.s(), "--y0", "nan"],
    ] {
        let (code, _, _) = lure(&args);
        assert_eq!(code, 2, "{args:?}");
    }
}

const SLIDING: &str =
    "[plant]\nnum=[1.0]\nden=[1.0,0.0,0.0]\n[sliding]\nlambda=1.0\namplitude=1.0\nx0=[1.0,0.0]\nt_end=10.0\n";

#[test]
fn design_sliding_json_fields() {
    let f = file(SLIDING);
    let (code, out, _) = lure(&["design", "sliding", f.s(), "--json"]);
    assert_eq!(code, 0);
    let v = json(&out);
    let tr = v["reaching_time"].as_f64().unwrap();
    approx::assert_abs_diff_eq!(tr, (3f64.sqrt() - 1.0), epsilon = 1e-9);
    assert_eq!(v["sliding_start"].as_f64(), Some(tr));
    approx::assert_abs_diff_eq!(v["time_constants"][0].as_f64().unwrap(), 1.0, epsilon = 1e-12);
    assert!(v["chattering"].is_null());
    assert!(v["sliding_deviation"].as_f64().unwrap() < 1e-8);
}

#[test]
fn design_autotune_and_antiwindup_json_fields() {
    let f = file("[plant]\nnum=[1.0]\nden=[1.0,1.0]\ndelay=1.0\n[relay]\namplitude=1.0\n");
    let (code, out, _) = lure(&["design", "autotune", f.s(), "--json"]);
    assert_eq!(code, 0);
    let v = json(&out);
    approx::assert_abs_diff_eq!(v["amplitude"].as_f64().unwrap(), (1.0 - (-1.0f64).exp()), epsilon = 1e-9);
    approx::assert_abs_diff_eq!(v["exact"]["gain"].as_f64().unwrap(), 2.261826, epsilon = 1e-6);
    assert!(v["tunings"].as_array().unwrap().iter().any(|t| t["rule"] == "Ziegler-Nichols PID"));
    let f = file("[plant]\nnum=[1.0]\nden=[1.0,0.0]\n[controller]\nkp=2.0\nti=2.0\n[actuator]\nmin=-0.3\nmax=0.3\n[antiwindup]\nt_end=40.0\n");
    let (code, out, _) = lure(&["design", "antiwindup", f.s(), "--json"]);
    assert_eq!(code, 0);
    let v = json(&out);
    let rows = v["responses"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    let os: Vec<f64> = rows.iter().map(|r| r["overshoot_percent"].as_f64().unwrap()).collect();
    assert!(os[0] > 50.0 && os[1] < 2.5 && os[2] < 2.5, "{os:?}");
}

#[test]
fn design_compensate_json_fields() {
    let f = file(EX3);
    let (code, out, _) = lure(&["design", "compensate", f.s(), "--json"]);
    assert_eq!(code, 0);
    let v = json(&out);
    approx::assert_abs_diff_eq!(v["gain"]["parameters"]["k"].as_f64().unwrap(), 0.25, epsilon = 1e-12);
    assert_eq!(v["gain"]["verification"]["hunting_stops"], true);
    assert_eq!(v["lag"]["kind"], "lag");
    assert_eq!(v["before_verification"]["hunting_stops"], false);
}

#[test]
fn design_bad_input_exits_2_naming_the_field() {
    let cases: &[(&str, &str, &str)] = &[
        ("sliding", "[plant]\nnum=[1.0]\nden=[1.0,0.0,0.0]\n[sliding]\nlambda=-1.0\namplitude=1.0\n", "lambda"),
        ("sliding", "[plant]\nnum=[1.0]\nden=[1.0,0.0,0.0]\n[sliding]\nlambda=1.0\n", "sliding.amplitude"),
        ("sliding", "[plant]\nnum=[1.0]\nden=[1.0,0.0,0.0]\n[sliding]\nlambda=1.0\namplitude=1.0\nform=\"speed\"\n", "sliding.form"),
        ("sliding", "[plant]\nnum=[1.0]\nden=[1.0,0.0,0.0]\n[sliding]\nlambda=1.0\namplitude=1.0\nx0=[1.0]\n", "x0"),
        ("sliding", "[plant]\nnum=[1.0]\nden=[1.0,0.0,0.0]\n[sliding]\nlambda=1.0\namplitude=1.0\ndisturbance=\"sin(\"\n", "sliding.disturbance"),
        ("sliding", "[plant]\nnum=[1.0]\nden=[1.0,0.0,0.0]\n[sliding]\nlambda=1.0\namplitude=1.0\nbogus=1\n", "sliding.bogus"),
        ("antiwindup", "[plant]\nnum=[1.0]\nden=[1.0,0.0]\n[controller]\nkp=1.0\nti=0.0\n[actuator]\nmin=-1.0\nmax=1.0\n", "ti"),
        ("antiwindup", "[plant]\nnum=[1.0]\nden=[1.0,0.0]\n[controller]\nkp=1.0\nti=1.0\n[actuator]\nmin=1.0\nmax=-1.0\n", "actuator.min"),
        ("antiwindup", "[plant]\nnum=[1.0]\nden=[1.0,0.0]\n[controller]\nkp=1.0\nti=1.0\n", "[actuator]"),
        ("autotune", "[plant]\nnum=[1.0]\nden=[1.0,1.0]\ndelay=1.0\n[relay]\namplitude=0.0\n", "relay.amplitude"),
        ("autotune", "[plant]\nnum=[1.0]\nden=[1.0,1.0]\n[relay]\namplitude=1.0\n", "hysteresis"),
        ("compensate", "[plant]\nnum=[12.0]\nden=[1.0,3.0,2.0,0.0]\n[nonlinearity]\nkind=\"saturation\"\nslope=1.0\nbreakpoint=1.0\n[compensate]\nmargin=0.5\n", "margin"),
        ("compensate", "[plant]\nnum=[0.1]\nden=[1.0,1.0]\n[nonlinearity]\nkind=\"saturation\"\nslope=1.0\nbreakpoint=1.0\n", "no stable limit cycle"),
    ];
    for (method, text, field) in cases {
        let f = file(text);
        let (code, _, err) = lure(&["design", method, f.s()]);
        assert_eq!(code, 2, "{method}: {text}\n{err}");
        assert!(err.contains(field), "{method}: `{err}` does not name {field}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
    }
}

#[test]
fn a_closed_pipe_ends_quietly() {
    use std::io::{BufRead, BufReader};
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_lure"))
        .args(["analyze", "examples/relay-dead-time.toml"])
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run lure");
    let mut first = String::new();
    BufReader::new(child.stdout.take().unwrap()).read_line(&mut first).unwrap();
    // The reader is dropped here: the rest of the report meets a closed pipe.
    let out = child.wait_with_output().unwrap();
    assert!(first.starts_with("Describing-function analysis"));
    assert_eq!(out.status.code(), Some(0));
    assert!(!String::from_utf8_lossy(&out.stderr).contains("panicked"), "{}", String::from_utf8_lossy(&out.stderr));
}
