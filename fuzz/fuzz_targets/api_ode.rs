//! Fuzz target `api_ode`: see `fuzz/api.rs`.
#![no_main]
#![allow(missing_docs)]

#[path = "../api.rs"]
#[allow(dead_code)]
mod api;

libfuzzer_sys::fuzz_target!(|data: &[u8]| api::api_ode(data));
