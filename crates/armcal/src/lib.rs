//! # armcal
//!
//! Design of experiments for the calibration of planar n-link manipulators, and their
//! calibration, after Klimchik, Wu, Caro and Pashkevich, "Design of Experiments for
//! Calibration of Planar Anthropomorphic Manipulators" (AIM 2011), with the corrections
//! of `docs/theory.md`.
//!
//! | concept | module |
//! |---|---|
//! | the arm model (1) and its errors | [`arm`] |
//! | forward kinematics and the Jacobians (7)–(8) | [`kinematics`] |
//! | plans and measurements | [`plan`] |
//! | identification: exact and Steps 1–5 | [`identification`] |
//! | information matrix (17)–(19), covariance (16) | [`information`] |
//! | predicted accuracy (24)–(25) | [`accuracy`] |
//! | identifiability verdicts | [`identifiability`] |
//! | weighted information and GLS under a noise model | [`weighted`], [`gls`] |
//! | D, A, E, G and D* criteria (20)–(21), Table I | [`criteria`] |
//! | optimal plan design | [`design`] |
//! | Monte Carlo simulation | [`simulation`] |
//! | the paper's study (Tables II–III, Figs. 1–2) | [`study`] |
//! | files | [`io`] |
//! | calibration warnings | [`warnings`] |
//! | plots and reports (feature `render`) | `plot`, `report` |
//! | the commands, as requests, outcomes and JSON documents | [`commands`] |
//!
//! The math modules do no I/O; only [`io`] touches files. Modules import only
//! downwards (docs/architecture.md; checked by `tests/layers.rs`).

pub mod commands;
pub mod compensation;
pub mod design;
pub mod error;
pub mod estimate;
pub mod information;
pub mod io;
mod linalg;
pub mod model;
#[cfg(feature = "render")]
pub mod render;
pub mod simulation;
pub mod study;

pub use error::{Error, Result};
pub use estimate::{identify, Identification, IterativeOptions, Method};
pub use information::accuracy::Accuracy;
pub use information::{Covariance, Identifiability, Information};
pub use model::arm::{Arm, ArmSpec, GeometricErrors, JointRange, NoiseModel, Region};
pub use model::plan::{Measurements, Plan};
