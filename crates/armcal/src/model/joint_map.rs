//! The joint map of a planar URDF chain: model (1)'s angles from the URDF's joint
//! readings.
//!
//! A chain whose joints turn about parallel axes is model (1) in the plane of its
//! marker (`model::planar_chain`), with the relative angles
//!
//! ```text
//! θ_k = s·q_k + c_k
//! ```
//!
//! where q_k is joint k's reading in the URDF's convention, s = ±1 says whether the
//! joints' axes point along the plane's normal N or against it (one sense for every
//! joint), and c_k is the constant angle between link k − 1 and link k at q = 0 (link 0:
//! the plane's x axis). Every file, JSON document and array that users see holds q; the
//! library's algorithms work in θ. The geometric errors follow the same rule: a joint
//! zero offset in the URDF's sense is s·Δq_k, and so is an orientation offset, s·Δθ_k,
//! while lengths and the base position are unchanged. So a covariance in file terms is
//! S·C·S with S = diag(s on the angles, 1 elsewhere), which changes no standard
//! deviation.

use crate::model::joint::{wrap_pi, JointRange};

/// θ = s·q + c (module docs), from the URDF's readings q to model (1)'s angles θ.
#[derive(Debug, Clone, PartialEq)]
pub struct JointMap {
    /// s: +1 when the joints turn counter-clockwise about the plane's normal, −1 when
    /// clockwise.
    pub sense: f64,
    /// c_k (rad): the angle from link k − 1 to link k at q = 0.
    pub zero: Vec<f64>,
}

impl JointMap {
    /// True when θ = q: s = +1 and every c_k = 0, the chain is model (1) as it stands.
    pub fn is_identity(&self) -> bool {
        self.sense == 1.0 && self.zero.iter().all(|&c| c == 0.0)
    }

    /// Model angles θ_k = s·q_k + c_k of a reading q.
    pub fn to_model(&self, q: &[f64]) -> Vec<f64> {
        q.iter().zip(&self.zero).map(|(&q, &c)| self.sense * q + c).collect()
    }

    /// Readings q_k = s·(θ_k − c_k) of model angles θ, zero when it is zero to
    /// rounding; a joint that turns fully (`ranges`, in model terms) is wrapped into
    /// (−π, π].
    pub fn to_file(&self, theta: &[f64], ranges: &[JointRange]) -> Vec<f64> {
        theta
            .iter()
            .zip(&self.zero)
            .zip(ranges)
            .map(|((&t, &c), r)| {
                let q = self.sense * (t - c);
                // A reading that is zero to rounding (θ = c) is written as zero.
                let q = if q.abs() <= 4.0 * f64::EPSILON * (t.abs() + c.abs()) {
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
        if range.is_full() {
            return JointRange::FULL;
        }
        let c = self.zero[joint];
        let (a, b) = (self.sense * range.min + c, self.sense * range.max + c);
        JointRange {
            min: a.min(b),
            max: a.max(b),
        }
    }

    /// The reading s·(θ − c_j) of joint `joint` at model angle θ, unwrapped.
    pub fn reading(&self, joint: usize, theta: f64) -> f64 {
        self.sense * (theta - self.zero[joint])
    }

    /// The reading range of joint `joint` whose model range is `range`, the inverse of
    /// [`JointMap::range_to_model`]; a full turn stays [`JointRange::FULL`].
    pub fn range_to_file(&self, joint: usize, range: JointRange) -> JointRange {
        if range.is_full() {
            return JointRange::FULL;
        }
        let (a, b) = (self.reading(joint, range.min), self.reading(joint, range.max));
        JointRange {
            min: a.min(b),
            max: a.max(b),
        }
    }

    /// The sign of parameter `k` of the layout (Δθ_1..Δθ_n, Δl_1..Δl_n, base) between
    /// the two conventions: s on the n angles, 1 elsewhere.
    pub fn param_sign(&self, k: usize) -> f64 {
        if k < self.zero.len() {
            self.sense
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
            sense: -1.0,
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
    }
}
