//! The robot TOML reader on arbitrary bytes: an error or a valid robot of any kind,
//! never a panic.
#![no_main]
use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let p = Path::new("fuzz.toml");
    if let Ok(text) = armcal::io::decode_text(data, p) {
        if let Ok(robot) = armcal::io::parse_robot_file(&text, p) {
            assert!(robot.n() >= 1);
            if let Some(arm) = robot.planar() {
                assert!(arm.lengths().iter().all(|l| l.is_finite() && *l > 0.0));
            }
        }
    }
});
