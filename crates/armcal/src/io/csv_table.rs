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
use crate::model::table_layout::{AngleUnit, ColumnSource, Delimiter, TableLayout};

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

/// Calls `f(line, fields)` for every record of `text` split by `delimiter`
/// ([`Delimiter::Auto`] sniffed from the first line that holds data), `text` being a
/// piece of a file from its line `first` (1 for the whole file): lines, in `f` and in
/// errors, are the file's. Blank lines and lines starting with `#` are skipped; CRLF
/// and spaces around fields are accepted; `,` `;` and tab fields may be quoted.
fn visit_records(
    text: &str,
    path: &Path,
    delimiter: Delimiter,
    first: usize,
    mut f: impl FnMut(usize, &[&str]) -> Result<(), FileError>,
) -> Result<(), FileError> {
    let at = |line: usize| if line == 0 { 0 } else { line + first - 1 };
    let delimiter = resolved(text, delimiter);
    let byte = match delimiter {
        Delimiter::Comma | Delimiter::Auto => b',',
        Delimiter::Semicolon => b';',
        Delimiter::Tab => b'\t',
        Delimiter::Space => {
            let mut fields: Vec<&str> = Vec::new();
            for (i, raw) in text.lines().enumerate() {
                let l = raw.trim();
                if l.is_empty() || l.starts_with('#') {
                    continue;
                }
                fields.clear();
                fields.extend(l.split_whitespace());
                f(at(i + 1), &fields)?;
            }
            return Ok(());
        }
    };
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .delimiter(byte)
        .comment(Some(b'#'))
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut rec = csv::StringRecord::new();
    let csv_err = |e: csv::Error| {
        let line = e.position().map_or(0, |p| p.line() as usize);
        FileError::Csv {
            path: path.to_path_buf(),
            line: at(line),
            message: e.to_string(),
        }
    };
    while rdr.read_record(&mut rec).map_err(csv_err)? {
        let line = at(rec.position().map_or(0, |p| p.line() as usize));
        if rec.len() == 1 && rec[0].is_empty() {
            continue; // a line of blanks
        }
        let fields: Vec<&str> = rec.iter().collect();
        f(line, &fields)?;
    }
    Ok(())
}

/// The delimiter itself, or for [`Delimiter::Auto`] the one sniffed from the first
/// line of `text` that holds data.
fn resolved(text: &str, delimiter: Delimiter) -> Delimiter {
    match delimiter {
        Delimiter::Auto => Delimiter::sniff(
            text.lines()
                .map(str::trim)
                .find(|l| !l.is_empty() && !l.starts_with('#'))
                .unwrap_or(""),
        ),
        d => d,
    }
}

/// A file larger than this is parsed in pieces in parallel ([`parse_columns_as`]).
const PARALLEL_PARSE_BYTES: usize = 1 << 22;

/// `text` cut after a newline into pieces of about `size` bytes, each with the line
/// number (1-based) of its first line. Only for text without quotes, where every
/// newline ends a record.
fn pieces(text: &str, size: usize) -> Vec<(usize, &str)> {
    let mut out = Vec::with_capacity(text.len() / size.max(1) + 1);
    let (mut start, mut line) = (0, 1);
    while start < text.len() {
        // The search runs on bytes: start + size may fall inside a character of a
        // comment or a header, and a newline byte always ends a character.
        let from = (start + size).min(text.len());
        let end = match text.as_bytes()[from..].iter().position(|&b| b == b'\n') {
            Some(at) => from + at + 1,
            None => text.len(),
        };
        let piece = &text[start..end];
        out.push((line, piece));
        line += piece.bytes().filter(|&b| b == b'\n').count();
        start = end;
    }
    out
}

/// The number of fields of the first record of `text` ([`visit_records`]'s rules,
/// without quotes).
pub(crate) fn first_record_width(text: &str, delimiter: Delimiter) -> usize {
    let Some(line) = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
    else {
        return 0;
    };
    let delimiter = match delimiter {
        Delimiter::Auto => Delimiter::sniff(line),
        d => d,
    };
    match delimiter {
        Delimiter::Comma | Delimiter::Auto => line.split(',').count(),
        Delimiter::Semicolon => line.split(';').count(),
        Delimiter::Tab => line.split('\t').count(),
        Delimiter::Space => line.split_whitespace().count(),
    }
}

