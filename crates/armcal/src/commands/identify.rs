//! `identify`: calibrate any robot from measurements, and its JSON document.
//!
//! A planar arm is identified by its exact complex estimator (docs/theory.md §2), the
//! paper's Steps 1–5, or robust IRLS on the exact estimator; every other robot by
//! Gauss–Newton on its identified set, rows whitened by its noise (GLS), optionally
//! robust. Whatever the estimator, the residual summary, σ̂, the condition number, the
//! warnings and the validation are computed here once, with one definition for every
//! robot (`estimate::report`, `estimate::warnings`, docs/theory.md §7).

use nalgebra::DMatrix;
use serde::Serialize;
use serde_json::Value;

use super::evaluate::equilibrated_condition;
use super::identified::{estimated_set, fixed_documents, identified_set, FixedDocument, IDENTIFIABILITY_SEED};
use super::json::{deg, to_value};
use super::prediction::{reported_covariance, reported_indices};
use crate::error::{Error, OptionsError, Result};
use crate::estimate::diagnostics::ParameterRow;
use crate::estimate::iterative::{fit_map_with, fit_with};
use crate::estimate::prior::Prior;
use crate::estimate::report::FitSummary;
use crate::estimate::robust::{fit_robust_with, identify_robust, RobustLoss};
use crate::estimate::validation::{validate, ErrorStats, Validation};
use crate::estimate::warnings::{calibration_warnings, diagnose, Warning, WarningInput};
use crate::estimate::{Identification, IterativeOptions, Method};
use crate::information::identifiable_set::IdentifiableSet;
use crate::model::plan::Measurements;
use crate::model::robot::{Errors, ParamCovariance, Robot};
use crate::model::subset::Subset;

/// How to identify, and what to check the result against.
#[derive(Debug, Clone, Default)]
pub struct IdentifyRequest {
    /// The estimator; `None`: the exact estimator for a planar arm, Gauss–Newton
    /// (iterative) for every other robot.
    pub method: Option<Method>,
    /// Options of the iterative estimator.
    pub iterative: IterativeOptions,
    /// Robust identification (IRLS with a median-based scale) with this loss.
    pub robust: Option<RobustLoss>,
    /// Held-out measurements: the nominal and the calibrated model's errors on them.
    pub validate: Option<Measurements>,
}

impl IdentifyRequest {
    /// Checks the request against the robot: the exact estimator is the planar arm's
    /// (model (1) is linear in its complex link vectors; no other model is).
    pub fn validate(&self, robot: &Robot) -> Result<(), OptionsError> {
        self.iterative.validate()?;
        if self.method == Some(Method::Exact) && robot.planar().is_none() {
            return Err(OptionsError::Conflict(
                "--method exact is the planar arm's estimator; this robot is identified by Gauss–Newton (--method iterative, the default)",
            ));
        }
        if self.robust.is_some() && robot.estimation().has_prior() {
            return Err(OptionsError::Conflict(
                "--robust reweights a plain least-squares fit; a robot file with a [prior] is identified by its MAP estimate: leave out one of them",
            ));
        }
        if self.robust.is_some() && self.method == Some(Method::Iterative) && robot.planar().is_some() {
            return Err(OptionsError::Conflict(
                "a planar arm's robust identification reweights the exact estimator: leave out --method iterative",
            ));
        }
        Ok(())
    }
}

/// What a robust identification did.
#[derive(Debug, Clone, PartialEq)]
pub struct RobustSummary {
    /// The loss.
    pub loss: RobustLoss,
    /// The robust scale of the residuals (length unit).
    pub scale: f64,
    /// Reweightings run.
    pub iterations: usize,
    /// Each pose's final weight in [0, 1].
    pub weights: Vec<f64>,
}

