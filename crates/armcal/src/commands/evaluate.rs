//! `evaluate`: score a plan on any robot, and its JSON document.
//!
//! Every robot gets the rank verdict on its identified set, log det of the scaled
//! information, the D-efficiency and its bound against the same reference as `plan`
//! (`super::efficiency`: the same robot file, pool and seed give the same number), the
//! condition number of the equilibrated information, the observability indices O1–O4,
//! the predicted accuracy and the test-pose accuracy. A planar arm adds the paper's
//! D* determinants (20) and its largest off-diagonal element.

use serde::Serialize;
use serde_json::Value;

use super::efficiency::{planar_efficiency, pool_efficiency, BoundKind, Efficiency};
use super::identified::{identified_set, IDENTIFIABILITY_SEED};
use super::json::to_value;
use super::noise::optional_sigma;
use crate::design::options::DesignHooks;
use crate::design::options::ReferenceStore;
use std::sync::atomic::AtomicBool;

use super::prediction::{predict_with, test_pose_rho, PredictedDocument, Prediction, TestPosesDocument};

use crate::error::{DataError, Error, OptionsError, Result};
use crate::estimate::check_identifiable;
use crate::information::matrix::{plan_factor, scaled};
use crate::information::observability::{observability_of, Observability};
use crate::information::Information;
use crate::linalg::log_det_spd;
use crate::model::calibration_model::CalibrationModel;
use crate::model::plan::Plan;
use crate::model::robot::Robot;
use crate::model::subset::Subset;

/// What to score beyond the information matrix.
#[derive(Debug, Clone)]
pub struct EvaluateRequest {
    /// Measurement sigma for the prediction; `None`: the robot's.
    pub sigma: Option<f64>,
    /// Poses at which to report the predicted position error ρ; they need a sigma.
    pub test_poses: Option<Plan>,
    /// The pool the plan was selected from (`plan --candidates`): the reference of the
    /// D-efficiency.
    pub candidates: Option<Plan>,
    /// The seed of the reference over the joint box (`plan --seed`).
    pub seed: u64,
    /// The caller will draw the accuracy map ([`EvaluateOutcome::accuracy_map`],
    /// `evaluate --map`): a planar arm's workspace, at a known sigma.
    pub map: bool,
}

impl Default for EvaluateRequest {
    /// `plan`'s defaults: the robot's sigma, seed 1.
    fn default() -> Self {
        EvaluateRequest {
            sigma: None,
            test_poses: None,
            candidates: None,
            seed: 1,
            map: false,
        }
    }
}

/// The score of a plan. A plan that cannot be identified is a valid outcome, with its
/// [`verdict`](EvaluateOutcome::verdict): the criteria still say how far it is from one
/// that can.
#[derive(Debug)]
pub struct EvaluateOutcome {
    /// The robot, with the request's sigma in force.
    pub robot: Robot,
    /// The plan scored.
    pub plan: Plan,
    /// The sigma of the prediction, if any is known.
    pub sigma: Option<f64>,
    /// The identified parameters, by index in the model's layout.
    pub kept: Vec<usize>,
    /// A planar arm's complex information matrix (17)–(19) and its criteria.
    pub information: Option<Information>,
    /// Numerical rank of the plan's information on the identified set.
    pub rank: usize,
    /// log det of the scaled information M_s.
    pub log_det: Option<f64>,
    /// The D-efficiency and its bound.
    pub efficiency: Efficiency,
    /// λ_max/λ_min of the equilibrated information (docs/theory.md §7).
    pub condition_number: f64,
    /// O1–O4.
    pub observability: Observability,
    /// Why the plan is not usable for identification (the one verdict `identify`
    /// gives): not identifiable, or nearly singular. `None` for a usable plan.
    pub verdict: Option<Error>,
    /// The predicted accuracy, for a usable plan with a sigma.
    pub prediction: Option<Prediction>,
    /// ρ at each test pose, for a usable plan.
    pub test_pose_rho: Option<Vec<f64>>,
    /// True when the efficiency is measured against a `--candidates` pool.
    pub candidates: bool,
}

/// Scores `plan` on `robot` (module docs).
///
/// Errors: an invalid sigma, a plan that does not fit the robot, or test poses without
/// a sigma ([`DataError::NoSigma`]). An unidentifiable plan is not an error here.
pub fn evaluate(robot: &Robot, plan: &Plan, request: &EvaluateRequest) -> Result<EvaluateOutcome> {
    evaluate_with(robot, plan, request, &AtomicBool::new(false))
}

/// [`evaluate`], stopped with [`Error::Cancelled`] once `cancel` is set (Ctrl-C): the
/// passes over the plan's poses check it every few thousand poses. The plan's
/// stacked Jacobian is factored once ([`plan_factor`]), and its rank, information,
/// condition number and observability indices are all read from that factor.
pub fn evaluate_with(
    robot: &Robot,
    plan: &Plan,
    request: &EvaluateRequest,
    cancel: &AtomicBool,
) -> Result<EvaluateOutcome> {
    evaluate_stored(robot, plan, request, cancel, None)
}

