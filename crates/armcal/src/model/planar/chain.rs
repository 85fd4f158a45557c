//! When a URDF chain is the planar arm of model (1).
//!
//! A chain of revolute joints whose axes are all parallel moves its marker in a plane
//! perpendicular to them. In that plane it is model (1) — x + iy = P₁ + Σ_k l_k·e^{iΣ_{j≤k}
//! θ_j}, the paper's eq. (1) — with the relative angles θ_k = s_k·q_k + c_k of the joint
//! readings q ([`JointMap`]). The chain must satisfy, at q = 0 and in the base frame:
//! - one position marker, and revolute joints only;
//! - every joint turns about an axis a_j parallel to one direction: a_j = s_j·N with
//!   s_j = ±1 and the plane's normal N below;
//! - joint 1's axis passes through the base origin (the nominal base of (1) is the
//!   origin), or the robot file sets `base_offset = true`: then the base position
//!   (x₀, y₀) of (1), where joint 1's axis meets the plane in the device's frame, is
//!   identified, and the URDF's P₁ is its nominal value;
//! - every link has a length in the plane: the vector v_k from joint k's axis to joint
//!   k + 1's (to the marker for k = n), projected on the plane, is not zero;
//! - a `[region]` box can be read in the plane: the plane's axes are base axes (below).
//!
//! The plane ([`PlaneFrame`]) has axes (e_x, e_y) and normal N = e_x × e_y, all in the
//! base frame, and its coordinates are (p·e_x, p·e_y) of a base-frame point p:
//! - joints about ±z: e_x = x, e_y = y, N = +z, so the plane's coordinates are the base
//!   x and y and s = −1 for joints about −z;
//! - any other direction a = a₁: e_y is the base z projected on the plane and
//!   normalised ("up"), and e_x = ±(e_y × a) with the sign that makes e_x's first
//!   non-zero base component among x, y positive. So joints about ±y move in (x, z),
//!   and joints about ±x in (y, z).
//!
//! Then l_k = ‖v_k‖ in the plane, φ_k is its direction there, and c_1 = φ_1, c_k =
//! φ_k − φ_{k−1}.
//!
//! Proof: rotating joint j by q_j turns everything after it about a line along a_j =
//! s_j·N, which changes no coordinate along N and turns the projected vectors v_k
//! (k ≥ j) by s_j·q_j in the plane; so the projected marker is P₁ + Σ_k R(Σ_{j≤k}
//! s_j·q_j)·v_k(0) = P₁ + Σ_k l_k·e^{i(φ_k + Σ_{j≤k} s_j·q_j)}, and φ_k = Σ_{j≤k} c_j
//! makes it (1) in θ.
//! Heights along the axes (a SCARA's stacked links) play no part. Anything else — a
//! pose measurement, several markers, a prismatic joint, axes that are not parallel, a
//! link with no length in the plane — is left to the spatial
//! model, which is exact for every chain; [`NotPlanar`] says which condition failed.

use nalgebra::{Point3, Vector3};

pub use crate::error::planar_chain::{NotPlanar, OutsideRegion};
use crate::model::calibration_model::JointKind;
use crate::model::joint::{wrap_pi, JointRange};
use crate::model::planar::geometric_errors::GeometricErrors;
use crate::model::planar::joint_map::JointMap;
use crate::model::planar::region::Region;
use crate::model::spatial::arm::{Box3, Measure, SpatialArm};
use crate::model::spatial::chain::{placement_of, Frame};

/// The plane a planar chain's marker moves in (module docs): orthonormal axes in the
/// base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneFrame {
    /// e_x.
    pub x: Vector3<f64>,
    /// e_y.
    pub y: Vector3<f64>,
}

impl PlaneFrame {
    /// The plane of joints about ±`axis` (a unit vector), by the module docs' rule; an
    /// axis within 1e-9 of ±z (the tolerance of [`planar_chain`]'s parallel test) is ±z.
    pub fn for_axis(axis: &Vector3<f64>) -> PlaneFrame {
        if (axis - Vector3::z() * axis.z.signum()).norm() <= 1e-9 {
            return PlaneFrame {
                x: Vector3::x(),
                y: Vector3::y(),
            };
        }
        let y = (Vector3::z() - axis * axis.z).normalize();
        let x = y.cross(axis);
        let flip = x.x < -1e-12 || (x.x.abs() <= 1e-12 && x.y < 0.0);
        PlaneFrame {
            x: if flip { -x } else { x },
            y,
        }
    }

