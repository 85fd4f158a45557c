//! # armcal
//!
//! Design of experiments for the calibration of robot arms, and their calibration,
//! after Klimchik, Wu, Caro and Pashkevich, "Design of Experiments for Calibration of
//! Planar Anthropomorphic Manipulators" (AIM 2011), with the corrections of
//! `docs/theory.md`.
//!
//! The library is a stack of layers, one folder each, every file one idea; a layer
//! imports only the layers below it (`docs/architecture.md`, checked by
//! `crates/armcal/tests/suite/layers.rs`):
//!
//! | layer | what it holds |
//! |---|---|
//! | [`error`] | every typed error and its payloads (identifiability, infeasibility, termination) |
//! | [`model`] | the [`CalibrationModel`](model::CalibrationModel) trait; the planar arm of the paper (1), its Jacobians (7)–(8), plans, noise, the feasible set |
//! | [`information`] | the information matrix (17)–(19), the covariance (16), the D, A, E, G and D* criteria (20)–(21), accuracy (24)–(25) |
//! | [`estimate`] | identification: exact (complex-linear), iterative (Steps 1–5, generic), GLS, robust, validation, diagnostics |
//! | [`design`] | optimal plans: closed forms, the exchange (planar and generic), the certificate, the least m for a target |
//! | [`compensation`] | joint commands for targets on the calibrated arm; generic inverse kinematics |
//! | [`simulation`] | virtual experiments and the one Monte Carlo loop |
//! | [`study`] | the paper's study: Tables II–III, Figures 1–2, the errata |
//! | [`io`] | robot, plan, measurement and errors files |
//! | [`limits`] | the declared bounds of every input, checked before allocation |
//! | `render` | SVG plots and the HTML report (cargo feature `render`) |
//! | [`commands`] | each command as request → outcome → JSON document |
//!
//! The math layers do no I/O; only [`io`] touches files. The items below are the front
//! door: a model, data, an identification, a design, a simulation, a compensation.

#![deny(missing_docs)]

pub mod commands;
pub mod compensation;
pub mod design;
pub mod error;
pub mod estimate;
pub mod information;
pub mod io;
pub mod limits;
mod linalg;
pub mod model;
#[cfg(feature = "render")]
pub mod render;
pub mod simulation;
pub mod study;

pub use error::{Error, Result};
pub use estimate::{identify, Identification, IterativeOptions, Method};
pub use information::planar::accuracy::Accuracy;
pub use information::{Covariance, Identifiability, Information};
pub use model::joint::JointRange;
pub use model::plan::{Measurements, Plan};
pub use model::planar::arm::{PlanarArm, PlanarArmSpec};
pub use model::planar::geometric_errors::GeometricErrors;
pub use model::planar::noise::NoiseModel;
pub use model::planar::region::Region;
pub use model::robot::{Errors, Robot};
/// The linear algebra of the library's public matrices.
pub use nalgebra;
