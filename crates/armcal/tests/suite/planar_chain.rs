//! A URDF chain that is the planar arm of model (1) is handed to the planar model: the
//! recognition and its refusals, the planar model against the spatial forward
//! kinematics of the same URDF (with errors), exact identification of data made by
//! the spatial model, and the calibrated URDF read back.

use std::path::{Path, PathBuf};

use armcal::error::{FileError, NotPlanar};
use armcal::estimate::identify_exact;
use armcal::io::urdf_file::{read_chain, ChainSelection};
use armcal::model::calibration_model::CalibrationModel;
use armcal::model::plan::{Measurements, Plan};
use armcal::model::planar::chain::planar_errors_as_placement;
use armcal::model::planar::geometric_errors::GeometricErrors;
use armcal::model::planar::kinematics::position;
use armcal::model::robot::{LengthUnit, Robot};
use armcal::model::spatial::arm::ErrorModel;
use armcal::model::spatial::arm::SpatialArm;
use armcal::PlanarArm;
use rand::{Rng, SeedableRng};

/// A robot file with a URDF: the robot, its chain as a spatial model, and its planar
/// arm or the condition it fails.
#[derive(Debug)]
struct SpatialRobot {
    robot: Robot,
    arm: SpatialArm,
    planar: Result<PlanarArm, NotPlanar>,
}

fn chain_of(robot: Robot) -> SpatialRobot {
    SpatialRobot {
        arm: robot.urdf().expect("a URDF robot").chain.clone(),
        planar: robot
            .planar()
            .cloned()
            .ok_or_else(|| robot.not_planar().cloned().expect("a reason")),
        robot,
    }
}

fn parse_spatial_robot(text: &str, path: &Path) -> Result<SpatialRobot, FileError> {
    armcal::io::parse_robot_file(text, path).map(chain_of)
}

fn read_spatial_robot(path: &Path) -> Result<SpatialRobot, FileError> {
    armcal::io::read_robot_file(path).map(chain_of)
}

/// The calibrated URDF of a planar chain with planar errors.
fn planar_chain_urdf_text(robot: &SpatialRobot, errors: &GeometricErrors) -> Result<String, armcal::Error> {
    let arm = robot.planar.as_ref().expect("planar");
    Ok(armcal::io::urdf_out::calibrated_urdf_text(
        &robot.robot,
        &errors.to_params(arm),
        LengthUnit::Mm,
    )?)
}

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

/// The URDF with a new root link `world` and a fixed joint to `base` turned by `rpy`:
/// the same arm, seen in a base frame in which its axes point elsewhere.
fn rooted(urdf: &str, rpy: &str) -> String {
    urdf.replace(
        "<link name=\"base\"/>",
        &format!(
            "<link name=\"world\"/><link name=\"base\"/><joint name=\"mount\" type=\"fixed\"><parent link=\"world\"/><child link=\"base\"/><origin xyz=\"0 0 0\" rpy=\"{rpy}\"/></joint>"
        ),
    )
}

/// The chain of a calibrated URDF text from the root to the marker link, in mm.
fn calibrated_chain(text: &str) -> armcal::io::urdf_file::UrdfChain {
    read_chain(
        text,
        Path::new("calibrated.urdf"),
        &ChainSelection {
            base_link: None,
            tip_link: Some("armcal_marker1".into()),
            per_metre: 1000.0,
        },
    )
    .unwrap()
}

fn random_errors(n: usize, base: bool, rng: &mut impl Rng) -> GeometricErrors {
    GeometricErrors {
        dl: (0..n).map(|_| rng.random_range(-0.5..0.5)).collect(),
        dq: (0..n).map(|_| rng.random_range(-0.2f64..0.2).to_radians()).collect(),
        base: base.then(|| [rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0)]),
    }
}

fn random_pose(arm: &PlanarArm, rng: &mut impl Rng) -> Vec<f64> {
    arm.limits().iter().map(|r| rng.random_range(r.min..r.max)).collect()
}

