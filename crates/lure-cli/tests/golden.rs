//! Byte-identical outputs: every `lure` command, text and JSON, on every file in `examples/`
//! (and a fixed set of inline elements and matrices), compared with the outputs recorded in
//! `tests/golden/`. A restructuring of the crates must leave every byte of every report as it
//! was; a deliberate change of a report is recorded with `LURE_BLESS=1 cargo test -p lure-cli
//! --test golden` and reviewed in the diff.
//!
//! Each recorded file holds the exit status, the standard output and the standard error of one
//! run, so refusals and their messages are protected too.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The points `lure linearise --at` is recorded at, per example file.
const LINEARISE_AT: [(&str, &str); 4] = [
    ("lorenz", "x1=0,x2=0,x3=0"),
    ("cart-pendulum", "x1=0,x2=0,x3=0,x4=0"),
    ("tank-level", "x1=1"),
    ("example1-pendulum", "x1=3.141592653589793,x2=0"),
];

/// The initial states (and horizon, sampling) `lure simulate --x0` is recorded with, per
/// system file.
const SIMULATE_X0: [(&str, &str, &str, &str); 3] = [
    ("lorenz", "1,1,1", "2", "0.25"),
    ("bang-bang-double-integrator", "1,0", "4", "0.5"),
    ("tank-level", "0.2", "40", "4"),
];

