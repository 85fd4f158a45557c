//! Generalised least squares under a noise model (`[noise]`): identification, the
//! weighted information matrix, the prediction, and synthesis of such noise.
//!
//! With z = a + ib, model (1) is linear in the real unknowns (a_u, b_u):
//! x_p = Σ_u (Re E_pu·a_u − Im E_pu·b_u), y_p = Σ_u (Im E_pu·a_u + Re E_pu·b_u), i.e.
//! P_p = A_p·(a, b). With Σ_p = Σ_meas + J_q·diag(σ_q²)·J_qᵀ and W_p = L_p⁻¹
//! (Σ_p = L_p·L_pᵀ), GLS minimises Σ_p ‖W_p(P_p − A_p·(a,b))‖²: one linear solve by
//! QR; with encoder noise Σ_p depends on the estimate through J_q, so the weights are
//! iterated. The information matrix is M = Σ_p A_pᵀ Σ_p⁻¹ A_p and the covariance of
//! (a, b) is M⁻¹; the map (a, b) ↦ (Δθ, Δl, x₀, y₀) carries it to the parameters.

use nalgebra::DMatrix;
use num_complex::Complex64;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;

use crate::arm::{Arm, GeometricErrors, NoiseModel};
use crate::error::{Error, Result};
use crate::information::{design_row, Covariance, Information};
use crate::kinematics::position;
use crate::linalg::LsAccumulator;
use crate::plan::{Measurements, Plan};

/// The two whitened real rows and observations of pose p: W·A_p and W·P_p.
fn whitened_rows(e: &[Complex64], w: [[f64; 2]; 2], xy: [f64; 2], rx: &mut [f64], ry: &mut [f64]) -> (f64, f64) {
    for (u, c) in e.iter().enumerate() {
        let (ax, bx, ay, by) = (c.re, -c.im, c.im, c.re);
        rx[2 * u] = w[0][0] * ax;
        rx[2 * u + 1] = w[0][0] * bx;
        ry[2 * u] = w[1][0] * ax + w[1][1] * ay;
        ry[2 * u + 1] = w[1][0] * bx + w[1][1] * by;
    }
    (w[0][0] * xy[0], w[1][0] * xy[0] + w[1][1] * xy[1])
}

/// The covariance of the parameters from that of (a_0, b_0, a_1, b_1, …) at z
/// ([`Covariance::from_ab`] with the first n entries of z).
pub fn covariance_from_ab(cov_ab: &DMatrix<f64>, z: &[Complex64], n: usize, base: bool) -> Covariance {
    Covariance::from_ab(cov_ab, &z[..n], base)
}

/// The GLS estimate under `noise`: the errors, z, the residual sum of squares of the
/// whitened residuals, and the covariance (AᵀΣ⁻¹A)⁻¹ mapped to the parameters, scaled
/// by s² = RSS_w/(2m − p) when the data have redundancy.
pub fn estimate_gls(
    arm: &Arm,
    data: &Measurements,
    noise: &NoiseModel,
) -> Result<(GeometricErrors, Vec<Complex64>, Option<Covariance>)> {
    data.plan.check(arm)?;
    let n = arm.n();
    let pc = arm.complex_params();
    let m = data.m();
    let mut current: Option<GeometricErrors> = None;
    let mut row = vec![Complex64::new(0.0, 0.0); pc];
    let (mut rx, mut ry) = (vec![0.0; 2 * pc], vec![0.0; 2 * pc]);
    let passes = if noise.has_joint_noise() { 6 } else { 1 };
    let mut out = None;
    for _ in 0..passes {
        let mut acc = LsAccumulator::<f64>::with_rows_hint(2 * pc, 2 * m);
        for (q, xy) in data.plan.poses().zip(&data.xy) {
            design_row(arm, q, &mut row);
            let w = NoiseModel::whitener(noise.position_covariance(arm, q, current.as_ref()));
            let (ox, oy) = whitened_rows(&row, w, *xy, &mut rx, &mut ry);
            acc.push_row(&rx, ox);
            acc.push_row(&ry, oy);
        }
        let f = acc.finish();
        let not_id = || Error::NotIdentifiable(Box::new(Information::new(arm, &data.plan).identifiability()));
        let (rinv, kappa) = f.inverse_r().ok_or_else(not_id)?;
        if kappa * kappa > crate::identification::MAX_CONDITION * 1e4 {
            return Err(not_id());
        }
        let ab = &rinv * &f.c;
        let z: Vec<Complex64> = (0..pc).map(|u| Complex64::new(ab[2 * u], ab[2 * u + 1])).collect();
        let dl: Vec<f64> = (0..n).map(|k| z[k].norm() - arm.lengths()[k]).collect();
        let dtheta: Vec<f64> = (0..n).map(|k| z[k].arg()).collect();
        let base = arm.base_offset().then(|| [z[n].re, z[n].im]);
        let e = GeometricErrors::from_dtheta(dl, &dtheta, base);
        let change = current.as_ref().map_or(f64::INFINITY, |c| {
            c.dl.iter().zip(&e.dl).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
        });
        current = Some(e.clone());
        let dof = 2 * m as i64 - 2 * pc as i64;
        let s2 = if dof > 0 { f.rss / dof as f64 } else { 1.0 };
        let cov_ab = &rinv * rinv.transpose() * s2;
        out = Some((
            e,
            z.clone(),
            (dof > 0).then(|| covariance_from_ab(&cov_ab, &z, n, arm.base_offset())),
        ));
        if change < 1e-12 * arm.reach() {
            break;
        }
    }
    out.ok_or_else(|| Error::NotIdentifiable(Box::new(Information::new(arm, &data.plan).identifiability())))
}

