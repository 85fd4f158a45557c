//! The research accessors of `import armcal` beside the commands: the information of a
//! plan, the estimable part of a known truth, and results to JSON and errors files and
//! back. Each converts and calls the library ([`armcal::commands`], [`armcal::io`]).

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::arm::PyArm;
use crate::convert;
use crate::errors::{input, IntoPy};

/// The information matrix of `poses` (an (m, n) array of readings in degrees, or a plan
/// CSV path) on the reported parameters at the nominal arm, whitened by its noise at
/// σ: a (p, p) array in `arm.parameter_names` order, per unit of each parameter (per
/// degree for an angle). Its inverse, where it exists, is the covariance of the
/// estimates (docs/theory.md §7). Computed by the library (`reported_information`).
#[pyfunction]
pub fn information<'py>(
    py: Python<'py>,
    arm: &PyArm,
    poses: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    let plan = convert::plan(&arm.robot, poses, "poses", false)?;
    let m = armcal::commands::reported_information(&arm.robot, &plan).py()?;
    Ok(convert::matrix_to_py(py, &m))
}

/// The estimable part of known true errors (any form `synth` takes): what a noise-free
/// `identify` estimates, {name: value} over `arm.parameter_names` (degrees for angles).
/// A parameter held at zero gives its effect to those that absorb it (the `fixed`
/// entries' coefficients) and is 0 itself (docs/theory.md §9), so an estimate can be
/// compared with the truth directly.
#[pyfunction]
pub fn estimable<'py>(py: Python<'py>, arm: &PyArm, truth: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
    let robot = &arm.robot;
    let e = convert::errors(robot, truth)?;
    let projected = armcal::commands::estimable(robot, &e.params, armcal::commands::IDENTIFIABILITY_SEED).py()?;
    let reported = robot.reported(&projected);
    let out = PyDict::new(py);
    for (p, v) in robot.parameters().iter().zip(reported) {
        out.set_item(&p.name, armcal::model::robot::Robot::shown(p.kind, v))?;
    }
    Ok(out)
}

/// The JSON text of a result, as the CLI's `--json` prints it (numpy arrays as lists,
/// NaN as null; degrees and the length unit as in the result): `json.loads(armcal.to_json(r))`
/// equals the CLI's document.
#[pyfunction]
pub fn to_json(result: &Bound<'_, PyAny>) -> PyResult<String> {
    let v = convert::to_json_value(result)?;
    serde_json::to_string_pretty(&v).map_err(|e| input(format!("to_json: {e}")))
}

/// The parts of an identify result `result` ([`convert::result_parts`]).
fn named_of_result(result: &Bound<'_, PyAny>) -> PyResult<convert::ResultParts> {
    let d = result
        .cast::<PyDict>()
        .map_err(|_| input("save_errors: give an identify result (a dict)"))?;
    let list = d
        .get_item("parameters")?
        .ok_or_else(|| input("save_errors: the result has no `parameters`: give an identify result"))?;
    convert::result_parts(&list, d, "result")
}

/// Writes an identify result as an errors file (the TOML of `identify -o`: σ̂, the
/// errors by name in the length unit and degrees, and the covariance), atomically. A planar result needs its `arm`
/// (its file holds the arm's own parameters); a spatial one is written from the result
/// alone. `path` may not be one of the arm's files.
#[pyfunction]
#[pyo3(signature = (result, path, *, arm=None))]
pub fn save_errors(result: &Bound<'_, PyAny>, path: PathBuf, arm: Option<&PyArm>) -> PyResult<()> {
    let planar = result
        .get_item("model")
        .ok()
        .and_then(|m| m.extract::<String>().ok())
        .is_some_and(|m| m == "planar");
    let comment = format!(
        "saved by armcal {} (Python) from an identify result",
        env!("CARGO_PKG_VERSION")
    );
    let text = match arm {
        Some(arm) => {
            let e = convert::errors(&arm.robot, result)?;
            armcal::io::errors_file_text(&arm.robot, &e, Some(&comment))
        }
        None if planar => {
            return Err(input(
                "save_errors: a planar result's errors file holds the arm's own parameters: give arm=",
            ))
        }
        None => {
            let (values, sigma_hat, cov) = named_of_result(result)?;
            armcal::io::named_errors_text(
                &values,
                sigma_hat,
                cov.as_ref().map(|(n, m)| (n.as_slice(), m)),
                Some(&comment),
            )
        }
    };
    let robot_files: Vec<&std::path::Path> = arm.map(|a| a.robot.files()).unwrap_or_default();
    let mut outputs = armcal::io::Outputs::new();
    outputs.inputs(robot_files.iter().copied());
    outputs.add(&path, text.into_bytes());
    outputs.commit().py()?;
    Ok(())
}

/// Reads an errors file into a dict that `errors=` takes everywhere (the length unit and
/// degrees), shaped like an identify result: `parameters` [{name, estimate}], `sigma_hat`, `covariance` (in the
/// order of `parameters`, when the file has one). A planar errors file (`dl`, `dq`)
/// needs its `arm`.
#[pyfunction]
#[pyo3(signature = (path, *, arm=None))]
pub fn load_errors<'py>(py: Python<'py>, path: PathBuf, arm: Option<&PyArm>) -> PyResult<Bound<'py, PyDict>> {
    let (values, sigma_hat, covariance) = match arm {
        Some(arm) => {
            let robot = &arm.robot;
            let e = armcal::io::read_errors_file(&path, robot).py()?;
            let params = robot.parameters();
            let shown = |k: usize, v: f64| armcal::model::robot::Robot::shown(params[k].kind, v);
            let values: Vec<(String, f64)> = robot
                .reported(&e.params)
                .iter()
                .enumerate()
                .map(|(k, &v)| (params[k].name.clone(), shown(k, v)))
                .collect();
            // A spatial arm reports its own parameters (T = I): its covariance is the
            // file's; a planar arm's is over its model's parameters and is left out.
            let covariance = e.covariance.as_ref().filter(|_| robot.planar().is_none()).map(|c| {
                let k = c.indices.len();
                let names: Vec<String> = c.indices.iter().map(|&i| params[i].name.clone()).collect();
                let m = armcal::nalgebra::DMatrix::from_fn(k, k, |i, j| {
                    shown(c.indices[i], shown(c.indices[j], c.matrix[(i, j)]))
                });
                (names, m)
            });
            (values, e.sigma_hat, covariance)
        }
        None => {
            let named = armcal::io::read_named_errors(&path).py()?;
            (named.values, named.sigma_hat, named.covariance)
        }
    };
    let value = |name: &str| values.iter().find(|(n, _)| n == name).map_or(0.0, |(_, v)| *v);
    // The covariance's names first (its rows), then any other non-zero value; the
    // covariance is kept only when it covers every value given.
    let mut order: Vec<String> = covariance.as_ref().map_or_else(Vec::new, |(n, _)| n.clone());
    let covered = order.len();
    for (n, v) in &values {
        if !order.contains(n) && (*v != 0.0 || covariance.is_none()) {
            order.push(n.clone());
        }
    }
    let out = PyDict::new(py);
    let list = PyList::empty(py);
    for name in &order {
        let item = PyDict::new(py);
        item.set_item("name", name)?;
        item.set_item("estimate", value(name))?;
        list.append(item)?;
    }
    out.set_item("parameters", list)?;
    out.set_item("sigma_hat", sigma_hat)?;
    match covariance.filter(|_| order.len() == covered) {
        Some((_, m)) => out.set_item("covariance", convert::matrix_to_py(py, &m))?,
        None => out.set_item("covariance", py.None())?,
    }
    Ok(out)
}
