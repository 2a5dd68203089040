//! Metamorphic tests through the binary: the same loop or system written in other units.
//!
//! Rescaling time by `a` (every time constant and delay ×a, so every frequency ×1/a) and
//! amplitude by `b` (every signal ×b: the element's breakpoints, outputs and steps ×b, a
//! planar system's window ×b) changes nothing in the physics, so every answer must transform
//! as theory says — frequencies ×1/a, periods and times ×a, amplitudes ×b, gains and verdicts
//! unchanged — to 1e-8 relative (looser only where the quantity is a simulation sample, and
//! then stated), or lure must decline with a reason (exit 1 with one line on stderr). The
//! expected values are the unscaled run's, which the worked-example tests anchor to closed
//! forms; here the transformation law itself is the independent truth.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use serde_json::Value;
use std::process::Command;
use toml::Table;

const BIN: &str = env!("CARGO_BIN_EXE_lure");
const TIME_SCALES: [f64; 4] = [1e-6, 1e-3, 1e3, 1e6];
const AMPLITUDE_SCALES: [f64; 4] = [1e-9, 1e-4, 1e4, 1e12];
const TOL: f64 = 1e-8;

thread_local! {
    /// Every broken law of one test, so that one run lists them all.
    static FAILS: std::cell::RefCell<Vec<String>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Records a broken law (the test fails at its end, listing every one).
macro_rules! expect {
    ($cond:expr, $($fmt:tt)*) => {
        if !$cond {
            FAILS.with(|f| f.borrow_mut().push(format!($($fmt)*)));
        }
    };
}

/// Fails the test when a law was broken, listing each.
fn report() {
    let fails = FAILS.with(|f| std::mem::take(&mut *f.borrow_mut()));
    assert!(fails.is_empty(), "{} broken laws:\n{}", fails.len(), fails.join("\n"));
}

fn example(name: &str) -> Table {
    let path = format!("{}/../../examples/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(path).expect("example").parse().expect("toml")
}

fn temp(text: &str) -> std::path::PathBuf {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static N: AtomicUsize = AtomicUsize::new(0);
    let p = std::env::temp_dir().join(format!(
        "lure-metamorphic-{}-{}.toml",
        std::process::id(),
        N.fetch_add(1, Ordering::SeqCst)
    ));
    std::fs::write(&p, text).expect("write");
    p
}

/// The JSON of one run, or `None` when lure declined (exit 1 with one line on stderr).
fn run(args: &[&str]) -> Option<Value> {
    let out = Command::new(BIN).args(args).arg("--json").output().expect("run lure");
    let err = String::from_utf8_lossy(&out.stderr);
    match out.status.code() {
        Some(0) => Some(serde_json::from_str(&String::from_utf8_lossy(&out.stdout)).expect("json")),
        Some(1) => {
            expect!(err.lines().count() == 1, "a decline is one line: {err}");
            None
        }
        other => panic!("{args:?}: exit {other:?}: {err}"),
    }
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn rel_close(got: f64, want: f64, tol: f64) -> bool {
    (got - want).abs() <= tol * want.abs().max(f64::MIN_POSITIVE)
}

fn assert_rel(got: f64, want: f64, tol: f64, what: &str) {
    expect!(rel_close(got, want, tol), "{what}: {got:e} against {want:e} (rel {:e})", (got - want).abs() / want.abs());
}

/// Numbers or null in the same place.
fn assert_opt(got: &Value, want: &Value, scale: f64, tol: f64, what: &str) {
    match (got.is_null(), want.is_null()) {
        (true, true) => {}
        (false, false) => assert_rel(f(got) / scale, f(want), tol, what),
        _ => expect!(false, "{what}: {got} against {want}"),
    }
}

// ---------------------------------------------------------------------------------------------
// Loops

/// `G(s) → G(a s)` (time ×a) with the element's signal levels ×b.
fn scaled_loop(base: &Table, a: f64, b: f64) -> String {
    let mut doc = base.clone();
    let plant = doc.get_mut("plant").and_then(|p| p.as_table_mut()).expect("[plant]");
    let nums = |v: &toml::Value| -> Vec<f64> {
        v.as_array()
            .expect("array")
            .iter()
            .map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)).expect("number"))
            .collect()
    };
    let arr = |v: Vec<f64>| toml::Value::Array(v.into_iter().map(toml::Value::Float).collect());
    if let Some(num) = plant.get("num").map(nums) {
        // Descending powers: the coefficient of s^k is multiplied by a^k.
        let scale = |c: Vec<f64>| {
            let n = c.len();
            c.iter().enumerate().map(|(i, x)| x * a.powi((n - 1 - i) as i32)).collect::<Vec<_>>()
        };
        let den = plant.get("den").map(nums).expect("den");
        plant.insert("num".into(), arr(scale(num)));
        plant.insert("den".into(), arr(scale(den)));
    } else {
        let poles = plant.get("poles").map(nums).expect("poles (real)");
        let zeros = plant.get("zeros").map(nums).unwrap_or_default();
        let gain = plant.get("gain").map(|g| g.as_float().expect("gain")).expect("gain");
        // G(a s) = k a^(m - n) prod(s - z/a) / prod(s - p/a).
        let gain = gain * a.powi(zeros.len() as i32 - poles.len() as i32);
        plant.insert("poles".into(), arr(poles.iter().map(|p| p / a).collect()));
        plant.insert("zeros".into(), arr(zeros.iter().map(|z| z / a).collect()));
        plant.insert("gain".into(), toml::Value::Float(gain));
    }
    if let Some(d) = plant.get("delay").and_then(|d| d.as_float()) {
        plant.insert("delay".into(), toml::Value::Float(d * a));
    }
    let el = doc.get_mut("nonlinearity").and_then(|p| p.as_table_mut()).expect("[nonlinearity]");
    let kind = el.get("kind").and_then(|k| k.as_str()).expect("kind").to_string();
    let levels: &[&str] = match kind.as_str() {
        "saturation" => &["breakpoint", "output_limit"],
        "deadzone" => &["half_width"],
        "relay" => &["output", "deadzone", "hysteresis"],
        "backlash" => &["gap"],
        "quantizer" => &["step"],
        "coulomb" => &["force"],
        other => panic!("no amplitude scaling written for {other}"),
    };
    for key in levels {
        if let Some(v) = el.get(*key).and_then(|v| v.as_float()) {
            el.insert((*key).into(), toml::Value::Float(v * b));
        }
    }
    if kind == "relay" && !el.contains_key("output") {
        el.insert("output".into(), toml::Value::Float(b));
    }
    toml::to_string(&doc).expect("toml")
}

