//! The robot file (TOML, docs/formats.md): every kind, one reader. A file with
//! `lengths` is a planar arm (`io::toml_file`); a file with `urdf` names a URDF chain
//! (docs/spatial.md), which is the planar arm of model (1) when its joints turn about
//! parallel axes (`model::planar::chain`) and a spatial serial arm otherwise.
//!
//! Units in files: lengths in the robot's `unit` ("mm" by default for URDF robots, or
//! "m"), angles in degrees, prismatic joints in the length unit. Inside the library:
//! the same lengths, angles in radians.

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::Vector3;
use serde::Deserialize;
use toml::Spanned;

use crate::error::shown::shown;
use crate::error::FileError;
use crate::io::text::{at, from_toml, read_text, Exact};
use crate::io::urdf_file::{check_ranges, read_chain, ChainSelection};
use crate::limits::{MAX_JOINT_DEG, MAX_LENGTH_M, MAX_MARKERS, SIGMA_ANGLE_RANGE_DEG, SIGMA_RANGE_M};
use crate::model::calibration_model::JointKind;
use crate::model::joint::JointRange;
use crate::model::planar::arm::{PlanarArm, PlanarArmSpec, Region};
use crate::model::planar::chain::{planar_chain, PlanarChain};
use crate::model::robot::{Estimation, LengthUnit, Robot, RobotModel, UrdfSource};
use crate::model::spatial::arm::{Box3, Coupling, CouplingTerm, ErrorModel, Measure, SpatialArm};
use crate::model::spatial::compliance::Compliance;
use crate::model::table_layout::{AngleUnit, ColumnSource, Delimiter, TableLayout, MAX_MAPPED_COLUMN};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct UrdfRobotToml {
    name: Option<String>,
    urdf: Spanned<String>,
    base_link: Option<String>,
    tip_link: Option<String>,
    unit: Option<Spanned<String>>,
    joint_min: Option<Spanned<Vec<f64>>>,
    joint_max: Option<Spanned<Vec<f64>>>,
    sigma: Option<Spanned<f64>>,
    sigma_angle: Option<Spanned<f64>>,
    errors: Option<Spanned<ErrorsToml>>,
    fixed: Option<Spanned<Vec<String>>>,
    prior: Option<Spanned<PriorToml>>,
    coupling: Option<Vec<Spanned<CouplingToml>>>,
    compliance: Option<Spanned<ErrorsToml>>,
    gravity: Option<Spanned<[f64; 3]>>,
    payload: Option<Spanned<PayloadToml>>,
    measure: Option<Spanned<MeasureToml>>,
    region: Option<Spanned<Box3Toml>>,
    /// For a planar chain: also identify the base position (x₀, y₀).
    #[serde(default)]
    base_offset: bool,
    /// The layout of measurement files (read by [`data_layout`]).
    #[serde(rename = "data")]
    _data: Option<serde::de::IgnoredAny>,
}

/// The `[data]` table of a robot file (docs/formats.md "Measurement layouts").
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DataToml {
    columns: Option<BTreeMap<String, Spanned<toml::Value>>>,
    delimiter: Option<Spanned<String>>,
    angle_unit: Option<Spanned<String>>,
}

#[derive(Deserialize)]
struct DataOnly {
    data: Option<DataToml>,
}

