//! The spatial robot file (TOML with `urdf`, SPEC "Spatial robot file"), its plans,
//! measurements and errors files.
//!
//! Units in files: lengths in the robot's `unit` ("mm" by default, or "m"), angles in
//! degrees, prismatic joints in the length unit. Inside the library: the same lengths,
//! angles in radians, orientations as rotation vectors.

use std::path::{Path, PathBuf};

use nalgebra::{Rotation3, Vector3};
use serde::Deserialize;
use toml::Spanned;

use crate::error::{DataError, FileError};
use crate::io::csv_table::parse_table_plain;
use crate::io::text::{at, from_toml, read_text};
use crate::io::urdf_file::{check_ranges, read_chain, ChainSelection, UrdfChain};
use crate::model::arm::{Arm, ArmSpec, Region};
use crate::model::calibration_model::{CalibrationModel, JointKind, ParamKind};
use crate::model::chain::log_map;
use crate::model::plan::Plan;
use crate::model::planar_chain::{planar_chain, NotPlanar, PlanarChain};
use crate::model::spatial::{Box3, ErrorModel, Measure, SpatialArm};

/// The length unit of a spatial robot's files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LengthUnit {
    /// Millimetres (the default).
    #[default]
    Mm,
    /// Metres (the URDF's own unit).
    M,
}

impl LengthUnit {
    /// Units per metre.
    pub fn per_metre(self) -> f64 {
        match self {
            LengthUnit::Mm => 1000.0,
            LengthUnit::M => 1.0,
        }
    }
    /// The unit's symbol.
    pub fn symbol(self) -> &'static str {
        match self {
            LengthUnit::Mm => "mm",
            LengthUnit::M => "m",
        }
    }
}

