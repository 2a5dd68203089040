//! Fuzz target `expression`: see `fuzz/bodies.rs`.
#![no_main]
#![allow(missing_docs)]

#[path = "../bodies.rs"]
#[allow(dead_code)]
mod bodies;

libfuzzer_sys::fuzz_target!(|data: &[u8]| bodies::expression(data));
