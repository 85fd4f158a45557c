//! The planar n-link arm of the paper, model (1), and its geometric errors.
//!
//! The end-effector of an n-link planar arm with nominal link lengths l_k and joint
//! angles q_j is
//!
//! ```text
//! x = Σ_k (l_k + Δl_k) cos θ_k,   y = Σ_k (l_k + Δl_k) sin θ_k,
//! θ_k = Σ_{j≤k} (q_j + Δq_j)                                  (paper, eq. 1)
//! ```
//!
//! plus, when the arm's base is not at the measuring device's origin, a base offset
//! (x₀, y₀) (docs/theory.md §2). The 2n geometric errors are Δl_k and the joint zero offsets
//! Δq_k; the identifiable absolute link orientation offsets are Δθ_k = Σ_{j≤k} Δq_j
//! (docs/theory.md §1). Angles are radians everywhere in the library.

pub use crate::model::planar::region::Region;

use crate::error::{ArmError, DataError};
use crate::limits::SIGMA_RANGE_M;
use crate::model::joint::JointRange;
use crate::model::planar::joint_map::JointMap;
use crate::model::planar::noise::NoiseModel;

/// The largest number of links armcal accepts. Larger arms are certainly typing
/// mistakes (and would make the n×n algebra meaningless for a planar arm).
pub const MAX_LINKS: usize = 1000;

/// The fields of an arm description before validation, in library units (radians).
/// Named fields, all public: build it with struct syntax and `..Default::default()`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlanarArmSpec {
    /// Optional display name.
    pub name: Option<String>,
    /// Nominal link lengths l_1..l_n, each finite and > 0.
    pub lengths: Vec<f64>,
    /// Optional lower joint limits, one per joint (rad).
    pub joint_min: Option<Vec<f64>>,
    /// Optional upper joint limits, one per joint (rad).
    pub joint_max: Option<Vec<f64>>,
    /// Also identify the base position (x₀, y₀).
    pub base_offset: bool,
    /// Default measurement standard deviation of x and y (length unit).
    pub sigma: Option<f64>,
    /// Where the measuring device sees the end-effector.
    pub region: Option<Region>,
    /// The noise model (`[noise]`); `None`: iid σ on x and y, perfect encoders.
    pub noise: Option<NoiseModel>,
    /// For a planar URDF chain: θ = s·q + c, model (1)'s angles from the URDF's joint
    /// readings (`model::planar::joint_map`); `None`: θ = q. The limits above are in θ.
    pub joint_map: Option<JointMap>,
}

/// A validated planar n-link arm: the nominal geometry and the experiment's constraints.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarArm {
    name: Option<String>,
    lengths: Vec<f64>,
    limits: Vec<JointRange>,
    restricted: bool,
    base_offset: bool,
    sigma: Option<f64>,
    region: Option<Region>,
    noise: Option<NoiseModel>,
    joint_map: Option<JointMap>,
}

