//! The warnings of a calibration, typed and the same for every robot: what an
//! engineer should check before trusting identified errors. Each variant carries its
//! numbers; its `Display` is the message the CLI prints, and the JSON `warnings` array
//! holds `{ kind, message }` ([`Warning::kind`]).
//!
//! On the whitened residuals r̃_i of [`FitSummary`] (docs/theory.md §7):
//! - σ: (d·m − p)·s² ~ χ²(d·m − p) for the scale s = `sigma_scale`, so s outside its
//!   two-sided 99 % interval says that σ (or the noise model) does not describe the
//!   data ([`Warning::SigmaInconsistent`], [`Warning::NoiseModelMismatch`]);
//! - outliers: ‖r̃_i‖² ≈ s²·χ²(d) (leverage neglected), and a pose is flagged when
//!   ‖r̃_i‖ > c_d·s with P(χ²(d) > c_d²) = 1/(100·m), so that a clean data set flags
//!   any pose with probability ≈ 1 % (c_2 = √(2·ln(100·m)) exactly; the χ² tail of
//!   `estimate::diagnostics` otherwise);
//! - a parameter is poorly identified when its standard error exceeds 3× that of an
//!   optimal plan of the same size, at the same σ̂: for a planar arm σ̂/(√m·l_k) for
//!   Δθ_k and σ̂/√m for a length (formula (25) of the paper, the Hadamard optimum); for
//!   every other robot σ̂·√((M*⁻¹)_jj/m)/σ with M* the information per pose of the
//!   D-optimal approximate design over the joint box, to 1 % (`commands::efficiency`);
//! - an estimate is large when a length error exceeds 5 % of the arm's length scale
//!   or an angle 5°: geometric errors are small, and large ones are usually a unit, a
//!   convention or a frame mistake (the base's placement in the device's frame is
//!   exempt: it is as large as the device is far away);
//! - the readings are in radians when every revolute joint reading lies within ±2π
//!   "degrees" (three poses or more): no real calibration plan turns so little;
//! - a convention is wrong when the uncalibrated model misses the data by more than
//!   100·σ (RMS): the message lists the usual causes, with that ratio (near 1000 for a
//!   mm/m mix-up), and `estimate::conventions` looks for the base frame, a joint
//!   coupling and the marker order, each with the RMS it brings.

use std::fmt;

use nalgebra::DMatrix;

use crate::estimate::diagnostics::{chi2_upper_quantile, sigma_consistency, significant, SigmaWarning};
use crate::estimate::report::FitSummary;
use crate::model::calibration_model::ParamKind;
use crate::model::robot::Robot;

/// A length error above this fraction of the arm's length scale is large.
pub const LARGE_LENGTH: f64 = 0.05;
/// An angle error above this (rad, 5°) is large.
pub const LARGE_ANGLE: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// A parameter whose standard error is much larger than a plan of the same size in
/// which each pose measured its full effect would give (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct PoorParameter {
    /// The parameter's name in the model, e.g. "Δθ3" or "d_phiy_joint_2".
    pub name: String,
    /// Its standard error in output units (degrees for an angle).
    pub std: f64,
    /// The unit of `std`: "°" for an angle, "" for a length.
    pub unit: &'static str,
    /// Ratio to the reference standard error.
    pub ratio: f64,
}

