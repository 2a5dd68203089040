//! `lure roa FILE [--krasovskii]`.

use crate::fail::Outcome;
use lure::io::AnySystem;
use std::path::Path;

/// Runs `lure roa`: a planar file as before, an n-state file (n <= 4) through the
/// n-dimensional estimate; with `--krasovskii`, Krasovskii's test on either.
pub fn run(file: &Path, krasovskii: bool, as_json: bool) -> Outcome<()> {
    if krasovskii {
        return match lure::io::read_any_system_for(file, "roa")? {
            AnySystem::Planar(sf) => crate::output::print(&lure::krasovskii_planar(&sf)?, as_json),
            AnySystem::States(sf) => crate::output::print(&lure::krasovskii_states(&sf)?, as_json),
        };
    }
    match lure::io::read_any_system_for(file, "roa")? {
        AnySystem::Planar(sf) => crate::output::print(&lure::roa(&sf)?, as_json),
        AnySystem::States(sf) => crate::output::print(&lure::roa_states(&sf)?, as_json),
    }
}