/// The spatial forward kinematics (x, y, z) of `robot`'s marker with placement errors.
fn spatial_point(robot: &SpatialRobot, q: &[f64], params: &[f64]) -> [f64; 3] {
    let mut placed = robot.arm.clone();
    placed.errors = ErrorModel::placement(&placed.measure);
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
            let params = planar_errors_as_placement(&robot.arm, &errors).unwrap();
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
    let params = planar_errors_as_placement(&robot.arm, &truth).unwrap();
    let rows: Vec<Vec<f64>> = (0..12).map(|_| random_pose(arm, &mut rng)).collect();
    let plan = Plan::from_rows(3, &rows).unwrap();
    let xy = plan
        .poses()
        .map(|q| {
            let p = spatial_point(&robot, q, &params);
            [p[0], p[1]]
        })
        .collect();
    let found = identify_exact(arm, &Measurements::new(plan, xy).unwrap()).unwrap();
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
    let back = calibrated_chain(&text);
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
            NotPlanar::Axis { joint: 2 },
        ),
        (
            edited(|u| u.replace("xyz=\"0 0 0.35\"", "xyz=\"0.01 0 0.35\""), |t| t),
            NotPlanar::Base,
        ),
        (
            // Joint 3 straight above joint 2: link 2 has no length in the plane.
            edited(|u| u.replace("xyz=\"0.18 0 0.03\"", "xyz=\"0 0 0.03\""), |t| t),
            NotPlanar::Link { link: 2 },
        ),
        (
            // A tilted plane cannot hold the `[region]` box.
            edited(
                |u| rooted(&u, "0.3 0.2 0"),
                |t| t + "\n[region]\nx = [-900.0, 900.0]\ny = [-900.0, 900.0]\nz = [-900.0, 900.0]\n",
            ),
            NotPlanar::Region,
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
        Err(e @ FileError::Spatial { .. }) => {
            assert!(e.to_string().contains("joint 2's axis is not parallel to joint 1's"))
        }
        other => panic!("expected a spatial refusal, got {other:?}"),
    }
}

/// The chains of parallel axes that are model (1) only through the joint map θ = s·q + c
/// and the plane's coordinates: the example turned about its base (joints about −z, in
/// the (x, z) plane about ±y, in the (y, z) plane about x, on a tilted plane), with
/// links off +x at zero (a yaw of the mount, and of the elbow's origin), and with joints
/// that turn in opposite senses (the elbow's axis written as +z in its rolled frame).
fn mapped_variants() -> Vec<(&'static str, SpatialRobot, [f64; 3])> {
    let offset_elbow = |u: String| u.replace("rpy=\"3.141592653589793 0 0\"", "rpy=\"3.141592653589793 0 0.5\"");
    let flip_elbow = |u: String| u.replacen("<axis xyz=\"0 0 -1\"/>", "<axis xyz=\"0 0 1\"/>", 1);
    let (up, down) = ([1.0; 3], [-1.0; 3]);
    vec![
        (
            "links off +x",
            edited(|u| rooted(&offset_elbow(u), "0 0 0.7"), |t| t),
            up,
        ),
        ("about -z", edited(|u| rooted(&u, "3.141592653589793 0 0"), |t| t), down),
        // The (x, z) plane has the normal −y, so joints about −y turn with s = +1.
        (
            "about -y",
            edited(|u| rooted(&offset_elbow(u), "1.5707963267948966 0 0"), |t| t),
            up,
        ),
        (
            "about +y",
            edited(|u| rooted(&u, "-1.5707963267948966 0 0"), |t| t),
            down,
        ),
        ("about +x", edited(|u| rooted(&u, "0 1.5707963267948966 0"), |t| t), up),
        (
            "tilted",
            edited(|u| rooted(&offset_elbow(u), "0.3 0.2 -0.4"), |t| t),
            up,
        ),
        ("opposite senses", edited(flip_elbow, |t| t), [1.0, -1.0, 1.0]),
        (
            "opposite senses, upside down, links off +x",
            edited(
                |u| rooted(&offset_elbow(flip_elbow(u)), "3.141592653589793 0 0.3"),
                |t| t,
            ),
            [-1.0, 1.0, -1.0],
        ),
    ]
}

/// A pose of URDF readings within the reading limits.
fn random_reading(arm: &PlanarArm, rng: &mut impl Rng) -> Vec<f64> {
    arm.reading_limits()
        .iter()
        .map(|r| rng.random_range(r.min..r.max))
        .collect()
}