/// One warning about a calibration.
#[derive(Debug, Clone, PartialEq)]
pub enum Warning {
    /// Under a noise model that is not iid σ (a `[noise]` table, or σ and σ_angle of
    /// a pose measurement) the whitened residuals should have unit scale; their scale
    /// is outside its 99 % χ² interval around 1.
    NoiseModelMismatch {
        /// The whitened residual scale.
        scale: f64,
        /// The 99 % interval around 1.
        interval: (f64, f64),
        /// Which noise model: "the \[noise\] model" or "σ and σ_angle".
        model: &'static str,
    },
    /// σ̂ is outside its 99 % χ² interval for the expected σ (iid noise).
    SigmaInconsistent(SigmaWarning),
    /// A pose's whitened residual exceeds the outlier threshold c_d·s.
    Outlier {
        /// The pose, 0-based.
        pose: usize,
        /// Its position residual (length unit).
        residual: f64,
        /// ‖r̃_i‖/s.
        z: f64,
        /// The threshold c_d.
        threshold: f64,
    },
    /// A parameter's standard error is far above the reference (module docs).
    PoorlyIdentified(PoorParameter),
    /// An estimate is large for the arm (module docs).
    LargeError {
        /// The parameter's name in the model.
        name: String,
        /// The estimate in output units (degrees for an angle).
        value: f64,
        /// The bound it exceeds, in the same units.
        bound: f64,
        /// True for an angle.
        angle: bool,
    },
    /// d·m = p: σ̂ and the standard errors cannot be estimated.
    NoRedundancy,
    /// Every revolute joint reading lies within ±2π "degrees": readings in radians
    /// read as degrees.
    AngleUnit {
        /// The largest |reading| of a revolute joint (degrees, as read).
        max_reading: f64,
    },
    /// The uncalibrated model misses the data by more than 100·σ: a convention, not a
    /// geometric error.
    NominalLarge {
        /// The nominal RMS residual (length unit).
        nominal_rms: f64,
        /// Its ratio to σ.
        ratio: f64,
    },
    /// A rigid motion brings the uncalibrated model far nearer the data: they are in
    /// another frame than the base (`estimate::conventions`).
    BaseFrame {
        /// The raw nominal RMS (length unit).
        raw_rms: f64,
        /// The RMS after the registration.
        registered_rms: f64,
        /// ‖t‖ of the registration (length unit).
        translation: f64,
        /// Its rotation angle (degrees).
        angle_deg: f64,
    },
    /// A coupling the robot file does not give, θ_joint = q_joint + factor·q_plus,
    /// brings the uncalibrated model far nearer the data (`estimate::conventions`).
    Coupling {
        /// The coupled joint's name.
        joint: String,
        /// The joint whose reading is added.
        plus: String,
        /// The factor (±1).
        factor: f64,
        /// The registered nominal RMS with the coupling.
        rms: f64,
        /// The registered nominal RMS without it.
        baseline: f64,
    },
    /// The calibrated model fits the data worse than the nominal one. Least squares and
    /// the MAP estimate cannot (at π̂ the data's whitened RSS ≤ Φ(π̂) ≤ Φ(0), the
    /// nominal RSS); a robust fit, which weighs poses unequally, or a fit stopped in a
    /// local minimum can.
    WorseThanNominal {
        /// The calibrated RMS residual.
        rms: f64,
        /// The nominal RMS residual.
        nominal_rms: f64,
    },
    /// Compliance coefficients were identified from data of one payload: a lumped
    /// c_{J,L} = 10⁶·k_J·m_L·|g| cannot tell the mass from the stiffness, so it predicts
    /// the deflection under that payload only (docs/theory.md §10).
    CompliancePayload {
        /// The identified coefficients' names.
        coefficients: Vec<String>,
    },
    /// Another order of the measured markers brings the uncalibrated model far nearer
    /// the data (`estimate::conventions`).
    MarkerOrder {
        /// The measured marker (1-based) that each of the robot file's markers is.
        order: Vec<usize>,
        /// The registered nominal RMS in that order.
        rms: f64,
        /// The registered nominal RMS as read.
        baseline: f64,
    },
}

