//! Joint compliance in its lumped form (docs/theory.md §10): the levers and the sag
//! against point masses worked by hand, noise-free recovery with the geometry, the
//! held-out error of a geometry-only fit against a compliant one, the Monte Carlo
//! spread of the coefficients against their predicted σ, compensation of the
//! deflected arm, and the payload of each pose: read and written, identified, and
//! chosen by the design.

use std::path::Path;

use armcal::commands::{identified_set, CompensateRequest, EvaluateRequest, IdentifyRequest, PlanRequest};
use armcal::design::{DesignHooks, DesignOptions};
use armcal::information::criterion::Criterion;
use armcal::io::TargetList;
use armcal::model::calibration_model::{CalibrationModel, ParamKind};
use armcal::model::plan::Plan;
use armcal::model::robot::{Errors, Robot};
use rand::{Rng, SeedableRng};

use crate::common::{allowed_plan, examples, lrmate_with, spread_matches_prediction, synth, write};

/// Random errors on the identified set: 0.5 mm, 0.05°, and compliance coefficients of
/// 2 to 6 µrad/mm (a deflection of 1 to 4 mrad at a lever of 700 mm, the size the
/// FANUC R-2000iC's J2 shows) or 50 to 150 µrad/(N·m).
fn truth(robot: &Robot, kept: &[usize], seed: u64) -> Vec<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let layout = robot.model().layout();
    let mut t = vec![0.0; layout.len()];
    for &k in kept {
        t[k] = match layout.params[k].kind {
            ParamKind::Angle => rng.random_range(-0.05f64..0.05).to_radians(),
            ParamKind::Compliance => rng.random_range(2.0..6.0),
            ParamKind::TorqueCompliance => rng.random_range(50.0..150.0),
            _ => rng.random_range(-0.5..0.5),
        };
    }
    t
}

/// Every parameter of a noise-free fit equals the truth to 1e-9 of the robot's size, as
/// the displacement it makes (the parameter times its scale).
fn assert_recovered(robot: &Robot, estimate: &[f64], truth: &[f64]) {
    let (names, scales) = (robot.parameter_names(), robot.model().scales());
    let size = robot.spatial().unwrap().length_scale();
    for (j, (a, t)) in estimate.iter().zip(truth).enumerate() {
        assert!((a - t).abs() * scales[j] < 1e-9 * size, "{}: {a} vs {t}", names[j]);
    }
}

