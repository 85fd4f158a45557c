//! The errors file (TOML, docs/formats.md) of every robot, read into [`Errors`] and
//! written back: the true errors of `synth` and `simulate`, the result of `identify
//! --output`, the input of `compensate`.
//!
//! - A planar arm's: `dl`, `dq` (degrees), `base`, with `sigma_hat` and the
//!   `covariance` of (Δθ in degrees, Δl, base) from an identification (`io::toml_file`).
//! - A spatial robot's: `[errors]` with one `NAME = value` per non-zero parameter
//!   (length unit, degrees); from an identification also `sigma_hat` and a
//!   `[covariance]` table, `names` (the identified parameters) and `matrix` (their
//!   covariance in the length unit and degrees).
//!
//! Every number is written in Rust's shortest round-trip form, so a file armcal wrote
//! reads back to the same bits.

use std::collections::BTreeMap;
use std::path::Path;

use nalgebra::DMatrix;
use serde::Deserialize;
use toml::Spanned;

use crate::error::{DataError, FileError};
use crate::io::text::{at, from_toml, read_text};
use crate::model::calibration_model::ParamKind;
use crate::model::robot::{check_error_bound, Errors, ParamCovariance, Robot};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SpatialErrorsToml {
    sigma_hat: Option<Spanned<f64>>,
    errors: BTreeMap<String, Spanned<f64>>,
    covariance: Option<Spanned<CovarianceToml>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CovarianceToml {
    names: Vec<String>,
    matrix: Vec<Vec<f64>>,
}

/// Parses an errors file of `robot` from its text (module docs); `path` names it in
/// errors.
pub fn parse_errors_file(text: &str, path: &Path, robot: &Robot) -> Result<Errors, FileError> {
    if let Some(arm) = robot.planar() {
        let (errors, sigma_hat, cov) = crate::io::toml_file::parse_errors_with_covariance(text, path, arm)?;
        let p = arm.params();
        return Ok(Errors {
            params: errors.to_params(arm),
            sigma_hat,
            covariance: cov.map(|c| ParamCovariance {
                indices: (0..p).collect(),
                matrix: c.matrix,
            }),
        });
    }
    let raw: SpatialErrorsToml = from_toml(text, path)?;
    let layout = robot.model().layout();
    let mut pairs = Vec::with_capacity(raw.errors.len());
    for (name, value) in &raw.errors {
        let v = *value.get_ref();
        if !v.is_finite() {
            return Err(at(path, text, value.span(), format!("`{name}` is not finite")));
        }
        let v = angle_in(&layout, name, v);
        if let Some(p) = layout.params.iter().find(|p| &p.name == name) {
            check_error_bound(p, v, robot.unit()).map_err(|e| at(path, text, value.span(), e.to_string()))?;
        }
        pairs.push((name.clone(), v));
    }
    let params = robot.params_from_names(&pairs).map_err(|e| {
        let span = match &e {
            DataError::UnknownParameter(u) => raw.errors.get(&u.name).map(|v| v.span()),
            _ => None,
        };
        at(path, text, span.unwrap_or(0..0), e.to_string())
    })?;
    let sigma_hat = match &raw.sigma_hat {
        Some(s) if !(s.get_ref().is_finite() && *s.get_ref() >= 0.0) => {
            return Err(at(
                path,
                text,
                s.span(),
                format!("`sigma_hat` = {} must be finite and ≥ 0", s.get_ref()),
            ))
        }
        s => s.as_ref().map(|s| *s.get_ref()),
    };
    let covariance = match &raw.covariance {
        None => None,
        Some(c) => Some(spatial_covariance(text, path, robot, c)?),
    };
    Ok(Errors {
        params,
        sigma_hat,
        covariance,
    })
}

/// A value of parameter `name` in library units (radians for an angle).
fn angle_in(layout: &crate::model::calibration_model::ParamLayout, name: &str, v: f64) -> f64 {
    match layout.params.iter().find(|p| p.name == name) {
        Some(p) if p.kind == ParamKind::Angle => v.to_radians(),
        _ => v,
    }
}

fn spatial_covariance(
    text: &str,
    path: &Path,
    robot: &Robot,
    c: &Spanned<CovarianceToml>,
) -> Result<ParamCovariance, FileError> {
    let layout = robot.model().layout();
    let cov = c.get_ref();
    let bad = |why: String| at(path, text, c.span(), format!("`[covariance]` {why}"));
    let mut indices = Vec::with_capacity(cov.names.len());
    for name in &cov.names {
        match layout.params.iter().position(|p| &p.name == name) {
            Some(i) if !indices.contains(&i) => indices.push(i),
            Some(_) => return Err(bad(format!("names `{name}` twice"))),
            None => return Err(bad(format!("names `{name}`, which is not a parameter of this robot"))),
        }
    }
    let k = indices.len();
    if cov.matrix.len() != k || cov.matrix.iter().any(|r| r.len() != k) {
        return Err(bad(format!("`matrix` must be {k}×{k}, one row and column per name")));
    }
    if cov.matrix.iter().flatten().any(|v| !v.is_finite()) {
        return Err(bad("`matrix` holds a value that is not finite".into()));
    }
    let to_lib = |i: usize| match layout.params[indices[i]].kind {
        ParamKind::Angle => 1f64.to_radians(),
        _ => 1.0,
    };
    let matrix = DMatrix::from_fn(k, k, |i, j| cov.matrix[i][j] * to_lib(i) * to_lib(j));
    let big = matrix.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(f64::MIN_POSITIVE);
    for i in 0..k {
        if matrix[(i, i)] < 0.0 {
            return Err(bad(format!("has a negative variance on its diagonal (row {})", i + 1)));
        }
        for j in 0..i {
            if (matrix[(i, j)] - matrix[(j, i)]).abs() > 1e-6 * big {
                return Err(bad(format!("is not symmetric (rows {} and {})", j + 1, i + 1)));
            }
        }
    }
    // Order the identified parameters as the layout does.
    let mut order: Vec<usize> = (0..k).collect();
    order.sort_by_key(|&a| indices[a]);
    Ok(ParamCovariance {
        indices: order.iter().map(|&a| indices[a]).collect(),
        matrix: DMatrix::from_fn(k, k, |i, j| matrix[(order[i], order[j])]),
    })
}

/// Reads an errors file of `robot` ([`parse_errors_file`]).
pub fn read_errors_file(path: &Path, robot: &Robot) -> Result<Errors, FileError> {
    parse_errors_file(&read_text(path)?, path, robot)
}

/// An errors file of `robot` (module docs), with a comment on top.
pub fn errors_file_text(robot: &Robot, errors: &Errors, comment: Option<&str>) -> String {
    if let Some(arm) = robot.planar() {
        let g = arm.errors_from_params(&errors.params);
        let cov = errors
            .covariance
            .as_ref()
            .map(|c| crate::information::Covariance::from_real(arm.n(), c.full(arm.params())));
        return crate::io::toml_file::errors_to_toml_with_covariance(arm, &g, errors.sigma_hat, cov.as_ref(), comment);
    }
    let layout = robot.model().layout();
    let values: Vec<(String, f64)> = layout
        .params
        .iter()
        .zip(&errors.params)
        .map(|(p, &v)| (p.name.clone(), Robot::shown(p.kind, v)))
        .collect();
    let covariance = errors.covariance.as_ref().map(|c| {
        let unit = |i: usize| Robot::shown(layout.params[c.indices[i]].kind, 1.0);
        let names: Vec<String> = c.indices.iter().map(|&i| layout.params[i].name.clone()).collect();
        let k = c.indices.len();
        let matrix = nalgebra::DMatrix::from_fn(k, k, |i, j| c.matrix[(i, j)] * unit(i) * unit(j));
        (names, matrix)
    });
    named_errors_text(
        &values,
        errors.sigma_hat,
        covariance.as_ref().map(|(n, m)| (n.as_slice(), m)),
        comment,
    )
}

/// An errors file of parameters by name (docs/formats.md), values and covariance in
/// output units (the length unit, degrees): `sigma_hat`, `[errors]` with every non-zero
/// value, and `[covariance]` (`names`, `matrix`). Every number in the shortest form that
/// reads back identical.
pub fn named_errors_text(
    values: &[(String, f64)],
    sigma_hat: Option<f64>,
    covariance: Option<(&[String], &nalgebra::DMatrix<f64>)>,
    comment: Option<&str>,
) -> String {
    let mut out = String::new();
    if let Some(c) = comment {
        for line in c.lines() {
            out += &format!("# {line}\n");
        }
    }
    if let Some(s) = sigma_hat {
        out += &format!("sigma_hat = {s:?}\n");
    }
    out += "[errors]\n";
    for (name, v) in values {
        if *v != 0.0 {
            out += &format!("{name} = {v:?}\n");
        }
    }
    if let Some((names, matrix)) = covariance {
        out += "\n# covariance of the identified parameters (length unit, degrees)\n[covariance]\nnames = [\n";
        for name in names {
            out += &format!("  \"{name}\",\n");
        }
        out += "]\nmatrix = [\n";
        for i in 0..names.len() {
            let row: Vec<String> = (0..names.len()).map(|j| format!("{:?}", matrix[(i, j)])).collect();
            out += &format!("  [{}],\n", row.join(", "));
        }
        out += "]\n";
    }
    out
}

/// An errors file by name, read without a robot: its values and covariance as written
/// (output units), for tools that keep results apart from robots (Python's
/// `load_errors`). A planar errors file (`dl`, `dq`) needs its arm: it is refused.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedErrors {
    /// (name, value) as written.
    pub values: Vec<(String, f64)>,
    /// σ̂, if written.
    pub sigma_hat: Option<f64>,
    /// The covariance's names and matrix, if written.
    pub covariance: Option<(Vec<String>, DMatrix<f64>)>,
}