impl Warning {
    /// The warning's kind, as JSON names it: `noise_model`, `sigma`, `outlier`,
    /// `poorly_identified`, `large_error`, `no_redundancy`, `angle_unit`,
    /// `nominal_large`, `base_frame`, `coupling`, `marker_order`, `worse_than_nominal`,
    /// `compliance_payload`.
    pub fn kind(&self) -> &'static str {
        match self {
            Warning::NoiseModelMismatch { .. } => "noise_model",
            Warning::SigmaInconsistent(_) => "sigma",
            Warning::Outlier { .. } => "outlier",
            Warning::PoorlyIdentified(_) => "poorly_identified",
            Warning::LargeError { .. } => "large_error",
            Warning::NoRedundancy => "no_redundancy",
            Warning::AngleUnit { .. } => "angle_unit",
            Warning::NominalLarge { .. } => "nominal_large",
            Warning::BaseFrame { .. } => "base_frame",
            Warning::Coupling { .. } => "coupling",
            Warning::MarkerOrder { .. } => "marker_order",
            Warning::WorseThanNominal { .. } => "worse_than_nominal",
            Warning::CompliancePayload { .. } => "compliance_payload",
        }
    }
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Warning::NoiseModelMismatch { scale, interval, model } => write!(
                f,
                "under {model} the whitened residual scale {scale:.3} is outside the 99% interval [{:.3}, {:.3}] around 1: the noise model does not describe these data",
                interval.0, interval.1
            ),
            Warning::SigmaInconsistent(w) => write!(f, "{w}"),
            Warning::Outlier {
                pose,
                residual,
                z,
                threshold,
            } => write!(
                f,
                "pose {} has a residual of {} ({z:.1}σ): an outlier (threshold {threshold:.1}σ)",
                pose + 1,
                significant(*residual, 4)
            ),
            Warning::PoorlyIdentified(p) => write!(
                f,
                "{} is poorly identified: its standard error {}{} is {:.1}× that of an optimal plan of the same size",
                p.name,
                significant(p.std, 3),
                p.unit,
                p.ratio
            ),
            Warning::LargeError {
                name,
                value,
                bound,
                angle,
            } => {
                if *angle {
                    write!(
                        f,
                        "{name} = {}° is a large angle error (above {}°): check the angle unit of the joint readings (degrees), the joints' zero and sense conventions, and the base frame",
                        significant(*value, 4),
                        significant(*bound, 3)
                    )
                } else {
                    write!(
                        f,
                        "{name} = {} is a large length error (above {}, 5% of the arm's size): check that the data and the robot file use the same length unit, the marker positions and order, and the base frame",
                        significant(*value, 4),
                        significant(*bound, 3)
                    )
                }
            }
            Warning::NoRedundancy => write!(
                f,
                "d·m = p: no redundancy, so σ̂ and the standard errors cannot be estimated"
            ),
            Warning::AngleUnit { max_reading } => write!(
                f,
                "every revolute joint reading is within ±{}° (at most 2π): the readings look like radians read as degrees; give --angle-unit rad (or `angle_unit = \"rad\"` in [data])",
                significant(*max_reading, 4)
            ),
            Warning::NominalLarge { nominal_rms, ratio } => write!(
                f,
                "the uncalibrated model misses the data by an RMS of {} ({:.0}×σ): geometric errors are small, so check the conventions: the angle unit of the readings, the length unit (a ratio near 1000 is mm against m), a joint coupling of the controller (J3 read relative to J2: errors that grow with J2), the marker order, the base frame",
                significant(*nominal_rms, 4),
                ratio
            ),
            Warning::BaseFrame {
                raw_rms,
                registered_rms,
                translation,
                angle_deg,
            } => write!(
                f,
                "a rigid motion of {} and {}° brings the uncalibrated model's RMS from {} to {}: the measurements are in another frame than the base link; keep the \"base\" group in `errors` (\"placement\" has it), and if the fit fails, express the data in the base frame",
                significant(*translation, 4),
                significant(*angle_deg, 3),
                significant(*raw_rms, 4),
                significant(*registered_rms, 4)
            ),
            Warning::Coupling {
                joint,
                plus,
                factor,
                rms,
                baseline,
            } => write!(
                f,
                "with θ({joint}) = q({joint}) {} q({plus}) the uncalibrated model's RMS (after a rigid registration) drops from {} to {}: the controller reads {joint} relative to {plus} (FANUC's J2/J3 interaction is factor = 1); add [[coupling]] joint = \"{joint}\", plus = \"{plus}\", factor = {factor} to the robot file",
                if *factor < 0.0 { "−" } else { "+" },
                significant(*baseline, 4),
                significant(*rms, 4)
            ),
            Warning::WorseThanNominal { rms, nominal_rms } => write!(
                f,
                "the calibrated model fits these data worse than the nominal one (RMS residual {} against {}): a robust fit that down-weighted many poses, or a fit stopped in a local minimum; check the outliers and the conventions",
                significant(*rms, 4),
                significant(*nominal_rms, 4)
            ),
            Warning::CompliancePayload { coefficients } => write!(
                f,
                "the compliance coefficients ({}) were identified under one payload: each lumps a stiffness with the weight below it (c = 10⁶·k·m·|g|), and one payload cannot tell the two apart, so they predict the sag under this payload only; a heavier tool or part changes the coefficients of the tip (c_J_tip) in proportion to the mass it adds. Measured under two or more payloads (a `payload` column; `plan --payloads`), the stiffness k_J is identified too and predicts any payload",
                coefficients.join(", ")
            ),
            Warning::MarkerOrder { order, rms, baseline } => write!(
                f,
                "reading the measured markers in the order {} brings the uncalibrated model's RMS (after a rigid registration) from {} to {}: check the marker columns of the data against measure.markers",
                order.iter().map(|k| k.to_string()).collect::<Vec<_>>().join(", "),
                significant(*baseline, 4),
                significant(*rms, 4)
            ),
        }
    }
}

/// The outlier threshold c_d for m poses of d coordinates (module docs).
pub fn outlier_threshold(m: usize, d: usize) -> f64 {
    let m = m.max(1) as f64;
    if d == 2 {
        return (2.0 * (100.0 * m).ln()).sqrt();
    }
    chi2_upper_quantile(d, 1.0 / (100.0 * m)).sqrt()
}

