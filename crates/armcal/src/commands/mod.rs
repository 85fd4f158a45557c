//! The commands, as library calls: what `armcal plan`, `evaluate`, `synth`, `identify`,
//! `simulate` and `compensate` compute for any [`Robot`](crate::model::robot::Robot),
//! with their options policy, verdicts and JSON documents.
//!
//! The command-line tool and the Python package are both thin layers over this module:
//! they convert their inputs (flags, files, numpy arrays) into a robot, a request with
//! named fields and data, call one function here, and print or return the outcome. So
//! the two give the same numbers to the last bit, and the JSON keys of
//! `docs/formats.md` are written in one place: each outcome's `document`. Every
//! request is checked against the robot once, by its `validate`; every document has
//! the same keys for every robot, `null` where a key does not apply. The planar fast
//! paths are chosen here, by the capability [`Robot::planar`](crate::model::robot::Robot::planar).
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
mod efficiency;
mod evaluate;
mod identified;
mod identify;
mod json;
mod kinematics;
mod noise;
mod plan;
mod prediction;
mod reference_store;
mod simulate;
mod synth;

pub use compensate::{
    compensate, CommandDocument, CompensateDocument, CompensateOutcome, CompensateRequest, TargetCommand,
};
pub use efficiency::{BoundKind, Efficiency};
pub use evaluate::{
    evaluate, evaluate_stored, evaluate_with, EvaluateDocument, EvaluateOutcome, EvaluateRequest, ObservabilityDocument,
};
pub use identified::{estimable, estimated_set, fixed_documents, identified_set, FixedDocument, IDENTIFIABILITY_SEED};
pub use identify::{
    identify, identify_observed, identify_with, DownweightedDocument, ErrorStatsDocument, EstimateDocument,
    IdentifyDocument, IdentifyOutcome, IdentifyRequest, RobustDocument, RobustSummary, ValidationDocument,
    WarningDocument, IDENTIFY_STAGES,
};
pub use json::to_value;
pub use kinematics::{forward_kinematics, reported_information, reported_jacobian};
pub use noise::{noise_document, optional_sigma, resolve_sigma, NoiseDocument, SigmaUse};
pub use plan::{plan, CertificateDocument, PlanDocument, PlanOutcome, PlanRequest};
pub use prediction::{ParamStd, PredictedDocument, Prediction, TestPosesDocument};
pub use reference_store::FileStore;
pub use simulate::{
    simulate, PredictedStdDocument, SimulateDocument, SimulateOutcome, SimulateRequest, SpreadDocument, MAX_TRIALS,
};
pub use synth::{synth, SynthDocument, SynthOutcome, SynthRequest};
