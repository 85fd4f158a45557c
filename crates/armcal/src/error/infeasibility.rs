//! Why a plan of the requested kind cannot be built under the joint limits, the
//! region and the noise model. A leaf of the library: it imports nothing.

use std::fmt;

/// Why a plan of the requested kind cannot be built.
#[derive(Debug, Clone, PartialEq)]
pub enum Infeasibility {
    /// Fewer poses than complex unknowns.
    TooFewPoses {
        /// The number of poses.
        m: usize,
        /// The least number of poses that can work.
        min: usize,
    },
    /// A joint's range is too narrow for any Fourier frequency.
    FourierJoint {
        /// The 1-based joint.
        joint: usize,
        /// The width of the joint range (deg).
        width_deg: f64,
    },
    /// No assignment of distinct frequencies fits every joint.
    FourierFrequencies {
        /// The number of poses.
        m: usize,
    },
    /// A joint's range is narrower than the 180° a two-level plan needs.
    TwoLevelJoint {
        /// The 1-based joint.
        joint: usize,
        /// The width of the joint range (deg).
        width_deg: f64,
    },
    /// m is not a multiple of a two-level fraction's size.
    TwoLevelSize {
        /// The number of poses.
        m: usize,
        /// The size of the smallest balanced fraction.
        fraction: usize,
    },
    /// No balanced two-level fraction exists in the sizes searched.
    TwoLevelFraction {
        /// The number of ±1 columns needed.
        columns: usize,
    },
    /// The closed form cannot keep every pose in the region.
    Region {
        /// The closed form that failed.
        method: &'static str,
    },
    /// No feasible pose was found at all.
    NoFeasiblePose,
    /// No plan from the pool identifies every parameter: too few or too alike poses.
    Pool {
        /// The pool's poses.
        poses: usize,
        /// The identified parameters.
        params: usize,
        /// The fewest poses that can identify them (⌈p/d⌉).
        min: usize,
    },
    /// No plan designed reached a target accuracy.
    TargetAccuracy {
        /// The most poses tried.
        m: usize,
        /// The worst σ_j/target_j of that plan.
        ratio: f64,
    },
    /// The robot's noise model is not iid isotropic, so closed forms are not optimal.
    NoiseModel,
}

impl fmt::Display for Infeasibility {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Infeasibility::TooFewPoses { m, min } => {
                write!(f, "{m} poses cannot identify the arm: at least {min} poses are needed")
            }
            Infeasibility::FourierJoint { joint, width_deg } => write!(
                f,
                "joint {joint}'s range ({width_deg:.1}°) is too narrow for a Fourier plan (it needs 180° with m even, 240° with m divisible by 3, …)"
            ),
            Infeasibility::FourierFrequencies { m } => {
                write!(f, "no set of distinct frequencies mod {m} fits every joint's range")
            }
            Infeasibility::TwoLevelJoint { joint, width_deg } => write!(
                f,
                "joint {joint}'s range ({width_deg:.1}°) is narrower than the 180° a two-level plan needs"
            ),
            Infeasibility::TwoLevelSize { m, fraction } => write!(
                f,
                "a two-level plan for this arm has blocks of {fraction} poses; {m} is not a multiple of {fraction}"
            ),
            Infeasibility::TwoLevelFraction { columns } => {
                write!(f, "no balanced two-level fraction with {columns} orthogonal columns was found")
            }
            Infeasibility::Region { method } => {
                write!(f, "the {method} plan cannot keep every pose inside the region")
            }
            Infeasibility::NoiseModel => write!(
                f,
                "the robot's [noise] model is not iid isotropic: the plan D-optimises the weighted information Σ AᵀΣ⁻¹A (no certificate)"
            ),
            Infeasibility::TargetAccuracy { m, ratio } => write!(
                f,
                "no plan reaches the target accuracy: with {m} poses the worst parameter's σ is still {ratio:.3} times its target"
            ),
            Infeasibility::Pool { poses, params, min } => write!(
                f,
                "no plan from the --candidates pool of {poses} poses identifies the {params} parameters (at least {min} distinct, informative poses are needed): give a larger, more varied pool"
            ),
            Infeasibility::NoFeasiblePose => {
                write!(f, "no pose within the joint limits puts the end-effector inside the region")
            }
        }
    }
}
