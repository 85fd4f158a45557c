//! The plan CSV reader on arbitrary bytes, for a 3-link arm with joint limits.
//! The body is `harness.rs`'s `plan_csv`, which `cargo test` also replays on the corpus.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "../harness.rs"]
#[allow(dead_code)] // each target calls one body
mod harness;

fuzz_target!(|data: &[u8]| {
    harness::plan_csv(data);
});
