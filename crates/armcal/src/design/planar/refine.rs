//! Continuous refinement of a plan: every joint angle of every pose moves at once, by
//! L-BFGS (argmin) on an augmented Lagrangian that keeps the joint limits and the
//! measuring device's field of view exactly.
//!
//! The coordinate exchange moves one joint of one pose at a time; near a constrained
//! optimum, where several poses sit on the edge of the region, such moves stall. Here
//! the plan's criterion is optimised over all m·n angles together with its exact
//! gradient:
//!
//! - **D:** with G = Σ_p e_pᴴe_p and e_pk = e^{iθ_pk},
//!   d log det G = Σ_p 2·Re(de_p·G⁻¹e_pᴴ), so ∂ log det G/∂θ_pk = −2·Im(e_pk·(G⁻¹e_pᴴ)_k).
//! - **A:** d tr G⁻¹ = −tr(G⁻¹·dG·G⁻¹), so ∂(−tr G⁻¹)/∂θ_pk = −2·Im(e_pk·(G⁻²e_pᴴ)_k).
//! - θ_pk = q_p1 + … + q_pk, so ∂/∂q_pj = Σ_{k≥j} ∂/∂θ_pk.
//!
//! **Joint limits** are removed by the substitution q = c + h·sin u (c the middle, h the
//! half-width of the range), which keeps every q in its range for every u; a full joint
//! is its own variable. **The region** gives four smooth constraints per pose on the
//! nominal end-effector (x, y) = Σ_k l_k (cos θ_k, sin θ_k), shrunk by 1e-7 of the
//! region's size so that the converged plan lies strictly inside; the augmented
//! Lagrangian (Powell–Hestenes–Rockafellar) adds
//! (ρ/2)·Σ [max(0, c_i + λ_i/ρ)² − (λ_i/ρ)²] for constraints c_i ≤ 0, updates
//! λ_i ← max(0, λ_i + ρ·c_i) and raises ρ while the violation does not fall. A refined
//! plan is returned only if every pose is feasible exactly.

use argmin::core::{CostFunction, Error as ArgminError, Executor, Gradient, State};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;
use nalgebra::DMatrix;
use num_complex::Complex64;

use crate::information::criterion::Criterion;
use crate::model::joint::wrap_pi;
use crate::model::planar::arm::PlanarArm;
use crate::model::planar::feasible::Feasible;

/// Relative shrink of the region in the refinement, so that the result is strictly
/// inside it.
const REGION_MARGIN: f64 = 1e-7;

/// The refinement problem: the arm, the criterion, the constraint state.
struct Problem<'a> {
    arm: &'a PlanarArm,
    criterion: Criterion,
    /// Shrunk region [x_min, x_max, y_min, y_max], and its scale.
    region: Option<([f64; 4], f64)>,
    /// Multipliers, four per pose.
    lambda: Vec<f64>,
    rho: f64,
    /// Evaluations so far; past [`MAX_EVALUATIONS`] the solver is stopped.
    evaluations: std::cell::Cell<usize>,
}

/// Evaluations of the Lagrangian one refinement may make: a line search that cannot
/// make progress (at a singular G, say) is stopped rather than left to loop.
const MAX_EVALUATIONS: usize = 20_000;

