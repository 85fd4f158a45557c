//! `synth`: a virtual robot that measures a plan, and its JSON document.
//!
//! A planar arm draws iid N(0, σ²) noise on x and y, or its `[noise]` model (encoder
//! noise on the readings, an anisotropic device) (`simulation::planar::synth`); every other
//! robot the generic virtual experiment of its model (`simulation::monte_carlo`),
//! σ on the position coordinates and σ_angle on a pose's orientation. σ = 0 is
//! noise-free.

use serde::Serialize;
use serde_json::Value;

use super::json::to_value;
use super::noise::{noise_document, resolve_sigma, NoiseDocument, SigmaUse};
use crate::error::Result;
use crate::model::plan::{Measurements, Plan};
use crate::model::robot::{Errors, Robot};
use crate::simulation::monte_carlo::synthesize_model;

/// The noise of the virtual measurements.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthRequest {
    /// Noise sigma on each position coordinate (length unit; 0 for noise-free);
    /// `None`: the robot's.
    pub sigma: Option<f64>,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for SynthRequest {
    /// The CLI's defaults: the robot's sigma, seed 1.
    fn default() -> Self {
        SynthRequest { sigma: None, seed: 1 }
    }
}

/// Virtual measurements, with the noise they were drawn under.
#[derive(Debug, Clone)]
pub struct SynthOutcome {
    /// The robot, with the request's sigma in force.
    pub robot: Robot,
    /// The sigma in force.
    pub sigma: f64,
    /// The seed used.
    pub seed: u64,
    /// The measurements: the plan's poses as read by the encoders, and the observations.
    pub data: Measurements,
}

/// Measures `plan` on the robot with the true errors `truth` (module docs).
pub fn synth(robot: &Robot, plan: &Plan, truth: &Errors, request: &SynthRequest) -> Result<SynthOutcome> {
    let (robot, sigma) = resolve_sigma(request.sigma, robot, SigmaUse::NoiseFreeAllowed)?;
    robot.check_plan(plan)?;
    robot.check_params(&truth.params)?;
    let data = match robot.planar() {
        Some(arm) => {
            let truth = arm.errors_from_params(&truth.params);
            match arm.weighted_noise() {
                Some(nm) if sigma > 0.0 => crate::simulation::synthesize_noise(arm, plan, &truth, nm, request.seed)?,
                _ => crate::simulation::synthesize(arm, plan, &truth, sigma, request.seed)?,
            }
        }
        None => {
            let mut noise = robot.noise(sigma);
            if sigma == 0.0 {
                noise.device.fill(0.0);
            }
            let mut rng = crate::simulation::streams::trial_rng(request.seed, 0);
            let (_, observations) = synthesize_model(robot.model(), plan, &truth.params, &noise, &mut rng)?;
            Measurements::from_observations(plan.clone(), observations)?
        }
    };
    Ok(SynthOutcome {
        robot,
        sigma,
        seed: request.seed,
        data,
    })
}

impl SynthOutcome {
    /// The measurement rows of [`Robot::measurement_header`] in file units.
    pub fn rows(&self) -> Vec<Vec<f64>> {
        self.robot.measurement_rows(&self.data)
    }

    /// The measurements as CSV.
    pub fn csv(&self) -> String {
        crate::io::robot_measurements_csv(&self.robot, &self.data)
    }

    /// The document of `synth --json`.
    pub fn document(&self) -> SynthDocument {
        SynthDocument {
            model: self.robot.kind(),
            n: self.robot.joint_count(),
            m: self.data.plan.m(),
            sigma: self.sigma,
            sigma_angle: self
                .robot
                .sigma_angle()
                .filter(|_| self.sigma > 0.0)
                .map(f64::to_degrees),
            seed: self.seed,
            noise: noise_document(&self.robot, self.sigma),
            header: self.robot.measurement_header(),
            measurements: self.rows(),
        }
    }

    /// [`SynthOutcome::document`] as JSON (docs/formats.md).
    pub fn to_json(&self) -> Value {
        to_value(&self.document())
    }
}

/// The document of `synth --json` (docs/formats.md): the virtual measurements.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SynthDocument {
    /// "planar" or "spatial".
    pub model: &'static str,
    /// Joints n.
    pub n: usize,
    /// Poses m.
    pub m: usize,
    /// Noise sigma (length unit).
    pub sigma: f64,
    /// Noise sigma of each orientation angle (degrees), for a pose measurement.
    pub sigma_angle: Option<f64>,
    /// Seed.
    pub seed: u64,
    /// The noise model.
    pub noise: NoiseDocument,
    /// The measurement columns.
    pub header: Vec<String>,
    /// One row per pose, in the header's order.
    pub measurements: Vec<Vec<f64>>,
}
