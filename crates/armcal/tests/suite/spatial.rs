//! The spatial arm end to end: the URDF reader, the identified set, noise-free
//! recovery, the calibrated URDF read back, Monte Carlo against the prediction, pool
//! designs and their certificate, and the URDF reader's refusals.

use std::path::{Path, PathBuf};

use armcal::commands::{
    identified_set, CompensateRequest, EvaluateDocument, EvaluateRequest, IdentifyOutcome, IdentifyRequest,
    PlanOutcome, PlanRequest, SimulateRequest,
};
use armcal::compensation::orientation_weight::OrientationWeighted;
use armcal::design::{DesignHooks, DesignOptions, PlanMethod};
use armcal::error::FileError;
use armcal::information::criterion::Criterion;
use armcal::io::urdf_file::{read_chain, ChainSelection};
use armcal::io::urdf_out::calibrated_urdf_text;
use armcal::io::TargetList;
use armcal::model::calibration_model::{CalibrationModel, ParamKind};
use armcal::model::jacobian_check::check_jacobians;
use armcal::model::plan::{Measurements, Plan};
use armcal::model::robot::{Errors, LengthUnit, Robot};
use armcal::model::spatial::arm::{Measure, SpatialArm};
use armcal::model::spatial::chain::log_map;

use crate::common::{allowed_plan, examples, lrmate_with, spread_matches_prediction, synth, write};
use nalgebra::{DMatrix, Point3};
use rand::{Rng, SeedableRng};

/// A robot file of examples/ (a spatial robot).
type SpatialRobot = Robot;

fn arm(robot: &Robot) -> &SpatialArm {
    robot.spatial().expect("a spatial robot")
}

fn sigma(robot: &Robot) -> f64 {
    robot.sigma().expect("a spatial robot has a sigma")
}

fn identify(robot: &Robot, data: &Measurements) -> IdentifyOutcome {
    armcal::commands::identify(robot, data, &IdentifyRequest::default()).unwrap()
}

fn evaluate(robot: &Robot, plan: &Plan, test: Option<&Plan>) -> EvaluateDocument {
    let request = EvaluateRequest {
        test_poses: test.cloned(),
        ..EvaluateRequest::default()
    };
    armcal::commands::evaluate(robot, plan, &request).unwrap().document()
}

fn design(robot: &Robot, request: &PlanRequest) -> PlanOutcome {
    armcal::commands::plan(robot, request, &DesignHooks::default()).unwrap()
}

fn ur5(file: &str) -> SpatialRobot {
    armcal::io::read_robot_file(&examples().join(file)).expect("the example robot reads")
}

/// The robot's arm on its identified set (`identified_set` at seed 2011): the model
/// `plan`, `identify` and `simulate` work on.
fn identified_model(robot: &SpatialRobot) -> armcal::model::subset::Subset<'_, SpatialArm> {
    armcal::model::subset::Subset {
        model: arm(robot),
        kept: identified_set(robot, 2011).unwrap().kept,
    }
}

fn random_plan(robot: &SpatialRobot, m: usize, seed: u64) -> Plan {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let rows: Vec<Vec<f64>> = (0..m)
        .map(|_| {
            robot
                .model()
                .joints()
                .iter()
                .map(|r| rng.random_range(r.min..r.max))
                .collect()
        })
        .collect();
    Plan::from_rows(robot.n(), &rows).unwrap()
}

/// Random errors on the identified set (fixed ones zero): 0.5 length units, 0.05°.
fn random_truth(robot: &SpatialRobot, kept: &[usize], seed: u64) -> Vec<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let layout = robot.model().layout();
    let mut truth = vec![0.0; layout.len()];
    for &k in kept {
        truth[k] = match layout.params[k].kind {
            ParamKind::Angle => rng.random_range(-0.05f64..0.05).to_radians(),
            _ => rng.random_range(-0.5..0.5),
        };
    }
    truth
}

/// The rank of the regressor by an independent route: central finite differences of
/// the prediction (not the analytic Jacobian), column-scaled, SVD with the
/// tolerance ε·max(rows, p)·σ_max.
fn fd_rank(robot: &SpatialRobot, plan: &Plan) -> usize {
    let arm = arm(robot);
    let (d, p) = (arm.obs_dim(), arm.param_count());
    let noise = robot.noise(sigma(robot));
    let w_scale: Vec<f64> = (0..d).map(|c| 1.0 / noise.device[(c, c)].sqrt()).collect();
    let mut w = DMatrix::zeros(d * plan.m(), p);
    let (mut fp, mut fm, mut r) = (vec![0.0; d], vec![0.0; d], vec![0.0; d]);
    for (i, q) in plan.poses().enumerate() {
        for j in 0..p {
            let h = 1e-6;
            let (mut a, mut b) = (vec![0.0; p], vec![0.0; p]);
            a[j] = h;
            b[j] = -h;
            arm.predict(q, &a, &mut fp);
            arm.predict(q, &b, &mut fm);
            arm.residual(&fp, &fm, &mut r);
            for c in 0..d {
                w[(i * d + c, j)] = r[c] / (2.0 * h) * w_scale[c];
            }
        }
    }
    for j in 0..p {
        let n = w.column(j).norm();
        if n > 0.0 {
            w.column_mut(j).unscale_mut(n);
        }
    }
    let sv = w.singular_values();
    // Finite differences carry ~1e-10 relative error: a tolerance of 1e-7·σ_max
    // separates the true zeros from the smallest true singular value.
    let tol = 1e-7 * sv.max();
    sv.iter().filter(|&&s| s > tol).count()
}

/// The UR5's identified set: the count agrees with an independent computation (SVD of
/// a finite-difference regressor) and with the theory of minimal parameter sets:
/// 4R + 2P + 6 = 30 for a full pose of a 6R arm, 3 fewer (the tool's orientation is
/// not seen) for one marker; every parameter left out is absorbed by some identified one.
#[test]
fn ur5_identified_set_matches_theory_and_an_independent_rank() {
    for (file, expected) in [("ur5.toml", 27), ("ur5-pose.toml", 30)] {
        let robot = ur5(file);
        let set = identified_set(&robot, 2011).unwrap();
        assert_eq!(set.kept.len(), expected, "{file}");
        assert_eq!(fd_rank(&robot, &random_plan(&robot, 100, 9)), expected, "{file}");
        assert_eq!(set.kept.len() + set.fixed.len(), arm(&robot).param_count());
        assert!(set.fixed.iter().all(|f| !f.absorbed_into.is_empty()), "{file}");
    }
}

/// Noise-free measurements of random errors on the identified set are recovered to
/// about 1e-9 (relative to the errors' size), for position and pose measurements.
#[test]
fn noise_free_recovery() {
    for file in ["ur5.toml", "ur5-pose.toml"] {
        let robot = ur5(file);
        let set = identified_set(&robot, 2011).unwrap();
        let truth = random_truth(&robot, &set.kept, 4);
        let plan = random_plan(&robot, 60, 5);
        let data = synth(&robot, &plan, &truth, 0.0, 1);
        let out = identify(&robot, &data);
        let scales = arm(&robot).scales();
        for (j, (a, b)) in out.params.iter().zip(&truth).enumerate() {
            assert!(
                (a - b).abs() * scales[j] < 1e-9 * arm(&robot).length_scale(),
                "{file} {j}: {a} vs {b}"
            );
        }
        assert!(out.summary.rms_residual < 1e-9);
    }
}