/// What the warnings are computed from.
#[derive(Debug, Clone, Copy)]
pub struct WarningInput<'a> {
    /// The robot.
    pub robot: &'a Robot,
    /// The residual summary.
    pub summary: &'a FitSummary,
    /// The measurement σ in force (length unit), if any.
    pub sigma: Option<f64>,
    /// The identified parameters, by index in the model's layout.
    pub kept: &'a [usize],
    /// The estimate: the model's full parameter vector.
    pub params: &'a [f64],
    /// The covariance of the identified parameters (library units).
    pub covariance: Option<&'a DMatrix<f64>>,
    /// The standard error of each identified parameter under an optimal plan of the
    /// same size at the same σ̂ (module docs), when known.
    pub reference_std: Option<&'a [f64]>,
    /// The data (poses in model coordinates), for the angle-unit check and, when the
    /// nominal residual is large, the conventions (`estimate::conventions`).
    pub data: Option<&'a crate::model::plan::Measurements>,
}

/// The warnings of a calibration (module docs), in this order: σ or the noise model,
/// outliers, poorly identified parameters, large errors, no redundancy, the angle unit
/// (every revolute reading within ±2π°), a nominal residual above 100·σ.
pub fn calibration_warnings(input: &WarningInput) -> Vec<Warning> {
    let WarningInput {
        robot,
        summary: s,
        sigma,
        kept,
        params,
        covariance,
        ..
    } = *input;
    let mut w = Vec::new();
    let layout = robot.model().layout();
    let noise_model = if robot.weighted_noise() {
        Some("the [noise] model")
    } else if robot.sigma_angle().is_some() {
        Some("σ and σ_angle")
    } else {
        None
    };
    match (noise_model, s.sigma_scale, s.sigma_hat, sigma) {
        (Some(model), Some(scale), _, _) => {
            if let Some(x) = sigma_consistency(scale, 1.0, s.dof) {
                w.push(Warning::NoiseModelMismatch {
                    scale,
                    interval: x.interval,
                    model,
                });
            }
        }
        (None, _, Some(sh), Some(sg)) => {
            if let Some(x) = sigma_consistency(sh, sg, s.dof) {
                w.push(Warning::SigmaInconsistent(x));
            }
        }
        _ => {}
    }
    // The unit of the whitened norms: the scale s (≈ 1), or σ̂ of unwhitened residuals.
    let unit = match (s.sigma_scale, sigma) {
        (Some(k), _) => Some(k),
        (None, Some(_)) => Some(1.0),
        (None, None) => s.sigma_hat,
    };
    if let Some(k) = unit.filter(|k| *k > 0.0) {
        let c = outlier_threshold(s.m, s.d);
        for (i, &z) in s.whitened_norms.iter().enumerate() {
            if z > c * k {
                w.push(Warning::Outlier {
                    pose: i,
                    residual: s.pose_residuals[i],
                    z: z / k,
                    threshold: c,
                });
            }
        }
    }
    if let (Some(cov), Some(reference)) = (covariance, input.reference_std) {
        for (a, &j) in kept.iter().enumerate() {
            let prm = &layout.params[j];
            let sd = cov[(a, a)].max(0.0).sqrt();
            let ratio = sd / reference[a];
            if ratio.is_finite() && ratio > 3.0 {
                let angle = prm.kind == ParamKind::Angle;
                w.push(Warning::PoorlyIdentified(PoorParameter {
                    name: prm.name.clone(),
                    std: if angle { sd.to_degrees() } else { sd },
                    unit: if angle { "°" } else { "" },
                    ratio,
                }));
            }
        }
    }
    let size = robot.model().length_scale();
    for &j in kept.iter().filter(|&&j| !robot.is_base_parameter(j)) {
        let prm = &layout.params[j];
        let v = params[j];
        match prm.kind {
            ParamKind::Length if v.abs() > LARGE_LENGTH * size => w.push(Warning::LargeError {
                name: prm.name.clone(),
                value: v,
                bound: LARGE_LENGTH * size,
                angle: false,
            }),
            ParamKind::Angle if v.abs() > LARGE_ANGLE => w.push(Warning::LargeError {
                name: prm.name.clone(),
                value: v.to_degrees(),
                bound: LARGE_ANGLE.to_degrees(),
                angle: true,
            }),
            _ => {}
        }
    }
    let coefficients: Vec<String> = kept
        .iter()
        .filter(|&&j| layout.params[j].kind == ParamKind::Compliance)
        .map(|&j| layout.params[j].name.clone())
        .collect();
    // Under two or more payloads the lumped form identifies k_J too, which tells the
    // stiffness from the weight.
    let stiffness = kept
        .iter()
        .any(|&j| layout.params[j].kind == ParamKind::TorqueCompliance);
    if !coefficients.is_empty() && !stiffness {
        w.push(Warning::CompliancePayload { coefficients });
    }
    if s.dof == 0 {
        w.push(Warning::NoRedundancy);
    }
    if s.rms_residual > s.nominal_rms_residual * (1.0 + 1e-9) {
        w.push(Warning::WorseThanNominal {
            rms: s.rms_residual,
            nominal_rms: s.nominal_rms_residual,
        });
    }
    // Readings in radians read as degrees: every revolute reading within ±2π°.
    if let Some(a) = input.data.and_then(|d| angle_unit(robot, &d.plan)) {
        w.push(a);
    }
    let large = nominal_large(s.nominal_rms_residual, sigma);
    if let (Some(large), Some(data)) = (large, input.data) {
        w.push(large);
        w.extend(convention_warnings(robot, data));
    }
    w
}

