//! The robot TOML reader on arbitrary bytes: an error or a valid robot, never a panic.
//! The body is `harness.rs`'s `robot_toml`, which `cargo test` also replays on the corpus.
#![no_main]
use libfuzzer_sys::fuzz_target;

#[path = "../harness.rs"]
#[allow(dead_code)] // each target calls one body
mod harness;

fuzz_target!(|data: &[u8]| {
    harness::robot_toml(data);
});