/// A spatial robot as its file describes it.
#[derive(Debug, Clone)]
pub struct SpatialRobot {
    /// The robot's name (the file's `name`, else the URDF's).
    pub name: String,
    /// The model.
    pub arm: SpatialArm,
    /// The files' length unit.
    pub unit: LengthUnit,
    /// σ of each measured coordinate (length unit).
    pub sigma: f64,
    /// σ of each measured orientation angle (rad), for `kind = "pose"`.
    pub sigma_angle: f64,
    /// The URDF and its chain.
    pub urdf: UrdfChain,
    /// The URDF's path.
    pub urdf_path: PathBuf,
    /// The planar arm of model (1) that the chain is, with the file's `base_offset`,
    /// `sigma`, limits and `[region]` (its x and y), or the condition it fails
    /// ([`crate::model::planar_chain`]). A planar chain is handed to the planar model.
    pub planar: Result<Arm, NotPlanar>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpatialToml {
    name: Option<String>,
    urdf: Spanned<String>,
    base_link: Option<String>,
    tip_link: Option<String>,
    unit: Option<Spanned<String>>,
    joint_min: Option<Spanned<Vec<f64>>>,
    joint_max: Option<Spanned<Vec<f64>>>,
    sigma: Option<Spanned<f64>>,
    sigma_angle: Option<Spanned<f64>>,
    errors: Option<Spanned<String>>,
    measure: Option<Spanned<MeasureToml>>,
    region: Option<Spanned<Box3Toml>>,
    /// For a planar chain: also identify the base position (x₀, y₀).
    #[serde(default)]
    base_offset: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MeasureToml {
    kind: String,
    markers: Option<Vec<[f64; 3]>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Box3Toml {
    x: [f64; 2],
    y: [f64; 2],
    z: [f64; 2],
}

/// True when a robot file's text has a top-level `urdf` key (a spatial robot).
pub fn is_spatial(text: &str) -> bool {
    text.parse::<toml::Table>().is_ok_and(|t| t.contains_key("urdf"))
}

/// Parses a spatial robot file from its text; `path` names it in errors and locates
/// the URDF (relative to the file's folder).
pub fn parse_spatial_robot(text: &str, path: &Path) -> Result<SpatialRobot, FileError> {
    let raw: SpatialToml = from_toml(text, path)?;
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
    let errors = match raw.errors.as_ref().map(|u| (u.get_ref().as_str(), u.span())) {
        None | Some(("placement", _)) => ErrorModel::Placement,
        Some(("offsets", _)) => ErrorModel::Offsets,
        Some((other, span)) => {
            return Err(at(
                path,
                text,
                span,
                format!("`errors` = \"{other}\": expected \"placement\" or \"offsets\""),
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
                    .unwrap_or_else(|| vec![[0.0; 3]])
                    .into_iter()
                    .map(Vector3::from)
                    .collect();
                if markers.is_empty() || markers.iter().any(|p| !p.iter().all(|v| v.is_finite())) {
                    return Err(at(
                        path,
                        text,
                        m.span(),
                        "`measure.markers`: give at least one finite [x, y, z]".into(),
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
    let positive = |v: &Option<Spanned<f64>>, name: &str, default: f64| match v {
        None => Ok(default),
        Some(s) if s.get_ref().is_finite() && *s.get_ref() > 0.0 => Ok(*s.get_ref()),
        Some(s) => Err(at(
            path,
            text,
            s.span(),
            format!("`{name}` = {} must be finite and > 0", s.get_ref()),
        )),
    };
    let sigma = positive(&raw.sigma, "sigma", 0.05 * unit.per_metre() / 1000.0)?;
    let sigma_angle = positive(&raw.sigma_angle, "sigma_angle", 0.01)?.to_radians();
    let urdf_path = path.parent().unwrap_or(Path::new(".")).join(raw.urdf.get_ref());
    let urdf_text = read_text(&urdf_path)?;
    let selection = ChainSelection {
        base_link: raw.base_link.clone(),
        tip_link: raw.tip_link.clone(),
        per_metre: unit.per_metre(),
    };
    let mut urdf = read_chain(&urdf_text, &urdf_path, &selection)?;
    let n = urdf.chain.joints.len();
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
    check_ranges(&urdf.chain, &urdf_text, &urdf_path)?;
    let region = match &raw.region {
        None => None,
        Some(r) => {
            let b = r.get_ref();
            if [b.x, b.y, b.z]
                .iter()
                .any(|v| !(v[0].is_finite() && v[1].is_finite() && v[0] < v[1]))
            {
                return Err(at(
                    path,
                    text,
                    r.span(),
                    "`region`: each of x, y, z must be [min, max] with min < max".into(),
                ));
            }
            Some(Box3 { x: b.x, y: b.y, z: b.z })
        }
    };
    let name = raw.name.clone().unwrap_or_else(|| urdf.robot.name.clone());
    let arm = SpatialArm {
        chain: urdf.chain.clone(),
        measure,
        errors,
        region,
    };
    let planar = match planar_chain(&arm, raw.base_offset) {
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
            Ok(arm)
        }
        Err(reason) => Err(reason),
    };
    Ok(SpatialRobot {
        name,
        arm,
        unit,
        sigma,
        sigma_angle,
        urdf,
        urdf_path,
        planar,
    })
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
) -> Result<Arm, crate::error::ArmError> {
    let limited = chain.ranges.iter().any(|r| !r.is_full());
    Arm::new(ArmSpec {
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

/// The planar arm of a robot file whose URDF chain is planar, or
/// [`FileError::Spatial`] naming the condition it fails.
pub fn planar_robot(text: &str, path: &Path) -> Result<Arm, FileError> {
    parse_spatial_robot(text, path)?
        .planar
        .map_err(|reason| FileError::Spatial {
            path: path.to_path_buf(),
            reason,
        })
}

/// Reads a spatial robot file.
pub fn read_spatial_robot(path: &Path) -> Result<SpatialRobot, FileError> {
    parse_spatial_robot(&read_text(path)?, path)
}

/// The plan header `q1..qn`.
pub fn spatial_plan_header(n: usize) -> Vec<String> {
    (1..=n).map(|j| format!("q{j}")).collect()
}

/// The measurement header: `q1..qn,x1,y1,z1,…` or `q1..qn,x,y,z,roll,pitch,yaw`.
pub fn spatial_measurements_header(arm: &SpatialArm) -> Vec<String> {
    let mut h = spatial_plan_header(arm.n());
    match &arm.measure {
        Measure::Position { markers } => {
            for k in 1..=markers.len() {
                h.extend([format!("x{k}"), format!("y{k}"), format!("z{k}")]);
            }
        }
        Measure::Pose => h.extend(["x", "y", "z", "roll", "pitch", "yaw"].map(String::from)),
    }
    h
}

/// Parses a table whose first n columns are joints, accepting `q1..qn` or the URDF's
/// joint names as their headers; values stay in file units.
fn parse_joint_table(
    text: &str,
    path: &Path,
    arm: &SpatialArm,
    rest: &[String],
) -> Result<(Vec<f64>, Vec<usize>), FileError> {
    let n = arm.n();
    let numbered: Vec<String> = spatial_plan_header(n).into_iter().chain(rest.iter().cloned()).collect();
    let (values, lines) = match parse_table_plain(text, path, &numbered) {
        Err(FileError::BadHeader { .. }) => {
            let named: Vec<String> = arm
                .chain
                .joints
                .iter()
                .map(|j| j.name.clone())
                .chain(rest.iter().cloned())
                .collect();
            parse_table_plain(text, path, &named).map_err(|e| match e {
                FileError::BadHeader { path, line, found, .. } => FileError::BadHeader {
                    path,
                    line,
                    found,
                    expected: format!("{} (or the URDF joint names)", numbered.join(",")),
                },
                e => e,
            })?
        }
        r => r?,
    };
    Ok((values, lines))
}

/// A data error of pose i located at its file line (and joint column).
fn located(path: &Path, lines: &[usize], e: DataError) -> FileError {
    let at = match &e {
        DataError::OutsideLimits { pose, joint, .. } => Some((*pose, *joint)),
        DataError::PoseWidth { pose, .. } | DataError::NotFinite { pose, .. } => Some((*pose, 1)),
        _ => None,
    };
    match at.and_then(|(pose, joint)| lines.get(pose.wrapping_sub(1)).map(|&l| (l, joint))) {
        Some((line, joint)) => FileError::BadField {
            path: path.to_path_buf(),
            line,
            column: joint,
            field: format!("q{joint}"),
            problem: e.to_string(),
        },
        None => FileError::Data {
            path: path.to_path_buf(),
            source: e,
        },
    }
}

/// Parses a spatial plan CSV (SPEC "Spatial plans and measurements").
pub fn parse_spatial_plan(text: &str, path: &Path, arm: &SpatialArm) -> Result<Plan, FileError> {
    let (values, lines) = parse_joint_table(text, path, arm, &[])?;
    spatial_plan_from_rows(arm, &values).map_err(|e| located(path, &lines, e))
}

/// Reads a spatial plan CSV.
pub fn read_spatial_plan(path: &Path, arm: &SpatialArm) -> Result<Plan, FileError> {
    parse_spatial_plan(&read_text(path)?, path, arm)
}

/// Spatial measurements: the poses and their m·d observations (positions, or
/// position and rotation vector).
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialMeasurements {
    /// The poses.
    pub plan: Plan,
    /// m·d observations, pose by pose.
    pub observations: Vec<f64>,
}

/// Parses a spatial measurements CSV.
pub fn parse_spatial_measurements(text: &str, path: &Path, arm: &SpatialArm) -> Result<SpatialMeasurements, FileError> {
    let header = spatial_measurements_header(arm);
    let (values, lines) = parse_joint_table(text, path, arm, &header[arm.n()..])?;
    spatial_measurements_from_rows(arm, &values).map_err(|e| located(path, &lines, e))
}

/// Reads a spatial measurements CSV.
pub fn read_spatial_measurements(path: &Path, arm: &SpatialArm) -> Result<SpatialMeasurements, FileError> {
    parse_spatial_measurements(&read_text(path)?, path, arm)
}

fn joint_cells(arm: &SpatialArm, q: &[f64]) -> Vec<String> {
    q.iter()
        .enumerate()
        .map(|(j, &v)| match arm.joint_kind(j) {
            JointKind::Revolute => format!("{:.10}", v.to_degrees()),
            JointKind::Prismatic => format!("{v:.10}"),
        })
        .collect()
}

/// A spatial plan as CSV (degrees, 10 decimals).
pub fn spatial_plan_to_csv(arm: &SpatialArm, plan: &Plan) -> String {
    let mut out = spatial_plan_header(arm.n()).join(",") + "\n";
    for q in plan.poses() {
        out += &(joint_cells(arm, q).join(",") + "\n");
    }
    out
}

/// Spatial measurements as CSV (orientations as roll, pitch, yaw in degrees).
pub fn spatial_measurements_to_csv(arm: &SpatialArm, data: &SpatialMeasurements) -> String {
    let mut out = spatial_measurements_header(arm).join(",") + "\n";
    for row in spatial_measurement_rows(arm, data) {
        out += &(row.iter().map(|v| format!("{v:.10}")).collect::<Vec<_>>().join(",") + "\n");
    }
    out
}

/// Parses a spatial errors file (`[errors]`, one `NAME = value` per non-zero
/// parameter; angles in degrees): the full parameter vector in the model's layout.
pub fn parse_spatial_errors(text: &str, path: &Path, arm: &SpatialArm) -> Result<Vec<f64>, FileError> {
    #[derive(Deserialize)]
    #[serde(deny_unknown_fields)]
    struct ErrorsFile {
        errors: std::collections::BTreeMap<String, Spanned<f64>>,
    }
    let raw: ErrorsFile = from_toml(text, path)?;
    let mut pairs = Vec::with_capacity(raw.errors.len());
    for (name, value) in &raw.errors {
        let v = *value.get_ref();
        if !v.is_finite() {
            return Err(at(path, text, value.span(), format!("`{name}` is not finite")));
        }
        pairs.push((name.clone(), v));
    }
    arm.params_from_names(&pairs).map_err(|e| {
        let span = match &e {
            DataError::UnknownParameter { name, .. } => raw.errors.get(name).map(|v| v.span()),
            _ => None,
        };
        at(path, text, span.unwrap_or(0..0), e.to_string())
    })
}

/// Reads a spatial errors file.
pub fn read_spatial_errors(path: &Path, arm: &SpatialArm) -> Result<Vec<f64>, FileError> {
    parse_spatial_errors(&read_text(path)?, path, arm)
}

/// A spatial errors file from a full parameter vector (non-zero entries only, angles
/// in degrees, every digit that round-trips).
pub fn spatial_errors_to_toml(arm: &SpatialArm, params: &[f64], comment: Option<&str>) -> String {
    let mut out = String::new();
    if let Some(c) = comment {
        for line in c.lines() {
            out += &format!("# {line}\n");
        }
    }
    out += "[errors]\n";
    for (p, &v) in arm.layout().params.iter().zip(params) {
        if v != 0.0 {
            let shown = if p.kind == ParamKind::Angle { v.to_degrees() } else { v };
            out += &format!("{} = {}\n", p.name, shown);
        }
    }
    out
}

/// Parses a spatial targets CSV: `x,y,z` (marker 1) or `x,y,z,roll,pitch,yaw` (kind
/// "pose", degrees): one target per row, orientations as rotation vectors.
pub fn parse_spatial_targets(text: &str, path: &Path, arm: &SpatialArm) -> Result<Vec<Vec<f64>>, FileError> {
    let names: Vec<String> = ["x", "y", "z", "roll", "pitch", "yaw"]
        [..if arm.measure == Measure::Pose { 6 } else { 3 }]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let (values, _) = parse_table_plain(text, path, &names)?;
    Ok(spatial_targets_from_rows(arm, &values))
}

/// Reads a spatial targets CSV.
pub fn read_spatial_targets(path: &Path, arm: &SpatialArm) -> Result<Vec<Vec<f64>>, FileError> {
    parse_spatial_targets(&read_text(path)?, path, arm)
}

/// A plan from rows of joint values in file units (degrees; prismatic joints in the
/// length unit), checked against the ranges.
pub fn spatial_plan_from_rows(arm: &SpatialArm, values: &[f64]) -> Result<Plan, DataError> {
    let n = arm.n();
    let mut q = values.to_vec();
    for row in q.chunks_mut(n) {
        for j in 0..n {
            if arm.joint_kind(j) == JointKind::Revolute {
                row[j] = row[j].to_radians();
            }
        }
    }
    let plan = Plan::from_flat(n, q)?;
    arm.check_plan(&plan)?;
    Ok(plan)
}

/// Measurements from rows `q1..qn` plus the observed columns of
/// [`spatial_measurements_header`] in file units.
pub fn spatial_measurements_from_rows(arm: &SpatialArm, values: &[f64]) -> Result<SpatialMeasurements, DataError> {
    let n = arm.n();
    let width = spatial_measurements_header(arm).len();
    let mut q = Vec::with_capacity(values.len() / width * n);
    let mut observations = Vec::with_capacity(values.len() / width * arm.obs_dim());
    for row in values.chunks(width) {
        q.extend_from_slice(&row[..n]);
        match arm.measure {
            Measure::Position { .. } => observations.extend_from_slice(&row[n..]),
            Measure::Pose => {
                observations.extend_from_slice(&row[n..n + 3]);
                let [r, p, y] = [row[n + 3], row[n + 4], row[n + 5]].map(f64::to_radians);
                observations.extend_from_slice(log_map(&Rotation3::from_euler_angles(r, p, y)).as_slice());
            }
        }
    }
    let plan = spatial_plan_from_rows(arm, &q)?;
    Ok(SpatialMeasurements { plan, observations })
}

/// Measurements as rows in file units (the inverse of
/// [`spatial_measurements_from_rows`]): joints in degrees, orientations as roll, pitch,
/// yaw in degrees.
pub fn spatial_measurement_rows(arm: &SpatialArm, data: &SpatialMeasurements) -> Vec<Vec<f64>> {
    let d = arm.obs_dim();
    data.plan
        .poses()
        .enumerate()
        .map(|(i, q)| {
            let y = &data.observations[i * d..(i + 1) * d];
            let mut row: Vec<f64> = q
                .iter()
                .enumerate()
                .map(|(j, &v)| {
                    if arm.joint_kind(j) == JointKind::Revolute {
                        v.to_degrees()
                    } else {
                        v
                    }
                })
                .collect();
            match arm.measure {
                Measure::Position { .. } => row.extend_from_slice(y),
                Measure::Pose => {
                    row.extend_from_slice(&y[..3]);
                    let (r, p, w) = Rotation3::from_scaled_axis(Vector3::new(y[3], y[4], y[5])).euler_angles();
                    row.extend([r, p, w].map(f64::to_degrees));
                }
            }
            row
        })
        .collect()
}

/// Targets from rows `x,y,z` or `x,y,z,roll,pitch,yaw` (degrees).
pub fn spatial_targets_from_rows(arm: &SpatialArm, values: &[f64]) -> Vec<Vec<f64>> {
    let pose = arm.measure == Measure::Pose;
    let width = if pose { 6 } else { 3 };
    values
        .chunks(width)
        .map(|r| {
            let mut t = r[..3].to_vec();
            if pose {
                let [a, b, c] = [r[3], r[4], r[5]].map(f64::to_radians);
                t.extend_from_slice(log_map(&Rotation3::from_euler_angles(a, b, c)).as_slice());
            }
            t
        })
        .collect()
}
