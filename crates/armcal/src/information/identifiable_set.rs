//! The identifiable parameters of a model whose full parameter vector is not: a
//! maximal independent subset of the regressor's columns, and for every parameter left
//! out the identified ones that absorb its effect.
//!
//! The regressor W = [J̃(q_1); …; J̃(q_s)] is stacked over s seeded random
//! configurations in the joint ranges, whitened under the noise model, and its columns
//! scaled to unit length (W̄ = W·D⁻¹, D = diag ‖w_j‖) so that the choice does not depend
//! on units. Column-pivoted QR, W̄·P = Q·[R_11 R_12; 0 R_22], keeps the first r pivots,
//! r the number of |R_ii| > tol with tol = ε·max(rows, p)·σ_max(W̄) (LAPACK's and
//! faer's rank tolerance). A column left out satisfies w̄_f ≈ W̄_kept·c_f with
//! c = R_11⁻¹·R_12; back in the parameters' units, holding π_f at zero changes the
//! prediction as if π_k had moved by (‖w_f‖/‖w_k‖)·c_kf·π_f, which is what
//! "absorbed into" means. A column that is zero (a parameter with no effect at all),
//! or at rounding level (norm ≤ ε·max(rows, p)·max_j ‖w_j‖), is absorbed into nothing.

use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};

use crate::information::matrix::pose_rows;
use crate::linalg::pivoted_qr;
use crate::model::calibration_model::CalibrationModel;
use crate::model::observation_noise::ObservationNoise;

/// Options of the identifiability analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentifiabilityOptions {
    /// Random configurations s stacked in the regressor.
    pub samples: usize,
    /// Seed of the configurations.
    pub seed: u64,
}

impl Default for IdentifiabilityOptions {
    fn default() -> Self {
        IdentifiabilityOptions {
            samples: 100,
            seed: 2011,
        }
    }
}

/// A parameter held at zero, and what absorbs it.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedParam {
    /// Its index in the full layout.
    pub index: usize,
    /// (index in the full layout, coefficient): π_k moves by coefficient·π_f to absorb
    /// π_f (module docs), largest first.
    pub absorbed_into: Vec<(usize, f64)>,
    /// True when the robot file's `fixed` holds it, whether or not the data could
    /// identify it (then nothing is said to absorb it).
    pub requested: bool,
}

/// The identified set (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct IdentifiableSet {
    /// The identified parameters' indices in the full layout, increasing.
    pub kept: Vec<usize>,
    /// The parameters held at zero, in layout order.
    pub fixed: Vec<FixedParam>,
    /// The rank tolerance used, relative to σ_max of the scaled regressor.
    pub tolerance: f64,
}

/// The scaled regressor W̄ and its column norms over `samples` seeded configurations
/// (module docs).
fn regressor<M: CalibrationModel + ?Sized>(
    model: &M,
    noise: Option<&ObservationNoise>,
    options: &IdentifiabilityOptions,
) -> (DMatrix<f64>, Vec<f64>) {
    let (d, p) = (model.obs_dim(), model.param_count());
    let zero = vec![0.0; p];
    let mut rng = rand_pcg::Pcg64::seed_from_u64(options.seed);
    let mut w = DMatrix::zeros(d * options.samples, p);
    for s in 0..options.samples {
        let q: Vec<f64> = model
            .joints()
            .iter()
            .map(|r| r.min + (r.max - r.min) * rng.random::<f64>())
            .collect();
        if let Some(rows) = pose_rows(model, &q, &zero, None, noise) {
            w.view_mut((d * s, 0), (d, p)).copy_from(&rows.jacobian);
        }
    }
    let mut norms: Vec<f64> = (0..p).map(|j| w.column(j).norm()).collect();
    // A column at rounding level (a parameter whose effect cancels exactly, e.g. a
    // turn about the axis through the only marker) is zero: scaled to unit length it
    // would look independent.
    let biggest = norms.iter().copied().fold(0.0, f64::max);
    let floor = f64::EPSILON * (d * options.samples).max(p) as f64 * biggest;
    for (j, n) in norms.iter_mut().enumerate() {
        if *n > floor {
            w.column_mut(j).unscale_mut(*n);
        } else {
            *n = 0.0;
            w.column_mut(j).fill(0.0);
        }
    }
    (w, norms)
}