/// A two-link arm in a vertical plane (both axes along y, gravity along −z), with point
/// masses m₂ at the elbow and m_t at the tip and joint compliances k₁, k₂ in rad/(N·m):
/// by hand, τ₁ = g·(m₂·l₁·cos θ₁ + m_t·(l₁·cos θ₁ + l₂·cos(θ₁ + θ₂))) and
/// τ₂ = g·m_t·l₂·cos(θ₁ + θ₂) (a rotation by θ about +y takes x to (cos θ, 0, −sin θ)),
/// and the tip lands at the angles θ + k·τ. The lumped model with
/// c_{J,L} = 10⁶·k_J·m_L·g (µrad per metre, the file's unit here), and the stiffness
/// 10⁶·k_J (µrad/(N·m)) for a pose's own payload m_p at the tip (m_t + m_p in τ),
/// gives the same point to 1e-12, and a positive compliance lowers a horizontal arm.
#[test]
fn the_lumped_model_is_the_sag_of_point_masses_worked_by_hand() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = r#"<robot name="v2r">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="t" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="0.25 0 0"/></joint>
</robot>"#;
    write(dir.path(), "v2r.urdf", urdf);
    let toml = "urdf = \"v2r.urdf\"\nunit = \"m\"\ncompliance = \"all\"\ngravity = [0, 0, -9.81]\n\
                [measure]\nkind = \"position\"\nmarkers = [[0, 0, 0]]\n";
    let robot = armcal::io::read_robot_file(&write(dir.path(), "v2r.toml", toml)).unwrap();
    let names = robot.parameter_names();
    let at = |name: &str| names.iter().position(|n| n == name).unwrap();
    let (l1, l2, g) = (0.4, 0.25, 9.81);
    let (m2, mt, k1, k2) = (12.0, 5.0, 2e-5, 6e-5);
    let mut params = vec![0.0; names.len()];
    params[at("c_j1_j2")] = 1e6 * k1 * m2 * g;
    params[at("c_j1_tip")] = 1e6 * k1 * mt * g;
    params[at("c_j2_tip")] = 1e6 * k2 * mt * g;
    // The payload's torque (a pose's own payload at the tip) has the stiffness itself.
    params[at("k_j1")] = 1e6 * k1;
    params[at("k_j2")] = 1e6 * k2;
    assert_eq!(names.iter().filter(|n| n.starts_with("c_")).count(), 3, "{names:?}");
    assert_eq!(robot.plan_header(), ["q1", "q2", "payload"]);
    let model = robot.model();
    for ((t1, t2), payload) in [(0.0, 0.0), (0.3, -1.1), (-0.9, 2.0), (1.4, 0.4)]
        .into_iter()
        .flat_map(|t| [(t, None), (t, Some(2.5))])
    {
        // No `[payload]`: a pose without its own payload carries none.
        let mp = payload.unwrap_or(0.0);
        let q: Vec<f64> = [t1, t2].into_iter().chain(payload).collect();
        let tip = mt + mp;
        let tau1 = g * (m2 * l1 * f64::cos(t1) + tip * (l1 * f64::cos(t1) + l2 * f64::cos(t1 + t2)));
        let tau2 = g * tip * l2 * f64::cos(t1 + t2);
        let (a1, a2) = (t1 + k1 * tau1, t1 + k1 * tau1 + t2 + k2 * tau2);
        let by_hand = [l1 * a1.cos() + l2 * a2.cos(), 0.0, 0.3 - l1 * a1.sin() - l2 * a2.sin()];
        let mut f = vec![0.0; 3];
        model.predict(&q, &params, &mut f);
        for c in 0..3 {
            assert!(
                (f[c] - by_hand[c]).abs() < 1e-12,
                "θ = ({t1}, {t2}), payload {mp}: {f:?} vs {by_hand:?}"
            );
        }
    }
    let mut level = vec![0.0; 3];
    model.predict(&[0.0, 0.0], &params, &mut level);
    assert!(level[2] < 0.3 - 1e-4, "a horizontal arm sags: z = {}", level[2]);
}

/// Noise-free measurements of the geometry (the industrial recipe) and J2's compliance
/// are recovered to 1e-9 of the errors' size on the identified set, and the lumped
/// terms that the data cannot tell apart are named.
#[test]
fn compliance_and_geometry_are_recovered_noise_free() {
    let dir = tempfile::tempdir().unwrap();
    let robot = lrmate_with("compliance = [\"joint_2\"]", dir.path()).unwrap();
    let names = robot.parameter_names();
    let terms: Vec<&String> = names.iter().filter(|n| n.starts_with("c_joint_2_")).collect();
    assert_eq!(terms.len(), 5, "{names:?}");
    let set = identified_set(&robot, 2011).unwrap();
    assert!(set.kept.iter().any(|&k| names[k] == "c_joint_2_tip"));
    let truth = truth(&robot, &set.kept, 41);
    let plan = allowed_plan(&robot, 40, 42);
    let data = synth(&robot, &plan, &truth, 0.0, 1);
    let out = armcal::commands::identify(&robot, &data, &IdentifyRequest::default()).unwrap();
    assert_recovered(&robot, &out.params, &truth);
    assert!(out.summary.rms_residual < 1e-9);
    let doc = out.to_json();
    let rows = doc["parameters"].as_array().unwrap();
    let c = rows.iter().find(|r| r["name"] == "c_joint_2_tip").unwrap();
    assert_eq!(c["unit"], "µrad/mm", "{c}");
}

