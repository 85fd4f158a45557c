//! The predicted accuracy of calibrating with a plan: the covariance σ²(ΣJᵀJ)⁻¹ (16) or,
//! under a `[noise]` model, (Σ AᵀΣ_p⁻¹A)⁻¹, and the end-effector error (24)–(25).

use crate::error::identifiability::Identifiability;
use crate::information::{Covariance, Information};
use crate::model::plan::Plan;
use crate::model::planar::arm::PlanarArm;

/// The predicted accuracy of calibrating with a plan: σ²(ΣJᵀJ)⁻¹ in the general form
/// (formula (25) is its value under an optimal plan) and the end-effector error.
#[derive(Debug, Clone, PartialEq)]
pub struct Accuracy {
    /// Measurement sigma used.
    pub sigma: f64,
    /// The covariance of the parameters.
    pub covariance: Covariance,
    /// RMS over the plan's poses of √(tr(J₀·cov·J₀ᵀ)) (docs/theory.md §5).
    pub endeffector_rms: f64,
}

impl Accuracy {
    /// Predicted accuracy of a plan at measurement sigma `sigma` (or under the robot
    /// file's noise model, when it has one that is not isotropic).
    pub fn predict(
        arm: &PlanarArm,
        plan: &Plan,
        info: &Information,
        sigma: f64,
    ) -> Result<Accuracy, Box<Identifiability>> {
        let covariance = match arm.weighted_noise() {
            // Under the robot file's noise model: (Σ_p A_pᵀ Σ_p⁻¹ A_p)⁻¹ (crate::information::planar::weighted).
            Some(nm) => crate::information::planar::weighted::predicted_covariance(arm, plan, nm)
                .ok_or_else(|| Box::new(info.identifiability()))?,
            None => info.covariance(sigma)?,
        };
        let zero = crate::model::planar::geometric_errors::GeometricErrors::zero(arm.n());
        let mean_sq = plan
            .poses()
            .map(|q| {
                covariance.endeffector_variance(&crate::model::planar::kinematics::identification_jacobian(
                    arm, q, &zero,
                ))
            })
            .sum::<f64>()
            / plan.m() as f64;
        Ok(Accuracy {
            sigma,
            covariance,
            endeffector_rms: mean_sq.sqrt(),
        })
    }
}
