//! Continuous local refinement of a plan for any [`CalibrationModel`]: all m·n joint
//! coordinates together, by a projected limited-memory quasi-Newton (L-BFGS) ascent on
//! the D, A or test-pose criterion.
//!
//! With M(Q) = Σ_i A(q_i), A(q) = F(q)ᵀF(q) the scaled, whitened pose information, each
//! criterion φ(M) to maximise has the differential dφ = tr(W·dM) for a symmetric W:
//! - D, φ = log det M: W = M⁻¹;
//! - A, φ = −tr M⁻¹: W = M⁻² (d M⁻¹ = −M⁻¹·dM·M⁻¹);
//! - test poses: the worst predicted variance max_t v_t, v_t = tr(G_t·M⁻¹·G_tᵀ) with G_t
//!   the scaled Jacobian of test pose t, is not differentiable where the worst pose
//!   changes, so φ = −(1/β)·log Σ_t e^{β·v_t}, which bounds the maximum within
//!   log T/β, with W = M⁻¹·(Σ_t π_t·G_tᵀG_t)·M⁻¹ and π = softmax(β·v), in stages of
//!   growing β (β·max_t v_t = 10, 30, 100, 300). The plan given is kept if the true maximum did not fall.
//!
//! So ∂φ/∂q_ij = tr(W·∂A(q_i)/∂q_ij) = 2·tr(W·F_iᵀ·∂F_i/∂q_ij): from the model's
//! derivatives of its Jacobian along the joints when the whitening is a constant scale
//! per row ([`CalibrationModel::param_jacobian_with_joint_derivatives`], in closed form for a
//! rigid spatial arm, central differences of J otherwise), and under a whitening that
//! moves with the pose (encoder noise, a correlated device) with ∂A taken by central
//! differences (step h = ε^{1/3} rad).
//!
//! A step moves the coordinates not held at a limit along the L-BFGS direction H·∇φ
//! (`ascend`), clamped into the joint ranges, a pose that would leave the allowed set
//! taking a half, a quarter … of its step, or staying where it is; it is accepted when
//! φ increases by Armijo's condition (c = 10⁻⁴), else halved, so φ never decreases
//! (nor, for the test poses, the true maximum, by the check at the end). The exchange
//! finds the basin, this climbs it: coordinate moves alone stall where the optimum
//! couples the joints, and the steepest ascent this replaced had not reached the top
//! of the UR5's basin in its 200 steps, where L-BFGS stops within them (measured on the
//! UR5, seeds 1–9: (1/p)·log det M 3.7–5.6·10⁻⁴ higher after 3 exchange sweeps than the
//! steepest ascent after 8).

use crate::design::options::{CancelFlag, ProgressHook};
use nalgebra::DMatrix;

use crate::information::matrix::WhitenedSystem;
use crate::linalg::log_det_spd;
use crate::model::calibration_model::CalibrationModel;
use crate::model::observation_noise::ObservationNoise;
use crate::model::plan::Plan;

/// Options of the refinement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineOptions<'a> {
    /// Most gradient steps.
    pub max_iterations: usize,
    /// Stop when a step raises (1/p)·log det M by less than this.
    pub tolerance: f64,
    /// Polled at every gradient step: when set, the refinement stops where it is.
    pub cancel: CancelFlag<'a>,
    /// Told the fraction of the gradient steps' budget used (`max_iterations` per stage;
    /// a stage that converges counts its steps left as used).
    pub progress: ProgressHook<'a>,
}

impl Default for RefineOptions<'_> {
    fn default() -> Self {
        RefineOptions {
            max_iterations: 200,
            tolerance: f64::EPSILON.sqrt(),
            cancel: CancelFlag::default(),
            progress: ProgressHook::default(),
        }
    }
}

/// The scaled, whitened factors F(q_i)·S of the poses `q`, stacked d rows per pose, from
/// one evaluation of the model over them all (its work on the parameters done once);
/// `None` when some pose's covariance is singular.
fn factors<M: CalibrationModel + ?Sized>(
    model: &M,
    q: &[Vec<f64>],
    scales: &[f64],
    noise: Option<&ObservationNoise>,
) -> Option<DMatrix<f64>> {
    let plan = Plan::from_rows(model.dof(), q).ok()?;
    let zero = vec![0.0; scales.len()];
    let mut system = WhitenedSystem::new(plan.m() * model.obs_dim(), scales.len());
    system.fill(model, &plan, &zero, None, noise).ok()?;
    let mut f = system.jacobian;
    for (j, s) in scales.iter().enumerate() {
        f.column_mut(j).scale_mut(*s);
    }
    Some(f)
}

