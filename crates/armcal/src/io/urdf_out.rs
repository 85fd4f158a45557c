//! The calibrated URDF (`identify --urdf-out`, docs/formats.md): the nominal URDF with every
//! identified error applied to the joint origins, so that any URDF tool computes the
//! calibrated forward kinematics.
//!
//! For moving joint J with placement error δ_J the URDF origin O becomes O·E(δ_J)
//! (the chain's O_J = F·O with F the fixed joints before it, so F·O·E(δ_J) is the
//! calibrated frame); a joint offset δq_J becomes O·M_J(δq_J), since
//! M_J(q + δq) = M_J(δq)·M_J(q); under a `[[coupling]]` the offsets of the readings
//! move the URDF angles by C·δq, which is what is written, so that the calibrated URDF
//! computes the calibrated positions from θ = C·q, the angles a driver that applies the
//! coupling publishes (docs/spatial.md "Joint readings"). The base error goes into the first joint of the path:
//! O_1 ← E(δ_base)·O_1. Marker k becomes a fixed link `armcal_marker{k}` on the tip link
//! at p_k + δp_k; for a pose measurement the calibrated tool frame becomes a fixed link
//! `armcal_tool` at E(δ_tool). Numbers are written by Rust's shortest round-trip
//! formatting (17 significant digits at most, never fewer than needed).

use crate::error::FileError;
use crate::model::planar::chain::planar_errors_as_placement;
use crate::model::robot::{LengthUnit, Robot, UrdfSource};
use nalgebra::{Rotation3, Vector3};

use crate::model::spatial::arm::{ErrorModel, Measure};
use crate::model::spatial::chain::{placement, placement_of, Frame};

fn pose_of(frame: &Frame, per_metre: f64) -> urdf_rs::Pose {
    let v = placement_of(frame);
    urdf_rs::Pose {
        xyz: urdf_rs::Vec3([v[0] / per_metre, v[1] / per_metre, v[2] / per_metre]),
        rpy: urdf_rs::Vec3([v[3], v[4], v[5]]),
    }
}

fn fixed(name: String, parent: &str, child: &str, origin: urdf_rs::Pose) -> urdf_rs::Joint {
    urdf_rs::Joint {
        name,
        joint_type: urdf_rs::JointType::Fixed,
        origin,
        parent: urdf_rs::LinkName {
            link: parent.to_string(),
        },
        child: urdf_rs::LinkName {
            link: child.to_string(),
        },
        axis: urdf_rs::Axis::default(),
        limit: urdf_rs::JointLimit::default(),
        calibration: None,
        dynamics: None,
        mimic: None,
        safety_controller: None,
    }
}

fn link(name: &str) -> urdf_rs::Link {
    urdf_rs::Link {
        name: name.to_string(),
        inertial: urdf_rs::Inertial::default(),
        visual: vec![],
        collision: vec![],
    }
}

