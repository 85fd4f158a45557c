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
    /// The base link hangs below a moving joint that is not on the path to the tip.
    #[error("`{base}` is below moving joint `{joint}`, which is not on the way to the tip: a chain crosses only fixed joints upward from its base; choose a base_link above `{joint}`")]
    MovingAbove {
        /// The base link.
        base: String,
        /// The moving joint above it.
        joint: String,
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
    /// The XML nests deeper than armcal reads (a guard before the XML parser, whose
    /// recursion would overflow the stack).
    #[error("elements nest deeper than {max} levels; a URDF needs fewer than 10: check the file is a URDF")]
    TooDeep {
        /// The deepest nesting allowed (`limits::MAX_XML_DEPTH`).
        max: usize,
    },
    /// More of something than armcal reads.
    #[error("{count} {what}: armcal reads at most {max}")]
    TooMany {
        /// What is counted (links and joints, moving joints).
        what: &'static str,
        /// How many the file has.
        count: usize,
        /// The limit (docs/formats.md "Limits").
        max: usize,
    },
    /// A `quat_xyzw` that is not a rotation: not four finite numbers of norm 1.
    #[error("`quat_xyzw=\"{written}\"` is not a unit quaternion (norm {norm}); write x y z w of norm 1")]
    BadQuaternion {
        /// The attribute as written.
        written: String,
        /// Its norm (NaN when a value is not finite).
        norm: f64,
    },
    /// Two links or two joints share a name.
    #[error("two {kind}s are named `{name}`: every link and every joint needs its own name")]
    DuplicateName {
        /// "link" or "joint".
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A link is the child of two joints, so the links are not a tree.
    #[error("link `{link}` is the child of two joints, `{first}` and `{second}`: a link has one parent joint")]
    TwoParents {
        /// The link.
        link: String,
        /// The first joint that names it as child.
        first: String,
        /// The second.
        second: String,
    },
    /// The joints form a cycle.
    #[error("the joints form a cycle through link `{link}`: a URDF is a tree")]
    Cycle {
        /// A link on the cycle.
        link: String,
    },
    /// A length or limit beyond the declared bound.
    #[error("joint `{joint}`: {field} = {} is beyond the bound ±{max} ({unit}); check the number and its unit", crate::error::shown::shown(*value))]
    OutOfBounds {
        /// The joint.
        joint: String,
        /// The attribute (origin xyz, limit).
        field: &'static str,
        /// The value as written.
        value: f64,
        /// The bound.
        max: f64,
        /// The bound's unit.
        unit: &'static str,
    },
}
