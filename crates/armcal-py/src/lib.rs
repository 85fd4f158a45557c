//! `import armcal`: the Python package of armcal.
//!
//! The bindings only convert and call: every function turns its numpy arrays and
//! keywords into the library's inputs, calls one function of [`armcal::commands`], and
//! returns its JSON document as a dict (numeric arrays as numpy arrays). So Python and
//! the CLI's `--json` give the same numbers to the last bit. The keywords are the CLI's
//! flags, with the CLI's defaults; angles are in degrees and lengths in the robot
//! file's unit, as everywhere.

use std::path::PathBuf;

use armcal::commands::{
    CompensateRequest, EvaluateRequest, IdentifyRequest, PlanRequest, SimulateRequest, SynthRequest,
};
use armcal::design::{DesignHooks, DesignOptions, PlanMethod};
use armcal::estimate::robust::RobustLoss;
use armcal::information::criterion::Criterion;
use armcal::model::robot::LengthUnit;
use armcal::Method;
use numpy::PyArray2;
use pyo3::prelude::*;

mod arm;
mod convert;
mod errors;
mod results;
mod run;

use arm::PyArm;
use errors::{input, InputError, IntoPy, UnusableResultError};

/// Writes the files of a call together, atomically, once its result is known; none may
/// be the robot's files or an input given as a path ([`armcal::io::Outputs`]).
fn commit(robot: &armcal::Robot, inputs: &[Option<&Bound<'_, PyAny>>], files: Vec<(PathBuf, Vec<u8>)>) -> PyResult<()> {
    if files.is_empty() {
        return Ok(());
    }
    let mut out = armcal::io::Outputs::new();
    out.inputs(robot.files());
    for p in inputs.iter().flatten().filter_map(|o| convert::path(o)) {
        out.input(&p);
    }
    for (p, b) in files {
        out.add(&p, b);
    }
    out.commit().py()
}

/// A picture that cannot be drawn: the result it shows is not usable.
fn drawing(e: armcal::render::plot::PlotError) -> PyErr {
    UnusableResultError::new_err(e.to_string())
}

fn plan_method(s: &str) -> PyResult<PlanMethod> {
    Ok(match s.to_ascii_lowercase().replace('_', "-").as_str() {
        "auto" => PlanMethod::Auto,
        "fourier" => PlanMethod::Fourier,
        "two-level" => PlanMethod::TwoLevel,
        "optimize" => PlanMethod::Optimize,
        "random" => PlanMethod::Random,
        _ => {
            return Err(input(format!(
                "method: `{s}` is not one of auto, fourier, two-level, optimize, random"
            )))
        }
    })
}

fn criterion(s: &str) -> PyResult<Criterion> {
    Ok(match s.to_ascii_lowercase().as_str() {
        "d" => Criterion::D,
        "a" => Criterion::A,
        "e" => Criterion::E,
        "g" => Criterion::G,
        "test" => Criterion::Test,
        _ => return Err(input(format!("criterion: `{s}` is not one of d, a, e, g, test"))),
    })
}

fn estimator(s: &str) -> PyResult<Method> {
    Ok(match s.to_ascii_lowercase().as_str() {
        "exact" => Method::Exact,
        "iterative" => Method::Iterative,
        _ => return Err(input(format!("method: `{s}` is not one of exact, iterative"))),
    })
}

fn robust_loss(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<RobustLoss>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    if let Ok(b) = obj.extract::<bool>() {
        return Ok(b.then_some(RobustLoss::Huber));
    }
    match obj.extract::<String>()?.to_ascii_lowercase().as_str() {
        "huber" => Ok(Some(RobustLoss::Huber)),
        "tukey" => Ok(Some(RobustLoss::Tukey)),
        s => Err(input(format!(
            "robust: `{s}` is not one of huber, tukey (or True for huber)"
        ))),
    }
}

/// A whole-number keyword (m, points, starts, trials, seed): a Python int or a numpy
/// integer; `None` is the keyword's default. Anything else (a float, a string, a bool)
/// is an InputError that names the keyword, as the CLI names the flag.
fn whole(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<i128>> {
    let Some(o) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let shown = || o.repr().map_or_else(|_| "?".to_string(), |r| r.to_string());
    if o.is_instance_of::<pyo3::types::PyBool>() || o.is_instance_of::<pyo3::types::PyFloat>() {
        return Err(input(format!("{name} = {}: give a whole number (an int)", shown())));
    }
    o.extract::<i128>()
        .map(Some)
        .map_err(|_| input(format!("{name} = {}: give a whole number (an int)", shown())))
}

/// A count keyword (m, points, starts, trials): a whole number ≥ 1 ([`whole`]), or
/// `None` when it is not given.
fn count(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<usize>> {
    match whole(obj, name)? {
        None => Ok(None),
        Some(v) => usize::try_from(v)
            .ok()
            .filter(|&c| c >= 1)
            .map(Some)
            .ok_or_else(|| input(format!("{name} = {v} is out of range: give a whole number ≥ 1"))),
    }
}

/// The seed keyword: a whole number from 0 to 2⁶⁴ − 1 ([`whole`]), or `default`.
fn seed_of(obj: Option<&Bound<'_, PyAny>>, default: u64) -> PyResult<u64> {
    match whole(obj, "seed")? {
        None => Ok(default),
        Some(v) => u64::try_from(v).map_err(|_| {
            input(format!(
                "seed = {v} is out of range: give a whole number from 0 to {}",
                u64::MAX
            ))
        }),
    }
}

/// An optional array-like keyword (`None` is absent).
fn given<'a, 'py>(obj: Option<&'a Bound<'py, PyAny>>) -> Option<&'a Bound<'py, PyAny>> {
    obj.filter(|o| !o.is_none())
}

/// Designs a calibration plan of `m` poses within the joint limits and the region
/// (`armcal plan`), for any arm. Returns the `plan --json` dict; `poses` is an (m, n)
/// array of readings in degrees. `target_dl_std` (length unit) or `target_dtheta_std`
/// (degrees) instead of `m` chooses the smallest m that reaches the accuracy;
/// `candidates` (an array or a plan CSV path) selects the poses from a pool;
/// `payloads` (kg, e.g. `[0, 10, 20]`) lets the design choose each pose's payload (an
/// arm with compliant joints). Raises
/// UnusableResultError for a plan that cannot identify every parameter. Releases the
/// GIL; Ctrl-C interrupts it.
#[pyfunction]
#[pyo3(signature = (arm, m=None, *, points=None, method="auto", criterion="d", seed=None, starts=None,
                    target_dl_std=None, target_dtheta_std=None, sigma=None, test_poses=None,
                    certificate=true, svg=None, output=None, candidates=None, payloads=None, progress=None))]
