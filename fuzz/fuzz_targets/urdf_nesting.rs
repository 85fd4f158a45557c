//! The URDF reader under nesting and size mutations (harness.rs's `urdf_nesting`).
//! The body is `harness.rs`'s, which `cargo test` also replays on the corpus.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "../harness.rs"]
#[allow(dead_code)] // each target calls one body
mod harness;

fuzz_target!(|data: &[u8]| {
    harness::urdf_nesting(data);
});