/// An identification with its residual summary, robust weights, validation and
/// warnings.
#[derive(Debug, Clone)]
pub struct IdentifyOutcome {
    /// The robot identified.
    pub robot: Robot,
    /// The data.
    pub data: Measurements,
    /// The estimator's name: `exact`, `iterative`, with `-robust` for a robust fit.
    pub method: String,
    /// The estimate: the model's full parameter vector (library units).
    pub params: Vec<f64>,
    /// The identified set: the parameters estimated, and those held at zero.
    pub set: IdentifiableSet,
    /// The covariance of the identified parameters (library units).
    pub covariance: Option<DMatrix<f64>>,
    /// Iterations (0 for the exact estimator).
    pub iterations: usize,
    /// Whether the estimator converged.
    pub converged: bool,
    /// Residuals, σ̂ and the nominal residual.
    pub summary: FitSummary,
    /// λ_max/λ_min of the equilibrated information of the data's poses.
    pub condition_number: f64,
    /// The planar estimator's result (Δθ, residual vectors), for a planar arm.
    pub planar: Option<Identification>,
    /// The robust weights, when robust identification was asked for.
    pub robust: Option<RobustSummary>,
    /// The validation on held-out poses, when asked for.
    pub validation: Option<Validation>,
    /// What a calibration engineer should check ([`calibration_warnings`]).
    pub warnings: Vec<Warning>,
    /// The measurement σ of the robot, if known.
    pub sigma: Option<f64>,
}

/// Identifies the errors of `robot` from `data` (module docs), validates them on
/// held-out poses, and collects the warnings.
///
/// Errors: the estimator's ([`crate::Error::NotIdentifiable`],
/// [`crate::Error::RankDeficient`], [`crate::Error::NotConverged`], …) and bad
/// held-out data.
pub fn identify(robot: &Robot, data: &Measurements, request: &IdentifyRequest) -> Result<IdentifyOutcome> {
    identify_with(robot, data, request, &std::sync::atomic::AtomicBool::new(false))
}

/// [`identify`], stopped with [`Error::Cancelled`](crate::Error::Cancelled) once
/// `cancel` is set (Ctrl-C): Gauss–Newton checks it between chunks of poses, so a fit
/// of a million poses stops within milliseconds.
pub fn identify_with(
    robot: &Robot,
    data: &Measurements,
    request: &IdentifyRequest,
    cancel: &std::sync::atomic::AtomicBool,
) -> Result<IdentifyOutcome> {
    identify_observed(robot, data, request, cancel, &|_, _| {})
}

/// The stages [`identify_observed`] reports: the identified set, the fit, the
/// condition number, the residual summary and validation, the warnings.
pub const IDENTIFY_STAGES: usize = 5;

