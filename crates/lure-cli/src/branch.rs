//! `lure branch FILE --gain K1,K2[,N]`.

use crate::fail::Outcome;
use std::path::Path;

/// Runs `lure branch`.
pub fn run(file: &Path, gain: &str, as_json: bool, plot: Option<&Path>) -> Outcome<()> {
    let (k1, k2, n) = lure::grid_option(gain, "--gain", lure::DEFAULT_GAINS, lure::MAX_GAINS)?;
    let lp = lure::io::read_loop(file)?;
    let rep = lure::branch(&lp, k1, k2, n)?;
    crate::output::figures(plot, || Ok(rep.figures()))?;
    crate::output::print(&rep, as_json)
}
