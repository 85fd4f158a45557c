//! The robot and errors files (TOML, docs/formats.md): parsed with serde and `toml`,
//! every error with the file, the line, the column and the field; and the errors file
//! written back.

use std::ops::Range;
use std::path::Path;

use ::toml::Spanned;
use serde::Deserialize;

use crate::error::{ArmError, DataError, FileError};
use crate::io::text::*;
use crate::model::planar::arm::{PlanarArm, PlanarArmSpec, Region};
use crate::model::planar::geometric_errors::GeometricErrors;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RobotToml {
    name: Option<String>,
    lengths: Spanned<Vec<f64>>,
    joint_min: Option<Spanned<Vec<f64>>>,
    joint_max: Option<Spanned<Vec<f64>>>,
    #[serde(default)]
    base_offset: bool,
    sigma: Option<Spanned<f64>>,
    region: Option<Spanned<RegionToml>>,
    noise: Option<Spanned<NoiseToml>>,
    /// The layout of measurement files (read by `robot_file`).
    #[serde(rename = "data")]
    _data: Option<serde::de::IgnoredAny>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct NoiseToml {
    /// 2×2 covariance of (x, y), length²; default σ²·I from `sigma`. Read as rows of
    /// any length so that a wrong shape is an error, not a truncation.
    covariance: Option<Spanned<Vec<Vec<f64>>>>,
    /// Encoder noise per joint, degrees; default 0.
    joint_sigma: Option<Vec<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RegionToml {
    x: Exact<2>,
    y: Exact<2>,
}

/// A planar robot file (`lengths = […]`, no `urdf`) from its text.
pub(crate) fn parse_planar_robot(text: &str, path: &Path) -> Result<PlanarArm, FileError> {
    let raw: RobotToml = from_toml(text, path)?;
    let deg = |v: &Option<Spanned<Vec<f64>>>| v.as_ref().map(|s| s.get_ref().iter().map(|d| d.to_radians()).collect());
    let spec = PlanarArmSpec {
        name: raw.name.clone(),
        lengths: raw.lengths.get_ref().clone(),
        joint_min: deg(&raw.joint_min),
        joint_max: deg(&raw.joint_max),
        base_offset: raw.base_offset,
        sigma: raw.sigma.as_ref().map(|s| *s.get_ref()),
        region: raw.region.as_ref().map(|r| Region {
            x: r.get_ref().x.0,
            y: r.get_ref().y.0,
        }),
        noise: None,
        joint_map: None,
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
        spec.noise = Some(crate::model::planar::noise::NoiseModel {
            covariance: cov,
            joint_sigma: t
                .joint_sigma
                .as_ref()
                .map_or(vec![0.0; n], |v| v.iter().map(|d| d.to_radians()).collect()),
        });
    }
    PlanarArm::new(spec).map_err(|e| {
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
            ArmError::BadJointMap | ArmError::PayloadWithoutCompliance | ArmError::BadPayloads { .. } => None,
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

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ErrorsToml {
    dl: Spanned<Vec<f64>>,
    dq: Spanned<Vec<f64>>,
    base: Option<Spanned<Exact<2>>>,
    /// Optional: σ̂ of the identification that produced the errors.
    sigma_hat: Option<f64>,
    /// Optional: the covariance of (Δθ [deg], Δl, x₀, y₀), p×p.
    covariance: Option<Spanned<Vec<Vec<f64>>>>,
}

/// Parses a geometric errors file (docs/formats.md): `dl` in the length unit, `dq` in degrees,
/// optional `base`. The counts must match the arm's n. Under a joint map the file's `dq`
/// are offsets of the URDF's readings, returned in model (1)'s convention
/// ([`GeometricErrors::file_convention`]).
pub fn parse_errors(text: &str, path: &Path, arm: &PlanarArm) -> Result<GeometricErrors, FileError> {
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
        if b.get_ref().0.iter().any(|x| !x.is_finite()) {
            return Err(at(
                path,
                text,
                b.span(),
                "`base` holds a value that is not finite".into(),
            ));
        }
    }
    let read = GeometricErrors {
        dl: raw.dl.get_ref().clone(),
        dq: raw.dq.get_ref().iter().map(|d| d.to_radians()).collect(),
        base: raw.base.map(|b| b.get_ref().0),
    };
    Ok(read.file_convention(arm))
}

/// Reads a geometric errors file.
pub fn read_errors(path: &Path, arm: &PlanarArm) -> Result<GeometricErrors, FileError> {
    parse_errors(&read_text(path)?, path, arm)
}

/// Reads an errors file with its optional covariance (written by `identify --output`):
/// the matrix is p×p in the order (Δθ_1..Δθ_n in degrees, Δl_1..Δl_n, x₀, y₀).
pub fn read_errors_with_covariance(
    path: &Path,
    arm: &PlanarArm,
) -> Result<(GeometricErrors, Option<crate::information::Covariance>), FileError> {
    let text = read_text(path)?;
    let (errors, _, cov) = parse_errors_with_covariance(&text, path, arm)?;
    Ok((errors, cov))
}

/// An errors file's errors, σ̂ and covariance ([`read_errors_with_covariance`]).
pub(crate) fn parse_errors_with_covariance(
    text: &str,
    path: &Path,
    arm: &PlanarArm,
) -> Result<(GeometricErrors, Option<f64>, Option<crate::information::Covariance>), FileError> {
    let errors = parse_errors(text, path, arm)?;
    let raw: ErrorsToml = from_toml(text, path)?;
    let text = text.to_string();
    let sigma_hat = raw.sigma_hat;
    if let Some(s) = sigma_hat.filter(|s| !(s.is_finite() && *s >= 0.0)) {
        return Err(FileError::Data {
            path: path.to_path_buf(),
            source: DataError::BadSigma { value: s },
        });
    }
    let Some(c) = raw.covariance else {
        return Ok((errors, sigma_hat, None));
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
    let sign = |i: usize| arm.joint_map().map_or(1.0, |map| map.param_sign(i));
    let scale = |i: usize| if i < n { 1f64.to_radians() * sign(i) } else { 1.0 };
    let mat = nalgebra::DMatrix::from_fn(p, p, |i, j| m[i][j] * scale(i) * scale(j));
    Ok((
        errors,
        sigma_hat,
        Some(crate::information::Covariance::from_real(n, mat)),
    ))
}

/// Formats errors of `arm` as TOML with the identification's σ̂ and covariance (degrees
/// for the Δθ rows and columns; in the URDF readings' convention under a joint map, S·C·S
/// with S = diag(s on the angles, 1 elsewhere)).
pub fn errors_to_toml_with_covariance(
    arm: &PlanarArm,
    errors: &GeometricErrors,
    sigma_hat: Option<f64>,
    cov: Option<&crate::information::Covariance>,
    comment: Option<&str>,
) -> String {
    let mut s = errors_to_toml(arm, errors, comment);
    if let Some(sh) = sigma_hat {
        s.push_str(&format!("sigma_hat = {sh:?}\n"));
    }
    if let Some(c) = cov {
        let n = errors.n();
        let p = c.matrix.nrows();
        let sign = |i: usize| arm.joint_map().map_or(1.0, |map| map.param_sign(i));
        let scale = |i: usize| if i < n { 1f64.to_degrees() * sign(i) } else { 1.0 };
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

/// Formats errors of `arm` (model (1)'s convention) as the TOML of docs/formats.md
/// (degrees for `dq`; offsets of the URDF's readings under a joint map).
pub fn errors_to_toml(arm: &PlanarArm, errors: &GeometricErrors, comment: Option<&str>) -> String {
    let errors = &errors.file_convention(arm);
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
