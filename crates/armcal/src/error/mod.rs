//! Typed errors of the armcal library.
//!
//! The library never prints and never decides exit codes: it returns these values and
//! the binary turns them into messages. [`Error::is_input_error`] separates bad input
//! (the user's file or arguments are wrong) from results that are not usable
//! (a plan that does not identify every parameter, an iteration that did not converge).

pub mod identifiability;
pub mod infeasibility;
pub mod planar_chain;
pub mod termination;
pub mod urdf;

use std::path::PathBuf;

use crate::error::identifiability::{Combination, Identifiability, RankDeficiency};
use crate::error::infeasibility::Infeasibility;
pub use crate::error::planar_chain::NotPlanar;
use crate::error::termination::TerminationReport;

/// A problem with the arm description itself.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArmError {
    /// `lengths` is empty.
    #[error("the arm has no links: `lengths` must hold at least one length")]
    NoLinks,
    /// More links than armcal supports.
    #[error("the arm has {found} links; armcal supports at most {max}")]
    TooManyLinks {
        /// What was found.
        found: usize,
        /// The most armcal accepts.
        max: usize,
    },
    /// A link length is zero, negative or not finite.
    #[error("link {link}: length {value} is not a finite positive number")]
    BadLength {
        /// The 1-based link.
        link: usize,
        /// The value found.
        value: f64,
    },
    /// `joint_min` or `joint_max` has the wrong number of entries.
    #[error("`{field}` has {found} entries but the arm has {expected} joints")]
    LimitCount {
        /// The field (file key, column or vector) at fault.
        field: &'static str,
        /// What is expected.
        expected: usize,
        /// What was found.
        found: usize,
    },
    /// A joint limit is not finite.
    #[error("joint {joint}: `{field}` = {value} is not finite")]
    BadLimit {
        /// The 1-based joint.
        joint: usize,
        /// The field (file key, column or vector) at fault.
        field: &'static str,
        /// The value found.
        value: f64,
    },
    /// `joint_min` exceeds `joint_max`.
    #[error("joint {joint}: joint_min ({}°) is greater than joint_max ({}°)", tidy(*min_deg), tidy(*max_deg))]
    LimitOrder {
        /// The 1-based joint.
        joint: usize,
        /// The lower limit (deg).
        min_deg: f64,
        /// The upper limit (deg).
        max_deg: f64,
    },
    /// The sigma is not a finite positive number.
    #[error("`sigma` = {value} is not a finite positive number")]
    BadSigma {
        /// The value found.
        value: f64,
    },
    /// The `[noise]` table is not a valid noise model.
    #[error("[noise]: {what}")]
    BadNoise {
        /// What is wrong.
        what: &'static str,
    },
    /// A region bound is not finite or is empty.
    #[error("region `{axis}` = [{lo}, {hi}] is not a finite interval with lo < hi")]
    BadRegion {
        /// The axis, `x` or `y`.
        axis: &'static str,
        /// The lower bound.
        lo: f64,
        /// The upper bound.
        hi: f64,
    },
    /// A joint map whose sense is not ±1 or whose zero angles are not finite.
    #[error("the joint map's sense must be +1 or -1 and its zero angles finite")]
    BadJointMap,
}

/// Rounds a value converted from degrees to radians and back to 9 decimals, so that
/// messages print 120°, not 119.99999999999999°.
fn tidy(v: f64) -> f64 {
    (v * 1e9).round() / 1e9
}

