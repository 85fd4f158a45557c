//! `evaluate`: score a plan, and its JSON document.

use serde::Serialize;
use serde_json::Value;

use super::json::{to_value, StdDocument};
use super::noise::{noise_document, optional_sigma, NoiseDocument};
use crate::error::{DataError, Error, Result};
use crate::estimate::check_identifiable;
use crate::information::accuracy::Accuracy;
use crate::information::criteria::test_pose_accuracy;
use crate::information::Information;
use crate::{Arm, Plan};

/// What to score beyond the information matrix.
#[derive(Debug, Clone, Default)]
pub struct EvaluateRequest {
    /// Measurement sigma for the prediction; `None`: the robot's.
    pub sigma: Option<f64>,
    /// Poses at which to report ρ₀ = σ·√(tr(J₀·(ΣJᵀJ)⁻¹·J₀ᵀ)); they need a sigma.
    pub test_poses: Option<Plan>,
}

/// The score of a plan. A plan that cannot be identified is a valid outcome, with its
/// [`verdict`](EvaluateOutcome::verdict): the criteria still say how far it is from one
/// that can.
#[derive(Debug)]
pub struct EvaluateOutcome {
    /// The arm, with the request's sigma in force.
    pub arm: Arm,
    /// The plan scored.
    pub plan: Plan,
    /// The sigma of the prediction, if any is known.
    pub sigma: Option<f64>,
    /// The information matrix (17)–(19) and the criteria.
    pub information: Information,
    /// Why the plan is not usable for identification (the one verdict `identify` gives):
    /// not identifiable, or nearly singular. `None` for a usable plan.
    pub verdict: Option<Error>,
    /// The predicted accuracy (24)–(25), for a usable plan with a sigma.
    pub accuracy: Option<Accuracy>,
    /// ρ₀ at each test pose, for a usable plan.
    pub test_pose_rho: Option<Vec<f64>>,
}

/// Scores `plan` on `arm`: the information matrix, the criteria, the verdict of
/// [`check_identifiable`], the predicted accuracy and the test-pose accuracy.
///
/// Errors: an invalid sigma, a plan that does not fit the arm, or test poses without a
/// sigma ([`DataError::NoSigma`]). An unidentifiable plan is not an error here.
pub fn evaluate(arm: &Arm, plan: &Plan, request: &EvaluateRequest) -> Result<EvaluateOutcome> {
    plan.check(arm)?;
    let (arm, sigma) = optional_sigma(request.sigma, arm)?;
    if request.test_poses.is_some() && sigma.is_none() {
        return Err(Error::Data(DataError::NoSigma));
    }
    if let Some(test) = &request.test_poses {
        test.check(&arm)?;
    }
    let information = Information::new(&arm, plan);
    let verdict = check_identifiable(&arm, plan).err();
    let accuracy = match (&verdict, sigma) {
        (None, Some(s)) => Accuracy::predict(&arm, plan, &information, s).ok(),
        _ => None,
    };
    let test_pose_rho = match (&request.test_poses, &verdict, sigma) {
        (Some(test), None, Some(s)) => test_pose_accuracy(&arm, &information, s, test),
        _ => None,
    };
    Ok(EvaluateOutcome {
        arm,
        plan: plan.clone(),
        sigma,
        information,
        verdict,
        accuracy,
        test_pose_rho,
    })
}

impl EvaluateOutcome {
    /// The verdict's message, `None` for a usable plan.
    pub fn reason(&self) -> Option<String> {
        self.verdict.as_ref().map(|e| e.to_string())
    }

    /// The plan drawn as SVG (`evaluate --svg`), titled with its D-efficiency.
    #[cfg(feature = "render")]
    pub fn svg(&self) -> Result<String, crate::render::plot::PlotError> {
        let title = format!(
            "{}: {} poses, D-efficiency {:.4}",
            self.arm.name().unwrap_or("robot"),
            self.plan.m(),
            self.information.d_efficiency()
        );
        crate::render::plot::plan_svg(&self.arm, &self.plan, &title)
    }

