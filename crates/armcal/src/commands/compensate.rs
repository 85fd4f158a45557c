//! `compensate`: joint commands that put the real arm on targets, and their JSON
//! document.

use serde_json::{json, Value};

use super::json::{deg, num};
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
    Ok(CompensateOutcome { n: arm.n(), commands })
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

    /// The commands as a plan (rad), when every target is reached.
    pub fn plan(&self) -> Option<Plan> {
        let rows: Vec<&[f64]> = self.commands.iter().map(Command::q).collect::<Option<_>>()?;
        Plan::from_rows(self.n, &rows).ok()
    }

    /// The document of `compensate --json` (docs/formats.md): per target its row, and
    /// `q`, the k × n commands (degrees; `null` for an unreachable target).
    pub fn to_json(&self) -> Value {
        let rows: Vec<_> = self
            .commands
            .iter()
            .enumerate()
            .map(|(i, c)| match c {
                Command::Reached {
                    target,
                    q,
                    residual,
                    predicted_std,
                } => json!({
                    "row": i + 1,
                    "target": target,
                    "q": deg(q),
                    "residual": num(*residual),
                    "predicted_std": predicted_std,
                    "unreachable": null,
                }),
                Command::Unreachable { target, reason } => json!({
                    "row": i + 1,
                    "target": target,
                    "q": null,
                    "residual": null,
                    "predicted_std": null,
                    "unreachable": reason.to_string(),
                }),
            })
            .collect();
        let q: Vec<Option<Vec<f64>>> = self.commands.iter().map(|c| c.q().map(deg)).collect();
        json!({
            "n": self.n,
            "q": q,
            "targets": self.commands.len(),
            "unreachable": self.unreachable(),
            "commands": rows,
        })
    }
}
