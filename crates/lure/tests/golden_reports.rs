//! The facade's reports equal the command line's recorded outputs: for every record of
//! `crates/lure-cli/tests/golden/` made from an example file, the report computed through
//! `lure::io` and the report function prints (its `Display`, or with the feature `serde` its
//! JSON) exactly the recorded standard output; a refused input gives exactly the recorded
//! message and exit status. The records were made by the `lure` binary before its reports
//! moved into this crate, so they are an independent reference.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A report's text and (with the feature) its JSON line.
fn render<R: std::fmt::Display>(
    r: &R,
    json: bool,
    to_json: impl Fn(&R) -> Option<lure::Result<String>>,
) -> lure::Result<Option<String>> {
    if json {
        to_json(r).transpose().map(|j| j.map(|s| format!("{s}\n")))
    } else {
        Ok(Some(r.to_string()))
    }
}

#[cfg(feature = "serde")]
macro_rules! json_of {
    () => {
        |r| Some(r.to_json().map(|v| v.to_string()))
    };
}
#[cfg(not(feature = "serde"))]
macro_rules! json_of {
    () => {
        |_| None
    };
}

/// The output of command `cmd` on `file`, as (exit status, stdout, stderr); `None` when the
/// JSON is asked for without the feature. `line` is the recorded command line (for `--at`).
fn facade(cmd: &str, file: &Path, json: bool, line: &str) -> Option<(i32, String, String)> {
    let run = || -> lure::Result<Option<String>> {
        match cmd {
            "plant" => render(&lure::plant(&lure::io::read_loop(file)?, None)?, json, json_of!()),
            "analyze" => render(&lure::analyze(&lure::io::read_loop(file)?)?, json, json_of!()),
            "sector" => render(&lure::absolute_stability(&lure::io::read_loop(file)?, None)?, json, json_of!()),
            "simulate" if line.contains(" --x0 ") => {
                let flag = |name: &str| line.split(&format!(" {name} ")).nth(1).map(|v| v.split(' ').next().unwrap());
                let number = |name: &str| flag(name).map(|v| v.parse::<f64>().unwrap());
                let sf = lure::io::read_any_system_for(file, "simulate")?;
                render(
                    &lure::simulate_system(&sf, flag("--x0").unwrap(), number("--t-end"), number("--dt"))?,
                    json,
                    json_of!(),
                )
            }
            "simulate" => render(&lure::simulate(&lure::io::read_loop(file)?, None, None, None)?, json, json_of!()),
            "portrait" => render(&lure::portrait(&lure::io::read_planar(file, "portrait")?, 64)?, json, json_of!()),
            "vdot" => match lure::io::read_any_system(file)? {
                lure::io::AnySystem::Planar(sf) => render(&lure::vdot(&sf, "x1^2 + x2^2")?, json, json_of!()),
                lure::io::AnySystem::States(sf) => render(&lure::vdot_states(&sf, "x1^2 + x2^2")?, json, json_of!()),
            },
            "roa" => match lure::io::read_any_system_for(file, "roa")? {
                lure::io::AnySystem::Planar(sf) => render(&lure::roa(&sf)?, json, json_of!()),
                lure::io::AnySystem::States(sf) => render(&lure::roa_states(&sf)?, json, json_of!()),
            },
            "equilibria" => render(&lure::equilibria(&lure::io::read_state_system(file)?, None)?, json, json_of!()),
            "linearise" => {
                let at = line.split(" --at ").nth(1).unwrap().split(' ').next().unwrap();
                let sf = lure::io::read_state_system(file)?;
                let (x, u) = lure::io::operating_point(at, &sf)?;
                render(&lure::linearise(&sf, &x, &u)?, json, json_of!())
            }
            "design-sliding" => render(&lure::sliding(&lure::io::read_sliding(file)?)?, json, json_of!()),
            "design-antiwindup" => render(&lure::antiwindup(&lure::io::read_antiwindup(file)?)?, json, json_of!()),
            "design-autotune" => render(&lure::autotune(&lure::io::read_autotune(file)?)?, json, json_of!()),
            "design-compensate" => render(&lure::compensate(&lure::io::read_compensate(file)?)?, json, json_of!()),
            "design-schedule" => render(&lure::schedule(&lure::io::read_schedule(file)?)?, json, json_of!()),
            // These records carry options beyond the file (amplitude, grids): the command-line
            // golden test runs them.
            "forced" | "forced-refused" | "forced-sweep" | "forced-sweep-refused" | "branch" | "branch-refused" => {
                Ok(None)
            }
            other => panic!("no command {other}"),
        }
    };
    match run() {
        Ok(Some(out)) => Some((0, out, String::new())),
        Ok(None) => None,
        Err(e) => {
            let line = e.to_string().split_whitespace().collect::<Vec<_>>().join(" ");
            Some((if e.is_input() { 2 } else { 1 }, String::new(), format!("lure: {line}\n")))
        }
    }
}

