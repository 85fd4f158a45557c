//! The robot: one type for every arm a robot file describes, and what every command
//! needs of it — its model, its noise, its units, the columns of its files and the
//! parameters its results report.
//!
//! A robot file is a planar arm of the paper's model (1) (`lengths = […]`, or a URDF
//! chain whose joints turn about parallel axes, `model::planar::chain`), or a spatial
//! serial arm from URDF (`model::spatial::arm`). Both are a [`Robot`]: the commands take
//! it and ask the capability [`Robot::planar`] for the planar fast paths (the exact
//! complex estimator, the closed-form plans, D*, the certificate); everything else
//! runs on the [`CalibrationModel`] of [`Robot::model`] (docs/architecture.md).
//!
//! # Files hold readings
//! Every file, document and array that users see holds the controller's joint
//! readings in degrees (the length unit for prismatic joints); the library works in
//! the model's coordinates (radians, and model (1)'s angles θ = s·q + c for a planar
//! URDF chain, `model::planar::joint_map`). [`Robot::readings_to_model`] and
//! [`Robot::model_to_readings`] are the one conversion at every boundary; the
//! observation columns convert through [`Robot::observation_from_file`] (a pose's
//! roll, pitch and yaw in degrees become the rotation vector of `model::spatial::arm`).
//!
//! # Reported parameters
//! Results name their parameters as the errors file does ([`Robot::parameters`]): a
//! spatial arm its layout (`d_px_J` …, docs/spatial.md); a planar arm Δl_k, Δq_k and
//! the base, `dl{k}`, `dq{k}`, `x0`, `y0`, although its model is parameterised by the
//! link orientations (Δθ, Δl, base). Reported values are r = T·π with T of
//! [`Robot::report_matrix`] (for a planar arm Δq_k = s_k·(Δθ_k − Δθ_{k−1}), the
//! offsets of the readings; the identity for a spatial arm), so a covariance C of π
//! reports as T·C·Tᵀ (docs/theory.md §7).

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use nalgebra::{DMatrix, Rotation3, Vector3};

use crate::error::{ArmError, DataError, NotPlanar};
use crate::limits::{MAX_ERROR_DEG, MAX_LENGTH_M};
use crate::model::calibration_model::{CalibrationModel, JointKind, Param, ParamKind};
use crate::model::observation_noise::ObservationNoise;
use crate::model::plan::{Measurements, Plan};
use crate::model::planar::arm::PlanarArm;
use crate::model::planar::geometric_errors::GeometricErrors;
use crate::model::spatial::arm::{Measure, SpatialArm};
use crate::model::spatial::chain::log_map;

/// The name of a pose's payload column (kg).
pub const PAYLOAD_COLUMN: &str = "payload";

/// The length unit of a robot's files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LengthUnit {
    /// Millimetres (the default of URDF robots).
    #[default]
    Mm,
    /// Metres (the URDF's own unit).
    M,
}

impl LengthUnit {
    /// Units per metre.
    pub fn per_metre(self) -> f64 {
        match self {
            LengthUnit::Mm => 1000.0,
            LengthUnit::M => 1.0,
        }
    }
    /// The unit's symbol.
    pub fn symbol(self) -> &'static str {
        match self {
            LengthUnit::Mm => "mm",
            LengthUnit::M => "m",
        }
    }
}

/// The URDF a robot was read from, kept to write its calibrated URDF.
#[derive(Debug, Clone)]
pub struct UrdfSource {
    /// The parsed URDF.
    pub document: urdf_rs::Robot,
    /// The URDF joints on the chain, base to tip (fixed ones too), by index in
    /// `document.joints`.
    pub path: Vec<usize>,
    /// The URDF file.
    pub file: PathBuf,
    /// T_join→base: the fixed joints from the link where the base's and the tip's
    /// branches join down to the base link (identity when the base is an ancestor of
    /// the tip).
    pub above: crate::model::spatial::chain::Frame,
    /// The chain as a spatial model (for a planar chain too: its calibrated URDF
    /// writes the planar errors as placement errors).
    pub chain: SpatialArm,
}

/// What kind of arm a robot is.
// One per robot, never in a collection: the spatial variant's size costs nothing, and a
// box would add an indirection to every evaluation of the model.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum RobotModel {
    /// The planar arm of model (1): a planar robot file or a planar URDF chain.
    Planar(PlanarArm),
    /// A spatial serial arm from URDF.
    Spatial {
        /// The model.
        arm: SpatialArm,
        /// σ of each measured coordinate (length unit).
        sigma: f64,
        /// σ of each measured orientation angle (rad), for a pose measurement.
        sigma_angle: f64,
    },
}

/// A robot, as every command takes it (module docs).
#[derive(Debug, Clone)]
pub struct Robot {
    name: Option<String>,
    model: RobotModel,
    unit: Option<LengthUnit>,
    urdf: Option<Box<UrdfSource>>,
    not_planar: Option<NotPlanar>,
    file: Option<std::path::PathBuf>,
    data: crate::model::table_layout::TableLayout,
    estimation: Estimation,
    memo: Memo,
}