/// Synthetic tracker data of an arm whose J2 sags: a geometry-only fit leaves a
/// held-out error far above the noise floor, the compliant fit reaches it. With σ per
/// coordinate the floor of the RMS point distance is σ·√3; over 40 poses × 3 markers
/// (360 coordinates) its relative standard error is about 1/√720 < 4 %, and the fitted
/// parameters add p/N ≈ 6 % of variance: the compliant fit must be within 20 % of it,
/// the geometric one above three times it.
#[test]
fn a_geometry_only_fit_cannot_reach_the_floor_that_the_compliant_fit_reaches() {
    let dir = tempfile::tempdir().unwrap();
    let compliant = lrmate_with("compliance = [\"joint_2\"]", dir.path()).unwrap();
    let rigid = armcal::io::read_robot_file(&examples().join("lrmate200id.toml")).unwrap();
    let set = identified_set(&compliant, 2011).unwrap();
    let truth = truth(&compliant, &set.kept, 51);
    let sigma = compliant.sigma().unwrap();
    let train = synth(&compliant, &allowed_plan(&compliant, 60, 52), &truth, sigma, 2);
    let test = synth(&compliant, &allowed_plan(&compliant, 40, 53), &truth, sigma, 3);
    let floor = sigma * 3f64.sqrt();
    // Through files, as a user would: the rigid robot reads the compliant one's
    // measurements by their header, without the payload column it has no use for.
    let fitted = |robot: &Robot| {
        let read = |data: &armcal::model::plan::Measurements, name: &str| {
            let text = armcal::io::robot_measurements_csv(&compliant, data);
            assert!(text.starts_with("q1,q2,q3,q4,q5,q6,payload,"), "{}", &text[..60]);
            armcal::io::parse_robot_measurements(&text, std::path::Path::new(name), robot).unwrap()
        };
        let (train, test) = (read(&train, "train.csv"), read(&test, "test.csv"));
        let out = armcal::commands::identify(robot, &train, &IdentifyRequest::default()).unwrap();
        armcal::estimate::validation::validate(robot, &out.params, &test)
            .unwrap()
            .calibrated
            .rms
    };
    let (with, without) = (fitted(&compliant), fitted(&rigid));
    assert!(with < 1.2 * floor, "compliant: {with} against the floor {floor}");
    assert!(
        without > 3.0 * floor,
        "geometry only: {without} against the floor {floor}"
    );
}

/// The Monte Carlo spread of every identified parameter, the compliance coefficients
/// included, agrees with the predicted σ, and the bias is within 5 standard errors
/// (`common::spread_matches_prediction`: the tolerances from the number of trials).
#[test]
fn the_spread_of_the_coefficients_is_the_predicted_one() {
    let dir = tempfile::tempdir().unwrap();
    let robot = lrmate_with("compliance = [\"joint_2\"]", dir.path()).unwrap();
    let set = identified_set(&robot, 2011).unwrap();
    let truth = truth(&robot, &set.kept, 61);
    let plan = allowed_plan(&robot, 40, 62);
    let names = spread_matches_prediction(&robot, &plan, truth, 300);
    assert!(names.iter().any(|n| n.starts_with("c_")), "{names:?}");
}

