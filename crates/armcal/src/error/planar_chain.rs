//! Why a URDF chain is not the planar arm of model (1). A leaf of the library.

/// Which condition of model (1) a URDF chain fails (`model::planar_chain`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum NotPlanar {
    /// The device measures the pose, or more than one marker.
    Measurement,
    /// Joint `joint` (1-based) is prismatic.
    Prismatic {
        /// The joint.
        joint: usize,
    },
    /// Joint `joint`'s axis is not the base z axis.
    Axis {
        /// The joint.
        joint: usize,
    },
    /// Joint 1's axis misses the base origin, and the base position is not identified.
    Base,
    /// Link `link`'s projected vector is not along +x at q = 0 (or has no length).
    Link {
        /// The link.
        link: usize,
    },
}

impl std::fmt::Display for NotPlanar {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NotPlanar::Measurement => write!(f, "it measures more than one marker position"),
            NotPlanar::Prismatic { joint } => write!(f, "joint {joint} is prismatic"),
            NotPlanar::Axis { joint } => write!(f, "joint {joint} does not turn about the base z axis"),
            NotPlanar::Base => write!(
                f,
                "joint 1's axis misses the base origin (set `base_offset = true` to identify the base position)"
            ),
            NotPlanar::Link { link } => write!(f, "link {link} is not along +x at q = 0"),
        }
    }
}