    /// The predicted end-effector error over the workspace as an SVG heat map
    /// (`evaluate --map`); `None` without a sigma, which the map needs.
    #[cfg(feature = "render")]
    pub fn accuracy_map(&self) -> Option<Result<String, crate::render::plot::PlotError>> {
        let s = self.sigma?;
        Some(crate::render::plot::accuracy_map_svg(
            &self.arm, &self.plan, s, 1_500_000, 1,
        ))
    }

    /// The document of `evaluate --json` (docs/formats.md).
    pub fn to_json(&self) -> Value {
        to_value(&self.document())
    }

    /// The document of `evaluate --json`.
    pub fn document(&self) -> EvaluateDocument {
        let info = &self.information;
        let reason = self.reason();
        EvaluateDocument {
            model: "planar",
            n: info.n(),
            m: info.m(),
            identifiable: reason.is_none(),
            rank: info.rank(),
            reason,
            det_c: info.det_c_prime(),
            det_s: info.det_s_prime(),
            det_d: info.det_d_prime(),
            d_efficiency: info.d_efficiency(),
            max_offdiag: info.max_offdiag(),
            condition_number: info.condition_number(),
            predicted: self.accuracy.as_ref().map(|a| {
                let s = StdDocument::of(&a.covariance);
                PredictedDocument {
                    sigma: a.sigma,
                    dl_std: s.dl_std,
                    dtheta_std: s.dtheta_std,
                    dq_std: s.dq_std,
                    base_std: s.base_std,
                    endeffector_rms: a.endeffector_rms,
                    noise: noise_document(&self.arm, a.sigma),
                }
            }),
            test_poses: self.test_pose_rho.as_ref().map(|r| TestPosesDocument {
                rho: r.clone(),
                max: r.iter().copied().fold(0.0, f64::max),
            }),
        }
    }
}

/// The document of `evaluate --json` (docs/formats.md): the plan's verdict, the D*
/// determinants (20), its efficiency and the predicted accuracy (24)–(25).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvaluateDocument {
    /// "planar": the planar arm of model (1) (a robot file or a planar URDF chain).
    pub model: &'static str,
    /// Joints n.
    pub n: usize,
    /// Poses m.
    pub m: usize,
    /// Whether the plan identifies every parameter.
    pub identifiable: bool,
    /// Rank of ΣJᵀJ.
    pub rank: usize,
    /// Why not, when it does not.
    pub reason: Option<String>,
    /// det C′ (20).
    pub det_c: f64,
    /// det S′ (20).
    pub det_s: f64,
    /// det D′.
    pub det_d: f64,
    /// D-efficiency (det G/mⁿ)^{1/n}.
    pub d_efficiency: f64,
    /// Largest |G_jk|/m off the diagonal.
    pub max_offdiag: f64,
    /// cond(G).
    pub condition_number: f64,
    /// The predicted accuracy, with a sigma.
    pub predicted: Option<PredictedDocument>,
    /// The test-pose accuracy, with `--test-poses`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub test_poses: Option<TestPosesDocument>,
}

/// The predicted accuracy of `evaluate --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PredictedDocument {
    /// Sigma (length unit).
    pub sigma: f64,
    /// σ(Δl_k).
    pub dl_std: Vec<f64>,
    /// σ(Δθ_k) (deg).
    pub dtheta_std: Vec<f64>,
    /// σ(Δq_k) (deg).
    pub dq_std: Vec<f64>,
    /// σ(x₀), σ(y₀), when identified.
    pub base_std: Option<[f64; 2]>,
    /// RMS predicted end-effector error over the plan's poses (24).
    pub endeffector_rms: f64,
    /// The noise model.
    pub noise: NoiseDocument,
}

/// The test-pose accuracy ρ₀ of `evaluate --json --test-poses`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TestPosesDocument {
    /// ρ₀ per test pose.
    pub rho: Vec<f64>,
    /// The largest.
    pub max: f64,
}
