//! A problem with a plan, measurements or an errors vector in relation to a robot.

/// Rounds a value converted from degrees to radians and back to 9 decimals, so that
/// messages print 120°, not 119.99999999999999°.
pub(crate) fn tidy(v: f64) -> f64 {
    (v * 1e9).round() / 1e9
}

/// A problem with a plan, measurements or an errors vector in relation to an arm.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DataError {
    /// A parameter name the model does not have.
    #[error("{0}")]
    UnknownParameter(Box<UnknownName>),
    /// A pose has the wrong number of joint angles.
    #[error("pose {pose}: {found} joint angles, but the arm has {expected} joints")]
    PoseWidth {
        /// The 1-based pose (data row); 0 for a value that belongs to no pose.
        pose: usize,
        /// What is expected.
        expected: usize,
        /// What was found.
        found: usize,
    },
    /// A value is NaN or infinite.
    #[error("pose {pose}: `{field}` is not finite ({value})")]
    NotFinite {
        /// The 1-based pose (data row); 0 for a value that belongs to no pose.
        pose: usize,
        /// The field (file key, column or vector) at fault.
        field: String,
        /// The value found.
        value: f64,
    },
    /// The plan or data set is empty.
    #[error("the plan has no poses")]
    Empty,
    /// A pose's tool is at pitch ±90°, where roll and yaw are one angle: the
    /// roll-pitch-yaw rates of its Jacobian do not exist.
    #[error("pose {pose}: the tool's pitch is ±90°, where roll and yaw are one angle; its roll-pitch-yaw Jacobian does not exist")]
    GimbalLock {
        /// The 1-based pose.
        pose: usize,
    },
    /// A pose's observation covariance is not positive definite.
    #[error("pose {pose}: the observation covariance is not positive definite")]
    NoiseNotDefinite {
        /// The 1-based pose.
        pose: usize,
    },
    /// A vector handed to a generic algorithm has the wrong length.
    #[error("`{field}` has {found} entries where {expected} are needed")]
    Length {
        /// Which vector.
        field: &'static str,
        /// The length needed.
        expected: usize,
        /// Its length.
        found: usize,
    },
    /// The observation covariance of a pose is not positive definite.
    #[error("pose {pose}: the observation covariance is not positive definite")]
    BadCovariance {
        /// 1-based pose.
        pose: usize,
    },
    /// An errors vector does not have one entry per link.
    #[error("`{field}` has {found} entries but the arm has {expected} links")]
    ErrorsCount {
        /// The field (file key, column or vector) at fault.
        field: &'static str,
        /// What is expected.
        expected: usize,
        /// What was found.
        found: usize,
    },
    /// A pose violates a joint limit.
    #[error("pose {pose}: q{joint} = {}° is outside the joint limits [{}°, {}°]", tidy(*value_deg), tidy(*min_deg), tidy(*max_deg))]
    OutsideLimits {
        /// The 1-based pose (data row); 0 for a value that belongs to no pose.
        pose: usize,
        /// The 1-based joint.
        joint: usize,
        /// The angle found (deg).
        value_deg: f64,
        /// The lower limit (deg).
        min_deg: f64,
        /// The upper limit (deg).
        max_deg: f64,
    },
    /// A pose's payload (its `payload` column) is not a plausible mass.
    #[error("pose {pose}: payload = {} kg is not a mass from 0 to 100000 kg; check the `payload` column (kg)", crate::error::shown::shown(*value))]
    BadPayload {
        /// The 1-based pose (data row).
        pose: usize,
        /// The 1-based coordinate of the payload in the pose (n + 1).
        coordinate: usize,
        /// The value found (kg).
        value: f64,
    },
    /// A pose's readings, mapped by the robot's `[[coupling]]`, give a URDF angle outside
    /// the URDF's limits.
    #[error("pose {pose}: the readings give joint {joint} the URDF angle θ{joint} = {}° (with the [[coupling]]), outside the URDF's limits [{}°, {}°]; check the readings and the coupling", tidy(*value_deg), tidy(*min_deg), tidy(*max_deg))]
    CoupledOutsideLimits {
        /// The 1-based pose (data row).
        pose: usize,
        /// The 1-based joint.
        joint: usize,
        /// θ found (deg).
        value_deg: f64,
        /// The URDF's lower limit (deg).
        min_deg: f64,
        /// The URDF's upper limit (deg).
        max_deg: f64,
    },
    /// A pose puts the end-effector outside the region the measuring device sees.
    #[error("pose {pose}: the end-effector ({}, {}) is outside the [region] x ∈ [{}, {}], y ∈ [{}, {}] that the measuring device sees", tidy(point[0]), tidy(point[1]), x[0], x[1], y[0], y[1])]
    OutsideRegion {
        /// The 1-based pose (data row); 0 for a value that belongs to no pose.
        pose: usize,
        /// The nominal end-effector position.
        point: [f64; 2],
        /// The region's `[x_min, x_max]`.
        x: [f64; 2],
        /// The region's `[y_min, y_max]`.
        y: [f64; 2],
    },
    /// A pose puts a measured point outside the `[region]` box of a spatial robot.
    #[error("pose {pose}: a measured point is outside the [region] box x ∈ [{}, {}], y ∈ [{}, {}], z ∈ [{}, {}] that the measuring device sees", x[0], x[1], y[0], y[1], z[0], z[1])]
    OutsideBox {
        /// The 1-based pose (data row).
        pose: usize,
        /// The box's `[x_min, x_max]`.
        x: [f64; 2],
        /// The box's `[y_min, y_max]`.
        y: [f64; 2],
        /// The box's `[z_min, z_max]`.
        z: [f64; 2],
    },
    /// An errors value is physically impossible for the arm.
    #[error("`{field}` = {} is impossible for this arm: {requirement}", crate::error::shown::shown(*value))]
    ImplausibleErrors {
        /// The field (file key, column or vector) at fault.
        field: String,
        /// The value found.
        value: f64,
        /// What the value must satisfy.
        requirement: String,
    },
    /// A sigma given on the command line or in code is beyond the declared bounds
    /// (docs/formats.md "Limits").
    #[error("sigma = {} is out of range: give a number from {min:e} to {max:e} (the robot's length unit){zero}", crate::error::shown::shown(*value))]
    SigmaRange {
        /// The sigma given.
        value: f64,
        /// The smallest admissible.
        min: f64,
        /// The largest admissible.
        max: f64,
        /// ", or 0 for noise-free data" where 0 is admissible, else empty.
        zero: &'static str,
    },
    /// A sigma given on the command line or in code is not a finite positive number.
    #[error("sigma = {} is not a finite positive number", crate::error::shown::shown(*value))]
    BadSigma {
        /// The value found.
        value: f64,
    },
    /// No sigma is known: neither the robot file nor the command gives one.
    #[error("no measurement sigma: give `sigma` in the robot file or --sigma on the command line")]
    NoSigma,
}

