//! The command-line tool's integration tests, one binary (one link instead of ten):
//! each module is the test file of one idea.

mod bad_inputs;
mod cli;
mod honest_outputs;
mod key_parity;
mod pictures;
mod realworld_cli;
mod robustness;
mod safe_outputs;
mod spatial_cli;
mod study_cli;
