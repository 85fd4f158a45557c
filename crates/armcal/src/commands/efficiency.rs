//! The D-efficiency of a plan and its bound, one definition for `plan` and `evaluate`
//! (docs/theory.md §7): d_efficiency = (det M(plan)/(mᵖ·det M_ref))^{1/p} with M the
//! information of the identified parameters, scaled by the layout's scales, and M_ref
//! a reference design's information per pose:
//!
//! - a planar arm: the Hadamard bound, M_ref = I per complex parameter (NOTES §3 of the
//!   paper): (det G/mⁿ)^{1/n}, attained without limits;
//! - any other arm: the D-optimal approximate design over a pool, found by the
//!   randomized exchange ([`crate::design::pool`]). The pool is the `--candidates` one (the bound is then
//!   certified by the Kiefer–Wolfowitz equivalence theorem), else 1000 seeded random
//!   poses of the joint box joined with the plan's own, at most 1000 of them
//!   ([`REFERENCE_POOL`] evenly spaced ones of a larger plan; the bound is then estimated:
//!   the box is not a finite design space).
//!
//! The reference depends only on the robot file, the design space, the pool and the
//! seed, which `plan` and `evaluate` share, so the plan that `plan` wrote gets the same
//! `d_efficiency` from `evaluate`.
//!
//! A box's reference is found in two stages, always the same: the design over the random
//! pool alone, to a tenth of the tolerance, then that design, mixed with the plan's
//! poses by the best uniform share, continued over the pool and the plan to the
//! tolerance. The first stage depends on the robot alone; the second on the robot and
//! the plan; a `--candidates` pool's design on the robot and the pool. A
//! [`crate::design::ReferenceStore`] (`DesignHooks::store`) may keep each of them
//! between calls, by a key hashed from its candidates' factors bit for bit, so that
//! `evaluate` of the plan `plan` wrote reads its reference rather than recomputing it.
//! A kept design (the second stage's, a pool's) is always taken through one more
//! iteration from its weights, whether they were just computed or read: that iteration
//! recomputes the information, log det and every candidate's variance (the certificate)
//! from the weights, so with or without the store the numbers are the same to the bit
//! (docs/theory.md §7).

use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::DMatrix;

use super::identified::{factors, plan_log_det_of, random_pool};
use crate::design::options::DesignHooks;
use crate::design::pool::{
    approximate_design, approximate_design_from, approximate_design_with, ApproximateDesign, PoolOptions,
};
use crate::error::{Error, Result};
use crate::information::Information;
use crate::model::calibration_model::CalibrationModel;
use crate::model::observation_noise::ObservationNoise;
use crate::model::plan::Plan;
use crate::model::robot::Robot;

/// How sure an efficiency bound is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BoundKind {
    /// Proven: the branch-and-bound certificate of a planar arm, or the equivalence
    /// theorem over a finite pool.
    Certified,
    /// Against the optimum over a random pool of the joint box.
    Estimated,
}

impl BoundKind {
    /// "certified" or "estimated", as the documents say.
    pub fn name(self) -> &'static str {
        match self {
            BoundKind::Certified => "certified",
            BoundKind::Estimated => "estimated",
        }
    }
}

/// A plan's D-efficiency and its lower bound against the best plan (module docs).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Efficiency {
    /// (det M(plan)/(mᵖ·det M_ref))^{1/p}.
    pub d_efficiency: Option<f64>,
    /// A lower bound on the D-efficiency against the best design of the space.
    pub bound: Option<f64>,
    /// How sure the bound is.
    pub kind: Option<BoundKind>,
    /// The approximate design behind a pool reference.
    pub approximate: Option<ApproximateDesign>,
}

/// The random poses of a box reference, and the most of the plan's own poses joined
/// to them.
pub const REFERENCE_POOL: usize = 1000;