impl PlanarArm {
    /// Validates a specification: at least one link, every length finite and positive,
    /// limit arrays of length n with finite entries and min ≤ max, sigma > 0, and a
    /// non-empty finite region.
    pub fn new(spec: PlanarArmSpec) -> Result<PlanarArm, ArmError> {
        let n = spec.lengths.len();
        if n == 0 {
            return Err(ArmError::NoLinks);
        }
        if n > MAX_LINKS {
            return Err(ArmError::TooManyLinks {
                found: n,
                max: MAX_LINKS,
            });
        }
        for (k, &l) in spec.lengths.iter().enumerate() {
            if !(l.is_finite() && l > 0.0) {
                return Err(ArmError::BadLength { link: k + 1, value: l });
            }
        }
        let check = |v: &Option<Vec<f64>>, field: &'static str| -> Result<(), ArmError> {
            if let Some(v) = v {
                if v.len() != n {
                    return Err(ArmError::LimitCount {
                        field,
                        expected: n,
                        found: v.len(),
                    });
                }
                for (j, &x) in v.iter().enumerate() {
                    if !x.is_finite() {
                        return Err(ArmError::BadLimit {
                            joint: j + 1,
                            field,
                            value: x,
                        });
                    }
                }
            }
            Ok(())
        };
        check(&spec.joint_min, "joint_min")?;
        check(&spec.joint_max, "joint_max")?;
        let mut limits = vec![JointRange::FULL; n];
        let mut restricted = false;
        for (j, lim) in limits.iter_mut().enumerate() {
            if let Some(v) = &spec.joint_min {
                lim.min = v[j];
                restricted = true;
            }
            if let Some(v) = &spec.joint_max {
                lim.max = v[j];
                restricted = true;
            }
            if lim.min > lim.max {
                return Err(ArmError::LimitOrder {
                    joint: j + 1,
                    min_deg: lim.min.to_degrees(),
                    max_deg: lim.max.to_degrees(),
                });
            }
        }
        if let Some(s) = spec.sigma {
            // The declared bounds (docs/formats.md "Limits"), in mm.
            let (lo, hi) = (SIGMA_RANGE_M.0 * 1000.0, SIGMA_RANGE_M.1 * 1000.0);
            if !(lo..=hi).contains(&s) {
                return Err(ArmError::BadSigma { value: s });
            }
        }
        if let Some(r) = &spec.region {
            for (axis, [lo, hi]) in [("x", r.x), ("y", r.y)] {
                if !(lo.is_finite() && hi.is_finite() && lo < hi) {
                    return Err(ArmError::BadRegion { axis, lo, hi });
                }
            }
        }
        if let Some(nm) = &spec.noise {
            let c = nm.covariance;
            let ok = c.iter().flatten().all(|v| v.is_finite())
                && c[0][0] > 0.0
                && c[1][1] > 0.0
                && (c[0][1] - c[1][0]).abs() <= 1e-12 * (c[0][0] + c[1][1])
                && c[0][0] * c[1][1] - c[0][1] * c[1][0] > 0.0;
            if !ok {
                return Err(ArmError::BadNoise {
                    what: "`covariance` must be a symmetric positive definite 2×2 matrix",
                });
            }
            if nm.joint_sigma.len() != n {
                return Err(ArmError::LimitCount {
                    field: "joint_sigma",
                    expected: n,
                    found: nm.joint_sigma.len(),
                });
            }
            if nm.joint_sigma.iter().any(|s| !(s.is_finite() && *s >= 0.0)) {
                return Err(ArmError::BadNoise {
                    what: "`joint_sigma` entries must be finite and ≥ 0",
                });
            }
        }
        if let Some(map) = &spec.joint_map {
            if let Some(found) = [map.zero.len(), map.sense.len()].into_iter().find(|&len| len != n) {
                return Err(ArmError::LimitCount {
                    field: "joint_map",
                    expected: n,
                    found,
                });
            }
            if !(map.sense.iter().all(|s| s.abs() == 1.0) && map.zero.iter().all(|c| c.is_finite())) {
                return Err(ArmError::BadJointMap);
            }
        }
        Ok(PlanarArm {
            joint_map: spec.joint_map.filter(|m| !m.is_identity()),
            noise: spec.noise,
            name: spec.name,
            lengths: spec.lengths,
            limits,
            restricted,
            base_offset: spec.base_offset,
            sigma: spec.sigma,
            region: spec.region,
        })
    }

    /// An unrestricted arm with the given link lengths, no base offset, no region.
    pub fn with_lengths(lengths: &[f64]) -> Result<PlanarArm, ArmError> {
        PlanarArm::new(PlanarArmSpec {
            lengths: lengths.to_vec(),
            ..PlanarArmSpec::default()
        })
    }

    /// The arm's specification (to derive a modified arm).
    pub fn spec(&self) -> PlanarArmSpec {
        PlanarArmSpec {
            name: self.name.clone(),
            lengths: self.lengths.clone(),
            joint_min: self.restricted.then(|| self.limits.iter().map(|l| l.min).collect()),
            joint_max: self.restricted.then(|| self.limits.iter().map(|l| l.max).collect()),
            base_offset: self.base_offset,
            sigma: self.sigma,
            region: self.region,
            noise: self.noise.clone(),
            joint_map: self.joint_map.clone(),
        }
    }

    /// Number of links n.
    pub fn n(&self) -> usize {
        self.lengths.len()
    }
    /// Optional display name.
    pub fn name(&self) -> Option<&str> {
        self.name.as_deref()
    }
    /// Nominal link lengths l_k.
    pub fn lengths(&self) -> &[f64] {
        &self.lengths
    }
    /// Joint ranges (rad), unrestricted joints as [`JointRange::FULL`].
    pub fn limits(&self) -> &[JointRange] {
        &self.limits
    }
    /// The joint ranges as the URDF's readings under a joint map (the inverse of
    /// [`JointMap::range_to_model`]); [`PlanarArm::limits`] otherwise.
    pub fn reading_limits(&self) -> Vec<JointRange> {
        match &self.joint_map {
            None => self.limits.clone(),
            Some(map) => self
                .limits
                .iter()
                .enumerate()
                .map(|(j, r)| map.range_to_file(j, *r))
                .collect(),
        }
    }
    /// The sign s_k of joint k's zero offset between model (1)'s convention and the
    /// URDF's readings ([`JointMap::offset_sign`]); 1 without a joint map.
    pub fn offset_sign(&self, joint: usize) -> f64 {
        self.joint_map.as_ref().map_or(1.0, |m| m.offset_sign(joint))
    }
    /// The sign s_1 of the link orientation offsets between model (1)'s convention and
    /// the URDF's readings ([`JointMap::orientation_sign`]); 1 without a joint map.
    pub fn orientation_sign(&self) -> f64 {
        self.joint_map.as_ref().map_or(1.0, JointMap::orientation_sign)
    }
    /// Model angles θ = s·q + c of URDF joint readings q ([`JointMap::to_model`]); q
    /// itself without a joint map.
    pub fn angles_of_readings(&self, q: Vec<f64>) -> Vec<f64> {
        match &self.joint_map {
            Some(map) => map.to_model(&q),
            None => q,
        }
    }
    /// URDF joint readings of model angles θ ([`JointMap::to_file`]); θ itself without
    /// a joint map.
    pub fn readings_of_angles(&self, theta: &[f64]) -> Vec<f64> {
        match &self.joint_map {
            Some(map) => map.to_file(theta, &self.limits),
            None => theta.to_vec(),
        }
    }
    /// Joint zero offsets Δq (or any per-joint angle errors: biases) as offsets of the
    /// URDF's readings, s_k·Δq_k ([`JointMap::offset_sign`]); its own inverse.
    pub fn offsets_in_readings(&self, dq: &[f64]) -> Vec<f64> {
        dq.iter().enumerate().map(|(k, &d)| self.offset_sign(k) * d).collect()
    }
    /// Link orientation offsets Δθ about joint 1's axis, s_1·Δθ_k
    /// ([`JointMap::orientation_sign`]); its own inverse.
    pub fn orientations_in_readings(&self, dtheta: &[f64]) -> Vec<f64> {
        let s = self.orientation_sign();
        dtheta.iter().map(|&d| s * d).collect()
    }
    /// True when the robot file gave joint limits.
    pub fn has_limits(&self) -> bool {
        self.restricted
    }
    /// True when the base position (x₀, y₀) is identified too.
    pub fn base_offset(&self) -> bool {
        self.base_offset
    }
    /// Default measurement sigma.
    pub fn sigma(&self) -> Option<f64> {
        self.sigma
    }
    /// The measuring device's field of view.
    pub fn region(&self) -> Option<&Region> {
        self.region.as_ref()
    }
    /// The joint map θ = s·q + c of a planar URDF chain whose readings are not model
    /// (1)'s angles; `None` when they are.
    pub fn joint_map(&self) -> Option<&JointMap> {
        self.joint_map.as_ref()
    }
    /// The noise model of the robot file, if any.
    pub fn noise(&self) -> Option<&NoiseModel> {
        self.noise.as_ref()
    }
    /// The arm with measurement sigma `sigma` (finite, > 0): the default σ, and under a
    /// `[noise]` table the device covariance scaled to that per-coordinate RMS σ
    /// ([`NoiseModel::with_device_sigma`]), the encoder noise unchanged.
    pub fn with_sigma(&self, sigma: f64) -> Result<PlanarArm, ArmError> {
        let mut spec = self.spec();
        spec.sigma = Some(sigma);
        spec.noise = self.noise.as_ref().map(|nm| nm.with_device_sigma(sigma));
        PlanarArm::new(spec)
    }

    /// The measurement sigma in force: the device σ of the `[noise]` table
    /// ([`NoiseModel::device_sigma`]) when there is one, else the robot's `sigma`.
    pub fn effective_sigma(&self) -> Option<f64> {
        self.noise.as_ref().map(NoiseModel::device_sigma).or(self.sigma)
    }

    /// True when a `[noise]` table makes the noise other than iid σ on x and y with
    /// perfect encoders: the estimators weight, and predictions use (Σ AᵀΣ_p⁻¹A)⁻¹.
    pub fn weighted_noise(&self) -> Option<&NoiseModel> {
        self.noise.as_ref().filter(|nm| !nm.is_isotropic())
    }

    /// Reach Σ l_k, the outer radius of the workspace annulus.
    pub fn reach(&self) -> f64 {
        self.lengths.iter().sum()
    }
    /// Number of complex unknowns of the linear model (docs/theory.md §2): n, or n+1 with a
    /// base offset.
    pub fn complex_params(&self) -> usize {
        self.n() + usize::from(self.base_offset)
    }
    /// Number of real parameters p: 2n, or 2n+2 with a base offset.
    pub fn params(&self) -> usize {
        2 * self.complex_params()
    }
    /// Names of the real parameters in the library's order
    /// (Δθ_1..Δθ_n, Δl_1..Δl_n, then x₀, y₀ with a base offset).
    pub fn param_names(&self) -> Vec<String> {
        let n = self.n();
        let mut v: Vec<String> = (1..=n).map(|k| format!("Δθ{k}")).collect();
        v.extend((1..=n).map(|k| format!("Δl{k}")));
        if self.base_offset {
            v.push("x0".into());
            v.push("y0".into());
        }
        v
    }
    /// Checks that a pose has n finite angles (model angles θ) inside the joint limits;
    /// an error gives the angle and the limits as the URDF's readings under a joint map.
    pub fn check_pose(&self, pose: usize, q: &[f64]) -> Result<(), DataError> {
        if q.len() != self.n() {
            return Err(DataError::PoseWidth {
                pose,
                expected: self.n(),
                found: q.len(),
            });
        }
        for (j, (&a, lim)) in q.iter().zip(&self.limits).enumerate() {
            if !a.is_finite() {
                return Err(DataError::NotFinite {
                    pose,
                    field: format!("q{}", j + 1),
                    value: a,
                });
            }
            if self.restricted && !lim.contains(a) {
                // Reported as the user wrote it: the URDF's reading and limits.
                let reading = self.reading_limits()[j];
                return Err(DataError::OutsideLimits {
                    pose,
                    joint: j + 1,
                    value_deg: self.joint_map.as_ref().map_or(a, |map| map.reading(j, a)).to_degrees(),
                    min_deg: reading.min.to_degrees(),
                    max_deg: reading.max.to_degrees(),
                });
            }
        }
        Ok(())
    }
}