/// The weighted information matrix M = Σ_p A_pᵀ·Σ_p⁻¹·A_p of a plan at the nominal model
/// (2p_c × 2p_c, in (a, b) coordinates), as the triangular factor of the whitened A.
fn weighted_factor(arm: &Arm, plan: &Plan, noise: &NoiseModel) -> crate::linalg::LsFactor<f64> {
    let pc = arm.complex_params();
    let mut acc = LsAccumulator::<f64>::with_rows_hint(2 * pc, 2 * plan.m());
    let mut row = vec![Complex64::new(0.0, 0.0); pc];
    let (mut rx, mut ry) = (vec![0.0; 2 * pc], vec![0.0; 2 * pc]);
    for q in plan.poses() {
        design_row(arm, q, &mut row);
        let w = NoiseModel::whitener(noise.position_covariance(arm, q, None));
        whitened_rows(&row, w, [0.0, 0.0], &mut rx, &mut ry);
        acc.push_row(&rx, 0.0);
        acc.push_row(&ry, 0.0);
    }
    acc.finish()
}

/// log det M of the weighted information matrix (the D-criterion under a noise model).
pub fn weighted_log_det(arm: &Arm, plan: &Plan, noise: &NoiseModel) -> f64 {
    let f = weighted_factor(arm, plan, noise);
    (0..f.r.nrows()).map(|k| 2.0 * f.r[(k, k)].abs().ln()).sum()
}

/// The predicted covariance M⁻¹ of the parameters under the noise model, at the nominal
/// model; `None` when the plan is not identifiable.
pub fn predicted_covariance(arm: &Arm, plan: &Plan, noise: &NoiseModel) -> Option<Covariance> {
    let f = weighted_factor(arm, plan, noise);
    let (rinv, kappa) = f.inverse_r()?;
    if kappa * kappa > crate::identification::MAX_CONDITION * 1e4 {
        return None;
    }
    let z: Vec<Complex64> = arm.lengths().iter().map(|&l| Complex64::new(l, 0.0)).collect();
    Some(covariance_from_ab(
        &(&rinv * rinv.transpose()),
        &z,
        arm.n(),
        arm.base_offset(),
    ))
}

/// Measurements of the true arm under the noise model: the arm goes to the commanded
/// angles q; the encoders report q + ε_q (ε_q ~ N(0, diag σ_q²)); the device measures
/// f(q) + ε with ε ~ N(0, Σ_meas).
pub fn synthesize_noise(
    arm: &Arm,
    plan: &Plan,
    truth: &GeometricErrors,
    noise: &NoiseModel,
    seed: u64,
) -> Result<Measurements> {
    plan.check(arm)?;
    truth.check(arm)?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    Ok(synth_rng(arm, plan, truth, noise, &mut rng))
}

