//! Typed errors of the armcal library.
//!
//! The library never prints and never decides exit codes: it returns these values and
//! the binary turns them into messages. [`Error::is_input_error`] separates bad input
//! (the user's file or arguments are wrong) from results that are not usable
//! (a plan that does not identify every parameter, an iteration that did not converge).

pub mod arm;
pub mod data;
pub mod file;
pub mod identifiability;
pub mod infeasibility;
pub mod options;
pub mod planar_chain;
pub mod shown;
pub mod termination;
pub mod urdf;

pub use arm::ArmError;
pub use data::DataError;
pub use file::FileError;
pub use options::OptionsError;
pub use shown::shown;

use crate::error::identifiability::{Combination, Identifiability, RankDeficiency};
use crate::error::infeasibility::Infeasibility;
pub use crate::error::planar_chain::NotPlanar;
use crate::error::termination::TerminationReport;

/// Every error of the armcal library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The arm description is invalid.
    #[error(transparent)]
    Arm(#[from] ArmError),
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
    /// No parameter of the robot can be identified from what it measures: every error
    /// it models leaves the observations unchanged.
    #[error("no parameter of this robot is identifiable from what it measures: every error it models leaves the observed points unchanged; check `[measure]` (is the marker on the axis of every joint?), `errors` and the URDF's lengths")]
    NothingIdentifiable,
    /// The run was cancelled (for example by Ctrl-C) before it finished.
    #[error("cancelled before completion")]
    Cancelled,
    /// An identification failed (did not converge, or is implausible), with the usual
    /// causes that the data point to, each with its number (`estimate::warnings`).
    #[error("{error}; {diagnosis}")]
    Diagnosed {
        /// The failure.
        error: Box<Error>,
        /// The diagnosis, in words.
        diagnosis: String,
    },
}

impl Error {
    /// True when the error is the user's input (exit code 2 in the CLI); false when the
    /// input was valid but the result is not usable (exit code 1).
    pub fn is_input_error(&self) -> bool {
        matches!(
            self,
            Error::Arm(_) | Error::Data(_) | Error::File(_) | Error::Options(_) | Error::NothingIdentifiable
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
