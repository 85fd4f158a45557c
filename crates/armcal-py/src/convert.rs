//! Conversions between Python objects and the library's inputs and outputs: numpy
//! arrays in degrees to plans and measurements in radians, error dicts to
//! [`GeometricErrors`], and the commands' JSON documents to dicts whose numeric arrays
//! are numpy arrays. Nothing here computes.

use std::path::PathBuf;

use armcal::io::{MAX_ANGLE_DEG, MAX_COORDINATE};
use armcal::{Arm, Covariance, GeometricErrors, Measurements, Plan};
use numpy::{PyArray1, PyArray2, PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use serde_json::Value;

use crate::errors::{input, IntoPy};

/// A 2-D array of finite f64 read from any array-like: its rows, flat and row-major.
pub struct Table {
    /// Row-major values.
    pub values: Vec<f64>,
    /// Rows.
    pub rows: usize,
    /// Columns.
    pub cols: usize,
}

/// `numpy.asarray(obj)` as float64, when its dtype is bool, integer or float.
fn float_array<'py>(obj: &Bound<'py, PyAny>, what: &str) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    // A float64 array is read as it is, without a copy.
    if let Ok(arr) = obj.cast::<PyArrayDyn<f64>>() {
        return Ok(arr.clone());
    }
    let np = obj.py().import("numpy")?;
    let arr = np
        .call_method1("asarray", (obj,))
        .map_err(|e| input(format!("{what}: not an array of numbers ({e})")))?;
    let kind: String = arr.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "b" | "i" | "u" | "f") {
        let dtype = arr.getattr("dtype")?.str()?.to_string();
        return Err(input(format!(
            "{what}: an array of dtype {dtype}; give real numbers (float64)"
        )));
    }
    let arr = arr.call_method1("astype", ("float64",))?;
    arr.cast_into::<PyArrayDyn<f64>>()
        .map_err(|e| input(format!("{what}: {e}")))
}

/// Reads `obj` as a 1-D array of `names.len()` finite real numbers.
pub fn vector(obj: &Bound<'_, PyAny>, what: &str, names: &[String]) -> PyResult<Vec<f64>> {
    let arr = float_array(obj, what)?;
    let shape = arr.shape().to_vec();
    if shape != [names.len()] {
        let shape: Vec<String> = shape.iter().map(|s| s.to_string()).collect();
        return Err(input(format!(
            "{what}: an array of shape ({}); expected {} values ({})",
            shape.join(", "),
            names.len(),
            names.join(", ")
        )));
    }
    let values: Vec<f64> = arr.readonly().as_array().iter().copied().collect();
    if let Some((i, v)) = values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(input(format!("{what}: `{}` = {v} is not a finite number", names[i])));
    }
    Ok(values)
}

/// Reads `obj` as a 2-D array of real numbers (`numpy.asarray`): bool, integer and
/// float dtypes are accepted; anything else, another number of dimensions, or a value
/// that is not finite is an [`crate::errors::InputError`] naming `what`, the row and
/// the column.
pub fn table(obj: &Bound<'_, PyAny>, what: &str, columns: &[String]) -> PyResult<Table> {
    let arr = float_array(obj, what)?;
    let shape = arr.shape().to_vec();
    let cols = columns.len();
    if shape.len() != 2 || shape[1] != cols {
        let shape: Vec<String> = shape.iter().map(|s| s.to_string()).collect();
        return Err(input(format!(
            "{what}: an array of shape ({}); expected (m, {cols}) with columns {}",
            shape.join(", "),
            columns.join(",")
        )));
    }
    if shape[0] == 0 {
        return Err(input(format!("{what}: the array has no rows")));
    }
    let ro = arr.readonly();
    let values: Vec<f64> = ro.as_array().iter().copied().collect();
    for (i, v) in values.iter().enumerate() {
        if !v.is_finite() {
            let (r, c) = (i / cols, i % cols);
            return Err(input(format!(
                "{what}: row {}, column {} (`{}`): {v} is not a finite number",
                r + 1,
                c + 1,
                columns[c]
            )));
        }
    }
    Ok(Table {
        values,
        rows: shape[0],
        cols,
    })
}