/// Parses a table of numbers into armcal's columns `expected` (or, where `alternative`
/// is given, those names: the URDF's joint names) under `layout`
/// ([`crate::model::table_layout`]): the header (when the first line is not all numbers)
/// or the layout's column map says which file column holds each, and a revolute joint
/// column in radians is converted to degrees. Returns the rows (flat, row-major, in
/// file units) and the line number of each row. A header or a map that does not give
/// a column is refused with the column's name; a row is never echoed whole. The
/// column `optional` = (k, v), when given, may be absent (from the header, the map, or
/// a headerless row one field short): every row then holds v there.
pub(crate) fn parse_columns_as(
    text: &str,
    path: &Path,
    expected: &[String],
    alternative: Option<&[String]>,
    kinds: &[Column],
    layout: &TableLayout,
    optional: Option<(usize, f64)>,
) -> Result<(Vec<f64>, Vec<usize>), FileError> {
    let is_optional = |k: usize| optional.is_some_and(|(o, _)| o == k);
    let fill = optional.map_or(0.0, |(_, v)| v);
    let width = expected.len();
    let header_text = expected.join(",");
    // A large file without quotes (where every newline ends a record) is cut into
    // pieces: the first read as it comes (its header, the columns' map), the others
    // in parallel under that map, then joined in the file's order. The first error in
    // the file's order is the one returned, as when reading in one pass.
    let parallel = text.len() > PARALLEL_PARSE_BYTES && !text.contains('"');
    let size = (text.len() / (4 * rayon::current_num_threads().max(1))).max(PARALLEL_PARSE_BYTES / 4);
    let parts = if parallel { pieces(text, size) } else { vec![(1, text)] };
    let mut values = Vec::with_capacity(parts.first().map_or(0, |p| p.1.len()) / 8);
    let mut lines = Vec::new();
    // The file column of each of armcal's columns, once the first record is seen.
    let mut map: Option<Vec<usize>> = None;
    // Rows must hold exactly `width` fields when read in the file's order.
    let mut positional = false;
    let mut seen_any = false;
    let named = |k: usize| -> [String; 2] {
        let alt = alternative.map_or_else(|| expected[k].clone(), |a| a[k].clone());
        [expected[k].to_ascii_lowercase(), alt.to_ascii_lowercase()]
    };
    let rules = RowRules {
        path,
        expected,
        kinds,
        layout,
        fill,
        header_text: &header_text,
    };
    let mapped = std::cell::Cell::new(false);
    let mut visit = |line: usize, fields: &[&str]| -> Result<(), FileError> {
        seen_any = true;
        if map.is_none() {
            let text = |f: &&str| f.parse::<f64>().is_err();
            // Under a map by column numbers only the mapped fields decide: a tracker's
            // status word in an ignored column does not make a line a header.
            let header = match &layout.columns {
                Some(cols) if cols.values().all(|s| matches!(s, ColumnSource::Index(_))) => {
                    cols.values().any(|s| match s {
                        ColumnSource::Index(i) => fields.get(i - 1).is_some_and(text),
                        ColumnSource::Name(_) => false,
                    })
                }
                _ => fields.iter().any(text),
            };
            let lower: Vec<String> = fields.iter().map(|f| f.to_ascii_lowercase()).collect();
            let missing = |name: &str, what: String| FileError::MissingColumn {
                path: path.to_path_buf(),
                line,
                name: name.to_string(),
                what,
            };
            let mut m = Vec::with_capacity(width);
            match &layout.columns {
                Some(cols) => {
                    for key in cols.keys() {
                        if !(0..width).any(|k| named(k).contains(key)) {
                            return Err(missing(
                                key,
                                format!("is not a column of this robot's table; its columns are `{header_text}`"),
                            ));
                        }
                    }
                    for k in 0..width {
                        let [a, b] = named(k);
                        let Some(source) = cols.get(&a).or_else(|| cols.get(&b)) else {
                            if is_optional(k) {
                                m.push(ABSENT);
                                continue;
                            }
                            return Err(missing(
                                &expected[k],
                                "is not given by the column map (--columns or [data] columns)".into(),
                            ));
                        };
                        m.push(match source {
                            ColumnSource::Index(i) => i - 1,
                            ColumnSource::Name(n) if header => {
                                let n = n.to_ascii_lowercase();
                                lower.iter().position(|h| *h == n).ok_or_else(|| {
                                    missing(
                                        &expected[k],
                                        format!("is mapped to `{n}`, which the header does not name"),
                                    )
                                })?
                            }
                            ColumnSource::Name(n) => {
                                return Err(missing(
                                    &expected[k],
                                    format!("is mapped to `{n}`, but the file has no header: give a column number"),
                                ))
                            }
                        });
                    }
                }
                None if header => {
                    for k in 0..width {
                        let [a, b] = named(k);
                        let Some(at) = lower.iter().position(|h| *h == a || *h == b) else {
                            if is_optional(k) {
                                m.push(ABSENT);
                                continue;
                            }
                            return Err(missing(
                                &expected[k],
                                format!(
                                    "is not in the header; expected `{header_text}`{} (in any order), or give --columns",
                                    if alternative.is_some() { " or the URDF joint names" } else { "" }
                                ),
                            ));
                        };
                        m.push(at);
                    }
                }
                None => {
                    positional = true;
                    match optional {
                        // A row one field short leaves the optional column out.
                        Some((o, _)) if fields.len() + 1 == width => {
                            m.extend((0..width).map(|k| match k.cmp(&o) {
                                std::cmp::Ordering::Less => k,
                                std::cmp::Ordering::Equal => ABSENT,
                                std::cmp::Ordering::Greater => k - 1,
                            }));
                        }
                        _ => m.extend(0..width),
                    }
                }
            }
            map = Some(m);
            mapped.set(true);
            if header {
                return Ok(());
            }
        }
        let m = map.as_ref().expect("set above");
        rules.push(m, positional, line, fields, &mut values, &mut lines)
    };
    let delimiter = resolved(text, layout.delimiter);
    let mut rest = parts.iter();
    for &(first, piece) in rest.by_ref() {
        visit_records(piece, path, delimiter, first, &mut visit)?;
        if mapped.get() {
            break;
        }
    }
    if let Some(m) = map.clone() {
        use rayon::prelude::*;
        let tail: Vec<Result<Rows, FileError>> = rest
            .as_slice()
            .par_iter()
            .map(|&(first, piece)| {
                let (mut v, mut l) = (Vec::with_capacity(piece.len() / 16), Vec::new());
                visit_records(piece, path, delimiter, first, |line, fields| {
                    rules.push(&m, positional, line, fields, &mut v, &mut l)
                })?;
                Ok((v, l))
            })
            .collect();
        let mut tail = tail.into_iter().collect::<Result<Vec<_>, _>>()?;
        values.reserve_exact(tail.iter().map(|(v, _)| v.len()).sum());
        lines.reserve_exact(tail.iter().map(|(_, l)| l.len()).sum());
        for (v, l) in tail.drain(..) {
            values.extend_from_slice(&v);
            lines.extend_from_slice(&l);
        }
    }
    if !seen_any {
        return Err(FileError::MissingHeader {
            path: path.to_path_buf(),
            expected: header_text,
        });
    }
    Ok((values, lines))
}

