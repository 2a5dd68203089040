//! The binary in a hostile environment: unwritable or closed stdout, endless or huge input
//! files, expressions of any size, and a memory limit. Every case ends in seconds with a clean
//! exit code and one line on stderr.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_lure");

fn example(name: &str) -> String {
    format!("{}/../../examples/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// Runs `script` under `sh` with `$LURE` set to the binary; returns (code, stderr, seconds).
fn sh(script: &str) -> (i32, String, f64) {
    let t = Instant::now();
    let out = Command::new("sh").arg("-c").arg(script).env("LURE", BIN).stdout(Stdio::null()).output().expect("run sh");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned(), t.elapsed().as_secs_f64())
}

fn one_clean_line(stderr: &str) {
    assert_eq!(stderr.lines().count(), 1, "one line on stderr: {stderr:?}");
    assert!(!stderr.contains("panicked") && !stderr.contains("RUST_BACKTRACE"), "{stderr}");
}

fn temp(name: &str, text: &str) -> std::path::PathBuf {
    let p = std::env::temp_dir().join(format!("lure-resources-{}-{name}", std::process::id()));
    std::fs::write(&p, text).expect("write temp file");
    p
}

#[test]
fn a_full_disk_on_stdout_is_exit_1_with_one_line() {
    if !std::path::Path::new("/dev/full").exists() {
        return;
    }
    for args in ["analyze EX --json", "analyze EX", "plant EX"] {
        let script = format!("\"$LURE\" {} > /dev/full", args.replace("EX", &example("example3-saturation.toml")));
        let (code, err, _) = sh(&script);
        assert_eq!(code, 1, "{args}: {err}");
        one_clean_line(&err);
        assert!(err.contains("No space left"), "{err}");
    }
}

#[test]
fn an_endless_input_file_is_refused_at_the_size_limit() {
    let (code, err, secs) = sh("ulimit -v 1048576; \"$LURE\" analyze /dev/zero");
    assert_eq!(code, 2, "{err}");
    one_clean_line(&err);
    assert!(err.contains("larger than 16 MiB"), "{err}");
    assert!(secs < 30.0, "a hang: {secs} s");
}

/// A 450 KB system file whose equation has 60 000 terms (it once overflowed the stack) and a
/// custom element with 600 000 terms: refused by the expression budget, naming the field.
#[test]
fn huge_expressions_are_refused_naming_the_field() {
    let t = vec!["0.0001*x1*x2"; 15_000].join(" + ");
    let sys = temp(
        "big-system.toml",
        &format!("[system]\nx1 = \"x2\"\nx2 = \"-x2 - x1 - ({t}) + ({t})\"\n[window]\nx1 = [-2, 2]\nx2 = [-2, 2]\n"),
    );
    for cmd in ["vdot SYS --v x1^2+x2^2", "roa SYS", "portrait SYS"] {
        let script = format!("ulimit -v 1048576; \"$LURE\" {}", cmd.replace("SYS", sys.to_str().expect("utf-8")));
        let (code, err, secs) = sh(&script);
        assert_eq!(code, 2, "{cmd}: {err}");
        one_clean_line(&err);
        assert!(err.contains("system.x2") && err.contains("limit of 2000"), "{err}");
        assert!(secs < 30.0, "{cmd}: a hang: {secs} s");
    }
    let c = vec!["0.000001*x"; 300_000].join(" + ");
    let lp = temp("big-custom.toml", &format!(
        "[plant]\nnum = [12.0]\nden = [1.0, 3.0, 2.0, 0.0]\n[nonlinearity]\nkind = \"custom\"\nexpr = \"sat(x) + ({c}) - ({c})\"\n"
    ));
    let (code, err, secs) = sh(&format!("ulimit -v 1048576; \"$LURE\" analyze {}", lp.display()));
    assert_eq!(code, 2, "{err}");
    one_clean_line(&err);
    assert!(err.contains("nonlinearity.expr"), "{err}");
    assert!(secs < 30.0, "a hang: {secs} s");
    let _ = std::fs::remove_file(sys);
    let _ = std::fs::remove_file(lp);
}

/// Below the budget, long flat sums work: 400 terms that cancel to the pendulum's field give
/// the pendulum's five equilibria.
#[test]
fn long_flat_sums_below_the_budget_work() {
    let t = vec!["0.001*x1"; 200].join(" + ");
    let sys = temp(
        "long-sum.toml",
        &format!(
            "[system]\nx1 = \"x2\"\nx2 = \"-x2 - 10*sin(x1) + ({t}) - ({t})\"\n[window]\nx1 = [-7, 7]\nx2 = [-6, 6]\n"
        ),
    );
    let out = Command::new(BIN).args(["portrait", sys.to_str().expect("utf-8"), "--json"]).output().expect("run");
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    // x = k*pi for k = -2..2: five equilibria (each prints one "kind"), saddles at odd k.
    assert_eq!(text.matches("\"kind\"").count(), 5, "{text}");
    assert_eq!(text.matches("\"saddle\"").count(), 2, "{text}");
    let _ = std::fs::remove_file(sys);
}

#[test]
fn deep_nesting_is_exit_2_with_one_line() {
    let deep = format!("{}x{}", "(".repeat(3000), ")".repeat(3000));
    let t = Instant::now();
    let out =
        Command::new(BIN).args(["df", &format!("custom(expr=\"{deep}\")"), "--amplitudes", "1"]).output().expect("run");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    one_clean_line(&err);
    assert!(err.contains("nested too deeply"), "{err}");
    assert!(err.len() < 400, "a short line: {} bytes", err.len());
    assert!(t.elapsed() < Duration::from_secs(10));
}

/// Two runs writing the same figure at once leave one whole figure (the write is a rename of
/// a finished temporary file), never an interleaving of both.
#[test]
fn concurrent_plots_of_one_file_leave_a_whole_figure() {
    let dir = std::env::temp_dir().join(format!("lure-resources-{}-race", std::process::id()));
    let svg = dir.join("sim.svg");
    let svg_s = svg.to_str().expect("utf-8").to_string();
    let ex = example("example4-relay-hysteresis.toml");
    let alone = {
        let out = Command::new(BIN).args(["simulate", &ex, "--plot", &svg_s]).output().expect("run");
        assert_eq!(out.status.code(), Some(0));
        std::fs::read_to_string(&svg).expect("figure")
    };
    for _ in 0..10 {
        let spawn = || {
            Command::new(BIN).args(["simulate", &ex, "--plot", &svg_s]).stdout(Stdio::null()).spawn().expect("spawn")
        };
        let (mut a, mut b) = (spawn(), spawn());
        assert!(a.wait().expect("wait").success() && b.wait().expect("wait").success());
        assert_eq!(std::fs::read_to_string(&svg).expect("figure"), alone, "a torn figure");
    }
    // No temporary file is left behind.
    let left: Vec<_> = std::fs::read_dir(&dir).expect("dir").filter_map(Result::ok).map(|e| e.file_name()).collect();
    assert_eq!(left.len(), 1, "{left:?}");
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn a_plot_path_under_a_regular_file_names_the_file() {
    let f = temp("not-a-dir", "x");
    let target = f.join("sub");
    let out = Command::new(BIN)
        .args(["analyze", &example("example3-saturation.toml"), "--plot", target.to_str().expect("utf-8")])
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    one_clean_line(&err);
    assert!(err.contains("is a file, not a directory"), "{err}");
    let _ = std::fs::remove_file(f);
}

/// Keys nobody reads are errors, not silently ignored: `[simulation]` takes t_end, y0 and dt;
/// `[lyapunov]` takes p (lower case).
#[test]
fn unknown_keys_in_optional_tables_are_rejected() {
    let lp = temp(
        "sim-junk.toml",
        "[plant]\nnum = [12.0]\nden = [1.0, 3.0, 2.0, 0.0]\n[nonlinearity]\nkind = \"saturation\"\nbreakpoint = 1.0\n[simulation]\nt_end = 10.0\njunk = 1\n",
    );
    let out = Command::new(BIN).args(["analyze", lp.to_str().expect("utf-8")]).output().expect("run");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    one_clean_line(&err);
    assert!(err.contains("simulation.junk"), "{err}");
    let bad_value = temp(
        "sim-bad.toml",
        "[plant]\nnum = [12.0]\nden = [1.0, 3.0, 2.0, 0.0]\n[nonlinearity]\nkind = \"saturation\"\nbreakpoint = 1.0\n[simulation]\nt_end = -1.0\n",
    );
    let out = Command::new(BIN).args(["analyze", bad_value.to_str().expect("utf-8")]).output().expect("run");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("simulation.t_end"));
    for key in ["P", "q", "c"] {
        let sys = temp(
            &format!("lyap-{key}.toml"),
            &format!("[system]\nx1 = \"x2\"\nx2 = \"-x1 - x2\"\n[lyapunov]\n{key} = [[1.0, 0.0], [0.0, 1.0]]\n"),
        );
        let out = Command::new(BIN).args(["roa", sys.to_str().expect("utf-8")]).output().expect("run");
        assert_eq!(out.status.code(), Some(2), "{key}");
        let err = String::from_utf8_lossy(&out.stderr);
        one_clean_line(&err);
        assert!(err.contains(&format!("lyapunov.{key}")), "{err}");
        let _ = std::fs::remove_file(sys);
    }
    let _ = std::fs::remove_file(lp);
    let _ = std::fs::remove_file(bad_value);
}

/// The largest accepted `--trajectories` runs within a 1 GiB address space; one more is
/// refused naming the flag and the limit.
#[test]
fn portrait_at_the_trajectory_limit_fits_in_memory() {
    let ex = example("example1-pendulum.toml");
    let (code, err, secs) = sh(&format!("ulimit -v 1048576; \"$LURE\" portrait {ex} --json --trajectories 4000"));
    assert_eq!(code, 0, "{err}");
    assert!(secs < 60.0, "a hang: {secs} s");
    let (code, err, _) = sh(&format!("\"$LURE\" portrait {ex} --trajectories 4001"));
    assert_eq!(code, 2);
    one_clean_line(&err);
    assert!(err.contains("--trajectories") && err.contains("4000"), "{err}");
}

/// `simulate`'s size: at most 1e6 samples (t_end/dt) and 100 000 switches; the limits run
/// under a 1 GiB address space, beyond them the flag is named.
#[test]
fn simulate_budgets() {
    let ex3 = example("example3-saturation.toml");
    let (code, err, secs) = sh(&format!("ulimit -v 1048576; \"$LURE\" simulate {ex3} --t-end 100 --dt 1e-4 --json"));
    assert_eq!(code, 0, "{err}");
    assert!(secs < 60.0, "a hang: {secs} s");
    let (code, err, _) = sh(&format!("\"$LURE\" simulate {ex3} --t-end 100 --dt 5e-6"));
    assert_eq!(code, 2);
    one_clean_line(&err);
    assert!(err.contains("--dt") && err.contains("limit"), "{err}");
    // A tiny end time is blamed on --t-end, not on the --dt nobody gave.
    let (code, err, _) = sh(&format!("\"$LURE\" simulate {ex3} --t-end 5e-324"));
    assert_eq!(code, 2);
    assert!(err.contains("--t-end") && !err.contains("--dt"), "{err}");
    // A relay loop asked for 1e12 s is refused before simulating: its predicted cycle (period
    // 5.06 s, two switches a period) alone needs 4e11 switches (it used to run into the switch
    // budget after seconds, exit 1); the largest accepted horizon runs in seconds.
    let ex4 = example("example4-relay-hysteresis.toml");
    let (code, err, secs) = sh(&format!("ulimit -v 1048576; \"$LURE\" simulate {ex4} --t-end 1e12"));
    assert_eq!(code, 2, "{err}");
    one_clean_line(&err);
    assert!(err.contains("--t-end") && err.contains("100000"), "{err}");
    assert!(secs < 60.0, "a hang: {secs} s");
    let (code, err, secs) = sh(&format!("ulimit -v 1048576; \"$LURE\" simulate {ex4} --t-end 2.5e5 --json"));
    assert_eq!(code, 0, "{err}");
    assert!(secs < 60.0, "{secs} s");
}

/// `[simulation]` gives simulate's defaults; the command line overrides them.
#[test]
fn simulation_table_is_honoured() {
    let lp = temp(
        "sim-defaults.toml",
        "[plant]\nnum = [12.0]\nden = [1.0, 3.0, 2.0, 0.0]\n[nonlinearity]\nkind = \"saturation\"\nbreakpoint = 1.0\n[simulation]\nt_end = 7.0\ny0 = 0.3\ndt = 0.5\n",
    );
    let run = |extra: &[&str]| -> serde_json::Value {
        let out = Command::new(BIN)
            .args(["simulate", lp.to_str().expect("utf-8"), "--json"])
            .args(extra)
            .output()
            .expect("run");
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice(&out.stdout).expect("json")
    };
    let v = run(&[]);
    let t = v["t"].as_array().expect("t");
    assert_eq!(t.last().and_then(|x| x.as_f64()), Some(7.0));
    assert_eq!(v["y"][0].as_f64(), Some(0.3));
    // dt = 0.5 from the file: the samples on the grid are multiples of 0.5 (plus switches).
    assert!(t.iter().filter_map(|x| x.as_f64()).filter(|x| (x / 0.5).fract() == 0.0).count() >= 15);
    let v = run(&["--t-end", "3", "--y0", "0.2"]);
    assert_eq!(v["t"].as_array().and_then(|t| t.last()).and_then(|x| x.as_f64()), Some(3.0));
    assert_eq!(v["y"][0].as_f64(), Some(0.2));
    let _ = std::fs::remove_file(lp);
}

/// Describing functions at amplitudes whose square overflows: the saturation's N(A) tends to
/// 4S/(pi A) (closed form of the large-A limit), printed with its significant digits.
#[test]
fn describing_functions_at_huge_amplitudes() {
    for method in ["analytic", "numeric"] {
        let out = Command::new(BIN)
            .args(["df", "saturation(breakpoint=1)", "--amplitudes", "1e155", "--method", method, "--json"])
            .output()
            .expect("run");
        assert_eq!(out.status.code(), Some(0), "{method}: {}", String::from_utf8_lossy(&out.stderr));
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
        let n = v["points"][0]["n"]["re"].as_f64().expect("number");
        let want = 4.0 / (std::f64::consts::PI * 1e155);
        assert!(approx::abs_diff_eq!(n / want, 1.0, epsilon = 1e-12), "{method}: {n:e} against {want:e}");
    }
    let out =
        Command::new(BIN).args(["df", "saturation(breakpoint=1)", "--amplitudes", "1e155"]).output().expect("run");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("1.273240e-155"), "{text}");
}

