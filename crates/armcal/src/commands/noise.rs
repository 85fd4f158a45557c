//! The one place that decides the measurement sigma in force and describes the noise
//! model behind a prediction.

use serde::Serialize;

use super::json::deg;
use crate::error::{DataError, Error, Result};
use crate::Arm;

/// Whether a sigma of 0 is admissible: only for noise-free synthesis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SigmaUse {
    /// A prediction or a Monte Carlo run: σ must be > 0.
    Positive,
    /// Synthesis: σ = 0 gives noise-free measurements.
    NoiseFreeAllowed,
}

/// The arm and the measurement sigma in force: `sigma` if given (under a `[noise]`
/// table it scales the device covariance to that per-coordinate RMS σ,
/// [`Arm::with_sigma`]), else the robot's ([`Arm::effective_sigma`]).
///
/// Errors: no sigma anywhere ([`DataError::NoSigma`]), or one that is not finite and
/// positive (or zero under [`SigmaUse::NoiseFreeAllowed`]).
pub fn resolve_sigma(sigma: Option<f64>, arm: &Arm, usage: SigmaUse) -> Result<(Arm, f64)> {
    let s = sigma.or(arm.effective_sigma()).ok_or(Error::Data(DataError::NoSigma))?;
    let zero_ok = usage == SigmaUse::NoiseFreeAllowed;
    if !(s.is_finite() && (s > 0.0 || (zero_ok && s == 0.0))) {
        return Err(DataError::BadSigma { value: s }.into());
    }
    let arm = match sigma {
        Some(v) if v > 0.0 => arm.with_sigma(v)?,
        _ => arm.clone(),
    };
    Ok((arm, s))
}

/// [`resolve_sigma`] when a sigma is optional: the criteria are scale-free, so a plan
/// can be designed or scored without one; only the predicted accuracy needs it.
pub fn optional_sigma(sigma: Option<f64>, arm: &Arm) -> Result<(Arm, Option<f64>)> {
    match sigma.or(arm.effective_sigma()) {
        Some(_) => {
            let (arm, s) = resolve_sigma(sigma, arm, SigmaUse::Positive)?;
            Ok((arm, Some(s)))
        }
        None => Ok((arm.clone(), None)),
    }
}

/// The noise model behind a prediction, as the JSON documents report it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NoiseDocument {
    /// `"iid"` (σ²·I and perfect encoders) or `"noise-table"` (the robot's `[noise]`).
    pub kind: &'static str,
    /// The device covariance of (x, y), length unit².
    pub covariance: [[f64; 2]; 2],
    /// Encoder noise per joint (degrees).
    pub joint_sigma: Vec<f64>,
}

/// The noise model in force for `arm` at `sigma` (docs/formats.md).
pub fn noise_document(arm: &Arm, sigma: f64) -> NoiseDocument {
    match arm.weighted_noise() {
        Some(nm) => NoiseDocument {
            kind: "noise-table",
            covariance: nm.covariance,
            joint_sigma: deg(&nm.joint_sigma),
        },
        None => NoiseDocument {
            kind: "iid",
            covariance: [[sigma * sigma, 0.0], [0.0, sigma * sigma]],
            joint_sigma: vec![0.0; arm.n()],
        },
    }
}
