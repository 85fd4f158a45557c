//! The feasible set of poses: the joint box ∩ the measuring device's field of view.
//!
//! Without a base offset the first joint rotates the whole arm (docs/theory.md §4): it does
//! not change the information matrix, only where the end-effector is. With
//! w = Σ_k l_k e^{i(θ_k − q_1)} the nominal end-effector is e^{iq_1}·w, so for fixed
//! q_2..q_n the admissible q_1 form a union of intervals, computed here exactly from
//! the box edges.

use std::f64::consts::PI;

use num_complex::Complex64;
use rand::Rng;

use crate::model::planar::arm::PlanarArm;

use crate::model::joint::{wrap_pi, JointRange};
use crate::model::planar::kinematics::position;

/// The feasible poses of an arm.
#[derive(Debug, Clone, Copy)]
pub struct Feasible<'a> {
    arm: &'a PlanarArm,
}

impl<'a> Feasible<'a> {
    /// The feasible set of `arm`.
    pub fn new(arm: &'a PlanarArm) -> Self {
        Feasible { arm }
    }

    /// The arm.
    pub fn arm(&self) -> &'a PlanarArm {
        self.arm
    }

    /// True when every joint is within its limits and the nominal end-effector is in
    /// the region.
    pub fn contains(&self, q: &[f64]) -> bool {
        let lim_ok = !self.arm.has_limits() || q.iter().zip(self.arm.limits()).all(|(a, l)| l.contains(*a));
        lim_ok
            && self
                .arm
                .region()
                .is_none_or(|r| r.contains(position(self.arm, q, None)))
    }

    /// The end-effector relative to link 1's frame: w = Σ l_k e^{i(θ_k − q_1)}.
    fn relative_tip(&self, q: &[f64]) -> Complex64 {
        let mut theta = 0.0;
        let mut w = Complex64::new(0.0, 0.0);
        for (k, &l) in self.arm.lengths().iter().enumerate() {
            if k > 0 {
                theta += q[k];
            }
            w += Complex64::from_polar(l, theta);
        }
        w
    }

    /// The admissible values of q_1 for the other joints of `q` (q_1 itself is
    /// ignored), as disjoint intervals within joint 1's range.
    pub fn q1_intervals(&self, q: &[f64]) -> Vec<(f64, f64)> {
        let lim = self.arm.limits()[0];
        let (lo, hi) = if lim.is_full() { (-PI, PI) } else { (lim.min, lim.max) };
        let Some(region) = self.arm.region() else {
            return vec![(lo, hi)];
        };
        let w = self.relative_tip(q);
        let (r, phi) = (w.norm(), w.arg());
        // Candidate boundaries: where the circle of radius r crosses an edge of the box.
        let mut cuts = vec![lo, hi];
        let mut push = |psi: f64| {
            // ψ = q_1 + φ  ⇒  q_1 = ψ − φ, in every turn that meets [lo, hi].
            let base = psi - phi;
            for t in -2..=2 {
                let v = base + 2.0 * PI * t as f64;
                if v > lo && v < hi {
                    cuts.push(v);
                }
            }
        };
        if r > 0.0 {
            for x in region.x {
                if (x / r).abs() <= 1.0 {
                    let a = (x / r).acos();
                    push(a);
                    push(-a);
                }
            }
            for y in region.y {
                if (y / r).abs() <= 1.0 {
                    let a = (y / r).asin();
                    push(a);
                    push(PI - a);
                }
            }
        }
        cuts.sort_by(f64::total_cmp);
        let inside = |q1: f64| region.contains([r * (q1 + phi).cos(), r * (q1 + phi).sin()]);
        let mut out: Vec<(f64, f64)> = Vec::new();
        for w2 in cuts.windows(2) {
            let (a, b) = (w2[0], w2[1]);
            if b - a < 1e-15 {
                continue;
            }
            if inside(0.5 * (a + b)) {
                match out.last_mut() {
                    Some(last) if (last.1 - a).abs() < 1e-12 => last.1 = b,
                    _ => out.push((a, b)),
                }
            }
        }
        out
    }

    /// A feasible q_1 for the other joints of `q`: the point of the widest admissible
    /// interval at fraction `t` ∈ [0, 1] of its width (t = 0.5 is the largest margin),
    /// or `None` when no rotation puts the end-effector in the region.
    pub fn choose_q1(&self, q: &[f64], t: f64) -> Option<f64> {
        let iv = self.q1_intervals(q);
        let lim = self.arm.limits()[0];
        let mut best = iv.iter().copied().max_by(|a, b| (a.1 - a.0).total_cmp(&(b.1 - b.0)))?;
        // A full joint 1 wraps around: join an interval ending at π with one starting at −π.
        if lim.is_full() && iv.len() > 1 {
            let (first, last) = (iv[0], iv[iv.len() - 1]);
            if (first.0 + PI).abs() < 1e-12 && (last.1 - PI).abs() < 1e-12 {
                let joined = (last.0, first.1 + 2.0 * PI);
                if joined.1 - joined.0 > best.1 - best.0 {
                    best = joined;
                }
            }
        }
        let margin = 1e-9 * (best.1 - best.0);
        let v = best.0 + margin + t.clamp(0.0, 1.0) * (best.1 - best.0 - 2.0 * margin);
        let v = if lim.is_full() { wrap_pi(v) } else { v };
        let mut cand = q.to_vec();
        cand[0] = v;
        self.contains(&cand).then_some(v)
    }

    /// True when some q_1 makes the pose feasible (for the other joints of `q`, each
    /// within its limits).
    pub fn relative_feasible(&self, q: &[f64]) -> bool {
        let lim_ok = !self.arm.has_limits() || q.iter().zip(self.arm.limits()).skip(1).all(|(a, l)| l.contains(*a));
        lim_ok && !self.q1_intervals(q).is_empty()
    }

    /// A pose drawn from the feasible set; `None` when `tries` draws all fail. Without
    /// a region, or with a base offset, it is uniform (rejection from the joint box).
    /// Under a region without a base offset q_2..q_n are drawn from their box and q_1
    /// uniformly from the rotations that put the end-effector in the region
    /// ([`Feasible::q1_intervals`]), so that a small field of view is covered without
    /// thousands of rejections.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R, tries: usize) -> Option<Vec<f64>> {
        let n = self.arm.n();
        let mut q = vec![0.0; n];
        if self.arm.region().is_some() && !self.arm.base_offset() {
            for _ in 0..tries {
                for (a, l) in q.iter_mut().zip(self.arm.limits()).skip(1) {
                    *a = sample_range(rng, l);
                }
                let iv = self.q1_intervals(&q);
                let total: f64 = iv.iter().map(|(a, b)| b - a).sum();
                if total <= 0.0 {
                    continue;
                }
                let mut t = rng.random_range(0.0..total);
                for &(a, b) in &iv {
                    if t <= b - a {
                        q[0] = a + t;
                        break;
                    }
                    t -= b - a;
                }
                if self.contains(&q) {
                    return Some(q);
                }
            }
            return None;
        }
        for _ in 0..tries {
            for (a, l) in q.iter_mut().zip(self.arm.limits()) {
                *a = sample_range(rng, l);
            }
            if self.contains(&q) {
                return Some(q);
            }
        }
        None
    }
}

/// A uniform draw from a joint range (a full joint draws from (−π, π]).
pub fn sample_range<R: Rng + ?Sized>(rng: &mut R, l: &JointRange) -> f64 {
    if l.is_full() {
        rng.random_range(-PI..PI)
    } else if l.width() > 0.0 {
        rng.random_range(l.min..=l.max)
    } else {
        l.min
    }
}