/// What the robot file says about the estimate (docs/spatial.md "Fixed parameters and
/// priors"): the parameters held at zero, and a zero-mean Gaussian prior on others.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Estimation {
    /// Indices into the model's layout of the parameters `fixed` holds at zero,
    /// increasing.
    pub held: Vec<usize>,
    /// The prior's standard deviation of each parameter of the layout (library units:
    /// the length unit, rad), `None` for a parameter without one; empty without
    /// `[prior]`.
    pub prior: Vec<Option<f64>>,
}

impl Estimation {
    /// True when some parameter has a prior.
    pub fn has_prior(&self) -> bool {
        self.prior.iter().any(Option::is_some)
    }

    /// Parameter j's prior standard deviation.
    pub fn prior_of(&self, j: usize) -> Option<f64> {
        self.prior.get(j).copied().flatten()
    }
}

/// A reported error value (library units: radians for an angle) within the declared
/// bounds of docs/formats.md "Limits": |angle| ≤ [`MAX_ERROR_DEG`], |length| ≤
/// [`MAX_LENGTH_M`] in the robot's unit (mm when the robot states none).
pub(crate) fn check_error_bound(p: &Param, v: f64, unit: Option<LengthUnit>) -> Result<(), DataError> {
    let per_metre = unit.map_or(1000.0, |u| u.per_metre());
    let (value, bound, unit) = match p.kind {
        ParamKind::Angle => (v.to_degrees(), MAX_ERROR_DEG, "°".to_string()),
        ParamKind::Length => (
            v,
            MAX_LENGTH_M * per_metre,
            format!(" {}", unit.map_or("(length unit)", |u| u.symbol())),
        ),
        ParamKind::Ratio | ParamKind::Compliance | ParamKind::TorqueCompliance => return Ok(()),
    };
    if value.abs() > bound {
        return Err(DataError::ImplausibleErrors {
            field: p.name.clone(),
            value,
            requirement: format!("|{}| must be at most {bound}{unit}", p.name),
        });
    }
    Ok(())
}

/// Matrices a robot's commands compute from the robot alone (a reference design's
/// covariance), kept by a key that names everything they depend on, so that a session
/// that calls many commands on one robot computes each once. Clones share it.
#[derive(Debug, Clone, Default)]
pub struct Memo {
    entries: Arc<Mutex<Vec<MemoEntry>>>,
}

/// A key and its matrix.
type MemoEntry = (String, Arc<DMatrix<f64>>);

impl Memo {
    /// The matrix kept under `key`, or `compute`'s, kept (an error or `None` is not).
    pub fn get_or<E>(
        &self,
        key: &str,
        compute: impl FnOnce() -> Result<Option<DMatrix<f64>>, E>,
    ) -> Result<Option<Arc<DMatrix<f64>>>, E> {
        let found = self
            .entries
            .lock()
            .ok()
            .and_then(|e| e.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone()));
        if let Some(v) = found {
            return Ok(Some(v));
        }
        let Some(v) = compute()? else {
            return Ok(None);
        };
        let v = Arc::new(v);
        if let Ok(mut e) = self.entries.lock() {
            e.push((key.to_string(), v.clone()));
        }
        Ok(Some(v))
    }
}

impl Robot {
    /// A planar arm given directly (no file, no URDF).
    pub fn from_arm(arm: PlanarArm) -> Robot {
        Robot {
            name: arm.name().map(str::to_string),
            model: RobotModel::Planar(arm),
            unit: None,
            urdf: None,
            not_planar: None,
            file: None,
            data: Default::default(),
            estimation: Estimation::default(),
            memo: Memo::default(),
        }
    }

    /// A robot from its parts (the robot file reader's constructor): its name, model,
    /// files' unit, URDF, and why a URDF chain is not planar.
    pub fn new(
        name: Option<String>,
        model: RobotModel,
        unit: Option<LengthUnit>,
        urdf: Option<UrdfSource>,
        not_planar: Option<NotPlanar>,
    ) -> Robot {
        Robot {
            name,
            model,
            unit,
            urdf: urdf.map(Box::new),
            not_planar,
            file: None,
            data: Default::default(),
            estimation: Estimation::default(),
            memo: Memo::default(),
        }
    }

    /// The robot, recorded as read from the robot file at `path`.
    pub fn with_file(mut self, path: &std::path::Path) -> Robot {
        self.file = Some(path.to_path_buf());
        self
    }

    /// The robot, with `layout` as the layout of its measurement and target files (the
    /// robot file's `[data]`).
    pub fn with_data_layout(mut self, layout: crate::model::table_layout::TableLayout) -> Robot {
        self.data = layout;
        self
    }

