//! The planar arm of the paper as a [`CalibrationModel`]: observation (x, y), d = 2,
//! parameters π = (Δθ_1..Δθ_n, Δl_1..Δl_n[, x₀, y₀]), prediction (1) and the Jacobians
//! (7)–(8) of [`kinematics`](crate::model::planar::kinematics). The generic algorithms see the
//! arm through this impl; its fast paths (the complex-linear exact estimator, the
//! closed-form plans, D* and the certificate) use the arm directly.

use nalgebra::DMatrixViewMut;

use crate::model::planar::arm::PlanarArm;

use crate::model::planar::geometric_errors::GeometricErrors;

use crate::model::calibration_model::{CalibrationModel, Param, ParamKind, ParamLayout};
use crate::model::joint::JointRange;
use crate::model::planar::feasible::Feasible;
use crate::model::planar::kinematics::joint_jacobian;
#[cfg(doc)]
use crate::model::planar::kinematics::{identification_jacobian, position};

impl PlanarArm {
    /// The parameter vector π of the model as [`GeometricErrors`] (Δq from Δθ).
    pub fn errors_from_params(&self, params: &[f64]) -> GeometricErrors {
        GeometricErrors::from_params(self, params)
    }
}

/// Δq_k from π's Δθ: Δq_1 = Δθ_1, Δq_k = Δθ_k − Δθ_(k−1) ([`GeometricErrors::from_dtheta`]).
#[inline]
fn joint_offset(params: &[f64], k: usize) -> f64 {
    if k == 0 {
        params[0]
    } else {
        params[k] - params[k - 1]
    }
}

impl CalibrationModel for PlanarArm {
    fn joints(&self) -> &[JointRange] {
        self.limits()
    }

    fn obs_dim(&self) -> usize {
        2
    }

    /// Δθ_k with scale l_k (a rotation moves the link's end by l_k·Δθ_k), Δl_k and the
    /// base with scale 1: the normalisation of §V.
    fn layout(&self) -> ParamLayout {
        let n = self.n();
        let params = self
            .param_names()
            .into_iter()
            .enumerate()
            .map(|(j, name)| Param {
                name,
                kind: if j < n { ParamKind::Angle } else { ParamKind::Length },
                scale: if j < n { self.lengths()[j] } else { 1.0 },
            })
            .collect();
        ParamLayout { params }
    }

    fn param_count(&self) -> usize {
        self.params()
    }

    fn scales(&self) -> Vec<f64> {
        let n = self.n();
        let mut s = self.lengths().to_vec();
        s.resize(self.params(), 1.0);
        debug_assert_eq!(s.len(), if self.base_offset() { 2 * n + 2 } else { 2 * n });
        s
    }

    fn length_scale(&self) -> f64 {
        self.reach()
    }

    /// Model (1) at π without allocating: the same operations, in the same order, as
    /// [`position`] with the errors of [`PlanarArm::errors_from_params`] (so the same bits).
    fn predict(&self, q: &[f64], params: &[f64], out: &mut [f64]) {
        let n = self.n();
        let (mut x, mut y) = if self.base_offset() {
            (params[2 * n], params[2 * n + 1])
        } else {
            (0.0, 0.0)
        };
        let mut theta = 0.0;
        for k in 0..n {
            theta += q[k] + joint_offset(params, k);
            let l = self.lengths()[k] + params[n + k];
            let (s, c) = theta.sin_cos();
            x += l * c;
            y += l * s;
        }
        out[0] = x;
        out[1] = y;
    }

    /// The Jacobian (7)–(8) at π written in place, as [`identification_jacobian`].
    fn param_jacobian(&self, q: &[f64], params: &[f64], mut out: DMatrixViewMut<'_, f64>) {
        let n = self.n();
        out.fill(0.0);
        let mut theta = 0.0;
        for k in 0..n {
            theta += q[k] + joint_offset(params, k);
            let l = self.lengths()[k] + params[n + k];
            let (s, c) = theta.sin_cos();
            out[(0, k)] = -l * s;
            out[(1, k)] = l * c;
            out[(0, n + k)] = c;
            out[(1, n + k)] = s;
        }
        if self.base_offset() {
            out[(0, 2 * n)] = 1.0;
            out[(1, 2 * n + 1)] = 1.0;
        }
    }

    fn joint_jacobian(&self, q: &[f64], params: &[f64], mut out: DMatrixViewMut<'_, f64>) {
        out.copy_from(&joint_jacobian(self, q, Some(&self.errors_from_params(params))));
    }

    /// Inside the joint limits and, with a field of view, the nominal end-effector in it.
    fn pose_allowed(&self, q: &[f64]) -> bool {
        Feasible::new(self).contains(q)
    }
}
