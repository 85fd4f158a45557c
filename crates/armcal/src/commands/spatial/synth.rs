//! Spatial `synth`: virtual measurements of a plan.

use super::identified_model::spatial_noise;
use crate::error::Result;
use crate::io::spatial_robot::{SpatialMeasurements, SpatialRobot};
use crate::model::plan::Plan;
use crate::simulation::model_simulation::synthesize_model;

/// Simulated measurements of a plan on the robot with the true errors `truth` (the
/// full parameter vector), with noise σ (0: noise-free).
pub fn spatial_synth(
    robot: &SpatialRobot,
    plan: &Plan,
    truth: &[f64],
    sigma: f64,
    seed: u64,
) -> Result<SpatialMeasurements> {
    let mut noise = spatial_noise(robot, sigma);
    if sigma == 0.0 {
        noise.device.fill(0.0);
    }
    let mut rng = crate::simulation::streams::trial_rng(seed, 0);
    let (_, observations) = synthesize_model(&robot.arm, plan, truth, &noise, &mut rng)?;
    Ok(SpatialMeasurements {
        plan: plan.clone(),
        observations,
    })
}
