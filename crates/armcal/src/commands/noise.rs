//! The one place that decides the measurement sigma in force and describes the noise
//! model behind a prediction, for every robot.

use serde::Serialize;

use crate::error::{DataError, Error, Result};
use crate::limits::SIGMA_RANGE_M;
use crate::model::robot::Robot;

/// Whether a sigma of 0 is admissible: only for noise-free synthesis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SigmaUse {
    /// A prediction or a Monte Carlo run: σ must be > 0.
    Positive,
    /// Synthesis: σ = 0 gives noise-free measurements.
    NoiseFreeAllowed,
}

/// The robot and the measurement sigma in force: `sigma` if given (under a planar
/// `[noise]` table it scales the device covariance to that per-coordinate RMS σ,
/// [`Robot::with_sigma`]), else the robot's ([`Robot::sigma`]).
///
/// Errors: no sigma anywhere ([`DataError::NoSigma`]), or one outside the declared
/// bounds ([`SIGMA_RANGE_M`] in the robot's unit, mm when it states none; zero is
/// admissible under [`SigmaUse::NoiseFreeAllowed`]): [`DataError::SigmaRange`].
pub fn resolve_sigma(sigma: Option<f64>, robot: &Robot, usage: SigmaUse) -> Result<(Robot, f64)> {
    let s = sigma.or(robot.sigma()).ok_or(Error::Data(DataError::NoSigma))?;
    let zero_ok = usage == SigmaUse::NoiseFreeAllowed;
    let per_metre = robot.unit().map_or(1000.0, |u| u.per_metre());
    let (min, max) = (SIGMA_RANGE_M.0 * per_metre, SIGMA_RANGE_M.1 * per_metre);
    if !((min..=max).contains(&s) || (zero_ok && s == 0.0)) {
        return Err(DataError::SigmaRange {
            value: s,
            min,
            max,
            zero: if zero_ok { ", or 0 for noise-free data" } else { "" },
        }
        .into());
    }
    let robot = match sigma {
        Some(v) if v > 0.0 => robot.with_sigma(v)?,
        _ => robot.clone(),
    };
    Ok((robot, s))
}

/// [`resolve_sigma`] when a sigma is optional: the criteria are scale-free, so a plan
/// can be designed or scored without one; only the predicted accuracy needs it.
pub fn optional_sigma(sigma: Option<f64>, robot: &Robot) -> Result<(Robot, Option<f64>)> {
    match sigma.or(robot.sigma()) {
        Some(_) => {
            let (robot, s) = resolve_sigma(sigma, robot, SigmaUse::Positive)?;
            Ok((robot, Some(s)))
        }
        None => Ok((robot.clone(), None)),
    }
}

/// The noise model behind a prediction, as the JSON documents report it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NoiseDocument {
    /// `"iid"` (σ²·I on every position coordinate and perfect encoders),
    /// `"noise-table"` (a planar robot's `[noise]`), or `"pose"` (σ² on the position
    /// and σ_angle² on the orientation of a pose measurement).
    pub kind: &'static str,
    /// The device covariance of one observation (d × d; length², degrees² on
    /// orientation angles).
    pub covariance: Vec<Vec<f64>>,
    /// Encoder noise per joint (degrees; the length unit for a prismatic joint).
    pub joint_sigma: Vec<f64>,
}

/// The noise model in force for `robot` at `sigma` (docs/formats.md).
pub fn noise_document(robot: &Robot, sigma: f64) -> NoiseDocument {
    let noise = robot.noise(sigma);
    let d = noise.device.nrows();
    let angle_row = |i: usize| robot.sigma_angle().is_some() && i >= 3;
    let unit = |i: usize| if angle_row(i) { 1f64.to_degrees() } else { 1.0 };
    let kind = if robot.weighted_noise() {
        "noise-table"
    } else if robot.sigma_angle().is_some() {
        "pose"
    } else {
        "iid"
    };
    NoiseDocument {
        kind,
        covariance: (0..d)
            .map(|i| (0..d).map(|j| noise.device[(i, j)] * unit(i) * unit(j)).collect())
            .collect(),
        joint_sigma: noise
            .joint_sigma
            .iter()
            .enumerate()
            .map(|(j, &s)| robot.shown_joint(j, s))
            .collect(),
    }
}
