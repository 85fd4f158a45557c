//! The planar arm's virtual experiments (`synth`) and its fast Monte Carlo (paper §VI).
//!
//! Every trial draws iid N(0, σ²) noise on x and y of the true arm's positions and runs
//! the chosen estimator in full. For a fixed plan both estimators share one factored
//! solution operator P = R⁻¹Qᴴ of the complex design E = QR (docs/theory.md §2):
//! - exact: z = P·u;
//! - iterative (Steps 1–5): the Jacobian of (8) at the current estimate is J_ab·T, with
//!   J_ab the constant real form of E and T the 2×2 block map (δl, δθ) ↦ δz per link,
//!   so the Gauss–Newton step is T⁻¹·(P·residual): the same step as a QR solve of (11)
//!   with J at the corrected model, at O(m·p) per iteration and n sin/cos.
//!
//! Trial t draws its noise from PCG64 (128-bit LCG with XSL-RR output) whose state comes
//! from the seed and whose stream (increment) is t: each trial has its own sequence,
//! so results do not depend on the number of threads or on how trials are scheduled.

pub mod monte_carlo;
pub mod plan_solver;
pub mod synth;
