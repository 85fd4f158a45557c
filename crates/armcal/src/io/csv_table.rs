//! Plans, measurements and targets (CSV, docs/formats.md) for every robot: one reader
//! driven by the robot's columns ([`Robot::plan_header`], [`Robot::measurement_header`],
//! [`Robot::target_header`]), rows of finite numbers in range, each error with the
//! file, the line and the column; and plans and measurements written back.
//!
//! Files hold readings in file units (degrees; the length unit for prismatic joints);
//! the robot converts them to the model's coordinates ([`Robot::readings_to_model`]).
//! A joint column's header is `q1..qn`, or the URDF's joint name.

use std::path::Path;

use crate::error::{DataError, FileError};
use crate::io::text::*;
use crate::model::calibration_model::JointKind;
use crate::model::plan::{Measurements, Plan};
use crate::model::planar::arm::PlanarArm;
use crate::model::robot::Robot;

/// Largest admissible |joint angle| in a CSV file, in degrees (ten turns).
pub const MAX_ANGLE_DEG: f64 = 3600.0;
/// Largest admissible |coordinate| in a CSV file, in the length unit.
pub const MAX_COORDINATE: f64 = 1e15;

/// The column names of a plan: `q1..qn`.
pub fn plan_header(n: usize) -> Vec<String> {
    (1..=n).map(|j| format!("q{j}")).collect()
}

/// The column names of a planar arm's measurements: `q1..qn,x,y`.
pub fn measurements_header(n: usize) -> Vec<String> {
    let mut h = plan_header(n);
    h.push("x".into());
    h.push("y".into());
    h
}

/// What a column holds, for its plausibility bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Column {
    /// A joint angle in degrees: |q| ≤ [`MAX_ANGLE_DEG`].
    Angle,
    /// A coordinate, a length or another number: |v| ≤ [`MAX_COORDINATE`].
    Value,
}

/// Parses a CSV table of numbers whose header is `expected` (or, where `alternative`
/// is given, that one: the URDF's joint names), case-insensitively. Blank lines and
/// lines starting with `#` are skipped; CRLF and spaces around fields are accepted.
/// Returns the rows (flat, row-major, in file units) and the line number of each row.
pub(crate) fn parse_columns(
    text: &str,
    path: &Path,
    expected: &[String],
    alternative: Option<&[String]>,
    kinds: &[Column],
) -> Result<(Vec<f64>, Vec<usize>), FileError> {
    let width = expected.len();
    let header_text = expected.join(",");
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .comment(Some(b'#'))
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut rec = csv::ByteRecord::new();
    let mut values = Vec::with_capacity(text.len() / 8);
    let mut lines = Vec::new();
    let mut have_header = false;
    let csv_err = |e: csv::Error| {
        let line = e.position().map_or(0, |p| p.line() as usize);
        FileError::Csv {
            path: path.to_path_buf(),
            line,
            message: e.to_string(),
        }
    };
    while rdr.read_byte_record(&mut rec).map_err(csv_err)? {
        let line = rec.position().map_or(0, |p| p.line() as usize);
        if rec.len() == 1 && rec[0].is_empty() {
            continue; // a line of blanks
        }
        if !have_header {
            let found: Vec<String> = rec.iter().map(|f| String::from_utf8_lossy(f).to_string()).collect();
            let matches = |names: &[String]| {
                found.len() == names.len() && found.iter().zip(names).all(|(a, b)| a.eq_ignore_ascii_case(b))
            };
            if !(matches(expected) || alternative.is_some_and(matches)) {
                return Err(FileError::BadHeader {
                    path: path.to_path_buf(),
                    line,
                    found: found.join(","),
                    expected: match alternative {
                        Some(_) => format!("{header_text} (or the URDF joint names)"),
                        None => header_text,
                    },
                });
            }
            have_header = true;
            continue;
        }
        if rec.len() != width {
            return Err(FileError::RowWidth {
                path: path.to_path_buf(),
                line,
                found: rec.len(),
                expected: width,
                header: header_text,
            });
        }
        for (c, field) in rec.iter().enumerate() {
            let bad = |problem: String| FileError::BadField {
                path: path.to_path_buf(),
                line,
                column: c + 1,
                field: expected[c].clone(),
                problem,
            };
            let s = std::str::from_utf8(field).map_err(|_| bad("not UTF-8 text".into()))?;
            let v: f64 = s.parse().map_err(|_| bad(format!("`{s}` is not a number")))?;
            if !v.is_finite() {
                return Err(bad(format!("`{s}` is not a finite number")));
            }
            match kinds[c] {
                Column::Angle if v.abs() > MAX_ANGLE_DEG => {
                    return Err(bad(format!(
                        "`{s}`° is not a plausible joint angle (|q| ≤ {MAX_ANGLE_DEG}°)"
                    )));
                }
                Column::Value if v.abs() > MAX_COORDINATE => {
                    return Err(bad(format!(
                        "`{s}` is not a plausible coordinate (|x|, |y| ≤ {MAX_COORDINATE:e})"
                    )));
                }
                _ => {}
            }
            values.push(v);
        }
        lines.push(line);
    }
    if !have_header {
        return Err(FileError::MissingHeader {
            path: path.to_path_buf(),
            expected: header_text,
        });
    }
    Ok((values, lines))
}

