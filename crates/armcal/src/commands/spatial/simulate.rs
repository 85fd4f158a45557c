//! Spatial `simulate`: Monte Carlo against the predicted covariance.

use super::identified_model::{shown, spatial_identified, spatial_noise};
use crate::error::Result;
use crate::io::spatial_robot::SpatialRobot;
use crate::model::calibration_model::CalibrationModel;
use crate::model::plan::Plan;
use crate::model::subset::Subset;
use crate::simulation::model_simulation::{simulate_model, ModelSimulationOptions};
use serde::Serialize;
use std::sync::atomic::AtomicBool;

/// One parameter's Monte Carlo statistics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpreadDocument {
    /// The name.
    pub name: String,
    /// Mean of π̂ − π*.
    pub bias: f64,
    /// Standard deviation over the trials.
    pub std: f64,
    /// The predicted √(M⁻¹)_jj.
    pub predicted_std: f64,
}

/// The JSON document of a spatial `simulate`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpatialSimulateDocument {
    /// "spatial".
    pub model: &'static str,
    /// Joints.
    pub n: usize,
    /// Poses.
    pub m: usize,
    /// Successful trials.
    pub trials: usize,
    /// Failed trials.
    pub failed: usize,
    /// Per identified parameter.
    pub parameters: Vec<SpreadDocument>,
}

/// Monte Carlo of a spatial plan: `trials` virtual experiments on the robot with
/// errors `truth` (full vector; its fixed entries are dropped: the truth lies in the
/// identified set), each identified by Gauss–Newton.
pub fn spatial_simulate(
    robot: &SpatialRobot,
    plan: &Plan,
    truth: &[f64],
    sigma: f64,
    options: &ModelSimulationOptions,
    progress: &(dyn Fn(usize) + Sync),
    cancel: &AtomicBool,
) -> Result<SpatialSimulateDocument> {
    let set = spatial_identified(robot, options.seed);
    let model = Subset {
        model: &robot.arm,
        kept: set.kept.clone(),
    };
    let noise = spatial_noise(robot, sigma);
    let kept_truth: Vec<f64> = set.kept.iter().map(|&k| truth[k]).collect();
    let s = simulate_model(&model, plan, &kept_truth, &noise, options, progress, cancel)?;
    let layout = model.layout();
    Ok(SpatialSimulateDocument {
        model: "spatial",
        n: plan.n(),
        m: plan.m(),
        trials: s.trials,
        failed: s.failed,
        parameters: layout
            .params
            .iter()
            .enumerate()
            .map(|(j, prm)| SpreadDocument {
                name: prm.name.clone(),
                bias: shown(prm.kind, s.bias[j]),
                std: shown(prm.kind, s.std[j]),
                predicted_std: shown(prm.kind, s.predicted_std[j]),
            })
            .collect(),
    })
}
