//! Every saved fuzz finding (`fuzz/regressions/<target>/*`) replayed through the same body as
//! the fuzz target, each under a time limit: a crash is a failure, so is a slow unit.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, dead_code, missing_docs)]

#[path = "../../fuzz/api.rs"]
mod api;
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
    assert!(n > 0 || target == "loop_file" || target.starts_with("api_"), "no saved findings for {target}");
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

/// The API targets' findings (and, for targets without any, nothing to replay: the directory
/// may be absent).
fn replay_api(target: &str, body: fn(&[u8])) {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../fuzz/regressions").join(target);
    if dir.is_dir() {
        replay(target, body, Duration::from_secs(10));
    }
}

#[test]
fn api_findings() {
    type Body = fn(&[u8]);
    let targets: [(&str, Body); 15] = [
        ("api_lti", api::api_lti),
        ("api_nonlinearities", api::api_nonlinearities),
        ("api_descfn", api::api_descfn),
        ("api_sector", api::api_sector),
        ("api_lyapunov", api::api_lyapunov),
        ("api_phaseplane", api::api_phaseplane),
        ("api_design", api::api_design),
        ("api_plot", api::api_plot),
        ("api_interval", api::api_interval),
        ("api_sim", api::api_sim),
        ("api_orbit", api::api_orbit),
        ("api_numerics", api::api_numerics),
        ("api_continuation", api::api_continuation),
        ("api_system", api::api_system),
        ("api_ode", api::api_ode),
    ];
    for (name, body) in targets {
        replay_api(name, body);
    }
}
