//! The fuzz targets' bodies: each takes arbitrary bytes and panics only on a bug (a
//! panic in armcal, or a result that breaks what the reader promises). The fuzz
//! targets in `fuzz_targets/` call them under libFuzzer; the library's test
//! `tests/fuzz_corpus.rs` replays every saved input of `corpus/` through them, so that
//! a regression found once is checked by `cargo test` on every change. Each returns
//! whether the input went all the way through (read, and identified), which the replay
//! counts: a corpus none of whose inputs does would test nothing.

use std::path::Path;

use armcal::commands::{identify, IdentifyRequest};
use armcal::estimate::{IterativeOptions, Method};
use armcal::{PlanarArm, PlanarArmSpec, Robot};

/// The robot TOML reader: an error or a valid robot of any kind.
pub fn robot_toml(data: &[u8]) -> bool {
    let p = Path::new("fuzz.toml");
    let Ok(text) = armcal::io::decode_text(data, p) else {
        return false;
    };
    // A spatial robot file names a URDF to read: the fuzzer must not open files.
    if text.contains("urdf") {
        return false;
    }
    if let Ok(robot) = armcal::io::parse_robot_file(&text, p) {
        assert!(robot.n() >= 1);
        if let Some(arm) = robot.planar() {
            assert!(arm.lengths().iter().all(|l| l.is_finite() && *l > 0.0));
        }
        return true;
    }
    false
}

/// The errors TOML reader, for a 4-link arm.
pub fn errors_toml(data: &[u8]) -> bool {
    let arm = PlanarArm::with_lengths(&[260.0, 180.0, 120.0, 100.0]).expect("a valid arm");
    let p = Path::new("fuzz-errors.toml");
    let Ok(text) = armcal::io::decode_text(data, p) else {
        return false;
    };
    if let Ok(e) = armcal::io::parse_errors(&text, p, &arm) {
        assert_eq!(e.dl.len(), 4);
        assert!(e.dq.iter().all(|v| v.is_finite()));
        return true;
    }
    false
}

/// The plan CSV reader, for a 3-link arm with joint limits: a plan it returns is
/// within them.
pub fn plan_csv(data: &[u8]) -> bool {
    let arm = PlanarArm::new(PlanarArmSpec {
        lengths: vec![1.0, 2.0, 3.0],
        joint_min: Some(vec![-3.0, -1.5, -1.5]),
        joint_max: Some(vec![3.0, 1.5, 1.5]),
        ..PlanarArmSpec::default()
    })
    .expect("a valid arm");
    let p = Path::new("fuzz-plan.csv");
    let Ok(text) = armcal::io::decode_text(data, p) else {
        return false;
    };
    if let Ok(plan) = armcal::io::parse_plan(&text, p, &arm) {
        assert!(plan.check(&arm).is_ok());
        let _ = armcal::information::Information::new(&arm, &plan).identifiability();
        return true;
    }
    false
}

/// The measurement CSV reader, for a 2-link arm: one finite point per pose.
pub fn measurements_csv(data: &[u8]) -> bool {
    let arm = PlanarArm::with_lengths(&[1.0, 2.0]).expect("a valid arm");
    let p = Path::new("fuzz-meas.csv");
    let Ok(text) = armcal::io::decode_text(data, p) else {
        return false;
    };
    if let Ok(m) = armcal::io::parse_measurements(&text, p, &arm) {
        assert_eq!(m.plan.m(), m.xy().len());
        assert!(m.xy().iter().all(|p| p[0].is_finite() && p[1].is_finite()));
        return true;
    }
    false
}

/// The whole identify command: a robot TOML and a measurement CSV separated by a line
/// `---`, identified by the command every robot goes through, with the default
/// estimator and with Gauss–Newton. Any outcome but a panic is fine; a result is finite.
pub fn identify_pipeline(data: &[u8]) -> bool {
    let Ok(text) = armcal::io::decode_text(data, Path::new("fuzz")) else {
        return false;
    };
    let Some((robot, meas)) = text.split_once("\n---\n") else {
        return false;
    };
    let Ok(arm) = armcal::io::parse_robot(robot, Path::new("fuzz.toml")) else {
        return false;
    };
    if arm.n() > 16 {
        return false;
    }
    let robot = Robot::from_arm(arm);
    let Ok(data) = armcal::io::parse_robot_measurements(meas, Path::new("fuzz.csv"), &robot) else {
        return false;
    };
    let requests = [
        IdentifyRequest::default(),
        IdentifyRequest {
            method: Some(Method::Iterative),
            iterative: IterativeOptions {
                max_iterations: 20,
                ..IterativeOptions::default()
            },
            ..IdentifyRequest::default()
        },
    ];
    let mut identified = false;
    for request in &requests {
        if let Ok(r) = identify(&robot, &data, request) {
            assert!(r.params.iter().all(|v| v.is_finite()));
            assert!(r.summary.rms_residual.is_finite());
            identified = true;
        }
    }
    identified
}

/// The URDF reader: a typed error, or a chain whose axes are unit vectors and whose
/// frames are finite.
pub fn urdf_chain(data: &[u8]) -> bool {
    let p = Path::new("fuzz.urdf");
    let Ok(text) = armcal::io::decode_text(data, p) else {
        return false;
    };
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
        return true;
    }
    false
}