/// Checks the plausibility rules of the CSV reader (docs/formats.md): |q| ≤ 3600°,
/// |x|, |y| ≤ 1e15, on columns `angles..` being coordinates.
fn plausible(t: &Table, what: &str, columns: &[String], angles: usize) -> PyResult<()> {
    for (i, &v) in t.values.iter().enumerate() {
        let (r, c) = (i / t.cols, i % t.cols);
        let bad = if c < angles {
            (v.abs() > MAX_ANGLE_DEG).then(|| format!("{v}° is not a plausible joint angle (|q| ≤ {MAX_ANGLE_DEG}°)"))
        } else {
            (v.abs() > MAX_COORDINATE)
                .then(|| format!("{v} is not a plausible coordinate (|x|, |y| ≤ {MAX_COORDINATE:e})"))
        };
        if let Some(problem) = bad {
            return Err(input(format!(
                "{what}: row {}, column {} (`{}`): {problem}",
                r + 1,
                c + 1,
                columns[c]
            )));
        }
    }
    Ok(())
}

/// A plan from an (m, n) array of joint angles in degrees, checked against the arm's
/// limits, and against its region when `measurable`.
pub fn plan(arm: &Arm, obj: &Bound<'_, PyAny>, what: &str, measurable: bool) -> PyResult<Plan> {
    let header = armcal::io::plan_header(arm.n());
    let t = table(obj, what, &header)?;
    plausible(&t, what, &header, arm.n())?;
    let q = t.values.iter().map(|d| d.to_radians()).collect();
    let plan = Plan::from_flat(arm.n(), q).py()?.from_file(arm);
    let checked = if measurable {
        plan.check_measurable(arm)
    } else {
        plan.check(arm)
    };
    checked.map_err(|e| input(format!("{what}: {e}")))?;
    Ok(plan)
}

/// Measurements from an (m, n + 2) array (q1..qn in degrees, x, y), or from a pair
/// `(q, xy)` of an (m, n) and an (m, 2) array.
pub fn measurements(arm: &Arm, obj: &Bound<'_, PyAny>) -> PyResult<Measurements> {
    let n = arm.n();
    let full = armcal::io::measurements_header(n);
    let values = match obj.cast::<PyTuple>() {
        Ok(pair) if pair.len() == 2 => {
            let q = table(&pair.get_item(0)?, "data[0] (q)", &full[..n])?;
            let xy = table(&pair.get_item(1)?, "data[1] (xy)", &full[n..])?;
            if q.rows != xy.rows {
                return Err(input(format!(
                    "data: {} rows of joint angles but {} rows of positions",
                    q.rows, xy.rows
                )));
            }
            let mut v = Vec::with_capacity(q.rows * (n + 2));
            for (qr, pr) in q.values.chunks_exact(n).zip(xy.values.chunks_exact(2)) {
                v.extend_from_slice(qr);
                v.extend_from_slice(pr);
            }
            Table {
                values: v,
                rows: q.rows,
                cols: n + 2,
            }
        }
        _ => table(obj, "data", &full)?,
    };
    plausible(&values, "data", &full, n)?;
    let mut q = Vec::with_capacity(values.rows * n);
    let mut xy = Vec::with_capacity(values.rows);
    for r in values.values.chunks_exact(n + 2) {
        q.extend(r[..n].iter().map(|d| d.to_radians()));
        xy.push([r[n], r[n + 1]]);
    }
    let plan = Plan::from_flat(n, q).py()?.from_file(arm);
    Measurements::new(plan, xy).py()
}

/// A path from a `str` or `os.PathLike`, or `None` for another kind of object.
pub fn path(obj: &Bound<'_, PyAny>) -> Option<PathBuf> {
    obj.extract::<PathBuf>().ok()
}

