//! Reading a URDF (parsed by `urdf-rs`) into a serial [`Chain`]: the path of joints
//! from the base link to the tip link, fixed joints folded into the next frame,
//! lengths converted from the URDF's metres into the robot file's unit.
//!
//! Every refusal is a [`UrdfError`] with the file and the line of the element at
//! fault: xacro input, a file that does not parse, several roots, a missing link, a
//! branching chain without `tip_link`, a non-unit axis, floating, planar or spherical
//! joints, mimic joints, empty limits.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use nalgebra::{Unit, Vector3};

use crate::error::urdf::UrdfError;
use crate::error::FileError;
use crate::io::urdf_check::{check_text, check_tree, line_of};
use crate::limits::{MAX_JOINTS, MAX_JOINT_DEG, MAX_LENGTH_M};
use crate::model::calibration_model::JointKind;
use crate::model::joint::JointRange;
use crate::model::spatial::chain::{placement, Chain, ChainJoint, Frame};

/// Which chain to take from a URDF, and in which unit.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ChainSelection {
    /// The base link; default: the URDF's root.
    pub base_link: Option<String>,
    /// The tip link; default: the only leaf below the base.
    pub tip_link: Option<String>,
    /// Length units per metre (1000 for mm).
    pub per_metre: f64,
}

/// A URDF parsed and its chain extracted.
#[derive(Debug, Clone)]
pub struct UrdfChain {
    /// The parsed robot (kept to write the calibrated URDF).
    pub robot: urdf_rs::Robot,
    /// The chain, in the selection's unit.
    pub chain: Chain,
    /// The URDF joints on the path, base to tip (fixed ones too), by index in
    /// `robot.joints`, from the link where the base's and the tip's branches join.
    pub path: Vec<usize>,
    /// T_join→base: the fixed joints from that joining link down to the base link
    /// (identity when the base is an ancestor of the tip, as usual).
    pub above: Frame,
}

fn err(path: &Path, text: &str, name: &str, source: UrdfError) -> FileError {
    FileError::Urdf {
        path: path.to_path_buf(),
        line: if name.is_empty() { 1 } else { line_of(text, name) },
        source,
    }
}

/// The first xacro construct of a URDF outside its comments: an element `<xacro:…>`
/// or a `${…}` or `$(…)` substitution, with its byte offset. A `xmlns:xacro`
/// declaration on `<robot>` is not one: xacro leaves it in the plain URDF it writes, and
/// vendors' packages ship such files.
fn xacro_construct(text: &str) -> Option<(usize, String)> {
    let mut at = 0;
    while at < text.len() {
        let rest = &text[at..];
        if rest.starts_with("<!--") {
            at += rest.find("-->").map_or(rest.len(), |e| e + 3);
            continue;
        }
        if rest.starts_with("<xacro:") || rest.starts_with("${") || rest.starts_with("$(") {
            let end = rest
                .char_indices()
                .find(|&(i, c)| i > 0 && (c.is_whitespace() || c == '>' || c == '"'))
                .map_or(rest.len(), |(i, _)| i);
            let shown: String = rest[..end].chars().take(40).collect();
            return Some((at, shown));
        }
        at += rest.chars().next().map_or(1, char::len_utf8);
    }
    None
}

/// Parses URDF text (`path` names it in errors): refused when it holds a xacro
/// construct, nests too deep or has a bad quaternion (before the parser sees it), or
/// when its links are not a tree of uniquely named links and joints
/// (`io/urdf_check.rs`).
pub fn parse_urdf(text: &str, path: &Path) -> Result<urdf_rs::Robot, FileError> {
    if let Some((at, construct)) = xacro_construct(text) {
        return Err(FileError::Urdf {
            path: path.to_path_buf(),
            line: 1 + text[..at].matches('\n').count(),
            source: UrdfError::Xacro { construct },
        });
    }
    check_text(text, path)?;
    let robot = urdf_rs::read_from_string(text).map_err(|e| FileError::Urdf {
        path: path.to_path_buf(),
        line: 1,
        source: UrdfError::Parse(e.to_string()),
    })?;
    check_tree(&robot, text, path)?;
    Ok(robot)
}

/// The URDF origin (xyz in metres, rpy) as a frame in the target unit.
pub(crate) fn origin_frame(pose: &urdf_rs::Pose, per_metre: f64) -> Frame {
    let (t, r) = (pose.xyz.0, pose.rpy.0);
    placement(&[t[0] * per_metre, t[1] * per_metre, t[2] * per_metre, r[0], r[1], r[2]])
}

