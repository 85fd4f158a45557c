//! What every identification reports, computed once for every robot: the residuals at
//! the estimate and at the nominal model, σ̂ from whitened residuals, the condition of
//! the plan, and the per-pose numbers the warnings and the report read.
//!
//! # Definitions (docs/theory.md §7)
//! - A pose's residual is r_i = y_i ⊖ f(q_i, π̂) (`CalibrationModel::residual`); its
//!   observed points are the planar end-effector (x, y), each marker's x, y, z, or a
//!   pose's position. `rms_residual` is the RMS over all observed points of ‖r_point‖,
//!   `max_residual` the largest, `nominal_rms_residual` the same at π = 0.
//! - Whitened residuals r̃_i = L_i⁻¹·r_i with Σ_i = L_i·L_iᵀ the observation covariance
//!   at σ (σ on lengths, σ_angle on angles, a `[noise]` table's covariance and encoder
//!   noise): `sigma_scale` = √(Σ‖r̃_i‖²/(d·m − p)), 1 in expectation under the right
//!   noise model, and `sigma_hat` = `sigma_scale`·σ in the length unit. Without any σ
//!   the residuals are not whitened and σ̂ = √(Σ‖r_i‖²/(d·m − p)).

use std::sync::atomic::AtomicBool;

use crate::error::Result;
use crate::model::calibration_model::CalibrationModel;
use crate::model::observation_noise::ObservationNoise;
use crate::model::plan::{Measurements, Plan};
use crate::model::robot::Robot;
use crate::model::spatial::arm::Measure;

/// The residual summary of an identification (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct FitSummary {
    /// Poses m.
    pub m: usize,
    /// The size d of one observation.
    pub d: usize,
    /// Identified parameters p.
    pub p: usize,
    /// The residuals y_i ⊖ f(q_i, π̂), m·d values (not whitened).
    pub residuals: Vec<f64>,
    /// Each pose's position residual (the RMS over its points), length unit.
    pub pose_residuals: Vec<f64>,
    /// Each pose's whitened residual norm ‖r̃_i‖ (‖r_i‖ without a σ).
    pub whitened_norms: Vec<f64>,
    /// √(Σ‖r̃_i‖²/(d·m − p)); `None` without redundancy or without a σ.
    pub sigma_scale: Option<f64>,
    /// σ̂ in the length unit; `None` without redundancy.
    pub sigma_hat: Option<f64>,
    /// RMS over the observed points of the position residual.
    pub rms_residual: f64,
    /// The largest position residual of a point.
    pub max_residual: f64,
    /// The largest orientation residual (rad), for a pose measurement.
    pub max_angle_residual: Option<f64>,
    /// `rms_residual` of the nominal model (π = 0) on the same data.
    pub nominal_rms_residual: f64,
    /// d·m − p.
    pub dof: usize,
}

/// The position errors ‖r_point‖ of the observed points of one pose's residual.
pub fn point_errors<'a>(robot: &Robot, r: &'a [f64]) -> impl Iterator<Item = f64> + 'a {
    point_norms2(robot, r).map(f64::sqrt)
}

/// The squared norms of the observed points of one pose's residual (module docs).
fn point_norms2<'a>(robot: &Robot, r: &'a [f64]) -> impl Iterator<Item = f64> + 'a {
    let (width, points) = match robot.spatial().map(|a| &a.measure) {
        None => (2, 1),
        Some(Measure::Position { .. }) => (3, r.len() / 3),
        Some(Measure::Pose) => (3, 1),
    };
    r.chunks(width).take(points).map(|c| c.iter().map(|v| v * v).sum())
}

/// The residuals y ⊖ f(q, π) of every pose, m·d values.
pub fn residuals(model: &dyn CalibrationModel, data: &Measurements, params: &[f64]) -> Vec<f64> {
    residuals_with(model, data, params, &AtomicBool::new(false)).unwrap_or_default()
}

/// [`residuals`], stopped with [`Error::Cancelled`](crate::error::Error::Cancelled) once
/// `cancel` is set (checked every chunk of 4096 poses; the chunks are computed in
/// parallel, each pose's residual its own).
pub fn residuals_with(
    model: &dyn CalibrationModel,
    data: &Measurements,
    params: &[f64],
    cancel: &AtomicBool,
) -> Result<Vec<f64>> {
    crate::estimate::iterative::residuals_of(model, &data.plan, &data.observations, params, cancel)
}

/// The RMS and the largest position residual of the observed points of `residuals`.
pub fn point_stats(robot: &Robot, residuals: &[f64], d: usize) -> (f64, f64, Vec<f64>) {
    let (mut sum, mut count, mut max) = (0.0, 0usize, 0.0f64);
    let mut per_pose = Vec::with_capacity(residuals.len() / d.max(1));
    for r in residuals.chunks_exact(d.max(1)) {
        let (mut own, mut k) = (0.0, 0usize);
        for s2 in point_norms2(robot, r) {
            sum += s2;
            own += s2;
            count += 1;
            k += 1;
            max = max.max(s2.sqrt());
        }
        per_pose.push((own / k.max(1) as f64).sqrt());
    }
    ((sum / count.max(1) as f64).sqrt(), max, per_pose)
}