/// The layout of a robot's measurement and target files: the robot file's `[data]`
/// (`columns = { q1 = 16, x1 = "X", … }`, `delimiter`, `angle_unit`), or the default.
fn data_layout(text: &str, path: &Path) -> Result<TableLayout, FileError> {
    let raw: DataOnly = from_toml(text, path)?;
    let Some(d) = raw.data else {
        return Ok(TableLayout::default());
    };
    let mut layout = TableLayout::default();
    if let Some(cols) = d.columns {
        let mut map = BTreeMap::new();
        for (name, v) in cols {
            let source = match v.get_ref() {
                toml::Value::Integer(i) if (1..=MAX_MAPPED_COLUMN as i64).contains(i) => {
                    ColumnSource::Index(*i as usize)
                }
                toml::Value::String(s) if !s.is_empty() => ColumnSource::Name(s.clone()),
                other => {
                    return Err(at(
                        path,
                        text,
                        v.span(),
                        format!("`data.columns.{name}` = {other}: give a column number from 1 to {MAX_MAPPED_COLUMN} or a header name"),
                    ))
                }
            };
            map.insert(name.to_ascii_lowercase(), source);
        }
        layout.columns = Some(map);
    }
    if let Some(dl) = d.delimiter {
        layout.delimiter = Delimiter::parse(dl.get_ref()).ok_or_else(|| {
            at(
                path,
                text,
                dl.span(),
                format!(
                    "`data.delimiter` = \"{}\": expected auto, comma, semicolon, tab or space",
                    dl.get_ref()
                ),
            )
        })?;
    }
    if let Some(u) = d.angle_unit {
        layout.angle_unit = AngleUnit::parse(u.get_ref()).ok_or_else(|| {
            at(
                path,
                text,
                u.span(),
                format!("`data.angle_unit` = \"{}\": expected deg or rad", u.get_ref()),
            )
        })?;
    }
    Ok(layout)
}

/// `errors`: a string form or a list of groups (docs/spatial.md "Error groups").
#[derive(Deserialize)]
#[serde(untagged)]
enum ErrorsToml {
    One(String),
    Groups(Vec<String>),
}

/// `[payload]`: a mass (kg) at a point of the tip frame (length unit).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PayloadToml {
    mass: f64,
    #[serde(default)]
    com: [f64; 3],
}

/// `[prior]`: standard deviations by kind and by name (docs/spatial.md).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PriorToml {
    length: Option<f64>,
    angle: Option<f64>,
    names: Option<BTreeMap<String, f64>>,
}

