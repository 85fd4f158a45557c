//! The noise of one observation of any [`CalibrationModel`], and the one whitening step
//! that every weighted algorithm shares.
//!
//! The device measures y = f(q, π) + ε with ε ~ N(0, Σ_dev), and the encoders report
//! q + ε_q with ε_q ~ N(0, diag σ_q²). To first order the observation's covariance at
//! pose q is Σ(q) = Σ_dev + J_q·diag(σ_q²)·J_qᵀ, with J_q the joint Jacobian. With
//! Σ = L·Lᵀ (Cholesky), L⁻¹·(y − f) has identity covariance: generalised least squares
//! is "whiten every pose's rows by L⁻¹, then the ordinary estimator".

use nalgebra::{DMatrix, DMatrixViewMut, DVector, DVectorViewMut};

use crate::model::calibration_model::CalibrationModel;
use crate::model::planar::noise::NoiseModel;

/// Per-observation noise: the device covariance and the encoder noise (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct ObservationNoise {
    /// Σ_dev (d × d, symmetric positive definite), length².
    pub device: DMatrix<f64>,
    /// σ_q per joint (the joint's unit); zeros for perfect encoders.
    pub joint_sigma: Vec<f64>,
}

impl ObservationNoise {
    /// iid N(0, σ²) on every coordinate and perfect encoders.
    pub fn isotropic(sigma: f64, obs_dim: usize, joints: usize) -> ObservationNoise {
        ObservationNoise {
            device: DMatrix::identity(obs_dim, obs_dim) * (sigma * sigma),
            joint_sigma: vec![0.0; joints],
        }
    }

    /// True when some encoder has noise.
    pub fn has_joint_noise(&self) -> bool {
        self.joint_sigma.iter().any(|&s| s > 0.0)
    }

    /// Σ(q) = Σ_dev + J_q·diag(σ_q²)·J_qᵀ at pose `q` and parameters `params`.
    pub fn covariance<M: CalibrationModel + ?Sized>(&self, model: &M, q: &[f64], params: &[f64]) -> DMatrix<f64> {
        let mut s = self.device.clone();
        if self.has_joint_noise() {
            let mut jq = DMatrix::zeros(model.obs_dim(), model.dof());
            model.joint_jacobian(q, params, jq.as_view_mut());
            let d = DMatrix::from_diagonal(&DVector::from_iterator(
                self.joint_sigma.len(),
                self.joint_sigma.iter().map(|s| s * s),
            ));
            s += &jq * d * jq.transpose();
        }
        s
    }

    /// Whitens one pose's Jacobian rows `j` (d × p) and residual `r` (d) in place by L⁻¹
    /// of Σ(q) = L·Lᵀ, a triangular solve (no inverse is formed). Returns false when
    /// Σ(q) is not positive definite.
    pub fn whiten<M: CalibrationModel + ?Sized>(
        &self,
        model: &M,
        q: &[f64],
        params: &[f64],
        j: &mut DMatrix<f64>,
        r: &mut DVector<f64>,
    ) -> bool {
        self.whiten_rows(model, q, params, j.as_view_mut(), r.as_mut_slice())
    }

    /// Uncorrelated device noise and perfect encoders make L the diagonal of σ_k and
    /// the whitening a scaling of rows by 1/σ_k, the same at every pose: `Some(Some(1/σ_k))`
    /// then (`Some(None)` when some σ_k² is not positive), `None` for a noise that
    /// needs the pose.
    pub fn row_scales(&self) -> Option<Option<Vec<f64>>> {
        let d = self.device.nrows();
        let diagonal = (0..d).all(|a| (0..d).all(|b| a == b || self.device[(a, b)] == 0.0));
        if self.has_joint_noise() || !diagonal {
            return None;
        }
        let positive = (0..d).all(|k| self.device[(k, k)] > 0.0);
        Some(positive.then(|| (0..d).map(|k| 1.0 / self.device[(k, k)].sqrt()).collect()))
    }

    /// [`whiten`](Self::whiten) on a block of rows of a larger matrix: the d rows `j`
    /// and d residuals `r` of one pose.
    pub fn whiten_rows<M: CalibrationModel + ?Sized>(
        &self,
        model: &M,
        q: &[f64],
        params: &[f64],
        mut j: DMatrixViewMut<'_, f64>,
        r: &mut [f64],
    ) -> bool {
        let d = self.device.nrows();
        if let Some(scales) = self.row_scales() {
            return match scales {
                Some(inv) => {
                    for (k, w) in inv.iter().enumerate() {
                        j.row_mut(k).scale_mut(*w);
                        r[k] *= w;
                    }
                    true
                }
                None => false,
            };
        }
        let Some(chol) = self.covariance(model, q, params).cholesky() else {
            return false;
        };
        let l = chol.l();
        let mut rv = DVectorViewMut::from_slice(r, d);
        l.solve_lower_triangular_mut(&mut j) && l.solve_lower_triangular_mut(&mut rv)
    }
}

impl From<&NoiseModel> for ObservationNoise {
    /// The planar `[noise]` table as a per-observation noise (d = 2).
    fn from(nm: &NoiseModel) -> ObservationNoise {
        let c = nm.covariance;
        ObservationNoise {
            device: DMatrix::from_row_slice(2, 2, &[c[0][0], c[0][1], c[1][0], c[1][1]]),
            joint_sigma: nm.joint_sigma.clone(),
        }
    }
}