    /// The robot, with `estimation` (the robot file's `fixed` and `[prior]`).
    pub fn with_estimation(mut self, estimation: Estimation) -> Robot {
        self.estimation = estimation;
        self
    }

    /// The parameters held at zero and the prior ([`Estimation`]).
    pub fn estimation(&self) -> &Estimation {
        &self.estimation
    }

    /// The layout of the robot's measurement and target files (the robot file's
    /// `[data]`; the default layout without one).
    pub fn data_layout(&self) -> &crate::model::table_layout::TableLayout {
        &self.data
    }

    /// The files the robot was read from: its robot file and its URDF. A command's
    /// outputs may not overwrite them ([`crate::io::output::Outputs`] refuses).
    pub fn files(&self) -> Vec<&std::path::Path> {
        self.file
            .as_deref()
            .into_iter()
            .chain(self.urdf().map(|u| u.file.as_path()))
            .collect()
    }

    /// The robot's memo of matrices computed from it alone ([`Memo`]).
    pub fn memo(&self) -> &Memo {
        &self.memo
    }

    /// The robot's name ("robot" when the file gives none).
    pub fn name(&self) -> &str {
        self.name.as_deref().unwrap_or("robot")
    }

    /// "planar" or "spatial", as the documents' `model` key says.
    pub fn kind(&self) -> &'static str {
        match self.model {
            RobotModel::Planar(_) => "planar",
            RobotModel::Spatial { .. } => "spatial",
        }
    }

    /// The planar arm of model (1), when the robot is one: the capability the planar
    /// fast paths ask for.
    pub fn planar(&self) -> Option<&PlanarArm> {
        match &self.model {
            RobotModel::Planar(arm) => Some(arm),
            RobotModel::Spatial { .. } => None,
        }
    }

    /// Which kind of arm the robot is, with its model.
    pub fn variant(&self) -> &RobotModel {
        &self.model
    }

    /// The spatial model, when the robot is not planar.
    pub fn spatial(&self) -> Option<&SpatialArm> {
        match &self.model {
            RobotModel::Spatial { arm, .. } => Some(arm),
            RobotModel::Planar(_) => None,
        }
    }

    /// The model every generic algorithm runs on.
    pub fn model(&self) -> &dyn CalibrationModel {
        match &self.model {
            RobotModel::Planar(arm) => arm,
            RobotModel::Spatial { arm, .. } => arm,
        }
    }

    /// Coordinates per pose: the n joints, then the payload (kg) when each pose has one
    /// ([`Robot::payload_column`]). What plan and measurement rows hold.
    pub fn n(&self) -> usize {
        self.model().dof()
    }

    /// Number of joints n (documents' `n`): [`Robot::n`] without the payload.
    pub fn joint_count(&self) -> usize {
        self.n() - usize::from(self.payload_column().is_some())
    }

    /// The files' length unit, when the robot file states one (URDF robots do).
    pub fn unit(&self) -> Option<LengthUnit> {
        self.unit
    }

    /// True when the robot file gives a `[region]` (the measuring device's field of view).
    pub fn has_region(&self) -> bool {
        match &self.model {
            RobotModel::Planar(arm) => arm.region().is_some(),
            RobotModel::Spatial { arm, .. } => arm.region.is_some(),
        }
    }

    /// The URDF the robot was read from.
    pub fn urdf(&self) -> Option<&UrdfSource> {
        self.urdf.as_deref()
    }

    /// Why a URDF chain is not the planar arm of model (1) (`None` for a planar robot
    /// and for a spatial robot given without a URDF).
    pub fn not_planar(&self) -> Option<&NotPlanar> {
        self.not_planar.as_ref()
    }

    /// The measurement σ per position coordinate: a planar arm's `sigma` (the device
    /// σ of its `[noise]` table, [`PlanarArm::effective_sigma`]), a spatial robot's `sigma`.
    pub fn sigma(&self) -> Option<f64> {
        match &self.model {
            RobotModel::Planar(arm) => arm.effective_sigma(),
            RobotModel::Spatial { sigma, .. } => Some(*sigma),
        }
    }

    /// σ of each measured orientation angle (rad), for a pose measurement.
    pub fn sigma_angle(&self) -> Option<f64> {
        match &self.model {
            RobotModel::Spatial { arm, sigma_angle, .. } if arm.measure == Measure::Pose => Some(*sigma_angle),
            _ => None,
        }
    }

    /// The robot with measurement σ `sigma` (finite, > 0): under a planar `[noise]`
    /// table the device covariance is scaled to that per-coordinate RMS
    /// ([`PlanarArm::with_sigma`]); the orientation σ of a pose measurement is kept.
    pub fn with_sigma(&self, sigma: f64) -> Result<Robot, ArmError> {
        let mut r = self.clone();
        match &mut r.model {
            RobotModel::Planar(arm) => *arm = arm.with_sigma(sigma)?,
            RobotModel::Spatial { sigma: s, .. } => {
                if !(sigma.is_finite() && sigma > 0.0) {
                    return Err(ArmError::BadSigma { value: sigma });
                }
                *s = sigma;
            }
        }
        Ok(r)
    }

    /// The noise of one observation at measurement σ `sigma`: a planar arm's `[noise]`
    /// model (device covariance and encoder noise) or σ²·I; a spatial robot's σ² on
    /// every position coordinate and σ_angle² on every orientation angle.
    pub fn noise(&self, sigma: f64) -> ObservationNoise {
        match &self.model {
            RobotModel::Planar(arm) => match arm.noise() {
                Some(nm) if arm.effective_sigma() == Some(sigma) => ObservationNoise::from(nm),
                Some(nm) => ObservationNoise::from(&nm.with_device_sigma(sigma)),
                None => ObservationNoise::isotropic(sigma, 2, arm.n()),
            },
            RobotModel::Spatial { arm, sigma_angle, .. } => {
                let d = arm.obs_dim();
                let mut device = DMatrix::identity(d, d) * (sigma * sigma);
                if arm.measure == Measure::Pose {
                    for c in 3..6 {
                        device[(c, c)] = sigma_angle * sigma_angle;
                    }
                }
                ObservationNoise {
                    device,
                    joint_sigma: vec![0.0; arm.dof()],
                }
            }
        }
    }

    /// True when the noise is not iid σ on every position coordinate with perfect
    /// encoders (a planar `[noise]` table that is not isotropic).
    pub fn weighted_noise(&self) -> bool {
        self.planar().is_some_and(|a| a.weighted_noise().is_some())
    }

    /// How joint `j` (0-based) moves.
    pub fn joint_kind(&self, j: usize) -> JointKind {
        self.model().joint_kind(j)
    }

    /// The joints' names: the URDF's, else `q1..qn`; then `payload` when each pose
    /// has one ([`Robot::payload_column`]).
    pub fn joint_names(&self) -> Vec<String> {
        match self.urdf() {
            Some(u) => {
                let mut names: Vec<String> = u.chain.chain.joints.iter().map(|j| j.name.clone()).collect();
                if self.payload_column().is_some() {
                    names.push(PAYLOAD_COLUMN.into());
                }
                names
            }
            None => self.plan_header(),
        }
    }

    /// The columns of a plan: `q1..qn`, then `payload` (kg) when each pose has one.
    pub fn plan_header(&self) -> Vec<String> {
        let mut h: Vec<String> = (1..=self.joint_count()).map(|j| format!("q{j}")).collect();
        if self.payload_column().is_some() {
            h.push(PAYLOAD_COLUMN.into());
        }
        h
    }

    /// Where a pose holds its payload (kg) and what a file without the column means:
    /// (n, the robot file's `[payload]` mass), for an arm with compliant joints
    /// (docs/formats.md "Joint compliance"); `None` otherwise.
    pub fn payload_column(&self) -> Option<(usize, f64)> {
        let arm = self.spatial()?;
        arm.payload().map(|p| (arm.n(), p.mass))
    }

    /// The payloads (kg) a design of this robot chooses among, when each pose has one.
    pub fn payload_levels(&self) -> Option<&[f64]> {
        self.spatial()?.payload().map(|p| p.levels.as_slice())
    }

    /// The robot whose designs choose among its payload levels and the payloads `plan`
    /// uses (at most 16, the extremes kept: a reference design ([`crate::commands`]'s
    /// efficiency) of a plan that varies its payload then varies it too, as the plan's
    /// `plan --payloads` did). Unchanged without a payload column.
    pub fn with_payloads_of(&self, plan: &Plan) -> std::borrow::Cow<'_, Robot> {
        use std::borrow::Cow;
        let (Some((k, _)), Some(levels)) = (self.payload_column(), self.payload_levels()) else {
            return Cow::Borrowed(self);
        };
        let mut all: Vec<f64> = levels.to_vec();
        all.extend(plan.poses().filter_map(|q| q.get(k).copied()));
        all.sort_by(f64::total_cmp);
        all.dedup();
        const MOST: usize = 16;
        if all.len() > MOST {
            let last = all.len() - 1;
            all = (0..MOST).map(|i| all[i * last / (MOST - 1)]).collect();
            all.dedup();
        }
        match self.with_payload_levels(&all) {
            Ok(r) => Cow::Owned(r),
            Err(_) => Cow::Borrowed(self),
        }
    }

    /// The robot whose designs choose each pose's payload among `levels` (kg):
    /// `plan --payloads` ([`SpatialArm::with_payload_levels`]). Errors: a robot
    /// without a compliant joint, or a level that is not a mass from 0 to 10⁵ kg.
    pub fn with_payload_levels(&self, levels: &[f64]) -> Result<Robot, ArmError> {
        let mut r = self.clone();
        match &mut r.model {
            RobotModel::Spatial { arm, .. } => *arm = arm.with_payload_levels(levels)?,
            RobotModel::Planar(_) => return Err(ArmError::PayloadWithoutCompliance),
        }
        Ok(r)
    }

    /// The observation columns of a measurement: `x,y` (planar, in the plane of
    /// motion), `x1,y1,z1,…` per marker, or `x,y,z,roll,pitch,yaw`.
    pub fn observation_header(&self) -> Vec<String> {
        match self.spatial().map(|a| &a.measure) {
            None => vec!["x".into(), "y".into()],
            Some(Measure::Position { markers }) => (1..=markers.len())
                .flat_map(|k| [format!("x{k}"), format!("y{k}"), format!("z{k}")])
                .collect(),
            Some(Measure::Pose) => ["x", "y", "z", "roll", "pitch", "yaw"].map(String::from).to_vec(),
        }
    }

    /// The columns of a measurement: the plan's, then the observation's.
    pub fn measurement_header(&self) -> Vec<String> {
        let mut h = self.plan_header();
        h.extend(self.observation_header());
        h
    }

    /// The columns of a compensation target: `x,y` (planar), `x,y,z` (marker 1) or
    /// `x,y,z,roll,pitch,yaw`.
    pub fn target_header(&self) -> Vec<String> {
        let width = match self.spatial().map(|a| &a.measure) {
            None => 2,
            Some(Measure::Position { .. }) => 3,
            Some(Measure::Pose) => 6,
        };
        ["x", "y", "z", "roll", "pitch", "yaw"][..width]
            .iter()
            .map(|s| s.to_string())
            .collect()
    }

    /// Joint `j`'s value in file units (degrees, or the length unit for a prismatic
    /// joint) from library units.
    pub fn shown_joint(&self, j: usize, v: f64) -> f64 {
        match self.joint_kind(j) {
            JointKind::Revolute => v.to_degrees(),
            JointKind::Prismatic => v,
        }
    }

    /// The model's joint coordinates of one pose of readings in file units (module
    /// docs): degrees to radians, then model (1)'s angles under a joint map.
    pub fn readings_to_model(&self, readings: &[f64]) -> Vec<f64> {
        let mut q = readings.to_vec();
        self.readings_to_model_in(&mut q);
        q
    }

    /// [`Robot::readings_to_model`] in place, for one pose or many back to back.
    pub fn readings_to_model_in(&self, values: &mut [f64]) {
        let n = self.n().max(1);
        let map = self.planar().and_then(PlanarArm::joint_map);
        for row in values.chunks_mut(n) {
            for (j, v) in row.iter_mut().enumerate() {
                if self.joint_kind(j) == JointKind::Revolute {
                    *v = v.to_radians();
                }
                if let Some(map) = map {
                    *v = map.angle(j, *v);
                }
            }
        }
    }

    /// The readings in file units of one pose of model coordinates (the inverse of
    /// [`Robot::readings_to_model`]).
    pub fn model_to_readings(&self, q: &[f64]) -> Vec<f64> {
        let r = match self.planar() {
            Some(arm) => arm.readings_of_angles(q),
            None => q.to_vec(),
        };
        r.iter().enumerate().map(|(j, &v)| self.shown_joint(j, v)).collect()
    }

    /// An observation in the model's terms from its file columns
    /// ([`Robot::observation_header`]): unchanged but for a pose's roll, pitch and
    /// yaw (degrees), which become the rotation vector.
    pub fn observation_from_file(&self, columns: &[f64]) -> Vec<f64> {
        match self.spatial().map(|a| &a.measure) {
            Some(Measure::Pose) => {
                let mut y = columns[..3].to_vec();
                let [r, p, w] = [columns[3], columns[4], columns[5]].map(f64::to_radians);
                y.extend_from_slice(log_map(&Rotation3::from_euler_angles(r, p, w)).as_slice());
                y
            }
            _ => columns.to_vec(),
        }
    }

    /// An observation's file columns (the inverse of [`Robot::observation_from_file`]).
    pub fn observation_to_file(&self, y: &[f64]) -> Vec<f64> {
        match self.spatial().map(|a| &a.measure) {
            Some(Measure::Pose) => {
                let mut c = y[..3].to_vec();
                let (r, p, w) = Rotation3::from_scaled_axis(Vector3::new(y[3], y[4], y[5])).euler_angles();
                c.extend([r, p, w].map(f64::to_degrees));
                c
            }
            _ => y.to_vec(),
        }
    }

    /// Checks a plan of model coordinates against the joint limits: n joints per pose,
    /// finite, within the ranges, at least one pose; an error gives the reading and
    /// the limits as the file holds them.
    pub fn check_plan(&self, plan: &Plan) -> Result<(), DataError> {
        match &self.model {
            RobotModel::Planar(arm) => plan.check(arm),
            RobotModel::Spatial { arm, .. } => arm.check_plan(plan),
        }
    }

    /// Checks a plan that is to be measured: [`Robot::check_plan`], and every pose
    /// inside the field of view (`[region]`).
    pub fn check_measurable(&self, plan: &Plan) -> Result<(), DataError> {
        match &self.model {
            RobotModel::Planar(arm) => plan.check_measurable(arm),
            RobotModel::Spatial { arm, .. } => {
                arm.check_plan(plan)?;
                match (arm.region, plan.poses().position(|q| !arm.pose_allowed(q))) {
                    (Some(b), Some(i)) => Err(DataError::OutsideBox {
                        pose: i + 1,
                        x: b.x,
                        y: b.y,
                        z: b.z,
                    }),
                    _ => Ok(()),
                }
            }
        }
    }

    /// A plan from rows of readings in file units, m·n values row by row, checked
    /// against the limits ([`Robot::check_plan`]).
    ///
    /// A value within a few units of rounding outside a limit is the limit: a plan
    /// written at a limit reads back exactly inside it, though degrees and radians do
    /// not convert exactly into each other.
    pub fn plan_from_rows(&self, values: &[f64]) -> Result<Plan, DataError> {
        let mut q = values.to_vec();
        self.readings_to_model_in(&mut q);
        let ranges = self.model().joints();
        for row in q.chunks_mut(self.n().max(1)) {
            for (v, r) in row.iter_mut().zip(ranges) {
                let near = |limit: f64| (*v - limit).abs() <= 8.0 * f64::EPSILON * limit.abs().max(1.0);
                if *v < r.min && near(r.min) {
                    *v = r.min;
                } else if *v > r.max && near(r.max) {
                    *v = r.max;
                }
            }
        }
        let plan = Plan::from_flat(self.n(), q)?;
        self.check_plan(&plan)?;
        Ok(plan)
    }

    /// A plan's rows of readings in file units.
    pub fn plan_rows(&self, plan: &Plan) -> Vec<Vec<f64>> {
        plan.poses().map(|q| self.model_to_readings(q)).collect()
    }

    /// Measurements from rows of [`Robot::measurement_header`] in file units. The
    /// joint values are what the arm reported: their limits are not enforced, for any
    /// robot.
    pub fn measurements_from_rows(&self, values: &[f64]) -> Result<Measurements, DataError> {
        let n = self.n();
        let width = n + self.observation_header().len();
        if values.is_empty() {
            return Err(DataError::Empty);
        }
        if !values.len().is_multiple_of(width) {
            return Err(DataError::PoseWidth {
                pose: values.len() / width + 1,
                expected: width,
                found: values.len() % width,
            });
        }
        let m = values.len() / width;
        let mut q = Vec::with_capacity(m * n);
        let mut y = Vec::with_capacity(m * self.model().obs_dim());
        for row in values.chunks_exact(width) {
            q.extend_from_slice(&row[..n]);
            match self.spatial().map(|a| &a.measure) {
                Some(Measure::Pose) => y.extend(self.observation_from_file(&row[n..])),
                _ => y.extend_from_slice(&row[n..]),
            }
        }
        self.readings_to_model_in(&mut q);
        Measurements::from_observations(Plan::from_flat(n, q)?, y)
    }

    /// Measurements as rows of [`Robot::measurement_header`] in file units.
    pub fn measurement_rows(&self, data: &Measurements) -> Vec<Vec<f64>> {
        data.plan
            .poses()
            .enumerate()
            .map(|(i, q)| {
                let mut row = self.model_to_readings(q);
                row.extend(self.observation_to_file(data.observation(i)));
                row
            })
            .collect()
    }

    /// The parameters results report, in order (module docs): their names and kinds.
    pub fn parameters(&self) -> Vec<Param> {
        match &self.model {
            RobotModel::Spatial { arm, .. } => arm.layout().params,
            RobotModel::Planar(arm) => {
                let n = arm.n();
                let mut v: Vec<Param> = (1..=n)
                    .map(|k| Param {
                        name: format!("dl{k}"),
                        kind: ParamKind::Length,
                        scale: 1.0,
                    })
                    .collect();
                v.extend((1..=n).map(|k| Param {
                    name: format!("dq{k}"),
                    kind: ParamKind::Angle,
                    scale: arm.lengths()[k - 1],
                }));
                if arm.base_offset() {
                    for name in ["x0", "y0"] {
                        v.push(Param {
                            name: name.into(),
                            kind: ParamKind::Length,
                            scale: 1.0,
                        });
                    }
                }
                v
            }
        }
    }

    /// The names of [`Robot::parameters`].
    pub fn parameter_names(&self) -> Vec<String> {
        self.parameters().into_iter().map(|p| p.name).collect()
    }

    /// T with reported values r = T·π (module docs); square and invertible.
    pub fn report_matrix(&self) -> DMatrix<f64> {
        match &self.model {
            RobotModel::Spatial { arm, .. } => DMatrix::identity(arm.param_count(), arm.param_count()),
            RobotModel::Planar(arm) => {
                let (n, p) = (arm.n(), arm.params());
                let mut t = DMatrix::zeros(p, p);
                for k in 0..n {
                    // dl_k = Δl_k; dq_k = s_k·(Δθ_k − Δθ_{k−1}).
                    t[(k, n + k)] = 1.0;
                    let s = arm.offset_sign(k);
                    t[(n + k, k)] = s;
                    if k > 0 {
                        t[(n + k, k - 1)] = -s;
                    }
                }
                for b in 2 * n..p {
                    t[(b, b)] = 1.0;
                }
                t
            }
        }
    }

    /// The model's parameter vector π of reported values (library units: radians),
    /// by name; absent names are zero. Errors: an unknown name, with the names there are.
    pub fn params_from_names(&self, values: &[(String, f64)]) -> Result<Vec<f64>, DataError> {
        let params = self.parameters();
        let mut reported = vec![0.0; params.len()];
        for (name, v) in values {
            let Some(j) = params.iter().position(|p| &p.name == name) else {
                return Err(DataError::unknown_parameter(name, &self.parameter_names()));
            };
            check_error_bound(&params[j], *v, self.unit)?;
            reported[j] = *v;
        }
        Ok(self.params_of_reported(&reported))
    }

    /// Errors from reported values by name in output units (degrees for an angle;
    /// absent names are zero), with the σ̂ and the covariance of an identification,
    /// the covariance given over reported parameters by name, in output units (an
    /// `identify` result's `parameters`, `sigma_hat` and `covariance`). A planar
    /// arm's covariance must name every reported parameter (it becomes T⁻¹·C·T⁻ᵀ).
    pub fn errors_from_reported(
        &self,
        values: &[(String, f64)],
        sigma_hat: Option<f64>,
        covariance: Option<(&[String], &DMatrix<f64>)>,
    ) -> Result<Errors, DataError> {
        let params = self.parameters();
        let index = |name: &str| -> Result<usize, DataError> {
            params
                .iter()
                .position(|p| p.name == name)
                .ok_or_else(|| DataError::unknown_parameter(name, &self.parameter_names()))
        };
        let lib = |i: usize, v: f64| {
            if params[i].kind == ParamKind::Angle {
                v.to_radians()
            } else {
                v
            }
        };
        let mut pairs = Vec::with_capacity(values.len());
        for (name, v) in values {
            if !v.is_finite() {
                return Err(DataError::NotFinite {
                    pose: 0,
                    field: name.clone(),
                    value: *v,
                });
            }
            pairs.push((name.clone(), lib(index(name)?, *v)));
        }
        let p = self.params_from_names(&pairs)?;
        let covariance = match covariance {
            None => None,
            Some((names, c)) => {
                let k = names.len();
                if c.nrows() != k || c.ncols() != k || c.iter().any(|v| !v.is_finite()) {
                    return Err(DataError::Length {
                        field: "covariance",
                        expected: k * k,
                        found: c.len(),
                    });
                }
                let idx: Vec<usize> = names.iter().map(|n| index(n)).collect::<Result<_, _>>()?;
                let unit = |a: usize| {
                    if params[idx[a]].kind == ParamKind::Angle {
                        1f64.to_radians()
                    } else {
                        1.0
                    }
                };
                let reported = DMatrix::from_fn(k, k, |a, b| c[(a, b)] * unit(a) * unit(b));
                match self.planar() {
                    None => {
                        let mut order: Vec<usize> = (0..k).collect();
                        order.sort_by_key(|&a| idx[a]);
                        Some(ParamCovariance {
                            indices: order.iter().map(|&a| idx[a]).collect(),
                            matrix: DMatrix::from_fn(k, k, |a, b| reported[(order[a], order[b])]),
                        })
                    }
                    Some(arm) => {
                        let np = arm.params();
                        if k != np {
                            return Err(DataError::Length {
                                field: "covariance",
                                expected: np * np,
                                found: k * k,
                            });
                        }
                        // In the reported order, then π = T⁻¹·r column by column.
                        let mut full = DMatrix::zeros(np, np);
                        for a in 0..k {
                            for b in 0..k {
                                full[(idx[a], idx[b])] = reported[(a, b)];
                            }
                        }
                        let mut tinv = DMatrix::zeros(np, np);
                        for j in 0..np {
                            let mut e = vec![0.0; np];
                            e[j] = 1.0;
                            tinv.set_column(j, &nalgebra::DVector::from_vec(self.params_of_reported(&e)));
                        }
                        Some(ParamCovariance {
                            indices: (0..np).collect(),
                            matrix: &tinv * full * tinv.transpose(),
                        })
                    }
                }
            }
        };
        Ok(Errors {
            params: p,
            sigma_hat,
            covariance,
        })
    }

    /// π = T⁻¹·r of reported values r (library units).
    pub fn params_of_reported(&self, reported: &[f64]) -> Vec<f64> {
        match &self.model {
            RobotModel::Spatial { .. } => reported.to_vec(),
            RobotModel::Planar(arm) => {
                // Δθ_k = Σ_{j≤k} s_j·dq_j (s_j = ±1 is its own inverse).
                let n = arm.n();
                let mut p = vec![0.0; arm.params()];
                let mut theta = 0.0;
                for k in 0..n {
                    theta += arm.offset_sign(k) * reported[n + k];
                    p[k] = theta;
                    p[n + k] = reported[k];
                }
                p[2 * n..].copy_from_slice(&reported[2 * n..]);
                p
            }
        }
    }

    /// The reported values r = T·π (library units).
    pub fn reported(&self, params: &[f64]) -> Vec<f64> {
        (self.report_matrix() * nalgebra::DVector::from_column_slice(params))
            .iter()
            .copied()
            .collect()
    }

    /// Checks a parameter vector π for the model: one finite value per parameter of its
    /// layout, and for a planar arm errors that model (1) admits
    /// ([`GeometricErrors::check_plausible`]: |Δl_k| < l_k/2, |Δq_k| ≤ 180°).
    pub fn check_params(&self, params: &[f64]) -> Result<(), DataError> {
        let layout = self.model().layout();
        if params.len() != layout.len() {
            return Err(DataError::Length {
                field: "errors",
                expected: layout.len(),
                found: params.len(),
            });
        }
        if let Some(j) = params.iter().position(|v| !v.is_finite()) {
            return Err(DataError::NotFinite {
                pose: 0,
                field: layout.params[j].name.clone(),
                value: params[j],
            });
        }
        match self.planar() {
            Some(arm) => arm.errors_from_params(params).check_plausible(arm),
            None => Ok(()),
        }
    }

    /// True when parameter `j` of the model's layout places the base in the device's
    /// frame (a planar arm's x₀, y₀; a spatial arm's `…_base`): it is as large as the
    /// device is far from the robot, not a small geometric error.
    pub fn is_base_parameter(&self, j: usize) -> bool {
        match &self.model {
            RobotModel::Planar(arm) => j >= 2 * arm.n(),
            RobotModel::Spatial { arm, .. } => arm.errors.base && j < 6,
        }
    }

    /// A planar arm's geometric errors of π (Δq from Δθ), when the robot is planar.
    pub fn geometric_errors(&self, params: &[f64]) -> Option<GeometricErrors> {
        self.planar().map(|arm| arm.errors_from_params(params))
    }

    /// A value in output units: degrees for an angle.
    pub fn shown(kind: ParamKind, v: f64) -> f64 {
        if kind == ParamKind::Angle {
            v.to_degrees()
        } else {
            v
        }
    }

    /// The unit a parameter of `kind` is reported in: "deg", the files' length unit
    /// ("length" when the robot file names none), or "1".
    pub fn unit_of(&self, kind: ParamKind) -> &'static str {
        match kind {
            ParamKind::Angle => "deg",
            ParamKind::Length => self.unit.map_or("length", LengthUnit::symbol),
            ParamKind::Ratio => "1",
            ParamKind::Compliance => match self.unit {
                Some(LengthUnit::Mm) => "µrad/mm",
                Some(LengthUnit::M) => "µrad/m",
                None => "µrad/length",
            },
            ParamKind::TorqueCompliance => "µrad/(N·m)",
        }
    }
}