/// Extracts the chain that `selection` names from `text` (module docs).
pub fn read_chain(text: &str, path: &Path, selection: &ChainSelection) -> Result<UrdfChain, FileError> {
    let robot = parse_urdf(text, path)?;
    let links: BTreeSet<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    let known = || links.iter().copied().collect::<Vec<_>>().join(", ");
    // The joint whose child each link is, and the children of each link.
    let mut parent_joint: BTreeMap<&str, usize> = BTreeMap::new();
    let mut children: BTreeMap<&str, Vec<&str>> = BTreeMap::new();
    for (i, j) in robot.joints.iter().enumerate() {
        for (field, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !links.contains(link.as_str()) {
                return Err(err(
                    path,
                    text,
                    &j.name,
                    UrdfError::MissingLink {
                        field: format!("joint `{}` {field}", j.name),
                        link: link.clone(),
                        known: known(),
                    },
                ));
            }
        }
        parent_joint.insert(j.child.link.as_str(), i);
        children
            .entry(j.parent.link.as_str())
            .or_default()
            .push(j.child.link.as_str());
    }
    let base = match &selection.base_link {
        Some(b) if !links.contains(b.as_str()) => {
            return Err(err(
                path,
                text,
                "",
                UrdfError::MissingLink {
                    field: "base_link".into(),
                    link: b.clone(),
                    known: known(),
                },
            ))
        }
        Some(b) => b.clone(),
        None => {
            let roots: Vec<&str> = links
                .iter()
                .copied()
                .filter(|l| !parent_joint.contains_key(l))
                .collect();
            if roots.len() != 1 {
                return Err(err(
                    path,
                    text,
                    "",
                    UrdfError::Roots {
                        roots: roots.len(),
                        names: roots.join(", "),
                    },
                ));
            }
            roots[0].to_string()
        }
    };
    let tip = match &selection.tip_link {
        Some(t) if !links.contains(t.as_str()) => {
            return Err(err(
                path,
                text,
                "",
                UrdfError::MissingLink {
                    field: "tip_link".into(),
                    link: t.clone(),
                    known: known(),
                },
            ))
        }
        Some(t) => t.clone(),
        None => {
            // The leaves below the base (a depth-first walk; a cycle cannot occur since
            // every link has at most one parent joint recorded).
            let mut leaves = vec![];
            let mut stack = vec![base.as_str()];
            let mut seen = BTreeSet::new();
            while let Some(l) = stack.pop() {
                if !seen.insert(l) {
                    continue;
                }
                match children.get(l) {
                    Some(c) if !c.is_empty() => stack.extend(c.iter().copied()),
                    _ => leaves.push(l),
                }
            }
            if leaves.len() != 1 {
                leaves.sort_unstable();
                return Err(err(
                    path,
                    text,
                    &base,
                    UrdfError::Branching {
                        base: base.clone(),
                        leaves: leaves.join(", "),
                    },
                ));
            }
            leaves[0].to_string()
        }
    };
    // The links from the tip up to the root.
    let mut tip_up: Vec<&str> = vec![tip.as_str()];
    while let Some(&j) = parent_joint.get(tip_up[tip_up.len() - 1]) {
        if tip_up.len() > robot.joints.len() {
            break; // a cycle (refused by `check_tree` already)
        }
        tip_up.push(robot.joints[j].parent.link.as_str());
    }
    // From the base up across fixed joints to the first link above the tip: the chain
    // joins base and tip through it (ROS-Industrial's `base`, a fixed child of
    // `base_link`, is such a base).
    let mut up_joints = vec![];
    let mut at = base.as_str();
    while !tip_up.contains(&at) {
        let Some(&j) = parent_joint.get(at) else {
            return Err(err(
                path,
                text,
                &tip,
                UrdfError::NotBelow {
                    tip: tip.clone(),
                    base: base.clone(),
                },
            ));
        };
        let joint = &robot.joints[j];
        if joint.joint_type != urdf_rs::JointType::Fixed {
            return Err(err(
                path,
                text,
                &joint.name,
                UrdfError::MovingAbove {
                    base: base.clone(),
                    joint: joint.name.clone(),
                },
            ));
        }
        up_joints.push(j);
        at = joint.parent.link.as_str();
    }
    let join = at;
    // T_join→base, the fixed joints from the joining link down to the base.
    let above = up_joints.iter().rev().fold(Frame::identity(), |f, &j| {
        f * origin_frame(&robot.joints[j].origin, selection.per_metre)
    });
    // Walk up from the tip to the joining link.
    let mut path_joints = vec![];
    let mut at = tip.as_str();
    while at != join {
        let Some(&j) = parent_joint.get(at) else {
            return Err(err(
                path,
                text,
                &tip,
                UrdfError::NotBelow {
                    tip: tip.clone(),
                    base: base.clone(),
                },
            ));
        };
        path_joints.push(j);
        at = robot.joints[j].parent.link.as_str();
    }
    path_joints.reverse();
    let chain = fold(
        &robot,
        &path_joints,
        text,
        path,
        selection,
        &base,
        &tip,
        above.inverse(),
    )?;
    Ok(UrdfChain {
        robot,
        chain,
        path: path_joints,
        above,
    })
}

