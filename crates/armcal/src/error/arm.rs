//! A problem with the description of a planar arm itself.

use crate::error::data::tidy;

/// A problem with the arm description itself.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArmError {
    /// `lengths` is empty.
    #[error("the arm has no links: `lengths` must hold at least one length")]
    NoLinks,
    /// More links than armcal supports.
    #[error("the arm has {found} links; armcal supports at most {max}")]
    TooManyLinks {
        /// What was found.
        found: usize,
        /// The most armcal accepts.
        max: usize,
    },
    /// A link length is zero, negative or not finite.
    #[error("link {link}: length {} is not a finite positive number", crate::error::shown::shown(*value))]
    BadLength {
        /// The 1-based link.
        link: usize,
        /// The value found.
        value: f64,
    },
    /// `joint_min` or `joint_max` has the wrong number of entries.
    #[error("`{field}` has {found} entries but the arm has {expected} joints")]
    LimitCount {
        /// The field (file key, column or vector) at fault.
        field: &'static str,
        /// What is expected.
        expected: usize,
        /// What was found.
        found: usize,
    },
    /// A joint limit is not finite.
    #[error("joint {joint}: `{field}` = {} is not finite", crate::error::shown::shown(*value))]
    BadLimit {
        /// The 1-based joint.
        joint: usize,
        /// The field (file key, column or vector) at fault.
        field: &'static str,
        /// The value found.
        value: f64,
    },
    /// `joint_min` exceeds `joint_max`.
    #[error("joint {joint}: joint_min ({}°) is greater than joint_max ({}°)", tidy(*min_deg), tidy(*max_deg))]
    LimitOrder {
        /// The 1-based joint.
        joint: usize,
        /// The lower limit (deg).
        min_deg: f64,
        /// The upper limit (deg).
        max_deg: f64,
    },
    /// The sigma is not a finite positive number within the declared bounds
    /// (docs/formats.md "Limits": 10⁻⁹ to 10⁶ length units).
    #[error("`sigma` = {} is out of range: give a finite number from 1e-9 to 1e6 (the length unit)", crate::error::shown::shown(*value))]
    BadSigma {
        /// The value found.
        value: f64,
    },
    /// The `[noise]` table is not a valid noise model.
    #[error("[noise]: {what}")]
    BadNoise {
        /// What is wrong.
        what: &'static str,
    },
    /// Payloads to choose among were given for an arm without a compliant joint.
    #[error("payloads per pose need compliant joints: the payload's weight only matters to them; name them in the robot file's `compliance`")]
    PayloadWithoutCompliance,
    /// The payloads to choose among are empty or not masses from 0 to 10⁵ kg.
    #[error("payloads: {}: give one or more masses in kg, from 0 to 100000, for example 0,10,20", match found { Some(v) => format!("{} is not a mass in range", crate::error::shown::shown(*v)), None => "none given".to_string() })]
    BadPayloads {
        /// The first value out of range, or `None` for an empty list.
        found: Option<f64>,
    },
    /// A region bound is not finite or is empty.
    #[error("region `{axis}` = [{lo}, {hi}] is not a finite interval with lo < hi")]
    BadRegion {
        /// The axis, `x` or `y`.
        axis: &'static str,
        /// The lower bound.
        lo: f64,
        /// The upper bound.
        hi: f64,
    },
    /// A joint map whose sense is not ±1 or whose zero angles are not finite.
    #[error("the joint map's sense must be +1 or -1 and its zero angles finite")]
    BadJointMap,
}
