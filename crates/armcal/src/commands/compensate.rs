//! `compensate`: joint commands that put the real arm on targets, and their JSON
//! document.

use serde::Serialize;
use serde_json::Value;

use super::json::{deg, to_value};
use crate::compensation::{Command, CompensationOptions};
use crate::error::Result;
use crate::{Arm, Covariance, GeometricErrors, Plan};

/// The targets and how precisely to reach them.
#[derive(Debug, Clone, Default)]
pub struct CompensateRequest {
    /// Target positions (x, y) in the base frame (length unit).
    pub targets: Vec<[f64; 2]>,
    /// Seed postures, one per target (rad); the command nearest each is chosen.
    pub seeds: Option<Vec<Vec<f64>>>,
    /// The covariance of the identified errors, for the predicted accuracy of each
    /// command.
    pub covariance: Option<Covariance>,
    /// Tolerance and search effort.
    pub options: CompensationOptions,
}

/// One command per target, in order.
#[derive(Debug, Clone)]
pub struct CompensateOutcome {
    /// The arm's joint count.
    pub n: usize,
    /// The arm (its joint map turns the commands into the URDF's readings).
    pub arm: Arm,
    /// The commands, or why a target cannot be reached.
    pub commands: Vec<Command>,
}

/// Solves the calibrated inverse kinematics for every target
/// ([`crate::compensation::compensate`]).
pub fn compensate(arm: &Arm, errors: &GeometricErrors, request: &CompensateRequest) -> Result<CompensateOutcome> {
    let commands = crate::compensation::compensate(
        arm,
        errors,
        &request.targets,
        request.seeds.as_deref(),
        request.covariance.as_ref(),
        &request.options,
    )?;
    Ok(CompensateOutcome {
        n: arm.n(),
        arm: arm.clone(),
        commands,
    })
}

impl CompensateOutcome {
    /// How many targets cannot be reached.
    pub fn unreachable(&self) -> usize {
        self.commands.iter().filter(|c| c.q().is_none()).count()
    }

    /// One line per unreachable target: `row i: target (x, y) is unreachable: reason`.
    pub fn unreachable_rows(&self) -> Vec<String> {
        self.commands
            .iter()
            .enumerate()
            .filter_map(|(i, c)| match c {
                Command::Unreachable { target, reason } => Some(format!(
                    "row {}: target ({}, {}) is unreachable: {reason}",
                    i + 1,
                    target[0],
                    target[1]
                )),
                Command::Reached { .. } => None,
            })
            .collect()
    }

    /// A command as the URDF's readings under a joint map (rad).
    pub fn file_pose(&self, q: &[f64]) -> Vec<f64> {
        self.arm.readings_of_angles(q)
    }

    /// The commands as a plan (rad, model angles: write it with
    /// [`crate::io::plan_to_csv`]), when every target is reached.
    pub fn plan(&self) -> Option<Plan> {
        let rows: Vec<&[f64]> = self.commands.iter().map(Command::q).collect::<Option<_>>()?;
        Plan::from_rows(self.n, &rows).ok()
    }

    /// The document of `compensate --json` (docs/formats.md): per target its row, and
    /// `q`, the k × n commands (degrees; `null` for an unreachable target).
    pub fn to_json(&self) -> Value {
        to_value(&self.document())
    }

    /// The document of `compensate --json`.
    pub fn document(&self) -> CompensateDocument {
        let commands = self
            .commands
            .iter()
            .enumerate()
            .map(|(i, c)| match c {
                Command::Reached {
                    target,
                    q,
                    residual,
                    predicted_std,
                } => CommandDocument {
                    row: i + 1,
                    target: *target,
                    q: Some(deg(&self.file_pose(q))),
                    residual: Some(*residual),
                    predicted_std: *predicted_std,
                    unreachable: None,
                },
                Command::Unreachable { target, reason } => CommandDocument {
                    row: i + 1,
                    target: *target,
                    q: None,
                    residual: None,
                    predicted_std: None,
                    unreachable: Some(reason.to_string()),
                },
            })
            .collect();
        CompensateDocument {
            model: "planar",
            n: self.n,
            q: self.commands.iter().map(|c| c.q().map(deg)).collect(),
            targets: self.commands.len(),
            unreachable: self.unreachable(),
            commands,
        }
    }
}

/// The document of `compensate --json` (docs/formats.md).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CompensateDocument {
    /// "planar": the planar arm of model (1) (a robot file or a planar URDF chain).
    pub model: &'static str,
    /// Joints n.
    pub n: usize,
    /// The k × n commands (deg); `null` for an unreachable target.
    pub q: Vec<Option<Vec<f64>>>,
    /// Targets k.
    pub targets: usize,
    /// Unreachable targets.
    pub unreachable: usize,
    /// One entry per target.
    pub commands: Vec<CommandDocument>,
}

/// One target of `compensate --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CommandDocument {
    /// 1-based row of the targets file.
    pub row: usize,
    /// The target (x, y).
    pub target: [f64; 2],
    /// The commands (deg), when reached.
    pub q: Option<Vec<f64>>,
    /// Distance from the calibrated model's position to the target.
    pub residual: Option<f64>,
    /// Predicted standard deviation of the reached position, with a covariance.
    pub predicted_std: Option<f64>,
    /// Why the target cannot be reached, when it cannot.
    pub unreachable: Option<String>,
}
