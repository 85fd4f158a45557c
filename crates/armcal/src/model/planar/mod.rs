//! The planar n-link arm of the paper, model (1): the arm and its geometric errors, the
//! model of the trait with its Jacobians (7)–(8), the kinematics, the noise of a
//! `[noise]` table, the field of view and the feasible set, the reachable annulus and
//! its trigonometric bounds, and the URDF chains that are model (1) with their joint
//! map.

pub mod arm;
pub mod chain;
pub mod feasible;
pub mod geometric_errors;
pub mod joint_map;
pub mod kinematics;
pub mod model;
pub mod noise;
pub mod reach;
pub mod region;
pub(crate) mod trig_bound;
