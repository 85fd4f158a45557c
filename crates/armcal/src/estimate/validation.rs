//! Validation on held-out poses: the position errors |P_i − f(Q_i)| of the nominal
//! model and of the calibrated model on poses that were not used to identify (RMS,
//! max, 95th percentile), and the improvement in %.

use crate::error::Result;
use crate::estimate::report::{point_errors, residuals};
use crate::model::plan::Measurements;
use crate::model::robot::Robot;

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

/// Errors of the nominal (π = 0) and the calibrated model `params` (the model's full
/// parameter vector) of `robot` on held-out measurements: the position error at every
/// observed point (the planar end-effector, each marker, or a pose's position).
pub fn validate(robot: &Robot, params: &[f64], held_out: &Measurements) -> Result<Validation> {
    robot.check_plan(&held_out.plan)?;
    let model = robot.model();
    let d = model.obs_dim();
    let errors = |at: &[f64]| -> Vec<f64> {
        let r = residuals(model, held_out, at);
        r.chunks_exact(d).flat_map(|c| point_errors(robot, c)).collect()
    };
    Ok(compare(held_out.m(), errors(&vec![0.0; params.len()]), errors(params)))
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

impl Validation {
    /// The verdict in words: how much lower (or higher) the calibrated model's RMS
    /// error is than the nominal's.
    pub fn verdict(&self) -> String {
        let p = self.improvement_percent;
        if p >= 0.0 {
            format!("the calibrated model's RMS error is {p:.1}% lower than the nominal model's")
        } else {
            let worse = self.calibrated.rms / self.nominal.rms.max(f64::MIN_POSITIVE);
            format!(
                "the calibrated model is worse than the nominal one on these poses: its RMS error is {worse:.3}× the nominal's (check that the held-out data belong to the same arm, unit and frames)"
            )
        }
    }
}