/// One `[[coupling]]`: θ(joint) = q(joint) + factor·q(plus).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CouplingToml {
    joint: String,
    plus: String,
    factor: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MeasureToml {
    kind: String,
    markers: Option<Vec<Exact<3>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Box3Toml {
    x: Exact<2>,
    y: Exact<2>,
    z: Exact<2>,
}

/// True when a robot file's text has a top-level `urdf` key (a URDF chain).
pub fn names_urdf(text: &str) -> bool {
    text.parse::<toml::Table>().is_ok_and(|t| t.contains_key("urdf"))
}

/// Parses a robot file of any kind from its text (module docs); `path` names it in
/// errors and locates a URDF (relative to the file's folder).
pub fn parse_robot_file(text: &str, path: &Path) -> Result<Robot, FileError> {
    let robot = if names_urdf(text) {
        parse_urdf_robot(text, path)?
    } else {
        Robot::from_arm(crate::io::toml_file::parse_planar_robot(text, path)?)
    };
    Ok(robot.with_data_layout(data_layout(text, path)?))
}

/// Reads a robot file of any kind ([`parse_robot_file`]).
pub fn read_robot_file(path: &Path) -> Result<Robot, FileError> {
    Ok(parse_robot_file(&read_text(path)?, path)?.with_file(path))
}

/// The planar arm of a robot file (docs/formats.md "Robot file") from its text; `path`
/// names it in errors. A file with `urdf` names a URDF chain: its planar arm when the
/// chain is model (1) ([`crate::model::planar::chain`]), else [`FileError::Spatial`]
/// (every kind of robot: [`parse_robot_file`]).
pub fn parse_robot(text: &str, path: &Path) -> Result<PlanarArm, FileError> {
    let robot = parse_robot_file(text, path)?;
    match (robot.planar(), robot.not_planar()) {
        (Some(arm), _) => Ok(arm.clone()),
        (None, reason) => Err(FileError::Spatial {
            path: path.to_path_buf(),
            reason: reason.cloned().unwrap_or(crate::error::NotPlanar::Measurement),
        }),
    }
}

/// Reads the planar arm of a robot file ([`parse_robot`]).
pub fn read_robot(path: &Path) -> Result<PlanarArm, FileError> {
    parse_robot(&read_text(path)?, path)
}

fn parse_urdf_robot(text: &str, path: &Path) -> Result<Robot, FileError> {
    let raw: UrdfRobotToml = from_toml(text, path)?;
    let unit = match raw.unit.as_ref().map(|u| (u.get_ref().as_str(), u.span())) {
        None | Some(("mm", _)) => LengthUnit::Mm,
        Some(("m", _)) => LengthUnit::M,
        Some((other, span)) => {
            return Err(at(
                path,
                text,
                span,
                format!("`unit` = \"{other}\": expected \"mm\" or \"m\""),
            ))
        }
    };
    let measure = match &raw.measure {
        None => Measure::Position {
            markers: vec![Vector3::zeros()],
        },
        Some(m) => match (m.get_ref().kind.as_str(), &m.get_ref().markers) {
            ("position", markers) => {
                let markers: Vec<Vector3<f64>> = markers
                    .clone()
                    .unwrap_or_else(|| vec![Exact([0.0; 3])])
                    .into_iter()
                    .map(|m| Vector3::from(m.0))
                    .collect();
                if markers.is_empty() || markers.iter().any(|p| !p.iter().all(|v| v.is_finite())) {
                    return Err(at(
                        path,
                        text,
                        m.span(),
                        "`measure.markers`: give at least one finite [x, y, z]".into(),
                    ));
                }
                if markers.len() > MAX_MARKERS {
                    return Err(at(
                        path,
                        text,
                        m.span(),
                        format!(
                            "`measure.markers`: {} markers; armcal reads at most {MAX_MARKERS}",
                            markers.len()
                        ),
                    ));
                }
                let bound = MAX_LENGTH_M * unit.per_metre();
                if let Some(v) = markers.iter().flat_map(|p| p.iter()).find(|v| v.abs() > bound) {
                    return Err(at(
                        path,
                        text,
                        m.span(),
                        format!(
                            "`measure.markers`: {} is beyond the bound ±{bound} {} (1 km); check the number and the unit",
                            shown(*v),
                            unit.symbol()
                        ),
                    ));
                }
                Measure::Position { markers }
            }
            ("pose", None) => Measure::Pose,
            ("pose", Some(_)) => {
                return Err(at(
                    path,
                    text,
                    m.span(),
                    "`measure.markers` applies to kind = \"position\" only".into(),
                ))
            }
            (other, _) => {
                return Err(at(
                    path,
                    text,
                    m.span(),
                    format!("`measure.kind` = \"{other}\": expected \"position\" or \"pose\""),
                ))
            }
        },
    };
    let errors = error_model(raw.errors.as_ref(), &measure, text, path)?;
    let bounded = |v: &Option<Spanned<f64>>, name: &str, default: f64, (lo, hi): (f64, f64), unit: &str| match v {
        None => Ok(default),
        Some(s) if (lo..=hi).contains(s.get_ref()) => Ok(*s.get_ref()),
        Some(s) => Err(at(
            path,
            text,
            s.span(),
            format!(
                "`{name}` = {} is out of range: give a number from {lo:e} to {hi:e} {unit}",
                shown(*s.get_ref())
            ),
        )),
    };
    let per_metre = unit.per_metre();
    let (lo, hi) = SIGMA_RANGE_M;
    let sigma_range = (lo * per_metre, hi * per_metre);
    let sigma = bounded(
        &raw.sigma,
        "sigma",
        0.05 * per_metre / 1000.0,
        sigma_range,
        unit.symbol(),
    )?;
    let sigma_angle = bounded(&raw.sigma_angle, "sigma_angle", 0.01, SIGMA_ANGLE_RANGE_DEG, "degrees")?.to_radians();
    let urdf_path = path.parent().unwrap_or(Path::new(".")).join(raw.urdf.get_ref());
    let urdf_text = read_text(&urdf_path)?;
    let selection = ChainSelection {
        base_link: raw.base_link.clone(),
        tip_link: raw.tip_link.clone(),
        per_metre: unit.per_metre(),
    };
    let mut urdf = read_chain(&urdf_text, &urdf_path, &selection)?;
    let n = urdf.chain.joints.len();
    let urdf_ranges = urdf.chain.ranges.clone();
    let coupling = coupling(raw.coupling.as_deref(), &urdf.chain, text, path)?;
    given_ranges_default(&mut urdf.chain, &coupling, &urdf_ranges);
    for (key, list, is_min) in [
        ("joint_min", &raw.joint_min, true),
        ("joint_max", &raw.joint_max, false),
    ] {
        let Some(list) = list else { continue };
        if list.get_ref().len() != n {
            return Err(at(
                path,
                text,
                list.span(),
                format!(
                    "`{key}` has {} entries; the chain has {n} moving joints",
                    list.get_ref().len()
                ),
            ));
        }
        for (j, &v) in list.get_ref().iter().enumerate() {
            if !v.is_finite() {
                return Err(at(path, text, list.span(), format!("`{key}`[{}] is not finite", j + 1)));
            }
            let (bound, what) = match urdf.chain.joints[j].kind {
                JointKind::Revolute => (MAX_JOINT_DEG, "°".to_string()),
                JointKind::Prismatic => (MAX_LENGTH_M * per_metre, format!(" {}", unit.symbol())),
            };
            if v.abs() > bound {
                return Err(at(
                    path,
                    text,
                    list.span(),
                    format!("`{key}`[{}] = {} is beyond the bound ±{bound}{what}", j + 1, shown(v)),
                ));
            }
            let v = match urdf.chain.joints[j].kind {
                JointKind::Revolute => v.to_radians(),
                JointKind::Prismatic => v,
            };
            let r = &mut urdf.chain.ranges[j];
            if is_min {
                r.min = v;
            } else {
                r.max = v;
            }
        }
    }
    check_ranges(&urdf.chain, &urdf_text, &urdf_path, unit.per_metre())?;
    let region = match &raw.region {
        None => None,
        Some(r) => {
            let b = r.get_ref();
            let (bx, by, bz) = (b.x.0, b.y.0, b.z.0);
            let bound = MAX_LENGTH_M * per_metre;
            if [bx, by, bz]
                .iter()
                .any(|v| !(v[0].is_finite() && v[1].is_finite() && v[0] < v[1]) || v[0] < -bound || v[1] > bound)
            {
                return Err(at(
                    path,
                    text,
                    r.span(),
                    format!(
                        "`region`: each of x, y, z must be [min, max] with min < max, within ±{bound} {} (1 km)",
                        unit.symbol()
                    ),
                ));
            }
            Some(Box3 { x: bx, y: by, z: bz })
        }
    };
    let name = raw.name.clone().unwrap_or_else(|| urdf.robot.name.clone());
    let compliance = compliance(&raw, &urdf, per_metre, text, path)?;
    let mut arm = SpatialArm {
        chain: urdf.chain,
        measure,
        errors,
        region,
        coupling,
        compliance,
    };
    if let Some(p) = arm.payload() {
        let levels = p.levels.clone();
        arm.set_payload_levels(levels);
    }
    let estimation = estimation(&raw, &arm, unit, text, path)?;
    // What only the spatial model carries keeps a planar chain spatial.
    let setup = [
        (raw.coupling.is_some(), "[[coupling]]"),
        (
            matches!(raw.errors.as_ref().map(|e| e.get_ref()), Some(ErrorsToml::Groups(_))),
            "errors = [...]",
        ),
        (raw.fixed.is_some(), "fixed"),
        (raw.prior.is_some(), "[prior]"),
        (raw.compliance.is_some(), "compliance"),
    ]
    .into_iter()
    .find_map(|(given, key)| given.then_some(key));
    let source = UrdfSource {
        document: urdf.robot,
        path: urdf.path,
        file: urdf_path,
        above: urdf.above,
        chain: arm.clone(),
    };
    let planar = match (planar_chain(&arm, raw.base_offset), setup) {
        (Ok(_), Some(key)) => Err(crate::error::NotPlanar::Setup { key }),
        (chain, _) => chain,
    };
    let (model, not_planar) = match planar {
        Ok(chain) => {
            let plane_region = match &region {
                None => None,
                Some(b) => Some(chain.region(b).map_err(|miss| {
                    at(
                        path,
                        text,
                        raw.region.as_ref().map_or(0..0, |r| r.span()),
                        format!("`region`: {miss}"),
                    )
                })?),
            };
            let arm =
                planar_arm(&chain, &name, raw.base_offset, sigma, plane_region).map_err(|source| FileError::Arm {
                    path: path.to_path_buf(),
                    source,
                })?;
            (RobotModel::Planar(arm), None)
        }
        Err(reason) => (
            RobotModel::Spatial {
                arm,
                sigma,
                sigma_angle,
            },
            Some(reason),
        ),
    };
    Ok(Robot::new(Some(name), model, Some(unit), Some(source), not_planar).with_estimation(estimation))
}

/// The error groups of `errors` (docs/spatial.md "Error groups"): `"placement"` (the
/// default) or `"offsets"`, or a list of groups.
fn error_model(
    raw: Option<&Spanned<ErrorsToml>>,
    measure: &Measure,
    text: &str,
    path: &Path,
) -> Result<ErrorModel, FileError> {
    let Some(raw) = raw else {
        return Ok(ErrorModel::placement(measure));
    };
    let fail = |msg: String| Err(at(path, text, raw.span(), msg));
    match raw.get_ref() {
        ErrorsToml::One(s) => match s.as_str() {
            "placement" => Ok(ErrorModel::placement(measure)),
            "offsets" => Ok(ErrorModel::OFFSETS),
            other => fail(format!(
                "`errors` = \"{other}\": expected \"placement\", \"offsets\" or a list of groups (\"placement\", \"offsets\", \"base\", \"markers\", \"tool\")"
            )),
        },
        ErrorsToml::Groups(list) => {
            let mut e = ErrorModel {
                base: false,
                placement: false,
                offsets: false,
                markers: false,
                tool: false,
            };
            if list.is_empty() {
                return fail("`errors` = []: give at least one group".into());
            }
            for g in list {
                match g.as_str() {
                    "base" => e.base = true,
                    "placement" => e.placement = true,
                    "offsets" => e.offsets = true,
                    "markers" if *measure == Measure::Pose => {
                        return fail(
                            "`errors`: \"markers\" needs measure.kind = \"position\"; a pose measurement has the \"tool\" group".into(),
                        )
                    }
                    "markers" => e.markers = true,
                    "tool" => e.tool = true,
                    other => {
                        return fail(format!(
                            "`errors`: unknown group \"{other}\"; the groups are \"placement\", \"offsets\", \"base\", \"markers\" and \"tool\""
                        ))
                    }
                }
            }
            Ok(e)
        }
    }
}

/// The index of a joint named by its URDF name or as `qK` (1-based).
fn joint_index(chain: &crate::model::spatial::chain::Chain, name: &str) -> Option<usize> {
    let n = chain.joints.len();
    chain.joints.iter().position(|j| j.name == name).or_else(|| {
        name.strip_prefix('q')
            .and_then(|k| k.parse::<usize>().ok())
            .filter(|k| (1..=n).contains(k))
            .map(|k| k - 1)
    })
}

/// `compliance = ["joint_2", …]` or `"all"` (every revolute joint), `gravity` (m/s²,
/// base frame) and `[payload]` (the default payload of a pose and its centre of mass):
/// docs/spatial.md "Joint compliance".
fn compliance(
    file: &UrdfRobotToml,
    urdf: &crate::io::urdf_file::UrdfChain,
    per_metre: f64,
    text: &str,
    path: &Path,
) -> Result<Compliance, FileError> {
    let (raw, gravity, chain) = (file.compliance.as_ref(), file.gravity.as_ref(), &urdf.chain);
    let mut out = Compliance::default();
    let mut magnitude = 9.81;
    if let Some(g) = gravity {
        let v = nalgebra::Vector3::from(*g.get_ref());
        let norm = v.norm();
        if !(v.iter().all(|x| x.is_finite()) && norm > 0.0 && norm <= 1000.0) {
            return Err(at(
                path,
                text,
                g.span(),
                "`gravity` must be a finite, non-zero vector of at most 1000 m/s² (the default is [0, 0, -9.81])"
                    .into(),
            ));
        }
        out.gravity = nalgebra::Unit::new_normalize(v);
        magnitude = norm;
    }
    let payload = match &file.payload {
        None => None,
        Some(p) => {
            let v = p.get_ref();
            let bound = MAX_LENGTH_M * per_metre;
            if !(v.mass.is_finite() && v.mass >= 0.0 && v.mass <= 1e5) {
                return Err(at(
                    path,
                    text,
                    p.span(),
                    format!(
                        "`payload.mass` = {}: give a mass in kg, from 0 to 100000",
                        shown(v.mass)
                    ),
                ));
            }
            if !v.com.iter().all(|c| c.is_finite() && c.abs() <= bound) {
                return Err(at(
                    path,
                    text,
                    p.span(),
                    format!("`payload.com` must be three finite coordinates of the tip frame, within ±{bound} (1 km)"),
                ));
            }
            Some(v)
        }
    };
    let Some(raw) = raw else {
        if let Some(p) = &file.payload {
            return Err(at(
                path,
                text,
                p.span(),
                "`[payload]` needs `compliance`: the payload's weight only matters to compliant joints".into(),
            ));
        }
        return Ok(out);
    };
    let names: Vec<&str> = chain.joints.iter().map(|j| j.name.as_str()).collect();
    let fail = |msg: String| Err(at(path, text, raw.span(), msg));
    let mut joints = match raw.get_ref() {
        ErrorsToml::One(s) if s == "all" => (0..chain.joints.len())
            .filter(|&j| chain.joints[j].kind == JointKind::Revolute)
            .collect(),
        ErrorsToml::One(s) => {
            return fail(format!(
                "`compliance` = \"{s}\": give \"all\" or a list of joint names ({})",
                names.join(", ")
            ))
        }
        ErrorsToml::Groups(list) => {
            let mut v = Vec::with_capacity(list.len());
            for name in list {
                let Some(j) = joint_index(chain, name) else {
                    return fail(format!(
                        "`compliance` names \"{name}\", which is not a moving joint of the chain; give URDF joint names ({}) or q1..q{}",
                        names.join(", "),
                        names.len()
                    ));
                };
                if chain.joints[j].kind != JointKind::Revolute {
                    return fail(format!(
                        "`compliance` names the prismatic joint {}: only a revolute joint's deflection under gravity is modelled",
                        names[j]
                    ));
                }
                if v.contains(&j) {
                    return fail(format!("`compliance` names {} twice", names[j]));
                }
                v.push(j);
            }
            v
        }
    };
    joints.sort_unstable();
    // The payload's centre of mass in the last moving joint's frame (the tip's origin
    // without `[payload]`); its mass is each pose's, `[payload].mass` by default.
    let (com, mass) = payload.map_or(([0.0; 3], 0.0), |p| (p.com, p.mass));
    let com = chain.tip * nalgebra::Point3::from(nalgebra::Vector3::from(com));
    out.weight = crate::model::spatial::compliance::Weight {
        gravity: magnitude,
        per_metre,
        payload: crate::model::spatial::compliance::Payload::new(com.coords, mass),
    };
    // With every moving link's mass, the torque itself (k_J); else the lumped form.
    if let Some(&first) = joints.first() {
        out.masses = crate::io::urdf_file::chain_masses(&urdf.robot, chain, first, per_metre);
    } else if let Some(p) = &file.payload {
        return Err(at(
            path,
            text,
            p.span(),
            "`[payload]` needs a compliant joint: `compliance` names none".into(),
        ));
    }
    out.joints = joints;
    Ok(out)
}

/// The `[[coupling]]` tables (docs/spatial.md "Joint readings"), with the URDF's limits
/// on θ (unbounded for a continuous joint).
fn coupling(
    raw: Option<&[Spanned<CouplingToml>]>,
    chain: &crate::model::spatial::chain::Chain,
    text: &str,
    path: &Path,
) -> Result<Coupling, FileError> {
    let Some(raw) = raw else {
        return Ok(Coupling::default());
    };
    let names: Vec<&str> = chain.joints.iter().map(|j| j.name.as_str()).collect();
    let mut terms = vec![];
    for c in raw {
        let fail = |msg: String| Err(at(path, text, c.span(), msg));
        let t = c.get_ref();
        let Some(joint) = joint_index(chain, &t.joint) else {
            return fail(format!(
                "`coupling.joint` = \"{}\" is not a moving joint of the chain; give a URDF joint name ({}) or q1..q{}",
                t.joint,
                names.join(", "),
                names.len()
            ));
        };
        let Some(plus) = joint_index(chain, &t.plus) else {
            return fail(format!(
                "`coupling.plus` = \"{}\" is not a moving joint of the chain; give a URDF joint name ({}) or q1..q{}",
                t.plus,
                names.join(", "),
                names.len()
            ));
        };
        let factor = t.factor.unwrap_or(1.0);
        if joint == plus {
            return fail(format!("`coupling`: joint {} is coupled to itself", names[joint]));
        }
        if !(factor.is_finite() && factor != 0.0 && factor.abs() <= 100.0) {
            return fail(format!(
                "`coupling.factor` = {}: give a finite, non-zero factor of at most 100 in size",
                shown(factor)
            ));
        }
        if chain.joints[joint].kind != chain.joints[plus].kind {
            return fail(format!(
                "`coupling`: {} and {} are not both revolute or both prismatic",
                names[joint], names[plus]
            ));
        }
        terms.push(CouplingTerm { joint, plus, factor });
    }
    let n = chain.joints.len();
    let mut c = nalgebra::DMatrix::<f64>::identity(n, n);
    for t in &terms {
        c[(t.joint, t.plus)] += t.factor;
    }
    if c.determinant().abs() < 1e-9 {
        return Err(at(
            path,
            text,
            raw[0].span(),
            "`coupling`: these couplings give two sets of readings the same URDF angles (θ = C·q with C singular); check the factors".into(),
        ));
    }
    let angle_ranges = chain
        .joints
        .iter()
        .zip(&chain.ranges)
        .map(|(j, r)| {
            // A continuous joint (the reader's full turn) has no limit on θ.
            if j.kind == JointKind::Revolute && *r == JointRange::FULL {
                JointRange {
                    min: f64::NEG_INFINITY,
                    max: f64::INFINITY,
                }
            } else {
                *r
            }
        })
        .collect();
    Ok(Coupling { terms, angle_ranges })
}

/// The readings' box under a coupling, before `joint_min`/`joint_max`: a coupled
/// joint's θ range less each term's factor·(its plus joint's θ range), a full turn for
/// a continuous joint (docs/spatial.md "Joint readings").
fn given_ranges_default(chain: &mut crate::model::spatial::chain::Chain, coupling: &Coupling, urdf: &[JointRange]) {
    for (j, r) in chain.ranges.iter_mut().enumerate() {
        if *r == JointRange::FULL && chain.joints[j].kind == JointKind::Revolute {
            continue;
        }
        let (mut lo, mut hi) = (urdf[j].min, urdf[j].max);
        for t in coupling.terms.iter().filter(|t| t.joint == j) {
            let p = urdf[t.plus];
            let (a, b) = (t.factor * p.min, t.factor * p.max);
            lo -= a.max(b);
            hi -= a.min(b);
        }
        *r = JointRange { min: lo, max: hi };
    }
}

/// The robot file's `fixed` and `[prior]` against the arm's layout (docs/spatial.md
/// "Fixed parameters and priors"): indices of the held parameters, and the prior's
/// standard deviation of each parameter (library units).
fn estimation(
    raw: &UrdfRobotToml,
    arm: &SpatialArm,
    unit: LengthUnit,
    text: &str,
    path: &Path,
) -> Result<Estimation, FileError> {
    use crate::model::calibration_model::{CalibrationModel, ParamKind};
    let layout = CalibrationModel::layout(arm);
    let names = layout.names();
    let mut held = vec![];
    if let Some(f) = &raw.fixed {
        for name in f.get_ref() {
            let Some(j) = names.iter().position(|n| n == name) else {
                return Err(at(
                    path,
                    text,
                    f.span(),
                    format!("`fixed`: {}", crate::error::DataError::unknown_parameter(name, &names)),
                ));
            };
            held.push(j);
        }
    }
    held.sort_unstable();
    held.dedup();
    let mut prior = vec![];
    if let Some(p) = &raw.prior {
        let fail = |msg: String| Err(at(path, text, p.span(), msg));
        let per_metre = unit.per_metre();
        let length_ok = |v: f64| v.is_finite() && v > 0.0 && v <= MAX_LENGTH_M * per_metre;
        let angle_ok = |v: f64| v.is_finite() && v > 0.0 && v <= 180.0;
        let raw = p.get_ref();
        if raw.length.is_none() && raw.angle.is_none() && raw.names.as_ref().is_none_or(|n| n.is_empty()) {
            return fail("`[prior]` gives no standard deviation: give `length`, `angle` or `names`".into());
        }
        if let Some(v) = raw.length.filter(|&v| !length_ok(v)) {
            return fail(format!(
                "`prior.length` = {}: give a standard deviation above 0 and at most {} {}",
                shown(v),
                MAX_LENGTH_M * per_metre,
                unit.symbol()
            ));
        }
        if let Some(v) = raw.angle.filter(|&v| !angle_ok(v)) {
            return fail(format!(
                "`prior.angle` = {}: give a standard deviation in degrees, above 0 and at most 180",
                shown(v)
            ));
        }
        prior = layout
            .params
            .iter()
            .map(|q| match q.kind {
                ParamKind::Length => raw.length,
                ParamKind::Angle => raw.angle.map(f64::to_radians),
                ParamKind::Ratio | ParamKind::Compliance | ParamKind::TorqueCompliance => None,
            })
            .collect();
        for (name, &v) in raw.names.iter().flatten() {
            let Some(j) = names.iter().position(|n| n == name) else {
                return fail(format!(
                    "`prior.names`: {}",
                    crate::error::DataError::unknown_parameter(name, &names)
                ));
            };
            if held.contains(&j) {
                return fail(format!(
                    "`prior.names`: {name} is also `fixed`; a fixed parameter is held at zero"
                ));
            }
            let kind = layout.params[j].kind;
            let ok = if kind == ParamKind::Angle {
                angle_ok(v)
            } else {
                length_ok(v)
            };
            if !ok {
                return fail(format!(
                    "`prior.names.{name}` = {}: give a standard deviation above 0 ({})",
                    shown(v),
                    if kind == ParamKind::Angle {
                        "degrees, at most 180"
                    } else {
                        unit.symbol()
                    }
                ));
            }
            prior[j] = Some(if kind == ParamKind::Angle { v.to_radians() } else { v });
        }
        for &j in &held {
            prior[j] = None;
        }
    }
    Ok(Estimation { held, prior })
}

/// The planar arm of a planar chain: its lengths and ranges in model angles (limits
/// only when some joint does not turn fully), its joint map, the file's name, base
/// offset and σ, and the region in the plane's coordinates.
fn planar_arm(
    chain: &PlanarChain,
    name: &str,
    base_offset: bool,
    sigma: f64,
    region: Option<Region>,
) -> Result<PlanarArm, crate::error::ArmError> {
    let limited = chain.ranges.iter().any(|r| !r.is_full());
    PlanarArm::new(PlanarArmSpec {
        name: Some(name.to_string()),
        lengths: chain.lengths.clone(),
        joint_min: limited.then(|| chain.ranges.iter().map(|r| r.min).collect()),
        joint_max: limited.then(|| chain.ranges.iter().map(|r| r.max).collect()),
        base_offset,
        sigma: Some(sigma),
        region,
        noise: None,
        joint_map: Some(chain.map.clone()),
    })
}