/// The test-pose criterion's smoothing stages: β·max_t v_t in the log-sum-exp
/// max_t v_t ≤ (1/β)·log Σ_t e^{β·v_t} ≤ max_t v_t·(1 + log T/(β·max_t v_t)). A smooth
/// objective lets all poses move together where the worst test pose changes; each
/// stage sharpens it towards the maximum (measured on the UR5, 10 test poses: the
/// worst variance falls 35 % beyond the exchange, against 0.01 % for the subgradient
/// of the maximum itself).
const SHARPNESS: [f64; 4] = [10.0, 30.0, 100.0, 300.0];

/// M = Σ_i A(q_i) = FᵀF of the stacked factors.
fn information(f: &DMatrix<f64>) -> DMatrix<f64> {
    f.tr_mul(f)
}

/// The criterion a refinement improves (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RefineCriterion<'a> {
    /// Maximise det M.
    D,
    /// Minimise tr M⁻¹.
    A,
    /// Minimise the worst tr(G_t·M⁻¹·G_tᵀ) over these test poses (G_t the scaled
    /// parameter Jacobian at test pose t, at the nominal parameters, not whitened).
    Test(&'a Plan),
}

/// φ(M) to maximise and its weight W (module docs), for one criterion (and one stage
/// of the test-pose smoothing).
struct Objective {
    kind: Kind,
    tests: Vec<DMatrix<f64>>,
    /// The test-pose stage's β·max_t v_t ([`SHARPNESS`]).
    sharpness: f64,
}

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    D,
    A,
    Test,
}

impl Objective {
    fn new<M: CalibrationModel + ?Sized>(model: &M, criterion: &RefineCriterion<'_>, scales: &[f64]) -> Objective {
        let (kind, tests) = match criterion {
            RefineCriterion::D => (Kind::D, vec![]),
            RefineCriterion::A => (Kind::A, vec![]),
            RefineCriterion::Test(poses) => {
                let zero = vec![0.0; scales.len()];
                let tests = poses
                    .poses()
                    .map(|q| {
                        let mut g = DMatrix::zeros(model.obs_dim(), scales.len());
                        model.param_jacobian(q, &zero, g.as_view_mut());
                        for (c, s) in scales.iter().enumerate() {
                            g.column_mut(c).scale_mut(*s);
                        }
                        g
                    })
                    .collect();
                (Kind::Test, tests)
            }
        };
        Objective {
            kind,
            tests,
            sharpness: SHARPNESS[SHARPNESS.len() - 1],
        }
    }

    /// φ(M), or `None` when M is not positive definite.
    fn value(&self, m: &DMatrix<f64>) -> Option<f64> {
        match self.kind {
            Kind::D => log_det_spd(m),
            Kind::A => Some(-m.clone().cholesky()?.inverse().trace()),
            Kind::Test => {
                let l = m.clone().cholesky()?.l();
                let mut v = vec![];
                for g in &self.tests {
                    v.push(l.solve_lower_triangular(&g.transpose())?.norm_squared());
                }
                let worst = v.iter().copied().fold(0.0f64, f64::max);
                let beta = self.sharpness / worst;
                let lse = worst + v.iter().map(|x| (beta * (x - worst)).exp()).sum::<f64>().ln() / beta;
                Some(-lse)
            }
        }
    }

    /// W at M.
    fn weight(&self, m: &DMatrix<f64>) -> Option<DMatrix<f64>> {
        let inv = m.clone().cholesky()?.inverse();
        Some(match self.kind {
            Kind::D => inv,
            Kind::A => &inv * &inv,
            Kind::Test => {
                let v: Vec<f64> = self.tests.iter().map(|g| (g * &inv * g.transpose()).trace()).collect();
                let worst = v.iter().copied().fold(0.0f64, f64::max);
                let beta = self.sharpness / worst;
                let e: Vec<f64> = v.iter().map(|x| (beta * (x - worst)).exp()).collect();
                let z: f64 = e.iter().sum();
                let mut sum = DMatrix::zeros(inv.nrows(), inv.ncols());
                for (g, ei) in self.tests.iter().zip(&e) {
                    sum += g.transpose() * g * (ei / z);
                }
                &inv * sum * &inv
            }
        })
    }

    /// The worst tr(G_t·M⁻¹·G_tᵀ) over the test poses.
    fn worst(&self, m: &DMatrix<f64>) -> Option<f64> {
        let l = m.clone().cholesky()?.l();
        let mut worst = 0.0f64;
        for g in &self.tests {
            worst = worst.max(l.solve_lower_triangular(&g.transpose())?.norm_squared());
        }
        Some(worst)
    }

