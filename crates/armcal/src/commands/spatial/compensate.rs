//! Spatial `compensate`: joint commands by inverse kinematics on the calibrated model.

use crate::compensation::inverse_kinematics::{inverse_kinematics, IkOptions, IkOutcome};
use crate::compensation::orientation_weight::OrientationWeighted;
use crate::design::model_exchange::sample_allowed;
use crate::error::{OptionsError, Result};
use crate::io::spatial_robot::SpatialRobot;
use crate::model::calibration_model::CalibrationModel;
use crate::model::spatial::Measure;
use rand::SeedableRng;

/// Options of a spatial `compensate`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpatialCompensateOptions {
    /// Accept a command when the position error is at most this (length unit), and
    /// for a pose target L·‖Δρ‖ too, L the arm's length scale (the rotation error as
    /// the displacement it causes at that distance). `None`: ε^{3/4}·L ≈ 1.8e-12·L.
    pub tolerance: Option<f64>,
    /// Seeded random starts after the middle of the ranges.
    pub extra_starts: usize,
    /// Seed of the starts.
    pub seed: u64,
}

impl Default for SpatialCompensateOptions {
    fn default() -> Self {
        SpatialCompensateOptions {
            tolerance: None,
            // A 6R arm's pose has up to 16 branches; local solves from 8 random starts
            // missed one target in 6 on the UR5 (tests/spatial.rs), 32 reached all.
            extra_starts: 32,
            seed: 1,
        }
    }
}

/// Joint commands that put marker 1 (or the tool frame) of the calibrated robot
/// `params` on each target (x, y, z[, rotation vector]): damped Gauss–Newton IK from
/// the middle of the joint ranges, then from seeded random starts, within the limits.
/// A pose target's rotation error is weighed by the length scale L
/// ([`OrientationWeighted`]), so that one tolerance bounds ‖Δt‖ and L·‖Δρ‖.
pub fn spatial_compensate(
    robot: &SpatialRobot,
    params: &[f64],
    targets: &[Vec<f64>],
    options: &SpatialCompensateOptions,
) -> Result<Vec<IkOutcome>> {
    let arm = &robot.arm;
    // Marker 1 only: a one-marker view of the arm.
    let single = match &arm.measure {
        Measure::Position { markers } if markers.len() > 1 => {
            let mut a = arm.clone();
            a.measure = Measure::Position {
                markers: vec![markers[0]],
            };
            Some(a)
        }
        _ => None,
    };
    let model = single.as_ref().unwrap_or(arm);
    let params: Vec<f64> = match &single {
        Some(one) => {
            // Drop the other markers' offsets.
            let keep = one.param_count();
            params[..keep].to_vec()
        }
        None => params.to_vec(),
    };
    let length = model.length_scale();
    let ik = IkOptions {
        tolerance: options.tolerance.map_or(IkOptions::default().tolerance, |t| t / length),
        ..IkOptions::default()
    };
    if let Some(t) = options.tolerance {
        if !(t.is_finite() && t > 0.0 && ik.validate().is_ok()) {
            return Err(OptionsError::OutOfRange {
                name: "tolerance",
                value: t,
                requirement: "a length between ε·L and L, L the arm's length scale",
            }
            .into());
        }
    }
    if model.measure == Measure::Pose {
        let weighted = OrientationWeighted { model, length };
        let targets: Vec<Vec<f64>> = targets.iter().map(|t| weighted.weigh_target(t)).collect();
        solve_all(&weighted, &params, &targets, &ik, options)
    } else {
        solve_all(model, &params, targets, &ik, options)
    }
}

/// Every target from the middle of the ranges, then from seeded random starts until
/// one reaches it (else the closest found).
fn solve_all<M: CalibrationModel + ?Sized>(
    model: &M,
    params: &[f64],
    targets: &[Vec<f64>],
    ik: &IkOptions,
    options: &SpatialCompensateOptions,
) -> Result<Vec<IkOutcome>> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(options.seed);
    let middle: Vec<f64> = model.joints().iter().map(|r| r.middle()).collect();
    targets
        .iter()
        .map(|t| {
            let mut best = inverse_kinematics(model, params, t, &middle, ik)?;
            for _ in 0..options.extra_starts {
                if best.was_successful() {
                    break;
                }
                let start = sample_allowed(model, &mut rng).unwrap_or_else(|| middle.clone());
                let next = inverse_kinematics(model, params, t, &start, ik)?;
                let better = match (&next, &best) {
                    (IkOutcome::Reached { .. }, _) => true,
                    (IkOutcome::Unreached { residual: a, .. }, IkOutcome::Unreached { residual: b, .. }) => a < b,
                    _ => false,
                };
                if better {
                    best = next;
                }
            }
            Ok(best)
        })
        .collect()
}
