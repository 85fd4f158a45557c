//! A serial kinematic chain: the path of joints from a base link to a tip link, as a
//! URDF describes it, with its fixed joints folded in.
//!
//! Frames are rigid transforms T = (R, t) ∈ SE(3) (nalgebra's [`IsometryMatrix3`]).
//! Moving joint j has an origin O_j (the transform from the previous moving joint's
//! child frame to joint j's frame, every fixed joint between them folded in: O_j =
//! F_1·F_2·…·origin_j), an axis a_j (a unit vector in joint j's frame) and a motion
//! M_j(q): the rotation exp(q·\[a_j\]×) for a revolute joint, the translation q·a_j for a
//! prismatic one. The nominal tip frame is
//!
//! T(q) = O_1·M_1(q_1)·O_2·M_2(q_2)·…·O_n·M_n(q_n)·T_tip,
//!
//! with T_tip the fixed joints after the last moving one. A placement error
//! δ = (dp, φ) ∈ ℝ⁶ is the frame E(δ) = Trans(dp)·Rz(φ_z)·Ry(φ_y)·Rx(φ_x) (URDF's
//! roll-pitch-yaw convention, [`placement`]).

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};

use crate::model::calibration_model::JointKind;
use crate::model::joint::JointRange;

/// A rigid transform (rotation matrix and translation).
pub type Frame = IsometryMatrix3<f64>;

/// E(δ) = Trans(dp)·Rz(φ_z)·Ry(φ_y)·Rx(φ_x) for δ = (dp_x, dp_y, dp_z, φ_x, φ_y, φ_z)
/// (module docs); nalgebra's `from_euler_angles(roll, pitch, yaw)` is Rz·Ry·Rx.
pub fn placement(delta: &[f64]) -> Frame {
    // Most error sites of an identified set carry no rotation: skip the six sin/cos.
    let rotation = if delta[3] == 0.0 && delta[4] == 0.0 && delta[5] == 0.0 {
        Rotation3::identity()
    } else {
        Rotation3::from_euler_angles(delta[3], delta[4], delta[5])
    };
    Frame::from_parts(Translation3::new(delta[0], delta[1], delta[2]), rotation)
}

/// The six numbers (x, y, z, roll, pitch, yaw) of a frame: the inverse of
/// [`placement`] (pitch in [−π/2, π/2]).
pub fn placement_of(frame: &Frame) -> [f64; 6] {
    let t = frame.translation.vector;
    let (r, p, y) = frame.rotation.euler_angles();
    [t.x, t.y, t.z, r, p, y]
}

/// The log map of SO(3): the rotation vector ρ = θ·u of R = exp(\[ρ\]×), θ ∈ [0, π].
///
/// Computed from the unit quaternion (w, v) = (cos θ/2, u·sin θ/2) of R as
/// ρ = 2·atan2(‖v‖, w)·v/‖v‖, which keeps full relative accuracy at small angles;
/// nalgebra's `Rotation3::scaled_axis` takes θ = acos((tr R − 1)/2), whose error grows
/// as ε/θ² (1e-4 relative at θ = 1e-6: the finite-difference test of the orientation
/// Jacobian caught it).
pub fn log_map(r: &Rotation3<f64>) -> Vector3<f64> {
    let q = UnitQuaternion::from_rotation_matrix(r);
    let (w, v) = (q.w, q.imag());
    // q and −q are the same rotation: take w ≥ 0 so that θ ≤ π.
    let (w, v) = if w < 0.0 { (-w, -v) } else { (w, v) };
    let s = v.norm();
    if s == 0.0 {
        return Vector3::zeros();
    }
    v * (2.0 * s.atan2(w) / s)
}

/// One moving joint of a chain (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct ChainJoint {
    /// The URDF joint's name.
    pub name: String,
    /// Revolute (or continuous) or prismatic.
    pub kind: JointKind,
    /// O_j: from the previous moving joint's child frame (the base link for j = 1),
    /// fixed joints folded in.
    pub origin: Frame,
    /// a_j, a unit vector in joint j's frame.
    pub axis: Unit<Vector3<f64>>,
}

impl ChainJoint {
    /// F·M_j(q) for a frame F, without forming M_j(q) when a_j is a coordinate axis
    /// (as most URDFs give it): a turn by q about ±e_k mixes two columns of F's
    /// rotation, R·R_k(q) with columns (c·r_a + s·r_b, −s·r_a + c·r_b) for the other
    /// two axes (a, b) in cyclic order (s, c the sine and cosine of ±q), and keeps F's
    /// origin; a slide adds q·R·a_j.
    ///
    /// Inlined: it runs once per joint and pose inside the chain's walk, and a call
    /// that returns a frame through memory stalled the walk on the frame's reload.
    #[inline]
    pub fn after(&self, frame: &Frame, q: f64) -> Frame {
        self.after_turned(frame, q, None)
    }

