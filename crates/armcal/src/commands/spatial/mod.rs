//! The commands on a spatial robot (SPEC "Extension 2"): plan, evaluate, synth,
//! identify, simulate and compensate, each as a request, a function and a JSON
//! document, written on the generic algorithms of the lower layers through the
//! identified set of the model ([`Subset`](crate::model::subset::Subset)).
//!
//! Every command first fixes the identified set: the parameters that column-pivoted
//! QR of the regressor over seeded random configurations keeps
//! ([`identifiable_set`](crate::information::identifiable_set::identifiable_set)); the others are held at zero.
//!
//! | command | function | document |
//! |---|---|---|
//! | `plan` | [`spatial_plan`] | [`SpatialPlanDocument`] |
//! | `evaluate` | [`spatial_evaluate`] | [`SpatialEvaluateDocument`] |
//! | `synth` | [`spatial_synth`] | the measurements |
//! | `identify` | [`spatial_identify`] | [`SpatialIdentifyDocument`] |
//! | `simulate` | [`spatial_simulate`] | [`SpatialSimulateDocument`] |
//! | `compensate` | [`spatial_compensate`] | the joint commands |

mod compensate;
mod evaluate;
mod identified_model;
mod identify;
mod plan;
mod simulate;
mod synth;
mod target;

pub use compensate::{spatial_compensate, SpatialCompensateOptions};
pub use evaluate::{
    spatial_evaluate, ObservabilityDocument, ParamStd, SpatialEvaluateDocument, SpatialPredictedDocument,
    SpatialTestPosesDocument,
};
pub use identified_model::{fixed_documents, spatial_identified, spatial_noise, FixedDocument};
pub use identify::{
    spatial_identify, spatial_validate, DownweightedPose, EstimateDocument, SpatialIdentifyDocument,
    SpatialIdentifyOutcome, SpatialRobustDocument,
};
pub use plan::{spatial_plan, SpatialPlanDocument, SpatialPlanMethod, SpatialPlanOutcome, SpatialPlanRequest};
pub use simulate::{spatial_simulate, SpatialSimulateDocument, SpreadDocument};
pub use synth::{spatial_synth, spatial_synth_document, SpatialSynthDocument};
pub use target::{spatial_plan_for_target, SpatialTarget};
