//! Spatial `evaluate`: rank, log det, D-efficiency, condition number, O1–O4 and the predicted accuracy.

use super::identified_model::{factors, plan_log_det, random_pool, shown, spatial_identified, spatial_noise};
use crate::design::pool::{approximate_design, PoolOptions};
use crate::error::{Error, Result};
use crate::information::model_information::{information_matrix, rank_deficiency, scaled};
use crate::information::observability::{observability, scaled_singular_values, Observability};
use crate::io::spatial_robot::SpatialRobot;
use crate::linalg::log_det_spd;
use crate::model::calibration_model::CalibrationModel;
use crate::model::plan::Plan;
use crate::model::spatial::Measure;
use crate::model::subset::Subset;
use nalgebra::DMatrix;
use serde::Serialize;

/// The JSON document of a spatial `evaluate` (SPEC keys).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpatialEvaluateDocument {
    /// "spatial".
    pub model: &'static str,
    /// Joints.
    pub n: usize,
    /// Poses.
    pub m: usize,
    /// Identified parameters.
    pub p: usize,
    /// Whether the plan identifies every parameter of the identified set.
    pub identifiable: bool,
    /// Why not, when it does not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Numerical rank of the plan's regressor.
    pub rank: usize,
    /// log det of the scaled information M_s.
    pub log_det: Option<f64>,
    /// D-efficiency against the approximate optimum over a random pool of the box.
    pub d_efficiency: Option<f64>,
    /// σ_max/σ_min of the column-scaled regressor.
    pub condition_number: f64,
    /// O1–O4.
    pub observability: ObservabilityDocument,
    /// The predicted accuracy.
    pub predicted: SpatialPredictedDocument,
    /// The predicted position error at the given test poses, when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub test_poses: Option<SpatialTestPosesDocument>,
}

/// The predicted position error σ (length unit, per coordinate: √(tr(J_x·C·J_xᵀ)/3))
/// of the calibrated model at each test pose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpatialTestPosesDocument {
    /// Test poses.
    pub m: usize,
    /// RMS over the poses.
    pub rms: f64,
    /// The largest.
    pub worst: f64,
    /// Per pose.
    pub std: Vec<f64>,
}

/// O1–O4 for JSON.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ObservabilityDocument {
    /// Borm and Menq.
    pub o1: f64,
    /// Driels and Pathre.
    pub o2: f64,
    /// Nahvi et al.
    pub o3: f64,
    /// Nahvi and Hollerbach.
    pub o4: f64,
}

impl From<Observability> for ObservabilityDocument {
    fn from(o: Observability) -> Self {
        ObservabilityDocument {
            o1: o.o1,
            o2: o.o2,
            o3: o.o3,
            o4: o.o4,
        }
    }
}

/// One parameter's predicted standard deviation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamStd {
    /// The name.
    pub name: String,
    /// σ (length unit, or degrees).
    pub std: f64,
}

/// The predicted accuracy of a spatial plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpatialPredictedDocument {
    /// σ used.
    pub sigma: f64,
    /// Per identified parameter.
    pub parameters: Vec<ParamStd>,
    /// RMS over 200 seeded random poses of the predicted position error of the
    /// calibrated model, √(tr(J_x·C·J_xᵀ)/3) per point.
    pub endeffector_rms: Option<f64>,
}

