//! Spatial `identify`: Gauss–Newton (GLS, optionally robust) on the identified set, and its report.

use super::identified_model::{fixed_documents, shown, spatial_identified, spatial_noise, FixedDocument};
use crate::commands::identify::ValidationDocument;
use crate::error::Result;
use crate::estimate::identification::IterativeOptions;
use crate::estimate::iterative::fit;
use crate::estimate::robust::{fit_robust, RobustLoss};
use crate::estimate::validation::{compare, Validation};
use crate::information::observability::scaled_singular_values;
use crate::io::spatial_robot::{SpatialMeasurements, SpatialRobot};
use crate::model::calibration_model::CalibrationModel;
use crate::model::spatial::{Measure, SpatialArm};
use crate::model::subset::Subset;
use serde::Serialize;

/// One identified parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimateDocument {
    /// The name.
    pub name: String,
    /// The estimate (length unit, or degrees).
    pub estimate: f64,
    /// Its standard deviation.
    pub std: Option<f64>,
}

/// The JSON document of a spatial `identify` (SPEC keys).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpatialIdentifyDocument {
    /// "spatial".
    pub model: &'static str,
    /// Joints.
    pub n: usize,
    /// Poses.
    pub m: usize,
    /// "iterative" (Gauss–Newton, GLS).
    pub method: &'static str,
    /// Gauss–Newton iterations.
    pub iterations: usize,
    /// The identified parameters.
    pub parameters: Vec<EstimateDocument>,
    /// The parameters held at zero and what absorbs them.
    pub fixed: Vec<FixedDocument>,
    /// √(RSS/(d·m − p)).
    pub sigma_hat: Option<f64>,
    /// RMS of the position residual vectors (length unit).
    pub rms_residual: f64,
    /// Largest position residual (length unit).
    pub max_residual: f64,
    /// Largest orientation residual (degrees), for pose measurements.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_angle_residual: Option<f64>,
    /// σ_max/σ_min of the column-scaled regressor of the plan.
    pub condition_number: f64,
    /// The robust reweighting, when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robust: Option<SpatialRobustDocument>,
    /// The held-out validation, with `--validate`: the position errors of the nominal
    /// and of the calibrated model at every observed point of the held-out poses.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub validation: Option<ValidationDocument>,
}

/// What a robust identification did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpatialRobustDocument {
    /// "huber" or "tukey".
    pub loss: &'static str,
    /// The robust scale of the whitened residuals (≈ 1 when σ is right).
    pub scale: f64,
    /// Reweightings run.
    pub reweightings: usize,
    /// Poses with weight below 1.
    pub downweighted: Vec<DownweightedPose>,
}

/// One down-weighted pose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DownweightedPose {
    /// 1-based pose.
    pub pose: usize,
    /// Its weight in [0, 1).
    pub weight: f64,
}

/// The outcome of a spatial identification.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialIdentifyOutcome {
    /// The full parameter vector (fixed ones at zero).
    pub params: Vec<f64>,
    /// Each pose's position residual (length unit; the RMS over its markers).
    pub pose_residuals: Vec<f64>,
    /// The document.
    pub document: SpatialIdentifyDocument,
}

/// Identifies the errors of a spatial robot (module docs; SPEC `identify`): generic
/// Gauss–Newton on the identified set, rows whitened by σ and σ_angle.
pub fn spatial_identify(
    robot: &SpatialRobot,
    data: &SpatialMeasurements,
    options: &IterativeOptions,
    robust: Option<RobustLoss>,
    seed: u64,
) -> Result<SpatialIdentifyOutcome> {
    let set = spatial_identified(robot, seed);
    let model = Subset {
        model: &robot.arm,
        kept: set.kept.clone(),
    };
    let noise = spatial_noise(robot, robot.sigma);
    let (f, robust_doc) = match robust {
        None => (
            fit(&model, &data.plan, &data.observations, Some(&noise), None, options)?,
            None,
        ),
        Some(loss) => {
            let r = fit_robust(&model, &data.plan, &data.observations, Some(&noise), loss, options)?;
            let downweighted = r
                .weights
                .iter()
                .enumerate()
                .filter(|(_, &w)| w < 1.0)
                .map(|(i, &w)| DownweightedPose { pose: i + 1, weight: w })
                .collect();
            let doc = SpatialRobustDocument {
                loss: match loss {
                    RobustLoss::Huber => "huber",
                    RobustLoss::Tukey => "tukey",
                },
                scale: r.scale,
                reweightings: r.iterations,
                downweighted,
            };
            (r.fit, Some(doc))
        }
    };
    let layout = model.layout();
    let full_layout = robot.arm.layout();
    let parameters = layout
        .params
        .iter()
        .enumerate()
        .map(|(j, prm)| EstimateDocument {
            name: prm.name.clone(),
            estimate: shown(prm.kind, f.params[j]),
            std: f
                .covariance
                .as_ref()
                .map(|c| shown(prm.kind, c[(j, j)].max(0.0).sqrt())),
        })
        .collect();
    let d = model.obs_dim();
    let m = data.plan.m();
    let pose = robot.arm.measure == Measure::Pose;
    let mut norms = vec![];
    let mut pose_residuals = Vec::with_capacity(m);
    let mut max_angle: f64 = 0.0;
    for i in 0..m {
        let r = &f.residuals[i * d..(i + 1) * d];
        let before = norms.len();
        norms.extend(point_errors(&robot.arm, r));
        if pose {
            max_angle = max_angle.max((r[3] * r[3] + r[4] * r[4] + r[5] * r[5]).sqrt().to_degrees());
        }
        let own = &norms[before..];
        pose_residuals.push((own.iter().map(|v| v * v).sum::<f64>() / own.len() as f64).sqrt());
    }
    let rms = (norms.iter().map(|v| v * v).sum::<f64>() / norms.len().max(1) as f64).sqrt();
    let sigma_hat = (d * m)
        .checked_sub(model.param_count())
        .filter(|&v| v > 0)
        .map(|v| (f.rss / v as f64).sqrt());
    let sv = scaled_singular_values(&model, &data.plan, Some(&noise));
    let (smax, smin) = (sv.first().copied().unwrap_or(0.0), sv.last().copied().unwrap_or(0.0));
    Ok(SpatialIdentifyOutcome {
        params: model.expand(&f.params),
        pose_residuals,
        document: SpatialIdentifyDocument {
            model: "spatial",
            n: data.plan.n(),
            m,
            method: "iterative",
            iterations: f.report.iterations,
            parameters,
            fixed: fixed_documents(&full_layout, &set),
            sigma_hat,
            rms_residual: rms,
            max_residual: norms.iter().copied().fold(0.0, f64::max),
            max_angle_residual: pose.then_some(max_angle),
            condition_number: if smin > 0.0 { smax / smin } else { f64::INFINITY },
            robust: robust_doc,
            validation: None,
        },
    })
}

