//! Files: the robot and errors TOML, plan and measurement CSV, and atomic writes.
//!
//! Units in files follow docs/formats.md: angles in degrees, lengths in the robot's unit. Every
//! parse error names the file, the line and the field. Outputs are written to a
//! temporary file in the destination folder and renamed, so a reader never sees a
//! half-written file and a failed command leaves none behind.

use std::io::Write;
use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use toml::Spanned;

use crate::error::{ArmError, DataError, FileError};
use crate::model::arm::{Arm, ArmSpec, GeometricErrors, Region};
use crate::model::plan::{Measurements, Plan};

/// Largest admissible |joint angle| in a CSV file, in degrees (ten turns).
pub const MAX_ANGLE_DEG: f64 = 3600.0;
/// Largest admissible |coordinate| in a measurement file, in the length unit.
pub const MAX_COORDINATE: f64 = 1e15;

/// Reads a file as UTF-8 text, dropping a leading byte-order mark.
pub fn read_text(path: &Path) -> Result<String, FileError> {
    if path.is_dir() {
        let e = std::io::Error::new(std::io::ErrorKind::IsADirectory, "is a directory, not a file");
        return Err(FileError::Io {
            path: path.to_path_buf(),
            source: e,
        });
    }
    let bytes = std::fs::read(path).map_err(|source| FileError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    decode_text(&bytes, path)
}

/// Decodes file bytes as UTF-8 text, dropping a leading byte-order mark; an invalid
/// byte is reported with its line.
pub fn decode_text(bytes: &[u8], path: &Path) -> Result<String, FileError> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    match std::str::from_utf8(bytes) {
        Ok(s) => Ok(s.to_owned()),
        Err(e) => {
            let line = 1 + bytes[..e.valid_up_to()].iter().filter(|&&b| b == b'\n').count();
            Err(FileError::NotUtf8 {
                path: path.to_path_buf(),
                line,
            })
        }
    }
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..offset];
    let line = 1 + before.matches('\n').count();
    let col = 1 + before.rfind('\n').map_or(offset, |i| offset - i - 1);
    (line, col)
}

fn toml_error(path: &Path, text: &str, e: toml::de::Error, field: Option<String>) -> FileError {
    let span = e.span();
    let (line, column) = span.clone().map_or((1, 1), |s| line_col(text, s.start));
    let mut message = e.message().trim().to_string();
    if message == "duplicate key" {
        // Name the key: the error's span covers it.
        if let Some(key) = span.and_then(|s| text.get(s)).map(|k| k.trim().trim_matches('"')) {
            message = format!("duplicate key `{key}`");
        }
    }
    if let Some(field) = field.filter(|f| !f.is_empty() && f != ".") {
        message = format!("`{field}`: {message}");
    }
    FileError::Toml {
        path: path.to_path_buf(),
        line,
        column,
        message,
    }
}

/// Deserializes TOML text; a type error names the key (`lengths`, `noise.covariance`)
/// besides the line and column.
fn from_toml<T: serde::de::DeserializeOwned>(text: &str, path: &Path) -> Result<T, FileError> {
    let de = toml::Deserializer::parse(text).map_err(|e| toml_error(path, text, e, None))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        // toml's Spanned wrapper adds a private segment to the path: drop it.
        let field: Vec<String> = e
            .path()
            .to_string()
            .split('.')
            .filter(|p| !p.starts_with("$__"))
            .map(str::to_string)
            .collect();
        let field = field.join(".");
        toml_error(path, text, e.into_inner(), Some(field))
    })
}

