//! When a URDF chain is the planar arm of model (1).
//!
//! A chain of revolute joints whose axes are all parallel moves its marker in a plane
//! perpendicular to them. It is exactly model (1) — x + iy = Σ_k l_k·e^{iΣ_{j≤k} q_j},
//! the paper's eq. (1) — when, at q = 0 and in the base frame,
//! - every joint's axis is the base z axis (e_z, not −e_z: q turns counter-clockwise
//!   seen from +z, as in (1));
//! - joint 1's axis passes through the base origin (the nominal base of (1) is the
//!   origin), or the robot file sets `base_offset = true`: then the base position
//!   (x₀, y₀) of (1), the position of joint 1's axis in the device's frame, is
//!   identified, and the URDF's P₁ is its nominal value;
//! - the vector v_k from joint k's axis to joint k + 1's (to the marker for k = n),
//!   projected on the xy plane, points along +x: then the link's angle is Σ_{j≤k} q_j
//!   with no constant offset, and l_k = ‖v_k‖.
//!
//! Proof: rotating joint j by q_j turns everything after it about a line parallel to
//! e_z, which changes no z coordinate and turns the projected vectors v_k (k ≥ j) by
//! q_j; so the projected marker is P₁ + Σ_k Rz(Σ_{j≤k} q_j)·v_k(0), which is (1) under
//! the three conditions. Heights along the axes (a SCARA's stacked links) play no part.
//! Anything else — a pose measurement, several markers, a prismatic joint, an axis
//! that is not e_z, a link that is not along +x at zero — is left to the spatial model,
//! which is exact for every chain; [`NotPlanar`] says which condition failed.

use nalgebra::{Point3, Vector3};

pub use crate::error::planar_chain::NotPlanar;
use crate::model::calibration_model::JointKind;
use crate::model::chain::{placement_of, Frame};
use crate::model::geometric_errors::GeometricErrors;
use crate::model::joint::JointRange;
use crate::model::spatial::{Measure, SpatialArm};

/// The planar arm a chain is: link lengths and joint ranges of model (1).
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarChain {
    /// l_1..l_n, the projected lengths ‖v_k‖ (length unit).
    pub lengths: Vec<f64>,
    /// The joints' ranges (rad), as in the chain.
    pub ranges: Vec<JointRange>,
    /// The marker's constant height z (length unit).
    pub height: f64,
    /// P₁: where joint 1's axis meets the base xy plane (length unit).
    pub base: [f64; 2],
}

/// The planar arm of `arm`'s chain and marker (module docs), or the condition it fails;
/// `base_offset`: the base position is identified, so joint 1's axis may miss the
/// origin. Tolerances: 1e-9 on the axes' directions, 1e-9 of the chain's length on
/// positions.
pub fn planar_chain(arm: &SpatialArm, base_offset: bool) -> Result<PlanarChain, NotPlanar> {
    let Measure::Position { markers } = &arm.measure else {
        return Err(NotPlanar::Measurement);
    };
    let [marker] = markers.as_slice() else {
        return Err(NotPlanar::Measurement);
    };
    let chain = &arm.chain;
    let tol = 1e-9 * (chain.link_length() + marker.norm()).max(1.0);
    let mut t = Frame::identity();
    let mut axes_at = Vec::with_capacity(chain.joints.len() + 1);
    for (j, joint) in chain.joints.iter().enumerate() {
        if joint.kind == JointKind::Prismatic {
            return Err(NotPlanar::Prismatic { joint: j + 1 });
        }
        t *= joint.origin;
        let axis = t.rotation * joint.axis.into_inner();
        if (axis - Vector3::z()).norm() > 1e-9 {
            return Err(NotPlanar::Axis { joint: j + 1 });
        }
        axes_at.push(t.translation.vector);
    }
    let tip = t * chain.tip * Point3::from(*marker);
    axes_at.push(tip.coords);
    if !base_offset && axes_at[0].x.hypot(axes_at[0].y) > tol {
        return Err(NotPlanar::Base);
    }
    let lengths = axes_at
        .windows(2)
        .enumerate()
        .map(|(k, w)| {
            let v = w[1] - w[0];
            if v.y.abs() > tol || v.x <= tol {
                Err(NotPlanar::Link { link: k + 1 })
            } else {
                Ok(v.x)
            }
        })
        .collect::<Result<Vec<f64>, NotPlanar>>()?;
    Ok(PlanarChain {
        lengths,
        ranges: chain.ranges.clone(),
        height: tip.z,
        base: [axes_at[0].x, axes_at[0].y],
    })
}

/// The placement errors of the chain (`errors = "placement"` layout of a
/// [`SpatialArm`] with one marker) that make its forward kinematics model (1) with the
/// planar errors `errors`, for a chain that [`planar_chain`] accepts:
/// - Δq_k turns joint k's error frame about the joint's own axis a_k: E(δ_k) =
///   Rot(a_k, Δq_k), written in URDF's roll-pitch-yaw;
/// - Δl_k (k < n) moves joint k + 1's origin along the link, the base +x at q = 0:
///   its error frame's translation is R_{k+1}ᵀ·Δl_k·e_x, with R_{k+1} the base-frame
///   rotation of the frame joint k + 1's error frame sits in; Δl_n moves the marker
///   along +x the same way, in the tip frame;
/// - the base position (x₀, y₀) less the URDF's P₁ is the base error frame's
///   translation.
///
/// Proof: each change is rigid in the frame it is written in, so it holds at every q
/// as it does at q = 0, where it is the planar change by construction.
pub fn planar_errors_as_placement(arm: &SpatialArm, errors: &GeometricErrors) -> Vec<f64> {
    let chain = &arm.chain;
    let n = chain.joints.len();
    let mut params = vec![0.0; 6 + 6 * n + 3];
    if let Some([x0, y0]) = errors.base {
        let p1 = chain
            .joints
            .first()
            .map_or(Vector3::zeros(), |j| j.origin.translation.vector);
        params[0] = x0 - p1.x;
        params[1] = y0 - p1.y;
    }
    let mut t = Frame::identity();
    for (j, joint) in chain.joints.iter().enumerate() {
        t *= joint.origin;
        let site = 6 + 6 * j;
        let mut delta = [0.0; 6];
        if j > 0 {
            let dp = t.rotation.inverse() * (Vector3::x() * errors.dl[j - 1]);
            delta[..3].copy_from_slice(dp.as_slice());
        }
        let turn = Frame::from_parts(
            nalgebra::Translation3::identity(),
            nalgebra::Rotation3::from_axis_angle(&joint.axis, errors.dq[j]),
        );
        let [.., roll, pitch, yaw] = placement_of(&turn);
        delta[3..].copy_from_slice(&[roll, pitch, yaw]);
        params[site..site + 6].copy_from_slice(&delta);
    }
    let tip = t * chain.tip;
    let dp = tip.rotation.inverse() * (Vector3::x() * errors.dl[n - 1]);
    params[6 + 6 * n..].copy_from_slice(dp.as_slice());
    params
}
