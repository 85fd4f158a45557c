//! Coordinate exchange on a real information matrix, written once: for any
//! [`CalibrationModel`] ([`exchange`]), and for the planar arm under a noise model (the
//! weighted exchange calls `exchange_core` with its own pose information).
//!
//! A plan of m poses has information M = Σ_i A_i with A_i = S·J̃_iᵀJ̃_i·S the scaled,
//! whitened information of pose i ([`crate::information::matrix`]). One
//! sweep visits every pose i and joint j and moves q_ij to the best of a line search
//! over candidates (a grid of the joint's range and small steps around the current
//! value), keeping every pose allowed; sweeps repeat until the criterion stops
//! improving. For the D criterion the candidates are ranked by the rank-d update
//! log det(M₋ᵢ + J_cᵀJ_c) = log det M₋ᵢ + log det(I_d + J_c·M₋ᵢ⁻¹·J_cᵀ) (the matrix
//! determinant lemma), O(d·p²) per candidate instead of a p×p factorisation; the
//! other criteria, and a singular M₋ᵢ, recompute.

use nalgebra::DMatrix;
use rand::{Rng, RngCore, SeedableRng};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::design::options::{CancelFlag, ProgressHook};
use crate::error::infeasibility::Infeasibility;
use crate::error::{Error, OptionsError, Result};
use crate::information::criterion::Criterion;
use crate::information::matrix::{criterion_value, pose_rows, WhitenedSystem};
use crate::linalg::small_log_det_spd;
use crate::model::calibration_model::{CalibrationModel, JointKind};
use crate::model::joint::wrap_pi;
use crate::model::joint::JointRange;
use crate::model::observation_noise::ObservationNoise;
use crate::model::plan::Plan;

/// Options of the coordinate exchange.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExchangeOptions<'a> {
    /// D, A or E.
    pub criterion: Criterion,
    /// Random starting plans, run in parallel; the best is kept.
    pub starts: usize,
    /// Most sweeps per start.
    pub sweeps: usize,
    /// Seed of the starting plans and the grid's jitter.
    pub seed: u64,
    /// Polled at every pose of every sweep: when set, the exchange returns
    /// [`Error::Cancelled`].
    pub cancel: CancelFlag<'a>,
    /// Told the fraction of the sweeps done (of `starts × sweeps`, twice that for the
    /// criteria warmed by a D exchange; a start that converges early counts its sweeps
    /// left as done).
    pub progress: ProgressHook<'a>,
}

impl Default for ExchangeOptions<'_> {
    fn default() -> Self {
        ExchangeOptions {
            criterion: Criterion::D,
            starts: 8,
            sweeps: 30,
            seed: 2011,
            cancel: CancelFlag::default(),
            progress: ProgressHook::default(),
        }
    }
}

impl ExchangeOptions<'_> {
    /// D, A or E; at least one start and one sweep.
    pub fn validate(&self) -> Result<(), OptionsError> {
        if matches!(self.criterion, Criterion::G | Criterion::Test) {
            return Err(OptionsError::Conflict(
                "the exchange of a generic model optimises the D, A or E criterion",
            ));
        }
        OptionsError::at_least_one("starts", self.starts)?;
        OptionsError::at_least_one("sweeps", self.sweeps)
    }
}

/// Candidate values of one joint coordinate: 16 grid points of the range (jittered for
/// a full turn) and steps of ±0.05, ±0.01 and ±0.002 of the current value.
fn candidates(lim: &JointRange, turns: bool, cur: f64, rng: &mut dyn RngCore) -> Vec<f64> {
    let full = turns && lim.is_full();
    let mut c: Vec<f64> = (0..16)
        .map(|t| {
            if full {
                -std::f64::consts::PI + std::f64::consts::TAU * (t as f64 + rng.random::<f64>()) / 16.0
            } else {
                lim.min + lim.width() * t as f64 / 15.0
            }
        })
        .collect();
    // Small steps: in radians for a revolute joint, in fractions of the range for a
    // prismatic one.
    let unit = if turns { 1.0 } else { lim.width() };
    for h in [0.05, 0.01, 0.002] {
        for s in [h * unit, -h * unit] {
            c.push(if full {
                wrap_pi(cur + s)
            } else {
                (cur + s).clamp(lim.min, lim.max)
            });
        }
    }
    c
}