/// The calibrated robot (module docs) for the full parameter vector `params`.
pub fn calibrated_urdf(source: &UrdfSource, unit: LengthUnit, params: &[f64]) -> urdf_rs::Robot {
    let per_metre = unit.per_metre();
    let arm = &source.chain;
    let mut out = source.document.clone();
    let origin = |j: &urdf_rs::Joint| crate::io::urdf_file::origin_frame(&j.origin, per_metre);
    let blocks = arm.error_blocks();
    // An offset δq of the readings moves the URDF angles by C·δq.
    let offsets = blocks.offsets.map(|o| arm.coupling.angles(&params[o..o + arm.n()]));
    for (k, joint) in arm.chain.joints.iter().enumerate() {
        let Some(u) = out.joints.iter_mut().find(|u| u.name == joint.name) else {
            continue;
        };
        let mut new = origin(u);
        if let Some(o) = blocks.placement {
            new *= placement(&params[o + 6 * k..o + 6 * k + 6]);
        }
        if let Some(dq) = &offsets {
            new *= joint.motion(dq[k]);
        }
        u.origin = pose_of(&new, per_metre);
    }
    if let (Some(o), Some(&first)) = (blocks.base, source.path.first()) {
        let frame = origin(&out.joints[first]);
        // The base frame is T_join→base below the path's first joint:
        // T⁻¹·O′ = E(δ)·T⁻¹·O gives O′ = T·E(δ)·T⁻¹·O.
        let t = source.above;
        let frame = t * placement(&params[o..o + 6]) * t.inverse() * frame;
        out.joints[first].origin = pose_of(&frame, per_metre);
    }
    // The markers or the tool frame, calibrated by the groups that hold them.
    let tip = arm.chain.tip_link.clone();
    let tool = blocks
        .tool
        .map_or_else(Frame::identity, |o| placement(&params[o..o + 6]));
    match &arm.measure {
        Measure::Position { markers } => {
            for (k, p) in markers.iter().enumerate() {
                let name = format!("armcal_marker{}", k + 1);
                let mut at = *p;
                if let Some(o) = blocks.markers {
                    at += Vector3::from_column_slice(&params[o + 3 * k..o + 3 * k + 3]);
                }
                let at = tool * nalgebra::Point3::from(at);
                let frame = Frame::from_parts(at.coords.into(), Rotation3::identity());
                out.links.push(link(&name));
                out.joints
                    .push(fixed(format!("{name}_joint"), &tip, &name, pose_of(&frame, per_metre)));
            }
        }
        Measure::Pose => {
            out.links.push(link("armcal_tool"));
            out.joints.push(fixed(
                "armcal_tool_joint".into(),
                &tip,
                "armcal_tool",
                pose_of(&tool, per_metre),
            ));
        }
    }
    out
}

/// A URDF document as text (`file` names it in an error).
fn urdf_text(document: &urdf_rs::Robot, file: &std::path::Path) -> Result<String, FileError> {
    urdf_rs::write_to_string(document).map_err(|e| FileError::Urdf {
        path: file.to_path_buf(),
        line: 1,
        source: crate::error::urdf::UrdfError::Parse(e.to_string()),
    })
}

/// The calibrated URDF of `robot` with errors `params` (the model's full parameter
/// vector), as text: the robot's own URDF with the errors on its joint origins; for
/// a planar arm read from a URDF its planar errors as placement errors
/// ([`planar_errors_as_placement`]), so that links, names and meshes stay as the user
/// wrote them; for a planar robot file the chain built from the arm ([`planar_urdf`]),
/// its lengths in `planar_unit` (the unit a planar robot file does not state).
pub fn calibrated_urdf_text(robot: &Robot, params: &[f64], planar_unit: LengthUnit) -> Result<String, FileError> {
    let unit = robot.unit().unwrap_or(planar_unit);
    match (robot.planar(), robot.urdf()) {
        (Some(arm), Some(source)) => {
            let errors = arm.errors_from_params(params);
            let mut placed = source.clone();
            placed.chain.errors = ErrorModel::placement(&placed.chain.measure);
            let full = planar_errors_as_placement(&placed.chain, &errors).map_err(|reason| FileError::Spatial {
                path: source.file.clone(),
                reason,
            })?;
            urdf_text(&calibrated_urdf(&placed, unit, &full), &source.file)
        }
        (Some(arm), None) => urdf_text(
            &planar_urdf(arm, &arm.errors_from_params(params), unit.per_metre()),
            std::path::Path::new("calibrated.urdf"),
        ),
        (None, Some(source)) => {
            let text = urdf_text(&calibrated_urdf(source, unit, params), &source.file)?;
            Ok(with_compliance_note(&text, &source.chain))
        }
        (None, None) => Err(FileError::Urdf {
            path: "calibrated.urdf".into(),
            line: 1,
            source: crate::error::urdf::UrdfError::Parse("the robot has no URDF".into()),
        }),
    }
}

