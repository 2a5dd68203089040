//! `lure lyap --a ROWS [--q ROWS]`.

use crate::fail::Outcome;

/// Runs `lure lyap`.
pub fn run(a: &str, q: Option<&str>, as_json: bool) -> Outcome<()> {
    let a = lure::io::matrix(a, "--a")?;
    lure::check_order(&a)?;
    let q = q.map(|q| lure::io::matrix(q, "--q")).transpose()?;
    let r = lure::lyap(&a, q.as_ref())?;
    crate::output::print(&r, as_json)
}