/// [`identify_with`], calling `progress(done, IDENTIFY_STAGES)` as each stage ends
/// (Python's `progress=`).
pub fn identify_observed(
    robot: &Robot,
    data: &Measurements,
    request: &IdentifyRequest,
    cancel: &std::sync::atomic::AtomicBool,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<IdentifyOutcome> {
    let stage = |k: usize| progress(k, IDENTIFY_STAGES);
    identify_inner(robot, data, request, cancel, &stage).map_err(|e| match e {
        // A failed fit says what in the data points to a wrong convention.
        e @ (Error::NotConverged(_) | Error::Implausible { .. } | Error::IterativeFailed { .. }) => {
            let hints = diagnose(robot, data, robot.sigma());
            if hints.is_empty() {
                e
            } else {
                let diagnosis = hints.iter().map(|h| h.to_string()).collect::<Vec<_>>().join("; ");
                Error::Diagnosed {
                    error: Box::new(e),
                    diagnosis,
                }
            }
        }
        e => e,
    })
}

fn identify_inner(
    robot: &Robot,
    data: &Measurements,
    request: &IdentifyRequest,
    cancel: &std::sync::atomic::AtomicBool,
    stage: &dyn Fn(usize),
) -> Result<IdentifyOutcome> {
    // Data under several payloads identify what one payload cannot (the stiffness k_J
    // of the lumped form): the identified set is drawn over the payloads they hold.
    let widened = robot.with_payloads_of(&data.plan);
    let robot: &Robot = &widened;
    request.validate(robot)?;
    let sigma = robot.sigma();
    let prior = robot.estimation().has_prior().then(|| Prior {
        std: robot.estimation().prior.clone(),
    });
    let set = match prior {
        Some(_) => estimated_set(robot, IDENTIFIABILITY_SEED)?,
        None => identified_set(robot, IDENTIFIABILITY_SEED)?,
    };
    stage(1);
    // The Gauss–Newton fit's residuals y ⊖ f(q, π̂), for the summary.
    let mut fit_residuals: Option<Vec<f64>> = None;
    let planar_fit = match robot.planar() {
        Some(arm) => Some(match request.robust {
            Some(loss) => {
                let r = identify_robust(arm, data, loss)?;
                let robust = RobustSummary {
                    loss,
                    scale: r.scale,
                    iterations: r.iterations,
                    weights: r.weights.clone(),
                };
                (r.result, Some(robust))
            }
            None => (
                crate::identify(arm, data, request.method.unwrap_or(Method::Exact), &request.iterative)?,
                None,
            ),
        }),
        None => None,
    };
    let (params, covariance, iterations, converged, method, robust, planar, condition_number) = match planar_fit {
        Some((r, robust)) => {
            let arm = robot.planar().expect("a planar fit is of a planar arm");
            let method = match &robust {
                Some(_) => format!("{}-robust", r.method.name()),
                None => r.method.name().to_string(),
            };
            (
                r.errors.to_params(arm),
                r.covariance.as_ref().map(|c| c.matrix.clone()),
                r.iterations(),
                r.report.as_ref().is_none_or(|rep| rep.was_successful()),
                method,
                robust,
                Some(r.clone()),
                r.condition_number,
            )
        }
        None => {
            let model = Subset {
                model: robot.model(),
                kept: set.kept.clone(),
            };
            let s = sigma.unwrap_or(1.0);
            let noise = robot.noise(s);
            let (f, robust) = match (request.robust, &prior) {
                (None, Some(prior)) => (
                    fit_map_with(
                        &model,
                        &data.plan,
                        &data.observations,
                        Some(&noise),
                        &prior.restricted(&set.kept),
                        &request.iterative,
                        cancel,
                    )?,
                    None,
                ),
                (None, None) => (
                    fit_with(
                        &model,
                        &data.plan,
                        &data.observations,
                        Some(&noise),
                        None,
                        &request.iterative,
                        cancel,
                    )?,
                    None,
                ),
                (Some(loss), _) => {
                    let r = fit_robust_with(
                        &model,
                        &data.plan,
                        &data.observations,
                        Some(&noise),
                        loss,
                        &request.iterative,
                        cancel,
                    )?;
                    let robust = RobustSummary {
                        loss,
                        scale: r.scale * s,
                        iterations: r.iterations,
                        weights: r.weights.clone(),
                    };
                    (r.fit, Some(robust))
                }
            };
            let method = if robust.is_some() {
                "iterative-robust"
            } else {
                "iterative"
            };
            fit_residuals = Some(f.residuals.clone());
            stage(2);
            (
                model.expand(&f.params),
                f.covariance.clone(),
                f.report.iterations,
                f.report.was_successful(),
                method.to_string(),
                robust,
                None,
                match f.nominal_condition {
                    Some(c) => c,
                    None => equilibrated_condition(&model, &data.plan, &noise, cancel)?,
                },
            )
        }
    };
    stage(3);
    let mut summary = match (&planar, fit_residuals) {
        // The exact estimator's residual vectors P_i − f(Q_i, ΔΠ̂) are y ⊖ f(q, π).
        (Some(r), _) => {
            let res = r.residuals.iter().flatten().copied().collect();
            FitSummary::with_residuals_with(robot, data, &params, res, set.kept.len(), sigma, cancel)?
        }
        // Gauss–Newton's are the same function of the same π̂ (the identified set's
        // model predicts what the full model does at the expanded vector).
        (None, Some(res)) => FitSummary::with_residuals_with(robot, data, &params, res, set.kept.len(), sigma, cancel)?,
        (None, None) => FitSummary::new(robot, data, &params, set.kept.len(), sigma),
    };
    if let Some(rb) = &robust {
        // A robust fit's σ̂ is its robust scale, which outliers do not inflate.
        summary.sigma_hat = Some(rb.scale);
        summary.sigma_scale = sigma.map(|s| rb.scale / s);
    }
    let validation = match &request.validate {
        Some(held) => Some(validate(robot, &params, held)?),
        None => None,
    };
    stage(4);
    let reference_std = reference_std(robot, &set.kept, &summary, sigma)?;
    let warnings = calibration_warnings(&WarningInput {
        robot,
        summary: &summary,
        sigma,
        kept: &set.kept,
        params: &params,
        covariance: covariance.as_ref(),
        reference_std: reference_std.as_deref(),
        data: Some(data),
    });
    stage(5);
    Ok(IdentifyOutcome {
        robot: robot.clone(),
        data: data.clone(),
        method,
        params,
        set,
        covariance,
        iterations,
        converged,
        summary,
        condition_number,
        planar,
        robust,
        validation,
        warnings,
        sigma,
    })
}

/// How near D-optimal the reference design of the "poorly identified" warning is
/// (max_c d(c, w) ≤ p·(1 + 10⁻²), a D-efficiency ≥ 99 %). On the UR5 its standard
/// errors are within 4 % of the design to 10⁻³ (at a tenth of the iterations); the
/// warning's threshold is a ratio of 3.
const REFERENCE_TOLERANCE: f64 = 1e-2;

/// The standard error of each identified parameter under an optimal plan of the data's
/// size at σ̂ (`estimate::warnings`): the Hadamard optimum σ̂/(√m·s_j) of a planar arm,
/// else the D-optimal approximate design over the joint box (the reference of
/// `plan`'s efficiency, seed 1, D-optimal to [`REFERENCE_TOLERANCE`]).
fn reference_std(robot: &Robot, kept: &[usize], s: &FitSummary, sigma: Option<f64>) -> Result<Option<Vec<f64>>> {
    let Some(sh) = s.sigma_hat else {
        return Ok(None);
    };
    let root_m = (s.m as f64).sqrt();
    let scales = robot.model().scales();
    if robot.planar().is_some() {
        return Ok(Some(kept.iter().map(|&j| sh / (root_m * scales[j])).collect()));
    }
    let sg = sigma.unwrap_or(sh);
    let model = Subset {
        model: robot.model(),
        kept: kept.to_vec(),
    };
    // The reference depends on the robot, the identified set and σ alone: computed once
    // per robot (a Python session identifies many data sets on one robot).
    let key = format!("identify reference: kept {kept:?}, sigma {:x}", sg.to_bits());
    let c = robot.memo().get_or(&key, || {
        super::efficiency::optimal_covariance(&model, &robot.noise(sg), 1, REFERENCE_TOLERANCE)
    })?;
    Ok(c.map(|c| {
        (0..kept.len())
            .map(|a| sh / sg * (c[(a, a)].max(0.0) / s.m as f64).sqrt())
            .collect()
    }))
}

/// One identified parameter of `identify --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimateDocument {
    /// The name ([`Robot::parameters`]).
    pub name: String,
    /// The estimate (its unit).
    pub estimate: f64,
    /// Its standard error.
    pub std: Option<f64>,
    /// "deg", the length unit ("length" when the robot file names none), or "1".
    pub unit: &'static str,
    /// The lower end of the 95 % interval, estimate − 1.96·std.
    pub lower: Option<f64>,
    /// The upper end, estimate + 1.96·std.
    pub upper: Option<f64>,
    /// True when the robot file's `[prior]` gives it a prior: the estimate is then the
    /// MAP estimate and `std` the posterior standard deviation (docs/theory.md §8).
    pub prior: bool,
}

