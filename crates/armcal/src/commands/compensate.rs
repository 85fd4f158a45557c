//! `compensate`: joint commands that put the calibrated robot on targets, and their
//! JSON document.
//!
//! A planar arm's targets are solved by its complete search within the joint limits,
//! which proves a target unreachable when it is (`compensation`); every other robot's
//! by damped Gauss–Newton inverse kinematics on its calibrated model
//! (`compensation::inverse_kinematics`) from the middle of the joint ranges, then from
//! seeded random starts. The document has one shape for every robot, with a `null`
//! command for a target that cannot be reached; it is always complete, and the
//! front ends exit 1 when any target is unreachable.

use nalgebra::DMatrix;
use rand::SeedableRng;
use serde::Serialize;
use serde_json::Value;

use super::json::to_value;
use crate::compensation::inverse_kinematics::{inverse_kinematics, IkOptions, IkOutcome};
use crate::compensation::orientation_weight::OrientationWeighted;
use crate::compensation::{Command, CompensationOptions};
use crate::design::exchange::sample_allowed;
use crate::error::{OptionsError, Result};
use crate::io::TargetList;
use crate::model::calibration_model::CalibrationModel;
use crate::model::robot::{Errors, Robot};
use crate::model::spatial::arm::Measure;

/// The targets and how precisely to reach them.
#[derive(Debug, Clone, Default)]
pub struct CompensateRequest {
    /// The targets in the model's terms, with optional seed postures.
    pub targets: TargetList,
    /// Accept a command when the position error is at most this (length unit), and
    /// for a pose target L·‖Δρ‖ too, L the arm's length scale. `None`: the robot's
    /// default (docs/formats.md).
    pub tolerance: Option<f64>,
}

/// Seeded random starts of a robot without the planar complete search (a 6R arm's pose
/// has up to 16 branches; local solves from 8 random starts missed one UR5 target in 6,
/// 32 reached all).
const EXTRA_STARTS: usize = 32;

/// One target's command.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetCommand {
    /// The target, in the model's terms.
    pub target: Vec<f64>,
    /// The command (model coordinates), when reached.
    pub q: Option<Vec<f64>>,
    /// The calibrated model's position error at the command, when reached.
    pub residual: Option<f64>,
    /// The predicted position error at the command from the identification's
    /// covariance, √(tr(J_x·C·J_xᵀ)), when the errors carry one.
    pub predicted_std: Option<f64>,
    /// Why the target cannot be reached, when it cannot.
    pub reason: Option<String>,
}

/// One command per target, in order.
#[derive(Debug, Clone)]
pub struct CompensateOutcome {
    /// The robot.
    pub robot: Robot,
    /// The commands, or why a target cannot be reached.
    pub commands: Vec<TargetCommand>,
}

/// Solves the calibrated inverse kinematics of every target (module docs).
///
/// Errors: invalid options or errors; an unreachable target is not an error (its
/// command is `None`).
pub fn compensate(robot: &Robot, errors: &Errors, request: &CompensateRequest) -> Result<CompensateOutcome> {
    robot.check_params(&errors.params)?;
    let targets = &request.targets;
    let commands = match robot.planar() {
        Some(arm) => {
            let g = arm.errors_from_params(&errors.params);
            let cov = errors
                .covariance
                .as_ref()
                .map(|c| crate::information::Covariance::from_real(arm.n(), c.full(arm.params())));
            let xy: Vec<[f64; 2]> = targets.targets.iter().map(|t| [t[0], t[1]]).collect();
            let options = CompensationOptions {
                tolerance: request.tolerance,
                ..CompensationOptions::default()
            };
            crate::compensation::compensate(arm, &g, &xy, targets.seeds.as_deref(), cov.as_ref(), &options)?
                .into_iter()
                .map(|c| match c {
                    Command::Reached {
                        target,
                        q,
                        residual,
                        predicted_std,
                    } => TargetCommand {
                        target: target.to_vec(),
                        q: Some(q),
                        residual: Some(residual),
                        predicted_std,
                        reason: None,
                    },
                    Command::Unreachable { target, reason } => TargetCommand {
                        target: target.to_vec(),
                        q: None,
                        residual: None,
                        predicted_std: None,
                        reason: Some(reason.to_string()),
                    },
                })
                .collect()
        }
        None => model_commands(robot, errors, request)?,
    };
    Ok(CompensateOutcome {
        robot: robot.clone(),
        commands,
    })
}

