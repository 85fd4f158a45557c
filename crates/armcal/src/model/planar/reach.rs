//! What a (calibrated) planar arm can reach: its link vectors, the radii of its
//! workspace annulus proven by branch and bound, and the enclosure of the end-effector
//! over a box of joint angles that makes a posture search complete.
//!
//! With the calibrated link vectors z_k = (l_k + Δl_k)·e^{iΔθ_k} and the base b, the
//! end-effector is u(q) = b + Σ_k z_k·e^{iθ_k(q)}, θ_k = q_1 + … + q_k
//! (`docs/theory.md` §2).
//!
//! - **Radii.** |u − b|² = Re(e·H·eᴴ) with H_cc' = z_c·z̄_c' is a trigonometric quadratic
//!   form in q_2..q_n (q_1 only turns the arm), so its maximum and minimum over the
//!   joint box are bounded rigorously by `trig_bound`. Over a connected box the
//!   distance takes every value between them, so the reachable set lies in the annulus
//!   `inner ≤ |u − b| ≤ outer`, and is the whole annulus when q_1 turns freely. Without
//!   limits, outer = Σ|z_k| and inner = max(0, 2·max|z_k| − Σ|z_k|).
//! - **Enclosure.** On a cell c ± h of joint angles, |e^{iθ_k(q)} − e^{iθ_k(c)}| ≤
//!   2·sin(min(H_k, π)/2) with H_k = h_1 + … + h_k, so
//!   |u(q) − u(c)| ≤ Σ_k |z_k|·2·sin(min(H_k, π)/2). A cell whose centre lies farther
//!   than that from a target cannot reach it.

use std::f64::consts::PI;

use nalgebra::DMatrix;
use num_complex::Complex64;

use crate::model::planar::arm::PlanarArm;

use crate::model::planar::geometric_errors::GeometricErrors;

use crate::model::joint::JointRange;
use crate::model::planar::trig_bound::{self, Budget, TrigForm};

/// The link vectors of an arm: z_k = (l_k + Δl_k)·e^{iΔθ_k} and the base b.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkVectors {
    /// z_1..z_n.
    pub z: Vec<Complex64>,
    /// The base position b = x₀ + i·y₀.
    pub base: Complex64,
}

impl LinkVectors {
    /// The calibrated link vectors of `arm` with `errors` (the nominal arm for `None`).
    pub fn new(arm: &PlanarArm, errors: Option<&GeometricErrors>) -> LinkVectors {
        let zero = GeometricErrors::zero(arm.n());
        let e = errors.unwrap_or(&zero);
        let dtheta = e.dtheta();
        let z = arm
            .lengths()
            .iter()
            .zip(&e.dl)
            .zip(&dtheta)
            .map(|((l, dl), t)| Complex64::from_polar(l + dl, *t))
            .collect();
        let b = e.base.unwrap_or([0.0, 0.0]);
        LinkVectors {
            z,
            base: Complex64::new(b[0], b[1]),
        }
    }

    /// Number of links.
    pub fn n(&self) -> usize {
        self.z.len()
    }

    /// The end-effector u(q) = b + Σ z_k e^{iθ_k}.
    pub fn position(&self, q: &[f64]) -> Complex64 {
        let mut th = 0.0;
        let mut u = self.base;
        for (z, &a) in self.z.iter().zip(q) {
            th += a;
            u += z * Complex64::from_polar(1.0, th);
        }
        u
    }

    /// The end-effector and its joint Jacobian ∂u/∂q_j = i·Σ_{k≥j} z_k e^{iθ_k}.
    pub fn position_jacobian(&self, q: &[f64], jac: &mut [Complex64]) -> Complex64 {
        let n = self.n();
        let mut th = 0.0;
        let mut terms = vec![Complex64::new(0.0, 0.0); n];
        for k in 0..n {
            th += q[k];
            terms[k] = self.z[k] * Complex64::from_polar(1.0, th);
        }
        let mut tail = Complex64::new(0.0, 0.0);
        for k in (0..n).rev() {
            tail += terms[k];
            jac[k] = Complex64::new(0.0, 1.0) * tail;
        }
        self.base + tail
    }

