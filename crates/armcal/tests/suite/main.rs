//! The library's integration tests, one binary (one link instead of sixteen): each
//! module is the test file of one idea. `large_inputs.rs` stays its own binary, since
//! it counts the allocator's bytes.

mod common;

mod calibration_model;
mod compensation;
mod compliance;
mod design;
mod diagnostics;
mod fuzz_corpus;
mod identification;
mod information;
mod kinematics;
mod layers;
mod noise;
mod planar_chain;
mod realworld;
mod region_design;
mod simulation;
mod spatial;
mod study;