/// A piece's rows: their values, flat, and their lines.
type Rows = (Vec<f64>, Vec<usize>);

/// The file column of an absent optional column ([`parse_columns_as`]).
const ABSENT: usize = usize::MAX;

/// What a data row of [`parse_columns_as`] must satisfy, once the columns' map is
/// known: the same for every row, wherever in the file.
struct RowRules<'a> {
    path: &'a Path,
    expected: &'a [String],
    kinds: &'a [Column],
    layout: &'a TableLayout,
    fill: f64,
    header_text: &'a str,
}

impl RowRules<'_> {
    /// Checks one row's fields against the map `m` (armcal's column k is the file's
    /// column m\[k\], or absent) and pushes its values and its line.
    fn push(
        &self,
        m: &[usize],
        positional: bool,
        line: usize,
        fields: &[&str],
        values: &mut Vec<f64>,
        lines: &mut Vec<usize>,
    ) -> Result<(), FileError> {
        let given = m.iter().filter(|&&c| c != ABSENT).count();
        let need = m.iter().copied().filter(|&c| c != ABSENT).max().map_or(0, |v| v + 1);
        if (positional && fields.len() != given) || fields.len() < need {
            return Err(FileError::RowWidth {
                path: self.path.to_path_buf(),
                line,
                found: fields.len(),
                expected: if positional { given } else { need },
                header: self.header_text.to_string(),
            });
        }
        for (k, &c) in m.iter().enumerate() {
            if c == ABSENT {
                values.push(self.fill);
                continue;
            }
            let bad = |problem: String| FileError::BadField {
                path: self.path.to_path_buf(),
                line,
                column: c + 1,
                field: self.expected[k].clone(),
                problem,
            };
            let s = fields[c];
            let v: f64 = s.parse().map_err(|_| bad(format!("`{}` is not a number", clip(s))))?;
            if !v.is_finite() {
                return Err(bad(format!("`{s}` is not a finite number")));
            }
            let v = match (self.kinds[k], self.layout.angle_unit) {
                (Column::Angle, AngleUnit::Rad) => v.to_degrees(),
                _ => v,
            };
            match self.kinds[k] {
                Column::Angle if v.abs() > MAX_ANGLE_DEG => {
                    return Err(bad(format!(
                        "`{}`° is not a plausible joint angle (|q| ≤ {MAX_ANGLE_DEG}°)",
                        clip(s)
                    )));
                }
                Column::Value if v.abs() > MAX_COORDINATE => {
                    return Err(bad(format!(
                        "`{}` is not a plausible coordinate (|x|, |y| ≤ {MAX_COORDINATE:e})",
                        clip(s)
                    )));
                }
                _ => {}
            }
            values.push(v);
        }
        lines.push(line);
        Ok(())
    }
}