/// A problem with a plan, measurements or an errors vector in relation to an arm.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DataError {
    /// A parameter name the model does not have.
    #[error("unknown parameter `{name}`; this robot's are {first} … {last} ({count} names)")]
    UnknownParameter {
        /// The name given.
        name: String,
        /// The model's first parameter name.
        first: String,
        /// The model's last parameter name.
        last: String,
        /// How many the model has.
        count: usize,
    },
    /// A pose has the wrong number of joint angles.
    #[error("pose {pose}: {found} joint angles, but the arm has {expected} joints")]
    PoseWidth {
        /// The 1-based pose (data row); 0 for a value that belongs to no pose.
        pose: usize,
        /// What is expected.
        expected: usize,
        /// What was found.
        found: usize,
    },
    /// A value is NaN or infinite.
    #[error("pose {pose}: `{field}` is not finite ({value})")]
    NotFinite {
        /// The 1-based pose (data row); 0 for a value that belongs to no pose.
        pose: usize,
        /// The field (file key, column or vector) at fault.
        field: String,
        /// The value found.
        value: f64,
    },
    /// The plan or data set is empty.
    #[error("the plan has no poses")]
    Empty,
    /// A vector handed to a generic algorithm has the wrong length.
    #[error("`{field}` has {found} entries where {expected} are needed")]
    Length {
        /// Which vector.
        field: &'static str,
        /// The length needed.
        expected: usize,
        /// Its length.
        found: usize,
    },
    /// The observation covariance of a pose is not positive definite.
    #[error("pose {pose}: the observation covariance is not positive definite")]
    BadCovariance {
        /// 1-based pose.
        pose: usize,
    },
    /// An errors vector does not have one entry per link.
    #[error("`{field}` has {found} entries but the arm has {expected} links")]
    ErrorsCount {
        /// The field (file key, column or vector) at fault.
        field: &'static str,
        /// What is expected.
        expected: usize,
        /// What was found.
        found: usize,
    },
    /// A pose violates a joint limit.
    #[error("pose {pose}: q{joint} = {}° is outside the joint limits [{}°, {}°]", tidy(*value_deg), tidy(*min_deg), tidy(*max_deg))]
    OutsideLimits {
        /// The 1-based pose (data row); 0 for a value that belongs to no pose.
        pose: usize,
        /// The 1-based joint.
        joint: usize,
        /// The angle found (deg).
        value_deg: f64,
        /// The lower limit (deg).
        min_deg: f64,
        /// The upper limit (deg).
        max_deg: f64,
    },
    /// A pose puts the end-effector outside the region the measuring device sees.
    #[error("pose {pose}: the end-effector ({}, {}) is outside the [region] x ∈ [{}, {}], y ∈ [{}, {}] that the measuring device sees", tidy(point[0]), tidy(point[1]), x[0], x[1], y[0], y[1])]
    OutsideRegion {
        /// The 1-based pose (data row); 0 for a value that belongs to no pose.
        pose: usize,
        /// The nominal end-effector position.
        point: [f64; 2],
        /// The region's `[x_min, x_max]`.
        x: [f64; 2],
        /// The region's `[y_min, y_max]`.
        y: [f64; 2],
    },
    /// A pose puts a measured point outside the `[region]` box of a spatial robot.
    #[error("pose {pose}: a measured point is outside the [region] box x ∈ [{}, {}], y ∈ [{}, {}], z ∈ [{}, {}] that the measuring device sees", x[0], x[1], y[0], y[1], z[0], z[1])]
    OutsideBox {
        /// The 1-based pose (data row).
        pose: usize,
        /// The box's `[x_min, x_max]`.
        x: [f64; 2],
        /// The box's `[y_min, y_max]`.
        y: [f64; 2],
        /// The box's `[z_min, z_max]`.
        z: [f64; 2],
    },
    /// An errors value is physically impossible for the arm.
    #[error("`{field}` = {value} is impossible for this arm: {requirement}")]
    ImplausibleErrors {
        /// The field (file key, column or vector) at fault.
        field: String,
        /// The value found.
        value: f64,
        /// What the value must satisfy.
        requirement: String,
    },
    /// A sigma given on the command line or in code is not a finite positive number.
    #[error("sigma = {value} is not a finite positive number")]
    BadSigma {
        /// The value found.
        value: f64,
    },
    /// No sigma is known: neither the robot file nor the command gives one.
    #[error("no measurement sigma: give `sigma` in the robot file or --sigma on the command line")]
    NoSigma,
}

