//! What every spatial command starts from: the robot's observation noise, its
//! identified set, pose factors on that set, and seeded random poses.

use crate::design::model_exchange::sample_allowed;
use crate::error::infeasibility::Infeasibility;
use crate::error::{Error, Result};
use crate::information::identifiable_set::{identifiable_set, IdentifiabilityOptions, IdentifiableSet};
use crate::information::model_information::pose_rows;
use crate::io::spatial_robot::SpatialRobot;
use crate::linalg::log_det_spd;
use crate::model::calibration_model::{CalibrationModel, ParamKind, ParamLayout};
use crate::model::observation_noise::ObservationNoise;
use crate::model::plan::Plan;
use crate::model::spatial::Measure;
use nalgebra::DMatrix;
use rand::SeedableRng;
use serde::Serialize;

/// The observation noise of a spatial robot: σ² on every position coordinate and
/// σ_angle² on every orientation angle (diagonal).
pub fn spatial_noise(robot: &SpatialRobot, sigma: f64) -> ObservationNoise {
    let arm = &robot.arm;
    let d = arm.obs_dim();
    let mut device = DMatrix::identity(d, d) * (sigma * sigma);
    if arm.measure == Measure::Pose {
        for c in 3..6 {
            device[(c, c)] = robot.sigma_angle * robot.sigma_angle;
        }
    }
    ObservationNoise {
        device,
        joint_sigma: vec![0.0; arm.n()],
    }
}

/// The identified set of a spatial robot (module docs), under its noise.
pub fn spatial_identified(robot: &SpatialRobot, seed: u64) -> IdentifiableSet {
    let noise = spatial_noise(robot, robot.sigma);
    identifiable_set(&robot.arm, Some(&noise), &IdentifiabilityOptions { samples: 100, seed })
}

/// A parameter's value in output units: degrees for angles.
pub(super) fn shown(kind: ParamKind, v: f64) -> f64 {
    if kind == ParamKind::Angle {
        v.to_degrees()
    } else {
        v
    }
}

/// A parameter held at zero and what absorbs it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FixedDocument {
    /// The parameter.
    pub name: String,
    /// The identified parameters that absorb its effect, largest coefficient first.
    pub absorbed_into: Vec<String>,
    /// Their coefficients: π_k moves by coefficient·π_f (in output units).
    pub coefficients: Vec<f64>,
}

/// The fixed parameters of an identified set, for JSON.
pub fn fixed_documents(layout: &ParamLayout, set: &IdentifiableSet) -> Vec<FixedDocument> {
    set.fixed
        .iter()
        .map(|f| {
            let kf = layout.params[f.index].kind;
            FixedDocument {
                name: layout.params[f.index].name.clone(),
                absorbed_into: f
                    .absorbed_into
                    .iter()
                    .map(|(k, _)| layout.params[*k].name.clone())
                    .collect(),
                coefficients: f
                    .absorbed_into
                    .iter()
                    .map(|(k, c)| {
                        // c converts π_f into π_k in internal units (rad, length).
                        shown(layout.params[*k].kind, 1.0) * c / shown(kf, 1.0)
                    })
                    .collect(),
            }
        })
        .collect()
}

/// Pose factors F = L⁻¹·J·S (k × p) of the identified set at the nominal parameters.
pub(super) fn factors<M: CalibrationModel + ?Sized>(
    model: &M,
    poses: &Plan,
    noise: &ObservationNoise,
) -> Vec<Option<DMatrix<f64>>> {
    let scales = model.scales();
    let zero = vec![0.0; scales.len()];
    poses
        .poses()
        .map(|q| {
            let mut f = pose_rows(model, q, &zero, None, Some(noise))?.jacobian;
            for (j, s) in scales.iter().enumerate() {
                f.column_mut(j).scale_mut(*s);
            }
            Some(f)
        })
        .collect()
}

pub(super) fn plan_log_det(factors: &[DMatrix<f64>]) -> Option<f64> {
    let p = factors.first()?.ncols();
    let m = factors.iter().fold(DMatrix::zeros(p, p), |a, f| a + f.transpose() * f);
    log_det_spd(&m)
}

/// Random allowed poses (seeded), for the estimated optimum over the joint box.
pub(super) fn random_pool<M: CalibrationModel + ?Sized>(model: &M, count: usize, seed: u64) -> Result<Plan> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(31);
    let rows: Vec<Vec<f64>> = (0..count)
        .map(|_| sample_allowed(model, &mut rng))
        .collect::<Option<_>>()
        .ok_or(Error::Infeasible(Infeasibility::NoFeasiblePose))?;
    Ok(Plan::from_rows(model.dof(), &rows)?)
}