/// `compensate` under compliance: the readings it returns, deflected by the sag they
/// cause, put marker 1 on its target to 1e-9 (the fixed point in q is solved, not
/// ignored), where the rigid arm's readings for the same targets miss by the sag. The tool
/// group is on too, after three markers: compensation reads each group's own block
/// (it once took marker 2's offsets for the tool's).
#[test]
fn compensation_lands_the_deflected_arm_on_its_targets() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(examples().join("lrmate200id.toml"))
        .unwrap()
        .replace(
            "urdf = \"lrmate200id.urdf\"",
            &format!("urdf = {:?}", examples().join("lrmate200id.urdf").display().to_string()),
        )
        .replace(
            "errors = [\"offsets\", \"base\", \"markers\"]",
            "errors = [\"offsets\", \"base\", \"markers\", \"tool\"]\ncompliance = [\"joint_2\"]",
        );
    let robot = armcal::io::read_robot_file(&write(dir.path(), "robot.toml", &text)).unwrap();
    assert!(robot.parameter_names().iter().any(|n| n == "d_px_tool"));
    let set = identified_set(&robot, 2011).unwrap();
    let truth = truth(&robot, &set.kept, 71);
    let model = robot.model();
    let d = model.obs_dim();
    let plan = allowed_plan(&robot, 5, 72);
    let targets: Vec<Vec<f64>> = plan
        .poses()
        .map(|q| {
            let mut f = vec![0.0; d];
            model.predict(q, &truth, &mut f);
            f[..3].to_vec()
        })
        .collect();
    let request = CompensateRequest {
        targets: TargetList {
            targets: targets.clone(),
            seeds: None,
        },
        tolerance: None,
    };
    let out = armcal::commands::compensate(&robot, &Errors::of(truth.clone()), &request).unwrap();
    let miss = |q: &[f64], t: &[f64]| {
        let mut f = vec![0.0; d];
        model.predict(q, &truth, &mut f);
        f[..3].iter().zip(t).map(|(a, b)| (a - b).powi(2)).sum::<f64>().sqrt()
    };
    for (c, t) in out.commands.iter().zip(&targets) {
        let q = c.q.as_ref().unwrap_or_else(|| panic!("unreached: {c:?}"));
        assert!(miss(q, t) < 1e-9, "{}", miss(q, t));
    }
    // The commands of the same arm without its sag miss by the sag itself.
    let layout = model.layout();
    let stiff: Vec<f64> = truth
        .iter()
        .zip(&layout.params)
        .map(|(v, p)| if p.kind == ParamKind::Compliance { 0.0 } else { *v })
        .collect();
    let rigid = armcal::commands::compensate(&robot, &Errors::of(stiff), &request).unwrap();
    for (c, t) in rigid.commands.iter().zip(&targets) {
        let q = c.q.as_ref().unwrap();
        assert!(miss(q, t) > 0.1, "the sag ignored misses by {} mm", miss(q, t));
    }
}

/// The two-link vertical arm again, now with the links' `<inertial>`s (m₁ at l₁/2,
/// m₂ at l₂/2) and a `[payload]` m_p at 50 mm beyond the tip: the torques by hand,
/// τ₁ = g·(m₁·(l₁/2)·c₁ + m₂·(l₁·c₁ + (l₂/2)·c₁₂) + m_p·(l₁·c₁ + (l₂ + 0.05)·c₁₂)) and
/// τ₂ = g·(m₂·(l₂/2) + m_p·(l₂ + 0.05))·c₁₂ (c₁ = cos θ₁, c₁₂ = cos(θ₁ + θ₂)), and
/// Δθ = 10⁻⁶·k·τ with k in µrad/(N·m): the model gives the same tip to 1e-12 m. The
/// coefficients are one per joint, `k_j1` and `k_j2`.
#[test]
fn the_torque_model_is_the_sag_of_link_masses_and_a_payload_worked_by_hand() {
    let dir = tempfile::tempdir().unwrap();
    let inertial = |m: f64, x: f64| {
        format!(
            r#"<inertial><mass value="{m}"/><origin xyz="{x} 0 0"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#
        )
    };
    let urdf = format!(
        r#"<robot name="v2r">
  <link name="base"/><link name="l1">{}</link><link name="l2">{}</link><link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="t" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="0.25 0 0"/></joint>
</robot>"#,
        inertial(12.0, 0.2),
        inertial(5.0, 0.125)
    );
    write(dir.path(), "v2r.urdf", &urdf);
    let toml = "urdf = \"v2r.urdf\"\nunit = \"m\"\ncompliance = \"all\"\n[payload]\nmass = 3.0\ncom = [0.05, 0, 0]\n\
                [measure]\nkind = \"position\"\nmarkers = [[0, 0, 0]]\n";
    let robot = armcal::io::read_robot_file(&write(dir.path(), "v2r.toml", toml)).unwrap();
    let names = robot.parameter_names();
    let at = |name: &str| {
        names
            .iter()
            .position(|n| n == name)
            .unwrap_or_else(|| panic!("{name}: {names:?}"))
    };
    let (g, m1, m2) = (9.81, 12.0, 5.0);
    let (k1, k2) = (40.0, 90.0);
    let mut params = vec![0.0; names.len()];
    params[at("k_j1")] = k1;
    params[at("k_j2")] = k2;
    assert_eq!(names.iter().filter(|n| n.starts_with("k_")).count(), 2, "{names:?}");
    let model = robot.model();
    // The pose's payload: the file's 3 kg when the pose gives none, else its own.
    assert_eq!(robot.plan_header(), ["q1", "q2", "payload"]);
    for ((t1, t2), payload) in [(0.0, 0.0), (0.3, -1.1), (-0.9, 2.0), (1.4, 0.4)]
        .into_iter()
        .flat_map(|t| [(t, None), (t, Some(0.0)), (t, Some(7.5))])
    {
        let mp = payload.unwrap_or(3.0);
        let q: Vec<f64> = [t1, t2].into_iter().chain(payload).collect();
        let (c1, c12) = (f64::cos(t1), f64::cos(t1 + t2));
        let tau1 = g * (m1 * 0.2 * c1 + m2 * (0.4 * c1 + 0.125 * c12) + mp * (0.4 * c1 + 0.30 * c12));
        let tau2 = g * (m2 * 0.125 + mp * 0.30) * c12;
        let (a1, a2) = (t1 + 1e-6 * k1 * tau1, t1 + 1e-6 * k1 * tau1 + t2 + 1e-6 * k2 * tau2);
        let by_hand = [
            0.4 * a1.cos() + 0.25 * a2.cos(),
            0.0,
            0.3 - 0.4 * a1.sin() - 0.25 * a2.sin(),
        ];
        let mut f = vec![0.0; 3];
        model.predict(&q, &params, &mut f);
        for c in 0..3 {
            assert!(
                (f[c] - by_hand[c]).abs() < 1e-12,
                "θ = ({t1}, {t2}), payload {mp}: {f:?} vs {by_hand:?}"
            );
        }
    }
    let doc_unit = robot.unit_of(armcal::model::calibration_model::ParamKind::TorqueCompliance);
    assert_eq!(doc_unit, "µrad/(N·m)");
}

