//! The planar exact design by coordinate exchange on the complex information
//! G = EᴴE: each pose's joints move in turn to the best value of a line search; moving
//! one pose is the rank-2 change G' = G − eᴴe + e'ᴴe', so det G' and G'⁻¹ follow from
//! the matrix determinant lemma and Sherman–Morrison at O(p²). The planar fast path of
//! [`crate::design::exchange`].

use std::f64::consts::PI;
use std::sync::atomic::Ordering as AtomicOrdering;

use nalgebra::DMatrix;
use num_complex::Complex64;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::design::exchange::best_start;
use crate::design::options::*;
use crate::error::infeasibility::Infeasibility;
use crate::error::{Error, OptionsError, Result};
use crate::information::design_row;
use crate::information::planar::criteria::{a_value, e_value, g_value, log_det, Criterion};
use crate::model::joint::wrap_pi;
use crate::model::plan::Plan;
use crate::model::planar::arm::PlanarArm;
use crate::model::planar::feasible::Feasible;

/// The coordinate-exchange state of one start.
pub(super) struct Exchange<'a> {
    arm: &'a PlanarArm,
    feas: Feasible<'a>,
    criterion: Criterion,
    candidates: &'a [Vec<Complex64>],
    pc: usize,
    q: Vec<Vec<f64>>,
    e: Vec<Vec<Complex64>>,
    g: DMatrix<Complex64>,
    b: DMatrix<Complex64>,
}

impl<'a> Exchange<'a> {
    fn new(arm: &'a PlanarArm, criterion: Criterion, candidates: &'a [Vec<Complex64>], q: Vec<Vec<f64>>) -> Self {
        let pc = arm.complex_params();
        let e: Vec<Vec<Complex64>> = q
            .iter()
            .map(|qq| {
                let mut r = vec![Complex64::new(0.0, 0.0); pc];
                design_row(arm, qq, &mut r);
                r
            })
            .collect();
        let mut x = Exchange {
            arm,
            feas: Feasible::new(arm),
            criterion,
            candidates,
            pc,
            q,
            e,
            g: DMatrix::zeros(pc, pc),
            b: DMatrix::zeros(pc, pc),
        };
        x.refresh();
        x
    }

    /// Recomputes G and G⁻¹ from scratch (a small ridge keeps a singular start usable).
    fn refresh(&mut self) {
        let pc = self.pc;
        let mut g = DMatrix::<Complex64>::zeros(pc, pc);
        for r in &self.e {
            for j in 0..pc {
                for k in 0..pc {
                    g[(j, k)] += r[j].conj() * r[k];
                }
            }
        }
        self.g = g;
        self.b = match self.g.clone().cholesky() {
            Some(c) => c.inverse(),
            None => {
                // A singular start: a small ridge keeps the updates defined until the
                // exchange has made G regular.
                let mut gg = self.g.clone();
                for i in 0..pc {
                    gg[(i, i)] += 1e-9 * self.e.len() as f64;
                }
                gg.cholesky()
                    .map(|c| c.inverse())
                    .unwrap_or_else(|| DMatrix::identity(pc, pc))
            }
        };
    }

    /// The criterion value to maximise for an information matrix.
    fn value_of(&self, g: &DMatrix<Complex64>) -> f64 {
        match self.criterion {
            Criterion::D => log_det(g),
            Criterion::A => -a_value(g),
            Criterion::E => e_value(g),
            Criterion::G | Criterion::Test => -g_value(g, self.candidates),
        }
    }

    fn value(&self) -> f64 {
        self.value_of(&self.g)
    }

    /// Is pose `q` feasible? Without a base offset only the relative joints matter and
    /// q_1 is chosen at the end.
    fn feasible(&self, q: &[f64]) -> bool {
        if self.arm.base_offset() {
            self.feas.contains(q)
        } else {
            self.feas.relative_feasible(q)
        }
    }