/// [`evaluate_with`], keeping the reference design of a box in `store` between calls
/// (`commands::efficiency`: the numbers are the same with or without it).
pub fn evaluate_stored(
    robot: &Robot,
    plan: &Plan,
    request: &EvaluateRequest,
    cancel: &AtomicBool,
    store: Option<&dyn ReferenceStore>,
) -> Result<EvaluateOutcome> {
    robot.check_plan(plan)?;
    let (robot, sigma) = optional_sigma(request.sigma, &robot.with_payloads_of(plan))?;
    if request.map && robot.planar().is_none() {
        return Err(Error::Options(OptionsError::Conflict(
            "--map draws the accuracy over a planar arm's workspace; for this robot give the poses to predict at with --test-poses",
        )));
    }
    if (request.test_poses.is_some() || request.map) && sigma.is_none() {
        return Err(Error::Data(DataError::NoSigma));
    }
    if let Some(test) = &request.test_poses {
        robot.check_plan(test)?;
    }
    if let Some(pool) = &request.candidates {
        robot.check_plan(pool)?;
    }
    let set = identified_set(&robot, IDENTIFIABILITY_SEED)?;
    let model = Subset {
        model: robot.model(),
        kept: set.kept.clone(),
    };
    let p = model.param_count();
    let zero = vec![0.0; p];
    let noise = robot.noise(sigma.unwrap_or(1.0));
    let factor = plan_factor(&model, plan, &zero, Some(&noise), cancel)?;
    let deficiency = factor.deficiency(&model);
    let rank = deficiency.as_ref().map_or(p, |d| d.rank);
    let info = factor.information();
    let log_det = info.as_ref().and_then(|m| log_det_spd(&scaled(m, &model.scales())));
    let unit_sv = factor.unit_column_singular_values();
    let (information, verdict, condition_number) = match robot.planar() {
        Some(arm) => {
            let info = Information::new(arm, plan);
            let verdict = check_identifiable(arm, plan).err();
            let cond = info.condition_number();
            (Some(info), verdict, cond)
        }
        None => (
            None,
            deficiency.clone().map(|d| Error::RankDeficient(Box::new(d))),
            condition_of(&unit_sv),
        ),
    };
    // A planar arm's reference is the Hadamard bound, and its bound in the box is the
    // certificate of `plan`; every other reference is an approximate design.
    let planar_box = robot.planar().is_some() && request.candidates.is_none();
    let mut efficiency = if verdict.is_none() && !planar_box {
        pool_efficiency(
            &model,
            &noise,
            plan,
            request.candidates.as_ref(),
            request.seed,
            None,
            &DesignHooks {
                cancel: Some(cancel),
                progress: None,
                store,
            },
        )?
    } else {
        Efficiency::default()
    };
    if let Some(d) = planar_efficiency(&robot, plan) {
        efficiency.d_efficiency = Some(d);
    }
    let prediction = match (&verdict, sigma) {
        (None, Some(s)) => predict_with(&robot, &set.kept, plan, s, info.as_ref(), cancel)?,
        _ => None,
    };
    let test_pose_rho = match (&request.test_poses, &prediction) {
        (Some(test), Some(pred)) => Some(test_pose_rho(&robot, pred, test)),
        _ => None,
    };
    Ok(EvaluateOutcome {
        observability: observability_of(&unit_sv, plan.m()),
        robot,
        plan: plan.clone(),
        sigma,
        kept: set.kept,
        information,
        rank,
        log_det,
        efficiency,
        condition_number,
        verdict,
        prediction,
        test_pose_rho,
        candidates: request.candidates.is_some(),
    })
}

/// λ_max/λ_min of the information with unit columns: (σ_max/σ_min)² of the whitened
/// regressor with its columns scaled to unit length (docs/theory.md §7); stopped with
/// [`Error::Cancelled`] once `cancel` is set.
pub(crate) fn equilibrated_condition<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    noise: &crate::model::observation_noise::ObservationNoise,
    cancel: &AtomicBool,
) -> Result<f64> {
    let zero = vec![0.0; model.param_count()];
    let factor = plan_factor(model, plan, &zero, Some(noise), cancel)?;
    Ok(condition_of(&factor.unit_column_singular_values()))
}

/// (σ_max/σ_min)² of unit-column singular values (largest first); ∞ when singular.
fn condition_of(sv: &[f64]) -> f64 {
    crate::information::matrix::squared_condition(sv)
}

impl EvaluateOutcome {
    /// The verdict's message, `None` for a usable plan.
    pub fn reason(&self) -> Option<String> {
        self.verdict.as_ref().map(|e| e.to_string())
    }

