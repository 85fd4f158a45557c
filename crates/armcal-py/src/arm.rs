//! `armcal.Arm`: a validated arm, from a robot file or from keywords.

use std::path::PathBuf;

use armcal::{PlanarArmSpec, Region};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::vector;
use armcal::model::calibration_model::JointKind;
use armcal::model::robot::Robot;

use crate::errors::{input, IntoPy};

/// A robot arm: a planar n-link arm (the paper's model (1)) or a spatial serial arm
/// from URDF, one type for both (`arm.model` says which).
///
/// Build it from a robot file with `Arm.from_toml(path)` (planar, or a URDF chain with
/// `urdf`: planar when its joints turn about parallel axes, else spatial), or a planar
/// arm with keywords: `Arm(lengths=[260, 180, 120, 100], joint_min=None,
/// joint_max=None, base_offset=False, sigma=0.1, name=None, region=None)`, where
/// `region` is `{"x": [xmin, xmax], "y": [ymin, ymax]}`. Every function takes any arm.
#[pyclass(name = "Arm", module = "armcal", frozen)]
pub struct PyArm {
    /// The robot.
    pub robot: Robot,
    /// How it was made, for pickling: the robot file's absolute path, or the keywords.
    pub origin: Origin,
}

/// How an `Arm` was made (what `pickle` keeps).
pub enum Origin {
    /// `Arm.from_toml(path)`, the path made absolute.
    File(PathBuf),
    /// `Arm(**keywords)`.
    Keywords(Py<PyDict>),
}