    /// The new design row for pose i with joint j moved by δ: columns of links ≥ j turn
    /// by e^{iδ}.
    fn moved_row(&self, i: usize, j: usize, delta: f64) -> Vec<Complex64> {
        let w = Complex64::from_polar(1.0, delta);
        let mut r = self.e[i].clone();
        for v in r.iter_mut().take(self.arm.n()).skip(j) {
            *v *= w;
        }
        r
    }

    /// det(G')/det(G) for replacing row e by e' (rank-2 matrix determinant lemma):
    /// (1 + e'Be'ᴴ)(1 − eBeᴴ) + |e'Beᴴ|².
    fn det_ratio(&self, e_old: &[Complex64], e_new: &[Complex64]) -> f64 {
        let bn = mul(&self.b, e_new);
        let nn = dot(e_new, &bn).re;
        let on = dot(e_old, &bn); // e·B·e′ᴴ = conj(e′·B·eᴴ)
        let oo = dot(e_old, &mul(&self.b, e_old)).re;
        (1.0 + nn) * (1.0 - oo) + on.norm_sqr()
    }

    /// tr(G'⁻¹) for replacing row e by e', in O(p²) by two Sherman–Morrison steps:
    /// adding e' gives B₁ = B − (Be′ᴴ)(e′B)/(1 + e′Be′ᴴ) with
    /// tr B₁ = tr B − ‖Be′ᴴ‖²/(1 + e′Be′ᴴ); removing e then adds
    /// ‖B₁eᴴ‖²/(1 − eB₁eᴴ), where B₁eᴴ = Beᴴ − Be′ᴴ·(e′Beᴴ)/(1 + e′Be′ᴴ).
    fn trace_after(&self, e_old: &[Complex64], e_new: &[Complex64]) -> f64 {
        let bn = mul(&self.b, e_new);
        let bo = mul(&self.b, e_old);
        let d_nn = 1.0 + dot(e_new, &bn).re;
        let tr_b: f64 = (0..self.pc).map(|k| self.b[(k, k)].re).sum();
        let norm2 = |v: &[Complex64]| v.iter().map(|c| c.norm_sqr()).sum::<f64>();
        let tr1 = tr_b - norm2(&bn) / d_nn;
        let c = dot(e_new, &bo); // e′·B·eᴴ
        let b1o: Vec<Complex64> = bo.iter().zip(&bn).map(|(o, nv)| o - nv * (c / d_nn)).collect();
        let d_oo = 1.0 - (dot(e_old, &bo).re - c.norm_sqr() / d_nn);
        if d_oo <= 1e-12 {
            return f64::INFINITY; // removing the pose would make G singular
        }
        tr1 + norm2(&b1o) / d_oo
    }

    /// The closed-form best δ for D along joint j of pose i: the ratio is
    /// const + 2·Re(e^{iδ}K), maximal at δ = −arg K.
    fn d_optimal_delta(&self, i: usize, j: usize) -> f64 {
        let e = &self.e[i];
        let n = self.arm.n();
        let mut a = e.clone();
        let mut bvec = vec![Complex64::new(0.0, 0.0); self.pc];
        for k in j..n {
            bvec[k] = e[k];
            a[k] = Complex64::new(0.0, 0.0);
        }
        let ba = mul(&self.b, &a);
        let be = mul(&self.b, e);
        let c1 = dot(&bvec, &ba); // b·B·aᴴ (as Σ conj(b)… see dot)
        let d = dot(e, &be).re;
        let beta0 = dot(&a, &be);
        let beta1 = dot(&bvec, &be);
        // With w = e^{iδ}: e'Be'ᴴ = const + 2Re(w·c1) and e'Beᴴ = β₀ + w·β₁, so the
        // ratio is const + 2Re(w·K).
        let k = c1 * (1.0 - d) + beta1 * beta0.conj();
        -k.arg()
    }

