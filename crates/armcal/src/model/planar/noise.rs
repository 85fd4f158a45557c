//! The planar measurement noise model of the robot file's `[noise]` table, and the
//! whitening of a 2×2 covariance.

/// The measurement noise model of the robot file's `[noise]` table: a 2×2 covariance of
/// the measured (x, y) and encoder noise σ_q per joint. The position noise of pose p is
/// Σ_p = Σ_meas + J_q·diag(σ_q²)·J_qᵀ, with J_q the joint Jacobian at p.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseModel {
    /// Covariance of the measured (x, y), length² (symmetric positive definite).
    pub covariance: [[f64; 2]; 2],
    /// Encoder noise per joint (rad); zeros for perfect encoders.
    pub joint_sigma: Vec<f64>,
}

impl NoiseModel {
    /// Isotropic iid noise σ on x and y and perfect encoders (the paper's model).
    pub fn isotropic(sigma: f64, n: usize) -> NoiseModel {
        NoiseModel {
            covariance: [[sigma * sigma, 0.0], [0.0, sigma * sigma]],
            joint_sigma: vec![0.0; n],
        }
    }

    /// True for σ²·I and perfect encoders, where the complex estimator is the GLS one.
    pub fn is_isotropic(&self) -> bool {
        let c = self.covariance;
        c[0][1] == 0.0 && c[1][0] == 0.0 && c[0][0] == c[1][1] && self.joint_sigma.iter().all(|&s| s == 0.0)
    }

    /// The device's per-coordinate RMS σ = √(tr(Σ_meas)/2): what `--sigma` sets under a
    /// noise model, and what outputs report as `sigma` (`docs/formats.md`).
    pub fn device_sigma(&self) -> f64 {
        (0.5 * (self.covariance[0][0] + self.covariance[1][1])).sqrt()
    }

    /// The same model with the device covariance scaled so that
    /// [`NoiseModel::device_sigma`] is `sigma` (its shape and the encoder noise kept).
    pub fn with_device_sigma(&self, sigma: f64) -> NoiseModel {
        let f = (sigma / self.device_sigma()).powi(2);
        NoiseModel {
            covariance: self.covariance.map(|r| r.map(|v| v * f)),
            joint_sigma: self.joint_sigma.clone(),
        }
    }

    /// True when some encoder has noise.
    pub fn has_joint_noise(&self) -> bool {
        self.joint_sigma.iter().any(|&s| s > 0.0)
    }

    /// The whitening matrix W = L⁻¹ for Σ = L·Lᵀ (lower triangular), so that W·r has
    /// identity covariance.
    pub fn whitener(s: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
        let l00 = s[0][0].sqrt();
        let l10 = s[1][0] / l00;
        let l11 = (s[1][1] - l10 * l10).max(0.0).sqrt();
        [[1.0 / l00, 0.0], [-l10 / (l00 * l11), 1.0 / l11]]
    }
}