/// The kinds of the joint columns, then `rest` plain values.
fn joint_kinds(robot: &Robot, rest: usize) -> Vec<Column> {
    (0..robot.n())
        .map(|j| match robot.joint_kind(j) {
            JointKind::Revolute => Column::Angle,
            JointKind::Prismatic => Column::Value,
        })
        .chain(std::iter::repeat_n(Column::Value, rest))
        .collect()
}

/// A table whose first n columns are the robot's joints (`q1..qn`, or the URDF's
/// joint names), then `rest`.
fn parse_joint_table(
    text: &str,
    path: &Path,
    robot: &Robot,
    rest: &[String],
) -> Result<(Vec<f64>, Vec<usize>), FileError> {
    let numbered: Vec<String> = robot.plan_header().into_iter().chain(rest.iter().cloned()).collect();
    let named: Option<Vec<String>> = robot
        .urdf()
        .map(|_| robot.joint_names().into_iter().chain(rest.iter().cloned()).collect());
    parse_columns(text, path, &numbered, named.as_deref(), &joint_kinds(robot, rest.len()))
}

/// A data error of pose i located at its file line (and joint column).
fn located(path: &Path, lines: &[usize], e: DataError) -> FileError {
    let at = match &e {
        DataError::OutsideLimits { pose, joint, .. } => Some((*pose, *joint, format!("q{joint}"))),
        DataError::PoseWidth { pose, .. } | DataError::NotFinite { pose, .. } => Some((*pose, 1, "q".into())),
        DataError::OutsideRegion { pose, .. } | DataError::OutsideBox { pose, .. } => Some((*pose, 1, "q".into())),
        _ => None,
    };
    match at.and_then(|(pose, joint, field)| lines.get(pose.wrapping_sub(1)).map(|&l| (l, joint, field))) {
        Some((line, column, field)) => FileError::BadField {
            path: path.to_path_buf(),
            line,
            column,
            field,
            problem: e.to_string(),
        },
        None => FileError::Data {
            path: path.to_path_buf(),
            source: e,
        },
    }
}

/// Parses a plan CSV of `robot` (`q1..qn`, readings in degrees) and checks it against
/// the joint limits.
pub fn parse_robot_plan(text: &str, path: &Path, robot: &Robot) -> Result<Plan, FileError> {
    let (values, lines) = parse_joint_table(text, path, robot, &[])?;
    robot.plan_from_rows(&values).map_err(|e| located(path, &lines, e))
}

/// Reads a plan CSV of `robot` ([`parse_robot_plan`]).
pub fn read_robot_plan(path: &Path, robot: &Robot) -> Result<Plan, FileError> {
    parse_robot_plan(&read_table_text(path)?, path, robot)
}

