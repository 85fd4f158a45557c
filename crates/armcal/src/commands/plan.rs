//! `plan`: design a calibration plan, and its JSON document.

use serde::Serialize;
use serde_json::Value;

use super::json::{deg, to_value, StdDocument};
use super::noise::{noise_document, optional_sigma, NoiseDocument};
use crate::design::{
    design_for_test_poses, design_with, poses_for_target_with, AccuracyTarget, DesignHooks, DesignOptions, DesignedPlan,
};
use crate::error::{DataError, Error, OptionsError, Result};
use crate::information::accuracy::Accuracy;
use crate::information::criteria::Criterion;
use crate::information::Information;
use crate::{Arm, Plan};

/// What to design: m poses, or the smallest m that reaches a target accuracy.
#[derive(Debug, Clone, Default)]
pub struct PlanRequest {
    /// Number of poses m; `None` with a target below.
    pub points: Option<usize>,
    /// Method, criterion, seed, starts, certificate.
    pub options: DesignOptions,
    /// Choose the smallest m whose optimal plan gives σ(Δl_k) ≤ this (length unit).
    pub target_dl_std: Option<f64>,
    /// Choose the smallest m whose optimal plan gives σ(Δθ_k) ≤ this (degrees).
    pub target_dtheta_std_deg: Option<f64>,
    /// Measurement sigma for the prediction; `None`: the robot's.
    pub sigma: Option<f64>,
    /// Test poses for [`Criterion::Test`].
    pub test_poses: Option<Plan>,
}

impl PlanRequest {
    fn targeted(&self) -> bool {
        self.target_dl_std.is_some() || self.target_dtheta_std_deg.is_some()
    }

    /// Checks the request: the design options, one of m or a target, and test poses for
    /// the test-pose criterion.
    pub fn validate(&self) -> Result<(), OptionsError> {
        self.options.validate()?;
        if self.targeted() && self.points.is_some() {
            return Err(OptionsError::Conflict(
                "give either --points M or a target (--target-dl-std / --target-dtheta-std), not both",
            ));
        }
        if !self.targeted() && self.points.is_none() {
            return Err(OptionsError::Conflict(
                "give --points M, or a target with --target-dl-std / --target-dtheta-std",
            ));
        }
        if !self.targeted() && self.options.criterion == Criterion::Test && self.test_poses.is_none() {
            return Err(OptionsError::Conflict("--criterion test needs --test-poses FILE"));
        }
        for (name, v) in [
            ("target_dl_std", self.target_dl_std),
            ("target_dtheta_std", self.target_dtheta_std_deg),
        ] {
            if let Some(v) = v.filter(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(OptionsError::OutOfRange {
                    name,
                    value: v,
                    requirement: "a finite number > 0",
                });
            }
        }
        Ok(())
    }
}

/// A designed plan, with the arm and sigma its prediction uses.
#[derive(Debug, Clone)]
pub struct PlanOutcome {
    /// The arm, with the request's sigma in force.
    pub arm: Arm,
    /// The plan, its method, efficiency and certificate.
    pub designed: DesignedPlan,
    /// The sigma of the prediction, if any is known.
    pub sigma: Option<f64>,
    /// The m chosen for a target accuracy.
    pub chosen_m: Option<usize>,
    /// The information matrix of the plan.
    pub information: Information,
}

/// Designs the plan of `request` ([`design_with`], [`poses_for_target_with`] or
/// [`design_for_test_poses`]).
///
/// Errors: invalid options or sigma; [`Error::NotIdentifiable`] when the plan found does
/// not identify every parameter (too few poses for the limits); [`Error::Cancelled`].
pub fn plan(arm: &Arm, request: &PlanRequest, hooks: &DesignHooks) -> Result<PlanOutcome> {
    request.validate()?;
    let (arm, sigma) = optional_sigma(request.sigma, arm)?;
    let opts = &request.options;
    let (designed, chosen_m) = if request.targeted() {
        let s = sigma.ok_or(Error::Data(DataError::NoSigma))?;
        let target = AccuracyTarget {
            sigma: s,
            dl_std: request.target_dl_std,
            dtheta_std_rad: request.target_dtheta_std_deg.map(f64::to_radians),
        };
        let t = poses_for_target_with(&arm, &target, opts, hooks)?;
        (t.designed, Some(t.m))
    } else {
        // `validate` has checked that a count is given.
        let m = request.points.unwrap_or(0);
        match (&request.test_poses, opts.criterion) {
            (Some(test), Criterion::Test) => (design_for_test_poses(&arm, m, opts, test)?, None),
            _ => (design_with(&arm, m, opts, hooks)?, None),
        }
    };
    let information = Information::new(&arm, &designed.plan);
    let id = information.identifiability();
    if !id.identifiable() {
        return Err(Error::NotIdentifiable(Box::new(id)));
    }
    Ok(PlanOutcome {
        arm,
        designed,
        sigma,
        chosen_m,
        information,
    })
}

impl PlanOutcome {
    /// The predicted accuracy (24)–(25) at the outcome's sigma, when one is known.
    pub fn accuracy(&self) -> Option<Accuracy> {
        let s = self.sigma?;
        Accuracy::predict(&self.arm, &self.designed.plan, &self.information, s).ok()
    }