/// Splits a record into (exit status, stdout, stderr).
fn parse_record(text: &str) -> (i32, String, String) {
    let exit_line = text.lines().nth(1).unwrap();
    let code: i32 = exit_line.trim_start_matches("exit: Some(").trim_end_matches(')').parse().unwrap();
    let body = &text[text.find("--- stdout\n").unwrap() + "--- stdout\n".len()..];
    let split = body.rfind("--- stderr\n").unwrap();
    (code, body[..split].to_string(), body[split + "--- stderr\n".len()..].to_string())
}

#[test]
fn every_example_report_equals_the_recorded_output() {
    let dir = root().join("crates/lure-cli/tests/golden");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !n.starts_with("df-") && !n.starts_with("lyap-"))
        .collect();
    names.sort();
    let (mut compared, mut differ) = (0, Vec::new());
    for name in &names {
        let stem = name.trim_end_matches(".out");
        let (stem, json) = match stem.strip_suffix(".json") {
            Some(s) => (s, true),
            None => (stem, false),
        };
        let (file, cmd) = stem.split_once('.').unwrap();
        let path = PathBuf::from(format!("examples/{file}.toml"));
        // The records name the file relative to the checkout, as the messages do.
        std::env::set_current_dir(root()).unwrap();
        let text = std::fs::read_to_string(dir.join(name)).unwrap();
        let Some(got) = facade(cmd, &path, json, text.lines().next().unwrap()) else { continue };
        let want = parse_record(&text);
        compared += 1;
        if got != want {
            differ.push(format!("{name}:\n--- facade\n{got:?}\n--- recorded\n{want:?}"));
        }
    }
    assert!(compared >= 60, "only {compared} records compared");
    assert!(differ.is_empty(), "{} of {compared} differ:\n{}", differ.len(), differ.join("\n"));
}

/// The output of a recorded `df` or `lyap` command line (`line` without `$ lure `).
fn facade_inline(line: &str) -> Option<(i32, String, String)> {
    let json = line.ends_with(" --json");
    let line = line.trim_end_matches(" --json");
    let run = || -> lure::Result<Option<String>> {
        if let Some(rest) = line.strip_prefix("df ") {
            // The element may hold spaces; the options follow it.
            let (element, options) = rest.split_once(" --amplitudes ").unwrap();
            let mut words = options.split(' ');
            let amplitudes = words.next().unwrap();
            let (mut method, mut bias) = (None, None);
            while let Some(w) = words.next() {
                match w {
                    "--method" => method = words.next(),
                    "--bias" => bias = Some(words.next().unwrap().parse::<f64>().unwrap()),
                    other => panic!("option {other}"),
                }
            }
            let e = lure::io::inline_element(element)?;
            let amps = lure::io::number_list(amplitudes, "--amplitudes")?;
            render(&lure::df(&e, &amps, method, bias)?, json, json_of!())
        } else {
            let words: Vec<&str> = line.split(' ').collect();
            assert_eq!(words[..2], ["lyap", "--a"]);
            let a = lure::io::matrix(words[2], "--a")?;
            let q = match words.get(3..5) {
                Some(["--q", q]) => Some(lure::io::matrix(q, "--q")?),
                _ => None,
            };
            render(&lure::lyap(&a, q.as_ref())?, json, json_of!())
        }
    };
    match run() {
        Ok(Some(out)) => Some((0, out, String::new())),
        Ok(None) => None,
        Err(e) => Some((if e.is_input() { 2 } else { 1 }, String::new(), format!("lure: {e}\n"))),
    }
}

