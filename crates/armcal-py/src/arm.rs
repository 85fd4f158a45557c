//! `armcal.Arm`: a validated arm, from a robot file or from keywords.

use std::path::PathBuf;

use armcal::{ArmSpec, Region};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::vector;
use armcal::io::spatial_robot::SpatialRobot;
use armcal::model::calibration_model::{CalibrationModel, JointKind};

use crate::errors::{input, IntoPy};

/// A planar n-link arm: nominal link lengths (length unit), optional joint limits
/// (degrees), an optional base offset to identify, a default measurement sigma (length
/// unit), and the region the measuring device sees.
///
/// Build it from a robot file with `Arm.from_toml(path)`, or with keywords:
/// `Arm(lengths=[260, 180, 120, 100], joint_min=None, joint_max=None,
/// base_offset=False, sigma=0.1, name=None, region=None)`, where `region` is
/// `{"x": [xmin, xmax], "y": [ymin, ymax]}`.
///
/// A robot file with a `urdf` key gives a spatial serial arm (`arm.model == "spatial"`):
/// the same functions apply to it, with the spatial keys of docs/spatial.md.
#[pyclass(name = "Arm", module = "armcal", frozen)]
pub struct PyArm {
    pub kind: Kind,
    /// The URDF chain a planar arm was read from (its calibrated URDF is that file's).
    pub chain: Option<Box<SpatialRobot>>,
}

/// The two kinds of arm behind `armcal.Arm`.
pub enum Kind {
    /// A planar n-link arm.
    Planar(Box<armcal::Arm>),
    /// A spatial serial arm from URDF.
    Spatial(Box<SpatialRobot>),
}

