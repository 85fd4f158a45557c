//! `simulate`: the Monte Carlo spread of identified errors, and its JSON document.

use std::sync::atomic::AtomicBool;

use serde::Serialize;
use serde_json::Value;

use super::json::{deg, to_value, StdDocument};
use super::noise::{noise_document, resolve_sigma, NoiseDocument, SigmaUse};
use crate::error::Result;
use crate::simulation::{SimulationOptions, SimulationResult};
use crate::{Arm, GeometricErrors, Plan};

/// The noise and the trials of a Monte Carlo run.
#[derive(Debug, Clone, Default)]
pub struct SimulateRequest {
    /// Noise sigma on x and y (length unit); `None`: the robot's.
    pub sigma: Option<f64>,
    /// Trials, seed and estimator.
    pub options: SimulationOptions,
}

/// The document of `simulate --json` (docs/formats.md): the spread of the identified
/// errors over the trials beside the prediction σ²(ΣJᵀJ)⁻¹ (16). Angles in degrees.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimulateDocument {
    /// "planar": the planar arm of model (1) (a robot file or a planar URDF chain).
    pub model: &'static str,
    /// Trials N.
    pub trials: usize,
    /// Seed of the noise streams.
    pub seed: u64,
    /// Noise sigma (length unit).
    pub sigma: f64,
    /// `"exact"` or `"iterative"`.
    pub method: &'static str,
    /// Standard deviation of Δl_k over the trials.
    pub dl_std: Vec<f64>,
    /// Standard deviation of Δθ_k (deg).
    pub dtheta_std: Vec<f64>,
    /// Standard deviation of Δq_k (deg).
    pub dq_std: Vec<f64>,
    /// Mean of Δl̂_k − Δl_k.
    pub dl_bias: Vec<f64>,
    /// Mean of Δθ̂_k − Δθ_k (deg).
    pub dtheta_bias: Vec<f64>,
    /// Mean of Δq̂_k − Δq_k (deg).
    pub dq_bias: Vec<f64>,
    /// Standard deviation of (x₀, y₀), when identified.
    pub base_std: Option<[f64; 2]>,
    /// Trials in which the estimator did not converge.
    pub not_converged: usize,
    /// Mean iterations per trial.
    pub mean_iterations: f64,
    /// The noise model.
    pub noise: NoiseDocument,
    /// The predicted standard deviations.
    pub predicted: StdDocument,
}

/// A Monte Carlo run, with the arm and sigma it used.
#[derive(Debug, Clone)]
pub struct SimulateOutcome {
    /// The arm, with the request's sigma in force.
    pub arm: Arm,
    /// The sigma in force.
    pub sigma: f64,
    /// The spreads, biases and the predicted covariance.
    pub result: SimulationResult,
}

/// Runs [`crate::simulation::simulate`] at the sigma in force. `progress` receives the
/// number of trials finished since its last call; `cancel` stops the run
/// ([`crate::Error::Cancelled`]).
pub fn simulate(
    arm: &Arm,
    plan: &Plan,
    truth: &GeometricErrors,
    request: &SimulateRequest,
    progress: &(dyn Fn(usize) + Sync),
    cancel: &AtomicBool,
) -> Result<SimulateOutcome> {
    let (arm, sigma) = resolve_sigma(request.sigma, arm, SigmaUse::Positive)?;
    let result = crate::simulation::simulate(&arm, plan, truth, sigma, &request.options, progress, cancel)?;
    Ok(SimulateOutcome { arm, sigma, result })
}

impl SimulateOutcome {
    /// The document of `simulate --json`.
    pub fn document(&self) -> SimulateDocument {
        let r = &self.result;
        let c = &r.predicted.covariance;
        // Under a joint map the biases are the URDF readings' (`model::joint_map`).
        let dtheta_bias = deg(&self.arm.orientations_in_readings(&r.dtheta_bias));
        let dq_bias = deg(&self.arm.offsets_in_readings(&r.dq_bias));
        SimulateDocument {
            model: "planar",
            trials: r.options.trials,
            seed: r.options.seed,
            sigma: r.sigma,
            method: r.options.method.name(),
            dl_std: r.dl_std.clone(),
            dtheta_std: deg(&r.dtheta_std),
            dq_std: deg(&r.dq_std),
            dl_bias: r.dl_bias.clone(),
            dtheta_bias,
            dq_bias,
            base_std: r.base_std,
            not_converged: r.not_converged,
            mean_iterations: r.mean_iterations,
            noise: noise_document(&self.arm, self.sigma),
            predicted: StdDocument::of(c),
        }
    }

    /// [`SimulateOutcome::document`] as JSON (docs/formats.md).
    pub fn to_json(&self) -> Value {
        to_value(&self.document())
    }
}