/// A problem reading or writing a file. Every variant names the file; parse errors also
/// name the line and the field.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// The operating system refused (missing file, directory, permissions).
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The file is not valid UTF-8.
    #[error("{path}:{line}: the file is not valid UTF-8 text")]
    NotUtf8 {
        /// The file.
        path: PathBuf,
        /// The 1-based line of the file.
        line: usize,
    },
    /// A TOML syntax or schema error.
    #[error("{path}:{line}:{column}: {message}")]
    Toml {
        /// The file.
        path: PathBuf,
        /// The 1-based line of the file.
        line: usize,
        /// The 1-based column.
        column: usize,
        /// The parser's message.
        message: String,
    },
    /// A planar robot was asked for, and the file describes a spatial one.
    #[error(
        "{path}: a spatial robot ({reason}), not the planar arm of model (1); the commands and `armcal.PlanarArm.from_toml` take it as it is"
    )]
    Spatial {
        /// The robot file.
        path: PathBuf,
        /// Which condition of model (1) its chain fails.
        reason: NotPlanar,
    },
    /// The TOML parsed but a value is not acceptable.
    #[error("{path}: {source}")]
    PlanarArm {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: ArmError,
    },
    /// The CSV has no header row.
    #[error("{path}: the file is empty; expected a header row `{expected}`")]
    MissingHeader {
        /// The file.
        path: PathBuf,
        /// What is expected.
        expected: String,
    },
    /// The CSV header is not the one expected.
    #[error("{path}:{line}: header `{found}` does not match the expected `{expected}`")]
    BadHeader {
        /// The file.
        path: PathBuf,
        /// The 1-based line of the file.
        line: usize,
        /// What was found.
        found: String,
        /// What is expected.
        expected: String,
    },
    /// A CSV row has the wrong number of fields.
    #[error("{path}:{line}: {found} fields, expected {expected} ({header})")]
    RowWidth {
        /// The file.
        path: PathBuf,
        /// The 1-based line of the file.
        line: usize,
        /// What was found.
        found: usize,
        /// What is expected.
        expected: usize,
        /// The expected header.
        header: String,
    },
    /// A CSV field is not a finite number.
    #[error("{path}:{line}: column {column} (`{field}`): {problem}")]
    BadField {
        /// The file.
        path: PathBuf,
        /// The 1-based line of the file.
        line: usize,
        /// The 1-based column.
        column: usize,
        /// The field (file key, column or vector) at fault.
        field: String,
        /// What is wrong with the field.
        problem: String,
    },
    /// The data rows are fine but the content does not fit the arm.
    #[error("{path}: {source}")]
    Data {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: DataError,
    },
    /// The URDF does not describe a usable serial chain.
    #[error("{path}:{line}: {source}")]
    Urdf {
        /// The file.
        path: PathBuf,
        /// The 1-based line of the element at fault (1 when none is known).
        line: usize,
        /// What is wrong.
        #[source]
        source: crate::error::urdf::UrdfError,
    },
    /// The CSV library reported a structural error.
    #[error("{path}:{line}: {message}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// The 1-based line of the file.
        line: usize,
        /// The parser's message.
        message: String,
    },
}

/// Options given to an algorithm are invalid (see the `validate()` methods).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OptionsError {
    /// A numeric option is out of its range.
    #[error("option `{name}` = {value} is out of range: {requirement}")]
    OutOfRange {
        /// The option's name.
        name: &'static str,
        /// The value found.
        value: f64,
        /// What the value must satisfy.
        requirement: &'static str,
    },
    /// Options that do not go together.
    #[error("{0}")]
    Conflict(&'static str),
}

impl OptionsError {
    /// Checks a count that must be at least 1 (iterations, starts, sweeps).
    pub fn at_least_one(name: &'static str, value: usize) -> Result<(), OptionsError> {
        if value == 0 {
            return Err(OptionsError::OutOfRange {
                name,
                value: 0.0,
                requirement: "at least 1",
            });
        }
        Ok(())
    }