    /// The criterion's own number at M: (1/p)·log det M, tr M⁻¹/p, or the worst
    /// variance at the test poses.
    fn reported(&self, m: &DMatrix<f64>, p: usize) -> Option<f64> {
        match self.kind {
            Kind::D => Some(log_det_spd(m)? / p as f64),
            Kind::A => Some(m.clone().cholesky()?.inverse().trace() / p as f64),
            Kind::Test => self.worst(m),
        }
    }

    /// The improvement from φ₀ to φ₁ as a fraction: per parameter of log det for D
    /// (a relative change of det^{1/p}), relative for A and the test poses.
    fn gain(&self, before: f64, after: f64, p: usize) -> f64 {
        match self.kind {
            Kind::D => (after - before) / p as f64,
            _ => (after - before) / before.abs().max(f64::MIN_POSITIVE),
        }
    }
}

/// Poses of a plan whose shifted copies one task of [`gradient`] evaluates: a fixed
/// number, so that the blocks, and hence every product and sum, are the same whatever
/// the thread count.
const GRADIENT_BLOCK_POSES: usize = 4;

/// ∂φ/∂q_ij = tr(W·∂A(q_i)/∂q_ij) for every pose i and joint j (module docs): by
/// [`analytic_gradient`] under a whitening that scales rows (or none); under one that
/// moves with the pose, ∂A by central differences with step ε^{1/3}: with F_± the
/// factors at q_ij ± h,
/// tr(W·(F_+ᵀF_+ − F_−ᵀF_−)) = Σ_rows (F_+·W ⊙ F_+) − Σ_rows (F_−·W ⊙ F_−), the factors
/// of every shifted pose of a block of [`GRADIENT_BLOCK_POSES`] poses stacked so that
/// their products with W are one matrix product, and the blocks evaluated in parallel
/// (each pose's entries are its own). Zero everywhere when some shifted pose has no
/// factor.
fn gradient<M: CalibrationModel + ?Sized>(
    model: &M,
    q: &[Vec<f64>],
    scales: &[f64],
    noise: Option<&ObservationNoise>,
    w: &DMatrix<f64>,
) -> Vec<Vec<f64>> {
    use rayon::prelude::*;
    // A whitening that does not depend on the pose (none, or a scale per row) commutes
    // with ∂/∂q: the model's own derivatives of its Jacobian serve.
    match noise.map(ObservationNoise::row_scales) {
        None => return analytic_gradient(model, q, scales, None, w),
        Some(Some(Some(rows))) => return analytic_gradient(model, q, scales, Some(&rows), w),
        _ => {}
    }
    let h = f64::EPSILON.cbrt();
    let n = model.dof();
    let d = model.obs_dim();
    // A coordinate with levels (a payload) is chosen, never moved continuously.
    let moving: Vec<usize> = (0..n).filter(|&j| model.levels(j).is_none()).collect();
    let block = |poses: &[Vec<f64>]| -> Option<Vec<Vec<f64>>> {
        let mut shifted = Vec::with_capacity(2 * poses.len() * moving.len());
        for qi in poses {
            for &j in &moving {
                for side in [h, -h] {
                    let mut a = qi.clone();
                    a[j] += side;
                    shifted.push(a);
                }
            }
        }
        let f = factors(model, &shifted, scales, noise)?;
        let fw = &f * w;
        let quadratic = |pose: usize| -> f64 { (pose * d..(pose + 1) * d).map(|r| fw.row(r).dot(&f.row(r))).sum() };
        let mut at = 0;
        Some(
            poses
                .iter()
                .map(|_| {
                    let mut g = vec![0.0; n];
                    for &j in &moving {
                        g[j] = (quadratic(at) - quadratic(at + 1)) / (2.0 * h);
                        at += 2;
                    }
                    g
                })
                .collect(),
        )
    };
    let blocks: Option<Vec<Vec<Vec<f64>>>> = q.par_chunks(GRADIENT_BLOCK_POSES).map(block).collect();
    match blocks {
        Some(blocks) => blocks.into_iter().flatten().collect(),
        None => vec![vec![0.0; n]; q.len()],
    }
}

