//! Fuzz target `schur`: see `fuzz/bodies.rs`.
#![no_main]
#![allow(missing_docs)]

// The bodies file also holds the CLI-file targets, which use the binary's readers.
#[path = "../../crates/lure-cli/src/fail.rs"]
mod fail;
#[path = "../../crates/lure-cli/src/input.rs"]
#[allow(dead_code)]
mod input;
#[path = "../bodies.rs"]
#[allow(dead_code)]
mod bodies;

libfuzzer_sys::fuzz_target!(|data: &[u8]| bodies::schur(data));
