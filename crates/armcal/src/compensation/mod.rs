//! Compensation: joint commands for which the calibrated robot reaches given targets.
//! For every model: damped Gauss–Newton inverse kinematics (`inverse_kinematics`),
//! with the orientation of a pose target weighed by the arm's length scale
//! (`orientation_weight`). For the planar arm its complete search within the joint
//! limits, which proves a target unreachable when it is (`planar`).

pub mod inverse_kinematics;
pub mod orientation_weight;
pub mod planar;

pub use planar::*;