/// A dead time of 1000 s (780 predicted cycles, each 780 of its periods long in the delay)
/// and of 1e5 s: bounded work; every missing exact orbit says why.
#[test]
fn long_dead_times_are_bounded() {
    let lp = temp(
        "delay-1000.toml",
        "[plant]\nnum = [5.0]\nden = [1.0, 1.0]\ndelay = 1000.0\n[nonlinearity]\nkind = \"saturation\"\nbreakpoint = 1.0\n",
    );
    let t = Instant::now();
    let out = Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v 1048576; \"{BIN}\" analyze {} --json", lp.display()))
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(t.elapsed() < Duration::from_secs(60), "a hang: {:?}", t.elapsed());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let cycles = v["limit_cycles"].as_array().expect("cycles");
    assert!(cycles.len() > 100, "{} cycles", cycles.len());
    for c in cycles {
        if c["exact"].is_null() {
            let why = c["exact_missing_reason"].as_str().unwrap_or("");
            assert!(!why.is_empty(), "a missing orbit without a reason: {c}");
        }
    }
    let lp5 = temp(
        "delay-1e5.toml",
        "[plant]\nnum = [5.0]\nden = [1.0, 1.0]\ndelay = 1e5\n[nonlinearity]\nkind = \"saturation\"\nbreakpoint = 1.0\n",
    );
    let (code, err, secs) = sh(&format!("ulimit -v 1048576; \"$LURE\" analyze {}", lp5.display()));
    assert!(code == 1 || code == 2, "{code}: {err}");
    one_clean_line(&err);
    assert!(err.contains("plant.delay") && !err.contains("max_frequency ="), "{err}");
    assert!(secs < 60.0, "a hang: {secs} s");
    let _ = std::fs::remove_file(lp);
    let _ = std::fs::remove_file(lp5);
}