impl DataError {
    /// [`DataError::UnknownParameter`] for `name` among the model's `names`, with the
    /// nearest name as a suggestion.
    pub fn unknown_parameter(name: &str, names: &[String]) -> DataError {
        DataError::UnknownParameter(Box::new(UnknownName {
            name: name.to_string(),
            suggestion: nearest(name, names).map(str::to_string),
            first: names.first().cloned().unwrap_or_default(),
            last: names.last().cloned().unwrap_or_default(),
            count: names.len(),
        }))
    }
}

/// The name of `names` nearest to `name` by Jaro–Winkler similarity (which weighs a
/// shared prefix, as parameter names share theirs), when it is at least 0.8.
pub fn nearest<'a>(name: &str, names: &'a [String]) -> Option<&'a str> {
    names
        .iter()
        .map(|n| (strsim::jaro_winkler(name, n), n))
        .filter(|(s, _)| *s >= 0.8)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, n)| n.as_str())
}

/// A parameter name the model does not have ([`DataError::UnknownParameter`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("unknown parameter `{name}`{}; this robot's are {first} … {last} ({count} names)", suggestion.as_ref().map(|s| format!(" (did you mean `{s}`?)")).unwrap_or_default())]
pub struct UnknownName {
    /// The name given.
    pub name: String,
    /// The model's name nearest to it, when one is near (Jaro–Winkler ≥ 0.8).
    pub suggestion: Option<String>,
    /// The model's first parameter name.
    pub first: String,
    /// The model's last parameter name.
    pub last: String,
    /// How many the model has.
    pub count: usize,
}
