//! The URDF reader on arbitrary bytes: it either refuses with a typed error or
//! returns a chain whose axes are unit vectors and whose frames are finite.
#![no_main]
use std::path::Path;

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let p = Path::new("fuzz.urdf");
    if let Ok(text) = armcal::io::decode_text(data, p) {
        let selection = armcal::io::urdf_file::ChainSelection {
            per_metre: 1000.0,
            ..Default::default()
        };
        if let Ok(c) = armcal::io::urdf_file::read_chain(&text, p, &selection) {
            assert!(!c.chain.joints.is_empty());
            for j in &c.chain.joints {
                assert!((j.axis.norm() - 1.0).abs() < 1e-9);
                assert!(j.origin.to_homogeneous().iter().all(|v| v.is_finite()));
            }
        }
    }
});