    /// Applies the move: Sherman–Morrison for adding e'ᴴe' and removing eᴴe, O(p²).
    fn apply(&mut self, i: usize, j: usize, delta: f64, new_q: f64) {
        let e_new = self.moved_row(i, j, delta);
        let e_old = std::mem::replace(&mut self.e[i], e_new.clone());
        self.q[i][j] = new_q;
        for a in 0..self.pc {
            for c in 0..self.pc {
                self.g[(a, c)] += e_new[a].conj() * e_new[c] - e_old[a].conj() * e_old[c];
            }
        }
        sherman_morrison(&mut self.b, &e_new, 1.0);
        sherman_morrison(&mut self.b, &e_old, -1.0);
    }

    /// One line search on joint j of pose i; returns the improvement made.
    fn line_search(&mut self, i: usize, j: usize, rng: &mut ChaCha8Rng) -> f64 {
        let lim = self.arm.limits()[j];
        let cur = self.q[i][j];
        let mut cands: Vec<f64> = Vec::with_capacity(40);
        let grid = 24;
        for t in 0..grid {
            let v = if lim.is_full() {
                -PI + 2.0 * PI * (t as f64 + rng.random::<f64>()) / grid as f64
            } else {
                lim.min + lim.width() * t as f64 / (grid - 1) as f64
            };
            cands.push(v);
        }
        if self.criterion == Criterion::D {
            let star = cur + self.d_optimal_delta(i, j);
            cands.push(if lim.is_full() {
                wrap_pi(star)
            } else {
                star.clamp(lim.min, lim.max)
            });
        }
        for h in [1e-2, 1e-3] {
            cands.push(if lim.is_full() {
                wrap_pi(cur + h)
            } else {
                (cur + h).min(lim.max)
            });
            cands.push(if lim.is_full() {
                wrap_pi(cur - h)
            } else {
                (cur - h).max(lim.min)
            });
        }
        let base_val = self.value();
        let score = |x: &Self, v: f64| -> Option<f64> {
            let mut qq = x.q[i].clone();
            qq[j] = v;
            if !x.feasible(&qq) {
                return None;
            }
            let e_new = x.moved_row(i, j, v - cur);
            Some(match x.criterion {
                Criterion::D => {
                    let r = x.det_ratio(&x.e[i], &e_new);
                    if r > 0.0 {
                        base_val + r.ln()
                    } else {
                        f64::NEG_INFINITY
                    }
                }
                Criterion::A => -x.trace_after(&x.e[i], &e_new),
                _ => {
                    let mut g = x.g.clone();
                    let e_old = &x.e[i];
                    for a in 0..x.pc {
                        for c in 0..x.pc {
                            g[(a, c)] += e_new[a].conj() * e_new[c] - e_old[a].conj() * e_old[c];
                        }
                    }
                    x.value_of(&g)
                }
            })
        };
        let mut best = (base_val, cur);
        for &v in &cands {
            if let Some(s) = score(self, v) {
                if s > best.0 + 1e-14 * best.0.abs().max(1.0) {
                    best = (s, v);
                }
            }
        }
        // Golden-section refinement around the best point for the non-closed-form criteria.
        if self.criterion != Criterion::D && best.1 != cur {
            let span = if lim.is_full() { 2.0 * PI } else { lim.width() } / grid as f64;
            let (mut lo, mut hi) = (best.1 - span, best.1 + span);
            if !lim.is_full() {
                lo = lo.max(lim.min);
                hi = hi.min(lim.max);
            }
            let gr = 0.5 * (5f64.sqrt() - 1.0);
            for _ in 0..16 {
                let x1 = hi - gr * (hi - lo);
                let x2 = lo + gr * (hi - lo);
                let f1 = score(self, if lim.is_full() { wrap_pi(x1) } else { x1 }).unwrap_or(f64::NEG_INFINITY);
                let f2 = score(self, if lim.is_full() { wrap_pi(x2) } else { x2 }).unwrap_or(f64::NEG_INFINITY);
                if f1 > f2 {
                    hi = x2;
                } else {
                    lo = x1;
                }
                let mid = 0.5 * (lo + hi);
                let mid = if lim.is_full() { wrap_pi(mid) } else { mid };
                if let Some(s) = score(self, mid) {
                    if s > best.0 {
                        best = (s, mid);
                    }
                }
            }
        }
        if best.1 != cur {
            self.apply(i, j, best.1 - cur, best.1);
            best.0 - base_val
        } else {
            0.0
        }
    }
}

