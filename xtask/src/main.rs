//! `cargo xtask regen` regenerates the committed reference tables under `docs/reference/`;
//! `cargo xtask regen --check` fails (exit 1) when any committed file differs from what the
//! generators produce now. `regen` also rewrites the insta snapshots of the text reports and
//! figure data (the snapshot tests themselves check them, with `INSTA_UPDATE=no` in CI).
//! `cargo xtask process-timings` times the `lure` binary on every example (see `process`).

mod generate;
mod process;
mod timings;

use anyhow::{bail, Context, Result};
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("."))
}

/// The files whose committed content differs from `files` (missing files count as stale).
fn stale(root: &Path, files: &[(String, String)]) -> Vec<String> {
    files
        .iter()
        .filter(|(path, content)| std::fs::read_to_string(root.join(path)).map(|c| c != *content).unwrap_or(true))
        .map(|(p, _)| p.clone())
        .collect()
}

fn main() -> Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("regen") => {
            let check = args.iter().any(|a| a == "--check");
            let root = root();
            let files = generate::all(&root)?;
            if check {
                let s = stale(&root, &files);
                if !s.is_empty() {
                    bail!("stale generated files (run `cargo xtask regen`): {}", s.join(", "));
                }
                println!("{} generated files are current", files.len());
            } else {
                for (path, content) in &files {
                    let p = root.join(path);
                    if let Some(dir) = p.parent() {
                        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
                    }
                    std::fs::write(&p, content).with_context(|| format!("writing {}", p.display()))?;
                    println!("wrote {path}");
                }
                // The insta snapshots of the text reports and of the figures' data.
                let status = std::process::Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
                    .args([
                        "test",
                        "-q",
                        "-p",
                        "lure-cli",
                        "--test",
                        "reports",
                        "-p",
                        "lure-plot",
                        "--test",
                        "snapshots",
                    ])
                    .env("INSTA_UPDATE", "always")
                    .current_dir(&root)
                    .status()
                    .context("running the snapshot tests")?;
                if !status.success() {
                    bail!("the snapshot tests failed while regenerating");
                }
                println!("regenerated the insta snapshots (crates/lure-cli/tests/snapshots, crates/lure-plot/tests/snapshots)");
            }
            Ok(())
        }
        Some("timings") => timings::run(),
        Some("process-timings") => process::run(&root(), &args[1..]),
        Some("bench") => {
            // Every criterion bench of the workspace (extra arguments go to criterion, e.g. a
            // filter: `cargo xtask bench -- lyapunov`).
            let extra: Vec<&str> = args.iter().skip(1).skip_while(|a| *a != "--").skip(1).map(String::as_str).collect();
            let mut cmd = std::process::Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
            cmd.args(["bench", "--workspace"]).current_dir(root());
            if !extra.is_empty() {
                cmd.arg("--").args(extra);
            }
            let status = cmd.status().context("running cargo bench")?;
            if !status.success() {
                bail!("cargo bench failed");
            }
            Ok(())
        }
        _ => bail!(
            "usage: cargo xtask regen [--check] | cargo xtask bench [-- FILTER] | cargo run --release -p xtask -- timings | cargo xtask process-timings [--reps N] [--no-build] [--write]"
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generated_files_are_current() {
        let root = root();
        let files = generate::all(&root).unwrap();
        let s = stale(&root, &files);
        assert!(s.is_empty(), "stale generated files, run `cargo xtask regen`: {s:?}");
    }

    #[test]
    fn check_fails_after_a_hand_edit() {
        // Regenerate into a scratch copy, edit one file by hand, and check.
        let root = root();
        let files = generate::all(&root).unwrap();
        let dir = std::env::temp_dir().join(format!("lure-xtask-check-{}", std::process::id()));
        for (p, c) in &files {
            let f = dir.join(p);
            std::fs::create_dir_all(f.parent().unwrap()).unwrap();
            std::fs::write(&f, c).unwrap();
        }
        assert!(stale(&dir, &files).is_empty());
        let (first, content) = &files[0];
        std::fs::write(dir.join(first), format!("{content}\nedited by hand\n")).unwrap();
        assert_eq!(stale(&dir, &files), vec![first.clone()]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
