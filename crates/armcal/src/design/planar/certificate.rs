//! The certificate of efficiency (docs/theory.md §4): for the approximate design ξ_a of
//! a multiplicative algorithm, det G(ξ*) ≤ det G(ξ_a)·(max_x d(x, ξ_a)/p)^p with
//! d(x, ξ) = e_x G(ξ)⁻¹ e_xᴴ; the maximum is bounded rigorously by branch and bound over
//! the joint box with a second-order Taylor margin.

use std::f64::consts::PI;
use std::sync::atomic::{AtomicBool, Ordering as AtomicOrdering};

use nalgebra::DMatrix;
use num_complex::Complex64;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::design::options::*;
use crate::error::{Error, Result};
use crate::information::planar::criteria::{log_det, quad};
use crate::information::{design_row, Information};
use crate::model::plan::Plan;
use crate::model::planar::arm::PlanarArm;
use crate::model::planar::feasible::Feasible;
use crate::model::planar::trig_bound::{self, Budget, TrigForm};

/// True when the pose is feasible for the certificate: within the limits and the
/// region, q_1 free to turn into the region when there is no base offset.
pub(super) fn pose_feasible(arm: &PlanarArm, feas: &Feasible, q: &[f64]) -> bool {
    if arm.base_offset() {
        feas.contains(q)
    } else {
        feas.relative_feasible(q)
    }
}

/// The joints that change d(x, ξ) = e_x H e_xᴴ: 2..n without a base offset (q_1 only
/// rotates every column by the same phase), 1..n with one.
pub(super) fn relevant_joints(arm: &PlanarArm) -> Vec<usize> {
    let first = usize::from(!arm.base_offset());
    (first..arm.n()).collect()
}

/// The work a certificate may do, in units of p_c² complex multiply-adds (one row of
/// the multiplicative algorithm, or one branch-and-bound cell per variable joint).
///
/// The default floor certifies a 4-link arm completely (about 0.2 s on a 2-core
/// machine); for larger arms the budget is 20 times the design's own work, so that the
/// certificate costs at most about 20× the design and reports the bound reached.
pub const CERTIFICATE_FLOOR_WORK: f64 = 2.0e9;

/// How a certificate is computed: its seed, its work budget, and its interruption.
#[derive(Clone, Copy)]
pub struct CertifyOptions<'a> {
    /// Seed of the random candidate poses.
    pub seed: u64,
    /// Work budget, in the units of [`CERTIFICATE_FLOOR_WORK`].
    pub work: f64,
    /// Polled during the computation; when set, [`certify_with`] returns
    /// [`Error::Cancelled`].
    pub cancel: Option<&'a AtomicBool>,
    /// Called with the fraction of the budget used so far (0..=1).
    pub progress: Option<&'a (dyn Fn(f64) + Sync)>,
}

impl CertifyOptions<'_> {
    /// The default budget for `seed`, not interruptible.
    pub fn new(seed: u64) -> CertifyOptions<'static> {
        CertifyOptions {
            seed,
            work: CERTIFICATE_FLOOR_WORK,
            cancel: None,
            progress: None,
        }
    }

    fn cancelled(&self) -> bool {
        self.cancel.is_some_and(|c| c.load(AtomicOrdering::Relaxed))
    }
}

/// Tracks the work a certificate has done against its budget.
pub(super) struct Meter<'a> {
    opts: &'a CertifyOptions<'a>,
    used: f64,
    /// True once the budget cut a phase short.
    truncated: bool,
}

impl Meter<'_> {
    fn add(&mut self, units: f64) -> Result<()> {
        self.used += units;
        if let Some(p) = self.opts.progress {
            p((self.used / self.opts.work).min(1.0));
        }
        if self.opts.cancelled() {
            return Err(Error::Cancelled);
        }
        Ok(())
    }
    fn left(&self) -> f64 {
        (self.opts.work - self.used).max(0.0)
    }
}