/// The generic commands (module docs): marker 1 (or the tool frame) of the calibrated
/// model on each target. A pose target's rotation error is weighed by the length
/// scale L ([`OrientationWeighted`]), so that one tolerance bounds ‖Δt‖ and L·‖Δρ‖.
fn model_commands(robot: &Robot, errors: &Errors, request: &CompensateRequest) -> Result<Vec<TargetCommand>> {
    let arm = robot
        .spatial()
        .expect("the generic commands are for a robot that is not planar");
    // Marker 1 only: a one-marker view of the arm, with the other markers' offsets
    // left out group by group (the tool's and the compliance's blocks follow them).
    let (single, params) = arm.one_marker(0, &errors.params[..arm.param_count()]);
    let model = &single;
    let length = model.length_scale();
    let ik = IkOptions {
        tolerance: request.tolerance.map_or(IkOptions::default().tolerance, |t| t / length),
        ..IkOptions::default()
    };
    if let Some(t) = request.tolerance {
        if !(t.is_finite() && t > 0.0 && ik.validate().is_ok()) {
            return Err(OptionsError::OutOfRange {
                name: "tolerance",
                value: t,
                requirement: "a length between ε·L and L, L the arm's length scale",
            }
            .into());
        }
    }
    let seeds = request.targets.seeds.as_deref();
    let outcomes = if model.measure == Measure::Pose {
        let weighted = OrientationWeighted { model, length };
        let targets: Vec<Vec<f64>> = request
            .targets
            .targets
            .iter()
            .map(|t| weighted.weigh_target(t))
            .collect();
        solve_all(&weighted, &params, &targets, seeds, &ik)?
    } else {
        solve_all(model, &params, &request.targets.targets, seeds, &ik)?
    };
    // The predicted position error at each command: the covariance of the identified
    // parameters through the position rows of marker 1's Jacobian.
    let cov = errors.covariance.as_ref().map(|c| c.full(arm.param_count()));
    let predicted = |q: &[f64]| -> Option<f64> {
        let c = cov.as_ref()?;
        let p = arm.param_count();
        let mut j = DMatrix::zeros(arm.obs_dim(), p);
        arm.param_jacobian(q, &errors.params, j.as_view_mut());
        let j3 = j.rows(0, 3);
        Some((j3 * c * j3.transpose()).trace().max(0.0).sqrt())
    };
    Ok(outcomes
        .into_iter()
        .zip(&request.targets.targets)
        .map(|(o, t)| match o {
            IkOutcome::Reached { q, residual, .. } => TargetCommand {
                target: t.clone(),
                predicted_std: predicted(&q),
                q: Some(q),
                residual: Some(residual),
                reason: None,
            },
            IkOutcome::Unreached { residual, .. } => TargetCommand {
                target: t.clone(),
                q: None,
                residual: None,
                predicted_std: None,
                reason: Some(format!(
                    "no command within the joint limits was found from {} starts (closest: {})",
                    EXTRA_STARTS + 1,
                    crate::estimate::diagnostics::significant(residual, 4)
                )),
            },
        })
        .collect())
}