/// Scores a spatial plan (SPEC `evaluate`); a plan that cannot identify the set is
/// reported with `identifiable: false`, not refused.
pub fn spatial_evaluate(
    robot: &SpatialRobot,
    plan: &Plan,
    sigma: f64,
    test_poses: Option<&Plan>,
    seed: u64,
) -> Result<SpatialEvaluateDocument> {
    let set = spatial_identified(robot, seed);
    let model = Subset {
        model: &robot.arm,
        kept: set.kept.clone(),
    };
    let noise = spatial_noise(robot, sigma);
    let p = model.param_count();
    let layout = model.layout();
    let sv = scaled_singular_values(&model, plan, Some(&noise));
    let deficiency = rank_deficiency(&model, plan, &vec![0.0; p], Some(&noise));
    let rank = deficiency.as_ref().map_or(p, |d| d.rank);
    let info = information_matrix(&model, plan, &vec![0.0; p], Some(&noise))
        .ok_or(crate::error::DataError::BadCovariance { pose: 1 })?;
    let log_det = log_det_spd(&scaled(&info, &layout.scales()));
    let covariance = info.clone().cholesky().map(|c| c.inverse());
    let parameters = match &covariance {
        Some(c) if deficiency.is_none() => layout
            .params
            .iter()
            .enumerate()
            .map(|(j, prm)| ParamStd {
                name: prm.name.clone(),
                std: shown(prm.kind, c[(j, j)].max(0.0).sqrt()),
            })
            .collect(),
        _ => vec![],
    };
    // σ of the calibrated model's position at pose q: √(tr(J_x·C·J_xᵀ)/3) per point,
    // C the covariance of the identified parameters; the RMS over the points.
    let position_std = |c: &DMatrix<f64>, q: &[f64]| {
        let d = model.obs_dim();
        let mut j = DMatrix::zeros(d, p);
        model.param_jacobian(q, &vec![0.0; p], j.as_view_mut());
        let v = &j * c * j.transpose();
        let points = if robot.arm.measure == Measure::Pose { 1 } else { d / 3 };
        let total: f64 = (0..points)
            .map(|k| (0..3).map(|r| v[(3 * k + r, 3 * k + r)]).sum::<f64>() / 3.0)
            .sum();
        (total / points as f64).sqrt()
    };
    let endeffector_rms = match &covariance {
        Some(c) if deficiency.is_none() => {
            let test = random_pool(&model, 200, seed ^ 0xe7a1)?;
            let v: f64 = test.poses().map(|q| position_std(c, q).powi(2)).sum::<f64>() / test.m() as f64;
            Some(v.sqrt())
        }
        _ => None,
    };
    let test_poses = match (&covariance, test_poses) {
        (Some(c), Some(t)) if deficiency.is_none() => {
            let std: Vec<f64> = t.poses().map(|q| position_std(c, q)).collect();
            Some(SpatialTestPosesDocument {
                m: t.m(),
                rms: (std.iter().map(|s| s * s).sum::<f64>() / std.len().max(1) as f64).sqrt(),
                worst: std.iter().copied().fold(0.0, f64::max),
                std,
            })
        }
        _ => None,
    };
    let d_efficiency = match (log_det, deficiency.is_none()) {
        (Some(_), true) => {
            let pool = random_pool(&model, 1000, seed)?;
            let f: Vec<DMatrix<f64>> = factors(&model, &pool, &noise).into_iter().flatten().collect();
            let plan_f: Vec<DMatrix<f64>> = factors(&model, plan, &noise).into_iter().flatten().collect();
            match (approximate_design(&f, &PoolOptions::default())?, plan_log_det(&plan_f)) {
                (Some(a), Some(ld)) => Some(((ld - p as f64 * (plan.m() as f64).ln() - a.log_det) / p as f64).exp()),
                _ => None,
            }
        }
        _ => None,
    };
    let (smax, smin) = (sv.first().copied().unwrap_or(0.0), sv.last().copied().unwrap_or(0.0));
    Ok(SpatialEvaluateDocument {
        model: "spatial",
        n: plan.n(),
        m: plan.m(),
        p,
        identifiable: deficiency.is_none(),
        reason: deficiency.map(|d| Error::RankDeficient(Box::new(d)).to_string()),
        rank,
        log_det,
        d_efficiency,
        condition_number: if smin > 0.0 { smax / smin } else { f64::INFINITY },
        observability: observability(&model, plan, Some(&noise)).into(),
        test_poses,
        predicted: SpatialPredictedDocument {
            sigma,
            parameters,
            endeffector_rms,
        },
    })
}
