//! The spatial serial arm from URDF: the kinematic chain and its frames (`chain`), and
//! the model of the trait with placement errors, marker or pose observations and
//! analytic Jacobians (`arm`), and the joints' elastic deflection under gravity
//! (`compliance`).

pub mod arm;
pub mod chain;
pub mod compliance;
