//! Printing reports and writing their figures.

use crate::fail::{Failure, Outcome};
use lure::Figure;
use std::fmt::Display;
use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A report the command line prints: its text, or its JSON object on one line.
pub trait Report: Display {
    /// The JSON object.
    fn json(&self) -> lure::Result<serde_json::Value>;
}

macro_rules! report {
    ($($t:ty),*) => {$(
        impl Report for $t {
            fn json(&self) -> lure::Result<serde_json::Value> {
                self.to_json()
            }
        }
    )*};
}
report!(
    lure::PlantReport,
    lure::DfReport,
    lure::AnalyzeReport,
    lure::ForcedReport,
    lure::BranchReport,
    lure::SimulateReport,
    lure::SimulateSystemReport,
    lure::PortraitReport,
    lure::LyapReport,
    lure::VdotReport,
    lure::RoaReport,
    lure::SectorCriteriaReport,
    lure::SlidingReport,
    lure::AntiwindupReport,
    lure::AutotuneReport,
    lure::CompensateReport,
    lure::ScheduleReport,
    lure::EquilibriaReport,
    lure::LineariseReport,
    lure::VdotStatesReport,
    lure::RoaStatesReport,
    lure::KrasovskiiReport
);

/// Prints `r` on stdout: its JSON object on one line (`--json`), else its text.
///
/// The report is written through a 64 KiB buffer on the locked stdout: the line-buffered
/// `print!` issued one `write` per line (10 000 for `lure df` of 10⁴ amplitudes). A closed
/// pipe ends the program quietly, any other failure to write is exit 1 with one line, as for
/// the panic of `print!` (see `main`).
pub fn print(r: &impl Report, as_json: bool) -> Outcome<()> {
    let json = if as_json { Some(r.json()?) } else { None };
    let mut out = std::io::BufWriter::with_capacity(1 << 16, std::io::stdout().lock());
    let written = match &json {
        Some(v) => serde_json::to_writer(&mut out, v).map_err(std::io::Error::from).and_then(|()| out.write_all(b"\n")),
        None => write!(out, "{r}"),
    };
    if let Err(e) = written.and_then(|()| out.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        crate::output_failure(&e.to_string());
    }
    Ok(())
}

/// The first existing ancestor of `dir` that is not a directory, if any (`create_dir_all`
/// reports such a path as "File exists", which hides the problem).
fn blocking_file(dir: &Path) -> Option<&Path> {
    dir.ancestors().find(|a| !a.as_os_str().is_empty() && a.exists() && !a.is_dir())
}

/// Creates directory `dir` for `--plot DIR`.
pub fn create_dir(dir: &Path) -> Outcome<()> {
    if let Some(file) = blocking_file(dir) {
        return Err(Failure::input(format!(
            "--plot: cannot create {}: {} is a file, not a directory",
            dir.display(),
            file.display()
        )));
    }
    std::fs::create_dir_all(dir).map_err(|e| Failure::input(format!("--plot: cannot create {}: {e}", dir.display())))
}

/// Writes an SVG document to `path`, creating its directory.
///
/// The document goes to a temporary file beside `path` (named after this process and a
/// counter), which is then renamed over `path`: a reader, or another run writing the same
/// figure, sees the old file or the new one, never a partial one.
pub fn write(path: &Path, svg: &str) -> Outcome<()> {
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty());
    if let Some(dir) = dir {
        create_dir(dir)?;
    }
    if path.is_dir() {
        return Err(Failure::input(format!("--plot: {} is a directory, not a file", path.display())));
    }
    let cannot = |e: std::io::Error| Failure::input(format!("--plot: cannot write {}: {e}", path.display()));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "figure.svg".into());
    let tmp_name = format!(".{name}.{}.{}.tmp", std::process::id(), COUNTER.fetch_add(1, Ordering::Relaxed));
    let tmp = match dir {
        Some(d) => d.join(tmp_name),
        None => Path::new(&tmp_name).to_path_buf(),
    };
    let written = std::fs::File::create(&tmp).and_then(|mut f| {
        f.write_all(svg.as_bytes())?;
        f.sync_all()
    });
    if let Err(e) = written.and_then(|()| std::fs::rename(&tmp, path)) {
        let _ = std::fs::remove_file(&tmp);
        return Err(cannot(e));
    }
    Ok(())
}

/// `--plot DIR`: creates `DIR` and writes each figure into it under its name (nothing, not
/// even the directory, when the report has no figure).
pub fn figures(dir: Option<&Path>, figures: impl FnOnce() -> lure::Result<Vec<Figure>>) -> Outcome<()> {
    let Some(dir) = dir else { return Ok(()) };
    let figures = figures()?;
    if figures.is_empty() {
        return Ok(());
    }
    create_dir(dir)?;
    for f in figures {
        write(&dir.join(f.name), &f.svg)?;
    }
    Ok(())
}
