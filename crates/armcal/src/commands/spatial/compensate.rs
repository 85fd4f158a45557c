//! Spatial `compensate`: joint commands by inverse kinematics on the calibrated model.

use crate::compensation::inverse_kinematics::{inverse_kinematics, IkOptions, IkOutcome};
use crate::design::model_exchange::sample_allowed;
use crate::error::Result;
use crate::io::spatial_robot::SpatialRobot;
use crate::model::calibration_model::CalibrationModel;
use crate::model::spatial::Measure;
use rand::SeedableRng;

/// Joint commands that put marker 1 (or the tool frame) of the calibrated robot
/// `params` on each target (x, y, z[, rotation vector]): damped Gauss–Newton IK from
/// the middle of the joint ranges, then from 8 seeded random starts, within the limits.
pub fn spatial_compensate(
    robot: &SpatialRobot,
    params: &[f64],
    targets: &[Vec<f64>],
    seed: u64,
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
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let middle: Vec<f64> = model.joints().iter().map(|r| r.middle()).collect();
    targets
        .iter()
        .map(|t| {
            let mut best = inverse_kinematics(model, &params, t, &middle, &IkOptions::default())?;
            for _ in 0..8 {
                if best.was_successful() {
                    break;
                }
                let start = sample_allowed(model, &mut rng).unwrap_or_else(|| middle.clone());
                let next = inverse_kinematics(model, &params, t, &start, &IkOptions::default())?;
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
