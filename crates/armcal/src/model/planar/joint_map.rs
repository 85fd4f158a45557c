//! The joint map of a planar URDF chain: model (1)'s angles from the URDF's joint
//! readings.
//!
//! A chain whose joints turn about parallel axes is model (1) in the plane of its
//! marker (`model::planar::chain`), with the relative angles
//!
//! ```text
//! θ_k = s_k·q_k + c_k
//! ```
//!
//! where q_k is joint k's reading in the URDF's convention, s_k = ±1 says whether joint
//! k's axis points along the plane's normal N or against it, and c_k is the constant
//! angle between link k − 1 and link k at q = 0 (link 0: the plane's x axis). Every
//! file, JSON document and array that users see holds q; the library's algorithms work
//! in θ.
//!
//! The geometric errors follow the readings:
//! - joint k's zero offset, as an offset of its reading, is s_k·Δq_k;
//! - link k's orientation offset is given about joint 1's axis, s_1·Δθ_k, so that
//!   Δθ_k = Σ_{j≤k} s_1·s_j·Δq_j in the readings' terms (Σ_{j≤k} Δq_j when every joint
//!   turns the same way, as in (1));
//! - lengths and the base position are unchanged.
//!
//! Each is a sign, so no standard deviation changes, and a covariance of (Δθ, Δl, base)
//! in the readings' terms is S·C·S with S = diag(s_1 on the angles, 1 elsewhere).

use crate::model::joint::{wrap_pi, JointRange};

/// θ = s·q + c (module docs), from the URDF's readings q to model (1)'s angles θ.
#[derive(Debug, Clone, PartialEq)]
pub struct JointMap {
    /// s_k: +1 when joint k turns counter-clockwise about the plane's normal, −1 when
    /// clockwise.
    pub sense: Vec<f64>,
    /// c_k (rad): the angle from link k − 1 to link k at q = 0.
    pub zero: Vec<f64>,
}

impl JointMap {
    /// True when θ = q: every s_k = +1 and every c_k = 0, the chain is model (1) as it
    /// stands.
    pub fn is_identity(&self) -> bool {
        self.sense.iter().all(|&s| s == 1.0) && self.zero.iter().all(|&c| c == 0.0)
    }

    /// The model angle θ = s_j·q + c_j of joint `joint`'s reading q.
    pub fn angle(&self, joint: usize, q: f64) -> f64 {
        self.sense[joint] * q + self.zero[joint]
    }

    /// The reading s_j·(θ − c_j) of joint `joint` at model angle θ, unwrapped.
    pub fn reading(&self, joint: usize, theta: f64) -> f64 {
        self.sense[joint] * (theta - self.zero[joint])
    }

    /// Model angles θ_k = s_k·q_k + c_k of a reading q.
    pub fn to_model(&self, q: &[f64]) -> Vec<f64> {
        q.iter().enumerate().map(|(j, &q)| self.angle(j, q)).collect()
    }

    /// Readings q_k = s_k·(θ_k − c_k) of model angles θ, zero when it is zero to
    /// rounding; a joint that turns fully (`ranges`, in model terms) is wrapped into
    /// (−π, π].
    pub fn to_file(&self, theta: &[f64], ranges: &[JointRange]) -> Vec<f64> {
        theta
            .iter()
            .zip(ranges)
            .enumerate()
            .map(|(j, (&t, r))| {
                let q = self.reading(j, t);
                // A reading that is zero to rounding (θ = c) is written as zero.
                let q = if q.abs() <= 4.0 * f64::EPSILON * (t.abs() + self.zero[j].abs()) {
                    0.0
                } else {
                    q
                };
                if r.is_full() {
                    wrap_pi(q)
                } else {
                    q
                }
            })
            .collect()
    }

    /// The model range of a joint whose readings lie in `range`:
    /// [s·min + c, s·max + c], ordered; a full turn stays [`JointRange::FULL`].
    pub fn range_to_model(&self, joint: usize, range: JointRange) -> JointRange {
        self.ordered(range, |v| self.angle(joint, v))
    }

    /// The reading range of joint `joint` whose model range is `range`, the inverse of
    /// [`JointMap::range_to_model`]; a full turn stays [`JointRange::FULL`].
    pub fn range_to_file(&self, joint: usize, range: JointRange) -> JointRange {
        self.ordered(range, |v| self.reading(joint, v))
    }

    fn ordered(&self, range: JointRange, f: impl Fn(f64) -> f64) -> JointRange {
        if range.is_full() {
            return JointRange::FULL;
        }
        let (a, b) = (f(range.min), f(range.max));
        JointRange {
            min: a.min(b),
            max: a.max(b),
        }
    }

    /// The sign s_k of joint k's zero offset Δq_k between the two conventions.
    pub fn offset_sign(&self, joint: usize) -> f64 {
        self.sense[joint]
    }

    /// The sign s_1 of the link orientation offsets Δθ_k between the two conventions.
    pub fn orientation_sign(&self) -> f64 {
        self.sense.first().copied().unwrap_or(1.0)
    }

    /// The sign of parameter `k` of the layout (Δθ_1..Δθ_n, Δl_1..Δl_n, base) between
    /// the two conventions: s_1 on the n angles, 1 elsewhere.
    pub fn param_sign(&self, k: usize) -> f64 {
        if k < self.zero.len() {
            self.orientation_sign()
        } else {
            1.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn readings_and_angles_are_inverse() {
        let map = JointMap {
            sense: vec![-1.0, -1.0, 1.0],
            zero: vec![0.3, -1.2, 2.5],
        };
        let ranges = [JointRange::FULL, JointRange { min: -1.0, max: 2.0 }, JointRange::FULL];
        let model_ranges: Vec<JointRange> = ranges
            .iter()
            .enumerate()
            .map(|(j, &r)| map.range_to_model(j, r))
            .collect();
        let q = [0.4, 1.5, -2.9];
        let theta = map.to_model(&q);
        assert_eq!(theta[1], -1.5 - 1.2);
        assert_eq!(theta[2], -2.9 + 2.5);
        let back = map.to_file(&theta, &model_ranges);
        for (a, b) in q.iter().zip(&back) {
            assert!((a - b).abs() < 1e-15, "{a} vs {b}");
        }
        // The reading range [−1, 2] of joint 2 is θ ∈ [−2 − 1.2, 1 − 1.2].
        let r = model_ranges[1];
        assert!((r.min + 3.2).abs() < 1e-15 && (r.max + 0.2).abs() < 1e-15, "{r:?}");
        let r = map.range_to_file(1, model_ranges[1]);
        assert!((r.min + 1.0).abs() < 1e-15 && (r.max - 2.0).abs() < 1e-15, "{r:?}");
        assert_eq!(map.range_to_file(0, model_ranges[0]), JointRange::FULL);
        assert!(model_ranges[1].contains(theta[1]));
        assert_eq!((map.param_sign(2), map.param_sign(3)), (-1.0, 1.0));
        assert_eq!((map.offset_sign(1), map.offset_sign(2)), (-1.0, 1.0));
        // A full turn wraps; a reading at θ = c is exactly zero.
        assert_eq!(
            map.to_file(&[0.3, -1.2, 2.5 + 4.0], &model_ranges),
            vec![0.0, 0.0, 4.0 - 2.0 * std::f64::consts::PI]
        );
    }
}