/// Parses a plan CSV that is to be measured: [`parse_robot_plan`], and every pose
/// inside the robot's `[region]` (an error names the line).
pub fn parse_robot_measurable_plan(text: &str, path: &Path, robot: &Robot) -> Result<Plan, FileError> {
    let (values, lines) = parse_joint_table(text, path, robot, &[])?;
    let plan = robot.plan_from_rows(&values).map_err(|e| located(path, &lines, e))?;
    robot.check_measurable(&plan).map_err(|e| located(path, &lines, e))?;
    Ok(plan)
}

/// Reads a plan CSV that is to be measured ([`parse_robot_measurable_plan`]).
pub fn read_robot_measurable_plan(path: &Path, robot: &Robot) -> Result<Plan, FileError> {
    parse_robot_measurable_plan(&read_table_text(path)?, path, robot)
}

/// Parses a measurement CSV of `robot` ([`Robot::measurement_header`]). Joint limits
/// are not enforced: the joint values are what the arm reported.
pub fn parse_robot_measurements(text: &str, path: &Path, robot: &Robot) -> Result<Measurements, FileError> {
    let (values, lines) = parse_joint_table(text, path, robot, &robot.observation_header())?;
    if values.is_empty() {
        return Err(FileError::Data {
            path: path.to_path_buf(),
            source: DataError::Empty,
        });
    }
    robot
        .measurements_from_rows(&values)
        .map_err(|e| located(path, &lines, e))
}

/// Reads a measurement CSV of `robot` ([`parse_robot_measurements`]).
pub fn read_robot_measurements(path: &Path, robot: &Robot) -> Result<Measurements, FileError> {
    parse_robot_measurements(&read_table_text(path)?, path, robot)
}

/// Compensation targets: the points (or poses) to reach, in the model's terms, and
/// optionally one seed posture per target (model coordinates).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TargetList {
    /// One target per row: x, y (planar), x, y, z, or x, y, z and a rotation vector.
    pub targets: Vec<Vec<f64>>,
    /// Seed postures, one per target.
    pub seeds: Option<Vec<Vec<f64>>>,
}

/// Parses a targets CSV of `robot`: [`Robot::target_header`], optionally followed by
/// the seed posture `q1..qn` of each target (readings in degrees).
pub fn parse_robot_targets(text: &str, path: &Path, robot: &Robot) -> Result<TargetList, FileError> {
    let coords = robot.target_header();
    let first = text
        .lines()
        .map(|l| l.trim_start_matches('\u{feff}').trim())
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .unwrap_or("");
    let with_seeds = first.split(',').count() > coords.len();
    let mut header = coords.clone();
    let mut kinds = vec![Column::Value; coords.len()];
    if with_seeds {
        header.extend(robot.plan_header());
        kinds.extend(joint_kinds(robot, 0));
    }
    let (values, _) = parse_columns(text, path, &header, None, &kinds)?;
    let w = header.len();
    if values.is_empty() {
        return Err(FileError::Data {
            path: path.to_path_buf(),
            source: DataError::Empty,
        });
    }
    let c = coords.len();
    let targets = values
        .chunks_exact(w)
        .map(|r| robot.observation_from_file(&r[..c]))
        .collect();
    let seeds = with_seeds.then(|| {
        values
            .chunks_exact(w)
            .map(|r| robot.readings_to_model(&r[c..]))
            .collect()
    });
    Ok(TargetList { targets, seeds })
}

/// Reads a targets CSV of `robot` ([`parse_robot_targets`]).
pub fn read_robot_targets(path: &Path, robot: &Robot) -> Result<TargetList, FileError> {
    parse_robot_targets(&read_table_text(path)?, path, robot)
}

/// A number as files write it: the shortest text that reads back to the same `f64`
/// (Rust's round-trip formatting), without a trailing `.0`, and `0` for −0.
pub(crate) fn fmt_num(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let s = format!("{v}");
    s.strip_suffix(".0").map_or(s.clone(), str::to_string)
}

