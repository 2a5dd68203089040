//! `lure simulate FILE` (a loop file) and `lure simulate SYSTEM --x0 X1,...` (a system file).

use crate::fail::Outcome;
use std::path::Path;

/// Runs `lure simulate`. For a loop file, options not given come from the file's
/// `[simulation]` table, then from the defaults; a system file needs `--x0`.
pub fn run(
    file: &Path,
    t_end: Option<f64>,
    y0: Option<f64>,
    x0: Option<&str>,
    dt: Option<f64>,
    as_json: bool,
    plot: Option<&Path>,
) -> Outcome<()> {
    if let Some(x0) = x0 {
        let sf = match lure::io::read_any_system_for(file, "simulate") {
            Ok(sf) => sf,
            Err(e) => {
                if lure::io::read_loop(file).is_ok() {
                    return Err(lure::Error::Input(
                        "--x0 is for system files ([system] x1 ... xn); a loop file takes --y0".into(),
                    )
                    .into());
                }
                return Err(e.into());
            }
        };
        if y0.is_some() {
            return Err(lure::Error::Input("--y0 is for loop files; a system file takes --x0 only".into()).into());
        }
        let r = lure::simulate_system(&sf, x0, t_end, dt)?;
        if let Some(path) = plot {
            crate::output::write(path, &r.figure().svg)?;
        }
        return crate::output::print(&r, as_json);
    }
    let lp = match lure::io::read_loop(file) {
        Ok(lp) => lp,
        Err(e) => {
            if let Ok(sf) = lure::io::read_any_system_for(file, "simulate") {
                let n = match &sf {
                    lure::io::AnySystem::States(f) => f.states(),
                    lure::io::AnySystem::Planar(_) => 2,
                };
                return Err(lure::Error::Input(format!(
                    "--x0: a system file needs the initial state, one value per state (x1 ... x{n}), e.g. --x0 {}",
                    vec!["1"; n].join(",")
                ))
                .into());
            }
            return Err(e.into());
        }
    };
    let r = lure::simulate(&lp, t_end, y0, dt)?;
    if let Some(path) = plot {
        crate::output::write(path, &r.figure().svg)?;
    }
    crate::output::print(&r, as_json)
}