/// The covariance of a robot's identified parameters: `indices` into the model's
/// layout (increasing) and their p×p covariance in library units (rad for angles).
#[derive(Debug, Clone, PartialEq)]
pub struct ParamCovariance {
    /// The identified parameters, by index in the model's layout.
    pub indices: Vec<usize>,
    /// Their covariance.
    pub matrix: DMatrix<f64>,
}

impl ParamCovariance {
    /// The covariance of the full parameter vector π: the identified block in place,
    /// zeros for the parameters held at zero (known exactly, by the model's choice).
    pub fn full(&self, p: usize) -> DMatrix<f64> {
        let mut c = DMatrix::zeros(p, p);
        for (a, &i) in self.indices.iter().enumerate() {
            for (b, &j) in self.indices.iter().enumerate() {
                c[(i, j)] = self.matrix[(a, b)];
            }
        }
        c
    }
}

/// A robot's errors as an errors file or an identification gives them: the model's
/// parameter vector π and, from an identification, σ̂ and the covariance of the
/// identified parameters (what `compensate` predicts its accuracy from).
#[derive(Debug, Clone, PartialEq)]
pub struct Errors {
    /// π, in the model's layout (library units).
    pub params: Vec<f64>,
    /// σ̂ of the identification.
    pub sigma_hat: Option<f64>,
    /// The covariance of the identified parameters.
    pub covariance: Option<ParamCovariance>,
}

impl Errors {
    /// Errors π alone, without σ̂ or covariance.
    pub fn of(params: Vec<f64>) -> Errors {
        Errors {
            params,
            sigma_hat: None,
            covariance: None,
        }
    }
}
