//! The errors TOML reader on arbitrary bytes, for a 4-link arm.
#![no_main]
use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let arm = armcal::PlanarArm::with_lengths(&[260.0, 180.0, 120.0, 100.0]).unwrap();
    let p = Path::new("fuzz-errors.toml");
    if let Ok(text) = armcal::io::decode_text(data, p) {
        if let Ok(e) = armcal::io::parse_errors(&text, p, &arm) {
            assert_eq!(e.dl.len(), 4);
            assert!(e.dq.iter().all(|v| v.is_finite()));
        }
    }
});