/// A plan of `robot` as CSV: readings in file units, every digit that round-trips.
pub fn robot_plan_csv(robot: &Robot, plan: &Plan) -> String {
    let mut s = robot.plan_header().join(",");
    s.push('\n');
    for row in robot.plan_rows(plan) {
        let cells: Vec<String> = row.iter().map(|&v| fmt_num(v)).collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    s
}

/// Measurements of `robot` as CSV ([`Robot::measurement_header`]), every digit that
/// round-trips.
pub fn robot_measurements_csv(robot: &Robot, data: &Measurements) -> String {
    let mut s = robot.measurement_header().join(",");
    s.push('\n');
    for row in robot.measurement_rows(data) {
        let cells: Vec<String> = row.iter().map(|&v| fmt_num(v)).collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    s
}

/// Parses a plan CSV of a planar arm ([`parse_robot_plan`]).
pub fn parse_plan(text: &str, path: &Path, arm: &PlanarArm) -> Result<Plan, FileError> {
    parse_robot_plan(text, path, &Robot::from_arm(arm.clone()))
}

/// Reads a plan CSV of a planar arm.
pub fn read_plan(path: &Path, arm: &PlanarArm) -> Result<Plan, FileError> {
    parse_plan(&read_table_text(path)?, path, arm)
}

/// Parses a plan CSV of a planar arm that is to be measured
/// ([`parse_robot_measurable_plan`]).
pub fn parse_measurable_plan(text: &str, path: &Path, arm: &PlanarArm) -> Result<Plan, FileError> {
    parse_robot_measurable_plan(text, path, &Robot::from_arm(arm.clone()))
}

/// Reads a plan CSV of a planar arm that is to be measured.
pub fn read_measurable_plan(path: &Path, arm: &PlanarArm) -> Result<Plan, FileError> {
    parse_measurable_plan(&read_table_text(path)?, path, arm)
}

/// Parses a measurement CSV of a planar arm (`q1..qn,x,y`, [`parse_robot_measurements`]).
pub fn parse_measurements(text: &str, path: &Path, arm: &PlanarArm) -> Result<Measurements, FileError> {
    parse_robot_measurements(text, path, &Robot::from_arm(arm.clone()))
}

/// Reads a measurement CSV of a planar arm.
pub fn read_measurements(path: &Path, arm: &PlanarArm) -> Result<Measurements, FileError> {
    parse_measurements(&read_table_text(path)?, path, arm)
}

/// A plan of a planar arm as CSV ([`robot_plan_csv`]).
pub fn plan_to_csv(arm: &PlanarArm, plan: &Plan) -> String {
    robot_plan_csv(&Robot::from_arm(arm.clone()), plan)
}

/// Measurements of a planar arm as CSV ([`robot_measurements_csv`]).
pub fn measurements_to_csv(arm: &PlanarArm, data: &Measurements) -> String {
    robot_measurements_csv(&Robot::from_arm(arm.clone()), data)
}

/// Targets (x, y) and, optionally, one seed posture (rad) per target.
pub type Targets = (Vec<[f64; 2]>, Option<Vec<Vec<f64>>>);

/// Parses a targets CSV of a planar arm: `x,y`, or `x,y,q1..qn` with seed postures
/// ([`parse_robot_targets`]).
pub fn parse_targets(text: &str, path: &Path, arm: &PlanarArm) -> Result<Targets, FileError> {
    let t = parse_robot_targets(text, path, &Robot::from_arm(arm.clone()))?;
    Ok((t.targets.iter().map(|p| [p[0], p[1]]).collect(), t.seeds))
}

/// Reads a targets CSV of a planar arm.
pub fn read_targets(path: &Path, arm: &PlanarArm) -> Result<Targets, FileError> {
    parse_targets(&read_table_text(path)?, path, arm)
}
