//! `simulate`: the Monte Carlo spread of identified errors on any robot, beside the
//! prediction, and its JSON document.
//!
//! A planar arm runs its fixed-plan complex solver (`simulation::planar::monte_carlo`,
//! the exact or the iterative estimator); every other robot the generic Monte Carlo of
//! its identified set (`simulation::monte_carlo`: each trial the Gauss–Newton fit
//! to its noisy data, started at the truth).

use std::sync::atomic::AtomicBool;

use serde::Serialize;
use serde_json::Value;

use super::identified::{identified_set, IDENTIFIABILITY_SEED};
use super::json::{deg, to_value};
use super::noise::{noise_document, resolve_sigma, NoiseDocument, SigmaUse};
use crate::error::{OptionsError, Result};
use crate::estimate::{IterativeOptions, Method};
use crate::information::Covariance;
use crate::model::calibration_model::CalibrationModel;
use crate::model::plan::Plan;
use crate::model::robot::{Errors, Robot};
use crate::model::subset::Subset;
use crate::simulation::monte_carlo::{simulate_model, ModelSimulationOptions};
use crate::simulation::{SimulationOptions, SimulationResult};

/// The noise and the trials of a Monte Carlo run.
#[derive(Debug, Clone)]
pub struct SimulateRequest {
    /// Noise sigma on each position coordinate (length unit); `None`: the robot's.
    pub sigma: Option<f64>,
    /// Trials N.
    pub trials: usize,
    /// Seed of the noise streams.
    pub seed: u64,
    /// The estimator; `None`: exact for a planar arm, iterative otherwise.
    pub method: Option<Method>,
    /// Options of the iterative estimator.
    pub iterative: IterativeOptions,
}

impl Default for SimulateRequest {
    /// The CLI's defaults: the robot's sigma, 10000 trials, seed 2011.
    fn default() -> Self {
        SimulateRequest {
            sigma: None,
            trials: 10_000,
            seed: 2011,
            method: None,
            iterative: IterativeOptions::default(),
        }
    }
}

pub use crate::limits::MAX_TRIALS;

impl SimulateRequest {
    /// Checks the request against the robot: at least 2 trials and at most
    /// [`MAX_TRIALS`], and the exact estimator only for a planar arm.
    pub fn validate(&self, robot: &Robot) -> Result<(), OptionsError> {
        if self.trials < 2 || self.trials > MAX_TRIALS {
            return Err(OptionsError::OutOfRange {
                name: "trials",
                value: self.trials as f64,
                requirement: "between 2 and 100000000",
            });
        }
        if self.method == Some(Method::Exact) && robot.planar().is_none() {
            return Err(OptionsError::Conflict(
                "--method exact is the planar arm's estimator; this robot is identified by Gauss–Newton (--method iterative, the default)",
            ));
        }
        self.iterative.validate()
    }
}

/// One parameter's Monte Carlo statistics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpreadDocument {
    /// The name ([`Robot::parameters`]).
    pub name: String,
    /// Mean of π̂ − π*.
    pub bias: f64,
    /// Standard deviation over the trials.
    pub std: f64,
    /// The predicted standard deviation.
    pub predicted_std: f64,
}

/// A Monte Carlo run, with the robot and sigma it used.
#[derive(Debug, Clone)]
pub struct SimulateOutcome {
    /// The robot, with the request's sigma in force.
    pub robot: Robot,
    /// The plan.
    pub plan: Plan,
    /// The sigma in force.
    pub sigma: f64,
    /// Trials asked for.
    pub trials: usize,
    /// The seed.
    pub seed: u64,
    /// The estimator's name.
    pub method: &'static str,
    /// A planar arm's spreads, biases and predicted covariance.
    pub planar: Option<SimulationResult>,
    /// Every identified parameter's spread beside its prediction.
    pub parameters: Vec<SpreadDocument>,
    /// Trials whose fit failed (did not converge, or was rank deficient).
    pub not_converged: usize,
    /// Mean iterations per trial, when the estimator counts them.
    pub mean_iterations: Option<f64>,
}

