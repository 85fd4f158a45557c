//! `identify`: calibrate from measurements, and its JSON document.

use serde_json::{json, Value};

use super::json::{deg, num};
use crate::error::Result;
use crate::estimate::robust::{identify_robust, RobustIdentification, RobustLoss};
use crate::estimate::validation::{validate, ErrorStats, Validation};
use crate::estimate::{IterativeOptions, Method};
use crate::{Arm, Identification, Measurements};

/// How to identify, and what to check the result against.
#[derive(Debug, Clone, Default)]
pub struct IdentifyRequest {
    /// The estimator: exact (complex linear least squares) or the paper's Steps 1–5.
    pub method: Method,
    /// Options of the iterative estimator.
    pub iterative: IterativeOptions,
    /// Robust identification (IRLS with a median-based scale) with this loss; it starts
    /// from, and weights, the exact estimator.
    pub robust: Option<RobustLoss>,
    /// Held-out measurements: the nominal and the calibrated model's errors on them.
    pub validate: Option<Measurements>,
}

/// An identification with its robust weights, validation and warnings.
#[derive(Debug, Clone)]
pub struct IdentifyOutcome {
    /// The estimate, its covariance, residuals and termination report.
    pub result: Identification,
    /// The robust weights, when robust identification was asked for.
    pub robust: Option<RobustIdentification>,
    /// The validation on held-out poses, when asked for.
    pub validation: Option<Validation>,
    /// What a calibration engineer should check ([`crate::estimate::warnings::calibration_warnings`]).
    pub warnings: Vec<crate::estimate::warnings::Warning>,
}

/// Identifies the geometric errors from `data` ([`crate::identify`] or
/// [`identify_robust`]), validates them on held-out poses, and collects the warnings.
///
/// Errors: the estimator's ([`crate::Error::NotIdentifiable`],
/// [`crate::Error::NotConverged`], …) and bad held-out data.
pub fn identify(arm: &Arm, data: &Measurements, request: &IdentifyRequest) -> Result<IdentifyOutcome> {
    let (result, robust) = match request.robust {
        Some(loss) => {
            let r = identify_robust(arm, data, loss)?;
            (r.result.clone(), Some(r))
        }
        None => (crate::identify(arm, data, request.method, &request.iterative)?, None),
    };
    let validation = match &request.validate {
        Some(held) => Some(validate(arm, &result.errors, held)?),
        None => None,
    };
    let warnings = crate::estimate::warnings::calibration_warnings(arm, Some(data), &result, arm.sigma());
    Ok(IdentifyOutcome {
        result,
        robust,
        validation,
        warnings,
    })
}

impl IdentifyOutcome {
    /// The estimator's name as reported: `exact`, `iterative`, or `exact-robust`.
    pub fn method_name(&self) -> String {
        match &self.robust {
            Some(_) => format!("{}-robust", self.result.method.name()),
            None => self.result.method.name().to_string(),
        }
    }

    /// The identified errors as an errors file (`identify --output`), with σ̂ and the
    /// covariance, and a comment naming the estimator and `source` (the data's name).
    pub fn errors_toml(&self, source: Option<&str>) -> String {
        let r = &self.result;
        let mut comment = format!(
            "identified by armcal {} ({} estimator) from {} poses",
            env!("CARGO_PKG_VERSION"),
            r.method.name(),
            r.m
        );
        if let Some(src) = source {
            comment.push_str(&format!(" of {src}"));
        }
        crate::io::errors_to_toml_with_covariance(&r.errors, r.sigma_hat, r.covariance.as_ref(), Some(&comment))
    }

    /// The document of `identify --json` (docs/formats.md).
    pub fn to_json(&self) -> Value {
        let r = &self.result;
        let cov = r.covariance.as_ref();
        let mut v = json!({
            "n": r.n,
            "m": r.m,
            "method": self.method_name(),
            "iterations": r.iterations(),
            "dl": r.errors.dl,
            "dl_std": cov.map(|c| c.dl_std()),
            "dtheta": deg(&r.dtheta),
            "dtheta_std": cov.map(|c| deg(&c.dtheta_std())),
            "dq": deg(&r.errors.dq),
            "dq_std": cov.map(|c| deg(&c.dq_std())),
            "base": r.errors.base,
            "base_std": cov.and_then(|c| c.base_std()),
            "sigma_hat": r.sigma_hat,
            "rms_residual": num(r.rms_residual),
            "max_residual": num(r.max_residual),
            "condition_number": num(r.condition_number),
            "converged": r.report.as_ref().is_none_or(|rep| rep.was_successful()),
            "warnings": self.warnings.iter().map(|w| w.to_string()).collect::<Vec<_>>(),
        });
        if let Some(rb) = &self.robust {
            v["robust"] = json!({
                "scale": rb.scale,
                "iterations": rb.iterations,
                "weights": rb.weights,
                "downweighted": rb.downweighted.iter().map(|(i, d, w)| json!({ "pose": i + 1, "residual": d, "weight": w })).collect::<Vec<_>>(),
            });
        }
        if let Some(val) = &self.validation {
            let st = |s: &ErrorStats| json!({ "rms": s.rms, "max": s.max, "p95": s.p95 });
            v["validation"] = json!({
                "m": val.m,
                "nominal": st(&val.nominal),
                "calibrated": st(&val.calibrated),
                "improvement_percent": val.improvement_percent,
            });
        }
        v
    }
}