/// ∂φ/∂q_ij = tr(W·∂A(q_i)/∂q_ij) = 2·tr(W·F_iᵀ·∂F_i/∂q_ij) = 2·Σ (F_i·W) ⊙ ∂F_i/∂q_ij
/// (W symmetric), with F_i = D_r·J(q_i)·S the pose's factor under a whitening D_r that
/// is a constant scale per row (`rows`, or none) and ∂F_i/∂q_ij = D_r·(∂J/∂q_j)·S from
/// the model ([`CalibrationModel::param_jacobian_with_joint_derivatives`]): one evaluation
/// per pose instead of 2·n shifted ones, blocks of [`GRADIENT_BLOCK_POSES`] poses in
/// parallel.
fn analytic_gradient<M: CalibrationModel + ?Sized>(
    model: &M,
    q: &[Vec<f64>],
    scales: &[f64],
    rows: Option<&[f64]>,
    w: &DMatrix<f64>,
) -> Vec<Vec<f64>> {
    use rayon::prelude::*;
    let (n, d, p) = (model.dof(), model.obs_dim(), scales.len());
    let zero = vec![0.0; p];
    let row_scale = |r: usize| rows.map_or(1.0, |s| s[r]);
    let block = |poses: &[Vec<f64>]| -> Vec<Vec<f64>> {
        let mut f = DMatrix::zeros(d, p);
        let mut derivatives = DMatrix::zeros(n * d, p);
        poses
            .iter()
            .map(|qi| {
                model.param_jacobian_with_joint_derivatives(qi, &zero, f.as_view_mut(), derivatives.as_view_mut());
                for c in 0..p {
                    for r in 0..d {
                        f[(r, c)] *= row_scale(r) * scales[c];
                    }
                }
                let fw = &f * w;
                (0..n)
                    .map(|j| {
                        // A coordinate with levels (a payload) is chosen, never moved.
                        if model.levels(j).is_some() {
                            return 0.0;
                        }
                        let mut g = 0.0;
                        for c in 0..p {
                            for r in 0..d {
                                g += fw[(r, c)] * row_scale(r) * scales[c] * derivatives[(j * d + r, c)];
                            }
                        }
                        2.0 * g
                    })
                    .collect()
            })
            .collect()
    };
    q.par_chunks(GRADIENT_BLOCK_POSES).flat_map(block).collect()
}

/// The refined plan for the D criterion and its (1/p)·log det M_s
/// ([`refine`] with [`RefineCriterion::D`]).
pub fn refine_d<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    noise: Option<&ObservationNoise>,
    options: &RefineOptions,
) -> Option<(Plan, f64)> {
    refine(model, plan, noise, &RefineCriterion::D, options)
}

/// The refined plan (module docs) and its criterion value — (1/p)·log det M_s for D,
/// tr M_s⁻¹/p for A, the worst tr(G_t·M_s⁻¹·G_tᵀ) for the test poses; the plan is
/// returned unchanged when no step improves it. `None` when the plan's information is
/// singular.
pub fn refine<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    noise: Option<&ObservationNoise>,
    criterion: &RefineCriterion<'_>,
    options: &RefineOptions,
) -> Option<(Plan, f64)> {
    let scales = model.scales();
    let p = scales.len();
    let mut objective = Objective::new(model, criterion, &scales);
    let mut q: Vec<Vec<f64>> = plan.poses().map(|r| r.to_vec()).collect();
    let mut f = factors(model, &q, &scales, noise)?;
    let start = objective.reported(&information(&f), p)?;
    let stages: &[f64] = if objective.kind == Kind::Test {
        &SHARPNESS
    } else {
        &[1.0]
    };
    for (k, &sharpness) in stages.iter().enumerate() {
        objective.sharpness = sharpness;
        let budget = (options.max_iterations * stages.len()).max(1) as f64;
        let tell = |i: usize| {
            options
                .progress
                .report((k * options.max_iterations + i) as f64 / budget)
        };
        ascend(model, noise, &objective, &scales, options, &mut q, &mut f, &tell)?;
        tell(options.max_iterations);
    }
    let value = objective.reported(&information(&f), p)?;
    // The smoothed test-pose objective could end at a worse true maximum (by at most
    // the factor 1 + log T/β of its last stage): keep the plan given then.
    if value > start && objective.kind == Kind::Test {
        return Some((plan.clone(), start));
    }
    Some((Plan::from_rows(model.dof(), &q).ok()?, value))
}

/// Correction pairs the quasi-Newton ascent keeps (module docs).
const MEMORY: usize = 30;

/// Largest move of one coordinate in one step (rad, or m for a slide): the
/// quasi-Newton step is shortened to it, so that one step stays within the basin the
/// exchange found; the first step, with no curvature yet, moves the steepest
/// coordinate by [`FIRST_MOVE`].
const MAX_MOVE: f64 = 0.2;

/// Halvings of one pose's own step when the whole step would take it out of the
/// allowed set (a region's edge), before it is kept where it is.
const POSE_HALVINGS: usize = 6;

/// The first step's largest move (module docs).
const FIRST_MOVE: f64 = 0.05;

