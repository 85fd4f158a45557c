//! The declared limits of armcal's inputs (docs/formats.md "Limits"): every count a file
//! or a flag can set, every file's size and a URDF's nesting are checked against these
//! before anything is allocated for them, and every number a file gives is bounded when
//! the file is read, so that an absurd value is refused where it was written rather
//! than by a command downstream (or by the allocator).
//!
//! The bounds are far beyond any real arm: they exist so that a hostile or mistyped
//! input gets a message, never a crash, a hang or a file armcal itself refuses.

/// The largest robot, errors or URDF file read (bytes): 64 MiB. A URDF of a whole
/// humanoid is under 1 MiB; meshes are separate files and never read.
pub const MAX_TEXT_BYTES: u64 = 64 << 20;

/// The largest plan, measurement or targets CSV read (bytes): 2 GiB, about 1.5·10⁷ rows
/// of a 6-joint arm with 3 markers.
pub const MAX_TABLE_BYTES: u64 = 2 << 30;

/// The deepest nesting of XML elements in a URDF: 100 (a URDF needs 6: robot, link,
/// visual, geometry, mesh and its attributes' elements). Checked on the text before
/// the XML parser sees it, whose recursion would otherwise overflow the stack.
pub const MAX_XML_DEPTH: usize = 100;

/// The most links plus joints a URDF may declare: 10,000 (a humanoid has about 100).
pub const MAX_URDF_ELEMENTS: usize = 10_000;

/// The most moving joints of a calibrated chain: 64 (each adds 6 placement errors).
pub const MAX_JOINTS: usize = 64;

/// The most markers measured on the tip of a spatial arm: 64.
pub const MAX_MARKERS: usize = 64;

/// The most trials of a Monte Carlo simulation (`simulate --trials`): 10⁸.
pub const MAX_TRIALS: usize = 100_000_000;

/// The most poses of a plan that `plan` designs or draws (`--points`): 10⁶.
pub const MAX_POSES: usize = 1_000_000;

/// The largest length in a file, in metres: 1 km (a URDF origin, a marker, a region's
/// corner, a prismatic joint's limit, a length error). In the robot's unit it is
/// [`MAX_LENGTH_M`] times the unit's count per metre.
pub const MAX_LENGTH_M: f64 = 1000.0;

/// The largest joint limit of a revolute joint, in degrees: 3600° (ten turns either
/// way), the same bound as a joint reading in a CSV.
pub const MAX_JOINT_DEG: f64 = 3600.0;

/// The bounds of a noise σ on a length coordinate, in metres: from 1 pm to 1 km, so that
/// σ² and 1/σ² are finite and normal numbers in any unit.
pub const SIGMA_RANGE_M: (f64, f64) = (1e-12, 1000.0);

/// The bounds of a noise σ on an orientation angle, in degrees: from 10⁻¹⁰° to 180°.
pub const SIGMA_ANGLE_RANGE_DEG: (f64, f64) = (1e-10, 180.0);

/// The largest angular error in an errors file, in degrees: a half turn (a larger one is
/// a typing or unit mistake, the rule of identification's plausibility check).
pub const MAX_ERROR_DEG: f64 = 180.0;