    /// Checks a relative tolerance: in [ε, 1), the argmin convention of defaults from
    /// machine epsilon.
    pub fn relative_tolerance(name: &'static str, value: f64) -> Result<(), OptionsError> {
        if !(f64::EPSILON..1.0).contains(&value) {
            return Err(OptionsError::OutOfRange {
                name,
                value,
                requirement: "in [machine epsilon, 1)",
            });
        }
        Ok(())
    }
}

/// Every error of the armcal library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The arm description is invalid.
    #[error(transparent)]
    PlanarArm(#[from] ArmError),
    /// A plan, measurements or errors do not fit the arm.
    #[error(transparent)]
    Data(#[from] DataError),
    /// A file could not be read or written, or its content is invalid.
    #[error(transparent)]
    File(#[from] FileError),
    /// Options given to an algorithm are invalid.
    #[error(transparent)]
    Options(#[from] OptionsError),
    /// Targets that inverse kinematics cannot reach within the joint limits.
    #[error("{} target(s) cannot be reached within the joint limits: {}", .rows.len(), unreached_list(.rows, .residuals))]
    Unreachable {
        /// The targets' 1-based rows.
        rows: Vec<usize>,
        /// The closest distance found for each.
        residuals: Vec<f64>,
    },
    /// The plan or data do not determine every parameter.
    #[error("{0}")]
    NotIdentifiable(Box<Identifiability>),
    /// The iterative estimator stopped without converging.
    #[error("the iterative identification did not converge: {0}")]
    NotConverged(Box<TerminationReport>),
    /// The plan is so nearly singular that the estimates would be noise: cond(G) above
    /// [`crate::information::MAX_CONDITION`].
    #[error("the poses are nearly degenerate: the condition number of G is {condition:.3e} (above {limit:.0e}), so the estimates would be dominated by noise; the weakest direction is [{weakest}]; choose poses whose link orientations differ (see `armcal plan`)")]
    IllConditioned {
        /// cond(G) = λ_max/λ_min.
        condition: f64,
        /// The limit.
        limit: f64,
        /// The least identified combination of normalised parameters.
        weakest: Combination,
    },
    /// The estimate cannot describe this arm (for example |Δl_k| ≥ l_k): the data are not
    /// measurements of it, or are in another unit or frame.
    #[error("the identified errors are implausible for this arm: {parameter} = {value:.6e} for a link of nominal length {nominal}; check that the measurements are of this arm, in the robot file's unit and in its base frame (use base_offset = true for a device in its own frame)")]
    Implausible {
        /// The parameter's name, e.g. "Δl2".
        parameter: String,
        /// Its estimate.
        value: f64,
        /// The nominal length it deviates from (|value| must stay below half of it).
        nominal: f64,
    },
    /// The poses do not determine every parameter of a
    /// [`CalibrationModel`](crate::model::CalibrationModel): the rank of the whitened Jacobian stack is
    /// below p, and these combinations cannot be seen.
    #[error("{0}")]
    RankDeficient(Box<RankDeficiency>),
    /// The iterative estimator failed where the exact estimator succeeds on the same
    /// data (large errors put Gauss–Newton's nominal starting point too far away).
    #[error("the iterative estimator failed ({cause}), but the exact estimator succeeds on the same data: use it (`--method exact`); it needs no starting point and gives the global least-squares optimum")]
    IterativeFailed {
        /// What the iterative estimator reported.
        cause: Box<Error>,
    },
    /// No plan of the requested kind satisfies the constraints.
    #[error("{0}")]
    Infeasible(Infeasibility),
    /// The run was cancelled (for example by Ctrl-C) before it finished.
    #[error("cancelled before completion")]
    Cancelled,
}

impl Error {
    /// True when the error is the user's input (exit code 2 in the CLI); false when the
    /// input was valid but the result is not usable (exit code 1).
    pub fn is_input_error(&self) -> bool {
        matches!(
            self,
            Error::PlanarArm(_) | Error::Data(_) | Error::File(_) | Error::Options(_)
        )
    }
}

fn unreached_list(rows: &[usize], residuals: &[f64]) -> String {
    rows.iter()
        .zip(residuals)
        .map(|(r, d)| format!("row {r} (closest {d:.3e})"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
