//! A model restricted to a subset of its parameters: the identified set of a model
//! whose full parameter vector is not identifiable. The parameters left out are held
//! at zero, π = P·π_s with P the selection of the kept columns, so the restricted
//! Jacobian is J·P (the kept columns of J).

use nalgebra::{DMatrix, DMatrixViewMut};

use crate::model::calibration_model::{CalibrationModel, JointKind, ParamLayout};
use crate::model::joint::JointRange;

/// Poses per call of the full model in [`Subset`]'s plan evaluation: the full Jacobian of
/// these poses stays in the second-level cache (tens of kilobytes for a few markers),
/// and the full model's work on the parameters (a spatial arm's error frames) is shared
/// by enough poses not to show (measured on the UR5: 16 poses made a Monte Carlo trial
/// of m = 60 7 % slower than one call, 64 as fast).
const SUBSET_CHUNK_POSES: usize = 64;

/// `model` with only the parameters `kept` (indices into its layout, increasing) free.
#[derive(Debug, Clone)]
pub struct Subset<'a, M: CalibrationModel + ?Sized> {
    /// The full model.
    pub model: &'a M,
    /// The free parameters' indices in the full layout.
    pub kept: Vec<usize>,
}

impl<M: CalibrationModel + ?Sized> Subset<'_, M> {
    /// The full parameter vector P·π_s: the kept values in place, zeros elsewhere.
    pub fn expand(&self, params: &[f64]) -> Vec<f64> {
        let mut full = vec![0.0; self.model.param_count()];
        for (&k, &v) in self.kept.iter().zip(params) {
            full[k] = v;
        }
        full
    }
}

impl<M: CalibrationModel + ?Sized> CalibrationModel for Subset<'_, M> {
    fn joints(&self) -> &[JointRange] {
        self.model.joints()
    }
    fn obs_dim(&self) -> usize {
        self.model.obs_dim()
    }
    fn layout(&self) -> ParamLayout {
        let full = self.model.layout();
        ParamLayout {
            params: self.kept.iter().map(|&k| full.params[k].clone()).collect(),
        }
    }
    fn length_scale(&self) -> f64 {
        self.model.length_scale()
    }
    fn param_count(&self) -> usize {
        self.kept.len()
    }
    fn scales(&self) -> Vec<f64> {
        let s = self.model.scales();
        self.kept.iter().map(|&k| s[k]).collect()
    }
    fn predict(&self, q: &[f64], params: &[f64], out: &mut [f64]) {
        self.model.predict(q, &self.expand(params), out)
    }
    fn param_jacobian(&self, q: &[f64], params: &[f64], mut out: DMatrixViewMut<'_, f64>) {
        let mut full = DMatrix::zeros(self.model.obs_dim(), self.model.param_count());
        self.model.param_jacobian(q, &self.expand(params), full.as_view_mut());
        for (c, &k) in self.kept.iter().enumerate() {
            out.column_mut(c).copy_from(&full.column(k));
        }
    }
    fn predict_with_jacobian(&self, q: &[f64], params: &[f64], f: &mut [f64], mut jacobian: DMatrixViewMut<'_, f64>) {
        let mut full = DMatrix::zeros(self.model.obs_dim(), self.model.param_count());
        self.model
            .predict_with_jacobian(q, &self.expand(params), f, full.as_view_mut());
        for (c, &k) in self.kept.iter().enumerate() {
            jacobian.column_mut(c).copy_from(&full.column(k));
        }
    }
    fn predict_many_with_jacobian(
        &self,
        poses: &[f64],
        params: &[f64],
        f: &mut [f64],
        mut jacobian: DMatrixViewMut<'_, f64>,
    ) {
        // The full Jacobian a chunk of poses at a time, into one buffer small enough to
        // stay in cache, rather than the whole plan's full J at once.
        let (n, d) = (self.dof().max(1), self.obs_dim());
        let full_params = self.expand(params);
        let chunk = SUBSET_CHUNK_POSES.min(poses.len() / n).max(1);
        let mut full = DMatrix::zeros(chunk * d, self.model.param_count());
        for (i, group) in poses.chunks(chunk * n).enumerate() {
            let rows = group.len() / n * d;
            let at = i * chunk * d;
            let mut view = full.rows_mut(0, rows);
            self.model
                .predict_many_with_jacobian(group, &full_params, &mut f[at..at + rows], view.as_view_mut());
            for (c, &k) in self.kept.iter().enumerate() {
                jacobian
                    .view_mut((at, c), (rows, 1))
                    .copy_from(&view.view((0, k), (rows, 1)));
            }
        }
    }
    fn joint_jacobian(&self, q: &[f64], params: &[f64], out: DMatrixViewMut<'_, f64>) {
        self.model.joint_jacobian(q, &self.expand(params), out)
    }
    fn residual(&self, observed: &[f64], predicted: &[f64], out: &mut [f64]) {
        self.model.residual(observed, predicted, out)
    }
    fn displace(&self, predicted: &[f64], delta: &[f64], out: &mut [f64]) {
        self.model.displace(predicted, delta, out)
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
