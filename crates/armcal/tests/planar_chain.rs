//! A URDF chain that is the planar arm of model (1) is handed to the planar model: the
//! recognition and its refusals, the planar model against the spatial forward
//! kinematics of the same URDF (with errors), exact identification of data made by
//! the spatial model, and the calibrated URDF read back.

use std::path::{Path, PathBuf};

use armcal::error::{FileError, NotPlanar};
use armcal::estimate::identify_exact;
use armcal::io::spatial_robot::{parse_spatial_robot, read_spatial_robot, SpatialRobot};
use armcal::io::urdf_file::{read_chain, ChainSelection};
use armcal::io::urdf_out::planar_chain_urdf_text;
use armcal::model::calibration_model::CalibrationModel;
use armcal::model::geometric_errors::GeometricErrors;
use armcal::model::kinematics::position;
use armcal::model::plan::{Measurements, Plan};
use armcal::model::planar_chain::planar_errors_as_placement;
use armcal::model::spatial::ErrorModel;
use armcal::Arm;
use rand::{Rng, SeedableRng};

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

fn planar3() -> SpatialRobot {
    read_spatial_robot(&examples().join("planar3.toml")).expect("the example reads")
}

/// The example's URDF and TOML, edited by `edit_urdf` and `edit_toml`, read from a
/// temporary folder.
fn edited(edit_urdf: impl Fn(String) -> String, edit_toml: impl Fn(String) -> String) -> SpatialRobot {
    let dir = tempfile::tempdir().unwrap();
    let urdf = std::fs::read_to_string(examples().join("planar3.urdf")).unwrap();
    let toml = std::fs::read_to_string(examples().join("planar3.toml")).unwrap();
    std::fs::write(dir.path().join("planar3.urdf"), edit_urdf(urdf)).unwrap();
    let toml = edit_toml(toml);
    let path = dir.path().join("robot.toml");
    std::fs::write(&path, &toml).unwrap();
    parse_spatial_robot(&toml, &path).expect("the edited robot reads")
}

fn random_errors(n: usize, base: bool, rng: &mut impl Rng) -> GeometricErrors {
    GeometricErrors {
        dl: (0..n).map(|_| rng.random_range(-0.5..0.5)).collect(),
        dq: (0..n).map(|_| rng.random_range(-0.2f64..0.2).to_radians()).collect(),
        base: base.then(|| [rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0)]),
    }
}

fn random_pose(arm: &Arm, rng: &mut impl Rng) -> Vec<f64> {
    arm.limits().iter().map(|r| rng.random_range(r.min..r.max)).collect()
}

/// The spatial forward kinematics (x, y, z) of `robot`'s marker with placement errors.
fn spatial_point(robot: &SpatialRobot, q: &[f64], params: &[f64]) -> [f64; 3] {
    let mut placed = robot.arm.clone();
    placed.errors = ErrorModel::Placement;
    let mut f = [0.0; 3];
    placed.predict(q, params, &mut f);
    f
}

#[test]
fn the_example_chain_is_the_planar_arm_of_model_1() {
    let robot = planar3();
    let arm = robot.planar.as_ref().expect("planar");
    // 100 + 20 mm: the flange and the marker beyond it make link 3.
    for (l, want) in arm.lengths().iter().zip([260.0, 180.0, 120.0]) {
        assert!((l - want).abs() < 1e-9, "{l} vs {want}");
    }
    assert_eq!(arm.n(), 3);
    // Joint 3 is continuous: no limit of its own, but joints 1–2 are limited.
    assert!((arm.limits()[0].max - 2.6).abs() < 1e-12);
    assert!(arm.limits()[2].is_full());
    // read_robot (the planar API) takes the file too.
    let via_planar_api = armcal::io::read_robot(&examples().join("planar3.toml")).unwrap();
    assert_eq!(&via_planar_api, arm);
}

/// Model (1) with random errors equals the URDF's forward kinematics with the errors
/// written as placement errors (`planar_errors_as_placement`), at random poses; the
/// marker's height does not move.
#[test]
fn planar_model_equals_the_spatial_kinematics_with_errors() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
    // Joint 1's axis off the base origin is planar when the base position is identified.
    let shifted = |u: String| u.replace("xyz=\"0 0 0.35\"", "xyz=\"0.01 -0.02 0.35\"");
    for (shift, base_offset) in [(false, false), (false, true), (true, true)] {
        let robot = edited(
            |u| if shift { shifted(u) } else { u },
            |t| t.replace("base_offset = false", &format!("base_offset = {base_offset}")),
        );
        let arm = robot.planar.as_ref().unwrap();
        let height = spatial_point(&robot, &[0.0; 3], &vec![0.0; 6 + 18 + 3])[2];
        for _ in 0..50 {
            let errors = random_errors(3, base_offset, &mut rng);
            let params = planar_errors_as_placement(&robot.arm, &errors);
            let q = random_pose(arm, &mut rng);
            let planar = position(arm, &q, Some(&errors));
            let spatial = spatial_point(&robot, &q, &params);
            for (a, b) in planar.iter().zip(&spatial[..2]) {
                assert!(
                    (a - b).abs() < 1e-9,
                    "q {q:?}: planar {planar:?} vs spatial {spatial:?}"
                );
            }
            assert!((spatial[2] - height).abs() < 1e-9);
        }
    }
}