    /// Why efficiency 1 is out of reach: narrow joint ranges, and what the certificate
    /// proves the limits and the region cost against the Hadamard bound.
    pub fn limitations(&self) -> Vec<String> {
        let d = &self.designed;
        let mut v: Vec<String> = d.limitations.iter().map(|l| l.to_string()).collect();
        if let Some(c) = d.certificate.as_ref().filter(|c| c.best_possible < 1.0 - 1e-9) {
            v.push(format!(
                "under the joint limits and the region no plan can exceed D-efficiency {} against the Hadamard bound (proven by the certificate)",
                crate::estimate::diagnostics::significant(c.best_possible, 4)
            ));
        }
        v
    }

    /// The plan drawn as SVG (`plan --svg`): postures, annulus, region and points,
    /// titled with the method and the D-efficiency.
    #[cfg(feature = "render")]
    pub fn svg(&self) -> Result<String, crate::render::plot::PlotError> {
        let d = &self.designed;
        let title = format!(
            "{}: {} poses, {} plan, D-efficiency {:.4}",
            self.arm.name().unwrap_or("robot"),
            d.plan.m(),
            d.method.name(),
            d.d_efficiency
        );
        crate::render::plot::plan_svg(&self.arm, &d.plan, &title)
    }

    /// The document of `plan --json` (docs/formats.md).
    pub fn to_json(&self) -> Value {
        to_value(&self.document())
    }

    /// The document of `plan --json`.
    pub fn document(&self) -> PlanDocument {
        let (arm, d, sigma) = (&self.arm, &self.designed, self.sigma);
        let cov = self.accuracy().map(|a| a.covariance);
        let cert = d.certificate.as_ref();
        let file_plan = d.plan.to_file(arm);
        PlanDocument {
            model: "planar",
            n: arm.n(),
            m: d.plan.m(),
            method: d.method.name(),
            criterion: d.criterion.name(),
            d_efficiency: d.d_efficiency,
            certified_lower_bound: cert.map(|c| c.lower_bound),
            poses: file_plan.poses().map(deg).collect(),
            max_abs_q_deg: file_plan.max_relative_angle().to_degrees(),
            inside_region: d.inside_region,
            efficiency_one_possible: d.limitations.is_empty() && cert.is_none_or(|c| c.best_possible >= 1.0 - 1e-9),
            limitations: self.limitations(),
            fallbacks: d.fallbacks.iter().map(|f| f.to_string()).collect(),
            certificate: cert.map(|c| CertificateDocument {
                lower_bound: c.lower_bound,
                max_variance_bound: c.max_variance_bound,
                approximate_efficiency: c.approximate_efficiency,
                support: c.support,
                cells: c.cells,
                complete: c.complete,
                best_possible: c.best_possible,
            }),
            predicted: cov.map(|c| {
                let s = StdDocument::of(&c);
                PlanPrediction {
                    sigma,
                    dl_std: s.dl_std,
                    dtheta_std: s.dtheta_std,
                    dq_std: s.dq_std,
                    base_std: s.base_std,
                    noise: sigma.map(|s| noise_document(arm, s)),
                }
            }),
        }
    }
}

/// The document of `plan --json` (docs/formats.md): the poses (deg), the plan's
/// efficiency and its certificate, and the predicted accuracy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanDocument {
    /// "planar": the planar arm of model (1) (a robot file or a planar URDF chain).
    pub model: &'static str,
    /// Joints n.
    pub n: usize,
    /// Poses m.
    pub m: usize,
    /// The method that made the plan.
    pub method: &'static str,
    /// The criterion it was optimised for.
    pub criterion: &'static str,
    /// D-efficiency (det G/mⁿ)^{1/n}.
    pub d_efficiency: f64,
    /// The certified lower bound on the efficiency against the best exact plan.
    pub certified_lower_bound: Option<f64>,
    /// The poses (deg).
    pub poses: Vec<Vec<f64>>,
    /// Largest |q_j| over the plan for joints j ≥ 2 (deg).
    pub max_abs_q_deg: f64,
    /// Whether every pose's nominal end-effector is in the region.
    pub inside_region: bool,
    /// Whether the joint ranges admit efficiency 1.
    pub efficiency_one_possible: bool,
    /// Why they do not.
    pub limitations: Vec<String>,
    /// Methods tried and abandoned, with why.
    pub fallbacks: Vec<String>,
    /// The certificate, when computed.
    pub certificate: Option<CertificateDocument>,
    /// The predicted accuracy, with a sigma.
    pub predicted: Option<PlanPrediction>,
}

/// The certificate of `plan --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CertificateDocument {
    /// The certified lower bound on the efficiency.
    pub lower_bound: f64,
    /// The bound on max_x d(x, ξ_a).
    pub max_variance_bound: f64,
    /// The plan's efficiency against the approximate design.
    pub approximate_efficiency: f64,
    /// Support points of the approximate design.
    pub support: usize,
    /// Branch-and-bound cells.
    pub cells: usize,
    /// Whether the search finished within its budget.
    pub complete: bool,
    /// The best efficiency any plan can have.
    pub best_possible: f64,
}

/// The predicted accuracy of `plan --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanPrediction {
    /// Sigma (length unit).
    pub sigma: Option<f64>,
    /// σ(Δl_k).
    pub dl_std: Vec<f64>,
    /// σ(Δθ_k) (deg).
    pub dtheta_std: Vec<f64>,
    /// σ(Δq_k) (deg).
    pub dq_std: Vec<f64>,
    /// σ(x₀), σ(y₀), when identified.
    pub base_std: Option<[f64; 2]>,
    /// The noise model, with a sigma.
    pub noise: Option<NoiseDocument>,
}