/// A URDF holds no compliance (docs/spatial.md "Joint compliance"): for a compliant arm
/// the calibrated URDF says so in a comment before `<robot`, naming where the
/// coefficients are.
fn with_compliance_note(text: &str, arm: &crate::model::spatial::arm::SpatialArm) -> String {
    if arm.compliance.is_empty() {
        return text.to_string();
    }
    let joints: Vec<&str> = arm
        .compliance
        .joints
        .iter()
        .map(|&j| arm.chain.joints[j].name.as_str())
        .collect();
    let note = format!(
        "<!-- armcal: the geometric calibration only. The compliance of {} (the c_* coefficients) cannot be written in a URDF: it is in the errors file of `armcal identify -o`, which `armcal compensate` applies with this geometry. -->\n",
        joints.join(", ")
    );
    match text.find("<robot") {
        Some(at) => format!("{}{note}{}", &text[..at], &text[at..]),
        None => text.to_string(),
    }
}

/// The calibrated planar arm as URDF (`identify --urdf-out` for planar arms): a
/// chain of revolute joints about z, `joint1`…`jointn` between `base_link`, `link1`…
/// `linkn`, with the planar model (1) built into the origins: joint 1 at the base
/// position (x₀, y₀) turned by Δq_1, joint k + 1 at (l_k + Δl_k, 0, 0) of link k turned
/// by Δq_{k+1}, and the end-effector as the fixed link `armcal_marker1` at
/// (l_n + Δl_n, 0, 0) of link n. So θ_k = Σ_{j≤k}(q_j + Δq_j) and the marker is at
/// Σ_k (l_k + Δl_k)·e^{iθ_k} + (x₀, y₀), the calibrated position, in any URDF tool.
/// Lengths are converted to metres with `per_metre` length units per metre.
pub fn planar_urdf(
    arm: &crate::model::planar::arm::PlanarArm,
    errors: &crate::model::planar::geometric_errors::GeometricErrors,
    per_metre: f64,
) -> urdf_rs::Robot {
    let n = arm.n();
    let base = errors.base.unwrap_or([0.0, 0.0]);
    let mut links = vec![link("base_link")];
    let mut joints = vec![];
    for k in 0..n {
        let child = format!("link{}", k + 1);
        let parent = if k == 0 {
            "base_link".to_string()
        } else {
            format!("link{k}")
        };
        let at = if k == 0 {
            [base[0], base[1]]
        } else {
            [arm.lengths()[k - 1] + errors.dl[k - 1], 0.0]
        };
        let frame = placement(&[at[0], at[1], 0.0, 0.0, 0.0, errors.dq[k]]);
        let range = arm.limits()[k];
        let mut j = fixed(format!("joint{}", k + 1), &parent, &child, pose_of(&frame, per_metre));
        j.axis = urdf_rs::Axis {
            xyz: urdf_rs::Vec3([0.0, 0.0, 1.0]),
        };
        if range.is_full() {
            j.joint_type = urdf_rs::JointType::Continuous;
        } else {
            j.joint_type = urdf_rs::JointType::Revolute;
            j.limit = urdf_rs::JointLimit {
                lower: range.min,
                upper: range.max,
                effort: 0.0,
                velocity: 0.0,
                ..urdf_rs::JointLimit::default()
            };
        }
        joints.push(j);
        links.push(link(&child));
    }
    let tip = placement(&[arm.lengths()[n - 1] + errors.dl[n - 1], 0.0, 0.0, 0.0, 0.0, 0.0]);
    links.push(link("armcal_marker1"));
    joints.push(fixed(
        "armcal_marker1_joint".into(),
        &format!("link{n}"),
        "armcal_marker1",
        pose_of(&tip, per_metre),
    ));
    urdf_rs::Robot {
        name: arm.name().unwrap_or("planar_arm").to_string(),
        version: None,
        links,
        joints,
        materials: vec![],
    }
}
