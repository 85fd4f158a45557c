//! The robot TOML reader on arbitrary bytes: an error or a valid arm, never a panic.
#![no_main]
use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let p = Path::new("fuzz.toml");
    if let Ok(text) = armcal::io::decode_text(data, p) {
        if let Ok(arm) = armcal::io::parse_robot(&text, p) {
            assert!(arm.n() >= 1 && arm.lengths().iter().all(|l| l.is_finite() && *l > 0.0));
        }
    }
});