fn plan<'py>(
    py: Python<'py>,
    arm: &PyArm,
    m: Option<&Bound<'py, PyAny>>,
    points: Option<&Bound<'py, PyAny>>,
    method: &str,
    criterion: &str,
    seed: Option<&Bound<'py, PyAny>>,
    starts: Option<&Bound<'py, PyAny>>,
    target_dl_std: Option<f64>,
    target_dtheta_std: Option<f64>,
    sigma: Option<f64>,
    test_poses: Option<&Bound<'py, PyAny>>,
    certificate: bool,
    svg: Option<PathBuf>,
    output: Option<PathBuf>,
    candidates: Option<&Bound<'py, PyAny>>,
    payloads: Option<Vec<f64>>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let robot = &arm.robot;
    let points = match (count(m, "m")?, count(points, "points")?) {
        (Some(x), Some(y)) if x != y => return Err(input(format!("m = {x} and points = {y}: give one of them"))),
        (x, y) => x.or(y),
    };
    let request = PlanRequest {
        points,
        options: DesignOptions {
            method: plan_method(method)?,
            criterion: self::criterion(criterion)?,
            seed: seed_of(seed, 1)?,
            starts: count(starts, "starts")?.unwrap_or(DesignOptions::default().starts),
            certify: certificate,
            ..DesignOptions::default()
        },
        target_dl_std,
        target_dtheta_std_deg: target_dtheta_std,
        sigma,
        test_poses: given(test_poses)
            .map(|t| convert::plan(robot, t, "test_poses", false))
            .transpose()?,
        candidates: given(candidates)
            .map(|t| convert::plan(robot, t, "candidates", false))
            .transpose()?,
        payloads,
    };
    let outcome = run::with_progress(py, progress, |cancel, done| {
        // The design's work, in thousandths (the fractions may arrive out of order from
        // worker threads: the largest is kept).
        done.total.store(1000, std::sync::atomic::Ordering::Relaxed);
        let report = |f: f64| {
            done.done.fetch_max(
                (f.clamp(0.0, 1.0) * 1000.0) as u64,
                std::sync::atomic::Ordering::Relaxed,
            );
        };
        let store = armcal::commands::FileStore::user();
        let hooks = DesignHooks {
            cancel: Some(cancel),
            progress: Some(&report),
            store: store.as_ref().map(|s| s as &dyn armcal::design::ReferenceStore),
        };
        armcal::commands::plan(robot, &request, &hooks)
    })?
    .py()?;
    let mut files = Vec::new();
    if let Some(p) = svg {
        files.push((p, outcome.svg().map_err(drawing)?.into_bytes()));
    }
    if let Some(p) = output {
        files.push((
            p,
            armcal::io::robot_plan_csv(&outcome.robot, &outcome.plan).into_bytes(),
        ));
    }
    commit(robot, &[test_poses, candidates], files)?;
    convert::to_py(py, &outcome.to_json())
}

