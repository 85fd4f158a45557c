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
use crate::model::planar::arm::{PlanarArm, PlanarArmSpec, Region};
use crate::model::planar::chain::{planar_chain, PlanarChain};
use crate::model::robot::{LengthUnit, Robot, RobotModel, UrdfSource};
use crate::model::spatial::arm::{Box3, ErrorModel, Measure, SpatialArm};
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
    errors: Option<Spanned<String>>,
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
    let arm = SpatialArm {
        chain: urdf.chain,
        measure,
        errors,
        region,
    };
    let source = UrdfSource {
        document: urdf.robot,
        path: urdf.path,
        file: urdf_path,
        above: urdf.above,
        chain: arm.clone(),
    };
    let (model, not_planar) = match planar_chain(&arm, raw.base_offset) {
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
    Ok(Robot::new(Some(name), model, Some(unit), Some(source), not_planar))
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
