//! Identification of the geometric errors from measurements: the exact complex linear
//! least-squares solution (docs/theory.md §2) and the paper's iterative algorithm (§III,
//! Steps 1–5, eqs. (6)–(11)).
//!
//! Both minimise F = Σ_i ‖P_i − f(Q_i, ΔΠ)‖² of eq. (3). Written with complex link
//! vectors z_k = (l_k + Δl_k)e^{iΔθ_k}, the model is u_i = Σ_k E_ik z_k (+ z₀), linear in
//! z, so the exact estimator solves one linear least-squares problem by QR and reads
//! Δl_k = |z_k| − l_k, Δθ_k = arg z_k. The iterative estimator linearises (6) at the
//! current estimate and repeats the linear solve (11) until the step is negligible.

pub mod conventions;
pub mod diagnostics;
pub mod identification;
pub mod iterative;
pub mod planar;
pub(crate) mod preconditioned;
pub mod prior;
pub mod report;
pub mod robust;
pub mod validation;
pub mod warnings;

pub use identification::{
    check_identifiable, Identification, IterativeOptions, Method, Termination, TerminationReport, MAX_CONDITION,
};
pub use iterative::{fit, fit_map_with, identify_iterative, Fit};
pub use planar::exact::{estimate_exact, identify_exact, Estimate};

use crate::error::{Error, Result};
use crate::model::plan::Measurements;
use crate::model::planar::arm::PlanarArm;

/// Identifies the errors with the chosen method.
pub fn identify(
    arm: &PlanarArm,
    data: &Measurements,
    method: Method,
    options: &IterativeOptions,
) -> Result<Identification> {
    match method {
        Method::Exact => identify_exact(arm, data),
        // Gauss–Newton from the nominal arm can fail on large errors where the exact
        // estimator, which needs no starting point, does not: say so rather than blame
        // the data.
        Method::Iterative => match identify_iterative(arm, data, options) {
            Err(e @ (Error::NotConverged(_) | Error::Implausible { .. })) if identify_exact(arm, data).is_ok() => {
                Err(Error::IterativeFailed { cause: Box::new(e) })
            }
            r => r,
        },
    }
}