#[pymethods]
impl PyArm {
    #[new]
    #[pyo3(signature = (*, lengths, joint_min=None, joint_max=None, base_offset=false, sigma=None, name=None, region=None))]
    fn new(
        lengths: &Bound<'_, PyAny>,
        joint_min: Option<&Bound<'_, PyAny>>,
        joint_max: Option<&Bound<'_, PyAny>>,
        base_offset: bool,
        sigma: Option<f64>,
        name: Option<String>,
        region: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let py = lengths.py();
        let keywords = PyDict::new(py);
        keywords.set_item("lengths", lengths)?;
        keywords.set_item("joint_min", joint_min)?;
        keywords.set_item("joint_max", joint_max)?;
        keywords.set_item("base_offset", base_offset)?;
        keywords.set_item("sigma", sigma)?;
        keywords.set_item("name", name.clone())?;
        keywords.set_item("region", region)?;
        let n = lengths
            .len()
            .map_err(|_| input("lengths: give a list of link lengths"))?;
        let names = |f: &str| (1..=n).map(|k| format!("{f}[{k}]")).collect::<Vec<_>>();
        let lengths = vector(lengths, "lengths", &names("lengths"))?;
        let limits = |v: Option<&Bound<'_, PyAny>>, f: &str| -> PyResult<Option<Vec<f64>>> {
            match v {
                Some(v) if !v.is_none() => {
                    let deg = vector(v, f, &names(f))?;
                    Ok(Some(deg.iter().map(|d| d.to_radians()).collect()))
                }
                _ => Ok(None),
            }
        };
        let region = match region {
            Some(r) => {
                let axis = |a: &str| -> PyResult<[f64; 2]> {
                    let v = r
                        .get_item(a)?
                        .ok_or_else(|| input(format!("region: the key `{a}` is missing")))?;
                    let lo_hi = [format!("{a}_min"), format!("{a}_max")];
                    let v = vector(&v, &format!("region[\"{a}\"]"), &lo_hi)?;
                    Ok([v[0], v[1]])
                };
                Some(Region {
                    x: axis("x")?,
                    y: axis("y")?,
                })
            }
            None => None,
        };
        let spec = PlanarArmSpec {
            name,
            lengths,
            joint_min: limits(joint_min, "joint_min")?,
            joint_max: limits(joint_max, "joint_max")?,
            base_offset,
            sigma,
            region,
            noise: None,
            joint_map: None,
        };
        Ok(PyArm {
            robot: Robot::from_arm(armcal::PlanarArm::new(spec).py()?),
            origin: Origin::Keywords(keywords.unbind()),
        })
    }

    /// Reads a robot file (TOML, docs/formats.md): planar, or a URDF chain with `urdf`
    /// (planar when the chain is the planar arm of model (1), else spatial).
    #[staticmethod]
    fn from_toml(path: PathBuf) -> PyResult<Self> {
        let robot = armcal::io::read_robot_file(&path).py()?;
        let path = std::path::absolute(&path).unwrap_or(path);
        Ok(PyArm {
            robot,
            origin: Origin::File(path),
        })
    }

    /// Pickling (joblib, multiprocessing): an arm from a robot file is rebuilt from that
    /// file (read again where it is unpickled), an arm from keywords from its keywords.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let module = py.import("armcal")?;
        let state: Bound<'py, PyAny> = match &self.origin {
            Origin::File(p) => p.clone().into_pyobject(py)?.into_any(),
            Origin::Keywords(k) => k.bind(py).clone().into_any(),
        };
        Ok((module.getattr("_restore_arm")?, (state,))
            .into_pyobject(py)?
            .into_any())
    }

    /// What the device measures at the readings `q` ((k, n) degrees, or one pose of n)
    /// under `errors` (None: the nominal arm; any form `synth` takes): a (k, d) array of
    /// the observation columns (x, y; each marker's x, y, z; or x, y, z, roll, pitch,
    /// yaw in degrees), bit for bit what `synth(arm, q, errors, sigma=0)` measures.
    #[pyo3(signature = (q, errors=None))]
    fn fk<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        errors: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let (plan, errors) = self.pose_args(q, errors)?;
        let rows = armcal::commands::forward_kinematics(&self.robot, &plan, &errors).py()?;
        numpy::PyArray2::from_vec2(py, &rows).map_err(|e| input(e.to_string()))
    }

    /// The parameter Jacobian at the readings `q` under `errors` (as `fk`): a (k·d, p)
    /// array, pose i's d rows at rows i·d…, columns in `parameter_names` order, per unit
    /// of each parameter (per degree for an angle), so that fk(errors + δ) ≈ fk(errors)
    /// + J·δ. A pose's roll, pitch and yaw rows are in degrees (docs/formats.md).
    #[pyo3(signature = (q, errors=None))]
    fn jacobian<'py>(
        &self,
        py: Python<'py>,
        q: &Bound<'py, PyAny>,
        errors: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
        let (plan, errors) = self.pose_args(q, errors)?;
        let j = armcal::commands::reported_jacobian(&self.robot, &plan, &errors).py()?;
        Ok(crate::convert::matrix_to_py(py, &j))
    }

    /// "planar" or "spatial".
    #[getter]
    fn model(&self) -> &'static str {
        self.robot.kind()
    }

    /// "planar" or "spatial" (the same as `model`).
    #[getter]
    fn kind(&self) -> &'static str {
        self.robot.kind()
    }

    /// Number of links (joints) n.
    #[getter]
    fn n(&self) -> usize {
        self.robot.joint_count()
    }
    /// The robot's name, if the file gives one (a URDF robot's otherwise).
    #[getter]
    fn name(&self) -> Option<String> {
        self.robot
            .planar()
            .map_or(Some(self.robot.name().to_string()), |a| a.name().map(str::to_string))
    }
    /// A planar arm's nominal link lengths l_1..l_n (length unit); None for a spatial arm.
    #[getter]
    fn lengths(&self) -> Option<Vec<f64>> {
        self.robot.planar().map(|a| a.lengths().to_vec())
    }
    /// Lower joint limits (readings: degrees to 1e-9°, the length unit for a prismatic
    /// joint), or None when a planar arm's joints are unrestricted.
    #[getter]
    fn joint_min(&self) -> Option<Vec<f64>> {
        self.limits(|r| r.min)
    }
    /// Upper joint limits, as `joint_min`.
    #[getter]
    fn joint_max(&self) -> Option<Vec<f64>> {
        self.limits(|r| r.max)
    }
    /// Whether a planar arm identifies its base position (x0, y0) too.
    #[getter]
    fn base_offset(&self) -> bool {
        self.robot.planar().is_some_and(|a| a.base_offset())
    }
    /// The measurement sigma in force (length unit), or None.
    #[getter]
    fn sigma(&self) -> Option<f64> {
        self.robot.sigma()
    }
    /// The files' length unit ("mm" or "m"), or None when a planar robot file states none.
    #[getter]
    fn unit(&self) -> Option<&'static str> {
        self.robot.unit().map(|u| u.symbol())
    }
    /// The joints' names: the URDF's, else q1..qn.
    #[getter]
    fn joint_names(&self) -> Vec<String> {
        self.robot.joint_names()
    }
    /// The markers' nominal positions in the tip frame (length unit) of a spatial arm
    /// that measures points; None otherwise.
    #[getter]
    fn markers(&self) -> Option<Vec<[f64; 3]>> {
        match &self.robot.spatial()?.measure {
            armcal::model::spatial::arm::Measure::Position { markers } => {
                Some(markers.iter().map(|p| [p.x, p.y, p.z]).collect())
            }
            armcal::model::spatial::arm::Measure::Pose => None,
        }
    }
    /// The region {"x": [min, max], "y": [min, max]} a planar arm's device sees
    /// ({"x", "y", "z"} for a spatial arm), or None.
    #[getter]
    fn region<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let d = PyDict::new(py);
        match (
            self.robot.planar().and_then(|a| a.region().copied()),
            self.robot.spatial().and_then(|a| a.region),
        ) {
            (Some(r), _) => {
                d.set_item("x", r.x.to_vec())?;
                d.set_item("y", r.y.to_vec())?;
            }
            (None, Some(b)) => {
                d.set_item("x", b.x.to_vec())?;
                d.set_item("y", b.y.to_vec())?;
                d.set_item("z", b.z.to_vec())?;
            }
            (None, None) => return Ok(None),
        }
        Ok(Some(d))
    }
    /// The names of the parameters results report, in their order: a planar arm's
    /// dl1..dln, dq1..dqn (and x0, y0), a spatial arm's d_px_J … (all of them,
    /// identifiable or not).
    #[getter]
    fn parameter_names(&self) -> Vec<String> {
        self.robot.parameter_names()
    }
    /// The same as `parameter_names`.
    #[getter]
    fn parameters(&self) -> Vec<String> {
        self.robot.parameter_names()
    }

    fn __repr__(&self) -> String {
        let Some(a) = self.robot.planar().filter(|_| self.robot.urdf().is_none()) else {
            let (base, tip) = self.robot.urdf().map_or((String::new(), String::new()), |u| {
                (u.chain.chain.base_link.clone(), u.chain.chain.tip_link.clone())
            });
            return format!(
                "Arm.from_toml(...)  # {} {}, {} joints from {} to {}, urdf={}",
                self.robot.kind(),
                py_str(self.robot.name()),
                self.robot.joint_count(),
                py_str(&base),
                py_str(&tip),
                py_str(
                    &self
                        .robot
                        .urdf()
                        .map_or(String::new(), |u| u.file.display().to_string())
                )
            );
        };
        let list = |v: &[f64]| {
            let items: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
            format!("[{}]", items.join(", "))
        };
        let opt = |v: Option<Vec<f64>>| v.map_or("None".to_string(), |v| list(&v));
        let mut s = format!("Arm(lengths={}", list(a.lengths()));
        if let Some(name) = a.name() {
            s = format!("Arm(name={}, lengths={}", py_str(name), list(a.lengths()));
        }
        s.push_str(&format!(
            ", joint_min={}, joint_max={}, base_offset={}, sigma={}",
            opt(self.joint_min()),
            opt(self.joint_max()),
            if a.base_offset() { "True" } else { "False" },
            a.effective_sigma().map_or("None".into(), |s| format!("{s:?}"))
        ));
        if let Some(r) = a.region() {
            s.push_str(&format!(", region={{'x': {}, 'y': {}}}", list(&r.x), list(&r.y)));
        }
        if a.weighted_noise().is_some() {
            s.push_str(", noise=<[noise] table>");
        }
        s.push(')');
        s
    }
}