/// The factors of a batch of poses, stacked ([`ExchangeProblem::poses`]).
pub(crate) type BatchFactors<'a> = dyn Fn(&[f64], &mut DMatrix<f64>) -> Option<usize> + Sync + 'a;

/// The pieces of an exchange: how to sample an allowed pose, a pose's information and
/// its factor, and the value (larger is better) of a total information.
pub(crate) struct ExchangeProblem<'a> {
    /// The joint ranges.
    pub joints: &'a [JointRange],
    /// Which joints turn (revolute); the others slide.
    pub turns: Vec<bool>,
    /// The values a coordinate with levels takes instead ([`CalibrationModel::levels`]).
    pub levels: Vec<Option<Vec<f64>>>,
    /// An allowed pose, or `None` when none is found.
    pub sample: &'a (dyn Fn(&mut dyn RngCore) -> Option<Vec<f64>> + Sync),
    /// Whether a pose may be measured.
    pub allowed: &'a (dyn Fn(&[f64]) -> bool + Sync),
    /// Pose information A = FᵀF and its factor F (k × p), or `None` for a pose whose
    /// covariance is singular.
    pub pose: &'a (dyn Fn(&[f64]) -> Option<DMatrix<f64>> + Sync),
    /// The factors of several poses at once (n coordinates each, one after another),
    /// stacked k rows per pose into the matrix, and k; `None` when some pose has no
    /// factor (then `pose` is asked one pose at a time). A model evaluates a batch
    /// with the work that depends on the parameters alone done once.
    pub poses: Option<&'a BatchFactors<'a>>,
    /// The value to maximise.
    pub value: &'a (dyn Fn(&DMatrix<f64>) -> f64 + Sync),
    /// `Some((kind, c))` when `value` is (log det M)/c or −tr M⁻¹/c: the rank-k update
    /// of that kind scores a pose's candidates ([`RankUpdate`]).
    pub update: Option<(RankUpdate, f64)>,
    /// Polled at every pose: a set flag ends the sweeps with no plan.
    pub cancel: CancelFlag<'a>,
    /// Told the fraction of all starts' sweeps done ([`ExchangeOptions::progress`]).
    pub progress: ProgressHook<'a>,
}

/// log det(M + F_cᵀF_c) for each k × p factor F_c of one coordinate's candidates, from
/// log det M and M⁻¹ by the matrix determinant lemma:
/// log det M + log det(I_k + F_c·M⁻¹·F_cᵀ) (O(k·p²) each). The factors come stacked,
/// candidate c in rows c·k…, so that their products with M⁻¹ are one blocked matrix
/// product rather than one matrix-vector product per column of each small factor;
/// then each candidate's k × k block I + (F_c·M⁻¹)·F_cᵀ is factored.
fn log_det_updates(log_det: f64, inverse: &DMatrix<f64>, stacked: &DMatrix<f64>, k: usize) -> Vec<f64> {
    let product = stacked * inverse;
    (0..stacked.nrows() / k.max(1))
        .map(|c| {
            let entry =
                |a: usize, b: usize| f64::from(u8::from(a == b)) + product.row(c * k + a).dot(&stacked.row(c * k + b));
            small_log_det_spd(k, entry).map_or(f64::NEG_INFINITY, |ld| log_det + ld)
        })
        .collect()
}

/// −tr((M + F_cᵀF_c)⁻¹) for each k × p factor F_c of one coordinate's candidates, from
/// tr M⁻¹ and M⁻¹ by the Sherman–Morrison–Woodbury identity: with U_c = F_c·M⁻¹ and
/// S_c = I_k + U_c·F_cᵀ, (M + F_cᵀF_c)⁻¹ = M⁻¹ − U_cᵀ·S_c⁻¹·U_c, so
/// tr((M + F_cᵀF_c)⁻¹) = tr M⁻¹ − tr(S_c⁻¹·U_c·U_cᵀ) (O(k·p²) each, against O(p³) for a
/// factorisation of M + F_cᵀF_c). As in [`log_det_updates`] the factors come stacked, so
/// that the U_c are one blocked matrix product; S_c is factored by Cholesky (it is
/// positive definite: I plus a Gram matrix), and −∞ marks a candidate whose S_c is not
/// (rounding at a singular M).
fn inverse_trace_updates(trace: f64, inverse: &DMatrix<f64>, stacked: &DMatrix<f64>, k: usize) -> Vec<f64> {
    let product = stacked * inverse;
    (0..stacked.nrows() / k.max(1))
        .map(|c| {
            let u = product.rows(c * k, k);
            let f = stacked.rows(c * k, k);
            let s = DMatrix::from_fn(k, k, |a, b| f64::from(u8::from(a == b)) + u.row(a).dot(&f.row(b)));
            let gram = DMatrix::from_fn(k, k, |a, b| u.row(a).dot(&u.row(b)));
            match s.cholesky() {
                Some(chol) => -(trace - chol.solve(&gram).trace()),
                None => f64::NEG_INFINITY,
            }
        })
        .collect()
}

