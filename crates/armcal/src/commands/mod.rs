//! The commands, as library calls: what `armcal plan`, `evaluate`, `synth`, `identify`,
//! `simulate` and `compensate` compute, with their options policy, verdicts and JSON
//! documents.
//!
//! The command-line tool and the Python package are both thin layers over this module:
//! they convert their inputs (flags, files, numpy arrays) into an arm, a request with
//! named fields and data, call one function here, and print or return the outcome. So
//! the two give the same numbers to the last bit, and the JSON keys of
//! `docs/formats.md` are written in one place: each outcome's `to_json`.
//!
//! | command | request | function | outcome |
//! |---|---|---|---|
//! | `plan` | [`PlanRequest`] | [`plan()`] | [`PlanOutcome`] |
//! | `evaluate` | [`EvaluateRequest`] | [`evaluate()`] | [`EvaluateOutcome`] |
//! | `synth` | [`SynthRequest`] | [`synth()`] | [`SynthOutcome`] |
//! | `identify` | [`IdentifyRequest`] | [`identify()`] | [`IdentifyOutcome`] |
//! | `simulate` | [`SimulateRequest`] | [`simulate()`] | [`SimulateOutcome`] |
//! | `compensate` | [`CompensateRequest`] | [`compensate()`] | [`CompensateOutcome`] |

mod compensate;
mod evaluate;
mod identify;
mod json;
mod noise;
mod plan;
mod simulate;
pub mod spatial;
mod synth;

pub use compensate::{compensate, CommandDocument, CompensateDocument, CompensateOutcome, CompensateRequest};
pub use evaluate::{
    evaluate, EvaluateDocument, EvaluateOutcome, EvaluateRequest, PredictedDocument, TestPosesDocument,
};
pub use identify::{
    identify, DownweightedDocument, ErrorStatsDocument, IdentifyDocument, IdentifyOutcome, IdentifyRequest,
    RobustDocument, ValidationDocument,
};
pub use json::StdDocument;
pub use noise::{noise_document, optional_sigma, resolve_sigma, NoiseDocument, SigmaUse};
pub use plan::{plan, CertificateDocument, PlanDocument, PlanOutcome, PlanPrediction, PlanRequest};
pub use simulate::{simulate, SimulateDocument, SimulateOutcome, SimulateRequest};
pub use synth::{synth, SynthDocument, SynthOutcome, SynthRequest};