/// The base-frame, coupling and marker-order warnings of `estimate::conventions`.
fn convention_warnings(robot: &Robot, data: &crate::model::plan::Measurements) -> Vec<Warning> {
    let Some(c) = crate::estimate::conventions::conventions(robot, data) else {
        return vec![];
    };
    let names = robot.joint_names();
    let mut w = vec![];
    if let Some(b) = c.base_frame {
        w.push(Warning::BaseFrame {
            raw_rms: c.raw_rms,
            registered_rms: b.rms,
            translation: b.translation,
            angle_deg: b.angle_deg,
        });
    }
    if let Some((t, rms, baseline)) = c.coupling {
        w.push(Warning::Coupling {
            joint: names[t.joint].clone(),
            plus: names[t.plus].clone(),
            factor: t.factor,
            rms,
            baseline,
        });
    }
    if let Some((order, rms, baseline)) = c.marker_order {
        w.push(Warning::MarkerOrder {
            order: order.iter().map(|k| k + 1).collect(),
            rms,
            baseline,
        });
    }
    w
}

/// The nominal residual above which a convention, not a geometric error, is wrong:
/// 100·σ (module docs).
pub const NOMINAL_LARGE: f64 = 100.0;

/// [`Warning::NominalLarge`] when the nominal RMS residual exceeds [`NOMINAL_LARGE`]·σ.
fn nominal_large(nominal_rms: f64, sigma: Option<f64>) -> Option<Warning> {
    let ratio = nominal_rms / sigma.filter(|v| *v > 0.0)?;
    (ratio > NOMINAL_LARGE).then_some(Warning::NominalLarge { nominal_rms, ratio })
}

/// The conventions the data point to before any fit (module docs): the angle unit of
/// the readings and the nominal residual against σ, for a failed identification's
/// message. Empty when neither looks wrong.
pub fn diagnose(robot: &Robot, data: &crate::model::plan::Measurements, sigma: Option<f64>) -> Vec<Warning> {
    let model = robot.model();
    let d = model.obs_dim();
    let nominal = crate::estimate::report::residuals(model, data, &vec![0.0; model.param_count()]);
    let (nominal_rms, _, _) = crate::estimate::report::point_stats(robot, &nominal, d);
    let mut w = Vec::new();
    if let Some(a) = angle_unit(robot, &data.plan) {
        w.push(a);
    }
    // A failed fit names every convention the data point to, whatever the ratio.
    w.extend(nominal_large(nominal_rms, sigma));
    w.extend(convention_warnings(robot, data));
    w
}

/// [`Warning::AngleUnit`] when every revolute joint reading of `plan` (three poses or
/// more) lies within ±2π degrees (readings in file units: degrees).
fn angle_unit(robot: &Robot, plan: &crate::model::plan::Plan) -> Option<Warning> {
    if plan.m() < 3 {
        return None;
    }
    let revolute: Vec<usize> = (0..robot.n())
        .filter(|&j| robot.joint_kind(j) == crate::model::calibration_model::JointKind::Revolute)
        .collect();
    if revolute.is_empty() {
        return None;
    }
    let max_reading = plan
        .poses()
        .map(|q| {
            let r = robot.model_to_readings(q);
            revolute.iter().map(|&j| r[j].abs()).fold(0.0f64, f64::max)
        })
        .fold(0.0f64, f64::max);
    (max_reading <= 2.0 * std::f64::consts::PI).then_some(Warning::AngleUnit { max_reading })
}
