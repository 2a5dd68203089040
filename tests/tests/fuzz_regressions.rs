//! Every saved fuzz finding (`fuzz/regressions/<target>/*`) replayed through the same body as
//! the fuzz target, each under a time limit: a crash is a failure, so is a slow unit.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, dead_code, missing_docs)]

#[path = "../../fuzz/bodies.rs"]
mod bodies;

use std::time::{Duration, Instant};

fn replay(target: &str, body: fn(&[u8]), limit: Duration) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/regressions").join(target);
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let p = entry.unwrap().path();
        let data = std::fs::read(&p).unwrap();
        let t = Instant::now();
        body(&data);
        assert!(t.elapsed() < limit, "{}: {:?} (limit {limit:?})", p.display(), t.elapsed());
        n += 1;
    }
    assert!(n > 0 || target == "loop_file", "no saved findings for {target}");
}

#[test]
fn loop_file_findings() {
    replay("loop_file", bodies::loop_file, Duration::from_secs(5));
}

#[test]
fn system_file_findings() {
    // The saved unit took 2.5 s before the limit-cycle search got its switching budget (0.3 s after).
    replay("system_file", bodies::system_file, Duration::from_secs(2));
}

#[test]
fn element_inline_findings() {
    replay("element_inline", bodies::element_inline, Duration::from_secs(5));
}

#[test]
fn expression_findings() {
    replay("expression", bodies::expression, Duration::from_secs(5));
}

#[test]
fn schur_findings() {
    replay("schur", bodies::schur, Duration::from_secs(2));
}
