//! What every command starts from: the robot's identified set, the parameters held at
//! zero and what absorbs them, pose factors on that set, and seeded random poses.
//!
//! Model (1) identifies every one of its parameters from enough poses (docs/theory.md
//! §1), so a planar arm's identified set is its whole layout. A spatial arm's is the
//! set that column-pivoted QR of the regressor over seeded random configurations keeps
//! ([`identifiable_set`]); the others are held at zero, as are the parameters the
//! robot file's `fixed` names.

use nalgebra::DMatrix;
use rand::SeedableRng;
use serde::Serialize;

use crate::design::exchange::sample_allowed;
use crate::error::infeasibility::Infeasibility;
use crate::error::{Error, Result};
use crate::information::identifiable_set::{identifiable_set, FixedParam, IdentifiabilityOptions, IdentifiableSet};
use crate::information::matrix::pose_rows;
use crate::linalg::log_det_spd;
use crate::model::calibration_model::{CalibrationModel, ParamLayout};
use crate::model::observation_noise::ObservationNoise;
use crate::model::plan::Plan;
use crate::model::robot::Robot;
use crate::model::subset::Subset;

/// The seed of the identified set's configurations, unless a command is given one.
pub const IDENTIFIABILITY_SEED: u64 = 2011;

/// The identified set of `robot` (module docs), under its noise at σ: the robot file's
/// `fixed` parameters are held at zero, and column-pivoted QR chooses among the rest.
/// The set a plan is designed and judged for: a prior plays no part in it.
///
/// Errors: [`Error::NothingIdentifiable`] when no parameter changes what the robot
/// measures (the set is empty).
pub fn identified_set(robot: &Robot, seed: u64) -> Result<IdentifiableSet> {
    set_with(robot, seed, false)
}

/// The set `identify` estimates: [`identified_set`], with every parameter that has a
/// prior identified (docs/theory.md §8). QR chooses among the parameters without one:
/// the stacked system [J_n J_π; 0 Λ^{-1/2}] has full column rank exactly when J_n,
/// the columns without a prior, has.
pub fn estimated_set(robot: &Robot, seed: u64) -> Result<IdentifiableSet> {
    set_with(robot, seed, true)
}

fn set_with(robot: &Robot, seed: u64, with_prior: bool) -> Result<IdentifiableSet> {
    let p = robot.model().param_count();
    let estimation = robot.estimation();
    let held = &estimation.held;
    let with_prior = |j: usize| with_prior && estimation.prior_of(j).is_some();
    let requested = |index: usize| FixedParam {
        index,
        absorbed_into: vec![],
        requested: true,
    };
    if robot.planar().is_some() {
        return Ok(IdentifiableSet {
            kept: (0..p).filter(|j| !held.contains(j)).collect(),
            fixed: held.iter().map(|&j| requested(j)).collect(),
            tolerance: 0.0,
        });
    }
    let candidates: Vec<usize> = (0..p).filter(|j| !held.contains(j) && !with_prior(*j)).collect();
    let noise = robot.noise(robot.sigma().unwrap_or(1.0));
    let model = Subset {
        model: robot.model(),
        kept: candidates.clone(),
    };
    let set = match candidates.is_empty() {
        true => IdentifiableSet {
            kept: vec![],
            fixed: vec![],
            tolerance: 0.0,
        },
        false => identifiable_set(&model, Some(&noise), &IdentifiabilityOptions { samples: 100, seed }),
    };
    // Back to the full layout's indices.
    let mut kept: Vec<usize> = set.kept.iter().map(|&k| candidates[k]).collect();
    kept.extend((0..p).filter(|&j| !held.contains(&j) && with_prior(j)));
    kept.sort_unstable();
    let mut fixed: Vec<FixedParam> = set
        .fixed
        .into_iter()
        .map(|f| FixedParam {
            index: candidates[f.index],
            absorbed_into: f.absorbed_into.into_iter().map(|(k, c)| (candidates[k], c)).collect(),
            requested: false,
        })
        .chain(held.iter().map(|&j| requested(j)))
        .collect();
    fixed.sort_by_key(|f| f.index);
    if kept.is_empty() {
        return Err(Error::NothingIdentifiable);
    }
    Ok(IdentifiableSet {
        kept,
        fixed,
        tolerance: set.tolerance,
    })
}