impl PyArm {
    /// The plan of readings `q` (one pose or k) and the errors of `fk` and `jacobian`.
    fn pose_args(
        &self,
        q: &Bound<'_, PyAny>,
        errors: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<(armcal::Plan, armcal::model::robot::Errors)> {
        let np = q.py().import("numpy")?;
        let arr = np.call_method1("asarray", (q,))?;
        let ndim: usize = arr.getattr("ndim")?.extract()?;
        let q = if ndim == 1 && column_less(q)? {
            np.call_method1("atleast_2d", (arr,))?
        } else {
            q.clone()
        };
        let plan = crate::convert::plan(&self.robot, &q, "q", false)?;
        let errors = match errors.filter(|e| !e.is_none()) {
            Some(e) => crate::convert::errors(&self.robot, e)?,
            None => armcal::model::robot::Errors::of(vec![0.0; self.robot.model().param_count()]),
        };
        Ok((plan, errors))
    }

    /// The joint limits in file units (degrees to 1e-9°; prismatic joints in the length
    /// unit), one per joint (a pose's payload is not a joint); None for a planar arm
    /// without limits.
    fn limits(&self, f: impl Fn(&armcal::JointRange) -> f64) -> Option<Vec<f64>> {
        let ranges = match self.robot.planar() {
            Some(a) if !a.has_limits() => return None,
            Some(a) => a.reading_limits(),
            None => self.robot.model().joints().to_vec(),
        };
        Some(
            ranges
                .iter()
                .take(self.robot.joint_count())
                .enumerate()
                .map(|(j, r)| match self.robot.joint_kind(j) {
                    JointKind::Revolute => degrees(&[f(r)])[0],
                    JointKind::Prismatic => f(r),
                })
                .collect(),
        )
    }
}

/// A Python string literal of `s`, in single quotes as Python's `repr` writes it.
fn py_str(s: &str) -> String {
    format!("'{}'", s.replace('\\', "\\\\").replace('\'', "\\'"))
}

/// Degrees of radian limits, rounded to 1e-9° so that 60° reads 60.0 and not
/// 59.99999999999999 after the round trip through radians.
fn degrees(v: &[f64]) -> Vec<f64> {
    v.iter().map(|r| (r.to_degrees() * 1e9).round() / 1e9).collect()
}

/// True for an object without `.columns` (a list or an array, not a DataFrame).
fn column_less(obj: &Bound<'_, PyAny>) -> PyResult<bool> {
    Ok(!obj.hasattr("columns")?)
}

/// Rebuilds a pickled `Arm` (`Arm.__reduce__`): from a robot file's path or from the
/// keywords of `Arm(...)`.
#[pyfunction]
pub fn _restore_arm(py: Python<'_>, state: &Bound<'_, PyAny>) -> PyResult<Py<PyArm>> {
    let arm = match state.cast::<PyDict>() {
        Ok(k) => {
            let cls = py.get_type::<PyArm>();
            return Ok(cls.call((), Some(k))?.cast_into::<PyArm>()?.unbind());
        }
        Err(_) => PyArm::from_toml(state.extract::<PathBuf>()?)?,
    };
    Py::new(py, arm)
}
