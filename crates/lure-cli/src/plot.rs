//! Writing figures.

use crate::fail::{Failure, Outcome};
use std::path::Path;

/// Writes an SVG document to `path`, creating its directory.
pub fn write(path: &Path, svg: &str) -> Outcome<()> {
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir)
                .map_err(|e| Failure::input(format!("--plot: cannot create {}: {e}", dir.display())))?;
        }
    }
    std::fs::write(path, svg).map_err(|e| Failure::input(format!("--plot: cannot write {}: {e}", path.display())))
}

/// Creates directory `dir` for `--plot DIR`.
pub fn dir(dir: &Path) -> Outcome<()> {
    std::fs::create_dir_all(dir).map_err(|e| Failure::input(format!("--plot: cannot create {}: {e}", dir.display())))
}
