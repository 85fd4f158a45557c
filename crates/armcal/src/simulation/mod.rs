//! Virtual experiments: measurements of a true robot with noise, and the Monte Carlo
//! engine that measures the spread of identified errors over repeated experiments
//! (paper §VI). For every model: synthesis and Monte Carlo (`monte_carlo`) on the one
//! loop of seeded trials (`trials`, `streams`: the result does not depend on the thread
//! count). For the planar arm its fast paths (`planar/`): one factored solution
//! operator for every trial of a plan.

pub mod monte_carlo;
pub mod planar;
pub mod streams;
pub mod trials;

pub use planar::monte_carlo::{simulate, SimulationOptions, SimulationResult};
pub use planar::plan_solver::{PlanSolver, TrialEstimate, Workspace};
pub use planar::synth::{synth_rng, synthesize, synthesize_noise};
pub use streams::{trial_positions, trial_rng};
