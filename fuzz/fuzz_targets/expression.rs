//! Fuzz target `expression`: see `fuzz/bodies.rs`.
#![no_main]
#![allow(missing_docs)]

// The CLI's file readers, compiled in from the binary's own sources.
#[path = "../../crates/lure-cli/src/fail.rs"]
mod fail;
#[path = "../../crates/lure-cli/src/input.rs"]
#[allow(dead_code)]
mod input;
#[path = "../bodies.rs"]
#[allow(dead_code)]
mod bodies;

libfuzzer_sys::fuzz_target!(|data: &[u8]| bodies::expression(data));