/// The position errors of one pose's residual y ⊖ f: ‖r_k‖ for each marker, or the
/// position part of a pose.
fn point_errors<'a>(arm: &SpatialArm, r: &'a [f64]) -> impl Iterator<Item = f64> + 'a {
    let points = if arm.measure == Measure::Pose { 1 } else { r.len() / 3 };
    r.chunks(3)
        .take(points)
        .map(|c| (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt())
}

/// Validation on held-out measurements (SPEC `identify --validate`): the position
/// errors of the nominal model (π = 0) and of the calibrated model `params` (the full
/// vector) at every observed point of `held_out`, their RMS, maximum and 95th
/// percentile, and the improvement 100·(1 − RMS_calibrated/RMS_nominal).
pub fn spatial_validate(robot: &SpatialRobot, params: &[f64], held_out: &SpatialMeasurements) -> Result<Validation> {
    let arm = &robot.arm;
    arm.check_plan(&held_out.plan)?;
    let d = arm.obs_dim();
    let zero = vec![0.0; arm.param_count()];
    let errors = |at: &[f64]| -> Vec<f64> {
        let (mut f, mut r) = (vec![0.0; d], vec![0.0; d]);
        let mut out = vec![];
        for (i, q) in held_out.plan.poses().enumerate() {
            arm.predict(q, at, &mut f);
            arm.residual(&held_out.observations[i * d..(i + 1) * d], &f, &mut r);
            out.extend(point_errors(arm, &r));
        }
        out
    };
    Ok(compare(held_out.plan.m(), errors(&zero), errors(params)))
}

impl SpatialIdentifyOutcome {
    /// The outcome with the validation on `held_out` in its document
    /// ([`spatial_validate`]).
    pub fn with_validation(mut self, robot: &SpatialRobot, held_out: &SpatialMeasurements) -> Result<Self> {
        let v = spatial_validate(robot, &self.params, held_out)?;
        self.document.validation = Some(ValidationDocument::from(&v));
        Ok(self)
    }
}

#[cfg(feature = "render")]
impl SpatialIdentifyOutcome {
    /// The HTML calibration report: parameters with intervals, what is held at zero,
    /// the residual of each pose and the poses in three views.
    pub fn report_html(
        &self,
        robot: &SpatialRobot,
        data: &SpatialMeasurements,
        data_name: &str,
    ) -> std::result::Result<String, crate::render::plot::PlotError> {
        use crate::render::spatial_plot::{spatial_report_html, ParameterRow, SpatialReport};
        let doc = &self.document;
        spatial_report_html(&SpatialReport {
            name: &robot.name,
            arm: &robot.arm,
            plan: &data.plan,
            data_name,
            parameters: doc
                .parameters
                .iter()
                .map(|p| ParameterRow {
                    name: p.name.clone(),
                    estimate: p.estimate,
                    std: p.std,
                })
                .collect(),
            fixed: doc
                .fixed
                .iter()
                .map(|f| (f.name.clone(), f.absorbed_into.clone()))
                .collect(),
            residuals: self.pose_residuals.clone(),
            sigma_hat: doc.sigma_hat,
            iterations: doc.iterations,
        })
    }
}