impl Problem<'_> {
    fn n(&self) -> usize {
        self.arm.n()
    }

    /// The joint angles for the variables u.
    fn angles(&self, u: &[f64]) -> Vec<f64> {
        let n = self.n();
        u.iter()
            .enumerate()
            .map(|(i, &v)| {
                let l = self.arm.limits()[i % n];
                if l.is_full() {
                    v
                } else {
                    l.middle() + 0.5 * l.width() * v.sin()
                }
            })
            .collect()
    }

    /// dq/du per variable.
    fn dq_du(&self, u: &[f64]) -> Vec<f64> {
        let n = self.n();
        u.iter()
            .enumerate()
            .map(|(i, &v)| {
                let l = self.arm.limits()[i % n];
                if l.is_full() {
                    1.0
                } else {
                    0.5 * l.width() * v.cos()
                }
            })
            .collect()
    }

    /// The variables for the joint angles q (the inverse of [`Problem::angles`]).
    fn variables(&self, q: &[f64]) -> Vec<f64> {
        let n = self.n();
        q.iter()
            .enumerate()
            .map(|(i, &a)| {
                let l = self.arm.limits()[i % n];
                if l.is_full() || l.width() <= 0.0 {
                    a
                } else {
                    ((a - l.middle()) / (0.5 * l.width())).clamp(-1.0, 1.0).asin()
                }
            })
            .collect()
    }

    /// The rows e_p of the plan q (flat, m × n).
    fn rows(&self, q: &[f64]) -> Vec<Vec<Complex64>> {
        let n = self.n();
        let pc = self.arm.complex_params();
        q.chunks(n)
            .map(|qp| {
                let mut r = vec![Complex64::new(0.0, 0.0); pc];
                crate::information::design_row(self.arm, qp, &mut r);
                r
            })
            .collect()
    }

    /// The criterion to maximise, and its gradient with respect to q (None when G is
    /// singular).
    fn criterion_grad(&self, q: &[f64]) -> Option<(f64, Vec<f64>)> {
        let n = self.n();
        let pc = self.arm.complex_params();
        let rows = self.rows(q);
        let mut g = DMatrix::<Complex64>::zeros(pc, pc);
        for r in &rows {
            for j in 0..pc {
                for k in 0..pc {
                    g[(j, k)] += r[j].conj() * r[k];
                }
            }
        }
        let chol = g.cholesky()?;
        let ginv = chol.inverse();
        let (value, w) = match self.criterion {
            Criterion::A => (-ginv.diagonal().iter().map(|v| v.re).sum::<f64>(), &ginv * &ginv),
            _ => {
                let l = chol.l_dirty();
                ((0..pc).map(|i| 2.0 * l[(i, i)].re.ln()).sum(), ginv)
            }
        };
        let mut grad = vec![0.0; q.len()];
        for (p, e) in rows.iter().enumerate() {
            // dθ_pk = −2·Im(e_pk·(W·e_pᴴ)_k), then the suffix sums over k ≥ j.
            let mut tail = 0.0;
            for k in (0..n).rev() {
                let wk: Complex64 = (0..pc).map(|l| w[(k, l)] * e[l].conj()).sum();
                tail += -2.0 * (e[k] * wk).im;
                grad[p * n + k] = tail;
            }
        }
        Some((value, grad))
    }

    /// The constraints c ≤ 0 of every pose (four each) and their gradients with
    /// respect to the pose's angles.
    fn constraints(&self, q: &[f64]) -> Vec<([f64; 4], Vec<[f64; 4]>)> {
        let Some((b, s)) = self.region else {
            return Vec::new();
        };
        let n = self.n();
        q.chunks(n)
            .map(|qp| {
                let (mut x, mut y, mut th) = (0.0, 0.0, 0.0);
                let mut dxy = vec![(0.0, 0.0); n];
                let l = self.arm.lengths();
                for k in 0..n {
                    th += qp[k];
                    x += l[k] * th.cos();
                    y += l[k] * th.sin();
                    dxy[k] = (-l[k] * th.sin(), l[k] * th.cos());
                }
                // Suffix sums: ∂x/∂q_j = Σ_{k≥j} ∂x/∂θ_k.
                let mut grads = vec![[0.0; 4]; n];
                let (mut sx, mut sy) = (0.0, 0.0);
                for k in (0..n).rev() {
                    sx += dxy[k].0;
                    sy += dxy[k].1;
                    grads[k] = [-sx / s, sx / s, -sy / s, sy / s];
                }
                ([(b[0] - x) / s, (x - b[1]) / s, (b[2] - y) / s, (y - b[3]) / s], grads)
            })
            .collect()
    }

    /// The augmented Lagrangian to minimise, and its gradient with respect to u.
    fn evaluate(&self, u: &[f64]) -> (f64, Vec<f64>) {
        let q = self.angles(u);
        let Some((value, mut gq)) = self.criterion_grad(&q) else {
            return (f64::INFINITY, vec![0.0; u.len()]);
        };
        let mut f = -value;
        for g in gq.iter_mut() {
            *g = -*g;
        }
        let n = self.n();
        for (p, (c, grads)) in self.constraints(&q).iter().enumerate() {
            for i in 0..4 {
                let lam = self.lambda[4 * p + i];
                let t = (c[i] + lam / self.rho).max(0.0);
                f += 0.5 * self.rho * (t * t - (lam / self.rho).powi(2));
                if t > 0.0 {
                    for j in 0..n {
                        gq[p * n + j] += self.rho * t * grads[j][i];
                    }
                }
            }
        }
        let d = self.dq_du(u);
        (f, gq.iter().zip(&d).map(|(g, d)| g * d).collect())
    }
}

