//! Plans, measurements and targets (CSV, docs/formats.md): headers, rows of finite
//! numbers in range (angles in degrees), each error with the file, the line and the
//! column; and plans and measurements written back.

use std::path::Path;

use crate::error::{DataError, FileError};
use crate::io::text::*;
use crate::model::arm::Arm;
use crate::model::plan::{Measurements, Plan};

/// Largest admissible |joint angle| in a CSV file, in degrees (ten turns).
pub const MAX_ANGLE_DEG: f64 = 3600.0;
/// Largest admissible |coordinate| in a measurement file, in the length unit.
pub const MAX_COORDINATE: f64 = 1e15;

/// The column names of a plan: `q1..qn`.
pub fn plan_header(n: usize) -> Vec<String> {
    (1..=n).map(|j| format!("q{j}")).collect()
}

/// The column names of measurements: `q1..qn,x,y`.
pub fn measurements_header(n: usize) -> Vec<String> {
    let mut h = plan_header(n);
    h.push("x".into());
    h.push("y".into());
    h
}

/// Parses a CSV table of numbers with the given header. Blank lines and lines starting
/// with `#` are skipped; CRLF and spaces around fields are accepted. Returns the rows
/// (flat, row-major) and the line number of each row.
pub(crate) fn parse_table(text: &str, path: &Path, expected: &[String]) -> Result<(Vec<f64>, Vec<usize>), FileError> {
    let n_angles = if expected.last().is_some_and(|h| h == "y") {
        expected.len() - 2
    } else {
        expected.len()
    };
    parse_table_with(text, path, expected, n_angles)
}

/// A table of plain numbers (no angle columns).
pub(crate) fn parse_table_plain(
    text: &str,
    path: &Path,
    expected: &[String],
) -> Result<(Vec<f64>, Vec<usize>), FileError> {
    parse_table_with(text, path, expected, 0)
}