/// Design tables: an out-of-range relay amplitude and a bad surface are named by their fields.
#[test]
fn design_errors_name_the_field() {
    let at =
        temp("autotune-tiny.toml", "[plant]\nnum = [1.0]\nden = [1.0, 3.0, 3.0, 1.0]\n[relay]\namplitude = 1e-162\n");
    let out = Command::new(BIN).args(["design", "autotune", at.to_str().expect("utf-8")]).output().expect("run");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    one_clean_line(&err);
    assert!(err.contains("relay.amplitude"), "{err}");
    let sl = temp(
        "sliding-bad.toml",
        "[plant]\nnum = [1.0]\nden = [1.0, 0.0, 0.0]\n[sliding]\ncoefficients = [1.0, -1.0]\namplitude = 1.0\nx0 = [1.0, 0.0]\nt_end = 10.0\n",
    );
    let out = Command::new(BIN).args(["design", "sliding", sl.to_str().expect("utf-8")]).output().expect("run");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    one_clean_line(&err);
    assert!(err.contains("sliding.coefficients"), "{err}");
    let _ = std::fs::remove_file(at);
    let _ = std::fs::remove_file(sl);
}

/// `lyap` at its largest order (200, a stable tridiagonal A) runs within a 1 GiB address space;
/// order 201 is refused naming --a and the limit.
#[test]
fn lyap_at_the_order_limit() {
    let rows = |n: usize| -> String {
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| {
                        if i == j {
                            "-2"
                        } else if i.abs_diff(j) == 1 {
                            "1"
                        } else {
                            "0"
                        }
                    })
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .collect::<Vec<_>>()
            .join(";")
    };
    let (code, err, secs) = sh(&format!("ulimit -v 1048576; \"$LURE\" lyap --a '{}' --json", rows(200)));
    assert_eq!(code, 0, "{err}");
    assert!(secs < 60.0, "a hang: {secs} s");
    let (code, err, _) = sh(&format!("\"$LURE\" lyap --a '{}'", rows(201)));
    assert_eq!(code, 2);
    one_clean_line(&err);
    assert!(err.contains("--a") && err.contains("200"), "{err}");
}

