//! The weighted information matrix under a noise model (`[noise]`): with z = a + ib,
//! model (1) is linear in the real unknowns (a_u, b_u), P_p = A_p·(a, b), and with
//! Σ_p = Σ_meas + J_q·diag(σ_q²)·J_qᵀ the information is M = Σ_p A_pᵀ Σ_p⁻¹ A_p; the
//! covariance of (a, b) is M⁻¹, mapped to the parameters (Δθ, Δl, x₀, y₀). Its D, A and
//! E values are the design criteria under the noise model.

use nalgebra::DMatrix;
use num_complex::Complex64;

use crate::information::{design_row, Covariance};
use crate::linalg::LsAccumulator;
use crate::model::plan::Plan;
use crate::model::planar::arm::PlanarArm;
use crate::model::planar::noise::NoiseModel;

/// The two whitened real rows and observations of pose p: W·A_p and W·P_p.
pub(crate) fn whitened_rows(
    e: &[Complex64],
    w: [[f64; 2]; 2],
    xy: [f64; 2],
    rx: &mut [f64],
    ry: &mut [f64],
) -> (f64, f64) {
    for (u, c) in e.iter().enumerate() {
        let (ax, bx, ay, by) = (c.re, -c.im, c.im, c.re);
        rx[2 * u] = w[0][0] * ax;
        rx[2 * u + 1] = w[0][0] * bx;
        ry[2 * u] = w[1][0] * ax + w[1][1] * ay;
        ry[2 * u + 1] = w[1][0] * bx + w[1][1] * by;
    }
    (w[0][0] * xy[0], w[1][0] * xy[0] + w[1][1] * xy[1])
}

/// The covariance of the parameters from that of (a_0, b_0, a_1, b_1, …) at z
/// ([`Covariance::from_ab`] with the first n entries of z).
pub fn covariance_from_ab(cov_ab: &DMatrix<f64>, z: &[Complex64], n: usize) -> Covariance {
    Covariance::from_ab(cov_ab, &z[..n])
}

/// The weighted information matrix M = Σ_p A_pᵀ·Σ_p⁻¹·A_p of a plan at the nominal model
/// (2p_c × 2p_c, in (a, b) coordinates), as the triangular factor of the whitened A.
fn weighted_factor(arm: &PlanarArm, plan: &Plan, noise: &NoiseModel) -> crate::linalg::LsFactor<f64> {
    let pc = arm.complex_params();
    let mut acc = LsAccumulator::<f64>::with_rows_hint(2 * pc, 2 * plan.m());
    let mut row = vec![Complex64::new(0.0, 0.0); pc];
    let (mut rx, mut ry) = (vec![0.0; 2 * pc], vec![0.0; 2 * pc]);
    for q in plan.poses() {
        design_row(arm, q, &mut row);
        let w = NoiseModel::whitener(crate::model::planar::kinematics::position_covariance(
            noise, arm, q, None,
        ));
        whitened_rows(&row, w, [0.0, 0.0], &mut rx, &mut ry);
        acc.push_row(&rx, 0.0);
        acc.push_row(&ry, 0.0);
    }
    acc.finish()
}

/// log det M of the weighted information matrix (the D-criterion under a noise model).
pub fn weighted_log_det(arm: &PlanarArm, plan: &Plan, noise: &NoiseModel) -> f64 {
    let f = weighted_factor(arm, plan, noise);
    (0..f.r.nrows()).map(|k| 2.0 * f.r[(k, k)].abs().ln()).sum()
}

/// The predicted covariance M⁻¹ of the parameters under the noise model, at the nominal
/// model; `None` when the plan is not identifiable.
pub fn predicted_covariance(arm: &PlanarArm, plan: &Plan, noise: &NoiseModel) -> Option<Covariance> {
    let f = weighted_factor(arm, plan, noise);
    let (rinv, kappa) = f.inverse_r()?;
    if kappa * kappa > crate::information::MAX_CONDITION * 1e4 {
        return None;
    }
    let z: Vec<Complex64> = arm.lengths().iter().map(|&l| Complex64::new(l, 0.0)).collect();
    Some(covariance_from_ab(&(&rinv * rinv.transpose()), &z, arm.n()))
}

/// The weighted information contribution A_pᵀ·Σ_p⁻¹·A_p of one pose (2p_c × 2p_c).
pub fn pose_information(arm: &PlanarArm, q: &[f64], noise: &NoiseModel) -> DMatrix<f64> {
    let pc = arm.complex_params();
    let mut row = vec![Complex64::new(0.0, 0.0); pc];
    design_row(arm, q, &mut row);
    let w = NoiseModel::whitener(crate::model::planar::kinematics::position_covariance(
        noise, arm, q, None,
    ));
    let (mut rx, mut ry) = (vec![0.0; 2 * pc], vec![0.0; 2 * pc]);
    whitened_rows(&row, w, [0.0, 0.0], &mut rx, &mut ry);
    let a = DMatrix::from_fn(2, 2 * pc, |i, j| if i == 0 { rx[j] } else { ry[j] });
    a.transpose() * a
}

fn log_det_real(m: &DMatrix<f64>) -> f64 {
    match m.clone().cholesky() {
        Some(c) => (0..m.nrows()).map(|i| 2.0 * c.l_dirty()[(i, i)].ln()).sum(),
        None => f64::NEG_INFINITY,
    }
}

/// The value to maximise for a criterion on the weighted information M: log det M (D),
/// −tr M⁻¹ (A: Σ_k E|δz_k|², unit-consistent in the (a, b) coordinates), λ_min(M) (E).
pub fn weighted_value(m: &DMatrix<f64>, criterion: crate::information::criterion::Criterion) -> f64 {
    use crate::information::criterion::Criterion;
    match criterion {
        Criterion::A => match m.clone().cholesky() {
            Some(c) => -c.inverse().trace(),
            None => f64::NEG_INFINITY,
        },
        Criterion::E => nalgebra::SymmetricEigen::new(m.clone())
            .eigenvalues
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min),
        _ => log_det_real(m),
    }
}