/// Folds the fixed joints of the path into the moving ones' origins, from `start` (the
/// joining link's frame seen from the base's).
fn fold(
    robot: &urdf_rs::Robot,
    path_joints: &[usize],
    text: &str,
    path: &Path,
    selection: &ChainSelection,
    base: &str,
    tip: &str,
    start: Frame,
) -> Result<Chain, FileError> {
    let mut joints = vec![];
    let mut ranges = vec![];
    // The base frame seen from the joining link's: identity unless the base is below it.
    let mut pending = start;
    for &i in path_joints {
        let j = &robot.joints[i];
        let fail = |source| Err(err(path, text, &j.name, source));
        let o = origin_frame(&j.origin, selection.per_metre);
        if !o.to_homogeneous().iter().all(|v| v.is_finite()) || !j.axis.xyz.0.iter().all(|v| v.is_finite()) {
            return fail(UrdfError::NotFinite { joint: j.name.clone() });
        }
        if let Some(&v) = j.origin.xyz.0.iter().find(|v| v.abs() > MAX_LENGTH_M) {
            return fail(UrdfError::OutOfBounds {
                joint: j.name.clone(),
                field: "origin xyz",
                value: v,
                max: MAX_LENGTH_M,
                unit: "m",
            });
        }
        use urdf_rs::JointType as T;
        let kind = match j.joint_type {
            T::Fixed => {
                pending *= o;
                continue;
            }
            T::Revolute | T::Continuous => JointKind::Revolute,
            T::Prismatic => JointKind::Prismatic,
            T::Floating => {
                return fail(UrdfError::UnsupportedJoint {
                    joint: j.name.clone(),
                    kind: "floating",
                })
            }
            T::Planar => {
                return fail(UrdfError::UnsupportedJoint {
                    joint: j.name.clone(),
                    kind: "planar",
                })
            }
            T::Spherical => {
                return fail(UrdfError::UnsupportedJoint {
                    joint: j.name.clone(),
                    kind: "spherical",
                })
            }
        };
        if let Some(m) = &j.mimic {
            return fail(UrdfError::Mimic {
                joint: j.name.clone(),
                of: m.joint.clone(),
            });
        }
        let a = Vector3::from(j.axis.xyz.0);
        let norm = a.norm();
        if (norm - 1.0).abs() > 1e-6 {
            return fail(UrdfError::NonUnitAxis {
                joint: j.name.clone(),
                x: a.x,
                y: a.y,
                z: a.z,
                norm,
            });
        }
        let range = if j.joint_type == T::Continuous {
            JointRange::FULL
        } else {
            let scale = if kind == JointKind::Prismatic {
                selection.per_metre
            } else {
                1.0
            };
            // Empty or missing limits are recorded as given: the robot file may override
            // them, and `check_ranges` refuses what remains empty.
            JointRange {
                min: j.limit.lower * scale,
                max: j.limit.upper * scale,
            }
        };
        if joints.len() == MAX_JOINTS {
            return fail(UrdfError::TooMany {
                what: "moving joints in the chain",
                count: path_joints
                    .iter()
                    .filter(|&&i| robot.joints[i].joint_type != T::Fixed)
                    .count(),
                max: MAX_JOINTS,
            });
        }
        joints.push(ChainJoint {
            name: j.name.clone(),
            kind,
            origin: pending * o,
            axis: Unit::new_normalize(a),
        });
        ranges.push(range);
        pending = Frame::identity();
    }
    if joints.is_empty() {
        return Err(err(
            path,
            text,
            "",
            UrdfError::NoJoints {
                base: base.to_string(),
                tip: tip.to_string(),
            },
        ));
    }
    Ok(Chain {
        base_link: base.to_string(),
        tip_link: tip.to_string(),
        joints,
        ranges,
        tip: pending,
    })
}