/// Validation on held-out poses: with the true errors the calibrated model's error is
/// zero and the nominal one is the displacement the errors cause; identified from noisy
/// data, the calibrated error is the noise's (RMS of a point's distance σ√3, with
/// 120 coordinates: within ±40 %, more than 5 standard deviations of the χ² RMS) and
/// far below the nominal one.
#[test]
fn held_out_validation_of_a_spatial_calibration() {
    for file in ["ur5.toml", "ur5-pose.toml"] {
        let robot = ur5(file);
        let set = identified_set(&robot, 2011).unwrap();
        let truth = random_truth(&robot, &set.kept, 21);
        let held_out = synth(&robot, &random_plan(&robot, 40, 22), &truth, 0.0, 3);
        let exact = armcal::estimate::validation::validate(&robot, &truth, &held_out).unwrap();
        assert_eq!(exact.m, 40);
        assert!(exact.calibrated.max < 1e-9, "{file}: {:?}", exact.calibrated);
        // The nominal error at each pose, from the forward kinematics directly.
        let d = arm(&robot).obs_dim();
        let zero = vec![0.0; truth.len()];
        let mut worst: f64 = 0.0;
        for q in held_out.plan.poses() {
            let (mut a, mut b): (Vec<f64>, Vec<f64>) = (vec![0.0; d], vec![0.0; d]);
            arm(&robot).predict(q, &truth, &mut a);
            arm(&robot).predict(q, &zero, &mut b);
            worst = worst.max(((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt());
        }
        assert!(
            (exact.nominal.max - worst).abs() < 1e-9 * worst,
            "{file}: {} vs {worst}",
            exact.nominal.max
        );
        let data = synth(&robot, &random_plan(&robot, 60, 23), &truth, sigma(&robot), 4);
        let noisy = synth(&robot, &random_plan(&robot, 40, 24), &truth, sigma(&robot), 5);
        let request = IdentifyRequest {
            validate: Some(noisy),
            ..IdentifyRequest::default()
        };
        let out = armcal::commands::identify(&robot, &data, &request).unwrap();
        let v = out.validation.as_ref().unwrap();
        let expected = sigma(&robot) * 3f64.sqrt();
        assert!(
            v.calibrated.rms > 0.6 * expected && v.calibrated.rms < 1.4 * expected,
            "{file}: calibrated RMS {} vs σ√3 = {expected}",
            v.calibrated.rms
        );
        assert!(v.improvement_percent > 80.0, "{file}: {}", v.improvement_percent);
    }
}

/// The orientation-weighted pose model of `compensate` is a model in its own right:
/// its Jacobians are those of its observations (t, L·ρ), by central differences.
#[test]
fn orientation_weighted_model_jacobians_match_finite_differences() {
    let robot = ur5("ur5-pose.toml");
    let weighted = OrientationWeighted {
        model: arm(&robot),
        length: arm(&robot).length_scale(),
    };
    let set = identified_set(&robot, 2011).unwrap();
    let truth = random_truth(&robot, &set.kept, 31);
    for q in random_plan(&robot, 5, 32).poses() {
        let c = check_jacobians(&weighted, q, &truth);
        assert!(c.param < 1e-6 && c.joint < 1e-6, "{c:?}");
    }
}

/// Pose compensation meets its tolerance on both the position and L·‖Δρ‖, checked on
/// the calibrated model directly; the default is ε^{3/4}·L; a tolerance that is not a
/// positive length is refused.
#[test]
fn pose_compensation_meets_its_tolerance() {
    let robot = ur5("ur5-pose.toml");
    let set = identified_set(&robot, 2011).unwrap();
    let truth = random_truth(&robot, &set.kept, 33);
    let length = arm(&robot).length_scale();
    let plan = random_plan(&robot, 6, 34);
    let targets: Vec<Vec<f64>> = plan
        .poses()
        .map(|q| {
            let mut f = vec![0.0; 6];
            arm(&robot).predict(q, &truth, &mut f);
            f
        })
        .collect();
    for (tolerance, bound) in [(Some(1e-3), 1e-3), (None, f64::EPSILON.powf(0.75) * length)] {
        let request = CompensateRequest {
            targets: TargetList {
                targets: targets.clone(),
                seeds: None,
            },
            tolerance,
        };
        let out = armcal::commands::compensate(&robot, &Errors::of(truth.clone()), &request).unwrap();
        for (c, t) in out.commands.iter().zip(&targets) {
            let q = c.q.as_ref().unwrap_or_else(|| panic!("unreached: {c:?}"));
            let (mut f, mut r) = (vec![0.0; 6], vec![0.0; 6]);
            arm(&robot).predict(q, &truth, &mut f);
            arm(&robot).residual(t, &f, &mut r);
            let dt: f64 = (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt();
            let dr: f64 = (r[3] * r[3] + r[4] * r[4] + r[5] * r[5]).sqrt();
            assert!(dt <= bound && length * dr <= bound, "{dt} mm, {dr} rad against {bound}");
        }
    }
    let bad = CompensateRequest {
        targets: TargetList {
            targets: targets.clone(),
            seeds: None,
        },
        tolerance: Some(-1.0),
    };
    assert!(armcal::commands::compensate(&robot, &Errors::of(truth), &bad).is_err());
}

/// `plan --target-*` on a spatial robot: the plan found predicts every length
/// parameter within X and every angle within Y (by `evaluate`'s own prediction), and the
/// same design with one pose fewer does not.
#[test]
fn target_accuracy_gives_the_least_poses_that_reach_it() {
    let robot = ur5("ur5.toml");
    let request = PlanRequest {
        options: DesignOptions {
            method: PlanMethod::Optimize,
            criterion: Criterion::D,
            starts: 2,
            seed: 3,
            certify: false,
            ..DesignOptions::default()
        },
        target_dl_std: Some(0.04),
        target_dtheta_std_deg: Some(0.016),
        ..PlanRequest::default()
    };
    let reaches = |plan: &Plan| {
        let doc = evaluate(&robot, plan, None);
        doc.predicted
            .unwrap()
            .parameters
            .iter()
            .all(|p| p.std <= if p.name.contains("_phi") { 0.016 } else { 0.04 })
    };
    let out = design(&robot, &request);
    let m = out.plan.m();
    assert_eq!(out.chosen_m, Some(m));
    assert!(reaches(&out.plan), "{m} poses");
    let fewer = design(
        &robot,
        &PlanRequest {
            points: Some(m - 1),
            target_dl_std: None,
            target_dtheta_std_deg: None,
            ..request.clone()
        },
    );
    assert!(!reaches(&fewer.plan), "{} poses reach it too", m - 1);
}

/// The calibrated URDF, read back by the URDF reader, reproduces the calibrated
/// forward kinematics to 1e-9 (length unit) at the markers and the tool frame.
#[test]
fn calibrated_urdf_round_trip() {
    for file in ["ur5.toml", "ur5-pose.toml"] {
        let robot = ur5(file);
        let set = identified_set(&robot, 2011).unwrap();
        let truth = random_truth(&robot, &set.kept, 8);
        // Include parameters that are not identified too: the URDF carries any vector.
        let mut params = truth.clone();
        for f in &set.fixed {
            params[f.index] = 1e-3 * (f.index as f64 + 1.0);
        }
        let text = calibrated_urdf_text(&robot, &params, LengthUnit::Mm).unwrap();
        let tip = if arm(&robot).measure == Measure::Pose {
            "armcal_tool"
        } else {
            "armcal_marker1"
        };
        let back = read_chain(
            &text,
            Path::new("calibrated.urdf"),
            &ChainSelection {
                base_link: Some("base_link".into()),
                tip_link: Some(tip.into()),
                per_metre: robot.unit().unwrap().per_metre(),
            },
        )
        .unwrap();
        let d = arm(&robot).obs_dim();
        for q in random_plan(&robot, 20, 3).poses() {
            let mut f = vec![0.0; d];
            arm(&robot).predict(q, &params, &mut f);
            let frame = back.chain.forward(q);
            let p = frame * Point3::origin();
            for c in 0..3 {
                assert!((p[c] - f[c]).abs() < 1e-9, "{file}: {} vs {}", p[c], f[c]);
            }
            if d == 6 {
                let rho = log_map(&frame.rotation);
                for c in 0..3 {
                    assert!((rho[c] - f[3 + c]).abs() < 1e-9);
                }
            }
        }
    }
}

/// The Monte Carlo spread of every identified parameter agrees with the predicted
/// σ: with N trials the sample standard deviation has relative standard error
/// 1/√(2(N − 1)); the test allows 5 of them (a 1-in-3·10⁶ miss per parameter) plus 2 %
/// for the nonlinearity of the model at σ.
#[test]
fn monte_carlo_spread_matches_prediction() {
    let robot = ur5("ur5.toml");
    let set = identified_set(&robot, 2011).unwrap();
    let truth = random_truth(&robot, &set.kept, 12);
    let plan = random_plan(&robot, 40, 13);
    spread_matches_prediction(&robot, &plan, truth, 400);
}

/// A pool design: certified, never beaten by its bound, and at least as good as the
/// best of 200 random subsets of the pool.
#[test]
fn pool_design_is_certified() {
    let robot = ur5("ur5.toml");
    let pool = random_plan(&robot, 200, 21);
    let out = design(
        &robot,
        &PlanRequest {
            points: Some(30),
            options: DesignOptions {
                starts: 2,
                seed: 1,
                ..DesignOptions::default()
            },
            candidates: Some(pool.clone()),
            ..PlanRequest::default()
        },
    )
    .document();
    assert_eq!(out.efficiency_bound_kind, Some("certified"));
    let (eff, bound) = (out.d_efficiency.unwrap(), out.efficiency_bound.unwrap());
    assert!(bound <= eff + 1e-12 && eff <= 1.0 + 1e-9, "{bound} {eff}");
    assert!(eff > 0.9, "{eff}");
    // evaluate measures against the same reference: the same efficiency.
    let request = EvaluateRequest {
        candidates: Some(pool),
        seed: 1,
        ..EvaluateRequest::default()
    };
    let plan = robot.plan_from_rows(&out.poses.concat()).unwrap();
    let e = armcal::commands::evaluate(&robot, &plan, &request).unwrap().document();
    assert!(
        (e.d_efficiency.unwrap() - eff).abs() < 1e-9 * eff,
        "{:?} vs {eff}",
        e.d_efficiency
    );
}

fn robot_with(urdf: &str, extra: &str) -> Result<SpatialRobot, FileError> {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "r.urdf", urdf);
    let toml = format!("urdf = \"r.urdf\"\n{extra}");
    armcal::io::parse_robot_file(&toml, &write(dir.path(), "r.toml", &toml))
}

const TWO_LINK: &str = r#"<robot name="t">
  <link name="a"/>
  <link name="b"/>
  <link name="c"/>
  <joint name="j1" type="revolute">
    <parent link="a"/><child link="b"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="JTYPE">
    <parent link="b"/><child link="c"/>
    <origin xyz="0.3 0 0"/><axis xyz="AXIS"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>"#;

fn two_link(kind: &str, axis: &str) -> String {
    TWO_LINK.replace("JTYPE", kind).replace("AXIS", axis)
}

/// Bad URDFs are refused with the file, the line of the joint at fault, and what is
/// wrong; none panics.
#[test]
fn bad_urdfs_are_refused_clearly() {
    let cases: Vec<(String, &str, &str)> = vec![
        (two_link("revolute", "0 0 2"), "", "has length 2"),
        (two_link("floating", "0 0 1"), "", "is floating"),
        (two_link("planar", "0 0 1"), "", "is planar"),
        (
            two_link("revolute", "0 0 1").replace("</joint>\n</robot>", "<mimic joint=\"j1\"/></joint>\n</robot>"),
            "",
            "mimics `j1`",
        ),
        (two_link("revolute", "0 0 1"), "tip_link = \"nope\"", "`tip_link` names link `nope`"),
        (
            two_link("revolute", "0 0 1").replace("<link name=\"c\"/>", "<link name=\"c\"/>\n  <xacro:property name=\"l\" value=\"1\"/>"),
            "",
            "`<xacro:property` is a xacro construct",
        ),
        (
            two_link("revolute", "0 0 1").replace("0.3 0 0", "${l} 0 0"),
            "",
            "`${l}` is a xacro construct",
        ),
        ("<robot name=\"x\"><link name=\"a\"/>".to_string(), "", "not a valid URDF"),
        (
            two_link("revolute", "0 0 1").replace(
                "</robot>",
                "<link name=\"d\"/><joint name=\"j3\" type=\"fixed\"><parent link=\"b\"/><child link=\"d\"/></joint></robot>",
            ),
            "",
            "branches",
        ),
    ];
    for (urdf, extra, needle) in cases {
        let e = robot_with(&urdf, extra).expect_err(needle);
        let msg = e.to_string();
        assert!(msg.contains(needle), "{msg} lacks {needle}");
        assert!(msg.contains("r.urdf:"), "{msg} names no file");
    }
    // A plain URDF as xacro writes it (vendors' packages ship them so): the namespace
    // declaration and the comment naming the xacro source, `${…}` in a comment included.
    let generated = two_link("revolute", "0 0 1").replace(
        "<robot name=\"t\">",
        "<?xml version=\"1.0\"?>\n<!-- This document was autogenerated by xacro from t.urdf.xacro; ${prefix} -->\n<robot xmlns:xacro=\"http://www.ros.org/wiki/xacro\" name=\"t\">",
    );
    assert_eq!(arm(&robot_with(&generated, "").unwrap()).n(), 2);
    // The line is the construct's (j2's origin).
    let e = robot_with(&two_link("revolute", "0 0 1").replace("0.3 0 0", "${l} 0 0"), "").unwrap_err();
    assert!(e.to_string().contains("r.urdf:12:"), "{e}");
    // The line is the joint's.
    let e = robot_with(&two_link("revolute", "0 0 2"), "").unwrap_err();
    assert!(e.to_string().contains("r.urdf:10:"), "{e}");
    // A good file reads, with its limits and its prismatic joint.
    let r = robot_with(&two_link("prismatic", "1 0 0"), "").unwrap();
    assert_eq!(arm(&r).n(), 2);
    assert!((arm(&r).chain.ranges[1].max - 1000.0).abs() < 1e-9);
}

/// The independent count of FIGAROH (23 base parameters for the position of tool0,
/// 26 for its pose, measured with figaroh 1.0.2 on `examples/ur5.urdf`) is that of
/// its parameterisation: six placement errors per joint, no base or tool frame, the
/// point at tool0's origin (on the flange axis). armcal's rank on the same columns
/// agrees; its own set adds the base, tool and marker frames, which raise the rank
/// to 27 (a marker off the axis) and 30.
#[test]
fn figaroh_parameterisation_gives_figaroh_counts() {
    use armcal::information::identifiable_set::{identifiable_set, IdentifiabilityOptions};
    use armcal::model::subset::Subset;
    let urdf = examples().join("ur5.urdf");
    for (measure, expected) in [
        ("kind = \"position\"\nmarkers = [[0.0, 0.0, 0.0]]", 23),
        ("kind = \"pose\"", 26),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let toml = format!(
            "urdf = {:?}\ntip_link = \"tool0\"\n[measure]\n{measure}\n",
            urdf.display().to_string()
        );
        let robot = armcal::io::parse_robot_file(&toml, &write(dir.path(), "r.toml", &toml)).unwrap();
        let names = arm(&robot).layout().names();
        let joints_only: Vec<usize> = (0..names.len())
            .filter(|&k| !names[k].ends_with("_base") && !names[k].ends_with("_tool") && !names[k].contains("_marker"))
            .collect();
        assert_eq!(joints_only.len(), 36);
        let model = Subset {
            model: arm(&robot),
            kept: joints_only,
        };
        let noise = robot.noise(sigma(&robot));
        let set = identifiable_set(&model, Some(&noise), &IdentifiabilityOptions::default());
        assert_eq!(set.kept.len(), expected, "{measure}");
    }
}

/// A planar arm's calibrated URDF (`identify --urdf-out` for planar arms), read back by
/// the URDF reader, reproduces model (1) with the errors, base offset included, to
/// 1e-9 at `armcal_marker1`, in the plane z = 0.
#[test]
fn planar_urdf_reproduces_the_planar_model() {
    use armcal::model::planar::kinematics::position;
    use armcal::{GeometricErrors, PlanarArm, PlanarArmSpec};
    let d = 150f64.to_radians();
    let arm = PlanarArm::new(PlanarArmSpec {
        lengths: vec![260.0, 180.0, 120.0, 100.0],
        joint_min: Some(vec![-std::f64::consts::PI, -d, -d, -d]),
        joint_max: Some(vec![std::f64::consts::PI, d, d, d]),
        base_offset: true,
        ..PlanarArmSpec::default()
    })
    .unwrap();
    let errors = GeometricErrors {
        dl: vec![1.5, -0.6, -0.4, 0.7],
        dq: [0.5f64, -0.5, 0.7, -0.3].iter().map(|v| v.to_radians()).collect(),
        base: Some([3.0, -2.0]),
    };
    let text = calibrated_urdf_text(&Robot::from_arm(arm.clone()), &errors.to_params(&arm), LengthUnit::Mm).unwrap();
    let back = read_chain(
        &text,
        Path::new("planar.urdf"),
        &ChainSelection {
            base_link: None,
            tip_link: None,
            per_metre: 1000.0,
        },
    )
    .unwrap();
    assert_eq!(back.chain.tip_link, "armcal_marker1");
    assert!((back.chain.ranges[1].max - d).abs() < 1e-12 && back.chain.ranges[0].is_full());
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for _ in 0..50 {
        let q: Vec<f64> = (0..4)
            .map(|j| rng.random_range(-d..d) * if j == 0 { 1.2 } else { 1.0 })
            .collect();
        let p = back.chain.forward(&q) * Point3::origin();
        let expected = position(&arm, &q, Some(&errors));
        assert!(
            (p.x - expected[0]).abs() < 1e-9 && (p.y - expected[1]).abs() < 1e-9 && p.z.abs() < 1e-12,
            "{p} vs {expected:?}"
        );
    }
}

/// Pose measurements survive the CSV: roll, pitch, yaw in degrees to rotation vectors
/// and back reproduce the observations to 1e-9, rotations near a half turn included;
/// and noise-free pose data written as CSV identify the errors exactly.
#[test]
fn pose_measurements_round_trip_through_csv() {
    let robot = ur5("ur5-pose.toml");
    let set = identified_set(&robot, 2011).unwrap();
    let truth = random_truth(&robot, &set.kept, 31);
    let plan = random_plan(&robot, 50, 32);
    let data = synth(&robot, &plan, &truth, 0.0, 1);
    let text = armcal::io::robot_measurements_csv(&robot, &data);
    let back = armcal::io::parse_robot_measurements(&text, Path::new("m.csv"), &robot).unwrap();
    let mut r = [0.0; 6];
    let mut worst: f64 = 0.0;
    for i in 0..plan.m() {
        arm(&robot).residual(
            &back.observations[6 * i..6 * i + 6],
            &data.observations[6 * i..6 * i + 6],
            &mut r,
        );
        worst = worst.max(r.iter().fold(0.0f64, |a, v| a.max(v.abs())));
        // Rotation vectors near π are in the data (a wide random plan has them).
    }
    assert!(worst < 1e-9, "{worst}");
    let angles: Vec<f64> = data
        .observations
        .chunks(6)
        .map(|o| (o[3] * o[3] + o[4] * o[4] + o[5] * o[5]).sqrt())
        .collect();
    assert!(
        angles.iter().any(|&a| a > 2.5),
        "no large rotation in the plan: {angles:?}"
    );
    let out = identify(&robot, &back);
    let scales = arm(&robot).scales();
    for (j, (a, b)) in out.params.iter().zip(&truth).enumerate() {
        assert!((a - b).abs() * scales[j] < 1e-7, "{j}: {a} vs {b}");
    }
}

/// The predicted position error at the plan's own poses obeys the hat-matrix identity:
/// Σ_i tr(J_i·C·J_iᵀ) = σ²·tr(H) = σ²·p with C = σ²(ΣJᵀJ)⁻¹, so with one marker
/// Σ_i σ_i² = σ²·p/3 (σ_i² = tr(J_i·C·J_iᵀ)/3).
#[test]
fn predicted_error_at_the_plan_poses_sums_to_p() {
    let robot = ur5("ur5.toml");
    let plan = random_plan(&robot, 40, 17);
    let doc = evaluate(&robot, &plan, Some(&plan));
    let tp = doc.test_poses.unwrap();
    let total: f64 = tp.std.iter().map(|s| s * s).sum();
    let expected = sigma(&robot) * sigma(&robot) * doc.p as f64 / 3.0;
    assert!((total - expected).abs() < 1e-9 * expected, "{total} vs {expected}");
    assert!(tp.worst >= tp.rms && tp.m == 40);
}

/// The test-pose criterion: its plan's worst predicted error at the test poses is no
/// larger than that of the D plan of the same seed (each start continues from the D
/// exchange), and on this UR5 it is strictly smaller.
#[test]
fn test_pose_plan_beats_the_d_plan_at_its_test_poses() {
    use armcal::design::exchange::{exchange, exchange_for_test_poses, ExchangeOptions};
    let robot = ur5("ur5.toml");
    let model = identified_model(&robot);
    let noise = robot.noise(sigma(&robot));
    // Test poses in a corner of the workspace: the first three joints near their limits.
    let test = Plan::from_rows(
        6,
        &[
            vec![2.5, -2.0, 2.2, 0.3, 1.0, 0.0],
            vec![2.7, -1.8, 2.5, -0.4, 1.3, 0.5],
            vec![2.3, -2.3, 2.0, 0.8, 0.7, -0.5],
        ],
    )
    .unwrap();
    let opts = ExchangeOptions {
        starts: 2,
        sweeps: 6,
        seed: 4,
        ..ExchangeOptions::default()
    };
    let d = exchange(&model, 30, Some(&noise), &opts).unwrap();
    let t = exchange_for_test_poses(&model, 30, Some(&noise), &test, &opts).unwrap();
    let worst = |plan: &Plan| evaluate(&robot, plan, Some(&test)).test_poses.unwrap().worst;
    let (wd, wt) = (worst(&d.plan), worst(&t.plan));
    assert!(wt <= wd * (1.0 + 1e-9), "test plan {wt} vs D plan {wd}");
    assert!(wt < 0.99 * wd, "no gain at the test poses: {wt} vs {wd}");
}

/// A marker of four numbers is refused, not truncated to three; and a robot none of
/// whose errors moves what it measures (one joint's offset, the marker on its axis) is
/// refused with what to check by every command, where it used to panic.
#[test]
fn robot_files_that_cannot_be_calibrated_are_refused() {
    let e = robot_with(
        &two_link("revolute", "0 0 1"),
        "[measure]\nkind = \"position\"\nmarkers = [[10.0, 20.0, 30.0, 99999.0]]\n",
    )
    .unwrap_err();
    assert!(e.to_string().contains("expected a list of 3 numbers, found 4"), "{e}");
    let one = r#"<robot name="one"><link name="a"/><link name="b"/>
  <joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"#;
    let robot = robot_with(one, "errors = \"offsets\"\n").unwrap();
    let plan = Plan::from_rows(1, &[[0.1], [0.5], [-0.7]]).unwrap();
    let nothing = |e: armcal::Error| {
        assert!(matches!(e, armcal::Error::NothingIdentifiable), "{e}");
        assert!(
            e.is_input_error() && e.to_string().contains("is the marker on the axis"),
            "{e}"
        );
    };
    nothing(armcal::commands::evaluate(&robot, &plan, &EvaluateRequest::default()).unwrap_err());
    nothing(
        armcal::commands::plan(
            &robot,
            &PlanRequest {
                points: Some(4),
                ..PlanRequest::default()
            },
            &DesignHooks::default(),
        )
        .unwrap_err(),
    );
    let data = Measurements::from_observations(plan.clone(), vec![0.0; 9]).unwrap();
    nothing(armcal::commands::identify(&robot, &data, &IdentifyRequest::default()).unwrap_err());
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let request = SimulateRequest {
        trials: 10,
        ..SimulateRequest::default()
    };
    nothing(armcal::commands::simulate(&robot, &plan, &Errors::of(vec![0.0]), &request, &|_| {}, &cancel).unwrap_err());
}

/// σ̂ of every robot is σ times the scale of the whitened residuals: with pose data
/// (σ on lengths, σ_angle on angles) the scale is 1 to within its χ² spread, 5/√(2·dof)
/// with dof = d·m − p, and σ̂ is in the length unit whatever the unit of the angles (it
/// was the unweighted RSS of mm and rad, 0.6σ on the UR5); and it does not depend on
/// the robot file's length unit.
#[test]
fn sigma_hat_is_sigma_for_pose_data_in_any_unit() {
    let robot = ur5("ur5-pose.toml");
    let set = identified_set(&robot, 2011).unwrap();
    let truth = random_truth(&robot, &set.kept, 51);
    let plan = random_plan(&robot, 60, 52);
    let data = synth(&robot, &plan, &truth, sigma(&robot), 53);
    let out = identify(&robot, &data);
    let dof = out.summary.dof as f64;
    let scale = out.summary.sigma_scale.unwrap();
    assert!(
        (scale - 1.0).abs() < 5.0 / (2.0 * dof).sqrt(),
        "scale {scale} with {dof} degrees of freedom"
    );
    assert_eq!(out.summary.sigma_hat, Some(scale * sigma(&robot)));
    assert!(out.warnings.is_empty(), "{:?}", out.warnings);
    // The same arm with every length in metres: the same scale, σ̂ in metres.
    let dir = tempfile::tempdir().unwrap();
    let toml = std::fs::read_to_string(examples().join("ur5-pose.toml"))
        .unwrap()
        .replace(
            "urdf = \"ur5.urdf\"",
            &format!(
                "urdf = {:?}\nunit = \"m\"",
                examples().join("ur5.urdf").display().to_string()
            ),
        )
        .replace("sigma = 0.05 ", "sigma = 0.00005 ");
    let metres = armcal::io::parse_robot_file(&toml, &write(dir.path(), "m.toml", &toml)).unwrap();
    let rows: Vec<f64> = robot
        .measurement_rows(&data)
        .into_iter()
        .flat_map(|mut r| {
            for v in &mut r[6..9] {
                *v /= 1000.0;
            }
            r
        })
        .collect();
    let in_metres = metres.measurements_from_rows(&rows).unwrap();
    let out_m = identify(&metres, &in_metres);
    let scale_m = out_m.summary.sigma_scale.unwrap();
    assert!((scale_m / scale - 1.0).abs() < 1e-6, "{scale_m} vs {scale}");
    assert!((out_m.summary.sigma_hat.unwrap() * 1000.0 / out.summary.sigma_hat.unwrap() - 1.0).abs() < 1e-6);
}

/// A spatial calibration gets the planar one's warnings: data 4.5 times noisier than
/// the robot file's σ; and data in metres read by a robot file in mm (the UR5 case of
/// issue 22: an elbow "error" of hundreds of mm) warns of a large error and names the
/// length unit, with the nominal residual beside it.
#[test]
fn spatial_identify_warns() {
    let robot = ur5("ur5.toml");
    let set = identified_set(&robot, 2011).unwrap();
    let truth = random_truth(&robot, &set.kept, 61);
    let plan = random_plan(&robot, 60, 62);
    let noisy = synth(&robot, &plan, &truth, 4.5 * sigma(&robot), 63);
    let out = identify(&robot, &noisy);
    let sh = out.summary.sigma_hat.unwrap();
    assert!((sh / (4.5 * sigma(&robot)) - 1.0).abs() < 0.2, "σ̂ = {sh}");
    assert!(out.warnings.iter().any(|w| w.kind() == "sigma"), "{:?}", out.warnings);
    let clean = synth(&robot, &plan, &truth, sigma(&robot), 64);
    let rows: Vec<f64> = robot
        .measurement_rows(&clean)
        .into_iter()
        .flat_map(|mut r| {
            for v in &mut r[6..9] {
                *v /= 1000.0;
            }
            r
        })
        .collect();
    let wrong = robot.measurements_from_rows(&rows).unwrap();
    match armcal::commands::identify(&robot, &wrong, &IdentifyRequest::default()) {
        Ok(out) => {
            assert!(
                out.warnings
                    .iter()
                    .any(|w| w.kind() == "large_error" && w.to_string().contains("length unit")),
                "{:?}",
                out.warnings
            );
            assert!(
                out.summary.nominal_rms_residual > 100.0,
                "{}",
                out.summary.nominal_rms_residual
            );
        }
        Err(e) => assert!(e.to_string().contains("converge"), "{e}"),
    }
}

/// ROS-Industrial's `base`: a fixed child of `base_link` (turned by π about z), and
/// the frame a robot controller reports in. A chain from `base` to `tool0` crosses
/// that fixed joint upward: its forward kinematics is T_base_link→base⁻¹ times the
/// chain from `base_link` (to 1e-12), and its calibrated URDF reproduces the calibrated
/// model to 1e-9 from `base`, base error included. A base below a moving joint that
/// is not on the way to the tip is refused, naming the joint.
#[test]
fn a_base_above_the_chain_is_crossed_upward() {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let urdf = std::fs::read_to_string(examples.join("ur5.urdf")).unwrap().replace(
        "</robot>",
        r#"  <link name="base"/>
  <joint name="base_link-base_fixed_joint" type="fixed">
    <!-- ROS-I convention: 'base' is the controller's base frame -->
    <origin xyz="0 0 0.01" rpy="0 0 3.141592653589793"/>
    <parent link="base_link"/>
    <child link="base"/>
  </joint>
</robot>"#,
    );
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "ur5.urdf", &urdf);
    let toml = |base: &str| {
        format!(
            "urdf = \"ur5.urdf\"\nbase_link = \"{base}\"\ntip_link = \"tool0\"\nsigma = 0.05\n[measure]\nkind = \"pose\"\n"
        )
    };
    let read = |base: &str| {
        let t = toml(base);
        armcal::io::parse_robot_file(&t, &write(dir.path(), &format!("{base}.toml"), &t)).unwrap()
    };
    let (from_base, from_link) = (read("base"), read("base_link"));
    let shift = armcal::model::spatial::chain::placement(&[0.0, 0.0, 10.0, 0.0, 0.0, std::f64::consts::PI]);
    for q in random_plan(&from_link, 20, 4).poses() {
        let a = arm(&from_base).chain.forward(q);
        let b = shift.inverse() * arm(&from_link).chain.forward(q);
        assert!((a.to_homogeneous() - b.to_homogeneous()).amax() < 1e-12);
    }
    // The calibrated URDF from `base`, with every error (the base's too).
    let set = identified_set(&from_base, 2011).unwrap();
    let mut params = random_truth(&from_base, &set.kept, 9);
    params[..6].copy_from_slice(&[0.4, -0.3, 0.2, 0.01, -0.02, 0.015]);
    let text = calibrated_urdf_text(&from_base, &params, LengthUnit::Mm).unwrap();
    let back = read_chain(
        &text,
        Path::new("calibrated.urdf"),
        &ChainSelection {
            base_link: Some("base".into()),
            tip_link: Some("armcal_tool".into()),
            per_metre: 1000.0,
        },
    )
    .unwrap();
    for q in random_plan(&from_base, 20, 5).poses() {
        let mut f = vec![0.0; 6];
        arm(&from_base).predict(q, &params, &mut f);
        let frame = back.chain.forward(q);
        let p = frame * Point3::origin();
        let rho = log_map(&frame.rotation);
        for c in 0..3 {
            assert!((p[c] - f[c]).abs() < 1e-9, "{} vs {}", p[c], f[c]);
            assert!((rho[c] - f[3 + c]).abs() < 1e-9);
        }
    }
    // A base below wrist_1_joint, with tool0 on another branch below shoulder_lift.
    let t = "urdf = \"ur5.urdf\"\nbase_link = \"wrist_1_link\"\ntip_link = \"upper_arm_link\"\n";
    let e = armcal::io::parse_robot_file(t, &write(dir.path(), "w.toml", t))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`wrist_1_link` is below moving joint `wrist_1_joint`"),
        "{e}"
    );
}