/// The plan's poses joined to a box reference's random pool: all of them, or for a plan
/// of more than [`REFERENCE_POOL`] poses that many evenly spaced ones (pose ⌊k·m/K⌋ for
/// k < K), so that the reference of a plan of a million poses costs what that of a
/// thousand does.
fn plan_sample(plan: &Plan) -> Vec<f64> {
    let (m, n) = (plan.m(), plan.n());
    if m <= REFERENCE_POOL {
        return plan.as_flat().to_vec();
    }
    let mut flat = Vec::with_capacity(REFERENCE_POOL * n);
    for k in 0..REFERENCE_POOL {
        flat.extend_from_slice(plan.pose(k * m / REFERENCE_POOL));
    }
    flat
}

/// log det Σ FᵢᵀFᵢ over the plan's poses (F the scaled, whitened factors), one pose at a time so
/// that memory does not grow with m; the same sums in the same order.
/// Stopped with [`Error::Cancelled`] once `cancel` is set.
fn plan_log_det_streamed<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    noise: &ObservationNoise,
    cancel: &AtomicBool,
) -> Result<Option<f64>> {
    let p = model.param_count();
    let n = plan.n();
    let mut info: Option<DMatrix<f64>> = None;
    for start in (0..plan.m()).step_by(4096) {
        if cancel.load(Ordering::Relaxed) {
            return Err(Error::Cancelled);
        }
        let end = (start + 4096).min(plan.m());
        let chunk = Plan::from_flat(n, plan.as_flat()[start * n..end * n].to_vec())?;
        for f in factors(model, &chunk, noise).into_iter().flatten() {
            let a = info.take().unwrap_or_else(|| DMatrix::zeros(p, p));
            info = Some(a + f.transpose() * f);
        }
    }
    Ok(info.and_then(|m| plan_log_det_of(&m)))
}

/// The efficiency of `plan` on `model` (the identified set) under `noise` against the
/// approximate design over `pool` (module docs; `known` when the caller has it
/// already), or over the seeded random pool of the box joined with the plan when
/// `pool` is `None`; `None` values when the plan or the pool does not identify the set.
pub(crate) fn pool_efficiency<M: CalibrationModel + ?Sized>(
    model: &M,
    noise: &ObservationNoise,
    plan: &Plan,
    pool: Option<&Plan>,
    seed: u64,
    known: Option<ApproximateDesign>,
    hooks: &DesignHooks,
) -> Result<Efficiency> {
    let never = AtomicBool::new(false);
    let cancel = hooks.cancel.unwrap_or(&never);
    let p = model.param_count();
    let options = PoolOptions::default();
    let (approximate, kind) = match pool {
        Some(_) if known.is_some() => (known, BoundKind::Certified),
        Some(pool) => {
            let f: Vec<DMatrix<f64>> = factors(model, pool, noise)
                .into_iter()
                .map(|f| f.unwrap_or_else(|| DMatrix::zeros(model.obs_dim(), p)))
                .collect();
            (kept_design(&f, &options, hooks, |_| Ok(None))?, BoundKind::Certified)
        }
        None => {
            let random = random_pool(model, REFERENCE_POOL, seed)?;
            let mut f: Vec<DMatrix<f64>> = factors(model, &random, noise).into_iter().flatten().collect();
            let pooled = f.len();
            let sample = Plan::from_flat(model.dof(), plan_sample(plan))?;
            f.extend(factors(model, &sample, noise).into_iter().flatten());
            let second = kept_design(&f, &options, hooks, |f| {
                // The first stage to a tenth of the tolerance: kept in the store, it
                // leaves the second a few iterations (on the UR5, 257 then 4 instead
                // of 31 then 14).
                let tight = PoolOptions {
                    tolerance: options.tolerance / 10.0,
                    ..options
                };
                Ok(Some(match pool_design(&f[..pooled], &tight, hooks)? {
                    Some(w) => mixed_start(f, w),
                    None => vec![1.0; f.len()],
                }))
            })?;
            (second, BoundKind::Estimated)
        }
    };
    let per_pose = |ld: f64| ld - p as f64 * (plan.m() as f64).ln();
    Ok(
        match (plan_log_det_streamed(model, plan, noise, cancel)?, &approximate) {
            (Some(ld), Some(a)) => Efficiency {
                d_efficiency: Some(((per_pose(ld) - a.log_det) / p as f64).exp()),
                bound: Some(((per_pose(ld) - a.log_det_bound(p)) / p as f64).exp()),
                kind: Some(kind),
                approximate,
            },
            _ => Efficiency::default(),
        },
    )
}