/// The approximate D-optimal design on a candidate set by the multiplicative algorithm
/// w_i ← w_i·d_i/p, for at most `iters` iterations or `work` units, or until
/// max_i d_i ≤ p·(1 + `stop`) (the equivalence theorem's optimality); returns the
/// weights and G(ξ) = Σ w_i e_iᴴe_i. Any weights give a valid certificate; more
/// iterations give a tighter one.
pub(super) fn multiplicative(
    rows: &[Vec<Complex64>],
    iters: usize,
    work: f64,
    stop: f64,
    meter: &mut Meter,
) -> Result<(Vec<f64>, DMatrix<Complex64>)> {
    let pc = rows[0].len();
    let nrows = rows.len();
    let per_iter = 2.0 * (nrows * pc * pc) as f64;
    let affordable = (work / per_iter).floor().max(1.0) as usize;
    if affordable < iters {
        meter.truncated = true;
    }
    let iters = iters.min(affordable);
    let mut w = vec![1.0 / nrows as f64; nrows];
    let accumulate = |w: &[f64]| {
        let mut g = DMatrix::<Complex64>::zeros(pc, pc);
        for (r, &wi) in rows.iter().zip(w) {
            if wi < 1e-14 {
                continue;
            }
            for j in 0..pc {
                for k in 0..pc {
                    g[(j, k)] += r[j].conj() * r[k] * wi;
                }
            }
        }
        g
    };
    for it in 0..iters {
        let g = accumulate(&w);
        let Some(ch) = g.cholesky() else { break };
        let h = ch.inverse();
        let mut maxd: f64 = 0.0;
        for (r, wi) in rows.iter().zip(w.iter_mut()) {
            let d = quad(&h, r);
            maxd = maxd.max(d);
            *wi *= d / pc as f64;
        }
        let s: f64 = w.iter().sum();
        for wi in w.iter_mut() {
            *wi /= s;
        }
        if it % 16 == 15 || it + 1 == iters {
            meter.add((it % 16 + 1) as f64 * per_iter)?;
        }
        if maxd <= pc as f64 * (1.0 + stop) {
            break;
        }
    }
    let g = accumulate(&w);
    Ok((w, g))
}