const LOOPS: [&str; 5] = [
    "example3-saturation.toml",
    "example4-relay-hysteresis.toml",
    "valve-deadzone.toml",
    "problem7-relay-deadzone.toml",
    "servo-backlash.toml",
];

/// The whole grid: every time scale with every amplitude scale, and each alone.
fn grid() -> Vec<(f64, f64)> {
    let mut g: Vec<(f64, f64)> = TIME_SCALES.iter().map(|&a| (a, 1.0)).collect();
    g.extend(AMPLITUDE_SCALES.iter().map(|&b| (1.0, b)));
    for a in TIME_SCALES {
        g.extend(AMPLITUDE_SCALES.iter().map(|&b| (a, b)));
    }
    g
}

fn check_plant(base: &Value, got: &Value, a: f64, what: &str) {
    for list in ["phase_crossovers", "real_axis_crossings"] {
        let (w, g) = (base[list].as_array().expect(list), got[list].as_array().expect(list));
        if w.len() != g.len() {
            expect!(false, "{what}: {list}: {} against {}", g.len(), w.len());
            return;
        }
        for (x, y) in w.iter().zip(g) {
            assert_rel(f(&y["frequency"]) * a, f(&x["frequency"]), TOL, &format!("{what}: {list} frequency"));
            let m = f(&x["g"]["re"]).hypot(f(&x["g"]["im"]));
            expect!((f(&y["g"]["re"]) - f(&x["g"]["re"])).abs() <= TOL * m, "{what}: {list} G");
        }
    }
}

