//! Robust identification by iteratively reweighted least squares (IRLS), the loop
//! written once: with residual vector lengths d_i and a scale s from the median,
//! s = median(d_i)/χ_d,½ (the median of ‖r‖/σ for r ~ N(0, σ²I_d): √(2 ln 2) for the
//! planar d = 2), the weights are Huber's w = min(1, k/u) with k = 1.345, or Tukey's
//! biweight w = (1 − (u/c)²)² for u < c = 4.685 (0 beyond), with u = d_i/s. Tukey starts
//! from the Huber solution. The weighted solve is the planar exact estimator
//! ([`identify_robust`]) or the generic Gauss–Newton ([`fit_robust`]).

use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::estimate::identification::{Identification, IterativeOptions};
use crate::estimate::iterative::{fit_with, Fit};
use crate::estimate::planar::exact::identify_exact;
use crate::information::{design_row, Covariance, Information};
use crate::linalg::LsAccumulator;
use crate::model::calibration_model::CalibrationModel;
use crate::model::observation_noise::ObservationNoise;
use crate::model::plan::{Measurements, Plan};
use crate::model::planar::arm::PlanarArm;
use crate::model::planar::geometric_errors::{link_orientations, GeometricErrors};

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

fn weighted_exact(
    arm: &PlanarArm,
    data: &Measurements,
    w: &[f64],
) -> Result<(Vec<Complex64>, nalgebra::DMatrix<Complex64>)> {
    let p = arm.complex_params();
    let mut acc = LsAccumulator::<Complex64>::with_rows_hint(p, data.m());
    let mut row = vec![Complex64::new(0.0, 0.0); p];
    for ((q, xy), &wi) in data.plan.poses().zip(data.xy()).zip(w) {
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

/// The median of ‖r‖/σ for r ~ N(0, σ²·I_d) (the χ_d distribution): exact for d ≤ 6
/// (a point, a planar position, a spatial point or pose), Wilson–Hilferty beyond
/// (P(χ_d ≤ median) within 1e-3 of ½ for d ≥ 7). The values are checked against
/// the χ_d distribution by the unit test below.
pub fn chi_median(d: usize) -> f64 {
    const EXACT: [f64; 6] = [
        0.674_489_750_196_081_7,
        1.177_410_022_515_474_7, // √(2 ln 2)
        1.538_172_254_455_052_2,
        1.832_128_265_169_587_4,
        2.086_015_386_111_888,
        2.312_600_403_754_855_5,
    ];
    match d {
        1..=6 => EXACT[d - 1],
        _ => {
            let k = d as f64;
            (k * (1.0 - 2.0 / (9.0 * k)).powi(3)).sqrt()
        }
    }
}

/// One IRLS weight step: the scale s = median(d_i)/χ_d,½ (at least `floor`) and the
/// weights of the loss at u_i = d_i/s. Returns (weights, s).
pub fn irls_weights(phase: RobustLoss, norms: &[f64], obs_dim: usize, floor: f64) -> (Vec<f64>, f64) {
    let mut sorted = norms.to_vec();
    sorted.sort_by(f64::total_cmp);
    let med = sorted[norms.len() / 2];
    let scale = (med / chi_median(obs_dim)).max(floor);
    let w = norms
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
    (w, scale)
}

impl RobustLoss {
    /// The phases of IRLS: Huber alone, or Huber then Tukey.
    fn phases(self) -> &'static [RobustLoss] {
        match self {
            RobustLoss::Huber => &[RobustLoss::Huber],
            RobustLoss::Tukey => &[RobustLoss::Huber, RobustLoss::Tukey],
        }
    }
}

/// IRLS stops when no weight changes by more than this.
const WEIGHT_TOLERANCE: f64 = 1e-10;
/// And after this many reweightings per phase.
const MAX_REWEIGHTS: usize = 100;

/// Robust identification by IRLS (module documentation).
pub fn identify_robust(arm: &PlanarArm, data: &Measurements, loss: RobustLoss) -> Result<RobustIdentification> {
    let mut result = identify_exact(arm, data)?;
    let m = data.m();
    let n = arm.n();
    let mut w = vec![1.0; m];
    let mut scale = 0.0;
    let mut iterations = 0;
    let mut h = None;
    let mut z = Vec::new();
    for &phase in loss.phases() {
        for _ in 0..MAX_REWEIGHTS {
            iterations += 1;
            let d: Vec<f64> = result.residuals.iter().map(|r| r[0].hypot(r[1])).collect();
            let (new_w, s) = irls_weights(phase, &d, 2, 1e-12 * arm.reach());
            scale = s;
            let change = new_w.iter().zip(&w).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            w = new_w;
            let (zz, hh) = weighted_exact(arm, data, &w)?;
            result.errors = GeometricErrors::from_link_vectors(arm, &zz);
            result.dtheta = link_orientations(&zz, n);
            result.residuals = data.residuals(arm, Some(&result.errors));
            z = zz;
            h = Some(hh);
            if change < WEIGHT_TOLERANCE {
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
        result.covariance = Some(Covariance::from_complex(h, &z[..n], scale * scale));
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

/// A robust fit of a generic model: the Gauss–Newton fit at the final weights.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustFit {
    /// The fit at the final weights; its covariance is s²·(Σ wᵢJ̃ᵢᵀJ̃ᵢ)⁻¹ with the robust
    /// scale s.
    pub fit: Fit,
    /// Weight of each pose in [0, 1].
    pub weights: Vec<f64>,
    /// The robust scale s.
    pub scale: f64,
    /// Reweightings.
    pub iterations: usize,
}

/// ‖L_i⁻¹·r_i‖ of each pose's residual, Σ_i = L_i·L_iᵀ its observation covariance at
/// the estimate (‖r_i‖ without a noise model). The scale s is then that of whitened
/// residuals (≈ 1 under the right noise model), the unit of M⁻¹ = (Σ J̃ᵀJ̃)⁻¹, so the
/// covariance s²·M⁻¹ is in the parameters' units; raw norms would give σ²·s²·M⁻¹.
fn whitened_norms<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    current: &Fit,
    noise: Option<&ObservationNoise>,
    d: usize,
) -> Vec<f64> {
    plan.poses()
        .zip(current.residuals.chunks_exact(d))
        .map(|(q, r)| {
            let r = nalgebra::DVector::from_column_slice(r);
            let z = noise
                .and_then(|nm| nm.covariance(model, q, &current.params).cholesky())
                .map_or_else(|| r.clone(), |c| c.l().solve_lower_triangular(&r).unwrap_or(r.clone()));
            z.norm()
        })
        .collect()
}

/// Robust identification of any [`CalibrationModel`] by IRLS (module documentation) on
/// the generic Gauss–Newton [`fit`](crate::estimate::iterative::fit), with the residual norm of each pose's whitened
/// observation (‖L_i⁻¹·r_i‖, so that the scale is that of whitened residuals).
pub fn fit_robust<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    observations: &[f64],
    noise: Option<&ObservationNoise>,
    loss: RobustLoss,
    options: &IterativeOptions,
) -> Result<RobustFit> {
    let never = std::sync::atomic::AtomicBool::new(false);
    fit_robust_with(model, plan, observations, noise, loss, options, &never)
}

/// [`fit_robust`], stopped with [`crate::Error::Cancelled`] once `cancel` is set.
pub fn fit_robust_with<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    observations: &[f64],
    noise: Option<&ObservationNoise>,
    loss: RobustLoss,
    options: &IterativeOptions,
    cancel: &std::sync::atomic::AtomicBool,
) -> Result<RobustFit> {
    let d = model.obs_dim();
    let m = plan.m();
    let mut w = vec![1.0; m];
    let mut current = fit_with(model, plan, observations, noise, None, options, cancel)?;
    let mut scale = 0.0;
    let mut iterations = 0;
    for &phase in loss.phases() {
        for _ in 0..MAX_REWEIGHTS {
            iterations += 1;
            let norms = whitened_norms(model, plan, &current, noise, d);
            let (new_w, s) = irls_weights(phase, &norms, d, 1e-12 * model.length_scale());
            scale = s;
            let change = new_w.iter().zip(&w).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            w = new_w;
            current = fit_with(model, plan, observations, noise, Some(&w), options, cancel)?;
            if change < WEIGHT_TOLERANCE {
                break;
            }
        }
    }
    current.sigma_hat = Some(scale);
    current.covariance = current.inverse_information.as_ref().map(|mi| mi * (scale * scale));
    Ok(RobustFit {
        fit: current,
        weights: w,
        scale,
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::iterative::fit;

    /// Under a noise model and without outliers the robust covariance is the plain
    /// one: the scale is that of whitened residuals (≈ 1), not σ. With raw residual
    /// norms (the code before this test) it came out σ² = 10⁻⁴ times too small.
    #[test]
    fn robust_covariance_under_a_noise_model_matches_the_plain_fit() {
        use crate::model::planar::arm::PlanarArmSpec;
        use rand::SeedableRng;
        use rand_distr::{Distribution, StandardNormal};
        let arm = PlanarArm::new(PlanarArmSpec {
            lengths: vec![260.0, 180.0, 120.0],
            ..PlanarArmSpec::default()
        })
        .unwrap();
        let sigma = 0.01;
        let noise = ObservationNoise::isotropic(sigma, 2, 3);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let rows: Vec<Vec<f64>> = (0..40)
            .map(|i| (0..3).map(|j| ((i * 3 + j) as f64 * 1.7).sin() * 3.0).collect())
            .collect();
        let plan = Plan::from_rows(3, &rows).unwrap();
        let truth = vec![0.001, -0.002, 0.0005, 0.3, -0.2, 0.1];
        let mut y = vec![];
        let mut f = [0.0; 2];
        for q in plan.poses() {
            arm.predict(q, &truth, &mut f);
            for v in f {
                let e: f64 = StandardNormal.sample(&mut rng);
                y.push(v + sigma * e);
            }
        }
        let plain = fit(&arm, &plan, &y, Some(&noise), None, &IterativeOptions::default()).unwrap();
        let robust = fit_robust(
            &arm,
            &plan,
            &y,
            Some(&noise),
            RobustLoss::Huber,
            &IterativeOptions::default(),
        )
        .unwrap();
        let (a, b) = (plain.covariance.unwrap(), robust.fit.covariance.unwrap());
        for j in 0..6 {
            let ratio = (b[(j, j)] / a[(j, j)]).sqrt();
            // The robust scale of 40 clean poses is within ±25 % of the plain one.
            assert!((ratio - 1.0).abs() < 0.25, "parameter {j}: std ratio {ratio}");
        }
    }

    /// P(χ_d ≤ median) = 1/2, by Simpson's rule on the χ_d density
    /// x^{d−1}·e^{−x²/2} / (2^{d/2−1}·Γ(d/2)); Γ(d/2) from its recurrence.
    fn chi_cdf(d: usize, x: f64) -> f64 {
        let gamma_half = |k: usize| -> f64 {
            // Γ(k/2): Γ(1/2) = √π, Γ(1) = 1, Γ(s+1) = s·Γ(s).
            let (mut g, mut s) = if k.is_multiple_of(2) {
                (1.0, 1.0)
            } else {
                (std::f64::consts::PI.sqrt(), 0.5)
            };
            while s < k as f64 / 2.0 - 1e-12 {
                g *= s;
                s += 1.0;
            }
            g
        };
        let c = 1.0 / (2f64.powf(d as f64 / 2.0 - 1.0) * gamma_half(d));
        let f = |t: f64| c * t.powi(d as i32 - 1) * (-t * t / 2.0).exp();
        let n = 20_000;
        let h = x / n as f64;
        let mut s = f(0.0) + f(x);
        for i in 1..n {
            s += if i % 2 == 1 { 4.0 } else { 2.0 } * f(i as f64 * h);
        }
        s * h / 3.0
    }

    #[test]
    fn chi_medians_halve_the_distribution() {
        for d in 1..=6 {
            assert!((chi_cdf(d, chi_median(d)) - 0.5).abs() < 1e-9, "d = {d}");
        }
        // Wilson–Hilferty beyond: P within 1e-3 of ½.
        for d in [7, 10, 20] {
            assert!((chi_cdf(d, chi_median(d)) - 0.5).abs() < 1e-3, "d = {d}");
        }
    }
}