/// As [`synthesize_noise`], with the caller's generator (one per Monte Carlo trial).
pub fn synth_rng<R: Rng>(
    arm: &Arm,
    plan: &Plan,
    truth: &GeometricErrors,
    noise: &NoiseModel,
    rng: &mut R,
) -> Measurements {
    let c = noise.covariance;
    let l00 = c[0][0].sqrt();
    let l10 = c[1][0] / l00;
    let l11 = (c[1][1] - l10 * l10).max(0.0).sqrt();
    let mut q_read = Vec::with_capacity(plan.m() * arm.n());
    let mut xy = Vec::with_capacity(plan.m());
    for q in plan.poses() {
        let p = position(arm, q, Some(truth));
        let (g0, g1): (f64, f64) = (rng.sample(StandardNormal), rng.sample(StandardNormal));
        xy.push([p[0] + l00 * g0, p[1] + l10 * g0 + l11 * g1]);
        for (a, s) in q.iter().zip(&noise.joint_sigma) {
            let g: f64 = rng.sample(StandardNormal);
            q_read.push(a + s * g);
        }
    }
    let plan = Plan::from_flat(arm.n(), q_read).expect("n angles per pose");
    Measurements { plan, xy }
}

/// The weighted information contribution A_pᵀ·Σ_p⁻¹·A_p of one pose (2p_c × 2p_c).
pub fn pose_information(arm: &Arm, q: &[f64], noise: &NoiseModel) -> DMatrix<f64> {
    let pc = arm.complex_params();
    let mut row = vec![Complex64::new(0.0, 0.0); pc];
    design_row(arm, q, &mut row);
    let w = NoiseModel::whitener(noise.position_covariance(arm, q, None));
    let (mut rx, mut ry) = (vec![0.0; 2 * pc], vec![0.0; 2 * pc]);
    whitened_rows(&row, w, [0.0, 0.0], &mut rx, &mut ry);
    let a = DMatrix::from_fn(2, 2 * pc, |i, j| if i == 0 { rx[j] } else { ry[j] });
    a.transpose() * a
}

fn log_det_real(m: &DMatrix<f64>) -> f64 {
    match m.clone().cholesky() {
        Some(c) => (0..m.nrows()).map(|i| 2.0 * c.l_dirty()[(i, i)].ln()).sum(),
        None => f64::NEG_INFINITY,
    }
}

/// The value to maximise for a criterion on the weighted information M: log det M (D),
/// −tr M⁻¹ (A: Σ_k E|δz_k|², unit-consistent in the (a, b) coordinates), λ_min(M) (E).
pub fn weighted_value(m: &DMatrix<f64>, criterion: crate::criteria::Criterion) -> f64 {
    use crate::criteria::Criterion;
    match criterion {
        Criterion::A => match m.clone().cholesky() {
            Some(c) => -c.inverse().trace(),
            None => f64::NEG_INFINITY,
        },
        Criterion::E => nalgebra::SymmetricEigen::new(m.clone())
            .eigenvalues
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min),
        _ => log_det_real(m),
    }
}

/// The whitened residual scale s_w = √(Σ_p r_pᵀΣ_p⁻¹r_p / (2m − p)) of an identification
/// under a noise model: 1 in expectation when the model is right.
pub fn whitened_scale(
    arm: &Arm,
    data: &Measurements,
    errors: &GeometricErrors,
    residuals: &[[f64; 2]],
    noise: &NoiseModel,
) -> Option<f64> {
    let dof = (2 * data.m()).checked_sub(arm.params()).filter(|&d| d > 0)?;
    let rss: f64 = data
        .plan
        .poses()
        .zip(residuals)
        .map(|(q, r)| {
            let w = NoiseModel::whitener(noise.position_covariance(arm, q, Some(errors)));
            let a = w[0][0] * r[0];
            let b = w[1][0] * r[0] + w[1][1] * r[1];
            a * a + b * b
        })
        .sum();
    Some((rss / dof as f64).sqrt())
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
    let best =
        crate::design::best_start(results).ok_or(Error::Infeasible(crate::design::Infeasibility::NoFeasiblePose))?;
    Ok(Plan::from_rows(n, &best.1)?)
}