fn check_analyze(base: &Value, got: &Value, a: f64, b: f64, what: &str) {
    let (w, g) = (base["limit_cycles"].as_array().expect("cycles"), got["limit_cycles"].as_array().expect("cycles"));
    if w.len() != g.len() {
        expect!(false, "{what}: {} cycles against {}", g.len(), w.len());
        return;
    }
    for (x, y) in w.iter().zip(g) {
        assert_rel(f(&y["amplitude"]) / b, f(&x["amplitude"]), TOL, &format!("{what}: amplitude"));
        assert_rel(f(&y["frequency"]) * a, f(&x["frequency"]), TOL, &format!("{what}: frequency"));
        expect!(y["stable"] == x["stable"], "{what}: stability");
        expect!((f(&y["harmonic_ratio"]) - f(&x["harmonic_ratio"])).abs() <= TOL, "{what}: harmonic ratio");
        match (x["exact"].is_null(), y["exact"].is_null()) {
            (true, true) => {}
            (false, false) => {
                let (xe, ye) = (&x["exact"], &y["exact"]);
                assert_rel(f(&ye["amplitude"]) / b, f(&xe["amplitude"]), TOL, &format!("{what}: exact amplitude"));
                assert_rel(f(&ye["frequency"]) * a, f(&xe["frequency"]), TOL, &format!("{what}: exact frequency"));
                expect!(ye["stable"] == xe["stable"], "{what}: exact stability");
            }
            _ => expect!(false, "{what}: exact orbit {} against {}", y["exact"], x["exact"]),
        }
    }
    assert_opt(&got["critical_gain"], &base["critical_gain"], 1.0, TOL, &format!("{what}: critical gain"));
}

fn check_sector(base: &Value, got: &Value, what: &str) {
    for crit in ["circle", "popov"] {
        expect!(got[crit]["applicable"] == base[crit]["applicable"], "{what}: {crit} applicable");
        expect!(got[crit]["proved"] == base[crit]["proved"], "{what}: {crit} proved");
        assert_opt(&got[crit]["max_k2"], &base[crit]["max_k2"], 1.0, TOL, &format!("{what}: {crit} max_k2"));
    }
    assert_opt(&got["hurwitz_k"], &base["hurwitz_k"], 1.0, TOL, &format!("{what}: hurwitz_k"));
}

#[test]
fn loops_in_other_units() {
    let mut declined = Vec::new();
    for name in LOOPS {
        let base_doc = example(name);
        let base_file = temp(&scaled_loop(&base_doc, 1.0, 1.0));
        let base_s = base_file.to_str().expect("utf-8");
        let plant = run(&["plant", base_s]).expect("unscaled plant");
        let analyze = run(&["analyze", base_s]).expect("unscaled analyze");
        let nl = base_doc["nonlinearity"].as_table().expect("[nonlinearity]");
        let hysteresis = nl.get("hysteresis").and_then(|h| h.as_float()).unwrap_or(0.0);
        let memoryless = nl["kind"].as_str() != Some("backlash") && hysteresis == 0.0;
        let sector = if memoryless { run(&["sector", base_s]) } else { None };
        for (a, b) in grid() {
            let what = format!("{name} at time ×{a:e}, amplitude ×{b:e}");
            let file = temp(&scaled_loop(&base_doc, a, b));
            let s = file.to_str().expect("utf-8");
            match run(&["plant", s]) {
                Some(p) => check_plant(&plant, &p, a, &what),
                None => declined.push(format!("plant: {what}")),
            }
            match run(&["analyze", s]) {
                Some(p) => check_analyze(&analyze, &p, a, b, &what),
                None => declined.push(format!("analyze: {what}")),
            }
            if let Some(base_sector) = &sector {
                match run(&["sector", s]) {
                    Some(p) => check_sector(base_sector, &p, &what),
                    None => declined.push(format!("sector: {what}")),
                }
            }
            let _ = std::fs::remove_file(file);
        }
        let _ = std::fs::remove_file(base_file);
    }
    // Declining is allowed, but not on this grid of moderate scales: every case here is within
    // double precision once the problem is made non-dimensional.
    expect!(declined.is_empty(), "declined: {declined:#?}");
    report();
}