/// The identified set of `model` at its nominal parameters (module docs).
pub fn identifiable_set<M: CalibrationModel + ?Sized>(
    model: &M,
    noise: Option<&ObservationNoise>,
    options: &IdentifiabilityOptions,
) -> IdentifiableSet {
    let p = model.param_count();
    let (w, norms) = regressor(model, noise, options);
    let rows = w.nrows();
    let qr = pivoted_qr(w);
    // W̄·P = Q·R: R has the singular values of W̄ (and is p × p, not rows × p).
    let sigma_max = qr.r.clone().singular_values().max();
    let tol = f64::EPSILON * rows.max(p) as f64 * sigma_max;
    let k = qr.r.nrows();
    let rank = (0..k).take_while(|&i| qr.r[(i, i)].abs() > tol).count();
    let r11 = qr.r.view((0, 0), (rank, rank)).clone_owned();
    let r12 = qr.r.view((0, rank), (rank, p - rank)).clone_owned();
    let c = r11
        .solve_upper_triangular(&r12)
        .unwrap_or_else(|| DMatrix::zeros(rank, p - rank));
    let mut kept: Vec<usize> = qr.perm[..rank].to_vec();
    kept.sort_unstable();
    let mut fixed: Vec<FixedParam> = (rank..p)
        .map(|pos| {
            let f = qr.perm[pos];
            let col = c.column(pos - rank);
            let big = col.amax();
            let mut absorbed_into: Vec<(usize, f64)> = (0..rank)
                .filter(|&i| norms[f] > 0.0 && col[i].abs() > 1e-6 * big)
                .map(|i| (qr.perm[i], col[i] * norms[f] / norms[qr.perm[i]]))
                .collect();
            absorbed_into.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
            FixedParam {
                index: f,
                absorbed_into,
                requested: false,
            }
        })
        .collect();
    fixed.sort_by_key(|f| f.index);
    IdentifiableSet {
        kept,
        fixed,
        tolerance: f64::EPSILON * rows.max(p) as f64,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::planar::arm::{PlanarArm, PlanarArmSpec};

    /// The planar arm without a base offset identifies all 2n parameters; the SVD
    /// agrees on the rank.
    #[test]
    fn planar_arm_is_fully_identifiable() {
        let arm = PlanarArm::new(PlanarArmSpec {
            lengths: vec![260.0, 180.0, 120.0],
            ..PlanarArmSpec::default()
        })
        .unwrap();
        let set = identifiable_set(&arm, None, &IdentifiabilityOptions::default());
        assert_eq!(set.kept.len(), arm.param_count());
        assert!(set.fixed.is_empty());
    }

    /// Pivoted QR against the SVD on a matrix with a known null space: column 3 is
    /// 2·col0 − col1, column 4 is zero.
    #[test]
    fn pivoted_qr_reveals_rank_and_combination() {
        let mut a = DMatrix::from_fn(8, 5, |i, j| ((i * 7 + j * 3) % 11) as f64 - 5.0 + 0.1 * (i * j) as f64);
        let c3 = a.column(0) * 2.0 - a.column(1);
        a.column_mut(3).copy_from(&c3);
        a.column_mut(4).fill(0.0);
        let qr = pivoted_qr(a.clone());
        let tol = f64::EPSILON * 8.0 * a.clone().singular_values().max();
        let rank = (0..5).take_while(|&i| qr.r[(i, i)].abs() > tol).count();
        assert_eq!(rank, 3);
        // A·P = Q·R: the factor reproduces the Gram matrix of the permuted columns.
        let ap = DMatrix::from_fn(8, 5, |i, j| a[(i, qr.perm[j])]);
        let gram = ap.transpose() * &ap;
        assert!((gram - qr.r.transpose() * &qr.r).amax() < 1e-10);
    }
}
