//! The zero-mean Gaussian prior on the errors and its maximum a posteriori estimate
//! (docs/theory.md §8).
//!
//! With π ~ N(0, Λ), Λ = diag(λ_k²) over the parameters that have a prior, and the
//! whitened data model r̃ = L⁻¹(y − f(q, π)) ~ N(0, I), the MAP estimate minimises
//!
//! Φ(π) = Σ_i ‖L⁻¹(y_i − f(q_i, π))‖² + Σ_k (π_k/λ_k)²,
//!
//! a least-squares problem with one extra row per prior: the row e_kᵀ/λ_k with
//! residual −π_k/λ_k. Gauss–Newton on the stacked rows is the plain fit with those rows
//! appended; at π̂ the posterior covariance is the inverse of the stacked information,
//! (J̃ᵀJ̃ + Λ⁻¹)⁻¹, the Laplace approximation (exact for a model linear in π).

use crate::linalg::LsAccumulator;

/// Standard deviations λ_k of a zero-mean Gaussian prior, one per parameter of a
/// model's layout (`None`: no prior on that parameter).
#[derive(Debug, Clone, PartialEq)]
pub struct Prior {
    /// λ_k (library units), in the layout's order.
    pub std: Vec<Option<f64>>,
}

impl Prior {
    /// The prior restricted to the parameters `kept` (indices into its layout).
    pub fn restricted(&self, kept: &[usize]) -> Prior {
        Prior {
            std: kept.iter().map(|&k| self.std.get(k).copied().flatten()).collect(),
        }
    }

    /// The parameters without a prior (indices into the layout).
    pub fn free(&self) -> Vec<usize> {
        (0..self.std.len()).filter(|&k| self.std[k].is_none()).collect()
    }

    /// Appends the prior's rows at `params` to the stacked system (module docs).
    pub(crate) fn push_rows(&self, params: &[f64], acc: &mut LsAccumulator<f64>) {
        let mut row = vec![0.0; params.len()];
        for (k, s) in self.std.iter().enumerate() {
            let Some(s) = s else { continue };
            row[k] = 1.0 / s;
            acc.push_row(&row, -params[k] / s);
            row[k] = 0.0;
        }
    }

    /// Σ_k (π_k/λ_k)², the prior's part of Φ.
    pub fn penalty(&self, params: &[f64]) -> f64 {
        self.std
            .iter()
            .zip(params)
            .filter_map(|(s, p)| s.map(|s| (p / s).powi(2)))
            .sum()
    }
}