#[test]
fn every_inline_report_equals_the_recorded_output() {
    let dir = root().join("crates/lure-cli/tests/golden");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("df-") || n.starts_with("lyap-"))
        .collect();
    names.sort();
    let (mut compared, mut differ) = (0, Vec::new());
    for name in &names {
        let text = std::fs::read_to_string(dir.join(name)).unwrap();
        let line = text.lines().next().unwrap().strip_prefix("$ lure ").unwrap();
        let Some(got) = facade_inline(line) else { continue };
        compared += 1;
        let want = parse_record(&text);
        if got != want {
            differ.push(format!("{name}:\n--- facade\n{got:?}\n--- recorded\n{want:?}"));
        }
    }
    assert!(compared >= 10, "only {compared} records compared");
    assert!(differ.is_empty(), "{} of {compared} differ:\n{}", differ.len(), differ.join("\n"));
}

#[test]
fn example3_report_from_text_equals_the_file_report() {
    let path = root().join("examples/example3-saturation.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let from_text = lure::analyze(&lure::io::loop_text(&text, "example3").unwrap()).unwrap();
    let from_file = lure::analyze(&lure::io::read_loop(&path).unwrap()).unwrap();
    assert_eq!(from_text.to_string(), from_file.to_string());
    // The recorded report of `lure analyze examples/example3-saturation.toml`.
    let record =
        std::fs::read_to_string(root().join("crates/lure-cli/tests/golden/example3-saturation.analyze.out")).unwrap();
    assert_eq!(from_file.to_string(), parse_record(&record).1);
}

#[test]
fn refusals_name_the_field() {
    let e = lure::io::loop_text("[plant]\nnum = [1]\nden = [1, \"x\"]\n", "f.toml").unwrap_err();
    assert_eq!(e.to_string(), "plant.den[1] must be a number (got string)");
    let e = lure::io::loop_text("extra = 1\n[plant]\nnum = [1]\nden = [1, 1]\n", "f.toml").unwrap_err();
    assert_eq!(e.to_string(), "extra: unknown field (allowed: plant, nonlinearity, simulation)");
    let e = lure::io::loop_text("[plant]\nnum = [1]\nden = [1, 1]\nextra = 1\n", "f.toml").unwrap_err();
    assert_eq!(e.to_string(), "plant.extra: unknown field (allowed: num, den, zeros, poles, gain, delay)");
    let e = lure::io::loop_text("[plant]\nnum = [1]\nden = [1, 1]\n[simulation]\nt_end = -1\n", "f.toml").unwrap_err();
    assert_eq!(e.to_string(), "simulation.t_end must be a finite number > 0 (got -1)");
    let lp = lure::io::loop_text("[plant]\nnum = [1]\nden = [1, 1]\n", "f.toml").unwrap();
    let e = lure::analyze(&lp).unwrap_err();
    assert!(e.is_input());
    assert_eq!(e.to_string(), "missing [nonlinearity] table (lure analyze needs the loop's element)");
    let e = lure::io::system_text("[system]\nx1 = \"x2\"\n", "s.toml").unwrap_err();
    assert_eq!(e.to_string(), "system.x2: missing");
}