    /// [`after`](Self::after) with (sin q, cos q) given when known (a plan's
    /// coordinates evaluated again and again): a revolute joint about a coordinate
    /// axis reads them instead of computing them, the same frame bit for bit (sin is
    /// odd, so a negative axis takes −sin q).
    #[inline]
    pub fn after_turned(&self, frame: &Frame, q: f64, trig: Option<(f64, f64)>) -> Frame {
        let a = self.axis.into_inner();
        let r = frame.rotation.matrix();
        match self.kind {
            JointKind::Prismatic => {
                Frame::from_parts(Translation3::from(frame.translation.vector + r * a * q), frame.rotation)
            }
            JointKind::Revolute => {
                let k = match (a.x == 0.0, a.y == 0.0, a.z == 0.0) {
                    (false, true, true) if a.x.abs() == 1.0 => 0,
                    (true, false, true) if a.y.abs() == 1.0 => 1,
                    (true, true, false) if a.z.abs() == 1.0 => 2,
                    _ => return frame * self.motion(q),
                };
                let (s, c) = match trig {
                    Some((s, c)) => (a[k] * s, c),
                    None => (a[k] * q).sin_cos(),
                };
                // Each axis its own expression, so that the columns stay in registers
                // (columns written at a computed index went through the stack, and
                // their reload as a whole missed store forwarding: 13 % of the walk).
                let (c0, c1, c2) = (
                    r.column(0).into_owned(),
                    r.column(1).into_owned(),
                    r.column(2).into_owned(),
                );
                let m = match k {
                    0 => Matrix3::from_columns(&[c0, c1 * c + c2 * s, c2 * c - c1 * s]),
                    1 => Matrix3::from_columns(&[c0 * c - c2 * s, c1, c2 * c + c0 * s]),
                    _ => Matrix3::from_columns(&[c0 * c + c1 * s, c1 * c - c0 * s, c2]),
                };
                Frame::from_parts(frame.translation, Rotation3::from_matrix_unchecked(m))
            }
        }
    }

    /// M_j(q): the rotation by q about a_j, or the translation q·a_j.
    pub fn motion(&self, q: f64) -> Frame {
        match self.kind {
            JointKind::Revolute => {
                Frame::from_parts(Translation3::identity(), Rotation3::from_axis_angle(&self.axis, q))
            }
            JointKind::Prismatic => {
                Frame::from_parts(Translation3::from(self.axis.into_inner() * q), Rotation3::identity())
            }
        }
    }
}

/// A serial chain (module docs): its moving joints, their ranges and the tip transform.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// The base link's name.
    pub base_link: String,
    /// The tip link's name.
    pub tip_link: String,
    /// The moving joints, base to tip.
    pub joints: Vec<ChainJoint>,
    /// The joints' ranges, in the same order (rad, or the length unit for prismatic
    /// joints).
    pub ranges: Vec<JointRange>,
    /// T_tip: the fixed joints after the last moving joint.
    pub tip: Frame,
}

impl Chain {
    /// The nominal tip frame T(q) (module docs).
    pub fn forward(&self, q: &[f64]) -> Frame {
        let mut t = Frame::identity();
        for (j, joint) in self.joints.iter().enumerate() {
            t = t * joint.origin * joint.motion(q[j]);
        }
        t * self.tip
    }

    /// Σ_j ‖t(O_j)‖ + ‖t(T_tip)‖: the length of the chain's links, an upper bound on
    /// its reach from the base at zero joint travel.
    pub fn link_length(&self) -> f64 {
        self.joints
            .iter()
            .map(|j| j.origin.translation.vector.norm())
            .sum::<f64>()
            + self.tip.translation.vector.norm()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// F·M_j(q) without M_j on a coordinate axis equals the product with M_j(q) itself,
    /// for every signed coordinate axis and a skew one, revolute and prismatic.
    #[test]
    fn a_motion_after_a_frame_is_the_product_with_the_motion() {
        let frame = Frame::from_parts(
            Translation3::new(0.3, -1.2, 0.7),
            Rotation3::from_euler_angles(0.4, -1.1, 2.3),
        );
        let mut axes: Vec<Vector3<f64>> = (0..3)
            .flat_map(|k| [1.0, -1.0].map(|s| Vector3::from_fn(|i, _| if i == k { s } else { 0.0 })))
            .collect();
        axes.push(Vector3::new(0.3, -0.5, 0.8));
        for axis in axes {
            for kind in [JointKind::Revolute, JointKind::Prismatic] {
                let joint = ChainJoint {
                    name: "j".into(),
                    kind,
                    origin: Frame::identity(),
                    axis: Unit::new_normalize(axis),
                };
                for q in [-2.9, -0.4, 0.0, 1.3, 3.1] {
                    let fast = joint.after(&frame, q);
                    let product = frame * joint.motion(q);
                    let gap = (fast.to_homogeneous() - product.to_homogeneous()).abs().max();
                    assert!(gap < 1e-15, "{axis:?} {kind:?} q={q}: {gap}");
                }
            }
        }
    }
}
