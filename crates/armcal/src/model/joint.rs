//! The range of one joint: its limits, whether it turns fully, and wrapping an angle
//! into it.

use std::f64::consts::PI;

/// The range of one joint, in radians. An unrestricted joint has `min = -π, max = π`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointRange {
    /// Lowest admissible angle (rad).
    pub min: f64,
    /// Highest admissible angle (rad).
    pub max: f64,
}

impl JointRange {
    /// The unrestricted range (−π, π].
    pub const FULL: JointRange = JointRange { min: -PI, max: PI };

    /// Width max − min, in radians.
    pub fn width(&self) -> f64 {
        self.max - self.min
    }

    /// True when the range covers a whole turn, so that every direction is reachable.
    pub fn is_full(&self) -> bool {
        self.width() >= 2.0 * PI - 1e-12
    }

    /// True when `q` lies in the range (with a tolerance of a few ulps of π).
    pub fn contains(&self, q: f64) -> bool {
        let tol = 8.0 * f64::EPSILON * PI;
        q >= self.min - tol && q <= self.max + tol
    }

    /// The middle of the range.
    pub fn middle(&self) -> f64 {
        0.5 * (self.min + self.max)
    }
}

/// Wraps an angle into (−π, π].
pub fn wrap_pi(a: f64) -> f64 {
    let mut x = a % (2.0 * PI);
    if x > PI {
        x -= 2.0 * PI;
    } else if x <= -PI {
        x += 2.0 * PI;
    }
    x
}