/// The criteria whose value after a pose's rank-k change follows from M₋ᵢ⁻¹ and one
/// number of M₋ᵢ (computed once per pose, [`sweep`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RankUpdate {
    /// log det, from log det M₋ᵢ ([`log_det_updates`]).
    LogDet,
    /// −tr M⁻¹ (the A criterion), from tr M₋ᵢ⁻¹ ([`inverse_trace_updates`]).
    InverseTrace,
}

/// The candidates' factors of one coordinate stacked into `stacked`, k rows each (the
/// problem's batch evaluation when it has one, else one pose at a time), and the
/// candidate values kept: those whose pose is allowed and has a factor. Returns k.
fn candidate_factors(
    pb: &ExchangeProblem,
    pose: &[f64],
    j: usize,
    values: Vec<f64>,
    stacked: &mut DMatrix<f64>,
    tried: &mut Vec<f64>,
) -> usize {
    let mut qq = pose.to_vec();
    let mut flat = Vec::with_capacity(values.len() * pose.len());
    tried.clear();
    for v in values {
        qq[j] = v;
        if (pb.allowed)(&qq) {
            tried.push(v);
            flat.extend_from_slice(&qq);
        }
    }
    if let Some(batch) = pb.poses {
        if let Some(k) = batch(&flat, stacked) {
            return k;
        }
    }
    let mut factors = Vec::with_capacity(tried.len());
    let mut kept = Vec::with_capacity(tried.len());
    for (&v, q) in tried.iter().zip(flat.chunks_exact(pose.len().max(1))) {
        if let Some(f) = (pb.pose)(q) {
            factors.push(f);
            kept.push(v);
        }
    }
    *tried = kept;
    let k = factors.first().map_or(1, DMatrix::nrows);
    let p = stacked.ncols();
    stacked.resize_mut(k * factors.len(), p, 0.0);
    for (c, f) in factors.iter().enumerate() {
        stacked.rows_mut(c * k, k).copy_from(f);
    }
    k
}