pub(crate) fn parse_table_with(
    text: &str,
    path: &Path,
    expected: &[String],
    n_angles: usize,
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
    // The first `n_angles` columns are joint angles in degrees.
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
            let ok = found.len() == width && found.iter().zip(expected).all(|(a, b)| a.eq_ignore_ascii_case(b));
            if !ok {
                return Err(FileError::BadHeader {
                    path: path.to_path_buf(),
                    line,
                    found: found.join(","),
                    expected: header_text,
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
            let is_angle = c < n_angles;
            if is_angle && v.abs() > MAX_ANGLE_DEG {
                return Err(bad(format!(
                    "`{s}`° is not a plausible joint angle (|q| ≤ {MAX_ANGLE_DEG}°)"
                )));
            }
            if !is_angle && v.abs() > MAX_COORDINATE {
                return Err(bad(format!(
                    "`{s}` is not a plausible coordinate (|x|, |y| ≤ {MAX_COORDINATE:e})"
                )));
            }
            values.push(if is_angle { v.to_radians() } else { v });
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

pub(crate) fn check_against(path: &Path, plan: &Plan, arm: &Arm, lines: &[usize]) -> Result<(), FileError> {
    plan.check(arm).map_err(|e| {
        let line = match &e {
            DataError::OutsideLimits { pose, .. }
            | DataError::NotFinite { pose, .. }
            | DataError::PoseWidth { pose, .. } => lines.get(pose.saturating_sub(1)).copied(),
            _ => None,
        };
        match line {
            Some(line) => FileError::BadField {
                path: path.to_path_buf(),
                line,
                column: match &e {
                    DataError::OutsideLimits { joint, .. } => *joint,
                    _ => 1,
                },
                field: match &e {
                    DataError::OutsideLimits { joint, .. } => format!("q{joint}"),
                    _ => "q".into(),
                },
                problem: e.to_string(),
            },
            None => FileError::Data {
                path: path.to_path_buf(),
                source: e,
            },
        }
    })
}

/// Parses a plan CSV (`q1..qn`, degrees) and checks it against the arm's joint limits.
pub fn parse_plan(text: &str, path: &Path, arm: &Arm) -> Result<Plan, FileError> {
    let (values, lines) = parse_table(text, path, &plan_header(arm.n()))?;
    let plan = Plan::from_flat(arm.n(), values)
        .map_err(|e| FileError::Data {
            path: path.to_path_buf(),
            source: e,
        })?
        .from_file(arm);
    check_against(path, &plan, arm, &lines)?;
    Ok(plan)
}

/// Reads a plan CSV.
pub fn read_plan(path: &Path, arm: &Arm) -> Result<Plan, FileError> {
    parse_plan(&read_text(path)?, path, arm)
}

/// Parses a plan CSV that is to be measured: [`parse_plan`], and every pose's nominal
/// end-effector inside the robot's `[region]`, when it has one (an error names the line).
pub fn parse_measurable_plan(text: &str, path: &Path, arm: &Arm) -> Result<Plan, FileError> {
    let plan = parse_plan(text, path, arm)?;
    if let Err(e @ DataError::OutsideRegion { pose, .. }) = plan.check_measurable(arm) {
        let (_, lines) = parse_table(text, path, &plan_header(arm.n()))?;
        return Err(FileError::BadField {
            path: path.to_path_buf(),
            line: lines.get(pose - 1).copied().unwrap_or(0),
            column: 1,
            field: "q".into(),
            problem: e.to_string(),
        });
    }
    Ok(plan)
}

/// Reads a plan CSV that is to be measured ([`parse_measurable_plan`]).
pub fn read_measurable_plan(path: &Path, arm: &Arm) -> Result<Plan, FileError> {
    parse_measurable_plan(&read_text(path)?, path, arm)
}

/// Parses a measurement CSV (`q1..qn,x,y`). Joint limits are not enforced here: the
/// joint values are what the arm reported.
pub fn parse_measurements(text: &str, path: &Path, arm: &Arm) -> Result<Measurements, FileError> {
    let n = arm.n();
    let (values, _lines) = parse_table(text, path, &measurements_header(n))?;
    let rows = values.len() / (n + 2);
    if rows == 0 {
        return Err(FileError::Data {
            path: path.to_path_buf(),
            source: DataError::Empty,
        });
    }
    let mut q = Vec::with_capacity(rows * n);
    let mut xy = Vec::with_capacity(rows);
    for r in values.chunks_exact(n + 2) {
        q.extend_from_slice(&r[..n]);
        xy.push([r[n], r[n + 1]]);
    }
    let plan = Plan::from_flat(n, q)
        .map_err(|e| FileError::Data {
            path: path.to_path_buf(),
            source: e,
        })?
        .from_file(arm);
    Measurements::new(plan, xy).map_err(|e| FileError::Data {
        path: path.to_path_buf(),
        source: e,
    })
}

/// Reads a measurement CSV.
pub fn read_measurements(path: &Path, arm: &Arm) -> Result<Measurements, FileError> {
    parse_measurements(&read_text(path)?, path, arm)
}

pub(crate) fn fmt_num(v: f64) -> String {
    let s = format!("{v:.12}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// Formats a plan of `arm` as CSV in degrees, as the URDF's readings under a joint map
/// ([`Plan::to_file`]).
pub fn plan_to_csv(arm: &Arm, plan: &Plan) -> String {
    let mut s = plan_header(plan.n()).join(",");
    s.push('\n');
    for q in plan.to_file(arm).poses() {
        let row: Vec<String> = q.iter().map(|a| fmt_num(a.to_degrees())).collect();
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}

/// Formats measurements of `arm` as CSV (angles in degrees, as the URDF's readings
/// under a joint map; positions with full precision).
pub fn measurements_to_csv(arm: &Arm, data: &Measurements) -> String {
    let mut s = measurements_header(data.plan.n()).join(",");
    s.push('\n');
    for (q, p) in data.plan.to_file(arm).poses().zip(&data.xy) {
        let mut row: Vec<String> = q.iter().map(|a| fmt_num(a.to_degrees())).collect();
        row.push(format!("{:?}", p[0]));
        row.push(format!("{:?}", p[1]));
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}

/// Targets (x, y) and, optionally, one seed posture (rad) per target.
pub type Targets = (Vec<[f64; 2]>, Option<Vec<Vec<f64>>>);

/// Parses a targets CSV: header `x,y`, or `x,y,q1..qn` with seed postures in degrees
/// (the URDF's readings under a joint map; returned as model angles).
pub fn parse_targets(text: &str, path: &Path, arm: &Arm) -> Result<Targets, FileError> {
    let n = arm.n();
    let first = text
        .lines()
        .map(|l| l.trim_start_matches('\u{feff}').trim())
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .unwrap_or("");
    let with_seeds = first.split(',').count() > 2;
    let mut hdr = vec!["x".to_string(), "y".to_string()];
    if with_seeds {
        hdr.extend(plan_header(n));
    }
    // parse_table reads angle columns first; read the coordinates as plain numbers and
    // convert the seed columns here.
    let (values, _) = parse_table_plain(text, path, &hdr)?;
    let w = hdr.len();
    let targets: Vec<[f64; 2]> = values.chunks_exact(w).map(|r| [r[0], r[1]]).collect();
    if targets.is_empty() {
        return Err(FileError::Data {
            path: path.to_path_buf(),
            source: DataError::Empty,
        });
    }
    let seeds = with_seeds.then(|| {
        values
            .chunks_exact(w)
            .map(|r| arm.angles_of_readings(r[2..].iter().map(|d| d.to_radians()).collect()))
            .collect()
    });
    Ok((targets, seeds))
}

/// Reads a targets CSV.
pub fn read_targets(path: &Path, arm: &Arm) -> Result<Targets, FileError> {
    parse_targets(&read_text(path)?, path, arm)
}