/// The z of a two-sided 95 % normal interval.
pub const Z_95: f64 = 1.96;

impl IdentifyOutcome {
    /// The identified errors as an errors file's contents ([`Errors`]): π, σ̂ and the
    /// covariance of the identified parameters.
    pub fn errors(&self) -> Errors {
        Errors {
            params: self.params.clone(),
            sigma_hat: self.summary.sigma_hat,
            covariance: self.covariance.as_ref().map(|c| ParamCovariance {
                indices: self.set.kept.clone(),
                matrix: c.clone(),
            }),
        }
    }

    /// The identified errors as an errors file (`identify --output`), with σ̂ and the
    /// covariance, and a comment naming the estimator and `source` (the data's name).
    pub fn errors_toml(&self, source: Option<&str>) -> String {
        let mut comment = format!(
            "identified by armcal {} ({} estimator) from {} poses",
            env!("CARGO_PKG_VERSION"),
            self.method,
            self.data.m()
        );
        if let Some(src) = source {
            comment.push_str(&format!(" of {src}"));
        }
        crate::io::errors_file::errors_file_text(&self.robot, &self.errors(), Some(&comment))
    }

    /// The reported parameters ([`Robot::parameters`]) the identified set determines,
    /// with their estimates, standard errors and 95 % intervals, in output units.
    pub fn parameters(&self) -> Vec<EstimateDocument> {
        self.reported_parameters().0
    }

