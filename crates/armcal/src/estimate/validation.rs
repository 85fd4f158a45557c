//! Validation on held-out poses: the position errors |P_i − f(Q_i)| of the nominal
//! model and of the calibrated model on poses that were not used to identify (RMS,
//! max, 95th percentile), and the improvement in %.

use crate::error::Result;
use crate::model::arm::Arm;
use crate::model::geometric_errors::GeometricErrors;
use crate::model::plan::Measurements;

/// Position error statistics of one model on a set of poses.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorStats {
    /// Root mean square of |P_i − f(Q_i)|.
    pub rms: f64,
    /// Largest error.
    pub max: f64,
    /// 95th percentile.
    pub p95: f64,
}

/// Nominal against calibrated on held-out poses.
#[derive(Debug, Clone, PartialEq)]
pub struct Validation {
    /// Poses.
    pub m: usize,
    /// The nominal model.
    pub nominal: ErrorStats,
    /// The calibrated model.
    pub calibrated: ErrorStats,
    /// 100·(1 − RMS_calibrated/RMS_nominal).
    pub improvement_percent: f64,
}

fn stats(mut d: Vec<f64>) -> ErrorStats {
    d.sort_by(f64::total_cmp);
    let n = d.len().max(1);
    let rms = (d.iter().map(|x| x * x).sum::<f64>() / n as f64).sqrt();
    let idx = ((0.95 * (n as f64)).ceil() as usize).clamp(1, n) - 1;
    ErrorStats {
        rms,
        max: d.last().copied().unwrap_or(0.0),
        p95: d.get(idx).copied().unwrap_or(0.0),
    }
}

/// Errors of the nominal and the calibrated models on held-out measurements.
pub fn validate(arm: &Arm, errors: &GeometricErrors, held_out: &Measurements) -> Result<Validation> {
    held_out.plan.check(arm)?;
    let err = |e: Option<&GeometricErrors>| -> Vec<f64> {
        held_out.residuals(arm, e).iter().map(|r| r[0].hypot(r[1])).collect()
    };
    Ok(compare(held_out.m(), err(None), err(Some(errors))))
}

/// The validation of `m` held-out poses from the position errors of the nominal and of
/// the calibrated model (one per observed point: a pose, or each marker of a pose).
pub fn compare(m: usize, nominal: Vec<f64>, calibrated: Vec<f64>) -> Validation {
    let nominal = stats(nominal);
    let calibrated = stats(calibrated);
    let improvement_percent = 100.0 * (1.0 - calibrated.rms / nominal.rms.max(f64::MIN_POSITIVE));
    Validation {
        m,
        nominal,
        calibrated,
        improvement_percent,
    }
}
