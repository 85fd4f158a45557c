//! `synth`: a virtual robot that measures a plan, and its JSON document.

use serde::Serialize;
use serde_json::Value;

use super::json::{deg, to_value};
use super::noise::{noise_document, resolve_sigma, NoiseDocument, SigmaUse};
use crate::error::Result;
use crate::{Arm, GeometricErrors, Measurements, Plan};

/// The noise of the virtual measurements.
#[derive(Debug, Clone, PartialEq)]
pub struct SynthRequest {
    /// Noise sigma on x and y (length unit; 0 for noise-free); `None`: the robot's.
    pub sigma: Option<f64>,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for SynthRequest {
    /// The CLI's defaults: the robot's sigma, seed 1.
    fn default() -> Self {
        SynthRequest { sigma: None, seed: 1 }
    }
}

/// Virtual measurements, with the noise they were drawn under.
#[derive(Debug, Clone)]
pub struct SynthOutcome {
    /// The arm, with the request's sigma in force.
    pub arm: Arm,
    /// The sigma in force.
    pub sigma: f64,
    /// The seed used.
    pub seed: u64,
    /// The measurements: the plan's poses as read by the encoders, and the positions.
    pub data: Measurements,
}

/// Measures `plan` on the arm with the true errors `truth`: the `[noise]` model when the
/// robot has one that is not iid (encoder noise on the readings, an anisotropic device,
/// [`crate::simulation::synthesize_noise`]), else iid N(0, σ²) on x and y
/// ([`crate::simulation::synthesize`]). σ = 0 is noise-free.
pub fn synth(arm: &Arm, plan: &Plan, truth: &GeometricErrors, request: &SynthRequest) -> Result<SynthOutcome> {
    let (arm, sigma) = resolve_sigma(request.sigma, arm, SigmaUse::NoiseFreeAllowed)?;
    let data = match arm.weighted_noise() {
        Some(nm) if sigma > 0.0 => crate::simulation::synthesize_noise(&arm, plan, truth, nm, request.seed)?,
        _ => crate::simulation::synthesize(&arm, plan, truth, sigma, request.seed)?,
    };
    Ok(SynthOutcome {
        arm,
        sigma,
        seed: request.seed,
        data,
    })
}

impl SynthOutcome {
    /// The measurement rows q1..qn (degrees; the URDF's readings under a joint map), x, y.
    pub fn rows(&self) -> Vec<Vec<f64>> {
        self.data
            .plan
            .to_file(&self.arm)
            .poses()
            .zip(&self.data.xy)
            .map(|(q, p)| {
                let mut r = deg(q);
                r.extend_from_slice(p);
                r
            })
            .collect()
    }

    /// The document of `synth --json`.
    pub fn document(&self) -> SynthDocument {
        SynthDocument {
            model: "planar",
            n: self.arm.n(),
            m: self.data.plan.m(),
            sigma: self.sigma,
            seed: self.seed,
            noise: noise_document(&self.arm, self.sigma),
            header: crate::io::measurements_header(self.arm.n()),
            measurements: self.rows(),
        }
    }

    /// [`SynthOutcome::document`] as JSON (docs/formats.md).
    pub fn to_json(&self) -> Value {
        to_value(&self.document())
    }
}

/// The document of `synth --json` (docs/formats.md): the virtual measurements.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SynthDocument {
    /// "planar": the planar arm of model (1) (a robot file or a planar URDF chain).
    pub model: &'static str,
    /// Joints n.
    pub n: usize,
    /// Poses m.
    pub m: usize,
    /// Noise sigma (length unit).
    pub sigma: f64,
    /// Seed.
    pub seed: u64,
    /// The noise model.
    pub noise: NoiseDocument,
    /// `q1..qn,x,y`.
    pub header: Vec<String>,
    /// One row per pose: q (deg), then x, y.
    pub measurements: Vec<Vec<f64>>,
}
