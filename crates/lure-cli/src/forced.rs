//! `lure forced FILE --amplitude R --frequencies W1,W2[,N]`.

use crate::fail::{Failure, Outcome};
use std::path::Path;

/// Runs `lure forced`.
pub fn run(file: &Path, amplitude: &str, frequencies: &str, as_json: bool, plot: Option<&Path>) -> Outcome<()> {
    let r: f64 =
        amplitude.trim().parse().map_err(|_| Failure::input(format!("--amplitude: `{amplitude}` is not a number")))?;
    let (w1, w2, n) =
        lure::grid_option(frequencies, "--frequencies", lure::DEFAULT_FREQUENCIES, lure::MAX_FREQUENCIES)?;
    let lp = lure::io::read_loop(file)?;
    let rep = lure::forced(&lp, r, w1, w2, n)?;
    crate::output::figures(plot, || Ok(rep.figures()))?;
    crate::output::print(&rep, as_json)
}