#[inline]
pub(super) fn mul(b: &DMatrix<Complex64>, e: &[Complex64]) -> Vec<Complex64> {
    // B·eᴴ as a column: (B·eᴴ)_j = Σ_k B_jk·conj(e_k).
    let p = e.len();
    (0..p).map(|j| (0..p).map(|k| b[(j, k)] * e[k].conj()).sum()).collect()
}

#[inline]
pub(super) fn dot(e: &[Complex64], v: &[Complex64]) -> Complex64 {
    // e·v = Σ_j e_j·v_j, so dot(e, mul(B, f)) = e·B·fᴴ.
    e.iter().zip(v).map(|(a, b)| a * b).sum()
}

/// B ← (G ± eᴴe)⁻¹ from B = G⁻¹ by Sherman–Morrison: B ∓ (B eᴴ)(e B)/(1 ± e B eᴴ).
pub(super) fn sherman_morrison(b: &mut DMatrix<Complex64>, e: &[Complex64], sign: f64) {
    let be = mul(b, e); // B eᴴ (column)
    let denom = 1.0 + sign * dot(e, &be).re;
    let p = e.len();
    // e B (row) = (B eᴴ)ᴴ since B is Hermitian.
    for j in 0..p {
        for k in 0..p {
            let v = be[j] * be[k].conj() * (sign / denom);
            b[(j, k)] -= v;
        }
    }
}

pub(super) fn candidates_for_g(arm: &PlanarArm, seed: u64) -> Vec<Vec<Complex64>> {
    let feas = Feasible::new(arm);
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x9e37);
    let pc = arm.complex_params();
    (0..400)
        .filter_map(|_| feas.sample(&mut rng, 10_000))
        .map(|q| {
            let mut r = vec![Complex64::new(0.0, 0.0); pc];
            design_row(arm, &q, &mut r);
            r
        })
        .collect()
}

/// Numerical exact design by coordinate exchange from `opts.starts` random feasible
/// starts (each on its own random stream, so the result does not depend on threads).
pub fn optimize(arm: &PlanarArm, m: usize, opts: &DesignOptions) -> Result<Plan> {
    optimize_inner(arm, m, opts, &std::sync::atomic::AtomicUsize::new(0))
}

pub(super) fn optimize_inner(
    arm: &PlanarArm,
    m: usize,
    opts: &DesignOptions,
    work: &std::sync::atomic::AtomicUsize,
) -> Result<Plan> {
    if opts.criterion == Criterion::Test {
        return Err(
            OptionsError::Conflict("the test-pose criterion needs test poses: use optimize_for_test_poses").into(),
        );
    }
    let candidates = if opts.criterion == Criterion::G {
        candidates_for_g(arm, opts.seed)
    } else {
        Vec::new()
    };
    optimize_counted(arm, m, opts, candidates, work)
}

/// Numerical exact design for the test-pose criterion (docs/theory.md §5): minimises the
/// largest predicted end-effector variance over the test poses `test`, under the
/// full-rank constraint (a singular G scores −∞, so every accepted plan identifies
/// all parameters).
pub fn optimize_for_test_poses(arm: &PlanarArm, m: usize, opts: &DesignOptions, test: &Plan) -> Result<Plan> {
    test.check(arm)?;
    let pc = arm.complex_params();
    let rows = test
        .poses()
        .map(|q| {
            let mut r = vec![Complex64::new(0.0, 0.0); pc];
            design_row(arm, q, &mut r);
            r
        })
        .collect();
    let o = DesignOptions {
        criterion: Criterion::Test,
        ..*opts
    };
    optimize_with(arm, m, &o, rows)
}

pub(super) fn optimize_with(
    arm: &PlanarArm,
    m: usize,
    opts: &DesignOptions,
    candidates: Vec<Vec<Complex64>>,
) -> Result<Plan> {
    optimize_counted(arm, m, opts, candidates, &std::sync::atomic::AtomicUsize::new(0))
}

