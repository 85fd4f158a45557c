//! Joint compliance in its lumped form (docs/theory.md §10): the levers and the sag
//! against point masses worked by hand, noise-free recovery with the geometry, the
//! held-out error of a geometry-only fit against a compliant one, the Monte Carlo
//! spread of the coefficients against their predicted σ, and compensation of the
//! deflected arm.

use armcal::commands::{identified_set, CompensateRequest, IdentifyRequest};
use armcal::io::TargetList;
use armcal::model::calibration_model::{CalibrationModel, ParamKind};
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

/// A two-link arm in a vertical plane (both axes along y, gravity along −z), with point
/// masses m₂ at the elbow and m_t at the tip and joint compliances k₁, k₂ in rad/(N·m):
/// by hand, τ₁ = g·(m₂·l₁·cos θ₁ + m_t·(l₁·cos θ₁ + l₂·cos(θ₁ + θ₂))) and
/// τ₂ = g·m_t·l₂·cos(θ₁ + θ₂) (a rotation by θ about +y takes x to (cos θ, 0, −sin θ)),
/// and the tip lands at the angles θ + k·τ. The lumped model with
/// c_{J,L} = 10⁶·k_J·m_L·g (µrad per metre, the file's unit here) gives the same point
/// to 1e-12, and a positive compliance lowers a horizontal arm.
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
    assert_eq!(names.iter().filter(|n| n.starts_with("c_")).count(), 3, "{names:?}");
    let model = robot.model();
    for (t1, t2) in [(0.0, 0.0), (0.3, -1.1), (-0.9, 2.0), (1.4, 0.4)] {
        let tau1 = g * (m2 * l1 * f64::cos(t1) + mt * (l1 * f64::cos(t1) + l2 * f64::cos(t1 + t2)));
        let tau2 = g * mt * l2 * f64::cos(t1 + t2);
        let (a1, a2) = (t1 + k1 * tau1, t1 + k1 * tau1 + t2 + k2 * tau2);
        let by_hand = [l1 * a1.cos() + l2 * a2.cos(), 0.0, 0.3 - l1 * a1.sin() - l2 * a2.sin()];
        let mut f = vec![0.0; 3];
        model.predict(&[t1, t2], &params, &mut f);
        for c in 0..3 {
            assert!(
                (f[c] - by_hand[c]).abs() < 1e-12,
                "θ = ({t1}, {t2}): {f:?} vs {by_hand:?}"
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
    let scales = robot.model().scales();
    let size = robot.spatial().unwrap().length_scale();
    for (j, (a, t)) in out.params.iter().zip(&truth).enumerate() {
        assert!((a - t).abs() * scales[j] < 1e-9 * size, "{}: {a} vs {t}", names[j]);
    }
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
    let fitted = |robot: &Robot| {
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
    let (g, m1, m2, mp) = (9.81, 12.0, 5.0, 3.0);
    let (k1, k2) = (40.0, 90.0);
    let mut params = vec![0.0; names.len()];
    params[at("k_j1")] = k1;
    params[at("k_j2")] = k2;
    assert_eq!(names.iter().filter(|n| n.starts_with("k_")).count(), 2, "{names:?}");
    let model = robot.model();
    for (t1, t2) in [(0.0, 0.0), (0.3, -1.1), (-0.9, 2.0), (1.4, 0.4)] {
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
        model.predict(&[t1, t2], &params, &mut f);
        for c in 0..3 {
            assert!(
                (f[c] - by_hand[c]).abs() < 1e-12,
                "θ = ({t1}, {t2}): {f:?} vs {by_hand:?}"
            );
        }
    }
    let doc_unit = robot.unit_of(armcal::model::calibration_model::ParamKind::TorqueCompliance);
    assert_eq!(doc_unit, "µrad/(N·m)");
}

/// A KUKA KR 6 R900 sixx written from its published dimensions with an `<inertial>` on
/// every moving link (tests/urdf/): A2's and A3's compliances k (µrad/(N·m)) and the
/// industrial recipe's geometry are recovered noise-free to 1e-9 of their size.
#[test]
fn joint_compliances_and_geometry_are_recovered_noise_free_on_an_arm_with_inertials() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = examples().join("../tests/urdf/kuka_kr6r900sixx.urdf");
    let toml = format!(
        "urdf = {:?}\nbase_link = \"base\"\ntip_link = \"tool0\"\nunit = \"mm\"\nsigma = 0.03\n\
         errors = [\"offsets\", \"base\", \"markers\"]\ncompliance = [\"joint_a2\", \"joint_a3\"]\n\
         [payload]\nmass = 4.0\ncom = [0, 0, 60]\n\
         [measure]\nkind = \"position\"\nmarkers = [[40.0, 0.0, 60.0], [-30.0, 50.0, 60.0], [-30.0, -50.0, 60.0]]\n",
        urdf.display().to_string()
    );
    let robot = armcal::io::read_robot_file(&write(dir.path(), "kuka.toml", &toml)).unwrap();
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
    let scales = robot.model().scales();
    let size = robot.spatial().unwrap().length_scale();
    for (j, (a, t)) in out.params.iter().zip(&truth).enumerate() {
        assert!((a - t).abs() * scales[j] < 1e-9 * size, "{}: {a} vs {t}", names[j]);
    }
    // The masses are known: the stiffness is told from them, and no payload warning.
    let doc = out.to_json();
    let warnings = doc["warnings"].as_array().unwrap();
    assert!(
        warnings.iter().all(|w| w["kind"] != "compliance_payload"),
        "{warnings:?}"
    );
}