/// Real inputs (issue 23): coupled readings, error groups, `fixed`, priors, and vendors'
/// URDFs as they ship.
mod real_inputs {
    use super::*;
    use armcal::commands::IdentifyRequest;
    use armcal::model::spatial::chain::Frame;

    fn repo() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
    }

    /// The example FANUC with `extra` appended to its robot file (in a temporary folder,
    /// its URDF by absolute path).
    /// Coupled readings (θ3 = q3 + q2) are recovered noise-free to 1e-9 under the
    /// industrial recipe (offsets, base, markers); the offsets are the readings'
    /// (f(q, δq) = f(q + δq, 0) is the arm's own property test); and the calibrated URDF
    /// computes the calibrated positions from θ = C·q, base frame included.
    #[test]
    fn coupled_readings_are_recovered_and_the_urdf_takes_the_coupled_angles() {
        let robot = ur5("lrmate200id.toml");
        let a = arm(&robot);
        assert_eq!(a.coupling.terms.len(), 1);
        assert_eq!(robot.parameter_names().len(), 6 + 6 + 9);
        let set = identified_set(&robot, 2011).unwrap();
        let truth = random_truth(&robot, &set.kept, 11);
        let plan = allowed_plan(&robot, 40, 12);
        let data = synth(&robot, &plan, &truth, 0.0, 1);
        let out = identify(&robot, &data);
        let scales = a.scales();
        for (j, (x, t)) in out.params.iter().zip(&truth).enumerate() {
            assert!((x - t).abs() * scales[j] < 1e-9 * a.length_scale(), "{j}: {x} vs {t}");
        }
        let text = calibrated_urdf_text(&robot, &truth, LengthUnit::Mm).unwrap();
        let back = read_chain(
            &text,
            Path::new("calibrated.urdf"),
            &ChainSelection {
                base_link: Some("base".into()),
                tip_link: Some("armcal_marker2".into()),
                per_metre: 1000.0,
            },
        )
        .unwrap();
        let mut f = vec![0.0; a.obs_dim()];
        for q in plan.poses() {
            a.predict(q, &truth, &mut f);
            let theta = a.coupling.angles(q);
            assert!((theta[2] - q[2] - q[1]).abs() < 1e-15);
            let p: Frame = back.chain.forward(&theta);
            for c in 0..3 {
                assert!((p.translation.vector[c] - f[3 + c]).abs() < 1e-9);
            }
        }
        // Readings that put θ3 outside the URDF's limits are refused, naming θ3.
        let mut q = plan.pose(0).to_vec();
        q[1] = 140f64.to_radians();
        q[2] = 200f64.to_radians();
        let bad = Plan::from_rows(6, &[q]).unwrap();
        let e = robot.check_plan(&bad).unwrap_err().to_string();
        assert!(e.contains("θ3") && e.contains("[[coupling]]"), "{e}");
    }

    /// The MAP estimate under `[prior]` is the stacked least squares: the test's own
    /// Gauss–Newton on [L⁻¹J; Λ^{-1/2}] by SVD gives the same π̂ to 1e-9, and the
    /// posterior covariance is the inverse of the stacked information (JᵀJ/σ² + Λ⁻¹)⁻¹
    /// to 1e-9 relative. Every parameter with a prior is identified, d_q_joint_1 too,
    /// which the data alone cannot tell from d_phiz_base.
    #[test]
    fn the_map_estimate_is_the_stacked_least_squares() {
        let dir = tempfile::tempdir().unwrap();
        let robot = lrmate_with(
            "[prior]\nlength = 0.5\nangle = 0.05\nnames = { d_q_joint_6 = 0.02 }\n",
            dir.path(),
        )
        .unwrap();
        let a = arm(&robot);
        let p = a.param_count();
        let truth = random_truth(&robot, &(0..p).collect::<Vec<_>>(), 21);
        let plan = allowed_plan(&robot, 6, 22);
        let sigma = sigma(&robot);
        let data = synth(&robot, &plan, &truth, sigma, 3);
        let out = armcal::commands::identify(&robot, &data, &IdentifyRequest::default()).unwrap();
        assert_eq!(out.set.kept.len(), p, "every parameter with a prior is identified");
        let doc = out.to_json();
        assert!(doc["parameters"].as_array().unwrap().iter().all(|r| r["prior"] == true));
        let lambda: Vec<f64> = a
            .layout()
            .params
            .iter()
            .map(|q| match (q.name.as_str(), q.kind) {
                ("d_q_joint_6", _) => 0.02f64.to_radians(),
                (_, ParamKind::Angle) => 0.05f64.to_radians(),
                _ => 0.5,
            })
            .collect();
        let (d, m) = (a.obs_dim(), plan.m());
        let stacked = |pi: &[f64]| {
            let mut w = DMatrix::zeros(d * m + p, p);
            let mut r = nalgebra::DVector::zeros(d * m + p);
            let mut f = vec![0.0; d];
            for (i, q) in plan.poses().enumerate() {
                let mut j = DMatrix::zeros(d, p);
                a.param_jacobian(q, pi, j.as_view_mut());
                a.predict(q, pi, &mut f);
                for c in 0..d {
                    for k in 0..p {
                        w[(i * d + c, k)] = j[(c, k)] / sigma;
                    }
                    r[i * d + c] = (data.observation(i)[c] - f[c]) / sigma;
                }
            }
            for k in 0..p {
                w[(d * m + k, k)] = 1.0 / lambda[k];
                r[d * m + k] = -pi[k] / lambda[k];
            }
            (w, r)
        };
        let mut pi = vec![0.0; p];
        for _ in 0..30 {
            let (w, r) = stacked(&pi);
            let step = w.svd(true, true).solve(&r, 1e-14).unwrap();
            for (x, s) in pi.iter_mut().zip(step.iter()) {
                *x += s;
            }
        }
        let scales = a.scales();
        for k in 0..p {
            assert!(
                (out.params[k] - pi[k]).abs() * scales[k] < 1e-9 * a.length_scale(),
                "{k}: {} vs {}",
                out.params[k],
                pi[k]
            );
        }
        let (w, _) = stacked(&pi);
        let posterior = (w.transpose() * &w).cholesky().unwrap().inverse();
        let c = out.covariance.as_ref().unwrap();
        for i in 0..p {
            for j in 0..p {
                let tol = 1e-9 * (posterior[(i, i)] * posterior[(j, j)]).sqrt();
                assert!((c[(i, j)] - posterior[(i, j)]).abs() <= tol, "({i}, {j})");
            }
        }
    }

    /// `fixed` holds a parameter at zero and names it as the robot file's; an unknown
    /// name is refused with the nearest one; a group list and its refusals.
    #[test]
    fn fixed_parameters_and_error_groups() {
        let dir = tempfile::tempdir().unwrap();
        let robot = lrmate_with("fixed = [\"d_pz_base\", \"d_q_joint_6\"]\n", dir.path()).unwrap();
        let set = identified_set(&robot, 2011).unwrap();
        let names = robot.parameter_names();
        let held: Vec<&str> = set
            .fixed
            .iter()
            .filter(|f| f.requested)
            .map(|f| names[f.index].as_str())
            .collect();
        assert_eq!(held, ["d_pz_base", "d_q_joint_6"]);
        let truth = random_truth(&robot, &set.kept, 5);
        let plan = allowed_plan(&robot, 30, 6);
        let out = identify(&robot, &synth(&robot, &plan, &truth, 0.0, 1));
        let doc = out.to_json();
        let fixed = doc["fixed"].as_array().unwrap();
        assert!(fixed
            .iter()
            .any(|f| f["name"] == "d_pz_base" && f["held_by"] == "fixed"));
        assert_eq!(out.params[names.iter().position(|n| n == "d_pz_base").unwrap()], 0.0);
        let e = lrmate_with("fixed = [\"d_pz_bse\"]\n", dir.path())
            .unwrap_err()
            .to_string();
        assert!(e.contains("did you mean `d_pz_base`"), "{e}");
        let e = lrmate_with("", dir.path())
            .and_then(|_| {
                let text = std::fs::read_to_string(dir.path().join("robot.toml")).unwrap();
                let text = text.replace(
                    "errors = [\"offsets\", \"base\", \"markers\"]",
                    "errors = [\"offsets\", \"wrist\"]",
                );
                armcal::io::read_robot_file(&write(dir.path(), "robot2.toml", &text))
            })
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown group \"wrist\""), "{e}");
        // The whole list is the union of the groups; the string forms keep their meaning.
        let all = lrmate_with("", dir.path()).and_then(|_| {
            let text = std::fs::read_to_string(dir.path().join("robot.toml")).unwrap();
            let text = text.replace(
                "errors = [\"offsets\", \"base\", \"markers\"]",
                "errors = [\"base\", \"placement\", \"offsets\", \"markers\", \"tool\"]",
            );
            armcal::io::read_robot_file(&write(dir.path(), "robot3.toml", &text))
        });
        assert_eq!(all.unwrap().parameter_names().len(), 6 + 36 + 6 + 9 + 6);
    }

    /// Three vendors' arms written from their published kinematics, as ROS-Industrial
    /// ships them (xacro namespace, generated-by comments, meshes, transmissions,
    /// gazebo tags, inertials): each loads unmodified, its tool0 at q = 0 is where the
    /// published dimensions put it, and offsets, base and marker errors are recovered
    /// noise-free to 1e-9.
    #[test]
    fn vendor_urdfs_load_unmodified() {
        let cases = [
            (
                "examples/lrmate200id.urdf",
                "base_link",
                [0.050 + 0.335 + 0.080, 0.0, 0.330 + 0.330 + 0.035],
            ),
            (
                "tests/urdf/kuka_kr6r900sixx.urdf",
                "base_link",
                [0.025 + 0.455 + 0.420 + 0.080, 0.0, 0.400 + 0.035],
            ),
            (
                "tests/urdf/abb_irb120.urdf",
                "base",
                [0.302 + 0.072, 0.0, 0.290 + 0.270 + 0.070],
            ),
        ];
        let dir = tempfile::tempdir().unwrap();
        for (file, base, at_zero) in cases {
            let path = repo().join(file);
            let text = std::fs::read_to_string(&path).unwrap();
            assert!(text.contains("xmlns:xacro") && text.contains("<transmission"));
            let chain = read_chain(
                &text,
                &path,
                &ChainSelection {
                    base_link: Some(base.into()),
                    tip_link: Some("tool0".into()),
                    per_metre: 1.0,
                },
            )
            .unwrap();
            assert_eq!(chain.chain.joints.len(), 6, "{file}");
            let t = chain.chain.forward(&[0.0; 6]).translation.vector;
            for c in 0..3 {
                assert!((t[c] - at_zero[c]).abs() < 1e-12, "{file}: {t:?} vs {at_zero:?}");
            }
            let robot_file = format!(
                "urdf = {:?}\nbase_link = \"{base}\"\ntip_link = \"tool0\"\nerrors = [\"offsets\", \"base\", \"markers\"]\n[measure]\nkind = \"position\"\nmarkers = [[40.0, 0.0, 60.0], [-30.0, 50.0, 60.0]]\n",
                path.display().to_string()
            );
            let robot = armcal::io::read_robot_file(&write(dir.path(), "vendor.toml", &robot_file)).unwrap();
            let set = identified_set(&robot, 2011).unwrap();
            let truth = random_truth(&robot, &set.kept, 31);
            let plan = allowed_plan(&robot, 30, 32);
            let out = identify(&robot, &synth(&robot, &plan, &truth, 0.0, 1));
            let a = arm(&robot);
            let scales = a.scales();
            for (j, (x, t)) in out.params.iter().zip(&truth).enumerate() {
                assert!((x - t).abs() * scales[j] < 1e-9 * a.length_scale(), "{file} {j}");
            }
        }
    }
}

