//! `lure design METHOD FILE`: one file per method.

pub mod antiwindup;
pub mod autotune;
pub mod compensate;
pub mod schedule;
pub mod sliding;
