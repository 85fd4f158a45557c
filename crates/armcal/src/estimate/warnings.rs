//! The warnings of a calibration, typed: what an engineer should check before trusting
//! identified errors. Each variant carries its numbers; its `Display` is the message the
//! CLI prints and the JSON `warnings` array holds.

use std::fmt;

use crate::estimate::diagnostics::{
    outlier_threshold, outliers, poorly_identified, sigma_consistency, significant, PoorParameter, SigmaWarning,
};
use crate::estimate::Identification;
use crate::model::arm::Arm;
use crate::model::plan::Measurements;

/// One warning about a calibration.
#[derive(Debug, Clone, PartialEq)]
pub enum Warning {
    /// Under a `[noise]` model the whitened residuals should have unit scale; their
    /// scale is outside its 99% χ² interval around 1.
    NoiseModelMismatch {
        /// The whitened residual scale.
        scale: f64,
        /// The 99% interval around 1.
        interval: (f64, f64),
    },
    /// σ̂ is outside its 99% χ² interval for the expected σ (iid noise).
    SigmaInconsistent(SigmaWarning),
    /// A pose's residual exceeds the outlier threshold c·σ, c = √(2·ln(100·m)).
    Outlier {
        /// The pose, 0-based.
        pose: usize,
        /// |r_i| (length unit).
        residual: f64,
        /// |r_i|/σ.
        z: f64,
        /// The threshold c.
        threshold: f64,
    },
    /// A parameter's standard error is far above that of an optimal plan of the same
    /// size (docs/theory.md §3).
    PoorlyIdentified(PoorParameter),
    /// 2m = p: σ̂ and the standard errors cannot be estimated.
    NoRedundancy,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Warning::NoiseModelMismatch { scale, interval } => write!(
                f,
                "under the [noise] model the whitened residual scale {scale:.3} is outside the 99% interval [{:.3}, {:.3}] around 1: the noise model does not describe these data",
                interval.0, interval.1
            ),
            Warning::SigmaInconsistent(w) => write!(f, "{w}"),
            Warning::Outlier {
                pose,
                residual,
                z,
                threshold,
            } => write!(
                f,
                "pose {} has a residual of {} ({z:.1}σ): an outlier (threshold {threshold:.1}σ)",
                pose + 1,
                significant(*residual, 4)
            ),
            Warning::PoorlyIdentified(p) => write!(
                f,
                "{} is poorly identified: its standard error {}{} is {:.1}× that of an optimal plan of the same size",
                p.name,
                significant(p.std, 3),
                p.unit,
                p.ratio
            ),
            Warning::NoRedundancy => write!(
                f,
                "2m = p: no redundancy, so σ̂ and the standard errors cannot be estimated"
            ),
        }
    }
}

/// The warnings of a calibration: the whitened scale under a `[noise]` model, σ̂
/// against σ (χ², 99%), outlier poses, poorly identified parameters (standard error
/// above 3× the optimal plan's), and no redundancy.
pub fn calibration_warnings(
    arm: &Arm,
    data: Option<&Measurements>,
    r: &Identification,
    sigma: Option<f64>,
) -> Vec<Warning> {
    let mut w = Vec::new();
    let dof = (2 * r.m).saturating_sub(arm.params());
    let gls = arm.weighted_noise();
    if let (Some(nm), Some(data)) = (gls, data) {
        // Under GLS the whitened residuals have unit variance if the model is right.
        if let Some(scale) = crate::estimate::gls::whitened_scale(arm, data, &r.errors, &r.residuals, nm) {
            if let Some(x) = sigma_consistency(scale, 1.0, dof) {
                w.push(Warning::NoiseModelMismatch {
                    scale,
                    interval: x.interval,
                });
            }
        }
    }
    if let (Some(sh), Some(s), true) = (r.sigma_hat, sigma, gls.is_none()) {
        if let Some(x) = sigma_consistency(sh, s, dof) {
            w.push(Warning::SigmaInconsistent(x));
        }
    }
    if let Some(s) = r.sigma_hat.or(sigma) {
        for (pose, residual, z) in outliers(r, s) {
            w.push(Warning::Outlier {
                pose,
                residual,
                z,
                threshold: outlier_threshold(r.m),
            });
        }
    }
    w.extend(
        poorly_identified(arm, r, 3.0)
            .into_iter()
            .map(Warning::PoorlyIdentified),
    );
    if r.sigma_hat.is_none() {
        w.push(Warning::NoRedundancy);
    }
    w
}
