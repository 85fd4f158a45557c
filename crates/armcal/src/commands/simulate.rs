//! `simulate`: the Monte Carlo spread of identified errors, and its JSON document.

use std::sync::atomic::AtomicBool;

use serde_json::{json, Value};

use super::json::deg;
use super::noise::{noise_json, resolve_sigma, SigmaUse};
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
    /// The document of `simulate --json` (docs/formats.md).
    pub fn to_json(&self) -> Value {
        let r = &self.result;
        let c = &r.predicted.covariance;
        json!({
            "trials": r.options.trials,
            "seed": r.options.seed,
            "sigma": r.sigma,
            "method": r.options.method.name(),
            "dl_std": r.dl_std,
            "dtheta_std": deg(&r.dtheta_std),
            "dq_std": deg(&r.dq_std),
            "dl_bias": r.dl_bias,
            "dtheta_bias": deg(&r.dtheta_bias),
            "dq_bias": deg(&r.dq_bias),
            "base_std": r.base_std,
            "not_converged": r.not_converged,
            "mean_iterations": r.mean_iterations,
            "noise": noise_json(&self.arm, self.sigma),
            "predicted": {
                "dl_std": c.dl_std(),
                "dtheta_std": deg(&c.dtheta_std()),
                "dq_std": deg(&c.dq_std()),
                "base_std": c.base_std(),
            },
        })
    }
}