/// The design simulations' horizons: `t_end` up to 1e6 of the loop's fastest time scale runs
/// under a 1 GiB address space in seconds; beyond it the file is refused before simulating,
/// naming t_end and the limit (1e12 s used to run into the step budget after 3e6 s of
/// simulated time, and exit 1).
#[test]
fn design_horizons_are_bounded() {
    let sliding = std::fs::read_to_string(example("design-sliding.toml")).expect("example");
    let antiwindup = std::fs::read_to_string(example("design-antiwindup.toml")).expect("example");
    let autotune = std::fs::read_to_string(example("design-autotune.toml")).expect("example");
    let set = |text: &str, table: &str, value: &str| {
        let mut out = String::new();
        let mut in_table = false;
        for line in text.lines() {
            if line.trim_start().starts_with("t_end") {
                continue;
            }
            out.push_str(line);
            out.push('\n');
            if line.trim() == format!("[{table}]") {
                in_table = true;
                out.push_str(&format!("t_end = {value}\n"));
            }
        }
        assert!(in_table, "no [{table}] table");
        out
    };
    // The sliding example's fastest rate is its surface root, 1 rad/s; the anti-windup
    // example's is kp times the plant's gain 1/s, 2 rad/s; autotune's limit is 1e5 expected
    // switches (two per ultimate period of 3.1 s).
    for (name, text, table, largest) in [
        ("sliding", &sliding, "sliding", "1e6"),
        ("antiwindup", &antiwindup, "antiwindup", "5e5"),
        ("autotune", &autotune, "relay", "1.5e5"),
    ] {
        let ok = temp(&format!("{name}-largest.toml"), &set(text, table, largest));
        let (code, err, secs) = sh(&format!("ulimit -v 1048576; \"$LURE\" design {name} {} --json", ok.display()));
        assert_eq!(code, 0, "{name} at t_end = {largest}: {err}");
        assert!(secs < 20.0, "{name} at t_end = {largest}: {secs} s");
        let bad = temp(&format!("{name}-beyond.toml"), &set(text, table, "1e12"));
        let (code, err, _) = sh(&format!("ulimit -v 1048576; \"$LURE\" design {name} {}", bad.display()));
        assert_eq!(code, 2, "{name} at t_end = 1e12: {err}");
        one_clean_line(&err);
        assert!(err.contains("t_end"), "{err}");
        let _ = std::fs::remove_file(ok);
        let _ = std::fs::remove_file(bad);
    }
}