/// The second stage's start (module docs): the pool's design w (the first `w.len()`
/// factors) mixed with uniform weights on the plan's poses (the rest),
/// (1 − β)·w ⊕ β·u, with β maximizing log det((1 − β)·M(w) + β·M(u)) — a concave
/// function of β, maximized by golden-section search to 10⁻⁶. A plan that adds nothing
/// gets β = 0.
fn mixed_start(factors: &[DMatrix<f64>], w: Vec<f64>) -> Vec<f64> {
    let (pooled, n) = (w.len(), factors.len());
    let Some(p) = factors.first().map(|f| f.ncols()) else {
        return w;
    };
    let information = |range: std::ops::Range<usize>, weight: &dyn Fn(usize) -> f64| {
        let mut m = DMatrix::zeros(p, p);
        for c in range {
            // The pool's design has a small support: the rest adds nothing.
            let w = weight(c);
            if w > 0.0 {
                m += factors[c].tr_mul(&factors[c]) * w;
            }
        }
        m
    };
    let extra = n - pooled;
    if extra == 0 {
        return w;
    }
    let a = information(0..pooled, &|c| w[c]);
    let b = information(pooled..n, &|_| 1.0 / extra as f64);
    let value = |beta: f64| crate::linalg::log_det_spd(&(&a * (1.0 - beta) + &b * beta)).unwrap_or(f64::NEG_INFINITY);
    let golden = (5f64.sqrt() - 1.0) / 2.0;
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    let (mut x1, mut x2) = (hi - golden * (hi - lo), lo + golden * (hi - lo));
    let (mut f1, mut f2) = (value(x1), value(x2));
    while hi - lo > 1e-6 {
        if f1 < f2 {
            lo = x1;
            (x1, f1) = (x2, f2);
            x2 = lo + golden * (hi - lo);
            f2 = value(x2);
        } else {
            hi = x2;
            (x2, f2) = (x1, f1);
            x1 = hi - golden * (hi - lo);
            f1 = value(x1);
        }
    }
    let mut beta = 0.5 * (lo + hi);
    if value(beta) < value(0.0) {
        beta = 0.0;
    }
    let mut out: Vec<f64> = w.iter().map(|v| v * (1.0 - beta)).collect();
    out.resize(n, beta / extra as f64);
    out
}

/// The version of the reference design's algorithm, in the store's keys: a change to
/// `design::pool`'s approximate design must change it.
const REFERENCE_VERSION: u64 = 2;

/// The store's key of the approximate design over `factors` under `options`: two
/// SipHash digests of the factors' shapes and bits, the options and
/// [`REFERENCE_VERSION`].
fn reference_key(factors: &[DMatrix<f64>], options: &PoolOptions) -> u128 {
    use std::hash::{Hash, Hasher};
    let mut digests = [0x6172_6d63_616c_u64, 0x7265_6665_7265].map(|salt| {
        let mut h = std::hash::DefaultHasher::new();
        (salt, REFERENCE_VERSION, env!("CARGO_PKG_VERSION")).hash(&mut h);
        (options.tolerance.to_bits(), options.max_iterations, factors.len()).hash(&mut h);
        h
    });
    // Each factor's bits in one write to each digest (a write per number took 6 % of
    // `evaluate`).
    let mut bytes = Vec::new();
    for f in factors {
        bytes.clear();
        for v in f.as_slice() {
            bytes.extend_from_slice(&v.to_bits().to_le_bytes());
        }
        for h in &mut digests {
            (f.nrows(), f.ncols()).hash(h);
            h.write(&bytes);
        }
    }
    let [a, b] = digests.map(|h| h.finish());
    (u128::from(a) << 64) | u128::from(b)
}

