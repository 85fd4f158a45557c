//! Continuous local refinement of a plan for any [`CalibrationModel`]: all m·n joint
//! coordinates together, by projected gradient ascent on the D criterion.
//!
//! With M(Q) = Σ_i A(q_i), A(q) = F(q)ᵀF(q) the scaled, whitened pose information,
//! ∂ log det M/∂q_ij = tr(M⁻¹·∂A(q_i)/∂q_ij), taken by central differences of A (step
//! h = ε^{1/3} rad). A step moves every coordinate along the gradient, clamped into the
//! joint ranges; it is accepted when log det M increases and every pose stays allowed
//! (Armijo's condition with c = 10⁻⁴), else halved. The exchange finds the basin, this
//! polishes it: coordinate moves alone stall where the optimum couples the joints.

use nalgebra::DMatrix;

use crate::information::model_information::pose_rows;
use crate::linalg::log_det_spd;
use crate::model::calibration_model::CalibrationModel;
use crate::model::observation_noise::ObservationNoise;
use crate::model::plan::Plan;

/// Options of the refinement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineOptions {
    /// Most gradient steps.
    pub max_iterations: usize,
    /// Stop when a step raises (1/p)·log det M by less than this.
    pub tolerance: f64,
}

impl Default for RefineOptions {
    fn default() -> Self {
        RefineOptions {
            max_iterations: 200,
            tolerance: f64::EPSILON.sqrt(),
        }
    }
}

fn factor<M: CalibrationModel + ?Sized>(
    model: &M,
    q: &[f64],
    scales: &[f64],
    noise: Option<&ObservationNoise>,
) -> Option<DMatrix<f64>> {
    let zero = vec![0.0; scales.len()];
    let mut f = pose_rows(model, q, &zero, None, noise)?.jacobian;
    for (j, s) in scales.iter().enumerate() {
        f.column_mut(j).scale_mut(*s);
    }
    Some(f)
}

fn information(factors: &[DMatrix<f64>], p: usize) -> DMatrix<f64> {
    factors.iter().fold(DMatrix::zeros(p, p), |a, f| a + f.transpose() * f)
}

/// The refined plan and its (1/p)·log det M_s; the plan is returned unchanged when no
/// step improves it.
pub fn refine_d<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    noise: Option<&ObservationNoise>,
    options: &RefineOptions,
) -> Option<(Plan, f64)> {
    let scales = model.scales();
    let p = scales.len();
    let n = model.dof();
    let mut q: Vec<Vec<f64>> = plan.poses().map(|r| r.to_vec()).collect();
    let mut f: Vec<DMatrix<f64>> = q
        .iter()
        .map(|r| factor(model, r, &scales, noise))
        .collect::<Option<_>>()?;
    let mut value = log_det_spd(&information(&f, p))?;
    let h = f64::EPSILON.cbrt();
    let mut step = 0.05;
    for _ in 0..options.max_iterations {
        let inv = information(&f, p).cholesky()?.inverse();
        // The gradient, pose by pose.
        let mut grad = vec![vec![0.0; n]; q.len()];
        for (i, qi) in q.iter().enumerate() {
            for j in 0..n {
                let (mut a, mut b) = (qi.clone(), qi.clone());
                a[j] += h;
                b[j] -= h;
                let (Some(fa), Some(fb)) = (factor(model, &a, &scales, noise), factor(model, &b, &scales, noise))
                else {
                    continue;
                };
                let da = fa.transpose() * fa - fb.transpose() * fb;
                grad[i][j] = inv.component_mul(&da).sum() / (2.0 * h);
            }
        }
        let gmax = grad.iter().flatten().fold(0.0f64, |a, g| a.max(g.abs()));
        if gmax == 0.0 {
            break;
        }
        let g2: f64 = grad.iter().flatten().map(|g| g * g).sum();
        let mut accepted = false;
        while step > 1e-9 {
            let t = step / gmax;
            let trial: Vec<Vec<f64>> = q
                .iter()
                .zip(&grad)
                .map(|(qi, gi)| {
                    qi.iter()
                        .zip(gi)
                        .zip(model.joints())
                        .map(|((a, g), r)| (a + t * g).clamp(r.min, r.max))
                        .collect()
                })
                .collect();
            let ok = trial.iter().all(|r| model.pose_allowed(r));
            let tf: Option<Vec<DMatrix<f64>>> = if ok {
                trial.iter().map(|r| factor(model, r, &scales, noise)).collect()
            } else {
                None
            };
            if let Some(tf) = tf {
                if let Some(v) = log_det_spd(&information(&tf, p)) {
                    if v >= value + 1e-4 * t * g2 {
                        let gain = (v - value) / p as f64;
                        q = trial;
                        f = tf;
                        value = v;
                        accepted = true;
                        step *= 2.0;
                        if gain < options.tolerance {
                            return Some((Plan::from_rows(n, &q).ok()?, value / p as f64));
                        }
                        break;
                    }
                }
            }
            step /= 2.0;
        }
        if !accepted {
            break;
        }
    }
    Some((Plan::from_rows(n, &q).ok()?, value / p as f64))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::arm::{Arm, ArmSpec};

    /// Refinement never lowers log det, and it raises it from a random plan of the
    /// planar arm, staying within the joint ranges.
    #[test]
    fn refinement_improves_and_respects_limits() {
        let d = 60f64.to_radians();
        let arm = Arm::new(ArmSpec {
            lengths: vec![260.0, 180.0, 120.0],
            joint_min: Some(vec![-d; 3]),
            joint_max: Some(vec![d; 3]),
            ..ArmSpec::default()
        })
        .unwrap();
        let rows: Vec<Vec<f64>> = (0..8)
            .map(|i| (0..3).map(|j| ((i * 3 + j) as f64 * 0.37).sin() * d * 0.9).collect())
            .collect();
        let plan = Plan::from_rows(3, &rows).unwrap();
        let scales = arm.scales();
        let before: Vec<DMatrix<f64>> = plan.poses().map(|q| factor(&arm, q, &scales, None).unwrap()).collect();
        let v0 = log_det_spd(&information(&before, scales.len())).unwrap() / scales.len() as f64;
        let (refined, v1) = refine_d(&arm, &plan, None, &RefineOptions::default()).unwrap();
        assert!(v1 > v0 + 1e-3, "{v0} -> {v1}");
        assert!(refined.poses().all(|q| arm.pose_allowed(q)));
    }
}
