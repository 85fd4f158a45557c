//! The predicted accuracy of calibrating with a plan, for every robot (docs/theory.md
//! §5 and §7): the covariance C = (Σ J̃ᵢᵀJ̃ᵢ)⁻¹ of the identified parameters under the
//! noise at σ (σ²(ΣJᵀJ)⁻¹ (16) for iid noise; a planar arm computes it from the complex
//! information G), the reported parameters' standard deviations √diag(T·C·Tᵀ), and the
//! predicted position error of the calibrated model at a pose,
//! ρ(q) = √(tr(J_x(q)·C·J_x(q)ᵀ)) (the RMS over its observed points), whose RMS over
//! the plan's poses is `endeffector_rms` ((24) for a planar arm).

use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::DMatrix;
use serde::Serialize;

use super::noise::{noise_document, NoiseDocument};
use crate::error::{Error, Result};
use crate::information::matrix::information_matrix;
use crate::information::planar::accuracy::Accuracy;
use crate::information::{Covariance, Information};
use crate::model::calibration_model::CalibrationModel;
use crate::model::plan::Plan;
use crate::model::robot::Robot;
use crate::model::spatial::arm::Measure;
use crate::model::subset::Subset;

/// The predicted accuracy of a plan (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// The measurement σ (length unit).
    pub sigma: f64,
    /// The identified parameters, by index in the model's layout.
    pub kept: Vec<usize>,
    /// C, the covariance of the identified parameters (library units).
    pub covariance: DMatrix<f64>,
    /// A planar arm's covariance of (Δθ, Δl, base), with its derived deviations.
    pub planar: Option<Covariance>,
    /// RMS over the plan's poses of ρ(q).
    pub endeffector_rms: f64,
}

/// The predicted accuracy of `plan` on `robot` at σ, on the identified parameters
/// `kept`; `None` when the plan does not identify them.
pub fn predict(robot: &Robot, kept: &[usize], plan: &Plan, sigma: f64) -> Option<Prediction> {
    predict_with(robot, kept, plan, sigma, None, &AtomicBool::new(false))
        .ok()
        .flatten()
}

/// [`predict`] with the plan's information M = Σ J̃ᵀJ̃ of the identified set under the
/// noise at σ when the caller has it (a spatial arm's covariance is then M⁻¹ without
/// another pass over the poses), stopped with [`Error::Cancelled`] once `cancel` is set
/// (checked every few thousand poses).
pub fn predict_with(
    robot: &Robot,
    kept: &[usize],
    plan: &Plan,
    sigma: f64,
    information: Option<&DMatrix<f64>>,
    cancel: &AtomicBool,
) -> Result<Option<Prediction>> {
    if let Some(arm) = robot.planar() {
        let info = Information::new(arm, plan);
        let Ok(a) = Accuracy::predict(arm, plan, &info, sigma) else {
            return Ok(None);
        };
        return Ok(Some(Prediction {
            sigma,
            kept: kept.to_vec(),
            covariance: a.covariance.matrix.clone(),
            endeffector_rms: a.endeffector_rms,
            planar: Some(a.covariance),
        }));
    }
    let model = Subset {
        model: robot.model(),
        kept: kept.to_vec(),
    };
    let noise = robot.noise(sigma);
    let zero = vec![0.0; kept.len()];
    let info = match information {
        Some(m) => Some(m.clone()),
        None => information_matrix(&model, plan, &zero, Some(&noise)),
    };
    let Some(covariance) = info.and_then(|m| m.cholesky()).map(|c| c.inverse()) else {
        return Ok(None);
    };
    let mut sum = 0.0;
    for (i, q) in plan.poses().enumerate() {
        if i % 4096 == 0 && cancel.load(Ordering::Relaxed) {
            return Err(Error::Cancelled);
        }
        sum += position_variance(robot, &model, &covariance, q);
    }
    let rms = (sum / plan.m().max(1) as f64).sqrt();
    Ok(Some(Prediction {
        sigma,
        kept: kept.to_vec(),
        covariance,
        planar: None,
        endeffector_rms: rms,
    }))
}

/// ρ(q)²: the mean over the observed points at pose `q` of tr(J_p·C·J_pᵀ), J_p the
/// point's position rows of the Jacobian of `model` (the identified set).
pub(crate) fn position_variance<M: CalibrationModel + ?Sized>(
    robot: &Robot,
    model: &M,
    covariance: &DMatrix<f64>,
    q: &[f64],
) -> f64 {
    let (d, p) = (model.obs_dim(), model.param_count());
    let mut j = DMatrix::zeros(d, p);
    model.param_jacobian(q, &vec![0.0; p], j.as_view_mut());
    let v = &j * covariance * j.transpose();
    let (width, points) = match robot.spatial().map(|a| &a.measure) {
        None => (2, 1),
        Some(Measure::Position { .. }) => (3, d / 3),
        Some(Measure::Pose) => (3, 1),
    };
    (0..points)
        .map(|k| (0..width).map(|r| v[(width * k + r, width * k + r)]).sum::<f64>())
        .sum::<f64>()
        / points as f64
}

/// The coordinates of one observed point: 2 (planar) or 3.
pub(crate) fn point_width(robot: &Robot) -> usize {
    if robot.planar().is_some() {
        2
    } else {
        3
    }
}

