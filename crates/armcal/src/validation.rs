//! Validation on held-out poses, and robust identification.
//!
//! - Validation: the position errors |P_i − f(Q_i)| of the nominal model and of the
//!   calibrated model on poses that were not used to identify (RMS, max, 95th
//!   percentile), and the improvement in %.
//! - Robust identification: iteratively reweighted least squares on the exact complex
//!   estimator. With residual vector lengths d_i and a scale s from the median,
//!   s = median(d_i)/√(2 ln 2) (for |r| ~ Rayleigh(σ) the median is σ·√(2 ln 2)), the
//!   weights are Huber's w = min(1, k/u) with k = 1.345, or Tukey's biweight
//!   w = (1 − (u/c)²)² for u < c = 4.685 (0 beyond), with u = d_i/s. Tukey starts from
//!   the Huber solution.

use num_complex::Complex64;

use crate::arm::{Arm, GeometricErrors};
use crate::error::{Error, Result};
use crate::identification::{identify_exact, Identification};
use crate::information::{design_row, Covariance, Information};
use crate::kinematics::position;
use crate::linalg::LsAccumulator;
use crate::plan::Measurements;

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
        held_out
            .plan
            .poses()
            .zip(&held_out.xy)
            .map(|(q, xy)| {
                let p = position(arm, q, e);
                (xy[0] - p[0]).hypot(xy[1] - p[1])
            })
            .collect()
    };
    let nominal = stats(err(None));
    let calibrated = stats(err(Some(errors)));
    let improvement_percent = 100.0 * (1.0 - calibrated.rms / nominal.rms.max(f64::MIN_POSITIVE));
    Ok(Validation {
        m: held_out.m(),
        nominal,
        calibrated,
        improvement_percent,
    })
}

/// The robust loss.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RobustLoss {
    /// Huber, k = 1.345.
    Huber,
    /// Tukey's biweight, c = 4.685 (started from Huber).
    Tukey,
}

/// A robust identification: the estimate, the final weights and the down-weighted poses.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustIdentification {
    /// The identification at the final weights (residuals of every pose; covariance
    /// from the weighted normal matrix, σ̂ from the robust scale).
    pub result: Identification,
    /// Weight of each pose in [0, 1].
    pub weights: Vec<f64>,
    /// The robust scale s.
    pub scale: f64,
    /// Poses with weight below 0.5: (0-based pose, |r_i|, weight).
    pub downweighted: Vec<(usize, f64, f64)>,
    /// IRLS iterations.
    pub iterations: usize,
}

fn weighted_exact(arm: &Arm, data: &Measurements, w: &[f64]) -> Result<(Vec<Complex64>, nalgebra::DMatrix<Complex64>)> {
    let p = arm.complex_params();
    let mut acc = LsAccumulator::<Complex64>::with_rows_hint(p, data.m());
    let mut row = vec![Complex64::new(0.0, 0.0); p];
    for ((q, xy), &wi) in data.plan.poses().zip(&data.xy).zip(w) {
        design_row(arm, q, &mut row);
        let s = wi.sqrt();
        for v in row.iter_mut() {
            *v *= s;
        }
        acc.push_row(&row, Complex64::new(xy[0], xy[1]) * s);
    }
    let f = acc.finish();
    let (rinv, _) = f
        .inverse_r()
        .ok_or_else(|| Error::NotIdentifiable(Box::new(Information::new(arm, &data.plan).identifiability())))?;
    let z = &rinv * &f.c;
    Ok((z.iter().copied().collect(), &rinv * rinv.adjoint()))
}

const RAYLEIGH_MEDIAN: f64 = 1.177_410_022_515_474_6; // √(2 ln 2)

/// Robust identification by IRLS (module documentation).
pub fn identify_robust(arm: &Arm, data: &Measurements, loss: RobustLoss) -> Result<RobustIdentification> {
    let mut result = identify_exact(arm, data)?;
    let m = data.m();
    let n = arm.n();
    let mut w = vec![1.0; m];
    let mut scale = 0.0;
    let mut iterations = 0;
    let phases: &[RobustLoss] = match loss {
        RobustLoss::Huber => &[RobustLoss::Huber],
        RobustLoss::Tukey => &[RobustLoss::Huber, RobustLoss::Tukey],
    };
    let mut h = None;
    let mut z = Vec::new();
    for &phase in phases {
        for _ in 0..100 {
            iterations += 1;
            let d: Vec<f64> = result.residuals.iter().map(|r| r[0].hypot(r[1])).collect();
            let mut sorted = d.clone();
            sorted.sort_by(f64::total_cmp);
            let med = sorted[m / 2];
            scale = (med / RAYLEIGH_MEDIAN).max(1e-12 * arm.reach());
            let new_w: Vec<f64> = d
                .iter()
                .map(|&di| {
                    let u = di / scale;
                    match phase {
                        RobustLoss::Huber => (1.345 / u.max(1e-300)).min(1.0),
                        RobustLoss::Tukey => {
                            if u < 4.685 {
                                (1.0 - (u / 4.685).powi(2)).powi(2)
                            } else {
                                0.0
                            }
                        }
                    }
                })
                .collect();
            let change = new_w.iter().zip(&w).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            w = new_w;
            let (zz, hh) = weighted_exact(arm, data, &w)?;
            let dl: Vec<f64> = (0..n).map(|k| zz[k].norm() - arm.lengths()[k]).collect();
            let dtheta: Vec<f64> = (0..n).map(|k| zz[k].arg()).collect();
            let base = arm.base_offset().then(|| [zz[n].re, zz[n].im]);
            result.errors = GeometricErrors::from_dtheta(dl, &dtheta, base);
            result.dtheta = dtheta;
            result.residuals = data
                .plan
                .poses()
                .zip(&data.xy)
                .map(|(q, xy)| {
                    let p = position(arm, q, Some(&result.errors));
                    [xy[0] - p[0], xy[1] - p[1]]
                })
                .collect();
            z = zz;
            h = Some(hh);
            if change < 1e-10 {
                break;
            }
        }
    }
    // Summary statistics over the poses, σ̂ from the robust scale, covariance from the
    // weighted information matrix.
    result.rss = result.residuals.iter().map(|r| r[0] * r[0] + r[1] * r[1]).sum();
    result.rms_residual = (result.rss / m as f64).sqrt();
    result.max_residual = result.residuals.iter().map(|r| r[0].hypot(r[1])).fold(0.0, f64::max);
    result.sigma_hat = Some(scale);
    if let Some(h) = &h {
        result.covariance = Some(Covariance::from_complex(h, &z[..n], arm.base_offset(), scale * scale));
    }
    let downweighted = w
        .iter()
        .enumerate()
        .filter(|(_, &wi)| wi < 0.5)
        .map(|(i, &wi)| (i, result.residuals[i][0].hypot(result.residuals[i][1]), wi))
        .collect();
    Ok(RobustIdentification {
        result,
        weights: w,
        scale,
        downweighted,
        iterations,
    })
}
