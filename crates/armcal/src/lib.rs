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
//! | information matrix (17)–(19), covariance (16), accuracy (24)–(25) | [`information`] |
//! | D, A, E, G and D* criteria (20)–(21), Table I | [`criteria`] |
//! | optimal plan design | [`design`] |
//! | Monte Carlo simulation | [`simulation`] |
//! | the paper's study (Tables II–III, Figs. 1–2) | [`study`] |
//! | files | [`io`] |
//! | plots and reports | [`plot`], [`report`] |
//!
//! The math modules do no I/O; only [`io`] touches files.

pub mod arm;
pub mod commands;
pub mod compensation;
pub mod criteria;
pub mod design;
pub mod diagnostics;
pub mod error;
pub mod feasible;
pub mod gls;
pub mod identification;
pub mod information;
pub mod io;
pub mod kinematics;
mod linalg;
pub mod plan;
#[cfg(feature = "render")]
pub mod plot;
pub mod reach;
mod refine;
#[cfg(feature = "render")]
pub mod report;
pub mod simulation;
pub mod study;
mod trig_bound;
pub mod validation;
pub mod warnings;

pub use arm::{Arm, ArmSpec, GeometricErrors, JointRange, NoiseModel, Region};
pub use error::{Error, Result};
pub use identification::{identify, Identification, IterativeOptions, Method};
pub use information::{Accuracy, Covariance, Identifiability, Information};
pub use plan::{Measurements, Plan};
