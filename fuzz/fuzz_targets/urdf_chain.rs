//! The URDF reader on arbitrary bytes: a typed error or a chain of unit axes, finite frames.
//! The body is `harness.rs`'s `urdf_chain`, which `cargo test` also replays on the corpus.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "../harness.rs"]
#[allow(dead_code)] // each target calls one body
mod harness;

fuzz_target!(|data: &[u8]| {
    harness::urdf_chain(data);
});
