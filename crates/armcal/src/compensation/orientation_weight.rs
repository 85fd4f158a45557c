//! Pose targets in one unit: a model whose orientation residuals (rotation vectors, in
//! radians) are multiplied by a length L, so that an inverse kinematics on it weighs a
//! rotation error ‖Δρ‖ as the displacement L·‖Δρ‖ it causes at distance L, and one
//! tolerance bounds both ‖Δt‖ and L·‖Δρ‖.
//!
//! With W = diag(1, 1, 1, L, L, L) the model observes W·f = (t, L·ρ); its residual is
//! W·(W⁻¹y ⊖ f) and its Jacobians W·J. The zeros are those of the unweighted problem;
//! away from them the least-squares step is balanced. Targets are given to it as W·y
//! ([`OrientationWeighted::weigh_target`]).

use nalgebra::DMatrixViewMut;

use crate::model::calibration_model::{CalibrationModel, JointKind, ParamLayout};
use crate::model::joint::JointRange;

/// `model` (observations (t, ρ), d = 6) with its orientation rows weighted by
/// `length` (module docs).
#[derive(Debug, Clone)]
pub struct OrientationWeighted<'a, M: CalibrationModel + ?Sized> {
    /// The pose-observing model.
    pub model: &'a M,
    /// L, the length a radian of rotation error counts as.
    pub length: f64,
}

impl<M: CalibrationModel + ?Sized> OrientationWeighted<'_, M> {
    fn weigh(&self, rows: &mut DMatrixViewMut<'_, f64>) {
        for k in 3..rows.nrows().min(6) {
            rows.row_mut(k).scale_mut(self.length);
        }
    }

    /// W·y: an observation of the model as this weighted model sees it.
    pub fn weigh_target(&self, y: &[f64]) -> Vec<f64> {
        orientation_scaled(y, self.length)
    }

    /// W⁻¹·y.
    fn unweigh(&self, y: &[f64]) -> Vec<f64> {
        orientation_scaled(y, 1.0 / self.length)
    }
}

/// `y` with its orientation coordinates (3..6) multiplied by `factor`.
fn orientation_scaled(y: &[f64], factor: f64) -> Vec<f64> {
    let mut out = y.to_vec();
    for v in out.iter_mut().take(6).skip(3) {
        *v *= factor;
    }
    out
}

impl<M: CalibrationModel + ?Sized> CalibrationModel for OrientationWeighted<'_, M> {
    fn joints(&self) -> &[JointRange] {
        self.model.joints()
    }
    fn obs_dim(&self) -> usize {
        self.model.obs_dim()
    }
    fn layout(&self) -> ParamLayout {
        self.model.layout()
    }
    fn length_scale(&self) -> f64 {
        self.model.length_scale()
    }
    fn param_count(&self) -> usize {
        self.model.param_count()
    }
    fn scales(&self) -> Vec<f64> {
        self.model.scales()
    }
    fn predict(&self, q: &[f64], params: &[f64], out: &mut [f64]) {
        self.model.predict(q, params, out);
        for v in out.iter_mut().take(6).skip(3) {
            *v *= self.length;
        }
    }
    fn param_jacobian(&self, q: &[f64], params: &[f64], mut out: DMatrixViewMut<'_, f64>) {
        self.model.param_jacobian(q, params, out.as_view_mut());
        self.weigh(&mut out);
    }
    fn joint_jacobian(&self, q: &[f64], params: &[f64], mut out: DMatrixViewMut<'_, f64>) {
        self.model.joint_jacobian(q, params, out.as_view_mut());
        self.weigh(&mut out);
    }
    fn residual(&self, observed: &[f64], predicted: &[f64], out: &mut [f64]) {
        self.model
            .residual(&self.unweigh(observed), &self.unweigh(predicted), out);
        for v in out.iter_mut().take(6).skip(3) {
            *v *= self.length;
        }
    }
    fn displace(&self, predicted: &[f64], delta: &[f64], out: &mut [f64]) {
        self.model.displace(&self.unweigh(predicted), &self.unweigh(delta), out);
        for v in out.iter_mut().take(6).skip(3) {
            *v *= self.length;
        }
    }
    fn joint_kind(&self, j: usize) -> JointKind {
        self.model.joint_kind(j)
    }
    fn levels(&self, j: usize) -> Option<&[f64]> {
        self.model.levels(j)
    }
    fn pose_allowed(&self, q: &[f64]) -> bool {
        self.model.pose_allowed(q)
    }
}
