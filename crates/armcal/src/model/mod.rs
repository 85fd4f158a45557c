//! The model layer: the [`CalibrationModel`] trait that the generic algorithms see, the
//! [`Robot`](robot::Robot) every command takes, plans and measurements, the
//! observation noise; the planar arm of the paper's model (1) (`planar/`) and the
//! spatial serial arm from URDF (`spatial/`), each a model of the trait.

pub mod calibration_model;
pub mod jacobian_check;
pub mod joint;
pub mod observation_noise;
pub mod plan;
pub mod planar;
pub mod robot;
pub mod spatial;
pub mod subset;
pub mod table_layout;

pub use calibration_model::{CalibrationModel, JointKind, Param, ParamKind, ParamLayout};
pub use observation_noise::ObservationNoise;
