//! Conversions between Python objects and the library's inputs and outputs, for every
//! robot: numpy arrays of readings to plans and measurements (through the robot's own
//! conversions, [`Robot::plan_from_rows`] and [`Robot::measurements_from_rows`]),
//! error dicts and identify results to [`Errors`], and the commands' JSON documents to
//! dicts whose numeric arrays are numpy arrays. Nothing here computes.

use std::path::PathBuf;

use armcal::io::{TargetList, MAX_ANGLE_DEG, MAX_COORDINATE};
use armcal::model::calibration_model::JointKind;
use armcal::model::robot::{Errors, Robot};
use armcal::{Measurements, Plan};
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
    table_named(obj, what, columns, None)
}

/// The column names of a table with `.columns` (a pandas DataFrame), `None` for a plain
/// array.
fn column_names(obj: &Bound<'_, PyAny>) -> PyResult<Option<Vec<String>>> {
    if obj.cast::<PyArrayDyn<f64>>().is_ok() || !obj.hasattr("columns")? || obj.hasattr("dtype")? {
        return Ok(None);
    }
    let cols = obj.getattr("columns")?;
    let mut names = Vec::new();
    for c in cols.try_iter()? {
        names.push(c?.str()?.to_string());
    }
    Ok(Some(names))
}

/// [`table`], reading a table with `.columns` by its column names: each of `columns`
/// (or its alias, a URDF joint name for `q1..qn`) must be there once, and no other. A
/// plain array is read by position.
pub fn table_named(
    obj: &Bound<'_, PyAny>,
    what: &str,
    columns: &[String],
    aliases: Option<&[String]>,
) -> PyResult<Table> {
    let Some(names) = column_names(obj)? else {
        return table_positional(obj, what, columns);
    };
    let alias = |k: usize| aliases.and_then(|a| a.get(k)).cloned();
    let expected = || {
        let mut e = columns.join(", ");
        if let Some(a) = aliases.filter(|a| !a.is_empty()) {
            e.push_str(&format!(" (or the joint names {})", a.join(", ")));
        }
        e
    };
    let mut order = Vec::with_capacity(columns.len());
    for (k, c) in columns.iter().enumerate() {
        let found: Vec<usize> = (0..names.len())
            .filter(|&i| names[i] == *c || alias(k).is_some_and(|a| names[i] == a))
            .collect();
        match found.as_slice() {
            [i] => order.push(*i),
            [] => {
                return Err(input(format!(
                    "{what}: the column `{c}` is missing; the table's columns are {}; expected {}",
                    names.join(", "),
                    expected()
                )))
            }
            _ => return Err(input(format!("{what}: the column `{c}` is given twice"))),
        }
    }
    if let Some(extra) = (0..names.len()).find(|i| !order.contains(i)) {
        return Err(input(format!(
            "{what}: unknown column `{}`; expected {}",
            names[extra],
            expected()
        )));
    }
    let all: Vec<String> = names.clone();
    let t = table_positional(obj, what, &all)?;
    let mut values = Vec::with_capacity(t.rows * columns.len());
    for r in 0..t.rows {
        for &i in &order {
            values.push(t.values[r * t.cols + i]);
        }
    }
    Ok(Table {
        values,
        rows: t.rows,
        cols: columns.len(),
    })
}

/// [`table_named`] for the poses of a compliant robot, whose `payload` column may be
/// absent (a DataFrame without it, an array one column short): every row then carries
/// the robot file's payload, as a CSV without the column does (docs/formats.md "Joint
/// compliance").
fn table_with_payload(
    robot: &Robot,
    obj: &Bound<'_, PyAny>,
    what: &str,
    columns: &[String],
    aliases: Option<&[String]>,
) -> PyResult<Table> {
    let Some((k, mass)) = robot.payload_column() else {
        return table_named(obj, what, columns, aliases);
    };
    let absent = match column_names(obj)? {
        Some(names) => !names.iter().any(|n| *n == columns[k]),
        None => float_array(obj, what)?.shape().get(1) == Some(&(columns.len() - 1)),
    };
    if !absent {
        return table_named(obj, what, columns, aliases);
    }
    let drop = |v: &[String]| -> Vec<String> {
        v.iter()
            .enumerate()
            .filter(|(i, _)| *i != k)
            .map(|(_, c)| c.clone())
            .collect()
    };
    let t = table_named(obj, what, &drop(columns), aliases.map(drop).as_deref())?;
    let mut values = Vec::with_capacity(t.rows * columns.len());
    for row in t.values.chunks_exact(t.cols.max(1)) {
        values.extend_from_slice(&row[..k]);
        values.push(mass);
        values.extend_from_slice(&row[k..]);
    }
    Ok(Table {
        values,
        rows: t.rows,
        cols: columns.len(),
    })
}