/// Each pose's whitened residual norm ‖L_i⁻¹·r_i‖ under `noise` at π.
pub fn whitened_norms(
    model: &dyn CalibrationModel,
    plan: &Plan,
    params: &[f64],
    residuals: &[f64],
    noise: &ObservationNoise,
) -> Vec<f64> {
    let d = model.obs_dim();
    // Uncorrelated device noise and perfect encoders: L is the same diagonal at every
    // pose.
    if let Some(scales) = noise.row_scales() {
        return residuals
            .chunks_exact(d)
            .map(|r| match &scales {
                Some(inv) => r.iter().zip(inv).map(|(v, w)| (v * w) * (v * w)).sum::<f64>().sqrt(),
                None => f64::NAN,
            })
            .collect();
    }
    plan.poses()
        .zip(residuals.chunks_exact(d))
        .map(|(q, r)| {
            let r = nalgebra::DVector::from_column_slice(r);
            noise
                .covariance(model, q, params)
                .cholesky()
                .and_then(|c| c.l().solve_lower_triangular(&r))
                .map_or(f64::NAN, |z| z.norm())
        })
        .collect()
}

impl FitSummary {
    /// The summary of the estimate `params` (the model's full vector) with `p`
    /// identified parameters, on `data`, under the robot's noise at σ (`None`: not
    /// whitened).
    pub fn new(robot: &Robot, data: &Measurements, params: &[f64], p: usize, sigma: Option<f64>) -> FitSummary {
        let res = residuals(robot.model(), data, params);
        FitSummary::with_residuals(robot, data, params, res, p, sigma)
    }

    /// [`FitSummary::new`] with the residuals y ⊖ f(q, π) at the estimate (m·d values)
    /// given, as an estimator that computed them returns them.
    pub fn with_residuals(
        robot: &Robot,
        data: &Measurements,
        params: &[f64],
        res: Vec<f64>,
        p: usize,
        sigma: Option<f64>,
    ) -> FitSummary {
        let never = AtomicBool::new(false);
        match FitSummary::with_residuals_with(robot, data, params, res, p, sigma, &never) {
            Ok(s) => s,
            Err(_) => unreachable!("a flag that is never set does not cancel"),
        }
    }

    /// [`FitSummary::with_residuals`], stopped with [`Error::Cancelled`](crate::error::Error::Cancelled) once `cancel`
    /// is set (its pass over the poses, the nominal model's residuals, checks it).
    pub fn with_residuals_with(
        robot: &Robot,
        data: &Measurements,
        params: &[f64],
        res: Vec<f64>,
        p: usize,
        sigma: Option<f64>,
        cancel: &AtomicBool,
    ) -> Result<FitSummary> {
        let model = robot.model();
        let d = model.obs_dim();
        let m = data.m();
        debug_assert_eq!(res.len(), m * d);
        let (rms, max, pose_residuals) = point_stats(robot, &res, d);
        let nominal = residuals_with(model, data, &vec![0.0; params.len()], cancel)?;
        let (nominal_rms, _, _) = point_stats(robot, &nominal, d);
        let whitened = match sigma {
            Some(s) => whitened_norms(model, &data.plan, params, &res, &robot.noise(s)),
            None => res
                .chunks_exact(d)
                .map(|r| r.iter().map(|v| v * v).sum::<f64>().sqrt())
                .collect(),
        };
        let dof = (d * m).saturating_sub(p);
        let wrss: f64 = whitened.iter().map(|v| v * v).sum();
        let scale = (dof > 0).then(|| (wrss / dof as f64).sqrt());
        let (sigma_scale, sigma_hat) = match (scale, sigma) {
            (Some(k), Some(s)) => (Some(k), Some(k * s)),
            (k, None) => (None, k),
            (None, _) => (None, None),
        };
        let max_angle_residual = (robot.spatial().map(|a| &a.measure) == Some(&Measure::Pose)).then(|| {
            res.chunks_exact(d)
                .map(|r| (r[3] * r[3] + r[4] * r[4] + r[5] * r[5]).sqrt())
                .fold(0.0, f64::max)
        });
        Ok(FitSummary {
            m,
            d,
            p,
            residuals: res,
            pose_residuals,
            whitened_norms: whitened,
            sigma_scale,
            sigma_hat,
            rms_residual: rms,
            max_residual: max,
            max_angle_residual,
            nominal_rms_residual: nominal_rms,
            dof,
        })
    }
}
