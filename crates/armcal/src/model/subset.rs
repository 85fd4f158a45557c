//! A model restricted to a subset of its parameters: the identified set of a model
//! whose full parameter vector is not identifiable. The parameters left out are held
//! at zero, π = P·π_s with P the selection of the kept columns, so the restricted
//! Jacobian is J·P (the kept columns of J), which the full model writes directly
//! ([`CalibrationModel::predict_many_with_jacobian_columns`]).

use nalgebra::DMatrixViewMut;

use crate::model::calibration_model::{CalibrationModel, JointKind, ParamLayout};
use crate::model::joint::JointRange;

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
    fn predict_many(&self, poses: &[f64], params: &[f64], f: &mut [f64]) {
        self.model.predict_many(poses, &self.expand(params), f)
    }
    fn param_jacobian(&self, q: &[f64], params: &[f64], out: DMatrixViewMut<'_, f64>) {
        let mut f = vec![0.0; self.model.obs_dim()];
        self.predict_with_jacobian(q, params, &mut f, out);
    }
    fn predict_with_jacobian(&self, q: &[f64], params: &[f64], f: &mut [f64], jacobian: DMatrixViewMut<'_, f64>) {
        self.model
            .predict_many_with_jacobian_columns(q, &self.expand(params), &self.kept, f, jacobian);
    }
    fn predict_many_with_jacobian(
        &self,
        poses: &[f64],
        params: &[f64],
        f: &mut [f64],
        jacobian: DMatrixViewMut<'_, f64>,
    ) {
        self.model
            .predict_many_with_jacobian_columns(poses, &self.expand(params), &self.kept, f, jacobian);
    }
    /// The columns `columns` of the subset's J·P are the full model's columns
    /// `kept[columns[c]]`.
    fn predict_many_with_jacobian_columns(
        &self,
        poses: &[f64],
        params: &[f64],
        columns: &[usize],
        f: &mut [f64],
        jacobian: DMatrixViewMut<'_, f64>,
    ) {
        let chosen: Vec<usize> = columns.iter().map(|&c| self.kept[c]).collect();
        self.model
            .predict_many_with_jacobian_columns(poses, &self.expand(params), &chosen, f, jacobian);
    }
    fn predict_many_with_jacobian_trig(
        &self,
        poses: &[f64],
        trig: &[(f64, f64)],
        params: &[f64],
        columns: Option<&[usize]>,
        f: &mut [f64],
        jacobian: DMatrixViewMut<'_, f64>,
    ) {
        let chosen: Vec<usize> = match columns {
            Some(columns) => columns.iter().map(|&c| self.kept[c]).collect(),
            None => self.kept.clone(),
        };
        self.model
            .predict_many_with_jacobian_trig(poses, trig, &self.expand(params), Some(&chosen), f, jacobian);
    }
    fn joint_jacobian(&self, q: &[f64], params: &[f64], out: DMatrixViewMut<'_, f64>) {
        self.model.joint_jacobian(q, &self.expand(params), out)
    }
    /// The full model's Jacobian and derivatives, the kept columns of them.
    fn param_jacobian_with_joint_derivatives(
        &self,
        q: &[f64],
        params: &[f64],
        mut jacobian: DMatrixViewMut<'_, f64>,
        mut derivatives: DMatrixViewMut<'_, f64>,
    ) {
        let p = self.model.param_count();
        let mut whole = nalgebra::DMatrix::zeros(jacobian.nrows(), p);
        let mut all = nalgebra::DMatrix::zeros(derivatives.nrows(), p);
        self.model.param_jacobian_with_joint_derivatives(
            q,
            &self.expand(params),
            whole.as_view_mut(),
            all.as_view_mut(),
        );
        for (c, &k) in self.kept.iter().enumerate() {
            jacobian.column_mut(c).copy_from(&whole.column(k));
            derivatives.column_mut(c).copy_from(&all.column(k));
        }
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