/// ρ at each test pose of a prediction (module docs).
pub fn test_pose_rho(robot: &Robot, prediction: &Prediction, test: &Plan) -> Vec<f64> {
    if let (Some(arm), Some(cov)) = (robot.planar(), &prediction.planar) {
        // ρ₀ = σ·√(2·e₀·G⁻¹·e₀ᴴ) for iid noise (docs/theory.md §5), in its real form.
        let zero = crate::model::planar::geometric_errors::GeometricErrors::zero(arm.n());
        return test
            .poses()
            .map(|q| {
                cov.endeffector_variance(&crate::model::planar::kinematics::identification_jacobian(
                    arm, q, &zero,
                ))
                .max(0.0)
                .sqrt()
            })
            .collect();
    }
    let model = Subset {
        model: robot.model(),
        kept: prediction.kept.clone(),
    };
    test.poses()
        .map(|q| {
            position_variance(robot, &model, &prediction.covariance, q)
                .max(0.0)
                .sqrt()
        })
        .collect()
}

/// One parameter's predicted standard deviation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamStd {
    /// The name ([`Robot::parameters`]).
    pub name: String,
    /// σ (its unit: the length unit, or degrees).
    pub std: f64,
}

/// The predicted accuracy of `plan` and `evaluate` (docs/formats.md): the union of the
/// planar and spatial keys, `null` where a key does not apply.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PredictedDocument {
    /// σ (length unit).
    pub sigma: f64,
    /// Each identified parameter's predicted σ, in [`Robot::parameters`] order.
    pub parameters: Vec<ParamStd>,
    /// σ(Δl_k) (planar arms).
    pub dl_std: Option<Vec<f64>>,
    /// σ(Δθ_k) (deg; planar arms).
    pub dtheta_std: Option<Vec<f64>>,
    /// σ(Δq_k) (deg; planar arms).
    pub dq_std: Option<Vec<f64>>,
    /// σ(x₀), σ(y₀), when a planar arm identifies its base.
    pub base_std: Option<[f64; 2]>,
    /// RMS over the plan's poses of the predicted position error ρ.
    pub endeffector_rms: f64,
    /// The noise model.
    pub noise: NoiseDocument,
}

/// The reported parameters' predicted standard deviations √diag(T·C·Tᵀ) of a covariance
/// `c` of the identified parameters `kept` (library units), in output units.
pub fn reported_std(robot: &Robot, kept: &[usize], c: &DMatrix<f64>) -> Vec<ParamStd> {
    let reported = reported_covariance(robot, kept, c);
    let params = robot.parameters();
    reported
        .0
        .iter()
        .enumerate()
        .map(|(a, &i)| ParamStd {
            name: params[i].name.clone(),
            std: Robot::shown(params[i].kind, reported.1[(a, a)].max(0.0).sqrt()),
        })
        .collect()
}

/// The reported parameters an identified set determines, by index in
/// [`Robot::parameters`]: for a planar arm every one of them (T is square), for a
/// spatial arm the identified ones (T = I).
pub fn reported_indices(robot: &Robot, kept: &[usize]) -> Vec<usize> {
    let p = robot.model().param_count();
    if robot.planar().is_some() && kept.len() == p {
        (0..p).collect()
    } else {
        kept.to_vec()
    }
}

/// The reported parameters an identified set determines and their covariance T·C·Tᵀ
/// (library units): for a planar arm every one of them (T is square), for a spatial
/// arm the identified ones (T = I).
pub fn reported_covariance(robot: &Robot, kept: &[usize], c: &DMatrix<f64>) -> (Vec<usize>, DMatrix<f64>) {
    let p = robot.model().param_count();
    if robot.planar().is_some() && kept.len() == p {
        let t = robot.report_matrix();
        return ((0..p).collect(), &t * c * t.transpose());
    }
    (kept.to_vec(), c.clone())
}

impl PredictedDocument {
    /// The document of a prediction on `robot`.
    pub fn of(robot: &Robot, prediction: &Prediction) -> PredictedDocument {
        let deg = |v: Vec<f64>| v.into_iter().map(f64::to_degrees).collect::<Vec<f64>>();
        let planar = prediction.planar.as_ref();
        PredictedDocument {
            sigma: prediction.sigma,
            parameters: reported_std(robot, &prediction.kept, &prediction.covariance),
            dl_std: planar.map(Covariance::dl_std),
            dtheta_std: planar.map(|c| deg(c.dtheta_std())),
            dq_std: planar.map(|c| deg(c.dq_std())),
            base_std: planar.and_then(Covariance::base_std),
            endeffector_rms: prediction.endeffector_rms,
            noise: noise_document(robot, prediction.sigma),
        }
    }
}

/// The predicted position error at given test poses.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TestPosesDocument {
    /// Test poses.
    pub m: usize,
    /// ρ per test pose: √(tr(J_x·C·J_xᵀ)), the predicted position error (length unit).
    pub rho: Vec<f64>,
    /// The largest ρ.
    pub max: f64,
    /// ρ per coordinate at each test pose, ρ/√k with k = 2 (planar) or 3 coordinates
    /// of a point.
    pub std: Vec<f64>,
    /// RMS over the test poses of `std`.
    pub rms: f64,
    /// The largest `std`.
    pub worst: f64,
}

impl TestPosesDocument {
    /// The document of ρ at the test poses.
    pub fn of(robot: &Robot, rho: Vec<f64>) -> TestPosesDocument {
        let k = (point_width(robot) as f64).sqrt();
        let std: Vec<f64> = rho.iter().map(|r| r / k).collect();
        TestPosesDocument {
            m: rho.len(),
            max: rho.iter().copied().fold(0.0, f64::max),
            rms: (std.iter().map(|s| s * s).sum::<f64>() / std.len().max(1) as f64).sqrt(),
            worst: std.iter().copied().fold(0.0, f64::max),
            std,
            rho,
        }
    }
}