/// The command lines to record: derived from the tables each example file has.
fn cases() -> Vec<(String, Vec<String>)> {
    let mut cases = Vec::new();
    let mut files: Vec<PathBuf> = std::fs::read_dir(root().join("examples"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    for path in files {
        let text = std::fs::read_to_string(&path).unwrap();
        let stem = path.file_stem().unwrap().to_string_lossy().to_string();
        let rel = format!("examples/{stem}.toml");
        let has = |table: &str| text.lines().any(|l| l.trim() == format!("[{table}]"));
        let mut commands: Vec<Vec<&str>> = Vec::new();
        if has("schedule") {
            // A gain-scheduling design file: an n-state plant with [schedule].
            commands.push(vec!["design", "schedule"]);
        } else if has("system") {
            commands.push(vec!["portrait"]);
            commands.push(vec!["vdot", "--v", "x1^2 + x2^2"]);
            commands.push(vec!["roa"]);
            // Any number of states: the certified equilibria, and the linearisation at the
            // operating point named for the n-state examples.
            commands.push(vec!["equilibria"]);
            if let Some((_, at)) = LINEARISE_AT.iter().find(|(s, _)| *s == stem) {
                commands.push(vec!["linearise", "--at", at]);
            }
            if let Some((_, x0, t_end, dt)) = SIMULATE_X0.iter().find(|(s, ..)| *s == stem) {
                commands.push(vec!["simulate", "--x0", x0, "--t-end", t_end, "--dt", dt]);
            }
        } else if has("nonlinearity") && !has("compensate") {
            commands.push(vec!["plant"]);
            commands.push(vec!["analyze"]);
            commands.push(vec!["sector"]);
            commands.push(vec!["simulate"]);
            commands.push(vec!["design", "compensate"]);
        } else {
            for (table, method) in [
                ("sliding", "sliding"),
                ("antiwindup", "antiwindup"),
                ("controller", "antiwindup"),
                ("relay", "autotune"),
                ("compensate", "compensate"),
            ] {
                if has(table) && !commands.iter().any(|c| c[1] == method) {
                    commands.push(vec!["design", method]);
                }
            }
        }
        for command in commands {
            for json in [false, true] {
                let mut args: Vec<String> = Vec::new();
                let (head, tail) = if command[0] == "design" { (2, &command[2..]) } else { (1, &command[1..]) };
                args.extend(command[..head].iter().map(|s| s.to_string()));
                args.push(rel.clone());
                args.extend(tail.iter().map(|s| s.to_string()));
                if json {
                    args.push("--json".into());
                }
                let name = format!("{stem}.{}{}", command[..head].join("-"), if json { ".json" } else { "" });
                cases.push((name, args));
            }
        }
    }
    let elements = [
        ("saturation", "saturation(breakpoint=1, slope=2)"),
        ("deadzone", "deadzone(half_width=0.5, slope=1)"),
        ("relay", "relay(output=1)"),
        ("relay-hysteresis", "relay(output=1, hysteresis=0.2)"),
        ("relay-deadzone", "relay(output=2, deadzone=0.3)"),
        ("backlash", "backlash(gap=0.4, slope=1)"),
        ("coulomb", "coulomb(force=1, viscous=0.5)"),
        ("quantizer", "quantizer(step=0.5)"),
        ("square-law", "square_law(gain=1)"),
        ("cubic", "cubic(gain=1)"),
        ("custom", "custom(expr = \"0.75*sat((x-0.25)/0.75)+0.25\")"),
    ];
    for (name, element) in elements {
        for method in ["analytic", "numeric"] {
            for json in [false, true] {
                let mut args: Vec<String> =
                    vec!["df".into(), element.into(), "--amplitudes".into(), "0.1,0.5,1,2,10,1e3".into()];
                args.push("--method".into());
                args.push(method.into());
                if json {
                    args.push("--json".into());
                }
                cases.push((format!("df-{name}-{method}{}", if json { ".json" } else { "" }), args));
            }
        }
    }
    for json in [false, true] {
        let mut args: Vec<String> =
            vec!["df".into(), "saturation(breakpoint=1)".into(), "--amplitudes".into(), "0.5,2,4".into()];
        args.extend(["--bias".to_string(), "0.3".to_string()]);
        if json {
            args.push("--json".into());
        }
        cases.push((format!("df-saturation-bias{}", if json { ".json" } else { "" }), args));
    }
    // Forced responses and gain branches (their own example files).
    let sweeps: [(&str, &[&str]); 7] = [
        (
            "forced-jump-saturation.forced",
            &["forced", "examples/forced-jump-saturation.toml", "--amplitude", "1", "--frequencies", "0.5,5,60"],
        ),
        (
            "forced-hardening-cubic.forced",
            &["forced", "examples/forced-hardening-cubic.toml", "--amplitude", "1", "--frequencies", "0.5,4,60"],
        ),
        ("branch-problem7.branch", &["branch", "examples/branch-problem7.toml", "--gain", "0.5,3,12"]),
        (
            "forced-jump-saturation.forced-refused",
            &["forced", "examples/forced-jump-saturation.toml", "--amplitude", "1", "--frequencies", "2,1"],
        ),
        ("branch-problem7.branch-refused", &["branch", "examples/branch-problem7.toml", "--gain", "0.5,3,20000"]),
        (
            "forced-jump-saturation.forced-sweep",
            &[
                "forced",
                "examples/forced-jump-saturation.toml",
                "--amplitude",
                "1",
                "--frequencies",
                "1.4,1.8,5",
                "--sweep-rate",
                "0.001",
            ],
        ),
        (
            "forced-jump-saturation.forced-sweep-refused",
            &[
                "forced",
                "examples/forced-jump-saturation.toml",
                "--amplitude",
                "1",
                "--frequencies",
                "1.4,1.8,5",
                "--sweep-rate",
                "0.5",
            ],
        ),
    ];
    for (name, line) in sweeps {
        for json in [false, true] {
            let mut args: Vec<String> = line.iter().map(|s| s.to_string()).collect();
            if json {
                args.push("--json".into());
            }
            cases.push((format!("{name}{}", if json { ".json" } else { "" }), args));
        }
    }
    let matrices =
        [("example6", "0,1;-1,-1", None), ("stiff", "-1,1e3;0,-1e3", Some("2,0;0,1")), ("unstable", "1,0;0,-2", None)];
    for (name, a, q) in matrices {
        for json in [false, true] {
            let mut args: Vec<String> = vec!["lyap".into(), "--a".into(), a.into()];
            if let Some(q) = q {
                args.push("--q".into());
                args.push(q.into());
            }
            if json {
                args.push("--json".into());
            }
            cases.push((format!("lyap-{name}{}", if json { ".json" } else { "" }), args));
        }
    }
    cases
}

fn run(args: &[String]) -> Vec<u8> {
    let out = Command::new(env!("CARGO_BIN_EXE_lure")).args(args).current_dir(root()).output().unwrap();
    let mut record = format!("$ lure {}\nexit: {:?}\n--- stdout\n", args.join(" "), out.status.code()).into_bytes();
    record.extend_from_slice(&out.stdout);
    record.extend_from_slice(b"--- stderr\n");
    record.extend_from_slice(&out.stderr);
    record
}

#[test]
fn every_command_on_every_example_is_byte_identical() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden");
    let bless = std::env::var_os("LURE_BLESS").is_some();
    let cases = cases();
    assert!(cases.len() > 100, "only {} cases", cases.len());
    let mut differ = Vec::new();
    for (name, args) in &cases {
        let got = run(args);
        let path = dir.join(format!("{name}.out"));
        if bless {
            std::fs::write(&path, &got).unwrap();
            continue;
        }
        match std::fs::read(&path) {
            Ok(want) if want == got => {}
            Ok(_) => differ.push(format!("{name}: output differs from {}", path.display())),
            Err(_) => differ.push(format!("{name}: no recorded output at {}", path.display())),
        }
    }
    assert!(differ.is_empty(), "{} of {} outputs changed:\n{}", differ.len(), cases.len(), differ.join("\n"));
}
