//! Spatial `plan --target-dl-std X --target-dtheta-std Y`: the least number of poses m
//! whose designed plan predicts every identified length parameter to σ ≤ X and every
//! angle parameter to σ ≤ Y (degrees), at the robot's σ (or `--sigma`).
//!
//! The prediction is (16): σ_j = √(M⁻¹)_jj with M the whitened information of the
//! identified set. Replicating a plan k times divides every σ_j by √k, so a plan of m
//! poses with worst ratio r = max_j σ_j/target_j suggests m·r² poses; the search
//! designs there, then bisects between the largest m that missed and the smallest
//! that reached, designing each (a designed plan is not exactly monotone in m; the
//! answer is the least m found to reach the target).

use super::identified_model::{spatial_identified, spatial_noise};
use super::plan::{spatial_plan, SpatialPlanOutcome, SpatialPlanRequest};
use crate::error::infeasibility::Infeasibility;
use crate::error::{Error, OptionsError, Result};
use crate::information::model_information::information_matrix;
use crate::io::spatial_robot::SpatialRobot;
use crate::model::calibration_model::{CalibrationModel, ParamKind};
use crate::model::plan::Plan;
use crate::model::subset::Subset;

/// A target accuracy of the identified parameters.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SpatialTarget {
    /// Largest σ of a length parameter (length unit).
    pub length_std: Option<f64>,
    /// Largest σ of an angle parameter (degrees).
    pub angle_std_deg: Option<f64>,
    /// The measurement σ of the prediction (length unit); `None`: the robot file's.
    pub sigma: Option<f64>,
}

/// Most plans designed in one search.
const MAX_DESIGNS: usize = 16;

/// The worst ratio σ_j/target_j of a plan (module docs); infinite when it does not
/// identify the set.
fn worst_ratio<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    noise: &crate::model::observation_noise::ObservationNoise,
    target: &SpatialTarget,
) -> f64 {
    let zero = vec![0.0; model.param_count()];
    let Some(inv) = information_matrix(model, plan, &zero, Some(noise))
        .and_then(|m| m.cholesky())
        .map(|c| c.inverse())
    else {
        return f64::INFINITY;
    };
    let layout = model.layout();
    layout
        .params
        .iter()
        .enumerate()
        .filter_map(|(j, prm)| {
            let sd = inv[(j, j)].max(0.0).sqrt();
            match prm.kind {
                ParamKind::Angle => target.angle_std_deg.map(|t| sd.to_degrees() / t),
                _ => target.length_std.map(|t| sd / t),
            }
        })
        .fold(0.0, f64::max)
}

/// The least m that reaches `target` (module docs) and its plan, designed as `request`
/// asks (its `m` is ignored).
pub fn spatial_plan_for_target(
    robot: &SpatialRobot,
    request: &SpatialPlanRequest,
    target: &SpatialTarget,
) -> Result<SpatialPlanOutcome> {
    for (name, v) in [
        ("target_dl_std", target.length_std),
        ("target_dtheta_std", target.angle_std_deg),
        ("sigma", target.sigma),
    ] {
        if let Some(v) = v {
            if !(v.is_finite() && v > 0.0) {
                return Err(OptionsError::OutOfRange {
                    name,
                    value: v,
                    requirement: "a finite positive standard deviation (length unit, or degrees)",
                }
                .into());
            }
        }
    }
    if target.length_std.is_none() && target.angle_std_deg.is_none() {
        return Err(OptionsError::Conflict("give --target-dl-std, --target-dtheta-std or both").into());
    }
    let set = spatial_identified(robot, request.seed);
    let model = Subset {
        model: &robot.arm,
        kept: set.kept.clone(),
    };
    let noise = spatial_noise(robot, target.sigma.unwrap_or(robot.sigma));
    let (p, d) = (model.param_count(), model.obs_dim());
    let design = |m: usize| -> Result<(SpatialPlanOutcome, f64)> {
        let out = spatial_plan(robot, &SpatialPlanRequest { m, ..request.clone() })?;
        let r = worst_ratio(&model, &out.plan, &noise, target);
        Ok((out, r))
    };
    // The fewest poses that can identify the set, with some redundancy to start.
    let least = p.div_ceil(d).max(1);
    let mut m = (3 * p).div_ceil(2 * d).max(least);
    let mut missed = least - 1;
    let mut reached: Option<(usize, SpatialPlanOutcome)> = None;
    let mut last_miss = (m, f64::INFINITY);
    for _ in 0..MAX_DESIGNS {
        let (out, r) = design(m)?;
        if r <= 1.0 {
            reached = Some((m, out));
        } else {
            missed = missed.max(m);
            last_miss = (m, r);
        }
        let next = match &reached {
            Some((best, _)) if *best <= missed + 1 => break,
            Some((best, _)) => missed + (best - missed) / 2,
            None if r.is_finite() => ((m as f64 * r * r).ceil() as usize).max(m + 1),
            None => 2 * m,
        };
        m = next;
    }
    reached
        .map(|(_, out)| out)
        .ok_or(Error::Infeasible(Infeasibility::TargetAccuracy {
            m: last_miss.0,
            ratio: last_miss.1,
        }))
}