/// A store of reference designs in memory, counting its loads and saves.
#[derive(Default)]
struct MemoryStore {
    kept: std::sync::Mutex<std::collections::HashMap<u128, Vec<f64>>>,
    loads: std::sync::atomic::AtomicUsize,
    saves: std::sync::atomic::AtomicUsize,
}

impl armcal::design::ReferenceStore for MemoryStore {
    fn load(&self, key: u128) -> Option<Vec<f64>> {
        self.loads.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.kept.lock().unwrap().get(&key).cloned()
    }
    fn save(&self, key: u128, weights: &[f64]) {
        self.saves.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.kept.lock().unwrap().insert(key, weights.to_vec());
    }
}

/// The box reference's two stages and a pool's design are kept in a store and read
/// back (each saved once, then only loaded), in memory and in files; with or without a
/// store, for a plan at a stored design or another, `evaluate` gives the same document,
/// bit for bit. Another σ is another key. `plan` keeps its plan's reference, and
/// reports exactly what `evaluate` finds from its file, which then computes nothing.
#[test]
fn a_stored_reference_gives_the_same_numbers() {
    use std::sync::atomic::Ordering::Relaxed;
    let robot = ur5("ur5.toml");
    let request = EvaluateRequest::default();
    let never = std::sync::atomic::AtomicBool::new(false);
    let store = MemoryStore::default();
    let dir = tempfile::tempdir().unwrap();
    let files = armcal::commands::FileStore::at(dir.path());
    for seed in [3, 4] {
        let plan = random_plan(&robot, 30, seed);
        let bare = armcal::commands::evaluate(&robot, &plan, &request).unwrap().to_json();
        for _ in 0..2 {
            for s in [&store as &dyn armcal::design::ReferenceStore, &files] {
                let kept = armcal::commands::evaluate_stored(&robot, &plan, &request, &never, Some(s)).unwrap();
                assert_eq!(kept.to_json(), bare);
            }
        }
    }
    // The first plan: both stages computed and saved; then read. The second: its own
    // second stage, from the first stage read.
    assert_eq!(store.saves.load(Relaxed), 3);
    assert_eq!(store.loads.load(Relaxed), 6);
    let other = robot.with_sigma(0.5).unwrap();
    let plan = random_plan(&robot, 30, 3);
    armcal::commands::evaluate_stored(&other, &plan, &request, &never, Some(&store)).unwrap();
    assert_eq!(store.saves.load(Relaxed), 5);
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 3);

    // A pool's design: the same with and without the store, saved once.
    let pool = random_plan(&robot, 60, 9);
    let with_pool = EvaluateRequest {
        candidates: Some(pool.clone()),
        ..EvaluateRequest::default()
    };
    let bare = armcal::commands::evaluate(&robot, &plan, &with_pool).unwrap().to_json();
    for _ in 0..2 {
        let kept = armcal::commands::evaluate_stored(&robot, &plan, &with_pool, &never, Some(&store)).unwrap();
        assert_eq!(kept.to_json(), bare);
    }
    assert_eq!(store.saves.load(Relaxed), 6);

    // `plan`, then `evaluate` of the file it writes: the same efficiency to the bit,
    // from the reference `plan` kept (nothing more is saved).
    for candidates in [None, Some(pool)] {
        let plan_request = PlanRequest {
            points: Some(30),
            options: DesignOptions {
                starts: 1,
                seed: 5,
                ..DesignOptions::default()
            },
            candidates: candidates.clone(),
            ..PlanRequest::default()
        };
        let hooks = DesignHooks {
            store: Some(&store),
            ..DesignHooks::default()
        };
        let out = armcal::commands::plan(&robot, &plan_request, &hooks).unwrap();
        let text = armcal::io::robot_plan_csv(&robot, &out.plan);
        let back = armcal::io::parse_robot_plan(&text, Path::new("plan.csv"), &robot).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(back.as_flat()), bits(out.plan.as_flat()));
        let saves = store.saves.load(Relaxed);
        let eval = EvaluateRequest {
            candidates,
            seed: 5,
            ..EvaluateRequest::default()
        };
        let doc = armcal::commands::evaluate_stored(&robot, &back, &eval, &never, Some(&store))
            .unwrap()
            .document();
        assert_eq!(store.saves.load(Relaxed), saves);
        let efficiency = out.efficiency.d_efficiency.unwrap();
        assert_eq!(doc.d_efficiency.unwrap().to_bits(), efficiency.to_bits());
        assert!(efficiency > 0.9 && efficiency <= 1.0 + 1e-12, "{efficiency}");
    }
}

