//! Spatial `synth`: virtual measurements of a plan.

use super::identified_model::spatial_noise;
use crate::error::Result;
use crate::io::spatial_robot::{
    spatial_measurement_rows, spatial_measurements_header, SpatialMeasurements, SpatialRobot,
};
use crate::model::plan::Plan;
use crate::model::spatial::Measure;
use crate::simulation::model_simulation::synthesize_model;
use serde::Serialize;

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

/// The JSON document of a spatial `synth --json`: the measurements CSV's header and
/// rows (joints in degrees, or the length unit for prismatic ones; positions in the
/// length unit; orientations roll, pitch, yaw in degrees), with the noise used.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpatialSynthDocument {
    /// "spatial".
    pub model: &'static str,
    /// Joints n.
    pub n: usize,
    /// Poses m.
    pub m: usize,
    /// σ of each measured coordinate (length unit).
    pub sigma: f64,
    /// σ of each measured orientation angle (degrees), for a pose measurement.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sigma_angle: Option<f64>,
    /// The seed of the noise.
    pub seed: u64,
    /// `q1..qn,x1,y1,z1,…` or `q1..qn,x,y,z,roll,pitch,yaw`.
    pub header: Vec<String>,
    /// One row per pose, in the header's order.
    pub measurements: Vec<Vec<f64>>,
}

/// The document of measurements made by [`spatial_synth`] with `sigma` and `seed`.
pub fn spatial_synth_document(
    robot: &SpatialRobot,
    data: &SpatialMeasurements,
    sigma: f64,
    seed: u64,
) -> SpatialSynthDocument {
    SpatialSynthDocument {
        model: "spatial",
        n: data.plan.n(),
        m: data.plan.m(),
        sigma,
        sigma_angle: (robot.arm.measure == Measure::Pose && sigma > 0.0).then(|| robot.sigma_angle.to_degrees()),
        seed,
        header: spatial_measurements_header(&robot.arm),
        measurements: spatial_measurement_rows(&robot.arm, data),
    }
}