    /// The covariance of [`IdentifyOutcome::parameters`], in their order and output
    /// units (degrees for angles).
    pub fn reported_covariance(&self) -> Option<Vec<Vec<f64>>> {
        self.reported_parameters().1
    }

    /// [`IdentifyOutcome::parameters`] and [`IdentifyOutcome::reported_covariance`],
    /// from one T·C·Tᵀ.
    fn reported_parameters(&self) -> (Vec<EstimateDocument>, Option<Vec<Vec<f64>>>) {
        let params = self.robot.parameters();
        let values = self.robot.reported(&self.params);
        let (indices, cov) = match &self.covariance {
            Some(c) => {
                let (i, c) = reported_covariance(&self.robot, &self.set.kept, c);
                (i, Some(c))
            }
            None => (reported_indices(&self.robot, &self.set.kept), None),
        };
        let unit: Vec<f64> = indices.iter().map(|&i| Robot::shown(params[i].kind, 1.0)).collect();
        let documents = indices
            .iter()
            .enumerate()
            .map(|(a, &i)| {
                let kind = params[i].kind;
                let estimate = Robot::shown(kind, values[i]);
                let std = cov.as_ref().map(|c| Robot::shown(kind, c[(a, a)].max(0.0).sqrt()));
                EstimateDocument {
                    name: params[i].name.clone(),
                    estimate,
                    std,
                    unit: self.robot.unit_of(kind),
                    lower: std.map(|s| estimate - Z_95 * s),
                    upper: std.map(|s| estimate + Z_95 * s),
                    prior: self.robot.estimation().prior_of(i).is_some(),
                }
            })
            .collect();
        let covariance = cov.map(|cov| {
            (0..indices.len())
                .map(|a| (0..indices.len()).map(|b| cov[(a, b)] * unit[a] * unit[b]).collect())
                .collect()
        });
        (documents, covariance)
    }

    /// The rows of the table of identified errors, the one table of the CLI and the
    /// report: a planar arm's Δl_k, Δθ_k, Δq_k and base; every other robot's
    /// identified parameters, each with its unit.
    pub fn table_rows(&self) -> Vec<ParameterRow> {
        if let (Some(arm), Some(r)) = (self.robot.planar(), &self.planar) {
            return crate::estimate::diagnostics::parameter_rows(arm, r);
        }
        self.parameters()
            .into_iter()
            .map(|p| ParameterRow {
                label: format!("{} ({}){}", p.name, p.unit, if p.prior { " [prior]" } else { "" }),
                estimate: p.estimate,
                std: p.std,
            })
            .collect()
    }

    /// The calibrated URDF (`identify --urdf-out`), lengths of a planar robot file in
    /// `planar_unit` ([`crate::io::urdf_out::calibrated_urdf_text`]).
    pub fn urdf(&self, planar_unit: crate::model::robot::LengthUnit) -> Result<String> {
        Ok(crate::io::urdf_out::calibrated_urdf_text(
            &self.robot,
            &self.params,
            planar_unit,
        )?)
    }