/// `simulate` of Example 3 and 4 rescaled: the same number of switches, and the plant output
/// ×b at the same relative times (the samples come from an adaptive integrator, so they agree
/// to its tolerance, 1e-6 of the signal's range, not to 1e-8).
#[test]
fn simulations_in_other_units() {
    for name in ["example3-saturation.toml", "example4-relay-hysteresis.toml"] {
        let base_doc = example(name);
        let base_file = temp(&scaled_loop(&base_doc, 1.0, 1.0));
        let base =
            run(&["simulate", base_file.to_str().expect("utf-8"), "--t-end", "30", "--y0", "0.5"]).expect("base");
        let ys: Vec<f64> = base["y"].as_array().expect("y").iter().map(f).collect();
        let range = ys.iter().fold(0f64, |m, y| m.max(y.abs()));
        for (a, b) in grid() {
            let what = format!("{name} at time ×{a:e}, amplitude ×{b:e}");
            let file = temp(&scaled_loop(&base_doc, a, b));
            let (t_end, y0) = (format!("{:e}", 30.0 * a), format!("{:e}", 0.5 * b));
            let Some(got) = run(&["simulate", file.to_str().expect("utf-8"), "--t-end", &t_end, "--y0", &y0]) else {
                expect!(false, "{what}: declined");
                continue;
            };
            expect!(
                got["switches"] == base["switches"],
                "{what}: switches {} against {}",
                got["switches"],
                base["switches"]
            );
            let gy: Vec<f64> = got["y"].as_array().expect("y").iter().map(f).collect();
            expect!(gy.len() == ys.len(), "{what}: {} samples against {}", gy.len(), ys.len());
            let worst = gy.iter().zip(&ys).map(|(g, y)| (g / b - y).abs()).fold(0f64, f64::max);
            expect!(worst <= 1e-6 * range, "{what}: output differs by {worst:e} (range {range:e})");
            let _ = std::fs::remove_file(file);
        }
        let _ = std::fs::remove_file(base_file);
    }
    report();
}

// ---------------------------------------------------------------------------------------------
// Planar systems

/// `z = b x`, time ×a: `dz/dt = (b/a) f(z/b)`, window ×b.
fn scaled_system(base: &Table, a: f64, b: f64) -> String {
    let sys = base["system"].as_table().expect("[system]");
    let sub = |e: &str| -> String {
        // x1 and x2 are the only names starting with x in these files.
        let e = e.replace("x1", "(X1/B)").replace("x2", "(X2/B)");
        let e = e.replace("X1", "x1").replace("X2", "x2").replace('B', &format!("{b:e}"));
        format!("{:e}*({e})", b / a)
    };
    let win = base.get("window").and_then(|w| w.as_table()).cloned().unwrap_or_default();
    let range = |k: &str| -> [f64; 2] {
        win.get(k)
            .and_then(|r| r.as_array())
            .map_or([-5.0, 5.0], |r| [r[0].as_float().unwrap(), r[1].as_float().unwrap()])
    };
    let (r1, r2) = (range("x1"), range("x2"));
    format!(
        "[system]\nx1 = \"{}\"\nx2 = \"{}\"\n[window]\nx1 = [{:e}, {:e}]\nx2 = [{:e}, {:e}]\n",
        sub(sys["x1"].as_str().expect("x1")),
        sub(sys["x2"].as_str().expect("x2")),
        r1[0] * b,
        r1[1] * b,
        r2[0] * b,
        r2[1] * b
    )
}

