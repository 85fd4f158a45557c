//! The region a measuring device sees: an axis-aligned box in the base frame (the
//! robot file's `[region]`). A leaf of the library: it imports nothing.

/// An axis-aligned box in the base frame where the measuring device sees the
/// end-effector (the robot file's `[region]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Region {
    /// `[x_min, x_max]` in the length unit.
    pub x: [f64; 2],
    /// `[y_min, y_max]` in the length unit.
    pub y: [f64; 2],
}

impl Region {
    /// True when the point lies in the box (boundary included, with a relative
    /// tolerance of 1e-12 of the box size).
    #[inline]
    pub fn contains(&self, p: [f64; 2]) -> bool {
        let tx = 1e-12 * (self.x[1] - self.x[0]).abs().max(1.0);
        let ty = 1e-12 * (self.y[1] - self.y[0]).abs().max(1.0);
        p[0] >= self.x[0] - tx && p[0] <= self.x[1] + tx && p[1] >= self.y[0] - ty && p[1] <= self.y[1] + ty
    }
}