/// Sweeps of one start from the poses `q`: the plan and its value. `tick(k)` is told
/// of each sweep done, and of the sweeps left when the criterion stops improving.
fn sweep(
    pb: &ExchangeProblem,
    mut q: Vec<Vec<f64>>,
    sweeps: usize,
    rng: &mut dyn RngCore,
    tick: &dyn Fn(usize),
) -> Option<(f64, Vec<Vec<f64>>)> {
    let m = q.len();
    let mut f: Vec<DMatrix<f64>> = q.iter().map(|p| (pb.pose)(p)).collect::<Option<_>>()?;
    let p = f[0].ncols();
    let gram = |f: &DMatrix<f64>| f.transpose() * f;
    let mut total = f.iter().fold(DMatrix::zeros(p, p), |a, b| a + gram(b));
    let mut val = (pb.value)(&total);
    let mut stack = DMatrix::zeros(0, p);
    let mut tried = Vec::new();
    for s in 0..sweeps {
        let before = val;
        for i in 0..m {
            if pb.cancel.is_set() {
                return None;
            }
            // M₋ᵢ, the information without pose i, is the same for every coordinate of
            // the pose: a move of q_ij changes pose i's own term only. The rank-k update
            // needs it regular; its log det and inverse serve every candidate of every
            // coordinate of the pose.
            let rest = &total - gram(&f[i]);
            let update = pb.update.and_then(|(kind, div)| {
                rest.clone().cholesky().map(|c| {
                    let inv = c.inverse();
                    let base = match kind {
                        RankUpdate::LogDet => c.l_dirty().diagonal().iter().map(|v| 2.0 * v.ln()).sum(),
                        RankUpdate::InverseTrace => inv.trace(),
                    };
                    (kind, base, inv, div)
                })
            });
            for j in 0..pb.joints.len() {
                let cur = q[i][j];
                let mut best: (f64, f64, Option<DMatrix<f64>>) = (val, cur, None);
                let values = match pb.levels.get(j).and_then(Option::as_ref) {
                    Some(levels) => levels.clone(),
                    None => candidates(&pb.joints[j], pb.turns[j], cur, rng),
                };
                let k = candidate_factors(pb, &q[i], j, values, &mut stack, &mut tried);
                let scores: Vec<f64> = match &update {
                    Some((kind, base, inv, div)) => match kind {
                        RankUpdate::LogDet => log_det_updates(*base, inv, &stack, k),
                        RankUpdate::InverseTrace => inverse_trace_updates(*base, inv, &stack, k),
                    }
                    .into_iter()
                    .map(|v| v / div)
                    .collect(),
                    None => (0..tried.len())
                        .map(|c| (pb.value)(&(&rest + gram(&stack.rows(c * k, k).into_owned()))))
                        .collect(),
                };
                for (c, (&v, lv)) in tried.iter().zip(scores).enumerate() {
                    if lv > best.0 + 1e-13 * best.0.abs().max(1.0) {
                        best = (lv, v, Some(stack.rows(c * k, k).into_owned()));
                    }
                }
                if let (_, newq, Some(fc)) = best {
                    q[i][j] = newq;
                    total = &rest + gram(&fc);
                    f[i] = fc;
                    // The value of the new total, so that rounding in the updates does
                    // not accumulate.
                    val = (pb.value)(&total);
                }
            }
        }
        if (val - before).abs() <= 1e-10 * before.abs().max(1.0) {
            tick(sweeps - s);
            break;
        }
        tick(1);
    }
    Some((val, q))
}

/// Runs `starts` starts in parallel, start s on ChaCha8 stream `stream0 + s` of `seed`,
/// and keeps the best (the earliest on ties, so the result does not depend on the
/// thread count). With `warm`, each start first runs the exchange of `warm` (the D
/// criterion, whose smooth surface leads a local search well) and then that of `pb`
/// from its result: the A and E criteria are flat where eigenvalues coincide, and
/// this way the result is never worse on them than the D design of the same seed.
pub(crate) fn exchange_core(
    pb: &ExchangeProblem,
    warm: Option<&ExchangeProblem>,
    m: usize,
    starts: usize,
    sweeps: usize,
    seed: u64,
    stream0: u64,
) -> Option<(f64, Vec<Vec<f64>>)> {
    let total = (starts * sweeps * if warm.is_some() { 2 } else { 1 }).max(1);
    let done = AtomicUsize::new(0);
    let tick = |k: usize| {
        let d = done.fetch_add(k, Ordering::Relaxed) + k;
        pb.progress.report(d as f64 / total as f64);
    };
    let results: Vec<Option<(f64, Vec<Vec<f64>>)>> = (0..starts)
        .into_par_iter()
        .map(|s| {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(stream0 + s as u64);
            let q: Vec<Vec<f64>> = (0..m).map(|_| (pb.sample)(&mut rng)).collect::<Option<_>>()?;
            let q = match warm {
                Some(w) => sweep(w, q, sweeps, &mut rng, &tick)?.1,
                None => q,
            };
            sweep(pb, q, sweeps, &mut rng, &tick)
        })
        .collect();
    best_start(results)
}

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

/// A plan designed for a generic model.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelDesign {
    /// The plan.
    pub plan: Plan,
    /// The criterion's value on the scaled information M_s (D: (1/p) log det, A:
    /// (1/p) tr M_s⁻¹, E: λ_min).
    pub value: f64,
}

/// An allowed pose drawn uniformly from the joint ranges, and from the levels of a
/// coordinate that has them (rejection, 10⁵ tries).
pub fn sample_allowed<M: CalibrationModel + ?Sized>(model: &M, rng: &mut dyn RngCore) -> Option<Vec<f64>> {
    (0..100_000).find_map(|_| {
        let q: Vec<f64> = model
            .joints()
            .iter()
            .enumerate()
            .map(|(j, r)| match model.levels(j) {
                Some(levels) if !levels.is_empty() => levels[rng.random_range(0..levels.len())],
                _ => r.min + (r.max - r.min) * rng.random::<f64>(),
            })
            .collect();
        model.pose_allowed(&q).then_some(q)
    })
}

