//! Generalised least squares under a noise model (`[noise]`): "whiten, then the same
//! linear least squares". The weighted information and its prediction are in
//! [`crate::information::planar::weighted`] (re-exported here); the synthesis of such noise is in
//! [`crate::simulation`]; the weighted exchange in [`crate::design`].
//!
//! With z = a + ib, model (1) is linear in the real unknowns (a_u, b_u):
//! x_p = Σ_u (Re E_pu·a_u − Im E_pu·b_u), y_p = Σ_u (Im E_pu·a_u + Re E_pu·b_u), i.e.
//! P_p = A_p·(a, b). With Σ_p = Σ_meas + J_q·diag(σ_q²)·J_qᵀ and W_p = L_p⁻¹
//! (Σ_p = L_p·L_pᵀ), GLS minimises Σ_p ‖W_p(P_p − A_p·(a,b))‖²: one linear solve by
//! QR; with encoder noise Σ_p depends on the estimate through J_q, so the weights are
//! iterated. The information matrix is M = Σ_p A_pᵀ Σ_p⁻¹ A_p and the covariance of
//! (a, b) is M⁻¹; the map (a, b) ↦ (Δθ, Δl, x₀, y₀) carries it to the parameters.

use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::information::planar::weighted::whitened_rows;
pub use crate::information::planar::weighted::{
    covariance_from_ab, pose_information, predicted_covariance, weighted_log_det, weighted_value,
};
use crate::information::{design_row, Covariance, Information};
use crate::linalg::LsAccumulator;
use crate::model::plan::Measurements;
use crate::model::planar::arm::PlanarArm;
use crate::model::planar::geometric_errors::GeometricErrors;
use crate::model::planar::noise::NoiseModel;

/// The GLS estimate under `noise`: the errors, z, the residual sum of squares of the
/// whitened residuals, and the covariance (AᵀΣ⁻¹A)⁻¹ mapped to the parameters, scaled
/// by s² = RSS_w/(2m − p) when the data have redundancy.
pub fn estimate_gls(
    arm: &PlanarArm,
    data: &Measurements,
    noise: &NoiseModel,
) -> Result<(GeometricErrors, Vec<Complex64>, Option<Covariance>)> {
    data.plan.check(arm)?;
    let n = arm.n();
    let pc = arm.complex_params();
    let m = data.m();
    let mut current: Option<GeometricErrors> = None;
    let mut row = vec![Complex64::new(0.0, 0.0); pc];
    let (mut rx, mut ry) = (vec![0.0; 2 * pc], vec![0.0; 2 * pc]);
    let passes = if noise.has_joint_noise() { 6 } else { 1 };
    let mut out = None;
    for _ in 0..passes {
        let mut acc = LsAccumulator::<f64>::with_rows_hint(2 * pc, 2 * m);
        for (q, xy) in data.plan.poses().zip(data.xy()) {
            design_row(arm, q, &mut row);
            let w = NoiseModel::whitener(crate::model::planar::kinematics::position_covariance(
                noise,
                arm,
                q,
                current.as_ref(),
            ));
            let (ox, oy) = whitened_rows(&row, w, *xy, &mut rx, &mut ry);
            acc.push_row(&rx, ox);
            acc.push_row(&ry, oy);
        }
        let f = acc.finish();
        let not_id = || Error::NotIdentifiable(Box::new(Information::new(arm, &data.plan).identifiability()));
        let (rinv, kappa) = f.inverse_r().ok_or_else(not_id)?;
        if kappa * kappa > crate::information::MAX_CONDITION * 1e4 {
            return Err(not_id());
        }
        let ab = &rinv * &f.c;
        let z: Vec<Complex64> = (0..pc).map(|u| Complex64::new(ab[2 * u], ab[2 * u + 1])).collect();
        let e = GeometricErrors::from_link_vectors(arm, &z);
        let change = current.as_ref().map_or(f64::INFINITY, |c| {
            c.dl.iter().zip(&e.dl).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
        });
        current = Some(e.clone());
        let dof = 2 * m as i64 - 2 * pc as i64;
        let s2 = if dof > 0 { f.rss / dof as f64 } else { 1.0 };
        let cov_ab = &rinv * rinv.transpose() * s2;
        out = Some((e, z.clone(), (dof > 0).then(|| covariance_from_ab(&cov_ab, &z, n))));
        if change < 1e-12 * arm.reach() {
            break;
        }
    }
    out.ok_or_else(|| Error::NotIdentifiable(Box::new(Information::new(arm, &data.plan).identifiability())))
}

/// The whitened residual scale s_w = √(Σ_p r_pᵀΣ_p⁻¹r_p / (2m − p)) of an identification
/// under a noise model: 1 in expectation when the model is right.
pub fn whitened_scale(
    arm: &PlanarArm,
    data: &Measurements,
    errors: &GeometricErrors,
    residuals: &[[f64; 2]],
    noise: &NoiseModel,
) -> Option<f64> {
    let dof = (2 * data.m()).checked_sub(arm.params()).filter(|&d| d > 0)?;
    let rss: f64 = data
        .plan
        .poses()
        .zip(residuals)
        .map(|(q, r)| {
            let w = NoiseModel::whitener(crate::model::planar::kinematics::position_covariance(
                noise,
                arm,
                q,
                Some(errors),
            ));
            let a = w[0][0] * r[0];
            let b = w[1][0] * r[0] + w[1][1] * r[1];
            a * a + b * b
        })
        .sum();
    Some((rss / dof as f64).sqrt())
}