/// For every mapped chain: model (1) at θ = s·q + c with random errors equals the plane
/// coordinates of the URDF's forward kinematics at the readings q with the errors
/// written as placement errors, and the marker's coordinate along the normal is
/// constant.
#[test]
fn mapped_chains_are_model_1_in_their_plane() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(31);
    for (what, robot, sense) in mapped_variants() {
        let arm = robot
            .planar
            .as_ref()
            .unwrap_or_else(|e| panic!("{what}: not planar: {e}"));
        let map = arm.joint_map().unwrap_or_else(|| panic!("{what}: no joint map"));
        assert_eq!(map.sense, sense, "{what}");
        let chain = armcal::model::planar::chain::planar_chain(&robot.arm, false).unwrap();
        let normal = chain.plane.normal();
        for (l, want) in arm.lengths().iter().zip([260.0, 180.0, 120.0]) {
            assert!((l - want).abs() < 1e-9, "{what}: {l} vs {want}");
        }
        for _ in 0..50 {
            let errors = random_errors(3, false, &mut rng);
            let params = planar_errors_as_placement(&robot.arm, &errors).unwrap();
            let q = random_reading(arm, &mut rng);
            let theta = map.to_model(&q);
            arm.check_pose(1, &theta).unwrap();
            let planar = position(arm, &theta, Some(&errors));
            let p = nalgebra::Vector3::from(spatial_point(&robot, &q, &params));
            let uv = chain.plane.coordinates(&p);
            for (a, b) in planar.iter().zip(&uv) {
                assert!(
                    (a - b).abs() < 1e-9,
                    "{what}: q {q:?}: planar {planar:?} vs spatial {uv:?}"
                );
            }
            assert!((p.dot(&normal) - chain.height()).abs() < 1e-9, "{what}");
        }
    }
}

/// Measurements written as users write them — the URDF's readings and the plane's
/// coordinates — read through the planar CSV reader and handed to the exact estimator
/// give back the errors, in the readings' convention, to 1e-9; the errors file and the
/// calibrated URDF round-trip too.
#[test]
fn mapped_chains_identify_from_their_files_and_write_a_calibrated_urdf() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(32);
    for (what, robot, _) in mapped_variants() {
        let arm = robot.planar.as_ref().unwrap();
        let chain = armcal::model::planar::chain::planar_chain(&robot.arm, false).unwrap();
        let truth = random_errors(3, false, &mut rng);
        let params = planar_errors_as_placement(&robot.arm, &truth).unwrap();
        let mut csv = String::from("q1,q2,q3,x,y\n");
        let mut readings = Vec::new();
        for _ in 0..12 {
            let q = random_reading(arm, &mut rng);
            let p = nalgebra::Vector3::from(spatial_point(&robot, &q, &params));
            let [u, v] = chain.plane.coordinates(&p);
            let deg: Vec<String> = q.iter().map(|a| format!("{:?}", a.to_degrees())).collect();
            csv.push_str(&format!("{},{u:?},{v:?}\n", deg.join(",")));
            readings.push(q);
        }
        let data = armcal::io::parse_measurements(&csv, Path::new("data.csv"), arm).unwrap();
        let found = identify_exact(arm, &data).unwrap();
        let (got, want) = (found.errors.file_convention(arm), truth.file_convention(arm));
        for k in 0..3 {
            assert!((got.dl[k] - want.dl[k]).abs() < 1e-9, "{what}: dl{k}");
            assert!((got.dq[k] - want.dq[k]).abs() < 1e-11, "{what}: dq{k}");
        }
        // The CSV writer gives back the readings.
        let written = armcal::io::measurements_to_csv(arm, &data);
        let again = armcal::io::parse_measurements(&written, Path::new("again.csv"), arm).unwrap();
        for (a, b) in again.plan.as_flat().iter().zip(data.plan.as_flat()) {
            assert!((a - b).abs() < 1e-12, "{what}: {a} vs {b}");
        }
        let first: Vec<f64> = written
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .take(3)
            .map(|v| v.parse().unwrap())
            .collect();
        for (a, b) in first.iter().zip(&readings[0]) {
            assert!(
                (a.to_radians() - armcal::model::joint::wrap_pi(*b)).abs() < 1e-9,
                "{what}: {first:?} vs {:?}",
                readings[0]
            );
        }
        // The errors file holds the readings' offsets and reads back to the model's.
        let toml = armcal::io::errors_to_toml(arm, &found.errors, None);
        let back = armcal::io::parse_errors(&toml, Path::new("errors.toml"), arm).unwrap();
        for k in 0..3 {
            assert!((back.dq[k] - found.errors.dq[k]).abs() < 1e-15, "{what}");
        }
        assert!(
            toml.contains(&format!("{:?}", got.dq[0].to_degrees())),
            "{what}: {toml}"
        );
        // The calibrated URDF, read back, is the calibrated model at the readings.
        let back = calibrated_chain(&planar_chain_urdf_text(&robot, &found.errors).unwrap());
        for q in &readings {
            let p = back.chain.forward(q).translation.vector;
            let want = position(arm, &arm.joint_map().unwrap().to_model(q), Some(&found.errors));
            let uv = chain.plane.coordinates(&p);
            assert!(
                (uv[0] - want[0]).abs() < 1e-9 && (uv[1] - want[1]).abs() < 1e-9,
                "{what}: {uv:?} vs {want:?}"
            );
        }
    }
}