/// The KUKA KR 6 R900 sixx of tests/urdf/ (its published dimensions, an `<inertial>` on
/// every moving link) with A2 and A3 compliant, the industrial recipe's errors, three
/// reflectors, and a payload of `mass` kg 60 mm beyond the flange.
fn kuka(dir: &Path, mass: f64) -> Robot {
    let urdf = examples().join("../tests/urdf/kuka_kr6r900sixx.urdf");
    let toml = format!(
        "urdf = {:?}\nbase_link = \"base\"\ntip_link = \"tool0\"\nunit = \"mm\"\nsigma = 0.03\n\
         errors = [\"offsets\", \"base\", \"markers\"]\ncompliance = [\"joint_a2\", \"joint_a3\"]\n\
         [payload]\nmass = {mass}\ncom = [0, 0, 60]\n\
         [measure]\nkind = \"position\"\nmarkers = [[40.0, 0.0, 60.0], [-30.0, 50.0, 60.0], [-30.0, -50.0, 60.0]]\n",
        urdf.display().to_string()
    );
    armcal::io::read_robot_file(&write(dir, "kuka.toml", &toml)).unwrap()
}

/// A KUKA KR 6 R900 sixx written from its published dimensions with an `<inertial>` on
/// every moving link (tests/urdf/): A2's and A3's compliances k (µrad/(N·m)) and the
/// industrial recipe's geometry are recovered noise-free to 1e-9 of their size.
#[test]
fn joint_compliances_and_geometry_are_recovered_noise_free_on_an_arm_with_inertials() {
    let dir = tempfile::tempdir().unwrap();
    let robot = kuka(dir.path(), 4.0);
    let names = robot.parameter_names();
    assert!(
        names.iter().any(|n| n == "k_joint_a2") && names.iter().any(|n| n == "k_joint_a3"),
        "{names:?}"
    );
    let set = identified_set(&robot, 2011).unwrap();
    let truth = truth(&robot, &set.kept, 81);
    let layout = robot.model().layout();
    assert!(set
        .kept
        .iter()
        .any(|&k| layout.params[k].kind == ParamKind::TorqueCompliance));
    let plan = allowed_plan(&robot, 40, 82);
    let data = synth(&robot, &plan, &truth, 0.0, 1);
    let out = armcal::commands::identify(&robot, &data, &IdentifyRequest::default()).unwrap();
    assert_recovered(&robot, &out.params, &truth);
    // The masses are known: the stiffness is told from them, and no payload warning.
    let doc = out.to_json();
    let warnings = doc["warnings"].as_array().unwrap();
    assert!(
        warnings.iter().all(|w| w["kind"] != "compliance_payload"),
        "{warnings:?}"
    );
}

