//! The functions of `import armcal` on a spatial arm (from URDF): each converts its
//! arrays and keywords, calls one function of `armcal::commands::spatial`, and returns
//! the JSON document of the matching command as a dict (arrays as numpy arrays).

use std::path::PathBuf;

use armcal::commands::spatial::{
    spatial_compensate, spatial_evaluate, spatial_identify, spatial_plan, spatial_simulate, spatial_synth,
    SpatialPlanMethod, SpatialPlanRequest,
};
use armcal::compensation::inverse_kinematics::IkOutcome;
use armcal::estimate::identification::IterativeOptions;
use armcal::information::criteria::Criterion;
use armcal::io::spatial_robot::{
    read_spatial_errors, read_spatial_measurements, read_spatial_plan, read_spatial_targets, spatial_errors_to_toml,
    spatial_measurement_rows, spatial_measurements_from_rows, spatial_measurements_header, spatial_measurements_to_csv,
    spatial_plan_from_rows, spatial_plan_header, spatial_plan_to_csv, spatial_targets_from_rows, SpatialRobot,
};
use armcal::model::calibration_model::{CalibrationModel, JointKind};
use armcal::model::plan::Plan;
use armcal::model::spatial::Measure;
use armcal::simulation::model_simulation::ModelSimulationOptions;
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{path, table, to_py};
use crate::errors::{input, IntoPy};
use crate::{commit, run};

fn array<'py>(py: Python<'py>, rows: &[Vec<f64>]) -> PyResult<Bound<'py, PyAny>> {
    Ok(PyArray2::from_vec2(py, rows)
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?
        .into_any())
}

/// A plan: an (m, n) array (degrees; prismatic joints in the length unit) or a CSV path.
pub fn plan_of(r: &SpatialRobot, obj: &Bound<'_, PyAny>, what: &str) -> PyResult<Plan> {
    if let Some(p) = path(obj) {
        return read_spatial_plan(&p, &r.arm).py();
    }
    let t = table(obj, what, &spatial_plan_header(r.arm.n()))?;
    spatial_plan_from_rows(&r.arm, &t.values).py()
}

/// Errors: a `{name: value}` dict (degrees for angles) or an errors-file path.
fn errors_of(r: &SpatialRobot, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    if let Some(p) = path(obj) {
        return read_spatial_errors(&p, &r.arm).py();
    }
    let dict = obj
        .cast::<PyDict>()
        .map_err(|_| input("errors: give a {name: value} dict of spatial error parameters, or an errors file"))?;
    let mut pairs = vec![];
    for (k, v) in dict.iter() {
        let name: String = k.extract().map_err(|_| input("errors: the keys are parameter names"))?;
        let value: f64 = v
            .extract()
            .map_err(|_| input(format!("errors[{name:?}]: not a number")))?;
        if !value.is_finite() {
            return Err(input(format!("errors[{name:?}] = {value} is not finite")));
        }
        pairs.push((name, value));
    }
    r.arm.params_from_names(&pairs).py()
}

fn method_name(method: &str) -> PyResult<bool> {
    match method.to_ascii_lowercase().as_str() {
        "auto" | "optimize" => Ok(false),
        "random" => Ok(true),
        _ => Err(input(format!(
            "method: `{method}` is not one of auto, optimize, random (spatial arms)"
        ))),
    }
}