/// Geometric errors from a dict `{"dl": [...], "dq": [...] (degrees; offsets of the
/// URDF's readings for a planar chain with a joint map), "base": [x, y]}`
/// (an `identify` result is accepted as it is) or from the path of an errors file,
/// with its covariance when the file has one.
pub fn errors(arm: &Arm, obj: &Bound<'_, PyAny>) -> PyResult<(GeometricErrors, Option<Covariance>)> {
    if let Some(p) = path(obj) {
        return armcal::io::read_errors_with_covariance(&p, arm).py();
    }
    let d = obj.cast::<PyDict>().map_err(|_| {
        input("errors: give a dict {\"dl\": [...], \"dq\": [...]} (dq in degrees) or the path of an errors file")
    })?;
    let is_result = d.contains("sigma_hat")?;
    for key in d.keys() {
        let k: String = key.str()?.to_string();
        if !is_result && !matches!(k.as_str(), "dl" | "dq" | "base") {
            return Err(input(format!(
                "errors: unknown key `{k}`; the keys are dl, dq (degrees) and base"
            )));
        }
    }
    let field = |key: &str, len: usize| -> PyResult<Option<Vec<f64>>> {
        match d.get_item(key)? {
            Some(v) if !v.is_none() => {
                let names: Vec<String> = (1..=len).map(|k| format!("{key}[{k}]")).collect();
                vector(&v, &format!("errors[\"{key}\"]"), &names).map(Some)
            }
            _ => Ok(None),
        }
    };
    let n = arm.n();
    let dl = field("dl", n)?.ok_or_else(|| input("errors: the key `dl` is missing"))?;
    let dq = field("dq", n)?.ok_or_else(|| input("errors: the key `dq` is missing"))?;
    let base = field("base", 2)?.map(|b| [b[0], b[1]]);
    let e = GeometricErrors {
        dl,
        dq: dq.iter().map(|d| d.to_radians()).collect(),
        base,
    }
    .file_convention(arm);
    e.check_plausible(arm).map_err(|err| input(format!("errors: {err}")))?;
    Ok((e, None))
}

/// Targets from a (k, 2) array (x, y), or a (k, 2 + n) array with seed postures in
/// degrees, as in a targets file.
pub fn targets(arm: &Arm, obj: &Bound<'_, PyAny>) -> PyResult<armcal::io::Targets> {
    if let Some(p) = path(obj) {
        return armcal::io::read_targets(&p, arm).py();
    }
    let n = arm.n();
    let mut with_seeds = vec!["x".to_string(), "y".to_string()];
    with_seeds.extend(armcal::io::plan_header(n));
    let width: usize = obj
        .py()
        .import("numpy")?
        .call_method1("shape", (obj,))
        .ok()
        .and_then(|s| s.extract::<Vec<usize>>().ok())
        .and_then(|s| s.get(1).copied())
        .unwrap_or(2);
    let cols = if width == n + 2 {
        &with_seeds[..]
    } else {
        &with_seeds[..2]
    };
    let t = table(obj, "targets", cols)?;
    let mut xy = Vec::with_capacity(t.rows);
    let mut seeds = Vec::new();
    for r in t.values.chunks_exact(t.cols) {
        xy.push([r[0], r[1]]);
        if t.cols > 2 {
            seeds.push(arm.angles_of_readings(r[2..].iter().map(|d| d.to_radians()).collect()));
        }
    }
    Ok((xy, (t.cols > 2).then_some(seeds)))
}

/// A JSON document as Python objects: objects as dicts, numbers as int or float,
/// `null` as `None`, and arrays of numbers (or of equal-length arrays of numbers, with
/// `null` rows as NaN) as float64 numpy arrays.
pub fn to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => pyo3::types::PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(x) => match (x.as_i64(), x.as_u64()) {
            (Some(i), _) => i.into_pyobject(py)?.into_any(),
            (None, Some(u)) => u.into_pyobject(py)?.into_any(),
            _ => x.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any(),
        },
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(items) => {
            if let Some(v) = numbers(items) {
                PyArray1::from_vec(py, v).into_any()
            } else if let Some(rows) = matrix(items) {
                PyArray2::from_vec2(py, &rows)
                    .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?
                    .into_any()
            } else {
                let list = PyList::empty(py);
                for item in items {
                    list.append(to_py(py, item)?)?;
                }
                list.into_any()
            }
        }
        Value::Object(map) => {
            let dict = PyDict::new(py);
            for (k, item) in map {
                dict.set_item(k, to_py(py, item)?)?;
            }
            dict.into_any()
        }
    })
}

fn numbers(items: &[Value]) -> Option<Vec<f64>> {
    if items.is_empty() {
        return None;
    }
    items.iter().map(Value::as_f64).collect()
}

fn matrix(items: &[Value]) -> Option<Vec<Vec<f64>>> {
    let width = items.iter().find_map(|r| r.as_array().map(Vec::len))?;
    if width == 0 {
        return None;
    }
    items
        .iter()
        .map(|r| match r {
            Value::Null => Some(vec![f64::NAN; width]),
            Value::Array(row) if row.len() == width => numbers(row),
            _ => None,
        })
        .collect()
}