    /// N = e_x × e_y.
    pub fn normal(&self) -> Vector3<f64> {
        self.x.cross(&self.y)
    }

    /// The plane's coordinates (p·e_x, p·e_y) of a base-frame vector p.
    pub fn coordinates(&self, p: &Vector3<f64>) -> [f64; 2] {
        [p.dot(&self.x), p.dot(&self.y)]
    }

    /// The base-frame vector u·e_x + v·e_y of plane coordinates (u, v).
    pub fn vector(&self, [u, v]: [f64; 2]) -> Vector3<f64> {
        self.x * u + self.y * v
    }

    /// The indices (0 = x, 1 = y, 2 = z) of the base axes that e_x and e_y are, when
    /// both are.
    fn base_axes(&self) -> Option<[usize; 2]> {
        let axis = |v: &Vector3<f64>| (0..3).find(|&i| (v - Vector3::ith(i, 1.0)).norm() <= 1e-9);
        Some([axis(&self.x)?, axis(&self.y)?])
    }
}

/// The planar arm a chain is: link lengths and joint ranges of model (1), the joint
/// map and the plane.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarChain {
    /// l_1..l_n, the lengths ‖v_k‖ in the plane (length unit).
    pub lengths: Vec<f64>,
    /// The joints' ranges in model angles θ (rad).
    pub ranges: Vec<JointRange>,
    /// θ = s·q + c.
    pub map: JointMap,
    /// The plane.
    pub plane: PlaneFrame,
    /// The marker at q = 0, in the base frame (length unit).
    pub marker: Vector3<f64>,
    /// P₁: where joint 1's axis meets the plane, in its coordinates (length unit).
    pub base: [f64; 2],
}

impl PlanarChain {
    /// The marker's constant coordinate along N (length unit).
    pub fn height(&self) -> f64 {
        self.marker.dot(&self.plane.normal())
    }

    /// The region of model (1), in the plane's coordinates, of a base-frame box: the
    /// box's ranges along e_x and e_y, when the marker's constant base coordinate lies
    /// in the box's third range (else the device never sees it). Only for a plane whose
    /// axes are base axes, which [`planar_chain`] requires of a chain with a region.
    pub fn region(&self, b: &Box3) -> Result<Region, OutsideRegion> {
        let ranges = [b.x, b.y, b.z];
        let [i, j] = self.plane.base_axes().unwrap_or([0, 1]);
        let k = 3 - i - j;
        let at = self.marker[k];
        let r = ranges[k];
        if !(r[0]..=r[1]).contains(&at) {
            return Err(OutsideRegion {
                axis: ["x", "y", "z"][k],
                at,
                range: r,
            });
        }
        Ok(Region {
            x: ranges[i],
            y: ranges[j],
        })
    }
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
    let mut plane = None;
    let mut sense = Vec::with_capacity(chain.joints.len());
    for (j, joint) in chain.joints.iter().enumerate() {
        if joint.kind == JointKind::Prismatic {
            return Err(NotPlanar::Prismatic { joint: j + 1 });
        }
        t *= joint.origin;
        let axis = t.rotation * joint.axis.into_inner();
        let frame = *plane.get_or_insert_with(|| PlaneFrame::for_axis(&axis));
        let along = axis.dot(&frame.normal());
        if (axis - frame.normal() * along).norm() > 1e-9 {
            return Err(NotPlanar::Axis { joint: j + 1 });
        }
        sense.push(along.signum());
        axes_at.push(t.translation.vector);
    }
    let Some(plane) = plane else {
        return Err(NotPlanar::Axis { joint: 1 });
    };
    if arm.region.is_some() && plane.base_axes().is_none() {
        return Err(NotPlanar::Region);
    }
    let tip = t * chain.tip * Point3::from(*marker);
    axes_at.push(tip.coords);
    let base = plane.coordinates(&axes_at[0]);
    if !base_offset && base[0].hypot(base[1]) > tol {
        return Err(NotPlanar::Base);
    }
    let mut lengths = Vec::with_capacity(chain.joints.len());
    let mut zero = Vec::with_capacity(chain.joints.len());
    let mut before = 0.0;
    for (k, w) in axes_at.windows(2).enumerate() {
        let [u, v] = plane.coordinates(&(w[1] - w[0]));
        let l = u.hypot(v);
        if l <= tol {
            return Err(NotPlanar::Link { link: k + 1 });
        }
        // A link along e_x (within the tolerance) is at exactly 0, so that a chain that
        // is model (1) as it stands gets the identity map.
        let phi = if v.abs() <= tol && u > 0.0 { 0.0 } else { v.atan2(u) };
        zero.push(wrap_pi(phi - before));
        before = phi;
        lengths.push(l);
    }
    let map = JointMap { sense, zero };
    let ranges = chain
        .ranges
        .iter()
        .enumerate()
        .map(|(j, &r)| map.range_to_model(j, r))
        .collect();
    Ok(PlanarChain {
        lengths,
        ranges,
        map,
        plane,
        marker: tip.coords,
        base,
    })
}