fn check_portrait(base: &Value, got: &Value, a: f64, b: f64, what: &str) {
    let (w, g) = (base["equilibria"].as_array().expect("eq"), got["equilibria"].as_array().expect("eq"));
    if w.len() != g.len() {
        expect!(false, "{what}: {} equilibria against {}", g.len(), w.len());
        return;
    }
    for (x, y) in w.iter().zip(g) {
        expect!(y["kind"] == x["kind"], "{what}: kind");
        for i in 0..2 {
            expect!((f(&y["x"][i]) / b - f(&x["x"][i])).abs() <= 1e-8 * (1.0 + f(&x["x"][i]).abs()), "{what}: x");
            let (le, ge) = (&x["eigenvalues"][i], &y["eigenvalues"][i]);
            let m = f(&le["re"]).hypot(f(&le["im"]));
            expect!((f(&ge["re"]) * a - f(&le["re"])).abs() <= TOL * m, "{what}: eigenvalue re");
            expect!((f(&ge["im"]) * a - f(&le["im"])).abs() <= TOL * m, "{what}: eigenvalue im");
        }
    }
    let (w, g) = (base["limit_cycles"].as_array().expect("lc"), got["limit_cycles"].as_array().expect("lc"));
    if w.len() != g.len() {
        expect!(false, "{what}: {} limit cycles against {}", g.len(), w.len());
        return;
    }
    for (x, y) in w.iter().zip(g) {
        // Periods come from an adaptive integration with event location: 1e-6.
        assert_rel(f(&y["period"]) / a, f(&x["period"]), 1e-6, &format!("{what}: period"));
        expect!(y["stable"] == x["stable"], "{what}: stability");
        for i in 0..2 {
            assert_rel(f(&y["amplitude"][i]) / b, f(&x["amplitude"][i]), 1e-6, &format!("{what}: amplitude"));
        }
    }
}

#[test]
fn planar_systems_in_other_units() {
    let mut declined = Vec::new();
    for name in ["example1-pendulum.toml", "van-der-pol.toml", "example5-cubic-damping.toml"] {
        let base_doc = example(name);
        let base_file = temp(&scaled_system(&base_doc, 1.0, 1.0));
        let bs = base_file.to_str().expect("utf-8");
        let portrait = run(&["portrait", bs]).expect("base portrait");
        // roa needs an asymptotically stable origin by linearisation: the pendulum's.
        let roa = if name == "example1-pendulum.toml" { run(&["roa", bs]) } else { None };
        for (a, b) in grid() {
            let what = format!("{name} at time ×{a:e}, amplitude ×{b:e}");
            let file = temp(&scaled_system(&base_doc, a, b));
            let s = file.to_str().expect("utf-8");
            match run(&["portrait", s]) {
                Some(p) => check_portrait(&portrait, &p, a, b, &what),
                None => declined.push(format!("portrait: {what}")),
            }
            if let Some(r0) = &roa {
                // V_z(z) = a b^2 V(x) for P from the Lyapunov equation of J/a: c ×a b^2.
                match run(&["roa", s]) {
                    Some(r) => {
                        expect!(r["certified"] == r0["certified"], "{what}: certified");
                        expect!(r["limited_by"] == r0["limited_by"], "{what}: limited_by");
                        assert_rel(f(&r["c"]) / (a * b * b), f(&r0["c"]), 1e-6, &format!("{what}: c"));
                    }
                    None => declined.push(format!("roa: {what}")),
                }
            }
            let _ = std::fs::remove_file(file);
        }
        let _ = std::fs::remove_file(base_file);
    }
    expect!(declined.is_empty(), "declined: {declined:#?}");
    report();
}

