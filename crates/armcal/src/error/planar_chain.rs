//! Why a URDF chain is not the planar arm of model (1), and a region that misses its
//! plane. A leaf of the library.

/// Which condition of model (1) a URDF chain fails (`model::planar::chain`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NotPlanar {
    /// The device measures the pose, or more than one marker.
    Measurement,
    /// Joint `joint` (1-based) is prismatic.
    Prismatic {
        /// The joint.
        joint: usize,
    },
    /// Joint `joint`'s axis is not parallel to joint 1's.
    Axis {
        /// The joint.
        joint: usize,
    },
    /// Joint 1's axis misses the base origin, and the base position is not identified.
    Base,
    /// Link `link` has no length in the plane of motion.
    Link {
        /// The link.
        link: usize,
    },
    /// A `[region]` box is given and the plane of motion is tilted, so that the box is
    /// not a box in the plane.
    Region,
    /// The robot file asks for what only the spatial model carries: a `[[coupling]]`,
    /// a list of error groups, `fixed` or `[prior]` (the key).
    Setup {
        /// The robot file's key.
        key: &'static str,
    },
}

impl std::fmt::Display for NotPlanar {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NotPlanar::Measurement => write!(f, "it measures more than one marker position"),
            NotPlanar::Prismatic { joint } => write!(f, "joint {joint} is prismatic"),
            NotPlanar::Axis { joint } => write!(f, "joint {joint}'s axis is not parallel to joint 1's"),
            NotPlanar::Base => write!(
                f,
                "joint 1's axis misses the base origin (set `base_offset = true` to identify the base position)"
            ),
            NotPlanar::Link { link } => write!(f, "link {link} has no length in the plane of motion"),
            NotPlanar::Region => write!(
                f,
                "the plane of motion is tilted, so the `[region]` box is not a box in it"
            ),
            NotPlanar::Setup { key } => write!(
                f,
                "the robot file gives `{key}`, which the spatial model carries (model (1) has a fixed set of errors)"
            ),
        }
    }
}

/// A planar chain's marker never enters the `[region]` box: its constant base
/// coordinate `axis` = `at` lies outside the box's `range` on that axis.
#[derive(Debug, Clone, PartialEq)]
pub struct OutsideRegion {
    /// The base axis ("x", "y" or "z") the plane is perpendicular to.
    pub axis: &'static str,
    /// The marker's coordinate on it (length unit).
    pub at: f64,
    /// The box's range on it.
    pub range: [f64; 2],
}

impl std::fmt::Display for OutsideRegion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the chain is planar and its marker moves at {} = {}, outside {} = [{}, {}]: the device would never see it",
            self.axis, self.at, self.axis, self.range[0], self.range[1]
        )
    }
}