/// A plan of many chunks (8692 UR5 poses, 17 chunks of 512): Gauss–Newton factors its
/// chunks in parallel and joins them in order. Noise-free, it recovers the truth
/// to 1e-9 (length unit); with noise, the fit is the same bit for bit under one thread
/// and three, and its covariance is σ²·(JᵀJ)⁻¹ at π̂ from the normal equations summed
/// directly (a reference from the formula), to 1e-9.
#[test]
fn a_fit_in_parallel_chunks_is_exact_and_the_same_whatever_the_threads() {
    use armcal::estimate::identification::IterativeOptions;
    use armcal::model::subset::Subset;
    let robot = ur5("ur5.toml");
    let a = arm(&robot);
    let set = identified_set(&robot, 2011).unwrap();
    let truth = random_truth(&robot, &set.kept, 12);
    let plan = random_plan(&robot, 2 * 4096 + 500, 13);
    let model = Subset {
        model: a,
        kept: set.kept.clone(),
    };
    let sd = sigma(&robot);
    let noise = robot.noise(sd);
    let fit_in = |threads: usize, data: &Measurements| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            armcal::estimate::iterative::fit(
                &model,
                &data.plan,
                &data.observations,
                Some(&noise),
                None,
                &IterativeOptions::default(),
            )
            .unwrap()
        })
    };
    let exact = synth(&robot, &plan, &truth, 0.0, 1);
    let fit = fit_in(2, &exact);
    let scales = a.scales();
    for (i, &k) in set.kept.iter().enumerate() {
        let gap = (fit.params[i] - truth[k]).abs() * scales[k];
        assert!(gap < 1e-9 * a.length_scale(), "{}: {gap:e}", a.param_names()[k]);
    }
    let noisy = synth(&robot, &plan, &truth, sd, 2);
    let one = fit_in(1, &noisy);
    let three = fit_in(3, &noisy);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&one.params), bits(&three.params));
    let (c1, c3) = (one.covariance.unwrap(), three.covariance.unwrap());
    assert_eq!(bits(c1.as_slice()), bits(c3.as_slice()));
    let p = set.kept.len();
    let mut gram = DMatrix::zeros(p, p);
    let mut j = DMatrix::zeros(3, p);
    for q in plan.poses() {
        model.param_jacobian(q, &one.params, j.as_view_mut());
        gram += j.tr_mul(&j);
    }
    let reference = gram.cholesky().unwrap().inverse() * (sd * sd);
    let s = one.sigma_hat.unwrap();
    let worst = (0..p)
        .flat_map(|r| (0..p).map(move |c| (r, c)))
        .map(|(r, c)| (c1[(r, c)] / (s * s) - reference[(r, c)]).abs() / (reference[(r, r)] * reference[(c, c)]).sqrt())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "{worst:e}");
}