/// Runs the Monte Carlo of `plan` on the robot with errors `truth` at the sigma in
/// force (module docs). `progress` receives the number of trials finished since its
/// last call; `cancel` stops the run ([`crate::Error::Cancelled`]).
pub fn simulate(
    robot: &Robot,
    plan: &Plan,
    truth: &Errors,
    request: &SimulateRequest,
    progress: &(dyn Fn(usize) + Sync),
    cancel: &AtomicBool,
) -> Result<SimulateOutcome> {
    request.validate(robot)?;
    let (robot, sigma) = resolve_sigma(request.sigma, &robot.with_payloads_of(plan), SigmaUse::Positive)?;
    robot.check_plan(plan)?;
    robot.check_params(&truth.params)?;
    let params = robot.parameters();
    if let Some(arm) = robot.planar() {
        let method = request.method.unwrap_or(Method::Exact);
        let options = SimulationOptions {
            trials: request.trials,
            seed: request.seed,
            method,
            iterative: request.iterative,
        };
        let g = arm.errors_from_params(&truth.params);
        let r = crate::simulation::simulate(arm, plan, &g, sigma, &options, progress, cancel)?;
        let c = &r.predicted.covariance;
        let n = arm.n();
        let mut parameters = Vec::with_capacity(params.len());
        let predicted_dq = c.dq_std();
        for k in 0..n {
            parameters.push(SpreadDocument {
                name: params[k].name.clone(),
                bias: r.dl_bias[k],
                std: r.dl_std[k],
                predicted_std: c.dl_std()[k],
            });
        }
        for k in 0..n {
            parameters.push(SpreadDocument {
                name: params[n + k].name.clone(),
                bias: (arm.offset_sign(k) * r.dq_bias[k]).to_degrees(),
                std: r.dq_std[k].to_degrees(),
                predicted_std: predicted_dq[k].to_degrees(),
            });
        }
        if let (Some(b), Some(s), Some(ps)) = (r.base_bias, r.base_std, c.base_std()) {
            for a in 0..2 {
                parameters.push(SpreadDocument {
                    name: params[2 * n + a].name.clone(),
                    bias: b[a],
                    std: s[a],
                    predicted_std: ps[a],
                });
            }
        }
        return Ok(SimulateOutcome {
            plan: plan.clone(),
            sigma,
            trials: request.trials,
            seed: request.seed,
            method: method.name(),
            not_converged: r.not_converged,
            mean_iterations: Some(r.mean_iterations),
            planar: Some(r),
            parameters,
            robot,
        });
    }
    let set = identified_set(&robot, IDENTIFIABILITY_SEED)?;
    let model = Subset {
        model: robot.model(),
        kept: set.kept.clone(),
    };
    let noise = robot.noise(sigma);
    // The truth's parameters held at zero are dropped: the truth lies in the set.
    let kept_truth: Vec<f64> = set.kept.iter().map(|&k| truth.params[k]).collect();
    let options = ModelSimulationOptions {
        trials: request.trials,
        seed: request.seed,
        iterative: request.iterative,
    };
    let s = simulate_model(&model, plan, &kept_truth, &noise, &options, progress, cancel)?;
    let layout = model.layout();
    let parameters = layout
        .params
        .iter()
        .enumerate()
        .map(|(j, prm)| SpreadDocument {
            name: prm.name.clone(),
            bias: Robot::shown(prm.kind, s.bias[j]),
            std: Robot::shown(prm.kind, s.std[j]),
            predicted_std: Robot::shown(prm.kind, s.predicted_std[j]),
        })
        .collect();
    Ok(SimulateOutcome {
        plan: plan.clone(),
        sigma,
        trials: request.trials,
        seed: request.seed,
        method: "iterative",
        planar: None,
        parameters,
        not_converged: s.failed,
        mean_iterations: None,
        robot,
    })
}