/// `plan` on a spatial arm.
pub fn plan<'py>(
    py: Python<'py>,
    r: &SpatialRobot,
    m: usize,
    method: &str,
    criterion: &str,
    seed: u64,
    starts: usize,
    certificate: bool,
    candidates: Option<&Bound<'py, PyAny>>,
    test_poses: Option<&Bound<'py, PyAny>>,
    output: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let criterion = match criterion.to_ascii_lowercase().as_str() {
        "d" => Criterion::D,
        "a" => Criterion::A,
        "test" => Criterion::Test,
        c => {
            return Err(input(format!(
                "criterion: `{c}` is not one of d, a, test (spatial arms)"
            )))
        }
    };
    let random = method_name(method)?;
    let candidates = candidates.filter(|c| !c.is_none());
    if candidates.is_some() && criterion != Criterion::D {
        return Err(input(
            "criterion: a pool selection (candidates) is D-optimal; give criterion=\"d\"",
        ));
    }
    let method = match candidates {
        Some(c) => SpatialPlanMethod::Candidates(plan_of(r, c, "candidates")?),
        None if random => SpatialPlanMethod::Random,
        None => SpatialPlanMethod::Optimize,
    };
    let request = SpatialPlanRequest {
        m,
        method,
        criterion,
        starts,
        seed,
        certificate,
        test_poses: match test_poses.filter(|t| !t.is_none()) {
            Some(t) => Some(plan_of(r, t, "test_poses")?),
            None => None,
        },
    };
    let out = run::interruptible(py, |_| spatial_plan(r, &request))?.py()?;
    if let Some(p) = output {
        commit(vec![(p, spatial_plan_to_csv(&r.arm, &out.plan).into_bytes())])?;
    }
    to_py(py, &out.to_json(r))
}

/// `evaluate` on a spatial arm.
pub fn evaluate<'py>(
    py: Python<'py>,
    r: &SpatialRobot,
    poses: &Bound<'py, PyAny>,
    sigma: Option<f64>,
    test_poses: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let plan = plan_of(r, poses, "poses")?;
    let test = match test_poses.filter(|t| !t.is_none()) {
        Some(t) => Some(plan_of(r, t, "test_poses")?),
        None => None,
    };
    let doc = py
        .detach(|| spatial_evaluate(r, &plan, sigma.unwrap_or(r.sigma), test.as_ref(), 2011))
        .py()?;
    to_py(py, &serde_json::to_value(&doc).unwrap_or_default())
}

/// `synth` on a spatial arm: an (m, n + d) array in file units.
pub fn synth<'py>(
    py: Python<'py>,
    r: &SpatialRobot,
    poses: &Bound<'py, PyAny>,
    errors: &Bound<'py, PyAny>,
    sigma: Option<f64>,
    seed: u64,
    output: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let plan = plan_of(r, poses, "poses")?;
    let truth = errors_of(r, errors)?;
    let data = py
        .detach(|| spatial_synth(r, &plan, &truth, sigma.unwrap_or(r.sigma), seed))
        .py()?;
    if let Some(p) = output {
        commit(vec![(p, spatial_measurements_to_csv(&r.arm, &data).into_bytes())])?;
    }
    array(py, &spatial_measurement_rows(&r.arm, &data))
}

/// `identify` on a spatial arm.
pub fn identify<'py>(
    py: Python<'py>,
    r: &SpatialRobot,
    data: &Bound<'py, PyAny>,
    validate: Option<&Bound<'py, PyAny>>,
    output: Option<PathBuf>,
    urdf_out: Option<PathBuf>,
    report: Option<PathBuf>,
    robust: Option<armcal::estimate::robust::RobustLoss>,
) -> PyResult<Bound<'py, PyAny>> {
    let name = path(data).map_or("a numpy array".to_string(), |p| p.display().to_string());
    let measurements = |data: &Bound<'py, PyAny>, what: &str| match path(data) {
        Some(p) => read_spatial_measurements(&p, &r.arm).py(),
        None => {
            let t = table(data, what, &spatial_measurements_header(&r.arm))?;
            spatial_measurements_from_rows(&r.arm, &t.values).py()
        }
    };
    let data = measurements(data, "data")?;
    let held_out = match validate.filter(|v| !v.is_none()) {
        Some(v) => Some(measurements(v, "validate")?),
        None => None,
    };
    let mut out = py
        .detach(|| spatial_identify(r, &data, &IterativeOptions::default(), robust, 2011))
        .py()?;
    if let Some(h) = &held_out {
        out = out.with_validation(r, h).py()?;
    }
    let mut files = vec![];
    if let Some(p) = output {
        files.push((
            p,
            spatial_errors_to_toml(&r.arm, &out.params, Some("identified by armcal")).into_bytes(),
        ));
    }
    if let Some(p) = urdf_out {
        files.push((
            p,
            armcal::io::urdf_out::calibrated_urdf_text(r, &out.params)
                .py()?
                .into_bytes(),
        ));
    }
    if let Some(p) = report {
        let html = out
            .report_html(r, &data, &name)
            .map_err(|e| crate::errors::UnusableResultError::new_err(e.to_string()))?;
        files.push((p, html.into_bytes()));
    }
    commit(files)?;
    to_py(py, &serde_json::to_value(&out.document).unwrap_or_default())
}