/// The fit's steps solve the normal equations when the first step's whitened Jacobian
/// is well conditioned, and QR factors otherwise: either way the estimate is exact
/// without noise, the fit's M⁻¹ is (RᵀR)⁻¹ of the QR factor of the rows at π̂ to 1e-9
/// of √(M⁻¹_ii·M⁻¹_jj), and the condition it reports, read from the first step's
/// Cholesky factor or from its QR factor, is the QR factor's at π = 0 to 1e-9 (a poorly
/// conditioned plan: poses within a few degrees of one another, whose steps stay on
/// QR).
#[test]
fn the_fit_is_exact_on_normal_equations_and_on_qr() {
    use armcal::estimate::identification::IterativeOptions;
    let robot = ur5("ur5.toml");
    let model = identified_model(&robot);
    let noise = robot.noise(sigma(&robot));
    let never = std::sync::atomic::AtomicBool::new(false);
    let spread = random_plan(&robot, 60, 21);
    let centre = spread.pose(0).to_vec();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(22);
    let rows: Vec<Vec<f64>> = (0..60)
        .map(|_| {
            centre
                .iter()
                .map(|c| c + rng.random_range(-4f64..4.0).to_radians())
                .collect()
        })
        .collect();
    let clustered = Plan::from_rows(centre.len(), &rows).unwrap();
    let mut conditions = vec![];
    for plan in [&spread, &clustered] {
        let truth = random_truth(&robot, &model.kept, 23);
        let kept: Vec<f64> = model.kept.iter().map(|&k| truth[k]).collect();
        let exact = synth(&robot, plan, &truth, 0.0, 1);
        let fit = armcal::estimate::iterative::fit(
            &model,
            &exact.plan,
            &exact.observations,
            Some(&noise),
            None,
            &IterativeOptions::default(),
        )
        .unwrap();
        let scales = model.scales();
        for (j, (x, t)) in fit.params.iter().zip(&kept).enumerate() {
            assert!((x - t).abs() * scales[j] < 1e-9 * model.model.length_scale(), "{j}");
        }
        let factor = armcal::information::matrix::plan_factor(&model, plan, &fit.params, Some(&noise), &never).unwrap();
        // (RᵀR)⁻¹ = R⁻¹R⁻ᵀ, from triangular solves (the condition is not squared).
        let r_inv = factor
            .r
            .solve_upper_triangular(&DMatrix::identity(factor.r.ncols(), factor.r.ncols()))
            .unwrap();
        let reference = &r_inv * r_inv.transpose();
        let inverse = fit.inverse_information.unwrap();
        let p = kept.len();
        for r in 0..p {
            for c in 0..p {
                let gap = (inverse[(r, c)] - reference[(r, c)]).abs() / (reference[(r, r)] * reference[(c, c)]).sqrt();
                assert!(
                    gap < 1e-9,
                    "({r}, {c}): {gap:e} at κ² = {:e}",
                    fit.nominal_condition.unwrap()
                );
            }
        }
        let zero = vec![0.0; p];
        let at_start = armcal::information::matrix::plan_factor(&model, plan, &zero, Some(&noise), &never)
            .unwrap()
            .condition_number();
        let reported = fit.nominal_condition.unwrap();
        assert!(
            (reported - at_start).abs() < 1e-9 * at_start,
            "{reported} against the QR factor's {at_start}"
        );
        conditions.push(reported);
    }
    // The first plan's steps are the normal equations', the second's QR's.
    assert!(conditions[0] < 1e6 && conditions[1] > 1e6, "{conditions:?}");
}

