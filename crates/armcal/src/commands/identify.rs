//! `identify`: calibrate from measurements, and its JSON document.

use serde::Serialize;
use serde_json::Value;

use super::json::{deg, to_value};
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
    /// The arm identified.
    pub arm: Arm,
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
        arm: arm.clone(),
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
        crate::io::errors_to_toml_with_covariance(
            &self.arm,
            &r.errors,
            r.sigma_hat,
            r.covariance.as_ref(),
            Some(&comment),
        )
    }

    /// The document of `identify --json` (docs/formats.md).
    pub fn to_json(&self) -> Value {
        to_value(&self.document())
    }

    /// The document of `identify --json`.
    pub fn document(&self) -> IdentifyDocument {
        let r = &self.result;
        let cov = r.covariance.as_ref();
        // Under a joint map the angles are the URDF readings' (`model::joint_map`); no
        // standard deviation changes.
        let errors = r.errors.file_convention(&self.arm);
        IdentifyDocument {
            model: "planar",
            n: r.n,
            m: r.m,
            method: self.method_name(),
            iterations: r.iterations(),
            dl: errors.dl.clone(),
            dl_std: cov.map(|c| c.dl_std()),
            dtheta: deg(&self.arm.orientations_in_readings(&r.dtheta)),
            dtheta_std: cov.map(|c| deg(&c.dtheta_std())),
            dq: deg(&errors.dq),
            dq_std: cov.map(|c| deg(&c.dq_std())),
            base: errors.base,
            base_std: cov.and_then(|c| c.base_std()),
            sigma_hat: r.sigma_hat,
            rms_residual: r.rms_residual,
            max_residual: r.max_residual,
            condition_number: r.condition_number,
            converged: r.report.as_ref().is_none_or(|rep| rep.was_successful()),
            warnings: self.warnings.iter().map(|w| w.to_string()).collect(),
            robust: self.robust.as_ref().map(|rb| RobustDocument {
                scale: rb.scale,
                iterations: rb.iterations,
                weights: rb.weights.clone(),
                downweighted: rb
                    .downweighted
                    .iter()
                    .map(|&(i, residual, weight)| DownweightedDocument {
                        pose: i + 1,
                        residual,
                        weight,
                    })
                    .collect(),
            }),
            validation: self.validation.as_ref().map(ValidationDocument::from),
        }
    }
}

/// The document of `identify --json` (docs/formats.md): the identified errors with their
/// standard errors from σ̂²(JᵀJ)⁻¹ (16), the fit, and the warnings. Angles in degrees.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IdentifyDocument {
    /// "planar": the planar arm of model (1) (a robot file or a planar URDF chain).
    pub model: &'static str,
    /// Links n.
    pub n: usize,
    /// Poses m.
    pub m: usize,
    /// `"exact"` or `"iterative"`, with `-robust` appended for a robust fit.
    pub method: String,
    /// Iterations (0 for the exact estimator).
    pub iterations: usize,
    /// Δl_k.
    pub dl: Vec<f64>,
    /// σ(Δl_k), with redundancy.
    pub dl_std: Option<Vec<f64>>,
    /// Δθ_k (deg).
    pub dtheta: Vec<f64>,
    /// σ(Δθ_k) (deg).
    pub dtheta_std: Option<Vec<f64>>,
    /// Δq_k (deg).
    pub dq: Vec<f64>,
    /// σ(Δq_k) (deg).
    pub dq_std: Option<Vec<f64>>,
    /// (x₀, y₀), when identified.
    pub base: Option<[f64; 2]>,
    /// σ(x₀), σ(y₀).
    pub base_std: Option<[f64; 2]>,
    /// σ̂ = √(RSS/(2m − p)).
    pub sigma_hat: Option<f64>,
    /// RMS residual vector length.
    pub rms_residual: f64,
    /// Largest residual vector length.
    pub max_residual: f64,
    /// cond(G).
    pub condition_number: f64,
    /// Whether the estimator converged.
    pub converged: bool,
    /// The calibration warnings, as sentences.
    pub warnings: Vec<String>,
    /// The robust fit, with `--robust`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robust: Option<RobustDocument>,
    /// The held-out validation, with `--validate`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub validation: Option<ValidationDocument>,
}

/// The robust part of `identify --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustDocument {
    /// The robust scale s.
    pub scale: f64,
    /// IRLS iterations.
    pub iterations: usize,
    /// Weight of each pose.
    pub weights: Vec<f64>,
    /// Poses with weight below 0.5.
    pub downweighted: Vec<DownweightedDocument>,
}

/// A down-weighted pose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DownweightedDocument {
    /// 1-based pose.
    pub pose: usize,
    /// Its residual vector length.
    pub residual: f64,
    /// Its weight.
    pub weight: f64,
}

/// The validation part of `identify --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ValidationDocument {
    /// Held-out poses.
    pub m: usize,
    /// Position errors of the nominal model.
    pub nominal: ErrorStatsDocument,
    /// Position errors of the calibrated model.
    pub calibrated: ErrorStatsDocument,
    /// 100·(1 − rms_calibrated/rms_nominal).
    pub improvement_percent: f64,
}

impl From<&crate::estimate::validation::Validation> for ValidationDocument {
    fn from(val: &crate::estimate::validation::Validation) -> ValidationDocument {
        let stats = |s: &ErrorStats| ErrorStatsDocument {
            rms: s.rms,
            max: s.max,
            p95: s.p95,
        };
        ValidationDocument {
            m: val.m,
            nominal: stats(&val.nominal),
            calibrated: stats(&val.calibrated),
            improvement_percent: val.improvement_percent,
        }
    }
}

/// Position error statistics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ErrorStatsDocument {
    /// RMS.
    pub rms: f64,
    /// Maximum.
    pub max: f64,
    /// 95th percentile.
    pub p95: f64,
}