impl SimulateOutcome {
    /// The document of `simulate --json`.
    pub fn document(&self) -> SimulateDocument {
        let r = self.planar.as_ref();
        let arm = self.robot.planar();
        let c: Option<&Covariance> = r.map(|r| &r.predicted.covariance);
        SimulateDocument {
            model: self.robot.kind(),
            n: self.robot.joint_count(),
            m: self.plan.m(),
            trials: self.trials,
            seed: self.seed,
            sigma: self.sigma,
            method: self.method,
            dl_std: r.map(|r| r.dl_std.clone()),
            dtheta_std: r.map(|r| deg(&r.dtheta_std)),
            dq_std: r.map(|r| deg(&r.dq_std)),
            dl_bias: r.map(|r| r.dl_bias.clone()),
            // Under a joint map the biases are the URDF readings' (`model::planar::joint_map`).
            dtheta_bias: r
                .zip(arm)
                .map(|(r, a)| deg(&a.orientations_in_readings(&r.dtheta_bias))),
            dq_bias: r.zip(arm).map(|(r, a)| deg(&a.offsets_in_readings(&r.dq_bias))),
            base_std: r.and_then(|r| r.base_std),
            not_converged: self.not_converged,
            failed: self.not_converged,
            mean_iterations: self.mean_iterations,
            noise: noise_document(&self.robot, self.sigma),
            predicted: PredictedStdDocument {
                dl_std: c.map(Covariance::dl_std),
                dtheta_std: c.map(|c| deg(&c.dtheta_std())),
                dq_std: c.map(|c| deg(&c.dq_std())),
                base_std: c.and_then(Covariance::base_std),
                parameters: self
                    .parameters
                    .iter()
                    .map(|p| super::prediction::ParamStd {
                        name: p.name.clone(),
                        std: p.predicted_std,
                    })
                    .collect(),
            },
            parameters: self.parameters.clone(),
        }
    }

    /// [`SimulateOutcome::document`] as JSON (docs/formats.md).
    pub fn to_json(&self) -> Value {
        to_value(&self.document())
    }
}

/// The predicted standard deviations of `simulate --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PredictedStdDocument {
    /// σ(Δl_k) (planar arms).
    pub dl_std: Option<Vec<f64>>,
    /// σ(Δθ_k) (deg).
    pub dtheta_std: Option<Vec<f64>>,
    /// σ(Δq_k) (deg).
    pub dq_std: Option<Vec<f64>>,
    /// σ(x₀), σ(y₀), when identified.
    pub base_std: Option<[f64; 2]>,
    /// Every identified parameter's predicted σ.
    pub parameters: Vec<super::prediction::ParamStd>,
}

/// The document of `simulate --json` (docs/formats.md): the spread of the identified
/// errors over the trials beside the prediction. The same keys for every robot, `null`
/// where a key does not apply.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimulateDocument {
    /// "planar" or "spatial".
    pub model: &'static str,
    /// Joints n.
    pub n: usize,
    /// Poses m.
    pub m: usize,
    /// Trials N.
    pub trials: usize,
    /// Seed of the noise streams.
    pub seed: u64,
    /// Noise sigma (length unit).
    pub sigma: f64,
    /// `"exact"` or `"iterative"`.
    pub method: &'static str,
    /// Standard deviation of Δl_k over the trials.
    pub dl_std: Option<Vec<f64>>,
    /// Standard deviation of Δθ_k (deg).
    pub dtheta_std: Option<Vec<f64>>,
    /// Standard deviation of Δq_k (deg).
    pub dq_std: Option<Vec<f64>>,
    /// Mean of Δl̂_k − Δl_k.
    pub dl_bias: Option<Vec<f64>>,
    /// Mean of Δθ̂_k − Δθ_k (deg).
    pub dtheta_bias: Option<Vec<f64>>,
    /// Mean of Δq̂_k − Δq_k (deg).
    pub dq_bias: Option<Vec<f64>>,
    /// Standard deviation of (x₀, y₀), when identified.
    pub base_std: Option<[f64; 2]>,
    /// Trials whose estimator did not converge (or failed).
    pub not_converged: usize,
    /// The same count (the name spatial documents used).
    pub failed: usize,
    /// Mean iterations per trial.
    pub mean_iterations: Option<f64>,
    /// The noise model.
    pub noise: NoiseDocument,
    /// The predicted standard deviations.
    pub predicted: PredictedStdDocument,
    /// Every identified parameter's bias and spread beside its prediction.
    pub parameters: Vec<SpreadDocument>,
}