/// The `[region]` of a chain in a base plane is read in the plane's coordinates: the
/// (x, z) plane of joints about ±y takes the box's x and z, and its marker's constant y
/// (−275 mm: the example's height, turned onto −y) must lie in the box's y range.
#[test]
fn a_region_is_read_in_the_plane() {
    let region = "\n[region]\nx = [-700.0, 600.0]\ny = [-300.0, -250.0]\nz = [-100.0, 800.0]\n";
    let robot = edited(|u| rooted(&u, "1.5707963267948966 0 0"), |t| t + region);
    let arm = robot.planar.as_ref().unwrap();
    let r = arm.region().unwrap();
    assert_eq!((r.x, r.y), ([-700.0, 600.0], [-100.0, 800.0]));
    let dir = tempfile::tempdir().unwrap();
    let urdf = std::fs::read_to_string(examples().join("planar3.urdf")).unwrap();
    std::fs::write(dir.path().join("planar3.urdf"), rooted(&urdf, "1.5707963267948966 0 0")).unwrap();
    let toml = std::fs::read_to_string(examples().join("planar3.toml")).unwrap()
        + &region.replace("[-300.0, -250.0]", "[0.0, 50.0]");
    let e = parse_spatial_robot(&toml, &dir.path().join("robot.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("robot.toml:") && e.contains("outside y = [0, 50]"), "{e}");
}

/// The conventions of a chain whose joints turn in opposite senses, checked against the
/// same arm written the usual way: the example with the elbow's axis written as +z in
/// its rolled frame is the same arm with the elbow's reading negated. So its data at
/// (q1, −q2, q3) are the example's at (q1, q2, q3), the elbow's offset it identifies is
/// minus the example's, and the link orientations Δθ_k (about joint 1's axis) are the
/// example's.
#[test]
fn opposite_senses_keep_each_joints_reading_and_offset() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(33);
    let upright = planar3();
    let flipped = edited(
        |u| u.replacen("<axis xyz=\"0 0 -1\"/>", "<axis xyz=\"0 0 1\"/>", 1),
        |t| t,
    );
    let (a, b) = (upright.planar.as_ref().unwrap(), flipped.planar.as_ref().unwrap());
    assert!(a.joint_map().is_none());
    assert_eq!(b.joint_map().unwrap().sense, vec![1.0, -1.0, 1.0]);
    let truth = random_errors(3, false, &mut rng);
    let rows: Vec<Vec<f64>> = (0..10).map(|_| random_pose(a, &mut rng)).collect();
    let plan = Plan::from_rows(3, &rows).unwrap();
    let xy: Vec<[f64; 2]> = plan.poses().map(|q| position(a, q, Some(&truth))).collect();
    let mut csv = String::from("q1,q2,q3,x,y\n");
    for (q, p) in rows.iter().zip(&xy) {
        let deg = [q[0], -q[1], q[2]].map(|v| format!("{:?}", v.to_degrees()));
        csv.push_str(&format!("{},{:?},{:?}\n", deg.join(","), p[0], p[1]));
    }
    let data = armcal::io::parse_measurements(&csv, Path::new("data.csv"), b).unwrap();
    let outcome = armcal::commands::identify(&flipped.robot, &data, &Default::default()).unwrap();
    let doc = outcome.document();
    let (dl, dq, dtheta) = (doc.dl.unwrap(), doc.dq.unwrap(), doc.dtheta.unwrap());
    let want_dq = [truth.dq[0], -truth.dq[1], truth.dq[2]].map(f64::to_degrees);
    let want_dtheta = truth.dtheta();
    for k in 0..3 {
        assert!((dl[k] - truth.dl[k]).abs() < 1e-9, "{dl:?}");
        assert!((dq[k] - want_dq[k]).abs() < 1e-9, "{dq:?}");
        assert!((dtheta[k] - want_dtheta[k].to_degrees()).abs() < 1e-9, "{dtheta:?}");
    }
    // The errors file in the readings' terms gives the same data on the flipped arm.
    let toml = format!("dl = {:?}\ndq = {:?}\n", truth.dl, want_dq);
    let read = armcal::io::parse_errors(&toml, Path::new("errors.toml"), b).unwrap();
    for (q, p) in data.plan.poses().zip(&xy) {
        let f = position(b, q, Some(&read));
        assert!((f[0] - p[0]).abs() < 1e-9 && (f[1] - p[1]).abs() < 1e-9);
    }
}