/// Scores a plan (`armcal evaluate`): the information matrix, the criteria, the
/// predicted accuracy at `sigma` (length unit) and identifiability. `poses` is an
/// (m, n) array of degrees or the path of a plan CSV; `candidates` and `seed` give the
/// reference of the D-efficiency, as for `plan`. Returns the `evaluate --json` dict; a
/// plan that cannot be identified gives `identifiable: False` and its `reason` rather
/// than an exception.
#[pyfunction]
#[pyo3(signature = (arm, poses, *, sigma=None, test_poses=None, svg=None, map=None, candidates=None, seed=None))]
fn evaluate<'py>(
    py: Python<'py>,
    arm: &PyArm,
    poses: &Bound<'py, PyAny>,
    sigma: Option<f64>,
    test_poses: Option<&Bound<'py, PyAny>>,
    svg: Option<PathBuf>,
    map: Option<PathBuf>,
    candidates: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let robot = &arm.robot;
    let plan = convert::plan(robot, poses, "poses", true)?;
    let request = EvaluateRequest {
        sigma,
        test_poses: given(test_poses)
            .map(|t| convert::plan(robot, t, "test_poses", false))
            .transpose()?,
        candidates: given(candidates)
            .map(|t| convert::plan(robot, t, "candidates", false))
            .transpose()?,
        seed: seed_of(seed, 1)?,
        map: map.is_some(),
    };
    let store = armcal::commands::FileStore::user();
    let o = run::interruptible(py, |cancel| {
        armcal::commands::evaluate_stored(
            robot,
            &plan,
            &request,
            cancel,
            store.as_ref().map(|s| s as &dyn armcal::design::ReferenceStore),
        )
    })?
    .py()?;
    let mut files = Vec::new();
    if o.verdict.is_none() {
        if let Some(p) = svg {
            files.push((p, o.svg().map_err(drawing)?.into_bytes()));
        }
        if let Some(p) = map {
            let map = py.detach(|| o.accuracy_map());
            let svg = map.ok_or(armcal::error::DataError::NoSigma).py()?.map_err(drawing)?;
            files.push((p, svg.into_bytes()));
        }
    }
    commit(robot, &[Some(poses), test_poses, candidates], files)?;
    convert::to_py(py, &o.to_json())
}

/// Measures a plan on a virtual arm with the true `errors` (`armcal synth`): an
/// identify result, a dict of parameters by name (degrees for angles; a planar arm
/// also takes `{"dl", "dq" (degrees), "base"}`) or the path of an errors file. Returns
/// the measurements as an (m, n + d) array: the readings (degrees), then the observed
/// columns (x, y of a planar arm). `sigma` (length unit) 0 gives noise-free
/// measurements.
#[pyfunction]
#[pyo3(signature = (arm, poses, errors, *, sigma=None, seed=None, output=None))]
fn synth<'py>(
    py: Python<'py>,
    arm: &PyArm,
    poses: &Bound<'py, PyAny>,
    errors: &Bound<'py, PyAny>,
    sigma: Option<f64>,
    seed: Option<&Bound<'py, PyAny>>,
    output: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let robot = &arm.robot;
    let plan = convert::plan(robot, poses, "poses", true)?;
    let truth = convert::errors(robot, errors)?;
    let request = SynthRequest {
        sigma,
        seed: seed_of(seed, 1)?,
    };
    let o = py
        .detach(|| armcal::commands::synth(robot, &plan, &truth, &request))
        .py()?;
    if let Some(p) = output {
        commit(robot, &[Some(poses), Some(errors)], vec![(p, o.csv().into_bytes())])?;
    }
    Ok(PyArray2::from_vec2(py, &o.rows())
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?
        .into_any())
}