/// Checks the chain's ranges after the robot file's overrides: every range non-empty
/// and within the declared bounds (docs/formats.md "Limits"): ±[`MAX_JOINT_DEG`] for a
/// revolute joint, ±[`MAX_LENGTH_M`] for a prismatic one (`per_metre` converts it).
pub fn check_ranges(chain: &Chain, text: &str, path: &Path, per_metre: f64) -> Result<(), FileError> {
    for (j, r) in chain.joints.iter().zip(&chain.ranges) {
        if !(r.min.is_finite() && r.max.is_finite() && r.min < r.max) {
            return Err(err(
                path,
                text,
                &j.name,
                UrdfError::BadLimits {
                    joint: j.name.clone(),
                    lower: r.min,
                    upper: r.max,
                },
            ));
        }
        let (bound, scale, unit) = match j.kind {
            JointKind::Revolute => (MAX_JOINT_DEG, 1f64.to_degrees(), "degrees"),
            JointKind::Prismatic => (MAX_LENGTH_M, 1.0 / per_metre, "m"),
        };
        if let Some(v) = [r.min, r.max].into_iter().find(|v| (v * scale).abs() > bound) {
            return Err(err(
                path,
                text,
                &j.name,
                UrdfError::OutOfBounds {
                    joint: j.name.clone(),
                    field: "a joint limit (the URDF's, or joint_min/joint_max)",
                    value: v * scale,
                    max: bound,
                    unit,
                },
            ));
        }
    }
    Ok(())
}

/// The arm's mass points for the compliance's torques (`model::spatial::compliance`):
/// for each moving joint s of the chain, every link of the subtree below it up to the
/// next moving joint of the chain (branches included, their joints at zero), as a point
/// of its `<inertial>` mass at its centre of mass, in joint s's moved frame (the
/// chain's unit). `None` when a link that a moving joint at or after `first` moves
/// has no mass: a vendor URDF without inertials (massless frames on fixed joints, such
/// as `flange` and `tool0`, are allowed).
pub fn chain_masses(
    robot: &urdf_rs::Robot,
    chain: &Chain,
    first: usize,
    per_metre: f64,
) -> Option<Vec<crate::model::spatial::compliance::MassPoint>> {
    use crate::model::spatial::compliance::MassPoint;
    let links: BTreeMap<&str, &urdf_rs::Link> = robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let mut below: BTreeMap<&str, Vec<&urdf_rs::Joint>> = BTreeMap::new();
    for j in &robot.joints {
        below.entry(j.parent.link.as_str()).or_default().push(j);
    }
    let by_name: BTreeMap<&str, &urdf_rs::Joint> = robot.joints.iter().map(|j| (j.name.as_str(), j)).collect();
    let mut points = vec![];
    for (s, joint) in chain.joints.iter().enumerate() {
        let start = by_name.get(joint.name.as_str())?.child.link.as_str();
        let next = chain.joints.get(s + 1).map(|j| j.name.as_str());
        // Depth-first from the joint's child link; a link is visited once (the tree
        // was checked when the chain was read).
        let mut stack: Vec<(&str, Frame, bool)> = vec![(start, Frame::identity(), true)];
        let mut seen = BTreeSet::new();
        while let Some((name, frame, moved)) = stack.pop() {
            if !seen.insert(name) {
                continue;
            }
            let link = links.get(name)?;
            let m = link.inertial.mass.value;
            if !(m.is_finite() && m >= 0.0) {
                return None;
            }
            if m == 0.0 && moved && s >= first {
                return None;
            }
            if m > 0.0 {
                let at = frame * origin_frame(&link.inertial.origin, per_metre) * nalgebra::Point3::origin();
                points.push(MassPoint {
                    segment: s,
                    at: at.coords,
                    mass: m,
                });
            }
            for j in below.get(name).into_iter().flatten() {
                if Some(j.name.as_str()) == next {
                    continue;
                }
                let fixed = j.joint_type == urdf_rs::JointType::Fixed;
                stack.push((
                    j.child.link.as_str(),
                    frame * origin_frame(&j.origin, per_metre),
                    moved && !fixed,
                ));
            }
        }
    }
    Some(points)
}