/// J·S: a Jacobian with its columns multiplied by the layout's scales.
fn scale_columns(mut j: DMatrix<f64>, scales: &[f64]) -> DMatrix<f64> {
    for (c, s) in scales.iter().enumerate() {
        j.column_mut(c).scale_mut(*s);
    }
    j
}

/// One pose's scaled, whitened factor F(q)·S at the nominal parameters, or `None` when
/// its covariance is singular.
fn pose_factor<M: CalibrationModel + ?Sized>(
    model: &M,
    q: &[f64],
    scales: &[f64],
    noise: Option<&ObservationNoise>,
) -> Option<DMatrix<f64>> {
    let zero = vec![0.0; scales.len()];
    Some(scale_columns(pose_rows(model, q, &zero, None, noise)?.jacobian, scales))
}

/// [`pose_factor`] of several poses (n coordinates each, one after another), stacked d
/// rows per pose into `out`, through the model's plan evaluation (a spatial arm's error
/// frames once, the walk's buffers reused) and whitened as `pose_rows` whitens: the same
/// numbers, bit for bit. Returns d, or `None` when some pose's covariance is singular.
fn batch_factors<M: CalibrationModel + ?Sized>(
    model: &M,
    flat: &[f64],
    scales: &[f64],
    noise: Option<&ObservationNoise>,
    out: &mut DMatrix<f64>,
) -> Option<usize> {
    let plan = Plan::from_flat(model.dof(), flat.to_vec()).ok()?;
    let d = model.obs_dim();
    let zero = vec![0.0; scales.len()];
    let mut system = WhitenedSystem::new(plan.m() * d, scales.len());
    system.fill(model, &plan, &zero, None, noise).ok()?;
    *out = scale_columns(system.jacobian, scales);
    Some(d)
}

/// The exchange of a generic model for the criterion `value` (larger is better) of the
/// scaled information: `update` when `value` is (1/p)·log det or −(1/p)·tr M⁻¹ (that
/// rank-k update applies), and with each start first running the D exchange when
/// `warm_d`.
fn model_exchange_core<M: CalibrationModel + ?Sized>(
    model: &M,
    m: usize,
    noise: Option<&ObservationNoise>,
    options: &ExchangeOptions,
    value: &(dyn Fn(&DMatrix<f64>) -> f64 + Sync),
    update: Option<RankUpdate>,
    warm_d: bool,
) -> Result<(f64, Plan)> {
    let scales = model.layout().scales();
    let p = scales.len() as f64;
    let pose = |q: &[f64]| pose_factor(model, q, &scales, noise);
    let batch = |flat: &[f64], out: &mut DMatrix<f64>| batch_factors(model, flat, &scales, noise, out);
    let d_value = |mat: &DMatrix<f64>| criterion_value(Criterion::D, mat).unwrap_or(f64::NEG_INFINITY);
    let sample = |rng: &mut dyn RngCore| sample_allowed(model, rng);
    let allowed = |q: &[f64]| model.pose_allowed(q);
    let turns: Vec<bool> = (0..model.dof())
        .map(|j| model.joint_kind(j) == JointKind::Revolute)
        .collect();
    let levels: Vec<Option<Vec<f64>>> = (0..model.dof()).map(|j| model.levels(j).map(<[f64]>::to_vec)).collect();
    let pb = ExchangeProblem {
        joints: model.joints(),
        turns: turns.clone(),
        levels: levels.clone(),
        sample: &sample,
        allowed: &allowed,
        pose: &pose,
        poses: Some(&batch),
        value,
        update: update.map(|kind| (kind, p)),
        cancel: options.cancel,
        progress: options.progress,
    };
    let warm = ExchangeProblem {
        joints: model.joints(),
        turns,
        levels,
        sample: &sample,
        allowed: &allowed,
        pose: &pose,
        poses: Some(&batch),
        value: &d_value,
        update: Some((RankUpdate::LogDet, p)),
        cancel: options.cancel,
        progress: ProgressHook::default(),
    };
    let (v, rows) = exchange_core(
        &pb,
        warm_d.then_some(&warm),
        m,
        options.starts,
        options.sweeps,
        options.seed,
        7000,
    )
    .ok_or(if options.cancel.is_set() {
        Error::Cancelled
    } else {
        Error::Infeasible(Infeasibility::NoFeasiblePose)
    })?;
    Ok((v, Plan::from_rows(model.dof(), &rows)?))
}

