//! Whether standard output was closed when the process started.
//!
//! Rust's runtime replaces a closed standard descriptor by `/dev/null` before `main` runs (so
//! that a later `open` cannot take descriptor 1 by accident), which makes `lure … >&-` write its
//! report nowhere and exit 0. A function in the executable's `.init_array`, which the loader runs
//! before the runtime's start-up code, looks at descriptor 1 first and records whether it was
//! open. On Linux it asks `/proc/self/fd/1`; where `/proc` is not mounted, or on other systems,
//! nothing is recorded and a closed stdout behaves as `/dev/null`.

use std::sync::atomic::{AtomicBool, Ordering};

static CLOSED: AtomicBool = AtomicBool::new(false);

/// True when descriptor 1 was not open as the process started.
pub fn closed_at_start() -> bool {
    CLOSED.load(Ordering::Relaxed)
}

#[cfg(target_os = "linux")]
extern "C" fn record() {
    let fds = std::path::Path::new("/proc/self/fd");
    if fds.is_dir() && std::fs::symlink_metadata(fds.join("1")).is_err() {
        CLOSED.store(true, Ordering::Relaxed);
    }
}

// The only unsafe attribute of the workspace: placing a function pointer in `.init_array`.
#[cfg(target_os = "linux")]
#[allow(unsafe_code)]
#[used]
#[link_section = ".init_array"]
static RECORD: extern "C" fn() = record;