/// [`optimize_with`], adding the number of line searches done to `work` (a sum over the
/// starts, so the same whatever the thread count).
pub(super) fn optimize_counted(
    arm: &PlanarArm,
    m: usize,
    opts: &DesignOptions,
    candidates: Vec<Vec<Complex64>>,
    work: &std::sync::atomic::AtomicUsize,
) -> Result<Plan> {
    opts.validate()?;
    let n = arm.n();
    let feas = Feasible::new(arm);
    let first = usize::from(!arm.base_offset());
    let results: Vec<Option<(f64, Vec<Vec<f64>>)>> = (0..opts.starts)
        .into_par_iter()
        .map(|s| {
            let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
            rng.set_stream(1000 + s as u64);
            let q: Option<Vec<Vec<f64>>> = (0..m).map(|_| feas.sample(&mut rng, 100_000)).collect();
            let mut x = Exchange::new(arm, opts.criterion, &candidates, q?);
            let mut prev = x.value();
            for _sweep in 0..opts.max_sweeps {
                for i in 0..m {
                    for j in first..n {
                        x.line_search(i, j, &mut rng);
                    }
                }
                x.refresh();
                work.fetch_add(m * (n - first), AtomicOrdering::Relaxed);
                let v = x.value();
                if (v - prev).abs() <= opts.tolerance * prev.abs().max(1.0) {
                    prev = v;
                    break;
                }
                prev = v;
            }
            let mut rows = x.q;
            for q in rows.iter_mut() {
                for (j, a) in q.iter_mut().enumerate() {
                    if arm.limits()[j].is_full() {
                        *a = wrap_pi(*a);
                    }
                }
            }
            if !arm.base_offset() {
                spread_first_joint(arm, &mut rows).ok()?;
            }
            // All poses at once, the limits and the region kept exactly; the better
            // of the exchange's plan and the refined one is kept.
            if opts.refine {
                if let Some(r) = crate::design::planar::refine::refine(arm, &rows, opts.criterion) {
                    prev = Exchange::new(arm, opts.criterion, &candidates, r.clone()).value();
                    rows = r;
                }
            }
            Some((prev, rows))
        })
        .collect();
    let best = best_start(results).ok_or(Error::Infeasible(Infeasibility::NoFeasiblePose))?;
    Ok(Plan::from_rows(n, &best.1)?)
}

