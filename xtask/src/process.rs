//! `cargo xtask process-timings [--reps N] [--no-build] [--write]`: whole-process timings of the
//! `lure` binary — every subcommand on every file in `examples/` (the command lines of the
//! golden test, text output), the harder loops under `bench/cases/`, `lure df` of 10⁴
//! amplitudes and the start-up alone (`lure --version`) — as medians of repeated runs, printed
//! as a Markdown table with the slowest called out. `--write` puts the table into
//! `docs/PERFORMANCE.md` between its `process-timings` markers.
//!
//! Timings vary with the machine's load, so this is not part of `regen --check`.

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

/// One command line to time.
struct Case {
    /// What is timed (the command line, shortened).
    label: String,
    args: Vec<String>,
}

/// The operating points `lure linearise --at` is timed at (those of the golden test).
const LINEARISE_AT: [(&str, &str); 4] = [
    ("lorenz", "x1=0,x2=0,x3=0"),
    ("cart-pendulum", "x1=0,x2=0,x3=0,x4=0"),
    ("tank-level", "x1=1"),
    ("example1-pendulum", "x1=3.141592653589793,x2=0"),
];

/// The commands the golden test runs on a file with these tables.
fn commands_for(text: &str, stem: &str) -> Vec<Vec<String>> {
    let has = |table: &str| text.lines().any(|l| l.trim() == format!("[{table}]"));
    let mut commands: Vec<Vec<&str>> = Vec::new();
    if has("system") {
        commands.push(vec!["portrait"]);
        commands.push(vec!["vdot", "--v", "x1^2 + x2^2"]);
        commands.push(vec!["roa"]);
        commands.push(vec!["equilibria"]);
        if let Some((_, at)) = LINEARISE_AT.iter().find(|(s, _)| *s == stem) {
            commands.push(vec!["linearise", "--at", at]);
        }
    } else if has("nonlinearity") && !has("compensate") {
        for c in ["plant", "analyze", "sector", "simulate"] {
            commands.push(vec![c]);
        }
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
    commands.into_iter().map(|c| c.into_iter().map(String::from).collect()).collect()
}

/// The command lines on every `.toml` file of `dir` (relative to the project root).
fn file_cases(root: &Path, dir: &str) -> Result<Vec<Case>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root.join(dir))
        .with_context(|| format!("reading {dir}"))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    let mut cases = Vec::new();
    for path in files {
        let text = std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
        let stem = path.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
        let rel = format!("{dir}/{stem}.toml");
        for command in commands_for(&text, &stem) {
            let head = if command[0] == "design" { 2 } else { 1 };
            let mut args: Vec<String> = command[..head].to_vec();
            args.push(rel.clone());
            args.extend(command[head..].iter().cloned());
            cases.push(Case { label: args.join(" "), args });
        }
    }
    Ok(cases)
}

/// Every case, in table order.
fn cases(root: &Path) -> Result<Vec<Case>> {
    let mut cases = vec![Case { label: "--version (start-up alone)".into(), args: vec!["--version".into()] }];
    cases.extend(file_cases(root, "examples")?);
    let sweeps: [&[&str]; 3] = [
        &["forced", "examples/forced-jump-saturation.toml", "--amplitude", "1", "--frequencies", "0.5,5,60"],
        &["forced", "examples/forced-hardening-cubic.toml", "--amplitude", "1", "--frequencies", "0.5,4,60"],
        &["branch", "examples/branch-problem7.toml", "--gain", "0.5,3,12"],
    ];
    for s in sweeps {
        let args: Vec<String> = s.iter().map(|a| a.to_string()).collect();
        cases.push(Case { label: args.join(" "), args });
    }
    for (name, a) in [("example6", "0,1;-1,-1"), ("stiff", "-1,1e3;0,-1e3")] {
        cases.push(Case { label: format!("lyap --a {a} ({name})"), args: vec!["lyap".into(), "--a".into(), a.into()] });
    }
    // 10^4 amplitudes in [1, 10], six decimals each (90 kB: one argument may hold 128 kB).
    let amps: Vec<String> = (0..10_000).map(|k| format!("{:.6}", 1.0 + 9.0 * k as f64 / 9_999.0)).collect();
    for method in ["numeric", "analytic"] {
        cases.push(Case {
            label: format!("df saturation(breakpoint=1) --amplitudes (10^4 in [1, 10]) --method {method}"),
            args: vec![
                "df".into(),
                "saturation(breakpoint=1)".into(),
                "--amplitudes".into(),
                amps.join(","),
                "--method".into(),
                method.into(),
            ],
        });
    }
    cases.extend(file_cases(root, "bench/cases")?);
    Ok(cases)
}

/// User plus system CPU time of the waited-for children of this process, in seconds (Linux:
/// fields 16 and 17 of `/proc/self/stat`, in clock ticks of 1/100 s); `None` elsewhere.
fn children_cpu() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The command name (field 2) may hold spaces: count from the closing parenthesis.
    let rest = &stat[stat.rfind(')')? + 2..];
    let fields: Vec<&str> = rest.split_whitespace().collect();
    // rest[0] is field 3; cutime and cstime are fields 16 and 17.
    let cu: f64 = fields.get(13)?.parse().ok()?;
    let cs: f64 = fields.get(14)?.parse().ok()?;
    Some((cu + cs) / 100.0)
}