/// Data made by the spatial model of the URDF, handed to the planar exact estimator,
/// give back the planar errors to 1e-9 with no iteration.
#[test]
fn exact_estimator_recovers_errors_from_spatial_data() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let robot = edited(|u| u, |t| t.replace("base_offset = false", "base_offset = true"));
    let arm = robot.planar.as_ref().unwrap();
    let truth = random_errors(3, true, &mut rng);
    let params = planar_errors_as_placement(&robot.arm, &truth);
    let rows: Vec<Vec<f64>> = (0..12).map(|_| random_pose(arm, &mut rng)).collect();
    let plan = Plan::from_rows(3, &rows).unwrap();
    let xy = plan
        .poses()
        .map(|q| {
            let p = spatial_point(&robot, q, &params);
            [p[0], p[1]]
        })
        .collect();
    let found = identify_exact(arm, &Measurements { plan, xy }).unwrap();
    for k in 0..3 {
        assert!((found.errors.dl[k] - truth.dl[k]).abs() < 1e-9);
        assert!((found.errors.dq[k] - truth.dq[k]).abs() < 1e-11);
    }
    let (b, t) = (found.errors.base.unwrap(), truth.base.unwrap());
    assert!((b[0] - t[0]).abs() < 1e-9 && (b[1] - t[1]).abs() < 1e-9);
}

/// The calibrated URDF of a planar chain is the user's URDF with the errors applied:
/// read back, its marker link reproduces model (1) with the errors.
#[test]
fn calibrated_urdf_of_a_planar_chain_reproduces_the_planar_model() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    // Joint 1 off the base origin: the base error is the base position less P₁.
    let robot = edited(
        |u| u.replace("xyz=\"0 0 0.35\"", "xyz=\"0.01 -0.02 0.35\""),
        |t| t.replace("base_offset = false", "base_offset = true"),
    );
    let arm = robot.planar.as_ref().unwrap();
    let errors = random_errors(3, true, &mut rng);
    let text = planar_chain_urdf_text(&robot, &errors).unwrap();
    assert!(
        text.contains("\"elbow\"") && text.contains("armcal_marker1"),
        "the user's joints are kept"
    );
    let back = read_chain(
        &text,
        Path::new("calibrated.urdf"),
        &ChainSelection {
            base_link: None,
            tip_link: Some("armcal_marker1".into()),
            per_metre: 1000.0,
        },
    )
    .unwrap();
    for _ in 0..20 {
        let q = random_pose(arm, &mut rng);
        let p = back.chain.forward(&q).translation.vector;
        let want = position(arm, &q, Some(&errors));
        assert!(
            (p.x - want[0]).abs() < 1e-9 && (p.y - want[1]).abs() < 1e-9,
            "{p} vs {want:?}"
        );
    }
}

/// Each condition of model (1) that a chain fails is named, and such a chain stays
/// spatial; the planar API refuses it with the reason.
#[test]
fn chains_that_are_not_model_1_stay_spatial_and_say_why() {
    let cases: Vec<(SpatialRobot, NotPlanar)> = vec![
        (
            edited(
                |u| u.replacen("<axis xyz=\"0 0 1\"/>", "<axis xyz=\"0 1 0\"/>", 1),
                |t| t,
            ),
            NotPlanar::Axis { joint: 1 },
        ),
        (
            // Joint 2's axis written as +z in the rolled frame turns about −z.
            edited(
                |u| u.replacen("<axis xyz=\"0 0 -1\"/>", "<axis xyz=\"0 0 1\"/>", 1),
                |t| t,
            ),
            NotPlanar::Axis { joint: 2 },
        ),
        (
            edited(|u| u.replace("xyz=\"0 0 0.35\"", "xyz=\"0.01 0 0.35\""), |t| t),
            NotPlanar::Base,
        ),
        (
            edited(|u| u.replace("xyz=\"0.18 0 0.03\"", "xyz=\"0.18 0.02 0.03\""), |t| t),
            NotPlanar::Link { link: 2 },
        ),
        (
            edited(
                |u| u,
                |t| {
                    t.replace(
                        "markers = [[20.0, 0.0, 5.0]]",
                        "markers = [[20.0, 0.0, 5.0], [0.0, 10.0, 0.0]]",
                    )
                },
            ),
            NotPlanar::Measurement,
        ),
        (
            edited(
                |u| u,
                |t| t.replace("kind = \"position\"\nmarkers = [[20.0, 0.0, 5.0]]", "kind = \"pose\""),
            ),
            NotPlanar::Measurement,
        ),
    ];
    for (robot, want) in cases {
        assert_eq!(robot.planar.as_ref().err(), Some(&want));
    }
    // A planar chain's marker moves at one height: a region that misses it is refused,
    // naming the line of `[region]`.
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(examples().join("planar3.urdf"), dir.path().join("planar3.urdf")).unwrap();
    let toml = std::fs::read_to_string(examples().join("planar3.toml")).unwrap()
        + "\n[region]\nx = [-600.0, 600.0]\ny = [-600.0, 600.0]\nz = [0.0, 100.0]\n";
    let path = dir.path().join("robot.toml");
    let e = parse_spatial_robot(&toml, &path).unwrap_err().to_string();
    assert!(e.contains("robot.toml:") && e.contains("outside z = [0, 100]"), "{e}");
    let ur5 = examples().join("ur5.toml");
    assert_eq!(
        read_spatial_robot(&ur5).unwrap().planar.err(),
        Some(NotPlanar::Axis { joint: 2 })
    );
    match armcal::io::read_robot(&ur5) {
        Err(e @ FileError::Spatial { .. }) => assert!(e.to_string().contains("joint 2 does not turn about the base z")),
        other => panic!("expected a spatial refusal, got {other:?}"),
    }
}