fn at(path: &Path, text: &str, span: Range<usize>, message: String) -> FileError {
    let (line, column) = line_col(text, span.start);
    FileError::Toml {
        path: path.to_path_buf(),
        line,
        column,
        message,
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotToml {
    name: Option<String>,
    lengths: Spanned<Vec<f64>>,
    joint_min: Option<Spanned<Vec<f64>>>,
    joint_max: Option<Spanned<Vec<f64>>>,
    #[serde(default)]
    base_offset: bool,
    sigma: Option<Spanned<f64>>,
    region: Option<Spanned<RegionToml>>,
    noise: Option<Spanned<NoiseToml>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NoiseToml {
    /// 2×2 covariance of (x, y), length²; default σ²·I from `sigma`. Read as rows of
    /// any length so that a wrong shape is an error, not a truncation.
    covariance: Option<Spanned<Vec<Vec<f64>>>>,
    /// Encoder noise per joint, degrees; default 0.
    joint_sigma: Option<Vec<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RegionToml {
    x: [f64; 2],
    y: [f64; 2],
}

/// Parses a robot file (docs/formats.md "Robot file") from its text. `path` names it in errors.
pub fn parse_robot(text: &str, path: &Path) -> Result<Arm, FileError> {
    let raw: RobotToml = from_toml(text, path)?;
    let deg = |v: &Option<Spanned<Vec<f64>>>| v.as_ref().map(|s| s.get_ref().iter().map(|d| d.to_radians()).collect());
    let spec = ArmSpec {
        name: raw.name.clone(),
        lengths: raw.lengths.get_ref().clone(),
        joint_min: deg(&raw.joint_min),
        joint_max: deg(&raw.joint_max),
        base_offset: raw.base_offset,
        sigma: raw.sigma.as_ref().map(|s| *s.get_ref()),
        region: raw.region.as_ref().map(|r| Region {
            x: r.get_ref().x,
            y: r.get_ref().y,
        }),
        noise: None,
    };
    let mut spec = spec;
    if let Some(nt) = &raw.noise {
        let t = nt.get_ref();
        let n = spec.lengths.len();
        let cov = match (&t.covariance, spec.sigma) {
            (Some(c), _) => {
                let rows = c.get_ref();
                if rows.len() != 2 || rows.iter().any(|r| r.len() != 2) {
                    let shape: Vec<String> = rows.iter().map(|r| r.len().to_string()).collect();
                    return Err(at(
                        path,
                        text,
                        c.span(),
                        format!(
                            "[noise] `covariance` must be a 2×2 matrix [[sxx, sxy], [sxy, syy]]; it has {} rows of lengths [{}]",
                            rows.len(),
                            shape.join(", ")
                        ),
                    ));
                }
                [[rows[0][0], rows[0][1]], [rows[1][0], rows[1][1]]]
            }
            (None, Some(s)) => [[s * s, 0.0], [0.0, s * s]],
            (None, None) => {
                return Err(at(
                    path,
                    text,
                    nt.span(),
                    "[noise]: give `covariance`, or `sigma` at the top level".into(),
                ));
            }
        };
        spec.noise = Some(crate::model::arm::NoiseModel {
            covariance: cov,
            joint_sigma: t
                .joint_sigma
                .as_ref()
                .map_or(vec![0.0; n], |v| v.iter().map(|d| d.to_radians()).collect()),
        });
    }
    Arm::new(spec).map_err(|e| {
        let span = match &e {
            ArmError::NoLinks | ArmError::TooManyLinks { .. } | ArmError::BadLength { .. } => Some(raw.lengths.span()),
            ArmError::LimitCount { field, .. } | ArmError::BadLimit { field, .. } => {
                let s = if *field == "joint_min" {
                    &raw.joint_min
                } else {
                    &raw.joint_max
                };
                s.as_ref().map(|s| s.span())
            }
            ArmError::LimitOrder { .. } => raw.joint_min.as_ref().map(|s| s.span()),
            ArmError::BadSigma { .. } => raw.sigma.as_ref().map(|s| s.span()),
            ArmError::BadRegion { .. } => raw.region.as_ref().map(|s| s.span()),
            ArmError::BadNoise { .. } => raw.noise.as_ref().map(|s| s.span()),
        };
        match span {
            Some(span) => at(path, text, span, e.to_string()),
            None => FileError::Arm {
                path: path.to_path_buf(),
                source: e,
            },
        }
    })
}

/// Reads and validates a robot file.
pub fn read_robot(path: &Path) -> Result<Arm, FileError> {
    parse_robot(&read_text(path)?, path)
}

#[derive(Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct ErrorsToml {
    dl: Spanned<Vec<f64>>,
    dq: Spanned<Vec<f64>>,
    base: Option<Spanned<[f64; 2]>>,
    /// Optional: σ̂ of the identification that produced the errors.
    sigma_hat: Option<f64>,
    /// Optional: the covariance of (Δθ [deg], Δl, x₀, y₀), p×p.
    covariance: Option<Spanned<Vec<Vec<f64>>>>,
}

/// Parses a geometric errors file (docs/formats.md): `dl` in the length unit, `dq` in degrees,
/// optional `base`. The counts must match the arm's n.
pub fn parse_errors(text: &str, path: &Path, arm: &Arm) -> Result<GeometricErrors, FileError> {
    let raw: ErrorsToml = from_toml(text, path)?;
    for (field, v) in [("dl", &raw.dl), ("dq", &raw.dq)] {
        if v.get_ref().len() != arm.n() {
            return Err(at(
                path,
                text,
                v.span(),
                DataError::ErrorsCount {
                    field,
                    expected: arm.n(),
                    found: v.get_ref().len(),
                }
                .to_string(),
            ));
        }
        if let Some(x) = v.get_ref().iter().find(|x| !x.is_finite()) {
            return Err(at(
                path,
                text,
                v.span(),
                format!("`{field}` holds a value that is not finite ({x})"),
            ));
        }
    }
    // Geometric errors are small deviations: a length error of half the link or more,
    // or a joint offset beyond a half turn, is a typing or unit mistake (the same rule
    // as identification's plausibility check).
    let implausible = |span: Range<usize>, field: String, value: f64, requirement: String| {
        at(
            path,
            text,
            span,
            DataError::ImplausibleErrors {
                field,
                value,
                requirement,
            }
            .to_string(),
        )
    };
    for (k, (&d, &l)) in raw.dl.get_ref().iter().zip(arm.lengths()).enumerate() {
        if d.abs() >= 0.5 * l {
            let why = format!("|Δl{}| must be below half the nominal length {l}", k + 1);
            return Err(implausible(raw.dl.span(), format!("dl[{}]", k + 1), d, why));
        }
    }
    for (k, &d) in raw.dq.get_ref().iter().enumerate() {
        if d.abs() > 180.0 {
            let why = format!("|Δq{}| must be at most 180°", k + 1);
            return Err(implausible(raw.dq.span(), format!("dq[{}]", k + 1), d, why));
        }
    }
    if let Some(b) = &raw.base {
        if b.get_ref().iter().any(|x| !x.is_finite()) {
            return Err(at(
                path,
                text,
                b.span(),
                "`base` holds a value that is not finite".into(),
            ));
        }
    }
    Ok(GeometricErrors {
        dl: raw.dl.get_ref().clone(),
        dq: raw.dq.get_ref().iter().map(|d| d.to_radians()).collect(),
        base: raw.base.map(|b| *b.get_ref()),
    })
}

/// Reads a geometric errors file.
pub fn read_errors(path: &Path, arm: &Arm) -> Result<GeometricErrors, FileError> {
    parse_errors(&read_text(path)?, path, arm)
}

/// Reads an errors file with its optional covariance (written by `identify --output`):
/// the matrix is p×p in the order (Δθ_1..Δθ_n in degrees, Δl_1..Δl_n, x₀, y₀).
pub fn read_errors_with_covariance(
    path: &Path,
    arm: &Arm,
) -> Result<(GeometricErrors, Option<crate::information::Covariance>), FileError> {
    let text = read_text(path)?;
    let errors = parse_errors(&text, path, arm)?;
    let raw: ErrorsToml = from_toml(&text, path)?;
    let Some(c) = raw.covariance else {
        return Ok((errors, None));
    };
    let p = arm.params();
    let m = c.get_ref();
    if m.len() != p || m.iter().any(|r| r.len() != p) || m.iter().flatten().any(|v| !v.is_finite()) {
        return Err(at(
            path,
            &text,
            c.span(),
            format!("`covariance` must be a {p}×{p} matrix of finite numbers"),
        ));
    }
    // A covariance is symmetric positive semi-definite: check it (tolerances relative
    // to its largest entry, as a printed matrix is rounded).
    let big = m
        .iter()
        .flatten()
        .fold(0.0f64, |a, v| a.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    let bad = |why: String| Err(at(path, &text, c.span(), format!("`covariance` {why}")));
    if let Some(i) = (0..p).find(|&i| m[i][i] < 0.0) {
        return bad(format!(
            "has a negative variance on its diagonal (row {}: {})",
            i + 1,
            m[i][i]
        ));
    }
    for i in 0..p {
        for j in 0..i {
            if (m[i][j] - m[j][i]).abs() > 1e-6 * big {
                return bad(format!("is not symmetric (rows {} and {})", j + 1, i + 1));
            }
        }
    }
    let sym = nalgebra::DMatrix::from_fn(p, p, |i, j| 0.5 * (m[i][j] + m[j][i]));
    let min_eig = sym
        .symmetric_eigenvalues()
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    if min_eig < -1e-9 * big * p as f64 {
        return bad(format!("is not positive semi-definite (an eigenvalue is {min_eig:e})"));
    }
    let n = arm.n();
    let scale = |i: usize| if i < n { 1f64.to_radians() } else { 1.0 };
    let mat = nalgebra::DMatrix::from_fn(p, p, |i, j| m[i][j] * scale(i) * scale(j));
    Ok((errors, Some(crate::information::Covariance::from_real(n, mat))))
}

/// Formats errors as TOML with the identification's σ̂ and covariance (degrees for the
/// Δθ rows and columns).
pub fn errors_to_toml_with_covariance(
    errors: &GeometricErrors,
    sigma_hat: Option<f64>,
    cov: Option<&crate::information::Covariance>,
    comment: Option<&str>,
) -> String {
    let mut s = errors_to_toml(errors, comment);
    if let Some(sh) = sigma_hat {
        s.push_str(&format!("sigma_hat = {sh:?}\n"));
    }
    if let Some(c) = cov {
        let n = errors.n();
        let p = c.matrix.nrows();
        let scale = |i: usize| if i < n { 1f64.to_degrees() } else { 1.0 };
        s.push_str("# covariance of (Δθ_1..Δθ_n [deg], Δl_1..Δl_n, x0, y0)\ncovariance = [\n");
        for i in 0..p {
            let row: Vec<String> = (0..p)
                .map(|j| format!("{:e}", c.matrix[(i, j)] * scale(i) * scale(j)))
                .collect();
            s.push_str(&format!("  [{}],\n", row.join(", ")));
        }
        s.push_str("]\n");
    }
    s
}

/// Targets (x, y) and, optionally, one seed posture (rad) per target.
pub type Targets = (Vec<[f64; 2]>, Option<Vec<Vec<f64>>>);

/// Parses a targets CSV: header `x,y`, or `x,y,q1..qn` with seed postures in degrees.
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
            .map(|r| r[2..].iter().map(|d| d.to_radians()).collect())
            .collect()
    });
    Ok((targets, seeds))
}

/// Reads a targets CSV.
pub fn read_targets(path: &Path, arm: &Arm) -> Result<Targets, FileError> {
    parse_targets(&read_text(path)?, path, arm)
}

/// Formats errors as the TOML of docs/formats.md (degrees for `dq`).
pub fn errors_to_toml(errors: &GeometricErrors, comment: Option<&str>) -> String {
    let list = |v: &[f64]| v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", ");
    let mut s = String::new();
    if let Some(c) = comment {
        for line in c.lines() {
            s.push_str(&format!("# {line}\n"));
        }
    }
    s.push_str(&format!("dl = [{}]\n", list(&errors.dl)));
    let dq: Vec<f64> = errors.dq.iter().map(|r| r.to_degrees()).collect();
    s.push_str(&format!("dq = [{}]\n", list(&dq)));
    if let Some(b) = errors.base {
        s.push_str(&format!("base = [{:?}, {:?}]\n", b[0], b[1]));
    }
    s
}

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
fn parse_table(text: &str, path: &Path, expected: &[String]) -> Result<(Vec<f64>, Vec<usize>), FileError> {
    let n_angles = if expected.last().is_some_and(|h| h == "y") {
        expected.len() - 2
    } else {
        expected.len()
    };
    parse_table_with(text, path, expected, n_angles)
}

