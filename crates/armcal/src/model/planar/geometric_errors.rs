//! The geometric errors of a planar arm: link length deviations Δl_k, joint offsets
//! Δq_k and the base position, their plausibility, and the parameter vector π of the
//! model (Δθ, Δl, base).

use num_complex::Complex64;

use crate::error::DataError;
use crate::model::planar::arm::PlanarArm;

/// The link orientation offsets of the complex link vectors z_k = (l_k+Δl_k)e^{iΔθ_k}:
/// Δθ_k = arg z_k for the first `n` entries (docs/theory.md §2).
pub fn link_orientations(z: &[Complex64], n: usize) -> Vec<f64> {
    z[..n].iter().map(|c| c.arg()).collect()
}

/// The geometric errors of an arm: the deviations of the real arm from its nominal model.
#[derive(Debug, Clone, PartialEq)]
pub struct GeometricErrors {
    /// Link length deviations Δl_k (length unit).
    pub dl: Vec<f64>,
    /// Joint zero offsets Δq_k (rad).
    pub dq: Vec<f64>,
    /// Base position (x₀, y₀) in the measuring device's frame, if any.
    pub base: Option<[f64; 2]>,
}

impl GeometricErrors {
    /// No errors: the nominal arm.
    pub fn zero(n: usize) -> GeometricErrors {
        GeometricErrors {
            dl: vec![0.0; n],
            dq: vec![0.0; n],
            base: None,
        }
    }

    /// Builds the errors from link orientation offsets: Δq_1 = Δθ_1 and
    /// Δq_k = Δθ_k − Δθ_(k−1) (docs/theory.md §1).
    pub fn from_dtheta(dl: Vec<f64>, dtheta: &[f64], base: Option<[f64; 2]>) -> GeometricErrors {
        let dq = dtheta
            .iter()
            .enumerate()
            .map(|(k, &t)| if k == 0 { t } else { t - dtheta[k - 1] })
            .collect();
        GeometricErrors { dl, dq, base }
    }

    /// The errors of the link vectors z of the linear model (docs/theory.md §2):
    /// Δl_k = |z_k| − l_k, Δθ_k = arg z_k (so Δq from [`link_orientations`]), and the
    /// base (x₀, y₀) = z_n when the arm identifies one. The one conversion of every
    /// complex-linear estimator.
    pub fn from_link_vectors(arm: &PlanarArm, z: &[Complex64]) -> GeometricErrors {
        let n = arm.n();
        let dl: Vec<f64> = (0..n).map(|k| z[k].norm() - arm.lengths()[k]).collect();
        let base = arm.base_offset().then(|| [z[n].re, z[n].im]);
        GeometricErrors::from_dtheta(dl, &link_orientations(z, n), base)
    }

    /// The errors between model (1)'s convention and the URDF readings' of `arm`
    /// ([`crate::model::planar::joint_map`]): the joint offsets times s. Its own inverse;
    /// unchanged for an arm without a joint map.
    pub fn file_convention(&self, arm: &PlanarArm) -> GeometricErrors {
        GeometricErrors {
            dl: self.dl.clone(),
            dq: arm.offsets_in_readings(&self.dq),
            base: self.base,
        }
    }

    /// Number of links.
    pub fn n(&self) -> usize {
        self.dl.len()
    }

    /// Absolute link orientation offsets Δθ_k = Σ_{j≤k} Δq_j (docs/theory.md §1).
    pub fn dtheta(&self) -> Vec<f64> {
        self.dq
            .iter()
            .scan(0.0, |acc, &d| {
                *acc += d;
                Some(*acc)
            })
            .collect()
    }

    /// Checks that errors given by a user are physically possible for `arm`: geometric
    /// errors are small deviations, so |Δl_k| ≥ l_k/2 or |Δq_k| > 180° is a typing or
    /// unit mistake (the rule of identification's plausibility check). Counts and
    /// finiteness are [`GeometricErrors::check`]'s.
    pub fn check_plausible(&self, arm: &PlanarArm) -> Result<(), DataError> {
        self.check(arm)?;
        for (k, (&d, &l)) in self.dl.iter().zip(arm.lengths()).enumerate() {
            if d.abs() >= 0.5 * l {
                return Err(DataError::ImplausibleErrors {
                    field: format!("dl[{}]", k + 1),
                    value: d,
                    requirement: format!("|Δl{}| must be below half the nominal length {l}", k + 1),
                });
            }
        }
        for (k, &d) in self.dq.iter().enumerate() {
            if d.to_degrees().abs() > 180.0 {
                return Err(DataError::ImplausibleErrors {
                    field: format!("dq[{}]", k + 1),
                    value: d.to_degrees(),
                    requirement: format!("|Δq{}| must be at most 180°", k + 1),
                });
            }
        }
        if let Some(b) = self.base.filter(|b| b.iter().any(|x| !x.is_finite())) {
            return Err(DataError::NotFinite {
                pose: 0,
                field: "base".into(),
                value: if b[0].is_finite() { b[1] } else { b[0] },
            });
        }
        Ok(())
    }

    /// Checks that the errors have one entry per link of `arm` and are finite.
    pub fn check(&self, arm: &PlanarArm) -> Result<(), DataError> {
        for (field, v) in [("dl", &self.dl), ("dq", &self.dq)] {
            if v.len() != arm.n() {
                return Err(DataError::ErrorsCount {
                    field,
                    expected: arm.n(),
                    found: v.len(),
                });
            }
            for (k, &x) in v.iter().enumerate() {
                if !x.is_finite() {
                    return Err(DataError::NotFinite {
                        pose: 0,
                        field: format!("{field}[{}]", k + 1),
                        value: x,
                    });
                }
            }
        }
        Ok(())
    }

    /// The real parameter vector π of `arm`'s model, in the library's order
    /// (Δθ_1..Δθ_n, Δl_1..Δl_n, then x₀, y₀ when the arm identifies a base offset).
    pub fn to_params(&self, arm: &PlanarArm) -> Vec<f64> {
        let mut v = self.dtheta();
        v.extend_from_slice(&self.dl);
        if arm.base_offset() {
            let b = self.base.unwrap_or([0.0, 0.0]);
            v.extend_from_slice(&b);
        }
        v
    }

    /// The inverse of [`GeometricErrors::to_params`]: Δq from Δθ (docs/theory.md §1).
    pub fn from_params(arm: &PlanarArm, p: &[f64]) -> GeometricErrors {
        let n = arm.n();
        let base = arm.base_offset().then(|| [p[2 * n], p[2 * n + 1]]);
        GeometricErrors::from_dtheta(p[n..2 * n].to_vec(), &p[..n], base)
    }
}