/// The placement errors of the chain (`errors = "placement"` layout of a
/// [`SpatialArm`] with one marker) that make its forward kinematics model (1) with the
/// planar errors `errors` (in model (1)'s convention), for a chain that [`planar_chain`]
/// accepts, or the condition it fails:
/// - Δq_k turns link k onwards about N, so joint k's error frame is E(δ_k) =
///   Rot(a_k, s_k·Δq_k) about the joint's own axis a_k = s_k·N, written in URDF's
///   roll-pitch-yaw;
/// - Δl_k (k < n) moves joint k + 1's origin along link k, whose base-frame direction at
///   q = 0 is d_k = cos φ_k·e_x + sin φ_k·e_y (φ_k = Σ_{j≤k} c_j): its error frame's
///   translation is R_{k+1}ᵀ·Δl_k·d_k, with R_{k+1} the base-frame rotation of the frame
///   joint k + 1's error frame sits in; Δl_n moves the marker along d_n the same way, in
///   the tip frame;
/// - the base position (x₀, y₀) less the URDF's P₁, as a vector of the plane, is the
///   base error frame's translation.
///
/// Proof: each change is rigid in the frame it is written in, so it holds at every q
/// as it does at q = 0, where it is the planar change by construction.
pub fn planar_errors_as_placement(arm: &SpatialArm, errors: &GeometricErrors) -> Result<Vec<f64>, NotPlanar> {
    let planar = planar_chain(arm, true)?;
    let chain = &arm.chain;
    let n = chain.joints.len();
    let mut params = vec![0.0; 6 + 6 * n + 3];
    if let Some([x0, y0]) = errors.base {
        let shift = planar.plane.vector([x0 - planar.base[0], y0 - planar.base[1]]);
        params[..3].copy_from_slice(shift.as_slice());
    }
    let phi: Vec<f64> = planar
        .map
        .zero
        .iter()
        .scan(0.0, |acc, &c| {
            *acc += c;
            Some(*acc)
        })
        .collect();
    let along = |k: usize| planar.plane.vector([phi[k].cos(), phi[k].sin()]) * errors.dl[k];
    let mut t = Frame::identity();
    for (j, joint) in chain.joints.iter().enumerate() {
        t *= joint.origin;
        let site = 6 + 6 * j;
        let mut delta = [0.0; 6];
        if j > 0 {
            let dp = t.rotation.inverse() * along(j - 1);
            delta[..3].copy_from_slice(dp.as_slice());
        }
        let turn = Frame::from_parts(
            nalgebra::Translation3::identity(),
            nalgebra::Rotation3::from_axis_angle(&joint.axis, planar.map.sense[j] * errors.dq[j]),
        );
        let [.., roll, pitch, yaw] = placement_of(&turn);
        delta[3..].copy_from_slice(&[roll, pitch, yaw]);
        params[site..site + 6].copy_from_slice(&delta);
    }
    let tip = t * chain.tip;
    let dp = tip.rotation.inverse() * along(n - 1);
    params[6 + 6 * n..].copy_from_slice(dp.as_slice());
    Ok(params)
}
