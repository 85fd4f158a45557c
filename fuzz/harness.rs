//! The fuzz targets' bodies: each takes arbitrary bytes and panics only on a bug (a
//! panic in armcal, or a result that breaks what the reader promises). The fuzz
//! targets in `fuzz_targets/` call them under libFuzzer; the library's test
//! `crates/armcal/tests/suite/fuzz_corpus.rs` replays every saved input of `corpus/` through them, so that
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

/// The URDF reader under nesting and size mutations: the first bytes choose how deep
/// to nest elements inside a link (0..=65535 levels) and how many extra
/// links and joints to add (0..=65535), the rest is an element name; the URDF is the
/// examples' UR5 with those added. The reader must refuse what passes the declared
/// limits (`armcal::limits`) with its typed error, and read the rest, never
/// overflowing the stack or allocating without bound.
pub fn urdf_nesting(data: &[u8]) -> bool {
    use armcal::error::urdf::UrdfError;
    use armcal::error::FileError;
    use armcal::limits::{MAX_URDF_ELEMENTS, MAX_XML_DEPTH};
    if data.len() < 4 {
        return false;
    }
    let depth = u16::from_le_bytes([data[0], data[1]]) as usize;
    let extra = u16::from_le_bytes([data[2], data[3]]) as usize;
    let name: String = String::from_utf8_lossy(&data[4..])
        .chars()
        .filter(|c| c.is_ascii_alphanumeric())
        .take(16)
        .collect();
    let name = if name.is_empty() { "a".to_string() } else { name };
    let base = include_str!("../examples/ur5.urdf");
    let nested = format!(
        "<link name=\"tool0\">{}{}</link>",
        format!("<{name}>").repeat(depth),
        format!("</{name}>").repeat(depth)
    );
    let mut more = String::new();
    for k in 0..extra {
        more.push_str(&format!("<link name=\"x{k}\"/>"));
    }
    let text = base
        .replace("<link name=\"tool0\"/>", &nested)
        .replace("</robot>", &format!("{more}</robot>"));
    let p = Path::new("fuzz.urdf");
    let selection = armcal::io::urdf_file::ChainSelection {
        base_link: Some("base_link".into()),
        tip_link: Some("tool0".into()),
        per_metre: 1000.0,
    };
    let result = armcal::io::urdf_file::read_chain(&text, p, &selection);
    // <robot>, <link> and the nest.
    let too_deep = depth + 2 > MAX_XML_DEPTH;
    let ur5_elements = base.matches("<link ").count() + base.matches("<joint ").count();
    let too_many = ur5_elements + extra > MAX_URDF_ELEMENTS;
    match &result {
        Err(FileError::Urdf {
            source: UrdfError::TooDeep { .. },
            ..
        }) => assert!(too_deep, "refused as too deep at depth {depth}"),
        Err(FileError::Urdf {
            source: UrdfError::TooMany { .. },
            ..
        }) => assert!(too_many && !too_deep),
        Err(_) => {}
        Ok(c) => {
            assert!(!too_deep && !too_many, "depth {depth}, extra {extra} accepted");
            assert_eq!(c.chain.joints.len(), 6);
        }
    }
    result.is_ok()
}

/// The spatial robot file: arbitrary TOML keys over the examples' UR5 URDF (a `urdf`
/// key of the input is replaced by the UR5's, so the fuzzer opens no other file). An
/// error or a spatial robot whose counts and numbers are within the declared limits.
pub fn spatial_robot(data: &[u8]) -> bool {
    use armcal::limits::{MAX_JOINTS, MAX_MARKERS};
    // The examples' folder, from the library's tests (crates/armcal) or the fuzz crate.
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let Some(examples) = [manifest.join("../examples"), manifest.join("../../examples")]
        .into_iter()
        .find(|d| d.join("ur5.urdf").is_file())
    else {
        return false;
    };
    let p = examples.join("fuzz-robot.toml");
    let Ok(text) = armcal::io::decode_text(data, &p) else {
        return false;
    };
    let kept: String = text
        .lines()
        .filter(|l| !l.trim_start().starts_with("urdf"))
        .map(|l| format!("{l}\n"))
        .collect();
    let text = format!("urdf = \"ur5.urdf\"\n{kept}");
    let Ok(robot) = armcal::io::parse_robot_file(&text, &p) else {
        return false;
    };
    assert!(robot.n() >= 1 && robot.n() <= MAX_JOINTS);
    if let Some(arm) = robot.spatial() {
        assert!(arm.markers() <= MAX_MARKERS);
    }
    let s = robot.sigma().unwrap_or(1.0);
    assert!(s.is_finite() && s > 0.0);
    true
}
