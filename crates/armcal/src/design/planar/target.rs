//! The least number of poses m that reaches a target accuracy of Δl or Δθ.

use crate::design::options::*;
use crate::design::planar::designer::*;
use crate::error::infeasibility::Infeasibility;
use crate::error::{Error, OptionsError, Result};
use crate::information::Information;
use crate::model::planar::arm::PlanarArm;

/// A target accuracy: the largest standard deviations of Δl_k (length unit) and Δθ_k
/// (rad) to reach at measurement sigma σ. At least one target must be given.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AccuracyTarget {
    /// Measurement sigma σ on x and y (length unit).
    pub sigma: f64,
    /// Largest σ(Δl_k) (length unit).
    pub dl_std: Option<f64>,
    /// Largest σ(Δθ_k), in radians.
    pub dtheta_std_rad: Option<f64>,
}

/// The plan that reaches a target: its number of poses m and the designed plan.
#[derive(Debug, Clone)]
pub struct TargetPlan {
    /// The least m found.
    pub m: usize,
    /// The plan of m poses.
    pub designed: DesignedPlan,
}

/// The smallest m whose optimal plan reaches the target standard deviations at
/// measurement sigma σ: σ(Δl_k) ≤ `dl_std` and σ(Δθ_k) ≤ `dtheta_std_rad` for all k.
/// Under an optimal plan (25) gives m = ⌈(σ/X)²⌉ and ⌈(σ/(Y·l_min))²⌉; when limits
/// prevent efficiency 1 the designed plan is evaluated and m is increased until the
/// prediction meets the targets.
pub fn poses_for_target(arm: &PlanarArm, target: &AccuracyTarget, opts: &DesignOptions) -> Result<TargetPlan> {
    poses_for_target_with(arm, target, opts, &DesignHooks::default())
}

/// [`poses_for_target`] with progress and cancellation hooks.
pub fn poses_for_target_with(
    arm: &PlanarArm,
    target: &AccuracyTarget,
    opts: &DesignOptions,
    hooks: &DesignHooks,
) -> Result<TargetPlan> {
    let AccuracyTarget {
        sigma,
        dl_std,
        dtheta_std_rad: dtheta_std,
    } = *target;
    let lmin = arm.lengths().iter().copied().fold(f64::INFINITY, f64::min);
    let need = |ratio: f64| -> usize {
        let x = ratio * ratio;
        (x * (1.0 - 1e-12)).ceil() as usize
    };
    let mut m = arm.complex_params();
    for (t, name) in [(dl_std, "target_dl_std"), (dtheta_std, "target_dtheta_std")] {
        if let Some(t) = t {
            if !(t.is_finite() && t > 0.0) {
                return Err(OptionsError::OutOfRange {
                    name,
                    value: t,
                    requirement: "a finite positive number",
                }
                .into());
            }
        }
    }
    if let Some(x) = dl_std {
        m = m.max(need(sigma / x));
    }
    if let Some(y) = dtheta_std {
        m = m.max(need(sigma / (y * lmin)));
    }
    for _ in 0..20 {
        let d = design_with(arm, m, opts, hooks)?;
        let info = Information::new(arm, &d.plan);
        let cov = info.covariance(sigma).map_err(Error::NotIdentifiable)?;
        let worst_l = cov.dl_std().iter().copied().fold(0.0, f64::max);
        let worst_t = cov.dtheta_std().iter().copied().fold(0.0, f64::max);
        let mut ratio: f64 = 1.0;
        if let Some(x) = dl_std {
            ratio = ratio.max(worst_l / x);
        }
        if let Some(y) = dtheta_std {
            ratio = ratio.max(worst_t / y);
        }
        if ratio <= 1.0 + 1e-9 {
            return Ok(TargetPlan { m, designed: d });
        }
        m = ((m as f64) * ratio * ratio).ceil() as usize + 1;
    }
    Err(Error::Infeasible(Infeasibility::NoFeasiblePose))
}