    /// The scale of the problem: Σ|z_k| + |b|, to which every tolerance is relative.
    pub fn scale(&self) -> f64 {
        self.z.iter().map(|z| z.norm()).sum::<f64>() + self.base.norm()
    }

    /// A radius R with |u(q) − u(c)| ≤ R for every q in the cell c ± `half`
    /// (module documentation).
    pub fn enclosure_radius(&self, half: &[f64]) -> f64 {
        let mut h = 0.0;
        let mut r = 0.0;
        for (z, &hj) in self.z.iter().zip(half) {
            h += hj;
            r += z.norm() * 2.0 * (0.5 * h.min(PI)).sin();
        }
        r
    }
}

/// False only when no posture of the cell (`center` ± `half` for the joints `dims`,
/// the other joints at 0) puts the nominal end-effector in `region`: with the
/// enclosure radius R the tip lies in the disk around u(centre); when joint 1 is not
/// among `dims` it turns that disk about the base, sweeping an annulus, and a box
/// meets the annulus iff their distance ranges from the base overlap (the box is
/// connected); with joint 1 limited to `q1_range`, the directions must overlap too. A
/// conservative test: it may keep a cell that misses the region, never drop one that
/// meets it.
pub(crate) fn cell_meets_region(
    lv: &LinkVectors,
    region: &crate::model::planar::arm::Region,
    q1_range: Option<JointRange>,
    dims: &[usize],
    center: &[f64],
    half: &[f64],
) -> bool {
    let n = lv.n();
    let mut q = vec![0.0; n];
    let mut h = vec![0.0; n];
    for (a, &j) in dims.iter().enumerate() {
        q[j] = center[a];
        h[j] = half[a];
    }
    let u = lv.position(&q) - lv.base;
    let r = lv.enclosure_radius(&h);
    // Distance from a point to the box, and the box's distance range from the base.
    let clamp = |v: f64, lo: f64, hi: f64| v.max(lo).min(hi);
    if dims.first() == Some(&0) {
        let dx = u.re - clamp(u.re, region.x[0], region.x[1]);
        let dy = u.im - clamp(u.im, region.y[0], region.y[1]);
        return dx.hypot(dy) <= r * (1.0 + 1e-12) + 1e-12;
    }
    let near = clamp(0.0, region.x[0], region.x[1]).hypot(clamp(0.0, region.y[0], region.y[1]));
    let far = region.x[0]
        .abs()
        .max(region.x[1].abs())
        .hypot(region.y[0].abs().max(region.y[1].abs()));
    let (lo, hi) = (u.norm() - r, u.norm() + r);
    if !(hi >= near * (1.0 - 1e-12) && lo <= far * (1.0 + 1e-12)) {
        return false;
    }
    // Directions: a limited joint 1 turns the disk only through its range, so the tip's
    // direction lies in arg u ± asin(R/|u|) + [q1_min, q1_max]; the box, which does
    // not hold the base, is seen from it within the interval spanned by its corners.
    let Some(q1) = q1_range.filter(|l| !l.is_full()) else {
        return true;
    };
    let contains_base = region.x[0] <= 0.0 && region.x[1] >= 0.0 && region.y[0] <= 0.0 && region.y[1] >= 0.0;
    if contains_base || r >= u.norm() {
        return true;
    }
    let spread = (r / u.norm()).asin();
    let (a0, a1) = (u.arg() - spread + q1.min, u.arg() + spread + q1.max);
    if a1 - a0 >= 2.0 * PI {
        return true;
    }
    let centre = (0.5 * (region.y[0] + region.y[1])).atan2(0.5 * (region.x[0] + region.x[1]));
    let corners = [
        (region.x[0], region.y[0]),
        (region.x[0], region.y[1]),
        (region.x[1], region.y[0]),
        (region.x[1], region.y[1]),
    ];
    let rel = |x: f64, y: f64| crate::model::joint::wrap_pi(y.atan2(x) - centre);
    let b0 = corners.iter().map(|&(x, y)| rel(x, y)).fold(f64::INFINITY, f64::min) + centre;
    let b1 = corners
        .iter()
        .map(|&(x, y)| rel(x, y))
        .fold(f64::NEG_INFINITY, f64::max)
        + centre;
    // Do [a0, a1] and [b0, b1] overlap modulo 2π?
    let eps = 1e-12;
    (-2..=2).any(|k| {
        let s = 2.0 * PI * k as f64;
        a0 + s <= b1 + eps && b0 <= a1 + s + eps
    })
}

