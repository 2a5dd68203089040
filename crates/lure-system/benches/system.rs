//! Benchmarks: certified equilibria of a 4-state polynomial system, linearisation of 10 states.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
fn main() {}
