//! The measurement CSV reader on arbitrary bytes, for a 2-link arm.
#![no_main]
use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let arm = armcal::PlanarArm::with_lengths(&[1.0, 2.0]).unwrap();
    let p = Path::new("fuzz-meas.csv");
    if let Ok(text) = armcal::io::decode_text(data, p) {
        if let Ok(m) = armcal::io::parse_measurements(&text, p, &arm) {
            assert_eq!(m.plan.m(), m.xy().len());
            assert!(m.xy().iter().all(|p| p[0].is_finite() && p[1].is_finite()));
        }
    }
});