/// The candidate poses of the approximate design: the plan's poses, a grid over the
/// relevant joints (at most about 2000 points), and random feasible poses.
pub(super) fn certificate_candidates(arm: &PlanarArm, plan: &Plan, seed: u64) -> Vec<Vec<f64>> {
    let feas = Feasible::new(arm);
    let dims = relevant_joints(arm);
    let mut poses: Vec<Vec<f64>> = plan.poses().map(|q| q.to_vec()).collect();
    let levels: usize = match dims.len() {
        0 => 1,
        1 => 61,
        2 => 15,
        3 => 7,
        4 => 5,
        5..=6 => 3,
        // 3^d grows past the candidates the multiplicative algorithm can weigh:
        // random poses cover higher dimensions better than a grid of corners.
        _ => 0,
    };
    if levels > 0 {
        let total = levels.pow(dims.len() as u32);
        for idx in 0..total {
            let mut q = vec![0.0; arm.n()];
            let mut rem = idx;
            for &j in &dims {
                let l = arm.limits()[j];
                let i = rem % levels;
                rem /= levels;
                let (lo, hi) = if l.is_full() {
                    (-PI, PI * (1.0 - 2.0 / levels as f64))
                } else {
                    (l.min, l.max)
                };
                q[j] = if levels == 1 {
                    0.0
                } else {
                    lo + (hi - lo) * i as f64 / (levels - 1) as f64
                };
            }
            // Under a region only feasible grid points are candidates: the approximate
            // design must be one the measuring device can see.
            if arm.region().is_none() || pose_feasible(arm, &feas, &q) {
                poses.push(q);
            }
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xce27);
    for _ in 0..1500 {
        if let Some(q) = feas.sample(&mut rng, 1000) {
            poses.push(q);
        }
    }
    poses
}

/// Certifies a plan's D-efficiency against the best plan of the same size under the
/// arm's joint limits, with the default budget ([`certify_with`]).
pub fn certify(arm: &PlanarArm, plan: &Plan, seed: u64) -> Certificate {
    match certify_with(arm, plan, &CertifyOptions::new(seed)) {
        Ok(c) => c,
        // Not interruptible: the only error is cancellation.
        Err(_) => unreachable!("a certificate without a cancel flag cannot be cancelled"),
    }
}

/// Certifies a plan's D-efficiency against the best plan of the same size under the
/// arm's joint limits (module documentation), within the work budget of `opts`. The
/// region is not used in the bound on max d, which makes the bound valid (the joint
/// box contains the feasible set) but conservative when the region cuts off the
/// optimum. When the budget runs out the bound reached so far is reported (it is
/// valid, only looser) and [`Certificate::complete`] is false.
pub fn certify_with(arm: &PlanarArm, plan: &Plan, opts: &CertifyOptions) -> Result<Certificate> {
    let info = Information::new(arm, plan);
    let pc = arm.complex_params();
    let m = plan.m() as f64;
    let eff = info.d_efficiency();
    if eff >= 1.0 - 1e-12 {
        return Ok(Certificate {
            lower_bound: 1.0,
            max_variance_bound: pc as f64,
            approximate_efficiency: 1.0,
            support: plan.m(),
            cells: 0,
            hadamard: true,
            best_possible: 1.0,
            complete: true,
        });
    }
    let feas = Feasible::new(arm);
    let mut meter = Meter {
        opts,
        used: 0.0,
        truncated: false,
    };
    let dims = relevant_joints(arm);
    let d = dims.len().max(1) as f64;
    let mut poses = certificate_candidates(arm, plan, opts.seed);
    let to_row = |q: &[f64]| {
        let mut r = vec![Complex64::new(0.0, 0.0); pc];
        design_row(arm, q, &mut r);
        r
    };
    let mut rows: Vec<Vec<Complex64>> = poses.iter().map(|q| to_row(q)).collect();
    // 60% of the budget for the approximate design (four rounds), the rest for the bound.
    let round_work = 0.15 * opts.work;
    // The weights need converge only about as far as the bound on max d is resolved:
    // 1e-7 without a region; 3e-4 under one, where the bound is resolved to 1e-2·p
    // (the box bound, at 1e-5·p, then still certifies a 4-link arm at ±60° to 0.997).
    let stop = if arm.region().is_some() { 3e-4 } else { 1e-7 };
    let (mut w, mut g) = multiplicative(&rows, 3000, round_work, stop, &mut meter)?;
    // Refine: move the heaviest support points by local ascent of d(x, ξ) and re-weight.
    for _round in 0..3 {
        let Some(h) = g.clone().cholesky().map(|c| c.inverse()) else {
            break;
        };
        let var = TrigForm::new(&h, arm.n(), arm.base_offset(), dims.clone());
        let mut order: Vec<usize> = (0..rows.len()).collect();
        order.sort_by(|&a, &b| w[b].total_cmp(&w[a]));
        let mut extra = Vec::new();
        for &i in order.iter().take(24) {
            let mut x: Vec<f64> = dims.iter().map(|&j| poses[i][j]).collect();
            let mut step = 0.05;
            let mut evals = 0usize;
            for _ in 0..200 {
                let (v, gr) = var.value_grad(&x);
                let mut y = x.clone();
                for (a, &j) in dims.iter().enumerate() {
                    let l = arm.limits()[j];
                    y[a] += step * gr[a].signum() * gr[a].abs().min(1.0);
                    if !l.is_full() {
                        y[a] = y[a].clamp(l.min, l.max);
                    }
                }
                evals += 2;
                let mut qy = poses[i].clone();
                for (a, &j) in dims.iter().enumerate() {
                    qy[j] = y[a];
                }
                if var.value_grad(&y).0 > v && (arm.region().is_none() || pose_feasible(arm, &feas, &qy)) {
                    x = y;
                } else {
                    step *= 0.5;
                    if step < 1e-9 {
                        break;
                    }
                }
            }
            meter.add(evals as f64 * (pc * pc) as f64 * d)?;
            let mut q = poses[i].clone();
            for (a, &j) in dims.iter().enumerate() {
                q[j] = x[a];
            }
            extra.push(q);
        }
        for q in extra {
            rows.push(to_row(&q));
            poses.push(q);
        }
        let budget = round_work.min(meter.left() - 0.4 * opts.work).max(0.0);
        if budget <= 0.0 {
            meter.truncated = true;
            break;
        }
        let r = multiplicative(&rows, 3000, budget, stop, &mut meter)?;
        w = r.0;
        g = r.1;
    }
    let Some(h) = g.clone().cholesky().map(|c| c.inverse()) else {
        return Ok(Certificate {
            lower_bound: eff,
            max_variance_bound: f64::INFINITY,
            approximate_efficiency: 0.0,
            support: 0,
            cells: 0,
            hadamard: true,
            best_possible: 1.0,
            complete: false,
        });
    };
    // Under a region the branch and bound also splits joint 1 (which does not change
    // d without a base offset, but moves the end-effector), so that feasibility is
    // tested on the actual tip.
    let box_dims = dims.clone();
    let dims: Vec<usize> = if arm.region().is_some() {
        (0..arm.n()).collect()
    } else {
        dims
    };
    let d = dims.len().max(1) as f64;
    let form = TrigForm::new(&h, arm.n(), arm.base_offset(), dims.clone());
    let box_ranges = trig_bound::ranges(arm.limits(), &dims);
    let per_cell = (pc * pc) as f64 * d;
    let max_cells = ((meter.left() / per_cell) as usize).clamp(1000, 4_000_000);
    let used_before = meter.used;
    let progress = |cells: usize| {
        if let Some(p) = opts.progress {
            p(((used_before + cells as f64 * per_cell) / opts.work).min(1.0));
        }
    };
    let budget = Budget {
        max_cells,
        cancel: opts.cancel,
        progress: Some(&progress),
    };
    // Under a region the bound is over the feasible set: cells whose end-effector
    // enclosure misses the region are dropped (reach::cell_meets_region).
    let nominal = crate::model::planar::reach::LinkVectors::new(arm, None);
    let full_pose = |x: &[f64]| {
        let mut q = vec![0.0; arm.n()];
        for (a, &j) in dims.iter().enumerate() {
            q[j] = x[a];
        }
        q
    };
    let may_contain = |c: &[f64], h: &[f64]| {
        arm.region().is_none_or(|r| {
            crate::model::planar::reach::cell_meets_region(&nominal, r, Some(arm.limits()[0]), &dims, c, h)
        })
    };
    let contains = |x: &[f64]| feas.contains(&full_pose(x));
    let eval = |x: &[f64]| {
        arm.region().map_or_else(Vec::new, |r| {
            crate::model::planar::reach::region_constraints(&nominal, r, &dims, x)
        })
    };
    let filter = trig_bound::CellFilter {
        may_contain: &may_contain,
        contains: &contains,
        constraints: Some(trig_bound::Constraints {
            eval: &eval,
            hess: crate::model::planar::reach::region_constraint_hessian(&nominal, &dims),
        }),
    };
    let filter = arm.region().is_some().then_some(&filter);
    // Under a region d(x, ξ_a) stays within a fraction of a percent of p over much of
    // the feasible set, which cells must then cover: a tolerance of 1e-2·p (at most 1%
    // of the bound) keeps the certificate well under a second.
    let tol = if filter.is_some() { 1e-2 } else { 1e-5 } * pc as f64;
    // The candidates are feasible poses: d at them is attained, which starts the
    // search's best value where a small feasible set has few feasible cell centres.
    let attained = rows.iter().map(|r| quad(&h, r)).fold(f64::NEG_INFINITY, f64::max);
    // Under a region, the bound over the whole joint box is valid too (it contains the
    // feasible set) and, resolved to 1e-5·p, is sometimes the tighter of the two: the
    // smaller is kept.
    let over_box = match filter {
        Some(_) => {
            let box_form = TrigForm::new(&h, arm.n(), arm.base_offset(), box_dims.clone());
            let box_budget = Budget {
                max_cells: max_cells.min(400_000),
                ..budget
            };
            let r = trig_bound::ranges(arm.limits(), &box_dims);
            let b = trig_bound::max_bound_capped(
                &box_form,
                &r,
                1e-5 * pc as f64,
                f64::INFINITY,
                &box_budget,
                None,
                attained,
            );
            if b.cancelled {
                return Err(Error::Cancelled);
            }
            Some(b)
        }
        None => None,
    };
    let bound = trig_bound::max_bound_capped(&form, &box_ranges, tol, f64::INFINITY, &budget, filter, attained);
    if bound.cancelled {
        return Err(Error::Cancelled);
    }
    let (vbar, cells, converged) = match over_box {
        Some(b) => (
            b.upper.min(bound.upper),
            b.cells + bound.cells,
            (b.converged && b.upper <= bound.upper) || bound.converged,
        ),
        None => (bound.upper, bound.cells, bound.converged),
    };
    let log_det_a = log_det(&g);
    let pcf = pc as f64;
    let log_bound = (info.log_det_g() - pcf * m.ln()) / pcf - log_det_a / pcf - (vbar / pcf).ln();
    let lb = log_bound.exp().min(1.0);
    Ok(Certificate {
        best_possible: ((log_det_a / pcf).exp() * vbar / pcf).min(1.0),
        lower_bound: lb.max(eff),
        max_variance_bound: vbar,
        approximate_efficiency: (pcf / vbar).min(1.0),
        support: w.iter().filter(|&&x| x > 1e-3).count(),
        cells,
        hadamard: lb <= eff,
        complete: converged && !meter.truncated,
    })
}