/// A plan of `points` poses designed for `robot` choosing each pose's payload among
/// `payloads` (none: the robot file's), by the criterion given, two starts.
fn payload_plan(
    robot: &Robot,
    points: usize,
    payloads: Option<Vec<f64>>,
    criterion: Criterion,
    test_poses: Option<Plan>,
) -> armcal::commands::PlanOutcome {
    let request = PlanRequest {
        points: Some(points),
        options: DesignOptions {
            criterion,
            starts: 2,
            certify: false,
            ..DesignOptions::default()
        },
        test_poses,
        payloads,
        ..PlanRequest::default()
    };
    armcal::commands::plan(robot, &request, &DesignHooks::default()).unwrap()
}

/// The payloads (coordinate n) of a plan's poses.
fn payloads_of(plan: &Plan) -> Vec<f64> {
    plan.poses().map(|q| q[q.len() - 1]).collect()
}

/// The lumped form's stiffness k_J multiplies the torque of the pose's own payload: one
/// payload cannot tell it from c_J_tip (the identified set leaves it out and the fit
/// warns), two payloads can. `plan --payloads 0,7` uses both; its plan and the
/// measurements synthesized on it write and read back their `payload` column exactly
/// under the robot file alone, a file without the column reads as the file's payload,
/// and identification recovers k_J with the c_J_L and the geometry, noise-free, to 1e-9.
#[test]
fn a_payload_per_pose_tells_the_stiffness_from_the_weight() {
    let dir = tempfile::tempdir().unwrap();
    let robot = lrmate_with(
        "compliance = [\"joint_2\"]\n[payload]\nmass = 1.5\ncom = [0, 0, 50]\n",
        dir.path(),
    )
    .unwrap();
    let names = robot.parameter_names();
    let k = names.iter().position(|n| n == "k_joint_2").expect("k_joint_2");
    let single = identified_set(&robot, 2011).unwrap();
    assert!(!single.kept.contains(&k), "one payload cannot identify k_joint_2");
    let two = robot.with_payload_levels(&[0.0, 7.0]).unwrap();
    let set = identified_set(&two, 2011).unwrap();
    assert!(set.kept.contains(&k) && set.kept.len() == single.kept.len() + 1);

    let outcome = payload_plan(&robot, 40, Some(vec![0.0, 7.0]), Criterion::D, None);
    let plan = outcome.plan.clone();
    let used = payloads_of(&plan);
    assert!(used.contains(&0.0) && used.contains(&7.0), "{used:?}");
    assert_eq!(outcome.to_json()["payloads"], serde_json::json!([0.0, 7.0]));
    let text = armcal::io::robot_plan_csv(&robot, &plan);
    assert!(text.starts_with("q1,q2,q3,q4,q5,q6,payload\n"), "{text}");
    let back = armcal::io::parse_robot_plan(&text, Path::new("plan.csv"), &robot).unwrap();
    // Payloads exactly; angles to rounding (degrees in the file, radians here).
    let same = |a: &Plan, b: &Plan| {
        assert_eq!(payloads_of(a), payloads_of(b));
        let gap = a
            .as_flat()
            .iter()
            .zip(b.as_flat())
            .fold(0.0f64, |g, (x, y)| g.max((x - y).abs()));
        assert!(gap < 1e-12, "{gap}");
    };
    same(&back, &plan);

    let truth = truth(&two, &set.kept, 61);
    let data = synth(&robot, &plan, &truth, 0.0, 1);
    let csv = armcal::io::robot_measurements_csv(&robot, &data);
    let read = armcal::io::parse_robot_measurements(&csv, Path::new("data.csv"), &robot).unwrap();
    same(&read.plan, &data.plan);
    // Without the column every pose carries the robot file's 1.5 kg.
    let dropped: String = csv
        .lines()
        .map(|l| {
            let mut f: Vec<&str> = l.split(',').collect();
            f.remove(6);
            f.join(",") + "\n"
        })
        .collect();
    let fixed = armcal::io::parse_robot_measurements(&dropped, Path::new("data.csv"), &robot).unwrap();
    assert!(payloads_of(&fixed.plan).iter().all(|&m| m == 1.5));

    let out = armcal::commands::identify(&robot, &read, &IdentifyRequest::default()).unwrap();
    assert_recovered(&robot, &out.params, &truth);
    let warnings = out.to_json()["warnings"].as_array().unwrap().clone();
    assert!(
        warnings.iter().all(|w| w["kind"] != "compliance_payload"),
        "{warnings:?}"
    );
    // Under the one payload the fit warns that its coefficients hold that payload.
    let one = synth(&robot, &allowed_plan(&robot, 40, 62), &truth, 0.03, 2);
    let out = armcal::commands::identify(&robot, &one, &IdentifyRequest::default()).unwrap();
    let doc = out.to_json();
    assert!(doc["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .any(|w| w["kind"] == "compliance_payload"));
}

/// With the links' masses the stiffness is seen through the torque, which grows with
/// the payload: the D-optimal design asked to choose between no payload and 6 kg puts
/// 6 kg on most poses, and is more D-efficient than a plan without payload (both
/// against the same reference, the design over both payloads, and with the same
/// design effort) by more than 10 % — the KUKA KR 6 with its inertials, A2 and A3
/// compliant.
#[test]
fn choosing_the_payload_raises_the_d_efficiency_on_an_arm_with_inertials() {
    let dir = tempfile::tempdir().unwrap();
    let robot = kuka(dir.path(), 0.0);
    let chosen = payload_plan(&robot, 30, Some(vec![0.0, 6.0]), Criterion::D, None);
    let heavy = payloads_of(&chosen.plan).iter().filter(|&&m| m == 6.0).count();
    assert!(heavy > 15, "{heavy} of 30 poses at 6 kg");
    let fixed = payload_plan(&robot, 30, None, Criterion::D, None);
    assert!(payloads_of(&fixed.plan).iter().all(|&m| m == 0.0));
    let both = robot.with_payload_levels(&[0.0, 6.0]).unwrap();
    let efficiency = |plan: &Plan| {
        armcal::commands::evaluate(&both, plan, &EvaluateRequest::default())
            .unwrap()
            .to_json()["d_efficiency"]
            .as_f64()
            .unwrap()
    };
    let (e_chosen, e_fixed) = (efficiency(&chosen.plan), efficiency(&fixed.plan));
    assert!(e_chosen > 1.1 * e_fixed, "chosen {e_chosen}, fixed {e_fixed}");
    assert!(e_chosen <= 1.0 + 1e-9, "{e_chosen}");
}

/// Klimchik's test-pose criterion with compliance: the plan designed for the worst
/// predicted error at the working poses (carrying the 5 kg they work with, which no
/// plan pose carries) predicts a smaller worst error there than the D-optimal plan of
/// the same size and payloads does.
#[test]
fn the_test_pose_criterion_works_with_compliance_and_the_working_payload() {
    let dir = tempfile::tempdir().unwrap();
    let robot = lrmate_with("compliance = [\"joint_2\"]\n", dir.path()).unwrap();
    let work: Vec<f64> = allowed_plan(&robot, 6, 71)
        .poses()
        .flat_map(|q| {
            let mut q = q.to_vec();
            *q.last_mut().unwrap() = 5.0;
            q
        })
        .collect();
    let work = Plan::from_flat(robot.n(), work).unwrap();
    let levels = Some(vec![0.0, 7.0]);
    let d = payload_plan(&robot, 30, levels.clone(), Criterion::D, None);
    let t = payload_plan(&robot, 30, levels, Criterion::Test, Some(work.clone()));
    let worst = |plan: &Plan| {
        let request = EvaluateRequest {
            test_poses: Some(work.clone()),
            ..EvaluateRequest::default()
        };
        let out = armcal::commands::evaluate(&robot, plan, &request).unwrap();
        out.test_pose_rho.unwrap().into_iter().fold(0.0, f64::max)
    };
    let (wt, wd) = (worst(&t.plan), worst(&d.plan));
    assert!(wt < wd, "test-pose plan {wt}, D plan {wd}");
}