fn table_positional(obj: &Bound<'_, PyAny>, what: &str, columns: &[String]) -> PyResult<Table> {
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

/// Checks the plausibility rules of the CSV reader (docs/formats.md): |q| ≤ 3600° for
/// the revolute joints among the first `joints` columns, |v| ≤ 1e15 elsewhere.
fn plausible(robot: &Robot, t: &Table, what: &str, columns: &[String], joints: usize) -> PyResult<()> {
    for (i, &v) in t.values.iter().enumerate() {
        let (r, c) = (i / t.cols, i % t.cols);
        let angle = c < joints && robot.joint_kind(c) == JointKind::Revolute;
        let bad = if angle {
            (v.abs() > MAX_ANGLE_DEG).then(|| format!("{v}° is not a plausible joint angle (|q| ≤ {MAX_ANGLE_DEG}°)"))
        } else {
            (v.abs() > MAX_COORDINATE).then(|| format!("{v} is not a plausible coordinate (|v| ≤ {MAX_COORDINATE:e})"))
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

/// A plan from an (m, n) array of joint readings (degrees; the length unit for a
/// prismatic joint) or the path of a plan CSV, checked against the robot's limits, and
/// against its region when `measurable`.
pub fn plan(robot: &Robot, obj: &Bound<'_, PyAny>, what: &str, measurable: bool) -> PyResult<Plan> {
    if let Some(p) = path(obj) {
        return if measurable {
            armcal::io::read_robot_measurable_plan(&p, robot).py()
        } else {
            armcal::io::read_robot_plan(&p, robot).py()
        };
    }
    let header = robot.plan_header();
    let t = table_with_payload(robot, obj, what, &header, Some(&robot.joint_names()))?;
    plausible(robot, &t, what, &header, robot.n())?;
    let plan = robot
        .plan_from_rows(&t.values)
        .map_err(|e| input(format!("{what}: {e}")))?;
    if measurable {
        robot
            .check_measurable(&plan)
            .map_err(|e| input(format!("{what}: {e}")))?;
    }
    Ok(plan)
}

/// Measurements from an (m, n + d) array (the joint readings, then the observed
/// columns of [`Robot::observation_header`]), a pair `(q, y)` of an (m, n) and an
/// (m, d) array, or the path of a measurements CSV.
pub fn measurements(robot: &Robot, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Measurements> {
    if let Some(p) = path(obj) {
        return armcal::io::read_robot_measurements(&p, robot).py();
    }
    let n = robot.n();
    let full = robot.measurement_header();
    let d = full.len() - n;
    let values = match obj.cast::<PyTuple>() {
        Ok(pair) if pair.len() == 2 => {
            let q = table_with_payload(
                robot,
                &pair.get_item(0)?,
                &format!("{what}[0] (q)"),
                &full[..n],
                Some(&robot.joint_names()),
            )?;
            let y = table_named(
                &pair.get_item(1)?,
                &format!("{what}[1] (observations)"),
                &full[n..],
                None,
            )?;
            if q.rows != y.rows {
                return Err(input(format!(
                    "{what}: {} rows of joint angles but {} rows of positions",
                    q.rows, y.rows
                )));
            }
            let mut v = Vec::with_capacity(q.rows * (n + d));
            for (qr, yr) in q.values.chunks_exact(n).zip(y.values.chunks_exact(d)) {
                v.extend_from_slice(qr);
                v.extend_from_slice(yr);
            }
            Table {
                values: v,
                rows: q.rows,
                cols: n + d,
            }
        }
        _ => table_with_payload(robot, obj, what, &full, Some(&robot.joint_names()))?,
    };
    plausible(robot, &values, what, &full, n)?;
    robot
        .measurements_from_rows(&values.values)
        .map_err(|e| input(format!("{what}: {e}")))
}

/// A path from a `str` or `os.PathLike`, or `None` for another kind of object.
pub fn path(obj: &Bound<'_, PyAny>) -> Option<PathBuf> {
    obj.extract::<PathBuf>().ok()
}

/// A dict's value as a vector of `len` finite numbers named `key[1..]`.
fn field(d: &Bound<'_, PyDict>, key: &str, len: usize) -> PyResult<Option<Vec<f64>>> {
    match d.get_item(key)? {
        Some(v) if !v.is_none() => {
            let names: Vec<String> = (1..=len).map(|k| format!("{key}[{k}]")).collect();
            vector(&v, &format!("errors[\"{key}\"]"), &names).map(Some)
        }
        _ => Ok(None),
    }
}

/// The errors of a robot from (module docs):
/// - the path of an errors file (with its σ̂ and covariance);
/// - an `identify` result (its `parameters`, `sigma_hat` and `covariance`);
/// - a dict of reported parameters by name, `{"d_px_base": 0.1, …}` (degrees for
///   angles), or a planar arm's `{"dl": [...], "dq": [...] (degrees), "base": [x, y]}`.
pub fn errors(robot: &Robot, obj: &Bound<'_, PyAny>) -> PyResult<Errors> {
    if let Some(p) = path(obj) {
        return armcal::io::read_errors_file(&p, robot).py();
    }
    let d = obj.cast::<PyDict>().map_err(|_| {
        input("errors: give a dict {name: value} (degrees for angles; a planar arm's {\"dl\": [...], \"dq\": [...]}), an identify result, or the path of an errors file")
    })?;
    let names = robot.parameter_names();
    let mut values: Vec<(String, f64)> = Vec::new();
    let mut sigma_hat = None;
    let mut covariance: Option<(Vec<String>, armcal::nalgebra::DMatrix<f64>)> = None;
    if let Some(list) = d
        .get_item("parameters")?
        .filter(|_| d.contains("sigma_hat").unwrap_or(false))
    {
        // An identify result.
        let (v, sh, cov) = result_parts(&list, d, "errors")?;
        values = v;
        sigma_hat = sh;
        covariance = cov;
    } else if robot.planar().is_some() && (d.contains("dl")? || d.contains("dq")?) {
        for key in d.keys() {
            let k: String = key.str()?.to_string();
            if !matches!(k.as_str(), "dl" | "dq" | "base") {
                return Err(input(format!(
                    "errors: unknown key `{k}`; the keys are dl, dq (degrees) and base"
                )));
            }
        }
        let n = robot.n();
        let dl = field(d, "dl", n)?.ok_or_else(|| input("errors: the key `dl` is missing"))?;
        let dq = field(d, "dq", n)?.ok_or_else(|| input("errors: the key `dq` is missing"))?;
        values.extend(dl.iter().enumerate().map(|(k, &v)| (format!("dl{}", k + 1), v)));
        values.extend(dq.iter().enumerate().map(|(k, &v)| (format!("dq{}", k + 1), v)));
        if let Some(b) = field(d, "base", 2)? {
            if !names.iter().any(|n| n == "x0") {
                return Err(input(
                    "errors[\"base\"]: the arm identifies no base (base_offset = false)",
                ));
            }
            values.push(("x0".into(), b[0]));
            values.push(("y0".into(), b[1]));
        }
    } else {
        for (k, v) in d.iter() {
            let name: String = k.str()?.to_string();
            let v: f64 = v
                .extract()
                .map_err(|_| input(format!("errors[\"{name}\"]: not a number")))?;
            values.push((name, v));
        }
    }
    let cov = covariance.as_ref().map(|(n, c)| (n.as_slice(), c));
    let e = robot
        .errors_from_reported(&values, sigma_hat, cov)
        .map_err(|e| input(format!("errors: {e}")))?;
    robot
        .check_params(&e.params)
        .map_err(|e| input(format!("errors: {e}")))?;
    Ok(e)
}

/// An identify result's (name, estimate) pairs, σ̂ and covariance (in the order of the
/// pairs), from its `parameters` list and the dict `d` that holds it; `what` names the
/// argument in errors.
pub type ResultParts = (
    Vec<(String, f64)>,
    Option<f64>,
    Option<(Vec<String>, armcal::nalgebra::DMatrix<f64>)>,
);

/// Reads [`ResultParts`] of an identify result dict.
pub fn result_parts(list: &Bound<'_, PyAny>, d: &Bound<'_, PyDict>, what: &str) -> PyResult<ResultParts> {
    let list = list
        .cast::<PyList>()
        .map_err(|_| input(format!("{what}[\"parameters\"]: not a list")))?;
    let mut values = Vec::with_capacity(list.len());
    for item in list.iter() {
        let item = item
            .cast_into::<PyDict>()
            .map_err(|_| input(format!("{what}[\"parameters\"]: not a list of dicts")))?;
        let name: String = item
            .get_item("name")?
            .ok_or_else(|| input(format!("{what}[\"parameters\"]: an entry without `name`")))?
            .extract()?;
        let v: f64 = item
            .get_item("estimate")?
            .ok_or_else(|| input(format!("{what}[\"parameters\"]: `{name}` has no `estimate`")))?
            .extract()?;
        values.push((name, v));
    }
    let sigma_hat = d
        .get_item("sigma_hat")?
        .filter(|v| !v.is_none())
        .map(|v| v.extract())
        .transpose()?;
    let covariance = match d.get_item("covariance")?.filter(|v| !v.is_none()) {
        Some(c) => {
            let order: Vec<String> = values.iter().map(|(n, _)| n.clone()).collect();
            let t = table(&c, &format!("{what}[\"covariance\"]"), &order)?;
            Some((
                order,
                armcal::nalgebra::DMatrix::from_row_slice(t.rows, t.cols, &t.values),
            ))
        }
        None => None,
    };
    Ok((values, sigma_hat, covariance))
}

/// Targets from a (k, t) array of [`Robot::target_header`] columns, a (k, t + n) array
/// with seed postures (degrees), or the path of a targets CSV.
pub fn targets(robot: &Robot, obj: &Bound<'_, PyAny>) -> PyResult<TargetList> {
    if let Some(p) = path(obj) {
        return armcal::io::read_robot_targets(&p, robot).py();
    }
    let coords = robot.target_header();
    let mut with_seeds = coords.clone();
    with_seeds.extend(robot.plan_header());
    let width: usize = obj
        .py()
        .import("numpy")?
        .call_method1("shape", (obj,))
        .ok()
        .and_then(|s| s.extract::<Vec<usize>>().ok())
        .and_then(|s| s.get(1).copied())
        .unwrap_or(coords.len());
    let cols = if width == with_seeds.len() {
        &with_seeds[..]
    } else {
        &coords[..]
    };
    let t = table(obj, "targets", cols)?;
    // The CSV reader's bounds: the coordinates (and seeds) of a plausible target.
    plausible(robot, &t, "targets", cols, 0)?;
    let c = coords.len();
    let mut targets = Vec::with_capacity(t.rows);
    let mut seeds = Vec::new();
    for r in t.values.chunks_exact(t.cols) {
        targets.push(robot.observation_from_file(&r[..c]));
        if t.cols > c {
            seeds.push(robot.readings_to_model(&r[c..]));
        }
    }
    Ok(TargetList {
        targets,
        seeds: (t.cols > c).then_some(seeds),
    })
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

/// A matrix as a 2-D float64 numpy array.
pub fn matrix_to_py<'py>(py: Python<'py>, m: &armcal::nalgebra::DMatrix<f64>) -> Bound<'py, PyArray2<f64>> {
    let rows: Vec<Vec<f64>> = (0..m.nrows()).map(|i| m.row(i).iter().copied().collect()).collect();
    PyArray2::from_vec2(py, &rows).unwrap_or_else(|_| PyArray2::zeros(py, [m.nrows(), m.ncols()], false))
}

/// A Python object (dicts, lists, tuples, numpy arrays, numbers, strings, None) as
/// JSON: the inverse of [`to_py`], NaN as null as the CLI writes it.
pub fn to_json_value(obj: &Bound<'_, PyAny>) -> PyResult<Value> {
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if let Ok(b) = obj.cast::<pyo3::types::PyBool>() {
        return Ok(Value::Bool(b.is_true()));
    }
    if let Ok(i) = obj.cast::<pyo3::types::PyInt>() {
        if let Ok(v) = i.extract::<i64>() {
            return Ok(Value::from(v));
        }
        return Ok(Value::from(i.extract::<u64>()?));
    }
    if let Ok(f) = obj.cast::<pyo3::types::PyFloat>() {
        return Ok(serde_json::Number::from_f64(f.value()).map_or(Value::Null, Value::Number));
    }
    if let Ok(s) = obj.cast::<pyo3::types::PyString>() {
        return Ok(Value::String(s.to_string()));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut map = serde_json::Map::new();
        for (k, v) in d.iter() {
            map.insert(k.str()?.to_string(), to_json_value(&v)?);
        }
        return Ok(Value::Object(map));
    }
    if obj.hasattr("tolist")? {
        return to_json_value(&obj.call_method0("tolist")?);
    }
    if let Ok(items) = obj.try_iter() {
        let mut out = Vec::new();
        for item in items {
            out.push(to_json_value(&item?)?);
        }
        return Ok(Value::Array(out));
    }
    Err(input(format!(
        "to_json: a {} is not part of a result",
        obj.get_type().name()?
    )))
}
