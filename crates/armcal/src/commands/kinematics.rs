//! What a robot measures and how that changes with its errors, in the terms of its
//! files: the forward kinematics, the Jacobian of the reported parameters and the
//! information of a plan (Python's `Arm.fk`, `Arm.jacobian`, `armcal.information`).
//!
//! - **Forward kinematics** is `synth` without noise: the observation columns of
//!   [`Robot::observation_header`] (x, y of a planar arm; each marker's x, y, z; a pose's
//!   x, y, z and roll, pitch, yaw in degrees), bit for bit what `armcal synth --sigma 0`
//!   writes.
//! - **The Jacobian** of those columns with respect to the reported parameters
//!   r = T·π ([`Robot::report_matrix`]), in output units (per degree for an angle):
//!   J_r = J_π·T⁻¹·D, with D = diag(π/180 for an angle, 1 otherwise), solved by LU
//!   (Tᵀ·X = J_πᵀ). A pose's orientation rows are the model's angular velocity ω mapped
//!   to roll-pitch-yaw rates: for R = Rz(ψ)·Ry(θ)·Rx(φ), ω = E·(φ̇, θ̇, ψ̇) with
//!   E = [cosψ·cosθ, −sinψ, 0; sinψ·cosθ, cosψ, 0; −sinθ, 0, 1], so the rows are
//!   (180/π)·E⁻¹·J_ω (singular at θ = ±90°, where roll and yaw are one angle).
//! - **The information** of a plan on the reported parameters at the nominal robot,
//!   M_r = D·T⁻ᵀ·(Σ_i J̃_iᵀJ̃_i)·T⁻¹·D with J̃_i the model's rows whitened by the robot's
//!   noise at σ (docs/theory.md §7): its inverse is the covariance of the reported
//!   estimates, in output units, when M_r is regular.

use nalgebra::{DMatrix, Matrix3, Rotation3, Vector3};

use super::synth::{synth, SynthRequest};
use crate::error::{DataError, Error, Result};
use crate::information::matrix::pose_rows;
use crate::model::calibration_model::ParamKind;
use crate::model::plan::Plan;
use crate::model::robot::{Errors, Robot};
use crate::model::spatial::arm::Measure;

/// The observation columns of every pose of `plan` (model coordinates) under `errors`
/// (module docs): one row per pose.
pub fn forward_kinematics(robot: &Robot, plan: &Plan, errors: &Errors) -> Result<Vec<Vec<f64>>> {
    let outcome = synth(
        robot,
        plan,
        errors,
        &SynthRequest {
            sigma: Some(0.0),
            seed: 1,
        },
    )?;
    let n = robot.n();
    Ok(outcome.rows().into_iter().map(|r| r[n..].to_vec()).collect())
}

/// D·T⁻¹ applied on the right of `j` (k × p): the columns of the model's parameters
/// turned into the reported parameters' in output units (module docs).
fn to_reported(robot: &Robot, j: &DMatrix<f64>) -> DMatrix<f64> {
    // T is square and invertible (Robot::report_matrix): the identity or a planar
    // arm's unit triangular map.
    let t = robot.report_matrix();
    let mut out = t
        .transpose()
        .lu()
        .solve(&j.transpose())
        .unwrap_or_else(|| j.transpose())
        .transpose();
    for (c, p) in robot.parameters().iter().enumerate() {
        if p.kind == ParamKind::Angle {
            out.column_mut(c).scale_mut(std::f64::consts::PI / 180.0);
        }
    }
    out
}

/// The Jacobian of [`forward_kinematics`]'s columns with respect to the reported
/// parameters (module docs): pose i's d rows at rows i·d…, columns in the order of
/// [`Robot::parameter_names`].
pub fn reported_jacobian(robot: &Robot, plan: &Plan, errors: &Errors) -> Result<DMatrix<f64>> {
    robot.check_plan(plan)?;
    robot.check_params(&errors.params)?;
    let model = robot.model();
    let (d, p) = (model.obs_dim(), model.param_count());
    let pose = robot.spatial().is_some_and(|a| a.measure == Measure::Pose);
    let mut out = DMatrix::zeros(plan.m() * d, robot.parameters().len());
    let mut f = vec![0.0; d];
    for (i, q) in plan.poses().enumerate() {
        let mut j = DMatrix::zeros(d, p);
        model.predict_with_jacobian(q, &errors.params, &mut f, j.as_view_mut());
        if pose {
            let (_, pitch, yaw) = Rotation3::from_scaled_axis(Vector3::new(f[3], f[4], f[5])).euler_angles();
            let (sy, cy, sp, cp) = (yaw.sin(), yaw.cos(), pitch.sin(), pitch.cos());
            let e = Matrix3::new(cy * cp, -sy, 0.0, sy * cp, cy, 0.0, -sp, 0.0, 1.0);
            let lu = e.lu();
            for c in 0..p {
                let w = Vector3::new(j[(3, c)], j[(4, c)], j[(5, c)]);
                let rates = lu
                    .solve(&w)
                    .filter(|v| v.iter().all(|x| x.is_finite()) && cp.abs() > 1e-12)
                    .ok_or(Error::Data(DataError::GimbalLock { pose: i + 1 }))?
                    * (180.0 / std::f64::consts::PI);
                for k in 0..3 {
                    j[(3 + k, c)] = rates[k];
                }
            }
        }
        let cols = out.ncols();
        out.view_mut((i * d, 0), (d, cols)).copy_from(&to_reported(robot, &j));
    }
    Ok(out)
}

/// The information of `plan` on the reported parameters at the nominal robot, under
/// its noise at σ (module docs), p × p in the order of [`Robot::parameter_names`].
pub fn reported_information(robot: &Robot, plan: &Plan) -> Result<DMatrix<f64>> {
    robot.check_plan(plan)?;
    let model = robot.model();
    let p = model.param_count();
    let noise = robot.noise(robot.sigma().unwrap_or(1.0));
    let zero = vec![0.0; p];
    let mut m = DMatrix::zeros(p, p);
    for (i, q) in plan.poses().enumerate() {
        let rows = pose_rows(model, q, &zero, None, Some(&noise))
            .ok_or(Error::Data(DataError::NoiseNotDefinite { pose: i + 1 }))?;
        m += rows.jacobian.transpose() * &rows.jacobian;
    }
    // M_r = (D·T⁻ᵀ)·M·(T⁻¹·D): apply the right factor, then the left as its transpose.
    let right = to_reported(robot, &m);
    Ok(to_reported(robot, &right.transpose()).transpose())
}
