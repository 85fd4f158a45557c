//! The model layer: the [`CalibrationModel`] trait that the generic algorithms see,
//! and the planar arm of the paper (1) that implements it, with its joints, field of
//! view and noise, its kinematics and Jacobians (7)–(8), plans and measurements, and
//! the feasible set.

pub mod arm;
pub mod calibration_model;
pub mod chain;
pub mod feasible;
pub mod geometric_errors;
pub mod jacobian_check;
pub mod joint;
pub mod joint_map;
pub mod kinematics;
pub mod noise;
pub mod observation_noise;
pub mod plan;
pub mod planar;
pub mod planar_chain;
pub mod reach;
pub mod region;
pub mod robot;
pub mod spatial;
pub mod subset;
pub(crate) mod trig_bound;

pub use calibration_model::{CalibrationModel, JointKind, Param, ParamKind, ParamLayout};
pub use observation_noise::ObservationNoise;