    /// The self-contained HTML calibration report (`identify --report`), `data_name`
    /// naming the measurements.
    #[cfg(feature = "render")]
    pub fn report_html(&self, data_name: &str) -> Result<String, crate::render::plot::PlotError> {
        use crate::render::report::{calibration_html, CalibrationReport};
        let rows = self.table_rows();
        let layout = self.robot.model().layout();
        let names: Vec<String> = self.set.kept.iter().map(|&k| layout.params[k].name.clone()).collect();
        let correlation = self.covariance.as_ref().map(|c| {
            let d: Vec<f64> = (0..c.nrows())
                .map(|i| c[(i, i)].max(f64::MIN_POSITIVE).sqrt())
                .collect();
            DMatrix::from_fn(c.nrows(), c.ncols(), |i, j| c[(i, j)] / (d[i] * d[j]))
        });
        let fixed: Vec<(String, Vec<String>)> = fixed_documents(&layout, &self.set)
            .into_iter()
            .map(|f| match f.held_by {
                "fixed" => (f.name, vec!["fixed by the robot file".to_string()]),
                _ => (f.name, f.absorbed_into),
            })
            .collect();
        calibration_html(&CalibrationReport {
            robot: &self.robot,
            data: &self.data,
            data_name,
            method: &self.method,
            iterations: self.iterations,
            sigma: self.sigma,
            params: &self.params,
            summary: &self.summary,
            rows: &rows,
            correlation: correlation.as_ref().map(|c| (names.as_slice(), c)),
            fixed: &fixed,
            warnings: &self.warnings,
            condition_number: self.condition_number,
        })
    }

    /// The document of `identify --json` (docs/formats.md).
    pub fn to_json(&self) -> Value {
        to_value(&self.document())
    }

    /// The document of `identify --json`.
    pub fn document(&self) -> IdentifyDocument {
        let robot = &self.robot;
        let s = &self.summary;
        let planar = robot.planar().zip(self.planar.as_ref());
        let cov = planar.and_then(|(_, r)| r.covariance.as_ref());
        // Under a joint map the angles are the URDF readings' (`model::planar::joint_map`); no
        // standard deviation changes.
        let errors = planar.map(|(arm, r)| r.errors.file_convention(arm));
        let (parameters, covariance) = self.reported_parameters();
        let fixed = match self.set.fixed.is_empty() {
            true => vec![],
            false => fixed_documents(&robot.model().layout(), &self.set),
        };
        IdentifyDocument {
            model: robot.kind(),
            n: robot.joint_count(),
            m: self.data.m(),
            method: self.method.clone(),
            iterations: self.iterations,
            dl: errors.as_ref().map(|e| e.dl.clone()),
            dl_std: cov.map(|c| c.dl_std()),
            dtheta: planar.map(|(arm, r)| deg(&arm.orientations_in_readings(&r.dtheta))),
            dtheta_std: cov.map(|c| deg(&c.dtheta_std())),
            dq: errors.as_ref().map(|e| deg(&e.dq)),
            dq_std: cov.map(|c| deg(&c.dq_std())),
            base: errors.as_ref().and_then(|e| e.base),
            base_std: cov.and_then(|c| c.base_std()),
            parameters,
            fixed,
            sigma_hat: s.sigma_hat,
            sigma_scale: s.sigma_scale,
            rms_residual: s.rms_residual,
            max_residual: s.max_residual,
            max_angle_residual: s.max_angle_residual.map(f64::to_degrees),
            nominal_rms_residual: s.nominal_rms_residual,
            condition_number: self.condition_number,
            converged: self.converged,
            warnings: self
                .warnings
                .iter()
                .map(|w| WarningDocument {
                    kind: w.kind(),
                    message: w.to_string(),
                })
                .collect(),
            covariance,
            robust: self.robust.as_ref().map(|rb| RobustDocument {
                loss: match rb.loss {
                    RobustLoss::Huber => "huber",
                    RobustLoss::Tukey => "tukey",
                },
                scale: rb.scale,
                iterations: rb.iterations,
                reweightings: rb.iterations,
                weights: rb.weights.clone(),
                downweighted: rb
                    .weights
                    .iter()
                    .enumerate()
                    .filter(|(_, &w)| w < 0.5)
                    .map(|(i, &weight)| DownweightedDocument {
                        pose: i + 1,
                        residual: s.pose_residuals[i],
                        weight,
                    })
                    .collect(),
            }),
            validation: self.validation.as_ref().map(ValidationDocument::from),
        }
    }
}

/// One warning of `identify --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WarningDocument {
    /// Its kind ([`Warning::kind`]).
    pub kind: &'static str,
    /// The sentence the CLI prints.
    pub message: String,
}