/// The cost function argmin sees.
struct Lagrangian<'a, 'b>(&'a Problem<'b>);

impl Lagrangian<'_, '_> {
    /// The value and gradient, or an error that stops the solver: a singular G (the
    /// Lagrangian is +∞ there) or the evaluation budget spent.
    fn checked(&self, u: &[f64]) -> Result<(f64, Vec<f64>), ArgminError> {
        let k = self.0.evaluations.get() + 1;
        self.0.evaluations.set(k);
        let (f, g) = self.0.evaluate(u);
        if k > MAX_EVALUATIONS || !f.is_finite() || g.iter().any(|x| !x.is_finite()) {
            return Err(ArgminError::msg(
                "refinement stopped: singular plan or evaluation budget spent",
            ));
        }
        Ok((f, g))
    }
}

impl CostFunction for Lagrangian<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, u: &Self::Param) -> Result<f64, ArgminError> {
        Ok(self.checked(u)?.0)
    }
}

impl Gradient for Lagrangian<'_, '_> {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;
    fn gradient(&self, u: &Self::Param) -> Result<Vec<f64>, ArgminError> {
        Ok(self.checked(u)?.1)
    }
}

/// Refines the plan `rows` (rad, each pose feasible) for `criterion` (D or A; the
/// others are returned unchanged as `None`). Returns the refined poses when they are
/// feasible and better, else `None`.
pub(crate) fn refine(arm: &PlanarArm, rows: &[Vec<f64>], criterion: Criterion) -> Option<Vec<Vec<f64>>> {
    if !matches!(criterion, Criterion::D | Criterion::A) || rows.is_empty() {
        return None;
    }
    let n = arm.n();
    let m = rows.len();
    let region = arm.region().map(|r| {
        let s = (r.x[1] - r.x[0]).max(r.y[1] - r.y[0]);
        let d = REGION_MARGIN * s;
        ([r.x[0] + d, r.x[1] - d, r.y[0] + d, r.y[1] - d], s)
    });
    let mut prob = Problem {
        arm,
        criterion,
        region,
        lambda: vec![0.0; 4 * m],
        rho: 10.0,
        evaluations: std::cell::Cell::new(0),
    };
    let q0: Vec<f64> = rows.iter().flatten().copied().collect();
    let start = prob.criterion_grad(&q0)?.0;
    let mut u = prob.variables(&q0);
    let mut prev_violation = f64::INFINITY;
    for _outer in 0..15 {
        let linesearch = MoreThuenteLineSearch::new();
        let solver = LBFGS::new(linesearch, 8);
        let res = Executor::new(Lagrangian(&prob), solver)
            .configure(|s| s.param(u.clone()).max_iters(200))
            .run();
        match res {
            Ok(r) => {
                if let Some(best) = r.state().get_best_param() {
                    u = best.clone();
                }
            }
            // Stopped (budget, or a singular step): keep the last accepted point.
            Err(_) => {
                if prob.evaluations.get() > MAX_EVALUATIONS {
                    break;
                }
            }
        }
        let q = prob.angles(&u);
        let cons = prob.constraints(&q);
        let violation = cons.iter().flat_map(|(c, _)| c.iter()).fold(0.0f64, |a, &c| a.max(c));
        for (p, (c, _)) in cons.iter().enumerate() {
            for i in 0..4 {
                let l = &mut prob.lambda[4 * p + i];
                *l = (*l + prob.rho * c[i]).max(0.0);
            }
        }
        if violation <= 0.0 {
            break;
        }
        if violation > 0.25 * prev_violation {
            prob.rho *= 10.0;
        }
        prev_violation = violation;
    }
    let q = prob.angles(&u);
    let refined: Vec<Vec<f64>> = q
        .chunks(n)
        .map(|qp| {
            qp.iter()
                .zip(arm.limits())
                .map(|(&a, l)| if l.is_full() { wrap_pi(a) } else { a.clamp(l.min, l.max) })
                .collect()
        })
        .collect();
    let feas = Feasible::new(arm);
    if !refined.iter().all(|qp| feas.contains(qp)) {
        return None;
    }
    let flat: Vec<f64> = refined.iter().flatten().copied().collect();
    let value = prob.criterion_grad(&flat)?.0;
    (value > start).then_some(refined)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::planar::arm::{PlanarArmSpec, Region};
    use rand::{Rng, SeedableRng};

    fn problem(arm: &PlanarArm, m: usize, criterion: Criterion) -> Problem<'_> {
        Problem {
            arm,
            criterion,
            region: arm.region().map(|r| ([r.x[0], r.x[1], r.y[0], r.y[1]], 400.0)),
            lambda: (0..4 * m).map(|i| 0.1 * (i % 3) as f64).collect(),
            rho: 3.0,
            evaluations: std::cell::Cell::new(0),
        }
    }

    /// The gradient of the augmented Lagrangian against central finite differences,
    /// for D and A, with limits, a region and a base offset.
    #[test]
    fn gradient_matches_finite_differences() {
        let arm = PlanarArm::new(PlanarArmSpec {
            lengths: vec![300.0, 200.0, 100.0],
            joint_min: Some(vec![-3.0, -1.5, -2.0]),
            joint_max: Some(vec![3.0, 1.5, 2.0]),
            base_offset: true,
            region: Some(Region {
                x: [100.0, 500.0],
                y: [100.0, 500.0],
            }),
            ..PlanarArmSpec::default()
        })
        .unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for criterion in [Criterion::D, Criterion::A] {
            let prob = problem(&arm, 7, criterion);
            let u: Vec<f64> = (0..21).map(|_| rng.random_range(-1.2..1.2)).collect();
            let (_, g) = prob.evaluate(&u);
            for i in 0..u.len() {
                let h = 1e-6;
                let mut up = u.clone();
                up[i] += h;
                let mut um = u.clone();
                um[i] -= h;
                let fd = (prob.evaluate(&up).0 - prob.evaluate(&um).0) / (2.0 * h);
                assert!(
                    (fd - g[i]).abs() < 1e-5 * (1.0 + g[i].abs()),
                    "{criterion:?} u{i}: {} vs {fd}",
                    g[i]
                );
            }
        }
    }

    /// The variables invert the angles.
    #[test]
    fn variables_invert_angles() {
        let arm = PlanarArm::new(PlanarArmSpec {
            lengths: vec![1.0, 1.0],
            joint_min: Some(vec![-0.5, -2.0]),
            joint_max: Some(vec![1.5, 2.0]),
            ..PlanarArmSpec::default()
        })
        .unwrap();
        let prob = problem(&arm, 1, Criterion::D);
        let q = vec![0.7, -1.9];
        let back = prob.angles(&prob.variables(&q));
        assert!((back[0] - 0.7).abs() < 1e-12 && (back[1] + 1.9).abs() < 1e-12);
    }
}