/// `simulate` on a spatial arm.
pub fn simulate<'py>(
    py: Python<'py>,
    r: &SpatialRobot,
    poses: &Bound<'py, PyAny>,
    errors: &Bound<'py, PyAny>,
    sigma: Option<f64>,
    trials: usize,
    seed: u64,
) -> PyResult<Bound<'py, PyAny>> {
    let plan = plan_of(r, poses, "poses")?;
    let truth = errors_of(r, errors)?;
    let opts = ModelSimulationOptions {
        trials,
        seed,
        iterative: IterativeOptions::default(),
    };
    let doc = run::interruptible(py, |cancel| {
        spatial_simulate(r, &plan, &truth, sigma.unwrap_or(r.sigma), &opts, &|_| {}, cancel)
    })?
    .py()?;
    to_py(py, &serde_json::to_value(&doc).unwrap_or_default())
}

/// `compensate` on a spatial arm: a (k, n) array of joint commands.
pub fn compensate<'py>(
    py: Python<'py>,
    r: &SpatialRobot,
    errors: &Bound<'py, PyAny>,
    targets: &Bound<'py, PyAny>,
    tolerance: Option<f64>,
    output: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let params = errors_of(r, errors)?;
    let rows = match path(targets) {
        Some(p) => read_spatial_targets(&p, &r.arm).py()?,
        None => {
            let cols: &[&str] = if r.arm.measure == Measure::Pose {
                &["x", "y", "z", "roll", "pitch", "yaw"]
            } else {
                &["x", "y", "z"]
            };
            let cols: Vec<String> = cols.iter().map(|s| s.to_string()).collect();
            let t = table(targets, "targets", &cols)?;
            spatial_targets_from_rows(&r.arm, &t.values)
        }
    };
    let options = armcal::commands::spatial::SpatialCompensateOptions {
        tolerance,
        ..Default::default()
    };
    let outcomes = py.detach(|| spatial_compensate(r, &params, &rows, &options)).py()?;
    let mut unreached = (vec![], vec![]);
    let mut q = vec![];
    for (i, o) in outcomes.into_iter().enumerate() {
        match o {
            IkOutcome::Reached { q: c, .. } => q.push(c),
            IkOutcome::Unreached { residual, .. } => {
                unreached.0.push(i + 1);
                unreached.1.push(residual);
            }
        }
    }
    if !unreached.0.is_empty() {
        return Err(armcal::Error::Unreachable {
            rows: unreached.0,
            residuals: unreached.1,
        })
        .py();
    }
    let plan = Plan::from_rows(r.arm.n(), &q).py()?;
    if let Some(p) = output {
        commit(vec![(p, spatial_plan_to_csv(&r.arm, &plan).into_bytes())])?;
    }
    let shown: Vec<Vec<f64>> = plan
        .poses()
        .map(|c| {
            c.iter()
                .enumerate()
                .map(|(j, &v)| {
                    if r.arm.joint_kind(j) == JointKind::Revolute {
                        v.to_degrees()
                    } else {
                        v
                    }
                })
                .collect()
        })
        .collect();
    let dict = PyDict::new(py);
    dict.set_item("model", "spatial")?;
    dict.set_item("n", r.arm.n())?;
    dict.set_item("k", shown.len())?;
    dict.set_item("q", array(py, &shown)?)?;
    Ok(dict.into_any())
}