/// A field as a message shows it: at most 40 characters.
fn clip(s: &str) -> String {
    if s.chars().count() <= 40 {
        s.to_string()
    } else {
        format!("{}…", s.chars().take(40).collect::<String>())
    }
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
    layout: &TableLayout,
) -> Result<(Vec<f64>, Vec<usize>), FileError> {
    let numbered: Vec<String> = robot.plan_header().into_iter().chain(rest.iter().cloned()).collect();
    let named: Option<Vec<String>> = robot
        .urdf()
        .map(|_| robot.joint_names().into_iter().chain(rest.iter().cloned()).collect());
    parse_columns_as(
        text,
        path,
        &numbered,
        named.as_deref(),
        &joint_kinds(robot, rest.len()),
        layout,
        robot.payload_column(),
    )
}

/// A data error of pose i located at its file line (and joint column).
fn located(path: &Path, lines: &[usize], e: DataError) -> FileError {
    let at = match &e {
        DataError::OutsideLimits { pose, joint, .. } | DataError::CoupledOutsideLimits { pose, joint, .. } => {
            Some((*pose, *joint, format!("q{joint}")))
        }
        DataError::BadPayload { pose, coordinate, .. } => Some((*pose, *coordinate, "payload".into())),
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
    let (values, lines) = parse_joint_table(text, path, robot, &[], &TableLayout::default())?;
    robot.plan_from_rows(&values).map_err(|e| located(path, &lines, e))
}

/// Reads a plan CSV of `robot` ([`parse_robot_plan`]).
pub fn read_robot_plan(path: &Path, robot: &Robot) -> Result<Plan, FileError> {
    parse_robot_plan(&read_table_text(path)?, path, robot)
}

/// Parses a plan CSV that is to be measured: [`parse_robot_plan`], and every pose
/// inside the robot's `[region]` (an error names the line).
pub fn parse_robot_measurable_plan(text: &str, path: &Path, robot: &Robot) -> Result<Plan, FileError> {
    let (values, lines) = parse_joint_table(text, path, robot, &[], &TableLayout::default())?;
    let plan = robot.plan_from_rows(&values).map_err(|e| located(path, &lines, e))?;
    robot.check_measurable(&plan).map_err(|e| located(path, &lines, e))?;
    Ok(plan)
}

/// Reads a plan CSV that is to be measured ([`parse_robot_measurable_plan`]).
pub fn read_robot_measurable_plan(path: &Path, robot: &Robot) -> Result<Plan, FileError> {
    parse_robot_measurable_plan(&read_table_text(path)?, path, robot)
}

/// Parses a measurement CSV of `robot` ([`Robot::measurement_header`]) in the robot
/// file's `[data]` layout ([`parse_robot_measurements_as`]).
pub fn parse_robot_measurements(text: &str, path: &Path, robot: &Robot) -> Result<Measurements, FileError> {
    parse_robot_measurements_as(text, path, robot, robot.data_layout())
}

/// Parses a measurement table of `robot` ([`Robot::measurement_header`]) in `layout`
/// ([`crate::model::table_layout`]: a tracker export as written). Joint limits are not
/// enforced: the joint values are what the arm reported.
pub fn parse_robot_measurements_as(
    text: &str,
    path: &Path,
    robot: &Robot,
    layout: &TableLayout,
) -> Result<Measurements, FileError> {
    let (values, lines) = parse_joint_table(text, path, robot, &robot.observation_header(), layout)?;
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

/// Reads a measurement table of `robot` in `layout` ([`parse_robot_measurements_as`]).
pub fn read_robot_measurements_as(path: &Path, robot: &Robot, layout: &TableLayout) -> Result<Measurements, FileError> {
    parse_robot_measurements_as(&read_table_text(path)?, path, robot, layout)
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

/// Parses a targets CSV of `robot` in the robot file's `[data]` layout
/// ([`parse_robot_targets_as`]).
pub fn parse_robot_targets(text: &str, path: &Path, robot: &Robot) -> Result<TargetList, FileError> {
    parse_robot_targets_as(text, path, robot, robot.data_layout())
}

/// Parses a targets table of `robot` in `layout`: [`Robot::target_header`], optionally
/// followed by the seed posture `q1..qn` of each target (readings; degrees unless the
/// layout says radians).
pub fn parse_robot_targets_as(
    text: &str,
    path: &Path,
    robot: &Robot,
    layout: &TableLayout,
) -> Result<TargetList, FileError> {
    let coords = robot.target_header();
    let with_seeds = match &layout.columns {
        Some(cols) => cols.contains_key("q1"),
        None => first_record_width(text, layout.delimiter) > coords.len(),
    };
    let mut header = coords.clone();
    let mut kinds = vec![Column::Value; coords.len()];
    if with_seeds {
        header.extend(robot.plan_header());
        kinds.extend(joint_kinds(robot, 0));
    }
    let (values, _) = parse_columns_as(
        text,
        path,
        &header,
        None,
        &kinds,
        layout,
        with_seeds
            .then(|| robot.payload_column().map(|(k, v)| (k + coords.len(), v)))
            .flatten(),
    )?;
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

/// Reads a targets table of `robot` in `layout` ([`parse_robot_targets_as`]).
pub fn read_robot_targets_as(path: &Path, robot: &Robot, layout: &TableLayout) -> Result<TargetList, FileError> {
    parse_robot_targets_as(&read_table_text(path)?, path, robot, layout)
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Pieces cut anywhere, inside a character of several bytes included, join into
    /// the text, each ends after a newline (the last may end the text without one), and
    /// each knows the line it starts at.
    #[test]
    fn pieces_join_into_the_text_at_line_starts() {
        let text: String = (0..40)
            .map(|i| format!("# {i} µm, 3°, ½\n1,2,{i}\n"))
            .collect::<String>()
            + "9,9,9";
        for size in 1..60 {
            let parts = pieces(&text, size);
            let joined: String = parts.iter().map(|(_, p)| *p).collect();
            assert_eq!(joined, text, "size {size}");
            let mut line = 1;
            for (i, (first, piece)) in parts.iter().enumerate() {
                assert_eq!(*first, line, "size {size}, piece {i}");
                assert!(piece.ends_with('\n') || i + 1 == parts.len(), "size {size}, piece {i}");
                line += piece.matches('\n').count();
            }
        }
    }
}
