//! The observability indices of a plan, on the singular values σ_1 ≥ … ≥ σ_p of the
//! stacked regressor W = [J̃(q_1); …; J̃(q_m)] with its columns scaled to unit length
//! (so that the indices do not depend on units), for comparison with the literature:
//!
//! - O1 = (σ_1·σ_2·…·σ_p)^{1/p}/√m (Borm and Menq, 1991);
//! - O2 = σ_p/σ_1, the inverse condition number (Driels and Pathre, 1990);
//! - O3 = σ_p, the minimum singular value (Nahvi, Hollerbach and Hayward, 1994);
//! - O4 = σ_p²/σ_1, the noise amplification index (Nahvi and Hollerbach, 1996).

use std::sync::atomic::AtomicBool;

use crate::information::matrix::plan_factor;
use crate::model::calibration_model::CalibrationModel;
use crate::model::observation_noise::ObservationNoise;
use crate::model::plan::Plan;

/// The four indices (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observability {
    /// O1, Borm and Menq.
    pub o1: f64,
    /// O2, Driels and Pathre.
    pub o2: f64,
    /// O3, Nahvi et al.
    pub o3: f64,
    /// O4, Nahvi and Hollerbach.
    pub o4: f64,
}

/// The singular values of the column-scaled regressor of `plan` at the nominal
/// parameters, largest first ([`crate::information::matrix::PlanFactor::unit_column_singular_values`]).
pub fn scaled_singular_values<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    noise: Option<&ObservationNoise>,
) -> Vec<f64> {
    let zero = vec![0.0; model.param_count()];
    plan_factor(model, plan, &zero, noise, &AtomicBool::new(false))
        .map(|f| f.unit_column_singular_values())
        .unwrap_or_default()
}

/// O1–O4 of `plan` (module docs).
pub fn observability<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    noise: Option<&ObservationNoise>,
) -> Observability {
    observability_of(&scaled_singular_values(model, plan, noise), plan.m())
}

/// O1–O4 from the unit-column singular values `sv` (largest first) of a plan of `m`
/// poses (module docs).
pub fn observability_of(sv: &[f64], m: usize) -> Observability {
    let p = sv.len().max(1) as f64;
    let (first, last) = (sv.first().copied().unwrap_or(0.0), sv.last().copied().unwrap_or(0.0));
    let geo = (sv.iter().map(|s| s.max(f64::MIN_POSITIVE).ln()).sum::<f64>() / p).exp();
    Observability {
        o1: geo / (m as f64).sqrt(),
        o2: if first > 0.0 { last / first } else { 0.0 },
        o3: last,
        o4: if first > 0.0 { last * last / first } else { 0.0 },
    }
}