/// Identifies the geometric errors from measurements (`armcal identify`). `data` is an
/// (m, n + d) array (the readings in degrees, then the observed columns), a pair
/// `(q, y)`, or the path of a measurements CSV. `method` is "exact" (a planar arm's
/// default) or "iterative" (every other arm's); `robust` "huber", "tukey" or True;
/// `validate` held-out measurements in the same forms. Returns the `identify --json`
/// dict. Raises UnusableResultError when the data do not identify every parameter or
/// the estimate is not usable.
#[pyfunction]
#[pyo3(signature = (arm, data, *, method=None, robust=None, validate=None, output=None, report=None, urdf_out=None, urdf_unit="mm", progress=None))]
fn identify<'py>(
    py: Python<'py>,
    arm: &PyArm,
    data: &Bound<'py, PyAny>,
    method: Option<&str>,
    robust: Option<&Bound<'py, PyAny>>,
    validate: Option<&Bound<'py, PyAny>>,
    output: Option<PathBuf>,
    report: Option<PathBuf>,
    urdf_out: Option<PathBuf>,
    urdf_unit: &str,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let robot = &arm.robot;
    let unit = match urdf_unit {
        "mm" => LengthUnit::Mm,
        "m" => LengthUnit::M,
        u => return Err(input(format!("urdf_unit: `{u}` is not one of mm, m"))),
    };
    let data_arg = data;
    let data = convert::measurements(robot, data, "data")?;
    let request = IdentifyRequest {
        method: method.map(estimator).transpose()?,
        robust: robust_loss(robust)?,
        validate: given(validate)
            .map(|v| convert::measurements(robot, v, "validate"))
            .transpose()?,
        ..IdentifyRequest::default()
    };
    // The GIL is released for every robot and every size: releasing it is cheap beside
    // the fit, and a spatial fit or a large data set takes milliseconds and more.
    let o = run::with_progress(py, progress, |cancel, done| {
        let stages = armcal::commands::IDENTIFY_STAGES as u64;
        done.total.store(stages, std::sync::atomic::Ordering::Relaxed);
        let report = |k: usize, _: usize| done.done.store(k as u64, std::sync::atomic::Ordering::Relaxed);
        armcal::commands::identify_observed(robot, &data, &request, cancel, &report)
    })?
    .py()?;
    let mut files = Vec::new();
    if let Some(p) = report {
        files.push((
            p,
            o.report_html("measurements from Python").map_err(drawing)?.into_bytes(),
        ));
    }
    if let Some(p) = output {
        files.push((p, o.errors_toml(None).into_bytes()));
    }
    if let Some(p) = urdf_out {
        files.push((p, o.urdf(unit).py()?.into_bytes()));
    }
    commit(robot, &[Some(data_arg), validate], files)?;
    convert::to_py(py, &o.to_json())
}

/// Monte Carlo (`armcal simulate`): the spread of the identified errors over `trials`
/// noisy repetitions of the plan, against the predicted covariance. `poses` is an
/// (m, n) array of degrees or a plan CSV path; `errors` the true errors, as for
/// `synth`; `sigma` the noise on each measured coordinate (length unit). Trial t uses
/// stream t of `seed`, whatever the thread count. Returns the `simulate --json` dict.
/// Releases the GIL; Ctrl-C interrupts it.
#[pyfunction]
#[pyo3(signature = (arm, poses, errors, *, sigma=None, trials=None, seed=None, method=None, progress=None))]
fn simulate<'py>(
    py: Python<'py>,
    arm: &PyArm,
    poses: &Bound<'py, PyAny>,
    errors: &Bound<'py, PyAny>,
    sigma: Option<f64>,
    trials: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
    method: Option<&str>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let robot = &arm.robot;
    let plan = convert::plan(robot, poses, "poses", false)?;
    let truth = convert::errors(robot, errors)?;
    let request = SimulateRequest {
        sigma,
        trials: count(trials, "trials")?.unwrap_or(SimulateRequest::default().trials),
        seed: seed_of(seed, SimulateRequest::default().seed)?,
        method: method.map(estimator).transpose()?,
        ..SimulateRequest::default()
    };
    request.validate(robot).py()?;
    let o = run::with_progress(py, progress, |cancel, done| {
        done.total
            .store(request.trials as u64, std::sync::atomic::Ordering::Relaxed);
        let report = |k: usize| {
            done.done.fetch_add(k as u64, std::sync::atomic::Ordering::Relaxed);
        };
        armcal::commands::simulate(robot, &plan, &truth, &request, &report, cancel)
    })?
    .py()?;
    convert::to_py(py, &o.to_json())
}