/// A measurement file of more than 4 MB is read in pieces in parallel: the same
/// measurements, bit for bit, as one pass over it (a quote in a comment keeps a file
/// in one piece), and a bad field far into the file is reported at the same line,
/// with the same message, under one thread and two.
#[test]
fn a_large_file_read_in_pieces_is_the_file_read_in_one_pass() {
    let robot = ur5("ur5.toml");
    let plan = random_plan(&robot, 50_000, 77);
    let set = identified_set(&robot, 2011).unwrap();
    let truth = random_truth(&robot, &set.kept, 78);
    let data = synth(&robot, &plan, &truth, 0.03, 79);
    let text = armcal::io::robot_measurements_csv(&robot, &data);
    assert!(text.len() > 1 << 22 && !text.contains('"'), "{} bytes", text.len());
    let one_pass = format!("{text}# a \"quoted\" comment keeps the file in one piece\n");
    // A bad field on the data line 40 000 (the header is line 1).
    let mut bad_lines: Vec<&str> = text.lines().collect();
    let broken = bad_lines[40_000].replacen(',', ",x", 1);
    bad_lines[40_000] = &broken;
    let bad = bad_lines.join("\n") + "\n";
    let bad_one_pass = format!("{bad}# \"one piece\"\n");
    let path = Path::new("big.csv");
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let pieces = armcal::io::parse_robot_measurements(&text, path, &robot).unwrap();
            let whole = armcal::io::parse_robot_measurements(&one_pass, path, &robot).unwrap();
            assert_eq!(pieces.plan.as_flat(), whole.plan.as_flat());
            assert_eq!(pieces.observations, whole.observations);
            assert_eq!(pieces.plan.m(), 50_000);
            let e = armcal::io::parse_robot_measurements(&bad, path, &robot).unwrap_err();
            let e_one = armcal::io::parse_robot_measurements(&bad_one_pass, path, &robot).unwrap_err();
            assert_eq!(e.to_string(), e_one.to_string());
            assert!(e.to_string().starts_with("big.csv:40001:"), "{e}");
        });
    }
}