impl PyArm {
    /// The planar arm, or an InputError for a spatial one.
    pub fn planar(&self) -> PyResult<&armcal::Arm> {
        match &self.kind {
            Kind::Planar(a) => Ok(a.as_ref()),
            Kind::Spatial(_) => Err(input("this applies to planar arms; the arm is spatial (from URDF)")),
        }
    }
    /// The spatial robot, if the arm is one.
    pub fn spatial(&self) -> Option<&SpatialRobot> {
        match &self.kind {
            Kind::Spatial(r) => Some(r),
            Kind::Planar(_) => None,
        }
    }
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
        let spec = ArmSpec {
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
            kind: Kind::Planar(Box::new(armcal::Arm::new(spec).py()?)),
            chain: None,
        })
    }

    /// Reads a robot file (TOML, docs/formats.md): planar, or a URDF chain with `urdf`
    /// (planar when the chain is the planar arm of model (1), else spatial).
    #[staticmethod]
    fn from_toml(path: PathBuf) -> PyResult<Self> {
        let text = armcal::io::read_text(&path).py()?;
        if armcal::io::spatial_robot::is_spatial(&text) {
            let robot = armcal::io::spatial_robot::parse_spatial_robot(&text, &path).py()?;
            return Ok(match robot.planar.clone() {
                Ok(arm) => PyArm {
                    kind: Kind::Planar(Box::new(arm)),
                    chain: Some(Box::new(robot)),
                },
                Err(_) => PyArm {
                    kind: Kind::Spatial(Box::new(robot)),
                    chain: None,
                },
            });
        }
        Ok(PyArm {
            kind: Kind::Planar(Box::new(armcal::io::parse_robot(&text, &path).py()?)),
            chain: None,
        })
    }

    /// "planar" or "spatial".
    #[getter]
    fn model(&self) -> &'static str {
        match self.kind {
            Kind::Planar(_) => "planar",
            Kind::Spatial(_) => "spatial",
        }
    }

    /// Number of links (joints) n.
    #[getter]
    fn n(&self) -> usize {
        match &self.kind {
            Kind::Planar(a) => a.n(),
            Kind::Spatial(r) => r.arm.n(),
        }
    }
    /// The name of the robot file, if any.
    #[getter]
    fn name(&self) -> Option<String> {
        match &self.kind {
            Kind::Planar(a) => a.name().map(str::to_string),
            Kind::Spatial(r) => Some(r.name.clone()),
        }
    }
    /// Nominal link lengths l_1..l_n (length unit).
    #[getter]
    fn lengths(&self) -> PyResult<Vec<f64>> {
        Ok(self.planar()?.lengths().to_vec())
    }
    /// Lower joint limits (degrees, to 1e-9°), or None when the joints are unrestricted.
    #[getter]
    fn joint_min(&self) -> Option<Vec<f64>> {
        match &self.kind {
            Kind::Planar(a) => a
                .has_limits()
                .then(|| degrees(&a.reading_limits().iter().map(|r| r.min).collect::<Vec<_>>())),
            Kind::Spatial(r) => Some(joint_values(r, |j| j.min)),
        }
    }
    /// Upper joint limits (degrees, to 1e-9°), or None when the joints are unrestricted.
    #[getter]
    fn joint_max(&self) -> Option<Vec<f64>> {
        match &self.kind {
            Kind::Planar(a) => a
                .has_limits()
                .then(|| degrees(&a.reading_limits().iter().map(|r| r.max).collect::<Vec<_>>())),
            Kind::Spatial(r) => Some(joint_values(r, |j| j.max)),
        }
    }
    /// Whether the base position (x0, y0) is identified too.
    #[getter]
    fn base_offset(&self) -> bool {
        self.planar().is_ok_and(|a| a.base_offset())
    }
    /// The measurement sigma in force (length unit), or None.
    #[getter]
    fn sigma(&self) -> Option<f64> {
        match &self.kind {
            Kind::Planar(a) => a.effective_sigma(),
            Kind::Spatial(r) => Some(r.sigma),
        }
    }
    /// The region {"x": [min, max], "y": [min, max]} the device sees, or None.
    #[getter]
    fn region<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Ok(a) = self.planar() else {
            return Ok(None);
        };
        match a.region() {
            Some(r) => {
                let d = PyDict::new(py);
                d.set_item("x", r.x.to_vec())?;
                d.set_item("y", r.y.to_vec())?;
                Ok(Some(d))
            }
            None => Ok(None),
        }
    }
    /// The names of the parameters, in the library's order (for a spatial arm all of
    /// them, identifiable or not).
    #[getter]
    fn parameters(&self) -> Vec<String> {
        match &self.kind {
            Kind::Planar(a) => a.param_names(),
            Kind::Spatial(r) => r.arm.layout().names(),
        }
    }

    fn __repr__(&self) -> String {
        let a = match &self.kind {
            Kind::Planar(a) => a,
            Kind::Spatial(r) => {
                return format!(
                    "Arm.from_toml(...)  # spatial {}, {} joints from {} to {}, urdf={}",
                    py_str(&r.name),
                    r.arm.n(),
                    py_str(&r.arm.chain.base_link),
                    py_str(&r.arm.chain.tip_link),
                    py_str(&r.urdf_path.display().to_string())
                )
            }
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

/// A Python string literal of `s`, in single quotes as Python's `repr` writes it.
fn py_str(s: &str) -> String {
    format!("'{}'", s.replace('\\', "\\\\").replace('\'', "\\'"))
}

/// Degrees of radian limits, rounded to 1e-9° so that 60° reads 60.0 and not
/// 59.99999999999999 after the round trip through radians.
fn degrees(v: &[f64]) -> Vec<f64> {
    v.iter().map(|r| (r.to_degrees() * 1e9).round() / 1e9).collect()
}

/// A spatial arm's joint limits in file units (degrees; prismatic joints in the length
/// unit).
fn joint_values(r: &SpatialRobot, f: impl Fn(&armcal::JointRange) -> f64) -> Vec<f64> {
    r.arm
        .joints()
        .iter()
        .enumerate()
        .map(|(j, range)| match r.arm.joint_kind(j) {
            JointKind::Revolute => degrees(&[f(range)])[0],
            JointKind::Prismatic => f(range),
        })
        .collect()
}