/// Joint commands that put the real (identified) arm on targets (`armcal compensate`).
/// `errors` is an identify result, a dict, or the path of an errors file (whose
/// covariance gives each command's predicted accuracy); `targets` a (k, t) array of the
/// target columns (x, y of a planar arm; x, y, z, or x, y, z, roll, pitch, yaw), or
/// (k, t + n) with seed postures in degrees, or the path of a targets CSV. Returns the
/// `compensate --json` dict, with `q` the (k, n) commands in degrees (NaN rows for an
/// unreachable target). Raises UnusableResultError when a target cannot be reached;
/// its `result` attribute holds the dict.
#[pyfunction]
#[pyo3(signature = (arm, errors, targets, *, tolerance=None, output=None))]
fn compensate<'py>(
    py: Python<'py>,
    arm: &PyArm,
    errors: &Bound<'py, PyAny>,
    targets: &Bound<'py, PyAny>,
    tolerance: Option<f64>,
    output: Option<PathBuf>,
) -> PyResult<Bound<'py, PyAny>> {
    let robot = &arm.robot;
    let errors_arg = errors;
    let errors = convert::errors(robot, errors)?;
    let request = CompensateRequest {
        targets: convert::targets(robot, targets)?,
        tolerance,
    };
    let o = py
        .detach(|| armcal::commands::compensate(robot, &errors, &request))
        .py()?;
    let result = convert::to_py(py, &o.to_json())?;
    match o.csv() {
        Some(csv) => {
            if let Some(p) = output {
                commit(robot, &[Some(errors_arg), Some(targets)], vec![(p, csv.into_bytes())])?;
            }
            Ok(result)
        }
        None => {
            let rows = o.unreachable_rows();
            let err = UnusableResultError::new_err(format!(
                "{} of {} targets unreachable: {}",
                o.unreachable(),
                o.commands.len(),
                rows.join("; ")
            ));
            err.value(py).setattr("result", result)?;
            Err(err)
        }
    }
}

/// armcal: design of experiments and calibration for robot arms.
///
/// Optimal, certified calibration plans; exact identification; Monte Carlo; joint
/// compensation. Angles are in degrees, lengths in the robot file's unit. Results are
/// dicts with the keys of the CLI's `--json` documents, numeric arrays as numpy arrays.
#[pymodule(name = "armcal")]
fn armcal_module(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<PyArm>()?;
    m.add("InputError", m.py().get_type::<InputError>())?;
    m.add("UnusableResultError", m.py().get_type::<UnusableResultError>())?;
    // Only compensate's carries a result; every other one has `result` None.
    m.py()
        .get_type::<UnusableResultError>()
        .setattr("result", m.py().None())?;
    m.add_function(wrap_pyfunction!(plan, m)?)?;
    m.add_function(wrap_pyfunction!(evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(synth, m)?)?;
    m.add_function(wrap_pyfunction!(identify, m)?)?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(compensate, m)?)?;
    m.add_function(wrap_pyfunction!(results::information, m)?)?;
    m.add_function(wrap_pyfunction!(results::estimable, m)?)?;
    m.add_function(wrap_pyfunction!(results::to_json, m)?)?;
    m.add_function(wrap_pyfunction!(results::save_errors, m)?)?;
    m.add_function(wrap_pyfunction!(results::load_errors, m)?)?;
    m.add_function(wrap_pyfunction!(arm::_restore_arm, m)?)?;
    Ok(())
}