/// The four constraints g ≤ 0 of the region on the nominal end-effector, for the
/// joints `dims` at `x` (the others at 0): x_min − x, x − x_max, y_min − y, y − y_max,
/// each with its gradient (∂x/∂q_j = −Σ_{k≥j} |z_k| sin θ_k, ∂y/∂q_j = Σ_{k≥j} |z_k| cos θ_k
/// for the nominal z_k = l_k).
pub(crate) fn region_constraints(
    lv: &LinkVectors,
    region: &crate::model::planar::arm::Region,
    dims: &[usize],
    x: &[f64],
) -> Vec<(f64, Vec<f64>)> {
    let n = lv.n();
    let mut q = vec![0.0; n];
    for (a, &j) in dims.iter().enumerate() {
        q[j] = x[a];
    }
    let mut jac = vec![Complex64::new(0.0, 0.0); n];
    let u = lv.position_jacobian(&q, &mut jac) - lv.base;
    let dx: Vec<f64> = dims.iter().map(|&j| jac[j].re).collect();
    let dy: Vec<f64> = dims.iter().map(|&j| jac[j].im).collect();
    let neg = |v: &[f64]| v.iter().map(|a| -a).collect::<Vec<f64>>();
    vec![
        (region.x[0] - u.re, neg(&dx)),
        (u.re - region.x[1], dx.clone()),
        (region.y[0] - u.im, neg(&dy)),
        (u.im - region.y[1], dy.clone()),
    ]
}

/// M_ab ≥ |∂²g/∂q_a∂q_b| for the region constraints: Σ_{k ≥ max(j_a, j_b)} |z_k|.
pub(crate) fn region_constraint_hessian(lv: &LinkVectors, dims: &[usize]) -> Vec<Vec<f64>> {
    dims.iter()
        .map(|&ja| {
            dims.iter()
                .map(|&jb| lv.z[ja.max(jb)..].iter().map(|z| z.norm()).sum())
                .collect()
        })
        .collect()
}

/// The radii of the annulus that contains every reachable end-effector position, as
/// distances from the base.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Radii {
    /// A proven lower bound on |u − b| over the joint box (tight to `tolerance`).
    pub inner: f64,
    /// A proven upper bound on |u − b| over the joint box (tight to `tolerance`).
    pub outer: f64,
    /// The largest gap between each bound and a radius attained by some posture.
    pub tolerance: f64,
}

/// The radii of the reachable annulus of `arm` with `errors` under its joint limits
/// (module documentation): closed forms without limits on q_2..q_n, branch and bound
/// with a relative tolerance of 1e-8 on the squared radii otherwise, within 300 000
/// cells per radius.
pub fn radii(arm: &PlanarArm, errors: Option<&GeometricErrors>) -> Radii {
    radii_within(arm, errors, 300_000)
}

