//! The spatial robot file over the examples' UR5 URDF (harness.rs's `spatial_robot`).
//! The body is `harness.rs`'s, which `cargo test` also replays on the corpus.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "../harness.rs"]
#[allow(dead_code)] // each target calls one body
mod harness;

fuzz_target!(|data: &[u8]| {
    harness::spatial_robot(data);
});
