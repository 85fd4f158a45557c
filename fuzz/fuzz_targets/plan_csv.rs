//! The plan CSV reader on arbitrary bytes, for a 3-link arm with joint limits.
#![no_main]
use std::path::Path;

use armcal::{PlanarArm, PlanarArmSpec};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let arm = PlanarArm::new(PlanarArmSpec {
        lengths: vec![1.0, 2.0, 3.0],
        joint_min: Some(vec![-3.0, -1.5, -1.5]),
        joint_max: Some(vec![3.0, 1.5, 1.5]),
        ..PlanarArmSpec::default()
    })
    .unwrap();
    let p = Path::new("fuzz-plan.csv");
    if let Ok(text) = armcal::io::decode_text(data, p) {
        if let Ok(plan) = armcal::io::parse_plan(&text, p, &arm) {
            assert!(plan.check(&arm).is_ok());
            let _ = armcal::information::Information::new(&arm, &plan).identifiability();
        }
    }
});