/// The limited-memory quasi-Newton direction H·g restricted to the free coordinates
/// (`free[i]`), by the two-loop recursion (Nocedal and Wright, *Numerical
/// Optimization*, Algorithm 7.4) over the pairs (s_k, y_k), y_k the fall of the
/// gradient of φ along s_k (the rise of the gradient of −φ), with H₀ = γ·I,
/// γ = sᵀy/yᵀy of the newest pair; the steepest direction g itself without pairs.
fn quasi_newton_direction(g: &[f64], free: &[bool], pairs: &[(Vec<f64>, Vec<f64>, f64)]) -> Vec<f64> {
    let restrict = |v: &[f64]| -> Vec<f64> { v.iter().zip(free).map(|(x, &f)| if f { *x } else { 0.0 }).collect() };
    let dot = |a: &[f64], b: &[f64]| -> f64 {
        a.iter()
            .zip(b)
            .zip(free)
            .map(|((x, y), &f)| if f { x * y } else { 0.0 })
            .sum()
    };
    let mut d = restrict(g);
    let Some((s_new, y_new, _)) = pairs.last() else {
        return d;
    };
    let mut alpha = vec![0.0; pairs.len()];
    for (k, (s, y, rho)) in pairs.iter().enumerate().rev() {
        alpha[k] = rho * dot(s, &d);
        for (di, yi) in d.iter_mut().zip(y) {
            *di -= alpha[k] * yi;
        }
    }
    let yy = dot(y_new, y_new);
    let gamma = if yy > 0.0 { dot(s_new, y_new) / yy } else { 1.0 };
    for di in d.iter_mut() {
        *di *= gamma;
    }
    for (k, (s, y, rho)) in pairs.iter().enumerate() {
        let beta = rho * dot(y, &d);
        for (di, si) in d.iter_mut().zip(s) {
            *di += (alpha[k] - beta) * si;
        }
    }
    restrict(&d)
}

