//! Tidy checks over the source tree (in the manner of rust-analyzer's `tidy` tests): nothing a
//! caller passes in may make lure panic, so the library crates and the binary contain no
//! `unwrap()`, `expect(`, `panic!`, `unreachable!`, `todo!` or `unimplemented!` outside their
//! test modules. (Clippy's `unwrap_used`/`expect_used`/`panic` lints deny most of these at build
//! time; this test also covers the macros clippy does not, and cannot be silenced by an `allow`.)
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

const FORBIDDEN: [&str; 6] = [".unwrap()", ".expect(", "panic!(", "unreachable!(", "todo!(", "unimplemented!("];

/// The offending lines of one file: code before its `#[cfg(test)]` module, comments skipped.
fn offences(text: &str) -> Vec<(usize, String)> {
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let l = line.trim_start();
        if l.starts_with("#[cfg(test)]") {
            break;
        }
        if l.starts_with("//") {
            continue;
        }
        // Drop a trailing comment and string literals' contents would be over-strict; the
        // patterns are specific enough that a literal containing them is itself suspicious.
        let code = l.split("//").next().unwrap_or("");
        if FORBIDDEN.iter().any(|p| code.contains(p)) {
            out.push((i + 1, line.to_string()));
        }
    }
    out
}

#[test]
fn the_detector_finds_what_it_looks_for() {
    assert_eq!(offences("fn f() { x.unwrap() }").len(), 1);
    assert_eq!(offences("// x.unwrap()\nlet y = 1;").len(), 0);
    assert_eq!(offences("let a = 1;\n#[cfg(test)]\nmod tests { fn t() { x.unwrap(); } }").len(), 0);
    assert_eq!(offences("if bad { panic!(\"no\") }").len(), 1);
    assert_eq!(offences("x.unwrap_or(0.0)").len(), 0);
    let schur = Path::new(env!("CARGO_MANIFEST_DIR")).join("../crates/lure-numerics/src/schur");
    assert!(is_test_module_file(&schur.join("tests.rs")));
    assert!(!is_test_module_file(&schur.join("aed.rs")));
}

/// A `tests.rs` declared as `#[cfg(test)] mod tests;` by the `mod.rs` beside it.
fn is_test_module_file(f: &Path) -> bool {
    f.file_name().is_some_and(|n| n == "tests.rs")
        && f.parent()
            .map(|d| d.join("mod.rs"))
            .and_then(|m| std::fs::read_to_string(m).ok())
            .is_some_and(|m| m.contains("#[cfg(test)]\nmod tests;"))
}

#[test]
fn no_panicking_calls_outside_tests() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let mut files = Vec::new();
    for entry in std::fs::read_dir(root.join("crates")).unwrap() {
        let src = entry.unwrap().path().join("src");
        if src.is_dir() {
            rust_files(&src, &mut files);
        }
    }
    rust_files(&root.join("xtask/src"), &mut files);
    assert!(files.len() > 40, "found only {} source files", files.len());
    let mut report = Vec::new();
    for f in files.iter().filter(|f| !is_test_module_file(f)) {
        let text = std::fs::read_to_string(f).unwrap();
        for (line, code) in offences(&text) {
            report.push(format!("{}:{line}: {}", f.display(), code.trim()));
        }
    }
    assert!(report.is_empty(), "panicking calls outside tests:\n{}", report.join("\n"));
}
