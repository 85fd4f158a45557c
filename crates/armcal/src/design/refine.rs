//! Continuous local refinement of a plan for any [`CalibrationModel`]: all m·n joint
//! coordinates together, by projected gradient ascent on the D, A or test-pose
//! criterion.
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
//! differences (step h = ε^{1/3} rad). A step moves every coordinate along the gradient, clamped into the
//! joint ranges; it is accepted when φ increases by Armijo's condition (c = 10⁻⁴) and
//! every pose stays allowed, else halved, so φ never decreases (nor, for the test
//! poses, the true maximum, by the check at the end). The exchange finds the
//! basin, this polishes it: coordinate moves alone stall where the optimum couples the
//! joints.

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

/// Projected gradient ascent on φ from the poses `q` (with factors `f`), in place
/// (module docs); `tell(i)` is told of each step i.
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
    let mut value = objective.value(&information(f))?;
    let mut step = 0.05;
    for i in 0..options.max_iterations {
        if options.cancel.is_set() {
            break;
        }
        tell(i);
        let w = objective.weight(&information(f))?;
        let grad = gradient(model, q, scales, noise, &w);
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
            let tf = if ok {
                factors(model, &trial, scales, noise)
            } else {
                None
            };
            if let Some(v) = tf.as_ref().and_then(|tf| objective.value(&information(tf))) {
                if v >= value + 1e-4 * t * g2 {
                    let gain = objective.gain(value, v, p);
                    *q = trial;
                    if let Some(tf) = tf {
                        *f = tf;
                    }
                    value = v;
                    accepted = true;
                    step *= 2.0;
                    if gain < options.tolerance {
                        return Some(());
                    }
                    break;
                }
            }
            step /= 2.0;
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
