//! `lure design schedule` through the binary: the example's margin over the best fixed gains
//! (SciPy values), the figures, and every refusal exit 2 with one line naming the field.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use approx::assert_relative_eq;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn lure(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lure")).args(args).current_dir(root()).output().unwrap()
}

const EXAMPLE: &str = "examples/design-schedule-tank.toml";

#[test]
fn the_example_schedule_beats_the_best_fixed_gains() {
    let out = lure(&["design", "schedule", EXAMPLE, "--json"]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    // SciPy (solve_ivp DOP853, rtol 1e-13, atol 1e-14, max_step 0.01) on the tank with these
    // PI loops: IAE 8.98467583783 scheduled; the least fixed-gain IAE 9.34085153577, with the
    // gains of h = 2 m. Scheduling lowers the IAE by 3.81 %: a fixed PI zero cancels the local
    // pole at one level only, and elsewhere leaves a slow pole whose tail the scheduled loop
    // does not have.
    assert_relative_eq!(v["scheduled"]["iae"].as_f64().unwrap(), 8.98467583783, max_relative = 1e-8);
    assert_relative_eq!(v["best_fixed"]["iae"].as_f64().unwrap(), 9.34085153577, max_relative = 1e-8);
    assert_eq!(v["best_fixed"]["sigma"].as_f64().unwrap(), 2.0);
    let gain = v["iae_improvement"].as_f64().unwrap();
    assert_relative_eq!(gain, 1.0 - 8.98467583783 / 9.34085153577, max_relative = 1e-6);
    assert!(gain > 0.038, "measured {gain}");
    assert_eq!(v["points"].as_array().unwrap().len(), 10);
    assert_eq!(v["scheduled_on"], "measured output y1, clamped to the range");
    assert!(v["warning"].as_str().unwrap().starts_with("no global guarantee"));
    // A set-point step across the whole range is not slow: the verdict says so.
    assert_eq!(v["slow_variation"]["verdict"], "fast");
    let text = String::from_utf8(lure(&["design", "schedule", EXAMPLE]).stdout).unwrap();
    assert!(text.contains("gain scheduling lowers the IAE by 3.81 %"), "{text}");
    assert!(text.ends_with(
        "no global guarantee: the design is checked only by linearisation at frozen operating points and by this simulation\n"
    ));
    let dir = std::env::temp_dir().join(format!("lure-schedule-plot-{}", std::process::id()));
    let out = lure(&["design", "schedule", EXAMPLE, "--plot", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0));
    for name in ["schedule.svg", "schedule-poles.svg"] {
        let svg = std::fs::read_to_string(dir.join(name)).unwrap();
        assert!(svg.starts_with("<svg") || svg.starts_with("<?xml"), "{name}");
    }
}

/// The example edited by `edit`, as a temporary file.
fn edited(name: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let text = std::fs::read_to_string(root().join(EXAMPLE)).unwrap();
    let dir = std::env::temp_dir().join(format!("lure-schedule-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, edit(text)).unwrap();
    p
}

/// An edit of the example's text.
type Edit = Box<dyn Fn(String) -> String>;

#[test]
fn bad_schedule_files_are_refused_naming_the_field() {
    let cases: Vec<(&str, Edit, &str)> = vec![
        (
            "no-point",
            Box::new(|t| t.replace("range = [0.5, 5.0]", "range = [-1.0, 5.0]")),
            "schedule: range: no equilibrium with y1 = -1 in the window",
        ),
        (
            "method",
            Box::new(|t| t.replace("method = \"pi\"", "method = \"lqr\"")),
            "schedule.method: `lqr` is not \"pi\" or \"state_feedback\"",
        ),
        ("nan", Box::new(|t| t.replace("bandwidth = 0.5", "bandwidth = nan")), "schedule.bandwidth is not finite"),
        (
            "inf-range",
            Box::new(|t| t.replace("range = [0.5, 5.0]", "range = [0.5, inf]")),
            "schedule.range is not finite",
        ),
        (
            "too-many",
            Box::new(|t| t.replace("points = 10", "points = 101")),
            "schedule.points must be an integer from 2 to 100",
        ),
        (
            "one-point",
            Box::new(|t| t.replace("points = 10", "points = 1")),
            "schedule.points must be an integer from 2 to 100",
        ),
        (
            "poles-for-pi",
            Box::new(|t| t.replace("bandwidth = 0.5", "bandwidth = 0.5\npoles = [-1.0, -2.0]")),
            "schedule.poles: is not a parameter of method pi",
        ),
        (
            "negative-bandwidth",
            Box::new(|t| t.replace("bandwidth = 0.5", "bandwidth = -0.5")),
            "schedule: bandwidth must be a finite number > 0",
        ),
        ("to-outside", Box::new(|t| t.replace("to = 5.0", "to = 7.0")), "schedule: to must be inside the range"),
        ("actuator", Box::new(|t| t.replace("min = 0.0", "min = 0.0\nmax = -1.0")), "actuator: needs min < max"),
        ("no-schedule", Box::new(|t| t[..t.find("[schedule]").unwrap()].to_string()), "schedule"),
        ("unknown-key", Box::new(|t| t.replace("t_end = 60.0", "t_end = 60.0\nspeed = 1")), "schedule.speed"),
        (
            "sf-poles",
            Box::new(|t| t.replace("method = \"pi\"\nbandwidth = 0.5", "method = \"state_feedback\"\npoles = [-1.0]")),
            "schedule: poles has 1 entries but 2 are needed",
        ),
    ];
    for (name, edit, needle) in cases {
        let p = edited(name, edit);
        let out = lure(&["design", "schedule", p.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(needle), "{name}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{name}: {err}");
    }
}