/// An element's name and its inline form with signal levels ×b.
type ScaledElement = (&'static str, fn(f64) -> String);

/// `df` of each catalogue element with its levels ×b at the amplitudes ×b: N unchanged (the
/// describing function of b f(x/b) at bA is N(A)); the cubic (gain ×1/b²) and the square law
/// (gain ×1/b) likewise.
#[test]
fn describing_functions_in_other_units() {
    let elements: [ScaledElement; 8] = [
        ("saturation", |b| format!("saturation(slope=1, breakpoint={:e})", b)),
        ("deadzone", |b| format!("deadzone(slope=2, half_width={:e})", 0.3 * b)),
        ("relay", |b| format!("relay(output={:e}, deadzone={:e}, hysteresis={:e})", b, 0.2 * b, 0.1 * b)),
        ("backlash", |b| format!("backlash(slope=1, gap={:e})", 0.5 * b)),
        ("quantizer", |b| format!("quantizer(step={:e})", b)),
        ("coulomb", |b| format!("coulomb(force={:e}, viscous=0.5)", b)),
        ("cubic", |b| format!("cubic(gain={:e})", 1.0 / (b * b))),
        ("square_law", |b| format!("square_law(gain={:e})", 1.0 / b)),
    ];
    let amplitudes = [0.05, 0.31, 0.7, 1.0, 2.3, 17.0];
    for (name, el) in elements {
        let list = |b: f64| amplitudes.iter().map(|a| format!("{:e}", a * b)).collect::<Vec<_>>().join(",");
        let base = run(&["df", &el(1.0), "--amplitudes", &list(1.0)]).expect("base df");
        for b in AMPLITUDE_SCALES {
            let what = format!("df {name} at amplitude ×{b:e}");
            let Some(got) = run(&["df", &el(b), "--amplitudes", &list(b)]) else {
                expect!(false, "{what}: declined");
                continue;
            };
            for (x, y) in
                base["points"].as_array().expect("points").iter().zip(got["points"].as_array().expect("points"))
            {
                let (w, g) = (&x["n"], &y["n"]);
                let m = f(&w["re"]).hypot(f(&w["im"])).max(1e-300);
                expect!(
                    (f(&g["re"]) - f(&w["re"])).abs() <= TOL * m && (f(&g["im"]) - f(&w["im"])).abs() <= TOL * m,
                    "{what}: N at A = {}: {g} against {w}",
                    x["amplitude"]
                );
            }
        }
    }
    report();
}

/// `vdot` of Example 5 (V = x1² + x2², dV/dt = −2‖x‖⁴ in closed form, negative definite) and
/// of the undamped pendulum with V = x2² (dV/dt = −2 x2 sin x1, indefinite: a counterexample
/// exists) in other units: the verdict and the presence of a counterexample are unchanged.
#[test]
fn vdot_in_other_units() {
    let cases = [("example5-cubic-damping.toml", "x1^2 + x2^2", true), ("example1-pendulum.toml", "x2^2", false)];
    for (name, v, negative) in cases {
        let base_doc = example(name);
        for (a, b) in grid() {
            let what = format!("vdot {name} at time ×{a:e}, amplitude ×{b:e}");
            let file = temp(&scaled_system(&base_doc, a, b));
            // V(z/b) in the scaled coordinates.
            let vb = v.replace("x1", "(x1/B)").replace("x2", "(x2/B)").replace('B', &format!("{b:e}"));
            match run(&["vdot", file.to_str().expect("utf-8"), "--v", &vb]) {
                Some(r) => {
                    expect!(
                        r["negative_definite"] == Value::Bool(negative),
                        "{what}: negative_definite {}",
                        r["negative_definite"]
                    );
                    expect!(
                        r["counterexample"].is_null() == negative,
                        "{what}: counterexample {}",
                        r["counterexample"]
                    );
                }
                None => expect!(false, "{what}: declined"),
            }
            let _ = std::fs::remove_file(file);
        }
    }
    report();
}

/// `lyap` of Example 6 with A ×1/a: P ×a exactly (the equation is linear in P and 1/A).
#[test]
fn lyapunov_equation_in_other_units() {
    let base = run(&["lyap", "--a", "0,1;-2,-3"]).expect("base");
    for a in TIME_SCALES {
        let m = format!("0,{:e};{:e},{:e}", 1.0 / a, -2.0 / a, -3.0 / a);
        let Some(got) = run(&["lyap", "--a", &m]) else {
            expect!(false, "lyap declined at {a:e}");
            continue;
        };
        expect!(got["positive_definite"] == base["positive_definite"], "positive_definite at {a:e}");
        expect!(got["asymptotically_stable"] == base["asymptotically_stable"], "asymptotically_stable at {a:e}");
        for i in 0..2 {
            for j in 0..2 {
                assert_rel(f(&got["p"][i][j]) / a, f(&base["p"][i][j]), 1e-12, &format!("P[{i}][{j}] at {a:e}"));
            }
        }
    }
    report();
}