/// [`radii`] within `max_cells` cells per radius: fewer cells give looser, still
/// proven, bounds ([`Radii::tolerance`] says how loose).
pub fn radii_within(arm: &PlanarArm, errors: Option<&GeometricErrors>, max_cells: usize) -> Radii {
    let lv = LinkVectors::new(arm, errors);
    let norms: Vec<f64> = lv.z.iter().map(|z| z.norm()).collect();
    let sum: f64 = norms.iter().sum();
    let n = arm.n();
    if n == 1 || arm.limits()[1..].iter().all(JointRange::is_full) {
        let longest = norms.iter().copied().fold(0.0, f64::max);
        return Radii {
            inner: (2.0 * longest - sum).max(0.0),
            outer: sum,
            tolerance: 0.0,
        };
    }
    let h = DMatrix::from_fn(n, n, |c, c2| lv.z[c] * lv.z[c2].conj());
    let dims: Vec<usize> = (1..n).collect();
    let box_ranges = trig_bound::ranges(arm.limits(), &dims);
    // Tolerance on the squared radius: 1e-8·Σ|z|², so radii to about 1e-8 of the reach
    // (or √(1e-8) of it for an inner radius near 0); a budget that runs out still
    // leaves proven, only looser, bounds.
    let tol = 1e-8 * sum * sum;
    let budget = Budget::cells(max_cells);
    let far = trig_bound::max_bound(&TrigForm::new(&h, n, false, dims.clone()), &box_ranges, tol, &budget);
    let neg = -h;
    let near = trig_bound::max_bound_capped(
        &TrigForm::new(&neg, n, false, dims),
        &box_ranges,
        tol,
        0.0,
        &budget,
        None,
        f64::NEG_INFINITY,
    );
    let outer = far.upper.max(0.0).sqrt().min(sum);
    let inner = (-near.upper).max(0.0).sqrt();
    let attained_outer = far.best.max(0.0).sqrt();
    let attained_inner = (-near.best).max(0.0).sqrt();
    Radii {
        inner,
        outer,
        tolerance: (outer - attained_outer).max(attained_inner - inner).max(0.0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::planar::arm::PlanarArmSpec;
    use rand::{Rng, SeedableRng};

    /// The radii enclose every sampled posture and are attained to within 1e-6 of the
    /// reach; the enclosure radius bounds every sampled displacement in a cell.
    #[test]
    fn radii_and_enclosure_hold_on_samples() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for trial in 0..12 {
            let n = 2 + trial % 4;
            let lengths: Vec<f64> = (0..n).map(|_| rng.random_range(50.0..300.0)).collect();
            let w: Vec<f64> = (0..n).map(|_| rng.random_range(0.3..2.8)).collect();
            let arm = PlanarArm::new(PlanarArmSpec {
                lengths,
                joint_min: Some(w.iter().map(|x| -x).collect()),
                joint_max: Some(w.clone()),
                ..PlanarArmSpec::default()
            })
            .unwrap();
            let r = radii(&arm, None);
            let lv = LinkVectors::new(&arm, None);
            let mut lo = f64::INFINITY;
            let mut hi: f64 = 0.0;
            for _ in 0..50_000 {
                let q: Vec<f64> = w.iter().map(|&x| rng.random_range(-x..=x)).collect();
                let d = (lv.position(&q) - lv.base).norm();
                assert!(
                    d <= r.outer + 1e-9 && d >= r.inner - 1e-9,
                    "{d} outside [{}, {}]",
                    r.inner,
                    r.outer
                );
                lo = lo.min(d);
                hi = hi.max(d);
            }
            let reach = arm.reach();
            // The bounds are attained to within the stated tolerance: 1e-8 of reach² on
            // the squared radius, so 1e-4·reach for an inner radius near 0.
            assert!(
                r.tolerance <= 1e-4 * reach,
                "n = {n}, widths {w:?}: {r:?}, reach {reach}"
            );
            assert!(
                r.inner == 0.0 || r.tolerance <= 1e-8 * reach * reach / r.inner.max(1e-300),
                "{r:?}"
            );
            assert!(hi <= r.outer && lo >= r.inner);
            let c: Vec<f64> = w.iter().map(|&x| rng.random_range(-x..=x)).collect();
            let half: Vec<f64> = (0..n).map(|_| rng.random_range(0.0..0.5)).collect();
            let rad = lv.enclosure_radius(&half);
            let uc = lv.position(&c);
            for _ in 0..2000 {
                let q: Vec<f64> = c
                    .iter()
                    .zip(&half)
                    .map(|(a, h)| a + rng.random_range(-h..=*h))
                    .collect();
                assert!((lv.position(&q) - uc).norm() <= rad + 1e-9);
            }
        }
    }

    /// The joint Jacobian of the link vectors against central finite differences.
    #[test]
    fn position_jacobian_matches_finite_differences() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        let arm = PlanarArm::with_lengths(&[3.0, 2.0, 1.5, 1.0, 0.7]).unwrap();
        let e = GeometricErrors {
            dl: vec![0.1, -0.05, 0.02, 0.0, 0.03],
            dq: vec![0.01, -0.02, 0.03, 0.0, 0.01],
            base: Some([0.5, -0.2]),
        };
        let lv = LinkVectors::new(&arm, Some(&e));
        let q: Vec<f64> = (0..5).map(|_| rng.random_range(-PI..PI)).collect();
        let mut jac = vec![Complex64::new(0.0, 0.0); 5];
        let u = lv.position_jacobian(&q, &mut jac);
        assert!((u - lv.position(&q)).norm() < 1e-12);
        for j in 0..5 {
            let mut qp = q.clone();
            qp[j] += 1e-6;
            let mut qm = q.clone();
            qm[j] -= 1e-6;
            let fd = (lv.position(&qp) - lv.position(&qm)) / 2e-6;
            assert!((fd - jac[j]).norm() < 1e-7, "joint {j}");
        }
    }

    /// The region test never drops a cell that holds a feasible posture: over random
    /// arms, boxes and cells, any sampled posture of a dropped cell misses the region.
    #[test]
    fn region_cells_are_dropped_only_when_they_miss_the_region() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
        for trial in 0..200 {
            let n = 2 + trial % 3;
            let lengths: Vec<f64> = (0..n).map(|_| rng.random_range(50.0..200.0)).collect();
            let lv = LinkVectors::new(&PlanarArm::with_lengths(&lengths).unwrap(), None);
            let (cx, cy) = (rng.random_range(-300.0..300.0), rng.random_range(-300.0..300.0));
            let h = rng.random_range(10.0..100.0);
            let region = crate::model::planar::arm::Region {
                x: [cx - h, cx + h],
                y: [cy - h, cy + h],
            };
            // Joint 1 among the variables (a base offset), or turning freely within a
            // limited range.
            let with_q1 = trial % 2 == 0;
            let dims: Vec<usize> = if with_q1 { (0..n).collect() } else { (1..n).collect() };
            let q1 = JointRange { min: -1.0, max: 1.5 };
            let center: Vec<f64> = dims.iter().map(|_| rng.random_range(-PI..PI)).collect();
            let half: Vec<f64> = dims.iter().map(|_| rng.random_range(0.0..0.6)).collect();
            if cell_meets_region(&lv, &region, Some(q1), &dims, &center, &half) {
                continue;
            }
            for _ in 0..2000 {
                let mut q = vec![0.0; n];
                for (a, &j) in dims.iter().enumerate() {
                    q[j] = center[a] + rng.random_range(-half[a]..=half[a]);
                }
                if !with_q1 {
                    q[0] = rng.random_range(q1.min..=q1.max);
                }
                let u = lv.position(&q);
                assert!(
                    !region.contains([u.re, u.im]),
                    "trial {trial}: a dropped cell reaches the region at {q:?}"
                );
            }
        }
    }

    /// The region constraints' gradients against central finite differences.
    #[test]
    fn region_constraint_gradients_match_finite_differences() {
        let lv = LinkVectors::new(&PlanarArm::with_lengths(&[3.0, 2.0, 1.0]).unwrap(), None);
        let region = crate::model::planar::arm::Region {
            x: [0.5, 2.0],
            y: [-1.0, 1.0],
        };
        let dims = [0usize, 1, 2];
        let x = [0.3, -0.7, 1.1];
        let c = region_constraints(&lv, &region, &dims, &x);
        for a in 0..3 {
            let mut xp = x;
            xp[a] += 1e-6;
            let mut xm = x;
            xm[a] -= 1e-6;
            let (cp, cm) = (
                region_constraints(&lv, &region, &dims, &xp),
                region_constraints(&lv, &region, &dims, &xm),
            );
            for i in 0..4 {
                let fd = (cp[i].0 - cm[i].0) / 2e-6;
                assert!((fd - c[i].1[a]).abs() < 1e-6, "constraint {i}, joint {a}");
            }
        }
    }
}
