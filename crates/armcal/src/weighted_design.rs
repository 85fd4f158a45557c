//! Exact design under a noise model (`[noise]`): the coordinate exchange on the
//! weighted information M = Σ_p A_pᵀ Σ_p⁻¹ A_p of [`crate::weighted`], for the D, A and
//! E criteria. [`crate::design`] calls it when the robot's noise is not iid.

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};

use crate::arm::{Arm, NoiseModel};
use crate::error::{Error, Result};
use crate::infeasibility::Infeasibility;
use crate::plan::Plan;
use crate::weighted::{pose_information, weighted_value};

/// The best of several starts: the highest value, the earliest start on ties (so the
/// result does not depend on how the starts were scheduled).
pub(crate) fn best_start<T>(results: Vec<Option<(f64, T)>>) -> Option<(f64, T)> {
    results
        .into_iter()
        .flatten()
        .fold(None, |acc: Option<(f64, T)>, r| match acc {
            Some(a) if a.0 >= r.0 => Some(a),
            _ => Some(r),
        })
}

/// Exact design under a noise model for the D, A or E criterion on the weighted
/// information (log det M, −tr M⁻¹, λ_min M): coordinate exchange with
/// M = Σ_p A_pᵀΣ_p⁻¹A_p, from `starts` random feasible plans (each on its own stream).
/// Encoder noise makes poses with a large joint Jacobian less informative, and the
/// exchange moves away from them.
pub fn optimize_weighted(
    arm: &Arm,
    m: usize,
    noise: &NoiseModel,
    criterion: crate::criteria::Criterion,
    starts: usize,
    sweeps: usize,
    seed: u64,
) -> Result<Plan> {
    use rayon::prelude::*;
    let feas = crate::feasible::Feasible::new(arm);
    let n = arm.n();
    // Joint 1 matters too: encoder noise on q_1 turns the whole arm, and Σ_p depends on it
    // only through the joint Jacobian's shape, so every joint is searched.
    let results: Vec<Option<(f64, Vec<Vec<f64>>)>> = (0..starts)
        .into_par_iter()
        .map(|s| {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(5000 + s as u64);
            let mut q: Vec<Vec<f64>> = (0..m).map(|_| feas.sample(&mut rng, 100_000)).collect::<Option<_>>()?;
            let mut parts: Vec<DMatrix<f64>> = q.iter().map(|p| pose_information(arm, p, noise)).collect();
            let mut total = parts
                .iter()
                .fold(DMatrix::zeros(parts[0].nrows(), parts[0].ncols()), |a, b| a + b);
            let mut val = weighted_value(&total, criterion);
            for _ in 0..sweeps {
                let before = val;
                for i in 0..m {
                    for j in 0..n {
                        let lim = arm.limits()[j];
                        let cur = q[i][j];
                        let mut cands: Vec<f64> = (0..16)
                            .map(|t| {
                                if lim.is_full() {
                                    -std::f64::consts::PI
                                        + std::f64::consts::TAU * (t as f64 + rng.random::<f64>()) / 16.0
                                } else {
                                    lim.min + lim.width() * t as f64 / 15.0
                                }
                            })
                            .collect();
                        for h in [0.05, 0.01, 0.002] {
                            cands.push(if lim.is_full() {
                                crate::feasible::wrap_pi(cur + h)
                            } else {
                                (cur + h).min(lim.max)
                            });
                            cands.push(if lim.is_full() {
                                crate::feasible::wrap_pi(cur - h)
                            } else {
                                (cur - h).max(lim.min)
                            });
                        }
                        let mut best = (val, cur, None);
                        for v in cands {
                            let mut qq = q[i].clone();
                            qq[j] = v;
                            if !feas.contains(&qq) {
                                continue;
                            }
                            let part = pose_information(arm, &qq, noise);
                            let cand = &total - &parts[i] + &part;
                            let lv = weighted_value(&cand, criterion);
                            if lv > best.0 + 1e-13 * best.0.abs().max(1.0) {
                                best = (lv, v, Some((part, cand)));
                            }
                        }
                        if let (v, newq, Some((part, cand))) = best {
                            q[i][j] = newq;
                            parts[i] = part;
                            total = cand;
                            val = v;
                        }
                    }
                }
                if (val - before).abs() <= 1e-10 * before.abs().max(1.0) {
                    break;
                }
            }
            Some((val, q))
        })
        .collect();
    let best = best_start(results).ok_or(Error::Infeasible(Infeasibility::NoFeasiblePose))?;
    Ok(Plan::from_rows(n, &best.1)?)
}