/// The weights of the approximate design over the random pool's `factors` (the first
/// stage of a box's reference, module docs): from the hooks' store when it has them,
/// else computed (and stored). `None` when the pool does not identify the set.
fn pool_design(factors: &[DMatrix<f64>], options: &PoolOptions, hooks: &DesignHooks) -> Result<Option<Vec<f64>>> {
    let Some(store) = hooks.store else {
        return Ok(approximate_design_with(factors, options, hooks)?.map(|d| d.weights));
    };
    let key = reference_key(factors, options);
    if let Some(w) = store.load(key).filter(|w| w.len() == factors.len()) {
        return Ok(Some(w));
    }
    let design = approximate_design_with(factors, options, hooks)?;
    if let Some(d) = &design {
        store.save(key, &d.weights);
    }
    Ok(design.map(|d| d.weights))
}

/// The approximate design over `factors` under `options` (module docs), its weights
/// kept in the hooks' store: read from it when it has them, else found from the
/// weights `start` gives (`None`: uniform ones) and kept. Either way the design
/// returned is one more iteration from those weights (and is therefore the same to the
/// bit with or without the store, and whether or not it held them). `None` when the
/// factors do not identify the set.
pub(crate) fn kept_design(
    factors: &[DMatrix<f64>],
    options: &PoolOptions,
    hooks: &DesignHooks,
    start: impl FnOnce(&[DMatrix<f64>]) -> Result<Option<Vec<f64>>>,
) -> Result<Option<ApproximateDesign>> {
    let key = hooks.store.map(|_| reference_key(factors, options));
    let kept = hooks
        .store
        .zip(key)
        .and_then(|(store, key)| store.load(key))
        .filter(|w| w.len() == factors.len());
    let weights = match kept {
        Some(w) => w,
        None => {
            let start = start(factors)?;
            let Some(design) = approximate_design_from(factors, start.as_deref(), options, hooks)? else {
                return Ok(None);
            };
            if let Some((store, key)) = hooks.store.zip(key) {
                store.save(key, &design.weights);
            }
            design.weights
        }
    };
    // The last iteration reports no progress: the design's own run already reached 1.
    let quiet = DesignHooks {
        progress: None,
        ..*hooks
    };
    approximate_design_from(factors, Some(&weights), options, &quiet)
}

/// The Hadamard-relative D-efficiency (det G/mⁿ)^{1/n} of a planar arm's plan.
pub(crate) fn planar_efficiency(robot: &Robot, plan: &Plan) -> Option<f64> {
    robot.planar().map(|arm| Information::new(arm, plan).d_efficiency())
}

/// What a robot's D-efficiency is measured against (module docs), in words.
pub fn reference_name(robot: &Robot, pool: bool) -> &'static str {
    match (robot.planar().is_some(), pool) {
        (true, _) => "the Hadamard bound",
        (false, true) => "the best approximate design over the pool",
        (false, false) => "the best approximate design over the joint box",
    }
}

/// The covariance per pose of the identified parameters under the D-optimal
/// approximate design over the joint box (module docs): S·M*⁻¹·S with M* the design's
/// information of the scaled, whitened factors and S the layout's scales, so that a
/// plan of m poses at that design has the covariance S·M*⁻¹·S/m (at the σ of `noise`).
/// `None` when the random pool does not identify the set. The design is D-optimal to
/// `tolerance` (max_c d(c, w) ≤ p·(1 + tolerance), [`PoolOptions::tolerance`]).
pub(crate) fn optimal_covariance<M: CalibrationModel + ?Sized>(
    model: &M,
    noise: &ObservationNoise,
    seed: u64,
    tolerance: f64,
) -> Result<Option<DMatrix<f64>>> {
    let p = model.param_count();
    let random = random_pool(model, REFERENCE_POOL, seed)?;
    let f: Vec<DMatrix<f64>> = factors(model, &random, noise).into_iter().flatten().collect();
    let options = PoolOptions {
        tolerance,
        ..PoolOptions::default()
    };
    let Some(a) = approximate_design(&f, &options)? else {
        return Ok(None);
    };
    let m = f
        .iter()
        .zip(&a.weights)
        .fold(DMatrix::zeros(p, p), |acc, (f, w)| acc + f.transpose() * f * *w);
    let Some(inv) = m.cholesky().map(|c| c.inverse()) else {
        return Ok(None);
    };
    let s = model.scales();
    Ok(Some(DMatrix::from_fn(p, p, |i, j| s[i] * inv[(i, j)] * s[j])))
}
