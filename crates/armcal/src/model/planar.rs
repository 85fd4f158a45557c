//! The planar arm of the paper as a [`CalibrationModel`]: observation (x, y), d = 2,
//! parameters π = (Δθ_1..Δθ_n, Δl_1..Δl_n[, x₀, y₀]), prediction (1) and the Jacobians
//! (7)–(8) of [`kinematics`](crate::model::kinematics). The generic algorithms see the
//! arm through this impl; its fast paths (the complex-linear exact estimator, the
//! closed-form plans, D* and the certificate) use the arm directly.

use nalgebra::DMatrixViewMut;

use crate::model::arm::Arm;

use crate::model::geometric_errors::GeometricErrors;

use crate::model::calibration_model::{CalibrationModel, Param, ParamKind, ParamLayout};
use crate::model::feasible::Feasible;
use crate::model::joint::JointRange;
use crate::model::kinematics::{identification_jacobian, joint_jacobian, position};

impl Arm {
    /// The parameter vector π of the model as [`GeometricErrors`] (Δq from Δθ).
    pub fn errors_from_params(&self, params: &[f64]) -> GeometricErrors {
        GeometricErrors::from_params(self, params)
    }
}

impl CalibrationModel for Arm {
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
        let mut params: Vec<Param> = (0..n)
            .map(|k| Param {
                name: format!("Δθ{}", k + 1),
                kind: ParamKind::Angle,
                scale: self.lengths()[k],
            })
            .collect();
        params.extend((0..n).map(|k| Param {
            name: format!("Δl{}", k + 1),
            kind: ParamKind::Length,
            scale: 1.0,
        }));
        if self.base_offset() {
            for name in ["x0", "y0"] {
                params.push(Param {
                    name: name.into(),
                    kind: ParamKind::Length,
                    scale: 1.0,
                });
            }
        }
        ParamLayout { params }
    }

    fn length_scale(&self) -> f64 {
        self.reach()
    }

    fn predict(&self, q: &[f64], params: &[f64], out: &mut [f64]) {
        let p = position(self, q, Some(&self.errors_from_params(params)));
        out[..2].copy_from_slice(&p);
    }

    fn param_jacobian(&self, q: &[f64], params: &[f64], mut out: DMatrixViewMut<'_, f64>) {
        out.copy_from(&identification_jacobian(self, q, &self.errors_from_params(params)));
    }

    fn joint_jacobian(&self, q: &[f64], params: &[f64], mut out: DMatrixViewMut<'_, f64>) {
        out.copy_from(&joint_jacobian(self, q, Some(&self.errors_from_params(params))));
    }

    /// Inside the joint limits and, with a field of view, the nominal end-effector in it.
    fn pose_allowed(&self, q: &[f64]) -> bool {
        Feasible::new(self).contains(q)
    }
}