/// Median wall time of `reps` runs and the mean CPU time per run (children's clock ticks).
fn time_case(bin: &Path, root: &Path, case: &Case, reps: usize) -> Result<(f64, Option<f64>, i32)> {
    let mut walls = Vec::with_capacity(reps);
    let cpu0 = children_cpu();
    let mut code = 0;
    for _ in 0..reps {
        let t = Instant::now();
        let status = Command::new(bin)
            .args(&case.args)
            .current_dir(root)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .with_context(|| format!("running {}", bin.display()))?;
        walls.push(t.elapsed().as_secs_f64());
        code = status.code().unwrap_or(-1);
    }
    let cpu = match (cpu0, children_cpu()) {
        (Some(a), Some(b)) => Some((b - a) / reps as f64),
        _ => None,
    };
    walls.sort_by(f64::total_cmp);
    Ok((walls[walls.len() / 2], cpu, code))
}

fn ms(t: f64) -> String {
    if t < 0.01 {
        format!("{:.1} ms", t * 1e3)
    } else if t < 1.0 {
        format!("{:.0} ms", t * 1e3)
    } else {
        format!("{t:.2} s")
    }
}

const BEGIN: &str = "<!-- process-timings:begin (cargo xtask process-timings --write) -->";
const END: &str = "<!-- process-timings:end -->";

/// Runs the command (module docs).
pub fn run(root: &Path, args: &[String]) -> Result<()> {
    let mut reps = 5usize;
    if let Some(i) = args.iter().position(|a| a == "--reps") {
        reps = args.get(i + 1).and_then(|v| v.parse().ok()).filter(|&r| r >= 1).context("--reps needs a count >= 1")?;
    }
    let write = args.iter().any(|a| a == "--write");
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    if !args.iter().any(|a| a == "--no-build") {
        let status = Command::new(&cargo)
            .args(["build", "--release", "-q", "-p", "lure-cli"])
            .current_dir(root)
            .status()
            .context("building the release binary")?;
        if !status.success() {
            bail!("cargo build --release -p lure-cli failed");
        }
    }
    let target = std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root.join("target"));
    let target = if target.is_absolute() { target } else { root.join(target) };
    let bin = target.join("release").join("lure");
    if !bin.exists() {
        bail!("no binary at {}", bin.display());
    }
    let cases = cases(root)?;
    let load = std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|l| l.split_whitespace().next().map(String::from))
        .unwrap_or_else(|| "unknown".into());
    let mut rows = Vec::new();
    for case in &cases {
        // A first run warms the file cache and tells how many repetitions fit.
        let (first, _, _) = time_case(&bin, root, case, 1)?;
        // Short runs are repeated more (up to 50 times, about 0.3 s in all): the CPU time comes
        // in clock ticks of 10 ms.
        let n =
            if first > 2.0 { reps.min(3) } else { ((0.3 / first.max(1e-4)).ceil() as usize).clamp(reps, 50.max(reps)) };
        let (wall, cpu, code) = time_case(&bin, root, case, n)?;
        eprintln!("{:>10}  {}", ms(wall), case.label.chars().take(100).collect::<String>());
        rows.push((case, wall, cpu, code, n));
    }
    let mut out = String::new();
    out.push_str(&format!(
        "Whole-process times of `target/release/lure` (stdout to /dev/null), median wall time of at least {reps} runs (up to 50 for short ones, 3 above 2 s) and the mean CPU time (user + system, all threads) per run; {} command lines; load average {} at the start (the machine's other work slows the wall time, not the CPU time).\n\n",
        rows.len(),
        load
    ));
    out.push_str("| command | wall (median) | CPU (mean) | runs | exit |\n|---|---|---|---|---|\n");
    for (case, wall, cpu, code, n) in &rows {
        let label = if case.label.chars().count() > 110 {
            format!("{}…", case.label.chars().take(110).collect::<String>())
        } else {
            case.label.clone()
        };
        out.push_str(&format!(
            "| `{}` | {} | {} | {} | {} |\n",
            label.replace('|', "\\|"),
            ms(*wall),
            cpu.map_or("–".into(), ms),
            n,
            code
        ));
    }
    // Called out by CPU time where it is known (the wall time includes the machine's load).
    let key = |r: &(&Case, f64, Option<f64>, i32, usize)| r.2.unwrap_or(r.1);
    let mut slow: Vec<_> = rows.iter().filter(|r| key(r) > 0.2).collect();
    slow.sort_by(|a, b| key(b).total_cmp(&key(a)));
    out.push('\n');
    if slow.is_empty() {
        out.push_str("Every command line takes at most 0.2 s of CPU.\n");
    } else {
        out.push_str("Above 0.2 s of CPU (slowest first): ");
        out.push_str(&slow.iter().map(|r| format!("`{}` {}", r.0.label, ms(key(r)))).collect::<Vec<_>>().join("; "));
        out.push_str(".\n");
    }
    print!("{out}");
    if write {
        let path = root.join("docs/PERFORMANCE.md");
        let doc = std::fs::read_to_string(&path).context("reading docs/PERFORMANCE.md")?;
        let (Some(a), Some(b)) = (doc.find(BEGIN), doc.find(END)) else {
            bail!("docs/PERFORMANCE.md has no process-timings markers");
        };
        let new = format!("{}{BEGIN}\n{out}{}", &doc[..a], &doc[b..]);
        std::fs::write(&path, new).context("writing docs/PERFORMANCE.md")?;
        eprintln!("wrote the table into docs/PERFORMANCE.md");
    }
    Ok(())
}
