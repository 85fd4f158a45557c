//! The result of an identification and the checks every estimator shares: the
//! identifiability verdict on the plan, the plausibility of the estimate, and the
//! residual summary of eq. (3) at the estimate.

pub use crate::error::termination::{Termination, TerminationReport};
pub use crate::information::MAX_CONDITION;

use crate::error::{Error, OptionsError, Result};
use crate::information::{Covariance, Information};
use crate::model::plan::Measurements;
use crate::model::planar::arm::PlanarArm;
use crate::model::planar::geometric_errors::GeometricErrors;

/// Which estimator to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// The non-iterative complex linear least-squares solution (docs/theory.md §2).
    #[default]
    Exact,
    /// The paper's Gauss–Newton iteration, Steps 1–5.
    Iterative,
}

impl Method {
    /// The name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Method::Exact => "exact",
            Method::Iterative => "iterative",
        }
    }
}

/// Options of the iterative estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterativeOptions {
    /// Stop after this many iterations (Step 5 gives up).
    pub max_iterations: usize,
    /// Stop when the largest step, in length units (Δl_k and l_k·Δθ_k and the base),
    /// is below `step_tolerance · Σ l_k`. Default ε^{3/4} ≈ 1.8e-12.
    pub step_tolerance: f64,
}

impl Default for IterativeOptions {
    fn default() -> Self {
        IterativeOptions {
            max_iterations: 50,
            step_tolerance: f64::EPSILON.powf(0.75),
        }
    }
}

impl IterativeOptions {
    /// Checks the options: at least one iteration and a tolerance in [ε, 1).
    pub fn validate(&self) -> Result<(), OptionsError> {
        OptionsError::at_least_one("max_iterations", self.max_iterations)?;
        OptionsError::relative_tolerance("step_tolerance", self.step_tolerance)
    }
}

/// The result of an identification.
#[derive(Debug, Clone, PartialEq)]
pub struct Identification {
    /// The estimator used.
    pub method: Method,
    /// Links.
    pub n: usize,
    /// Poses.
    pub m: usize,
    /// The identified errors (Δl, Δq, base).
    pub errors: GeometricErrors,
    /// The identified link orientation offsets Δθ (rad).
    pub dtheta: Vec<f64>,
    /// σ̂ = √(RSS/(2m − p)); `None` when 2m = p (no redundancy).
    pub sigma_hat: Option<f64>,
    /// σ̂²(JᵀJ)⁻¹ with J at the estimate; `None` without σ̂.
    pub covariance: Option<Covariance>,
    /// Residual vectors P_i − f(Q_i, ΔΠ̂).
    pub residuals: Vec<[f64; 2]>,
    /// Residual sum of squares.
    pub rss: f64,
    /// Root mean square of the residual vector lengths.
    pub rms_residual: f64,
    /// Largest residual vector length.
    pub max_residual: f64,
    /// The iteration report (iterative estimator only).
    pub report: Option<TerminationReport>,
    /// Condition number of G = EᴴE for the data's poses.
    pub condition_number: f64,
}

impl Identification {
    /// Iterations used: 0 for the exact estimator.
    pub fn iterations(&self) -> usize {
        self.report.as_ref().map_or(0, |r| r.iterations)
    }
}

pub(crate) fn check_inputs(arm: &PlanarArm, data: &Measurements) -> Result<Information> {
    data.plan.check(arm)?;
    check_identifiable(arm, &data.plan)
}

/// The plan's information, or why it cannot be used: not identifiable (with the
/// combinations it cannot see) or nearly singular (cond(G) above [`MAX_CONDITION`]).
/// The one verdict of `identify`, `evaluate` and `plan`.
pub fn check_identifiable(arm: &PlanarArm, plan: &crate::model::plan::Plan) -> Result<Information> {
    let info = Information::new(arm, plan);
    let id = info.identifiability();
    if !id.identifiable() {
        return Err(Error::NotIdentifiable(Box::new(id)));
    }
    let condition = info.condition_number();
    if condition > MAX_CONDITION {
        return Err(Error::IllConditioned {
            condition,
            limit: MAX_CONDITION,
            weakest: info.weakest_direction(),
        });
    }
    Ok(info)
}

/// Rejects estimates with |Δl_k| ≥ l_k/2: a link half or one and a half times its
/// nominal length is not a manufacturing error but a sign that the data belong to
/// another arm, unit or frame.
pub(crate) fn check_plausible(arm: &PlanarArm, dl: impl Iterator<Item = f64>) -> Result<()> {
    for (k, (d, &l)) in dl.zip(arm.lengths()).enumerate() {
        if !d.is_finite() || d.abs() >= 0.5 * l {
            return Err(Error::Implausible {
                parameter: format!("Δl{}", k + 1),
                value: d,
                nominal: l,
            });
        }
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
pub(crate) fn finish(
    arm: &PlanarArm,
    data: &Measurements,
    method: Method,
    errors: GeometricErrors,
    dtheta: Vec<f64>,
    report: Option<TerminationReport>,
    condition_number: f64,
    covariance: impl FnOnce(f64) -> Option<Covariance>,
) -> Result<Identification> {
    let m = data.m();
    let residuals = data.residuals(arm, Some(&errors));
    let rss: f64 = residuals.iter().map(|r| r[0] * r[0] + r[1] * r[1]).sum();
    let rms_residual = (rss / m as f64).sqrt();
    let max_residual = residuals.iter().map(|r| r[0].hypot(r[1])).fold(0.0, f64::max);
    let dof = 2 * m as i64 - arm.params() as i64;
    let sigma_hat = (dof > 0).then(|| (rss / dof as f64).sqrt());
    let covariance = sigma_hat.and_then(|s| covariance(s * s));
    Ok(Identification {
        method,
        n: arm.n(),
        m,
        errors,
        dtheta,
        sigma_hat,
        covariance,
        residuals,
        rss,
        rms_residual,
        max_residual,
        report,
        condition_number,
    })
}