/// Designs m poses for any [`CalibrationModel`] by coordinate exchange (module docs)
/// on the scaled information at the nominal parameters, whitened by `noise` when given.
pub fn exchange<M: CalibrationModel + ?Sized>(
    model: &M,
    m: usize,
    noise: Option<&ObservationNoise>,
    options: &ExchangeOptions,
) -> Result<ModelDesign> {
    options.validate()?;
    let criterion = options.criterion;
    let value = |mat: &DMatrix<f64>| {
        let v = criterion_value(criterion, mat);
        match criterion {
            Criterion::A => v.map_or(f64::NEG_INFINITY, |a| -a),
            _ => v.unwrap_or(f64::NEG_INFINITY),
        }
    };
    let update = match criterion {
        Criterion::D => Some(RankUpdate::LogDet),
        Criterion::A => Some(RankUpdate::InverseTrace),
        _ => None,
    };
    let warm_d = criterion != Criterion::D;
    let (value, plan) = model_exchange_core(model, m, noise, options, &value, update, warm_d)?;
    Ok(ModelDesign {
        plan,
        value: if criterion == Criterion::A { -value } else { value },
    })
}

/// Designs m poses that minimise the worst predicted error at the test poses (the
/// test-pose criterion): max_t tr(G_t·M_s⁻¹·G_tᵀ), with G_t = J(t)·S the scaled
/// Jacobian of test pose t (unwhitened: the error of the calibrated model's
/// prediction there) and M_s the scaled, whitened information of the plan. Each start
/// first runs the D exchange, then this criterion from its result, so a test-pose plan
/// is never worse at the test poses than the D plan of the same seed. `value` is the
/// worst predicted variance (length², per test pose, summed over its coordinates).
pub fn exchange_for_test_poses<M: CalibrationModel + ?Sized>(
    model: &M,
    m: usize,
    noise: Option<&ObservationNoise>,
    test_poses: &Plan,
    options: &ExchangeOptions,
) -> Result<ModelDesign> {
    ExchangeOptions {
        criterion: Criterion::D,
        ..*options
    }
    .validate()?;
    let scales = model.layout().scales();
    let zero = vec![0.0; scales.len()];
    let tests: Vec<DMatrix<f64>> = test_poses
        .poses()
        .map(|q| {
            let mut j = DMatrix::zeros(model.obs_dim(), scales.len());
            model.param_jacobian(q, &zero, j.as_view_mut());
            scale_columns(j, &scales)
        })
        .collect();
    let worst = |mat: &DMatrix<f64>| -> f64 {
        let Some(chol) = mat.clone().cholesky() else {
            return f64::NEG_INFINITY;
        };
        let l = chol.l();
        -tests
            .iter()
            .map(|g| {
                l.solve_lower_triangular(&g.transpose())
                    .map_or(f64::INFINITY, |u| u.norm_squared())
            })
            .fold(0.0, f64::max)
    };
    let (value, plan) = model_exchange_core(model, m, noise, options, &worst, None, true)?;
    Ok(ModelDesign { plan, value: -value })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// A batch of poses through the plan evaluation gives each pose's own factor bit for
    /// bit, under a uniform noise (rows scaled) and under encoder noise (each pose's
    /// covariance factored), on a planar arm with a base offset.
    #[test]
    fn a_batch_of_poses_has_each_poses_own_factor() {
        use crate::model::planar::arm::{PlanarArm, PlanarArmSpec};
        let arm = PlanarArm::new(PlanarArmSpec {
            lengths: vec![260.0, 180.0, 120.0],
            base_offset: true,
            ..PlanarArmSpec::default()
        })
        .unwrap();
        let scales = arm.scales();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let flat: Vec<f64> = (0..3 * 7).map(|_| rng.random_range(-3.0f64..3.0)).collect();
        let uniform = ObservationNoise::isotropic(0.1, arm.obs_dim(), 3);
        let mut encoders = uniform.clone();
        encoders.joint_sigma = vec![1e-3, 2e-3, 5e-4];
        for noise in [None, Some(&uniform), Some(&encoders)] {
            let mut out = DMatrix::zeros(0, 0);
            let d = batch_factors(&arm, &flat, &scales, noise, &mut out).unwrap();
            assert_eq!(out.nrows(), 7 * d);
            for (i, q) in flat.chunks_exact(3).enumerate() {
                let one = pose_factor(&arm, q, &scales, noise).unwrap();
                assert_eq!(out.rows(i * d, d).into_owned(), one, "pose {i}");
            }
        }
    }

    /// The rank-k update of the log-determinant equals a factorisation of M + FᵀF, for
    /// k = 1, 2 and 3 (planar points, spatial points) on random positive definite M.
    #[test]
    fn rank_k_log_det_update_matches_recomputation() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for (p, k) in [(6, 1), (8, 2), (12, 3), (30, 6)] {
            let a = DMatrix::from_fn(p + 3, p, |_, _| rng.random_range(-1.0f64..1.0));
            let m = a.transpose() * &a;
            let f = DMatrix::from_fn(k, p, |_, _| rng.random_range(-2.0f64..2.0));
            let c = m.clone().cholesky().unwrap();
            let ld: f64 = c.l_dirty().diagonal().iter().map(|v: &f64| 2.0 * v.ln()).sum();
            // Three candidates of one coordinate together.
            let g = DMatrix::from_fn(k, p, |_, _| rng.random_range(-2.0f64..2.0));
            let stacked = DMatrix::from_fn(3 * k, p, |r, c| if r / k == 1 { g[(r % k, c)] } else { f[(r % k, c)] });
            let updated = log_det_updates(ld, &c.inverse(), &stacked, k);
            assert_eq!(updated.len(), 3);
            for (x, updated) in [&f, &g, &f].into_iter().zip(updated) {
                let direct = criterion_value(Criterion::D, &(&m + x.transpose() * x)).unwrap() * p as f64;
                assert!(
                    (updated - direct).abs() < 1e-10 * direct.abs().max(1.0),
                    "p={p} k={k}: {updated} vs {direct}"
                );
            }
        }
    }

    /// The Woodbury update of tr M⁻¹ (the A criterion) equals a factorisation of
    /// M + FᵀF, for k = 1, 2, 3 and 6 on random positive definite M, three candidates
    /// stacked; and the A exchange that uses it ends with the value of its own plan.
    #[test]
    fn rank_k_inverse_trace_update_matches_recomputation() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        for (p, k) in [(6, 1), (8, 2), (12, 3), (30, 6)] {
            let a = DMatrix::from_fn(p + 3, p, |_, _| rng.random_range(-1.0f64..1.0));
            let m = a.transpose() * &a;
            let f = DMatrix::from_fn(k, p, |_, _| rng.random_range(-2.0f64..2.0));
            let g = DMatrix::from_fn(k, p, |_, _| rng.random_range(-2.0f64..2.0));
            let inverse = m.clone().cholesky().unwrap().inverse();
            let stacked = DMatrix::from_fn(3 * k, p, |r, c| if r / k == 1 { g[(r % k, c)] } else { f[(r % k, c)] });
            let updated = inverse_trace_updates(inverse.trace(), &inverse, &stacked, k);
            assert_eq!(updated.len(), 3);
            for (x, updated) in [&f, &g, &f].into_iter().zip(updated) {
                let direct = -criterion_value(Criterion::A, &(&m + x.transpose() * x)).unwrap() * p as f64;
                assert!(
                    (updated - direct).abs() < 1e-10 * direct.abs(),
                    "p={p} k={k}: {updated} vs {direct}"
                );
            }
        }
        use crate::model::planar::arm::{PlanarArm, PlanarArmSpec};
        let arm = PlanarArm::new(PlanarArmSpec {
            lengths: vec![260.0, 180.0, 120.0],
            ..PlanarArmSpec::default()
        })
        .unwrap();
        let options = ExchangeOptions {
            criterion: Criterion::A,
            starts: 2,
            sweeps: 4,
            ..ExchangeOptions::default()
        };
        let design = exchange(&arm, 8, None, &options).unwrap();
        let scales = arm.layout().scales();
        let info = design
            .plan
            .poses()
            .map(|q| pose_factor(&arm, q, &scales, None).unwrap())
            .fold(DMatrix::zeros(scales.len(), scales.len()), |acc, f| {
                acc + f.transpose() * f
            });
        let direct = criterion_value(Criterion::A, &info).unwrap();
        assert!(
            (design.value - direct).abs() < 1e-10 * direct,
            "{} vs {direct}",
            design.value
        );
    }
}