/// A stdout closed before the start (`>&-`) is exit 1 with one line, not a silent success;
/// a stdout on /dev/null (as Python's `subprocess.DEVNULL` gives) is a normal run.
#[test]
fn a_closed_stdout_is_exit_1_with_one_line() {
    if !std::path::Path::new("/proc/self/fd").is_dir() {
        return;
    }
    let ex3 = example("example3-saturation.toml");
    let (code, err, _) = sh(&format!("\"$LURE\" analyze {ex3} >&-"));
    assert_eq!(code, 1, "{err}");
    one_clean_line(&err);
    assert!(err.contains("standard output is closed"), "{err}");
    let (code, err, _) = sh(&format!("\"$LURE\" analyze {ex3} > /dev/null"));
    assert_eq!(code, 0, "{err}");
}

/// The grids and box budgets of the newer commands at their largest accepted values run under
/// a 1 GiB address space in seconds; one more is refused naming the flag and the limit.
#[test]
fn grids_and_box_budgets_at_their_limits() {
    let forced = example("forced-jump-saturation.toml");
    let branch = example("branch-problem7.toml");
    let cart = example("cart-pendulum.toml");
    for (ok, bad, flag) in [
        (
            format!("forced {forced} --amplitude 1 --frequencies 1,2,1000 --json"),
            format!("forced {forced} --amplitude 1 --frequencies 1,2,1001"),
            "--frequencies",
        ),
        (format!("branch {branch} --gain 0.5,3,100 --json"), format!("branch {branch} --gain 0.5,3,101"), "--gain"),
        // The cart-pendulum's manifolds of equilibria spend the whole budget.
        (
            format!("equilibria {cart} --max-boxes 200000 --json"),
            format!("equilibria {cart} --max-boxes 200001"),
            "--max-boxes",
        ),
    ] {
        let (code, err, secs) = sh(&format!("ulimit -v 1048576; \"$LURE\" {ok}"));
        assert_eq!(code, 0, "{ok}: {err}");
        assert!(secs < 60.0, "{ok}: {secs} s");
        let (code, err, _) = sh(&format!("ulimit -v 1048576; \"$LURE\" {bad}"));
        assert_eq!(code, 2, "{bad}: {err}");
        one_clean_line(&err);
        assert!(err.contains(flag), "{err}");
    }
}