/// The continuous refinement of a UR5 plan ends where the criterion's gradient
/// vanishes: from 30 random poses, (1/p)·log det M is stationary at the refined plan in
/// every coordinate not held at a limit, by central differences (h = 10⁻⁵ rad, error
/// O(h²) ≈ 10⁻¹⁰), to 10⁻³ of the gradient at the start (it falls to 1.7·10⁻⁴; the
/// steepest ascent the refinement used before stopped at 5.5·10⁻³ after its 200 steps).
#[test]
fn the_ur5_refinement_ends_where_the_gradient_vanishes() {
    use armcal::design::refine::{refine_d, RefineOptions};
    use armcal::information::matrix::information_matrix;
    let robot = ur5("ur5.toml");
    let model = identified_model(&robot);
    let noise = robot.noise(sigma(&robot));
    let p = model.param_count();
    let zero = vec![0.0; p];
    let scales = model.scales();
    let value = |rows: &[Vec<f64>]| -> f64 {
        let plan = Plan::from_rows(robot.n(), rows).unwrap();
        let mut m = information_matrix(&model, &plan, &zero, Some(&noise)).unwrap();
        for i in 0..p {
            for j in 0..p {
                m[(i, j)] *= scales[i] * scales[j];
            }
        }
        let l = m.cholesky().unwrap();
        2.0 * l.l().diagonal().iter().map(|d| d.ln()).sum::<f64>() / p as f64
    };
    let largest_slope = |plan: &Plan| -> f64 {
        let rows: Vec<Vec<f64>> = plan.poses().map(|q| q.to_vec()).collect();
        let h = 1e-5;
        let mut worst = 0.0f64;
        for i in 0..rows.len() {
            for (j, r) in model.joints().iter().enumerate() {
                let a = rows[i][j];
                if a - h < r.min || a + h > r.max {
                    continue;
                }
                let (mut up, mut down) = (rows.clone(), rows.clone());
                up[i][j] += h;
                down[i][j] -= h;
                worst = worst.max(((value(&up) - value(&down)) / (2.0 * h)).abs());
            }
        }
        worst
    };
    let start = random_plan(&robot, 30, 3);
    let (refined, v) = refine_d(&model, &start, Some(&noise), &RefineOptions::default()).unwrap();
    let rows: Vec<Vec<f64>> = refined.poses().map(|q| q.to_vec()).collect();
    assert!((v - value(&rows)).abs() < 1e-9);
    let (before, after) = (largest_slope(&start), largest_slope(&refined));
    assert!(
        after < 1e-3 * before,
        "the slope fell from {before:e} to {after:e} only"
    );
}