/// Projected limited-memory quasi-Newton ascent on φ from the poses `q` (with factors
/// `f`), in place (module docs); `tell(i)` is told of each step i.
///
/// At each step the coordinates held at a limit by a gradient pointing out of the
/// range are fixed, and the others move along the L-BFGS direction d = H·∇φ (two-loop
/// recursion, [`MEMORY`] pairs), shortened so that no coordinate moves more than
/// [`MAX_MOVE`]. In the trial Q(t) each pose moves to clamp(q_i + t·d_i) when that
/// pose is allowed, else to the first allowed clamp(q_i + 2⁻ᵏ·t·d_i), k ≤
/// [`POSE_HALVINGS`], else stays at q_i; Q(t) is accepted when Armijo's condition
/// φ(Q(t)) ≥ φ(Q) + c·∇φ·(Q(t) − Q) holds (c = 10⁻⁴) and φ rises, else t is halved.
/// The pair (s, y) = (Q(t) − Q, ∇φ(Q) − ∇φ(Q(t))) is kept when its curvature sᵀy is
/// positive (φ concave along s), so H stays positive definite and d an ascent
/// direction; a direction that is not (∇φ·d ≤ 0), or that finds no accepted step, is
/// replaced by the gradient (its largest move [`FIRST_MOVE`]) and the pairs dropped.
/// The ascent stops when a quasi-Newton step raises φ by less than the tolerance
/// ([`Objective::gain`]), when no step is accepted, or after `max_iterations` steps.
/// L-BFGS-B proper (Byrd, Lu, Nocedal and Zhu) bends its path at the limits; the
/// feasible set here also has constraints known only by membership (a region, the
/// limits of coupled motors), which a line search on clamped trials respects and
/// argmin's unconstrained solvers do not.
fn ascend<M: CalibrationModel + ?Sized>(
    model: &M,
    noise: Option<&ObservationNoise>,
    objective: &Objective,
    scales: &[f64],
    options: &RefineOptions,
    q: &mut Vec<Vec<f64>>,
    f: &mut DMatrix<f64>,
    tell: &dyn Fn(usize),
) -> Option<()> {
    let p = scales.len();
    let n = model.dof();
    let ranges = model.joints();
    // A coordinate with levels (a payload) is chosen, never moved continuously.
    let moving: Vec<bool> = (0..n).map(|j| model.levels(j).is_none()).collect();
    let mut value = objective.value(&information(f))?;
    let mut pairs: Vec<(Vec<f64>, Vec<f64>, f64)> = Vec::with_capacity(MEMORY);
    // The last accepted step and the gradient before it, awaiting the gradient after.
    let mut last: Option<(Vec<f64>, Vec<f64>)> = None;
    for i in 0..options.max_iterations {
        if options.cancel.is_set() {
            break;
        }
        tell(i);
        let w = objective.weight(&information(f))?;
        let grad: Vec<f64> = gradient(model, q, scales, noise, &w).into_iter().flatten().collect();
        let x: Vec<f64> = q.iter().flatten().copied().collect();
        if let Some((s, before)) = last.take() {
            let y: Vec<f64> = before.iter().zip(&grad).map(|(a, b)| a - b).collect();
            let sy: f64 = s.iter().zip(&y).map(|(a, b)| a * b).sum();
            let (ss, yy): (f64, f64) = (s.iter().map(|v| v * v).sum(), y.iter().map(|v| v * v).sum());
            if sy > f64::EPSILON * (ss * yy).sqrt() {
                if pairs.len() == MEMORY {
                    pairs.remove(0);
                }
                pairs.push((s, y, 1.0 / sy));
            }
        }
        let free: Vec<bool> = x
            .iter()
            .zip(&grad)
            .enumerate()
            .map(|(k, (&a, &g))| {
                let r = &ranges[k % n];
                moving[k % n] && !((a <= r.min && g < 0.0) || (a >= r.max && g > 0.0)) && g.is_finite()
            })
            .collect();
        let steepest: Vec<f64> = grad.iter().zip(&free).map(|(&g, &f)| if f { g } else { 0.0 }).collect();
        if steepest.iter().all(|&g| g == 0.0) {
            break;
        }
        let qn = quasi_newton_direction(&grad, &free, &pairs);
        let slope: f64 = qn.iter().zip(&grad).map(|(a, b)| a * b).sum();
        let quasi = !pairs.is_empty() && slope > 0.0 && qn.iter().all(|v| v.is_finite());
        let mut directions = vec![];
        if quasi {
            directions.push((qn, MAX_MOVE));
        }
        // Without curvature, or when the quasi-Newton step finds no ascent, the gradient.
        directions.push((steepest, FIRST_MOVE));
        let mut accepted = false;
        for (k, (d, longest)) in directions.into_iter().enumerate() {
            if k > 0 {
                pairs.clear();
            }
            let largest = d.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let mut t = if largest > longest { longest / largest } else { 1.0 };
            while t * largest > 1e-12 {
                // A pose the step would take out of the allowed set takes a fraction
                // of it, or stays where it is.
                let trial: Vec<Vec<f64>> = q
                    .iter()
                    .zip(d.chunks_exact(n.max(1)))
                    .map(|(qi, di)| {
                        let mut share = t;
                        for _ in 0..=POSE_HALVINGS {
                            let moved: Vec<f64> = qi
                                .iter()
                                .zip(di)
                                .zip(ranges)
                                .map(|((a, dv), r)| (a + share * dv).clamp(r.min, r.max))
                                .collect();
                            if model.pose_allowed(&moved) {
                                return moved;
                            }
                            share /= 2.0;
                        }
                        qi.clone()
                    })
                    .collect();
                let tf = if trial != *q {
                    factors(model, &trial, scales, noise)
                } else {
                    None
                };
                if let Some((tf, v)) = tf.and_then(|tf| objective.value(&information(&tf)).map(|v| (tf, v))) {
                    let s: Vec<f64> = trial.iter().flatten().zip(&x).map(|(a, b)| a - b).collect();
                    let rise: f64 = s.iter().zip(&grad).map(|(a, b)| a * b).sum();
                    if v > value && v >= value + 1e-4 * rise {
                        let gain = objective.gain(value, v, p);
                        *q = trial;
                        *f = tf;
                        value = v;
                        // A short gradient step (no curvature yet, or after a failed
                        // quasi-Newton step) says little of how far the top is: only
                        // a quasi-Newton step's small gain ends the ascent.
                        if gain < options.tolerance && quasi && k == 0 {
                            return Some(());
                        }
                        last = Some((s, grad.clone()));
                        accepted = true;
                        break;
                    }
                }
                t /= 2.0;
            }
            if accepted {
                break;
            }
        }
        if !accepted {
            break;
        }
    }
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::planar::arm::{PlanarArm, PlanarArmSpec};

    /// Refinement never lowers log det, and it raises it from a random plan of the
    /// planar arm, staying within the joint ranges.
    #[test]
    fn refinement_improves_and_respects_limits() {
        let d = 60f64.to_radians();
        let arm = PlanarArm::new(PlanarArmSpec {
            lengths: vec![260.0, 180.0, 120.0],
            joint_min: Some(vec![-d; 3]),
            joint_max: Some(vec![d; 3]),
            ..PlanarArmSpec::default()
        })
        .unwrap();
        let rows: Vec<Vec<f64>> = (0..8)
            .map(|i| (0..3).map(|j| ((i * 3 + j) as f64 * 0.37).sin() * d * 0.9).collect())
            .collect();
        let plan = Plan::from_rows(3, &rows).unwrap();
        let scales = arm.scales();
        let before = factors(&arm, &rows, &scales, None).unwrap();
        let v0 = log_det_spd(&information(&before)).unwrap() / scales.len() as f64;
        let (refined, v1) = refine_d(&arm, &plan, None, &RefineOptions::default()).unwrap();
        assert!(v1 > v0 + 1e-3, "{v0} -> {v1}");
        assert!(refined.poses().all(|q| arm.pose_allowed(q)));
    }

    /// From a plan of the optimum moved away from it, the refinement climbs back to the
    /// optimum's value: a Fourier plan of an arm with full joints has G = m·I
    /// (condition (21), D-efficiency 1), the largest det M any plan of m poses has
    /// (docs/theory.md §4). Every angle of a 5-link arm's Fourier plan of 20 poses is
    /// moved by up to ±0.6 rad; within its default 200 steps the refinement must come
    /// back to (1/p)·log det M* within 10⁻⁷ (it comes within 2·10⁻⁹).
    #[test]
    fn the_refinement_climbs_back_to_a_known_optimum() {
        use rand::{Rng, SeedableRng};
        let arm = PlanarArm::new(PlanarArmSpec {
            lengths: vec![400.0, 250.0, 120.0, 60.0, 25.0],
            ..PlanarArmSpec::default()
        })
        .unwrap();
        let optimum = crate::design::planar::closed_form::fourier(&arm, 20, 3).unwrap();
        let scales = arm.scales();
        let p = scales.len() as f64;
        let value = |plan: &Plan| {
            let rows: Vec<Vec<f64>> = plan.poses().map(|q| q.to_vec()).collect();
            log_det_spd(&information(&factors(&arm, &rows, &scales, None).unwrap())).unwrap() / p
        };
        let best = value(&optimum);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let moved: Vec<Vec<f64>> = optimum
            .poses()
            .map(|q| q.iter().map(|a| a + rng.random_range(-0.6..0.6)).collect())
            .collect();
        let start = Plan::from_rows(5, &moved).unwrap();
        assert!(value(&start) < best - 1e-2, "{} against {best}", value(&start));
        let (refined, v) = refine_d(&arm, &start, None, &RefineOptions::default()).unwrap();
        assert!((v - value(&refined)).abs() < 1e-12);
        assert!(v > best - 1e-7 && v < best + 1e-9, "{v} against the optimum {best}");
    }

    /// Under a field of view the refinement keeps every pose in the region and takes
    /// poses to its edge, where the optimum lies (docs/theory.md §4): a 2R arm whose
    /// tip must stay in a square of side 400, from 20 random poses inside it. A pose
    /// whose step would leave the region takes a fraction of it (all 20 end within 1
    /// of the edge; kept in place instead, 7 did).
    #[test]
    fn the_refinement_keeps_the_region_and_reaches_its_edge() {
        use crate::model::planar::region::Region;
        use rand::{Rng, SeedableRng};
        let arm = PlanarArm::new(PlanarArmSpec {
            lengths: vec![300.0, 200.0],
            base_offset: true,
            region: Some(Region {
                x: [100.0, 500.0],
                y: [100.0, 500.0],
            }),
            ..PlanarArmSpec::default()
        })
        .unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut rows = vec![];
        while rows.len() < 20 {
            let q: Vec<f64> = (0..2).map(|_| rng.random_range(-3.0..3.0)).collect();
            if arm.pose_allowed(&q) {
                rows.push(q);
            }
        }
        let start = Plan::from_rows(2, &rows).unwrap();
        let scales = arm.scales();
        let v0 =
            log_det_spd(&information(&factors(&arm, &rows, &scales, None).unwrap())).unwrap() / scales.len() as f64;
        let (refined, v) = refine_d(&arm, &start, None, &RefineOptions::default()).unwrap();
        assert!(v > v0 + 1e-2, "{v0} -> {v}");
        assert!(refined.poses().all(|q| arm.pose_allowed(q)));
        let zero = vec![0.0; scales.len()];
        let mut tip = vec![0.0; arm.obs_dim()];
        let at_edge = refined
            .poses()
            .filter(|q| {
                arm.predict(q, &zero, &mut tip);
                let gap = [tip[0] - 100.0, 500.0 - tip[0], tip[1] - 100.0, 500.0 - tip[1]];
                gap.iter().copied().fold(f64::INFINITY, f64::min) < 1.0
            })
            .count();
        assert!(at_edge >= 15, "{at_edge} of 20 poses within 1 of the region's edge");
    }

    /// The gradient's blocks of poses run in parallel, and the refined plan is the same,
    /// bit for bit, under one thread and three (11 poses: blocks of 4, 4 and 3).
    #[test]
    fn the_refinement_is_the_same_whatever_the_thread_count() {
        let arm = limited_arm();
        let plan = wavy_plan(11, 0.4);
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| refine_d(&arm, &plan, None, &RefineOptions::default()).unwrap())
        };
        let (one, v1) = run(1);
        let (three, v3) = run(3);
        assert_eq!(one, three);
        assert_eq!(v1.to_bits(), v3.to_bits());
        assert_ne!(one, plan, "the refinement moved no pose");
    }

    fn limited_arm() -> PlanarArm {
        let d = 60f64.to_radians();
        PlanarArm::new(PlanarArmSpec {
            lengths: vec![260.0, 180.0, 120.0],
            joint_min: Some(vec![-d; 3]),
            joint_max: Some(vec![d; 3]),
            base_offset: true,
            ..PlanarArmSpec::default()
        })
        .unwrap()
    }

    fn wavy_plan(m: usize, phase: f64) -> Plan {
        let d = 60f64.to_radians();
        let rows: Vec<Vec<f64>> = (0..m)
            .map(|i| {
                (0..3)
                    .map(|j| ((i * 3 + j) as f64 * 0.37 + phase).sin() * d * 0.9)
                    .collect()
            })
            .collect();
        Plan::from_rows(3, &rows).unwrap()
    }

    /// The gradient tr(W·∂A) of every criterion against central differences of φ
    /// itself along a random direction of all m·n coordinates.
    #[test]
    fn criterion_gradients_match_finite_differences() {
        let arm = limited_arm();
        let scales = arm.scales();
        let plan = wavy_plan(9, 0.0);
        let tests = wavy_plan(4, 1.3);
        let q: Vec<Vec<f64>> = plan.poses().map(|r| r.to_vec()).collect();
        let direction: Vec<Vec<f64>> = (0..q.len())
            .map(|i| (0..3).map(|j| ((i * 7 + j * 3) as f64).cos()).collect())
            .collect();
        let phi = |objective: &Objective, t: f64| {
            let moved: Vec<Vec<f64>> = q
                .iter()
                .zip(&direction)
                .map(|(qi, di)| qi.iter().zip(di).map(|(a, d)| a + t * d).collect())
                .collect();
            objective
                .value(&information(&factors(&arm, &moved, &scales, None).unwrap()))
                .unwrap()
        };
        for criterion in [RefineCriterion::D, RefineCriterion::A, RefineCriterion::Test(&tests)] {
            let objective = Objective::new(&arm, &criterion, &scales);
            let f = factors(&arm, &q, &scales, None).unwrap();
            let w = objective.weight(&information(&f)).unwrap();
            let grad = gradient(&arm, &q, &scales, None, &w);
            let analytic: f64 = grad
                .iter()
                .flatten()
                .zip(direction.iter().flatten())
                .map(|(g, d)| g * d)
                .sum();
            let h = 1e-5;
            let numeric = (phi(&objective, h) - phi(&objective, -h)) / (2.0 * h);
            assert!(
                (analytic - numeric).abs() <= 1e-5 * numeric.abs().max(1e-12),
                "{criterion:?}: {analytic} vs {numeric}"
            );
        }
    }

    /// The A and test-pose refinements lower their criterion from a poor plan and keep
    /// the poses within the limits.
    #[test]
    fn a_and_test_refinements_improve_their_criterion() {
        let arm = limited_arm();
        let scales = arm.scales();
        let plan = wavy_plan(10, 0.4);
        let tests = wavy_plan(5, 2.1);
        for criterion in [RefineCriterion::A, RefineCriterion::Test(&tests)] {
            let objective = Objective::new(&arm, &criterion, &scales);
            let rows: Vec<Vec<f64>> = plan.poses().map(<[f64]>::to_vec).collect();
            let f = factors(&arm, &rows, &scales, None).unwrap();
            let before = objective.reported(&information(&f), scales.len()).unwrap();
            let (refined, after) = refine(&arm, &plan, None, &criterion, &RefineOptions::default()).unwrap();
            assert!(after < 0.99 * before, "{criterion:?}: {before} -> {after}");
            assert!(refined.poses().all(|q| arm.pose_allowed(q)));
        }
    }
}
