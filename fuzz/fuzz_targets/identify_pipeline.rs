//! The whole identify pipeline on arbitrary bytes: a robot TOML and a measurement CSV,
//! separated by a line `---`, parsed and identified by both estimators. Any outcome but
//! a panic is fine; a result must be finite.
#![no_main]
use std::path::Path;

use armcal::estimate::{identify_exact, identify_iterative, IterativeOptions};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = armcal::io::decode_text(data, Path::new("fuzz")) else { return };
    let Some((robot, meas)) = text.split_once("\n---\n") else { return };
    let Ok(arm) = armcal::io::parse_robot(robot, Path::new("fuzz.toml")) else { return };
    if arm.n() > 16 {
        return;
    }
    let Ok(data) = armcal::io::parse_measurements(meas, Path::new("fuzz.csv"), &arm) else { return };
    if let Ok(r) = identify_exact(&arm, &data) {
        assert!(r.errors.dl.iter().all(|v| v.is_finite()));
    }
    let opts = IterativeOptions { max_iterations: 20, ..IterativeOptions::default() };
    if let Ok(r) = identify_iterative(&arm, &data, &opts) {
        assert!(r.errors.dl.iter().all(|v| v.is_finite()));
    }
});
