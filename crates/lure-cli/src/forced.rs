//! `lure forced FILE --amplitude R --frequencies W1,W2[,N] [--sweep] [--sweep-rate EPS]`.

use crate::fail::{Failure, Outcome};
use std::path::Path;

/// The simulated-sweep options of `lure forced`.
#[derive(Debug, Clone, Copy, Default)]
pub struct Sweep<'a> {
    /// `--sweep`.
    pub on: bool,
    /// `--sweep-rate`, as typed.
    pub rate: Option<&'a str>,
}

/// Runs `lure forced`.
pub fn run(
    file: &Path,
    amplitude: &str,
    frequencies: &str,
    as_json: bool,
    plot: Option<&Path>,
    sweep: Sweep<'_>,
) -> Outcome<()> {
    let r: f64 =
        amplitude.trim().parse().map_err(|_| Failure::input(format!("--amplitude: `{amplitude}` is not a number")))?;
    let (w1, w2, n) =
        lure::grid_option(frequencies, "--frequencies", lure::DEFAULT_FREQUENCIES, lure::MAX_FREQUENCIES)?;
    let rate = match sweep.rate {
        None => None,
        Some(t) => {
            let v: f64 =
                t.trim().parse().map_err(|_| Failure::input(format!("--sweep-rate: `{t}` is not a number")))?;
            if !(v.is_finite() && v > 0.0 && v <= 0.1) {
                return Err(Failure::input(format!("--sweep-rate: {v} must be in (0, 0.1]")));
            }
            Some(v)
        }
    };
    let lp = lure::io::read_loop(file)?;
    let mut rep = lure::forced(&lp, r, w1, w2, n)?;
    if sweep.on || rate.is_some() {
        rep = rep.with_sweep(rate.unwrap_or(lure::DEFAULT_SWEEP_RATE));
    }
    crate::output::figures(plot, || Ok(rep.figures()))?;
    crate::output::print(&rep, as_json)
}