/// The document of `identify --json` (docs/formats.md): the identified errors with
/// their standard errors and intervals, the fit and the warnings. The same keys for
/// every robot, `null` where a key does not apply.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct IdentifyDocument {
    /// "planar" or "spatial".
    pub model: &'static str,
    /// Joints n.
    pub n: usize,
    /// Poses m.
    pub m: usize,
    /// `"exact"` or `"iterative"`, with `-robust` appended for a robust fit.
    pub method: String,
    /// Iterations (0 for the exact estimator).
    pub iterations: usize,
    /// Δl_k (planar arms).
    pub dl: Option<Vec<f64>>,
    /// σ(Δl_k).
    pub dl_std: Option<Vec<f64>>,
    /// Δθ_k (deg).
    pub dtheta: Option<Vec<f64>>,
    /// σ(Δθ_k) (deg).
    pub dtheta_std: Option<Vec<f64>>,
    /// Δq_k (deg).
    pub dq: Option<Vec<f64>>,
    /// σ(Δq_k) (deg).
    pub dq_std: Option<Vec<f64>>,
    /// (x₀, y₀), when identified.
    pub base: Option<[f64; 2]>,
    /// σ(x₀), σ(y₀).
    pub base_std: Option<[f64; 2]>,
    /// Every identified parameter, with its unit and 95 % interval.
    pub parameters: Vec<EstimateDocument>,
    /// The parameters held at zero and what absorbs them.
    pub fixed: Vec<FixedDocument>,
    /// σ̂ = `sigma_scale`·σ (length unit; docs/theory.md §7).
    pub sigma_hat: Option<f64>,
    /// √(Σ‖r̃_i‖²/(d·m − p)) of the whitened residuals.
    pub sigma_scale: Option<f64>,
    /// RMS over the observed points of the position residual.
    pub rms_residual: f64,
    /// Largest position residual of a point.
    pub max_residual: f64,
    /// Largest orientation residual (degrees), for a pose measurement.
    pub max_angle_residual: Option<f64>,
    /// `rms_residual` of the nominal model on the same data.
    pub nominal_rms_residual: f64,
    /// λ_max/λ_min of the equilibrated information of the data's poses.
    pub condition_number: f64,
    /// Whether the estimator converged.
    pub converged: bool,
    /// The calibration warnings.
    pub warnings: Vec<WarningDocument>,
    /// The covariance of `parameters`, in their order (output units).
    pub covariance: Option<Vec<Vec<f64>>>,
    /// The robust fit, with `--robust`.
    pub robust: Option<RobustDocument>,
    /// The held-out validation, with `--validate`.
    pub validation: Option<ValidationDocument>,
}

/// The robust part of `identify --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobustDocument {
    /// "huber" or "tukey".
    pub loss: &'static str,
    /// The robust scale of the residuals (length unit).
    pub scale: f64,
    /// IRLS iterations.
    pub iterations: usize,
    /// The same (the name spatial documents used).
    pub reweightings: usize,
    /// Weight of each pose.
    pub weights: Vec<f64>,
    /// Poses with weight below 0.5.
    pub downweighted: Vec<DownweightedDocument>,
}

/// A down-weighted pose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DownweightedDocument {
    /// 1-based pose.
    pub pose: usize,
    /// Its position residual.
    pub residual: f64,
    /// Its weight.
    pub weight: f64,
}

/// The validation part of `identify --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ValidationDocument {
    /// Held-out poses.
    pub m: usize,
    /// Position errors of the nominal model.
    pub nominal: ErrorStatsDocument,
    /// Position errors of the calibrated model.
    pub calibrated: ErrorStatsDocument,
    /// 100·(1 − rms_calibrated/rms_nominal).
    pub improvement_percent: f64,
}

impl From<&Validation> for ValidationDocument {
    fn from(val: &Validation) -> ValidationDocument {
        let stats = |s: &ErrorStats| ErrorStatsDocument {
            rms: s.rms,
            max: s.max,
            p95: s.p95,
        };
        ValidationDocument {
            m: val.m,
            nominal: stats(&val.nominal),
            calibrated: stats(&val.calibrated),
            improvement_percent: val.improvement_percent,
        }
    }
}

/// Position error statistics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ErrorStatsDocument {
    /// RMS.
    pub rms: f64,
    /// Maximum.
    pub max: f64,
    /// 95th percentile.
    pub p95: f64,
}