/// A parameter held at zero and what absorbs it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FixedDocument {
    /// The parameter.
    pub name: String,
    /// The identified parameters that absorb its effect, largest coefficient first.
    pub absorbed_into: Vec<String>,
    /// Their coefficients: π_k moves by coefficient·π_f (in output units).
    pub coefficients: Vec<f64>,
    /// Why it is held: `"rank"` (the data cannot tell it from the identified set) or
    /// `"fixed"` (the robot file's `fixed` holds it).
    pub held_by: &'static str,
}

/// The fixed parameters of an identified set, for JSON.
pub fn fixed_documents(layout: &ParamLayout, set: &IdentifiableSet) -> Vec<FixedDocument> {
    set.fixed
        .iter()
        .map(|f| {
            let kf = layout.params[f.index].kind;
            FixedDocument {
                name: layout.params[f.index].name.clone(),
                absorbed_into: f
                    .absorbed_into
                    .iter()
                    .map(|(k, _)| layout.params[*k].name.clone())
                    .collect(),
                coefficients: f
                    .absorbed_into
                    .iter()
                    .map(|(k, c)| {
                        // c converts π_f into π_k in internal units (rad, length).
                        Robot::shown(layout.params[*k].kind, 1.0) * c / Robot::shown(kf, 1.0)
                    })
                    .collect(),
                held_by: if f.requested { "fixed" } else { "rank" },
            }
        })
        .collect()
}

/// Pose factors F = L⁻¹·J·S (k × p) of `model` at its nominal parameters: the whitened
/// rows with the columns scaled by the layout's scales.
pub(crate) fn factors<M: CalibrationModel + ?Sized>(
    model: &M,
    poses: &Plan,
    noise: &ObservationNoise,
) -> Vec<Option<DMatrix<f64>>> {
    let scales = model.scales();
    let zero = vec![0.0; scales.len()];
    poses
        .poses()
        .map(|q| {
            let mut f = pose_rows(model, q, &zero, None, Some(noise))?.jacobian;
            for (j, s) in scales.iter().enumerate() {
                f.column_mut(j).scale_mut(*s);
            }
            Some(f)
        })
        .collect()
}

/// log det of an information matrix Σ FᵢᵀFᵢ (`None` when it is not positive definite).
pub(crate) fn plan_log_det_of(info: &DMatrix<f64>) -> Option<f64> {
    log_det_spd(info)
}

/// Random allowed poses (seeded).
pub(crate) fn random_pool<M: CalibrationModel + ?Sized>(model: &M, count: usize, seed: u64) -> Result<Plan> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(31);
    let rows: Vec<Vec<f64>> = (0..count)
        .map(|_| sample_allowed(model, &mut rng))
        .collect::<Option<_>>()
        .ok_or(Error::Infeasible(Infeasibility::NoFeasiblePose))?;
    Ok(Plan::from_rows(model.dof(), &rows)?)
}

/// The estimable part of true errors `truth` (the model's full π): what a noise-free
/// identification estimates from data of the true robot (docs/theory.md §9). A
/// parameter held at zero by the rank leaves its effect to those that absorb it,
/// J_f ≈ Σ_k c_kf·J_k (`information::identifiable_set`), so J·π = Σ_k J_k·(π_k +
/// Σ_f c_kf·π_f): the identified parameter k estimates π_k + Σ_f c_kf·π_f, and a held one
/// 0. A parameter the robot file's `fixed` holds is 0 too (its effect is not absorbed).
/// Exact for a model linear in π; to first order otherwise.
pub fn estimable(robot: &Robot, truth: &[f64], seed: u64) -> Result<Vec<f64>> {
    let set = identified_set(robot, seed)?;
    let mut out = vec![0.0; truth.len()];
    for &k in &set.kept {
        out[k] = truth[k];
    }
    for f in set.fixed.iter().filter(|f| !f.requested) {
        for &(k, c) in &f.absorbed_into {
            out[k] += c * truth[f.index];
        }
    }
    Ok(out)
}