/// Chooses q_1 for every pose (it does not change G without a base offset): poses that
/// repeat the same relative configuration get rotations spread over the admissible
/// range, so that the measuring device sees distinct positions.
pub(super) fn spread_first_joint(arm: &PlanarArm, rows: &mut [Vec<f64>]) -> Result<()> {
    let feas = Feasible::new(arm);
    let key = |q: &[f64]| -> Vec<i64> { q[1..].iter().map(|a| (a * 1e6).round() as i64).collect() };
    let mut groups: std::collections::BTreeMap<Vec<i64>, Vec<usize>> = std::collections::BTreeMap::new();
    for (i, q) in rows.iter().enumerate() {
        groups.entry(key(q)).or_default().push(i);
    }
    let lim = arm.limits()[0];
    for members in groups.values() {
        let k = members.len();
        for (r, &i) in members.iter().enumerate() {
            let t = (r as f64 + 0.5) / k as f64;
            let q = &mut rows[i];
            q[0] = match arm.region() {
                Some(_) => feas
                    .choose_q1(q, t)
                    .ok_or(Error::Infeasible(Infeasibility::NoFeasiblePose))?,
                None if lim.is_full() => wrap_pi(2.0 * PI * (t - 0.5) * (1.0 - 1.0 / k as f64)),
                None => lim.min + t * lim.width(),
            };
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::information::Information;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use std::f64::consts::PI;

    /// A 4-link arm and m random poses.
    fn random_poses(seed: u64, m: usize) -> (PlanarArm, Vec<Vec<f64>>, ChaCha8Rng) {
        let arm = PlanarArm::with_lengths(&[3.0, 2.0, 1.5, 1.0]).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let q: Vec<Vec<f64>> = (0..m)
            .map(|_| (0..4).map(|_| rng.random_range(-PI..PI)).collect())
            .collect();
        (arm, q, rng)
    }

    fn max_abs_diff(a: &DMatrix<Complex64>, b: &DMatrix<Complex64>) -> f64 {
        (a - b).iter().map(|c| c.norm()).fold(0.0, f64::max)
    }

    /// The rank-1 Sherman–Morrison step, both signs, against the inverse from scratch.
    #[test]
    fn sherman_morrison_matches_the_inverse_of_the_updated_matrix() {
        let (arm, q, mut rng) = random_poses(11, 7);
        let x = Exchange::new(&arm, Criterion::A, &[], q);
        for sign in [1.0, -1.0] {
            for _ in 0..5 {
                // A row small enough that G − eᴴe stays positive definite.
                let e: Vec<Complex64> = (0..4)
                    .map(|_| Complex64::new(rng.random_range(-0.3..0.3), rng.random_range(-0.3..0.3)))
                    .collect();
                let mut g = x.g.clone();
                for a in 0..4 {
                    for c in 0..4 {
                        g[(a, c)] += e[a].conj() * e[c] * sign;
                    }
                }
                let mut b = x.b.clone();
                sherman_morrison(&mut b, &e, sign);
                let exact = g.clone().try_inverse().unwrap();
                let scale = exact.iter().map(|c| c.norm()).fold(0.0, f64::max);
                assert!(max_abs_diff(&b, &exact) < 1e-10 * scale, "sign {sign}");
            }
        }
    }

    /// A sequence of applied moves keeps G and B = G⁻¹ equal to their recomputation.
    #[test]
    fn applied_moves_keep_g_and_its_inverse_exact() {
        let (arm, q, mut rng) = random_poses(12, 9);
        let mut x = Exchange::new(&arm, Criterion::A, &[], q);
        for _ in 0..40 {
            let i = rng.random_range(0..9);
            let j = rng.random_range(0..4);
            let delta = rng.random_range(-1.0..1.0);
            let new_q = x.q[i][j] + delta;
            x.apply(i, j, delta, new_q);
        }
        let plan = Plan::from_rows(4, &x.q).unwrap();
        let g = Information::new(&arm, &plan).complex_matrix().clone();
        let scale_g = g.iter().map(|c| c.norm()).fold(0.0, f64::max);
        assert!(max_abs_diff(&x.g, &g) < 1e-10 * scale_g);
        let exact = g.try_inverse().unwrap();
        let scale_b = exact.iter().map(|c| c.norm()).fold(0.0, f64::max);
        assert!(max_abs_diff(&x.b, &exact) < 1e-8 * scale_b);
    }

    /// The O(p²) rank-2 formulas against recomputation from scratch.
    #[test]
    fn rank_two_updates_match_recomputation() {
        let arm = PlanarArm::with_lengths(&[3.0, 2.0, 1.5, 1.0]).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let q: Vec<Vec<f64>> = (0..9)
            .map(|_| (0..4).map(|_| rng.random_range(-PI..PI)).collect())
            .collect();
        let x = Exchange::new(&arm, Criterion::A, &[], q);
        for i in 0..9 {
            for j in 1..4 {
                let delta = rng.random_range(-2.0..2.0);
                let e_new = x.moved_row(i, j, delta);
                let mut g = x.g.clone();
                for a in 0..4 {
                    for c in 0..4 {
                        g[(a, c)] += e_new[a].conj() * e_new[c] - x.e[i][a].conj() * x.e[i][c];
                    }
                }
                let tr = a_value(&g);
                let fast = x.trace_after(&x.e[i], &e_new);
                assert!((fast - tr).abs() < 1e-9 * tr, "trace {fast} vs {tr}");
                let ratio = (log_det(&g) - log_det(&x.g)).exp();
                let fast = x.det_ratio(&x.e[i], &e_new);
                assert!((fast - ratio).abs() < 1e-9 * ratio, "det ratio {fast} vs {ratio}");
            }
        }
    }
}