/// Every target from its seed (or the middle of the ranges), then from seeded random
/// starts until one reaches it (else the closest found).
fn solve_all<M: CalibrationModel + ?Sized>(
    model: &M,
    params: &[f64],
    targets: &[Vec<f64>],
    seeds: Option<&[Vec<f64>]>,
    ik: &IkOptions,
) -> Result<Vec<IkOutcome>> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let middle: Vec<f64> = model.joints().iter().map(|r| r.middle()).collect();
    targets
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let first = seeds.and_then(|s| s.get(i)).unwrap_or(&middle);
            let mut best = inverse_kinematics(model, params, t, first, ik)?;
            for _ in 0..EXTRA_STARTS {
                if best.was_successful() {
                    break;
                }
                let start = sample_allowed(model, &mut rng).unwrap_or_else(|| middle.clone());
                let next = inverse_kinematics(model, params, t, &start, ik)?;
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

impl CompensateOutcome {
    /// How many targets cannot be reached.
    pub fn unreachable(&self) -> usize {
        self.commands.iter().filter(|c| c.q.is_none()).count()
    }

    /// One line per unreachable target: `row i: target (…) is unreachable: reason`.
    pub fn unreachable_rows(&self) -> Vec<String> {
        self.commands
            .iter()
            .enumerate()
            .filter_map(|(i, c)| {
                let reason = c.reason.as_ref()?;
                let t: Vec<String> = self
                    .robot
                    .observation_to_file(&c.target)
                    .iter()
                    .map(|v| format!("{v}"))
                    .collect();
                Some(format!(
                    "row {}: target ({}) is unreachable: {reason}",
                    i + 1,
                    t.join(", ")
                ))
            })
            .collect()
    }

    /// The commands as CSV (readings), when every target is reached.
    pub fn csv(&self) -> Option<String> {
        let rows: Vec<&[f64]> = self.commands.iter().map(|c| c.q.as_deref()).collect::<Option<_>>()?;
        let plan = crate::model::plan::Plan::from_rows(self.robot.n(), &rows).ok()?;
        Some(crate::io::robot_plan_csv(&self.robot, &plan))
    }

    /// The document of `compensate --json` (docs/formats.md).
    pub fn to_json(&self) -> Value {
        to_value(&self.document())
    }

    /// The document of `compensate --json`.
    pub fn document(&self) -> CompensateDocument {
        let shown = |q: &Vec<f64>| self.robot.model_to_readings(q);
        let commands: Vec<CommandDocument> = self
            .commands
            .iter()
            .enumerate()
            .map(|(i, c)| CommandDocument {
                row: i + 1,
                target: self.robot.observation_to_file(&c.target),
                q: c.q.as_ref().map(shown),
                residual: c.residual,
                predicted_std: c.predicted_std,
                unreachable: c.reason.clone(),
                reason: c.reason.clone(),
            })
            .collect();
        CompensateDocument {
            model: self.robot.kind(),
            n: self.robot.joint_count(),
            q: self.commands.iter().map(|c| c.q.as_ref().map(shown)).collect(),
            targets: self.commands.len(),
            k: self.commands.len(),
            unreachable: self.unreachable(),
            commands,
        }
    }
}

/// The document of `compensate --json` (docs/formats.md): one shape for every robot.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CompensateDocument {
    /// "planar" or "spatial".
    pub model: &'static str,
    /// Joints n.
    pub n: usize,
    /// The k × n commands (readings: degrees; the length unit for a prismatic joint);
    /// `null` for an unreachable target.
    pub q: Vec<Option<Vec<f64>>>,
    /// Targets k.
    pub targets: usize,
    /// The same count (the name spatial documents used).
    pub k: usize,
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
    /// The target, as the targets file holds it.
    pub target: Vec<f64>,
    /// The commands (readings), when reached.
    pub q: Option<Vec<f64>>,
    /// The calibrated model's position error at the command.
    pub residual: Option<f64>,
    /// Predicted position error at the command, with a covariance.
    pub predicted_std: Option<f64>,
    /// Why the target cannot be reached, when it cannot.
    pub unreachable: Option<String>,
    /// The same (the name of docs/formats.md's one shape).
    pub reason: Option<String>,
}
