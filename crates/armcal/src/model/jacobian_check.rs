//! Central finite differences of a [`CalibrationModel`]'s prediction against its two
//! Jacobians: the check every model's tests run, planar or spatial.
//!
//! With step h_j = ε^{1/3}·max(1, |x_j|)·c_j, the central difference
//! (f(x + h_j e_j) ⊖ f(x − h_j e_j))/(2h_j) (⊖ the model's residual) has truncation error O(h²) and rounding
//! O(ε/h), both about ε^{2/3} ≈ 4e-11 relative to the model's size.

use nalgebra::DMatrix;

use crate::model::calibration_model::{joint_derivatives_by_differences, CalibrationModel};

/// The largest differences between the analytic Jacobians and central differences,
/// relative to the largest entry of each Jacobian (or 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JacobianCheck {
    /// max |∂f/∂π − FD| / max(1, max |∂f/∂π|).
    pub param: f64,
    /// max |∂f/∂q − FD| / max(1, max |∂f/∂q|).
    pub joint: f64,
}

fn central<M: CalibrationModel + ?Sized>(model: &M, q: &[f64], params: &[f64], wrt_joint: bool) -> DMatrix<f64> {
    let d = model.obs_dim();
    let cols = if wrt_joint { q.len() } else { params.len() };
    let mut out = DMatrix::zeros(d, cols);
    let (mut fp, mut fm, mut diff) = (vec![0.0; d], vec![0.0; d], vec![0.0; d]);
    let scales = if wrt_joint {
        vec![1.0; cols]
    } else {
        model.layout().scales()
    };
    for j in 0..cols {
        // A coordinate with levels is an input, not a reading: its column is zero.
        if wrt_joint && model.levels(j).is_some() {
            continue;
        }
        let x = if wrt_joint { q[j] } else { params[j] };
        // A parameter with scale s moves the observation by s per unit: step 1/s of it.
        let h = f64::EPSILON.cbrt() * x.abs().max(1.0) / scales[j].max(f64::MIN_POSITIVE).max(1.0);
        let (mut qp, mut pp) = (q.to_vec(), params.to_vec());
        let (mut qm, mut pm) = (q.to_vec(), params.to_vec());
        if wrt_joint {
            qp[j] += h;
            qm[j] -= h;
        } else {
            pp[j] += h;
            pm[j] -= h;
        }
        model.predict(&qp, &pp, &mut fp);
        model.predict(&qm, &pm, &mut fm);
        model.residual(&fp, &fm, &mut diff);
        for k in 0..d {
            out[(k, j)] = diff[k] / (2.0 * h);
        }
    }
    out
}

/// Compares both Jacobians of `model` at (q, π) with central differences.
pub fn check_jacobians<M: CalibrationModel + ?Sized>(model: &M, q: &[f64], params: &[f64]) -> JacobianCheck {
    let d = model.obs_dim();
    let mut jp = DMatrix::zeros(d, params.len());
    model.param_jacobian(q, params, jp.as_view_mut());
    let mut jq = DMatrix::zeros(d, q.len());
    model.joint_jacobian(q, params, jq.as_view_mut());
    let rel = |a: &DMatrix<f64>, b: &DMatrix<f64>| (a - b).amax() / a.amax().max(1.0);
    JacobianCheck {
        param: rel(&jp, &central(model, q, params, false)),
        joint: rel(&jq, &central(model, q, params, true)),
    }
}

/// The largest difference between a model's derivatives of its identification Jacobian
/// along the joints ([`CalibrationModel::param_jacobian_with_joint_derivatives`]) and
/// central differences of that Jacobian ([`joint_derivatives_by_differences`]),
/// relative to the largest derivative (or 1), or the largest difference between the
/// Jacobian given with them and [`CalibrationModel::param_jacobian`]'s, relative to its
/// largest entry, whichever is larger.
pub fn check_joint_derivatives<M: CalibrationModel + ?Sized>(model: &M, q: &[f64], params: &[f64]) -> f64 {
    let (d, p) = (model.obs_dim(), params.len());
    let (mut jacobian, mut alone) = (DMatrix::zeros(d, p), DMatrix::zeros(d, p));
    let mut analytic = DMatrix::zeros(q.len() * d, p);
    model.param_jacobian_with_joint_derivatives(q, params, jacobian.as_view_mut(), analytic.as_view_mut());
    model.param_jacobian(q, params, alone.as_view_mut());
    let mut differences = DMatrix::zeros(q.len() * d, p);
    joint_derivatives_by_differences(model, q, params, differences.as_view_mut());
    let rel = |a: &DMatrix<f64>, b: &DMatrix<f64>| (a - b).amax() / a.amax().max(1.0);
    rel(&analytic, &differences).max(rel(&alone, &jacobian))
}