    /// What the D-efficiency is measured against, in words.
    pub fn efficiency_reference(&self) -> &'static str {
        super::efficiency::reference_name(&self.robot, self.candidates)
    }

    /// True when the plan identifies every identified parameter and is not nearly
    /// singular.
    pub fn identifiable(&self) -> bool {
        self.verdict.is_none()
    }

    /// The plan drawn as SVG (`evaluate --svg`), titled with its D-efficiency.
    #[cfg(feature = "render")]
    pub fn svg(&self) -> Result<String, crate::render::plot::PlotError> {
        let title = format!(
            "{}: {} poses, D-efficiency {}",
            self.robot.name(),
            self.plan.m(),
            self.efficiency.d_efficiency.map_or("n/a".into(), |v| format!("{v:.4}"))
        );
        crate::render::plan_picture(&self.robot, &self.plan, &title)
    }

    /// The predicted end-effector error over a planar arm's workspace as an SVG heat
    /// map (`evaluate --map`); `None` without a sigma, which the map needs, and for a
    /// spatial arm, whose workspace is not a plane (give `--test-poses`).
    #[cfg(feature = "render")]
    pub fn accuracy_map(&self) -> Option<Result<String, crate::render::plot::PlotError>> {
        let s = self.sigma?;
        let arm = self.robot.planar()?;
        Some(crate::render::plot::accuracy_map_svg(arm, &self.plan, s, 1_500_000, 1))
    }

    /// The document of `evaluate --json` (docs/formats.md).
    pub fn to_json(&self) -> Value {
        to_value(&self.document())
    }

    /// The document of `evaluate --json`.
    pub fn document(&self) -> EvaluateDocument {
        let info = self.information.as_ref();
        let reason = self.reason();
        let o = self.observability;
        EvaluateDocument {
            model: self.robot.kind(),
            n: self.robot.joint_count(),
            m: self.plan.m(),
            p: self.kept.len(),
            identifiable: reason.is_none(),
            rank: info.map_or(self.rank, Information::rank),
            reason,
            det_c: info.map(Information::det_c_prime),
            det_s: info.map(Information::det_s_prime),
            det_d: info.map(Information::det_d_prime),
            log_det: self.log_det,
            d_efficiency: self.efficiency.d_efficiency,
            efficiency_bound: self.efficiency.bound,
            efficiency_bound_kind: self.efficiency.kind.map(BoundKind::name),
            max_offdiag: info.map(Information::max_offdiag),
            condition_number: self.condition_number,
            observability: ObservabilityDocument {
                o1: o.o1,
                o2: o.o2,
                o3: o.o3,
                o4: o.o4,
            },
            predicted: self.prediction.as_ref().map(|p| PredictedDocument::of(&self.robot, p)),
            test_poses: self
                .test_pose_rho
                .as_ref()
                .map(|r| TestPosesDocument::of(&self.robot, r.clone())),
        }
    }
}

/// The document of `evaluate --json` (docs/formats.md): the plan's verdict, its
/// information criteria and efficiency, and the predicted accuracy. The same keys for
/// every robot, `null` where a key does not apply.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvaluateDocument {
    /// "planar" or "spatial".
    pub model: &'static str,
    /// Joints n.
    pub n: usize,
    /// Poses m.
    pub m: usize,
    /// Identified parameters p.
    pub p: usize,
    /// Whether the plan identifies every identified parameter.
    pub identifiable: bool,
    /// Rank of the information on the identified set (of ΣJᵀJ for a planar arm).
    pub rank: usize,
    /// Why not, when it does not.
    pub reason: Option<String>,
    /// det C′ (20), a planar arm's.
    pub det_c: Option<f64>,
    /// det S′ (20), a planar arm's.
    pub det_s: Option<f64>,
    /// det D′, a planar arm's.
    pub det_d: Option<f64>,
    /// log det of the scaled information M_s.
    pub log_det: Option<f64>,
    /// D-efficiency against the reference of `plan` (0 for a planar plan that does not
    /// identify every parameter).
    pub d_efficiency: Option<f64>,
    /// A lower bound on the D-efficiency against the best design of the space.
    pub efficiency_bound: Option<f64>,
    /// "certified" or "estimated".
    pub efficiency_bound_kind: Option<&'static str>,
    /// Largest |G_jk|/m off the diagonal, a planar arm's.
    pub max_offdiag: Option<f64>,
    /// λ_max/λ_min of the equilibrated information (cond(G) for a planar arm).
    pub condition_number: f64,
    /// O1–O4.
    pub observability: ObservabilityDocument,
    /// The predicted accuracy, with a sigma.
    pub predicted: Option<PredictedDocument>,
    /// The test-pose accuracy, with `--test-poses`.
    pub test_poses: Option<TestPosesDocument>,
}

/// O1–O4 for JSON: the indices of Borm and Menq, Driels and Pathre, Nahvi and
/// colleagues, and Nahvi and Hollerbach, on the singular values of the regressor with
/// columns scaled to unit length.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ObservabilityDocument {
    /// Borm and Menq.
    pub o1: f64,
    /// Driels and Pathre.
    pub o2: f64,
    /// Nahvi et al.
    pub o3: f64,
    /// Nahvi and Hollerbach.
    pub o4: f64,
}
