//! What can be wrong with a URDF as the description of a serial arm.

/// A URDF problem (the file and line are added by [`FileError::Urdf`](crate::error::FileError::Urdf)).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum UrdfError {
    /// The file holds a xacro construct (an element `<xacro:…>`, or a `${…}` or `$(…)`
    /// substitution), which armcal does not expand.
    #[error(
        "this is a xacro file, not plain URDF: `{construct}` is a xacro construct; run `xacro FILE > robot.urdf` first"
    )]
    Xacro {
        /// The construct found, as the file writes it.
        construct: String,
    },
    /// The XML parser (urdf-rs) refused the file.
    #[error("not a valid URDF: {0}")]
    Parse(String),
    /// A named link does not exist.
    #[error("`{field}` names link `{link}`, which the URDF does not define (links: {known})")]
    MissingLink {
        /// The robot-file key that names it (`base_link`, `tip_link`) or the joint.
        field: String,
        /// The missing link.
        link: String,
        /// The links the URDF defines.
        known: String,
    },
    /// The links do not form one tree.
    #[error("the URDF has {roots} root links ({names}); expected one: give `base_link`")]
    Roots {
        /// How many links are no joint's child.
        roots: usize,
        /// Their names.
        names: String,
    },
    /// The chain branches and no tip was given.
    #[error("the chain from `{base}` branches (leaves: {leaves}): give `tip_link`")]
    Branching {
        /// The base link.
        base: String,
        /// The leaves below it.
        leaves: String,
    },
    /// The tip link is not below the base link.
    #[error("link `{tip}` is not below `{base}`: no chain joins them")]
    NotBelow {
        /// The tip link.
        tip: String,
        /// The base link.
        base: String,
    },
    /// A joint's axis is not a unit vector.
    #[error("joint `{joint}`: axis ({x}, {y}, {z}) has length {norm}, not 1")]
    NonUnitAxis {
        /// The joint.
        joint: String,
        /// The axis as written.
        x: f64,
        /// The axis as written.
        y: f64,
        /// The axis as written.
        z: f64,
        /// Its length.
        norm: f64,
    },
    /// A joint type a serial arm calibration cannot carry.
    #[error("joint `{joint}` is {kind}: armcal handles revolute, continuous, prismatic and fixed joints")]
    UnsupportedJoint {
        /// The joint.
        joint: String,
        /// Its type.
        kind: &'static str,
    },
    /// A mimic joint.
    #[error("joint `{joint}` mimics `{of}`: coupled joints are not supported; remove the mimic or fix the joint")]
    Mimic {
        /// The joint.
        joint: String,
        /// The joint it follows.
        of: String,
    },
    /// A joint's limits are empty or missing.
    #[error("joint `{joint}`: limits [{lower}, {upper}] are empty; give `<limit lower=… upper=…>` or override `joint_min`/`joint_max`")]
    BadLimits {
        /// The joint.
        joint: String,
        /// Lower limit (the URDF's unit).
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// No moving joint between base and tip.
    #[error("no revolute or prismatic joint between `{base}` and `{tip}`")]
    NoJoints {
        /// The base link.
        base: String,
        /// The tip link.
        tip: String,
    },
    /// A number in the URDF is not finite.
    #[error("joint `{joint}`: a non-finite number in its origin or axis")]
    NotFinite {
        /// The joint.
        joint: String,
    },
}