/// A table of plain numbers (no angle columns).
fn parse_table_plain(text: &str, path: &Path, expected: &[String]) -> Result<(Vec<f64>, Vec<usize>), FileError> {
    parse_table_with(text, path, expected, 0)
}

fn parse_table_with(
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

fn check_against(path: &Path, plan: &Plan, arm: &Arm, lines: &[usize]) -> Result<(), FileError> {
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
    let plan = Plan::from_flat(arm.n(), values).map_err(|e| FileError::Data {
        path: path.to_path_buf(),
        source: e,
    })?;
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
    let plan = Plan::from_flat(n, q).map_err(|e| FileError::Data {
        path: path.to_path_buf(),
        source: e,
    })?;
    Measurements::new(plan, xy).map_err(|e| FileError::Data {
        path: path.to_path_buf(),
        source: e,
    })
}

/// Reads a measurement CSV.
pub fn read_measurements(path: &Path, arm: &Arm) -> Result<Measurements, FileError> {
    parse_measurements(&read_text(path)?, path, arm)
}

fn fmt_num(v: f64) -> String {
    let s = format!("{v:.12}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

/// Formats a plan as CSV in degrees.
pub fn plan_to_csv(plan: &Plan) -> String {
    let mut s = plan_header(plan.n()).join(",");
    s.push('\n');
    for q in plan.poses() {
        let row: Vec<String> = q.iter().map(|a| fmt_num(a.to_degrees())).collect();
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}

/// Formats measurements as CSV (angles in degrees; positions with full precision).
pub fn measurements_to_csv(data: &Measurements) -> String {
    let mut s = measurements_header(data.plan.n()).join(",");
    s.push('\n');
    for (q, p) in data.plan.poses().zip(&data.xy) {
        let mut row: Vec<String> = q.iter().map(|a| fmt_num(a.to_degrees())).collect();
        row.push(format!("{:?}", p[0]));
        row.push(format!("{:?}", p[1]));
        s.push_str(&row.join(","));
        s.push('\n');
    }
    s
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, flushed to
/// disk, then renamed over the destination. On error nothing is left behind and an
/// existing file is untouched.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), FileError> {
    write_all_atomic(&[(path, bytes)])
}

/// Writes several files together: every temporary file is written and flushed first
/// (any failure removes them all and leaves every destination untouched), then each is
/// renamed over its destination. A path given twice is refused.
pub fn write_all_atomic(files: &[(&Path, &[u8])]) -> Result<(), FileError> {
    let io = |path: &Path, source: std::io::Error| FileError::Io {
        path: path.to_path_buf(),
        source,
    };
    for (i, (p, _)) in files.iter().enumerate() {
        if files[..i].iter().any(|(q, _)| q == p) {
            return Err(io(
                p,
                std::io::Error::new(std::io::ErrorKind::InvalidInput, "named for two outputs of one command"),
            ));
        }
    }
    let mut staged = Vec::with_capacity(files.len());
    for &(path, bytes) in files {
        staged.push(stage(path, bytes).map_err(|e| io(path, e))?);
    }
    for ((path, _), tmp) in files.iter().zip(staged) {
        tmp.persist(path).map_err(|e| io(path, e.error))?;
    }
    Ok(())
}

/// A flushed temporary file beside `path` holding `bytes`, with the destination's mode
/// (or 0644 for a new file); removed when dropped unpersisted.
fn stage(path: &Path, bytes: &[u8]) -> std::io::Result<tempfile::NamedTempFile> {
    let dir: PathBuf = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if path.is_dir() {
        return Err(std::io::Error::new(std::io::ErrorKind::IsADirectory, "is a directory"));
    }
    let mut tmp = tempfile::Builder::new()
        .prefix(".armcal-")
        .suffix(".tmp")
        .tempfile_in(&dir)?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    // A temporary file is private (0600); give the result the destination's mode, or
    // the usual 0644 for a new file.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(path)
            .map(|m| m.permissions().mode() & 0o7777)
            .unwrap_or(0o644);
        std::fs::set_permissions(tmp.path(), std::fs::Permissions::from_mode(mode))?;
    }
    Ok(tmp)
}
