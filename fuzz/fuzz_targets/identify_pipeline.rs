//! The identify command on arbitrary bytes (a robot TOML, `---`, a measurement CSV).
//! The body is `harness.rs`'s `identify_pipeline`, which `cargo test` also replays on the corpus.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "../harness.rs"]
#[allow(dead_code)] // each target calls one body
mod harness;

fuzz_target!(|data: &[u8]| {
    harness::identify_pipeline(data);
});