/// Reads an errors file by name ([`NamedErrors`]).
pub fn read_named_errors(path: &Path) -> Result<NamedErrors, FileError> {
    let text = read_text(path)?;
    let raw: SpatialErrorsToml = from_toml(&text, path)?;
    let mut values = Vec::with_capacity(raw.errors.len());
    for (name, v) in &raw.errors {
        if !v.get_ref().is_finite() {
            return Err(at(path, &text, v.span(), format!("`{name}` is not finite")));
        }
        values.push((name.clone(), *v.get_ref()));
    }
    let covariance = match raw.covariance {
        None => None,
        Some(c) => {
            let span = c.span();
            let c = c.into_inner();
            let k = c.names.len();
            if c.matrix.len() != k
                || c.matrix
                    .iter()
                    .any(|r| r.len() != k || r.iter().any(|v| !v.is_finite()))
            {
                return Err(at(
                    path,
                    &text,
                    span,
                    format!("`covariance.matrix` must be {k} rows of {k} finite numbers, one per name"),
                ));
            }
            Some((c.names, DMatrix::from_fn(k, k, |i, j| c.matrix[i][j])))
        }
    };
    Ok(NamedErrors {
        values,
        sigma_hat: raw.sigma_hat.map(|s| *s.get_ref()),
        covariance,
    })
}
