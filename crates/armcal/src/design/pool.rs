//! Designs over a finite pool of candidate poses: the D-optimal approximate design by
//! the multiplicative algorithm, its Kiefer–Wolfowitz certificate, and an exact
//! m-point selection by Fedorov exchange with rank-k updates.
//!
//! Candidate c has the scaled, whitened information A_c = F_cᵀF_c (F_c is k × p). An
//! approximate design is a weight vector w on the pool (w ≥ 0, Σw = 1) with
//! M(w) = Σ_c w_c·A_c. Its variance function d(c, w) = tr(M(w)⁻¹·A_c) = ‖L⁻¹F_cᵀ‖²_F
//! (M = L·Lᵀ) satisfies Σ_c w_c·d(c, w) = p, and by the Kiefer–Wolfowitz equivalence
//! theorem w is D-optimal iff max_c d(c, w) = p. For any w, the D-optimal M* obeys
//!
//! (det M(w) / det M*)^{1/p} ≥ p / max_c d(c, w)
//!
//! (the bound of Atwood / Kiefer), so det M* ≤ det M(w)·(max_c d/p)^p: a certificate
//! that holds exactly over the finite pool. The multiplicative algorithm
//! w_c ← w_c·d(c, w)/p (Titterington; Silvey, Titterington and Torsney) increases
//! det M(w) monotonically and is stopped when max_c d ≤ p·(1 + tolerance).
//!
//! An exact design of m poses X (repeats allowed) has M_X = Σ_{x∈X} A_x; its D-efficiency
//! against the approximate optimum is (det(M_X/m)/det M*)^{1/p}, and since an exact
//! design is an approximate one, the optimum exact design's efficiency is at most 1.

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;

use crate::design::options::{CancelFlag, DesignHooks, ProgressHook};
use crate::error::{OptionsError, Result};
use crate::linalg::log_det_spd;

/// Options of the pool designs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoolOptions {
    /// Most multiplicative-algorithm iterations.
    pub max_iterations: usize,
    /// Stop when max_c d(c, w) ≤ p·(1 + tolerance) (the certified efficiency is then
    /// at least 1/(1 + tolerance)).
    pub tolerance: f64,
    /// Random starts of the exact exchange (the first starts from the approximate
    /// design's heaviest candidates).
    pub starts: usize,
    /// Most exchange sweeps per start.
    pub sweeps: usize,
    /// Seed of the random starts.
    pub seed: u64,
}

impl Default for PoolOptions {
    fn default() -> Self {
        PoolOptions {
            max_iterations: 10_000,
            tolerance: 1e-3,
            starts: 4,
            sweeps: 20,
            seed: 2011,
        }
    }
}

impl PoolOptions {
    /// At least one iteration, start and sweep; a tolerance in (0, 1).
    pub fn validate(&self) -> std::result::Result<(), OptionsError> {
        OptionsError::at_least_one("max_iterations", self.max_iterations)?;
        OptionsError::at_least_one("starts", self.starts)?;
        OptionsError::at_least_one("sweeps", self.sweeps)?;
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Err(OptionsError::OutOfRange {
                name: "tolerance",
                value: self.tolerance,
                requirement: "in (0, 1)",
            });
        }
        Ok(())
    }
}

/// The approximate design over a pool and its certificate.
#[derive(Debug, Clone, PartialEq)]
pub struct ApproximateDesign {
    /// w_c, summing to 1.
    pub weights: Vec<f64>,
    /// log det M(w).
    pub log_det: f64,
    /// max_c d(c, w); p at the optimum.
    pub max_variance: f64,
    /// The certified lower bound p / max_c d(c, w) on (det M(w)/det M*)^{1/p}.
    pub efficiency: f64,
    /// Iterations run.
    pub iterations: usize,
}

impl ApproximateDesign {
    /// An upper bound on log det M* (module docs): log det M(w) + p·log(max d / p).
    pub fn log_det_bound(&self, p: usize) -> f64 {
        self.log_det + p as f64 * (self.max_variance / p as f64).ln()
    }
}

/// The factors F_c stacked as columns: Fᵀ = [F_1ᵀ … F_Nᵀ] (p × N·k).
fn stacked(factors: &[DMatrix<f64>]) -> DMatrix<f64> {
    let p = factors.first().map_or(0, |f| f.ncols());
    let k: usize = factors.iter().map(|f| f.nrows()).sum();
    let mut out = DMatrix::zeros(p, k);
    let mut c = 0;
    for f in factors {
        out.columns_mut(c, f.nrows()).copy_from(&f.transpose());
        c += f.nrows();
    }
    out
}

/// The D-optimal approximate design over the pool by the multiplicative algorithm
/// (module docs), from uniform weights. Each iteration is two matrix–vector products
/// with the stacked information matrices (row c of 𝔸 is vec A_c): vec M = 𝔸ᵀw and
/// d = 𝔸·vec M⁻¹, since tr(M⁻¹A_c) = ⟨M⁻¹, A_c⟩. `None` when the pool does not identify
/// every parameter (M of the uniform design is singular).
pub fn approximate_design(factors: &[DMatrix<f64>], options: &PoolOptions) -> Result<Option<ApproximateDesign>> {
    approximate_design_with(factors, options, &DesignHooks::default())
}

/// [`approximate_design`], stopped with [`crate::Error::Cancelled`] once the hooks'
/// cancel flag is set (checked every iteration), and telling their progress the
/// fraction of the way from the first iteration's gap g₀ = max_c d/p − 1 to the
/// tolerance, on a log scale: ln(g₀/g)/ln(g₀/tolerance) (the largest so far).
pub fn approximate_design_with(
    factors: &[DMatrix<f64>],
    options: &PoolOptions,
    hooks: &DesignHooks,
) -> Result<Option<ApproximateDesign>> {
    let cancel = CancelFlag(hooks.cancel);
    let progress = ProgressHook(hooks.progress);
    let mut first_gap: Option<f64> = None;
    options.validate()?;
    let n = factors.len();
    let Some(p) = factors.first().map(|f| f.ncols()) else {
        return Ok(None);
    };
    let pf = p as f64;
    let mut stack = DMatrix::zeros(n, p * p);
    for (c, f) in factors.iter().enumerate() {
        let a = f.transpose() * f;
        stack
            .row_mut(c)
            .copy_from(&nalgebra::RowDVector::from_row_slice(a.as_slice()));
    }
    let mut w = DVector::from_element(n, 1.0 / n as f64);
    let mut iterations = 0;
    loop {
        if cancel.is_set() {
            return Err(crate::Error::Cancelled);
        }
        let m = DMatrix::from_column_slice(p, p, stack.tr_mul(&w).as_slice());
        let Some(chol) = m.clone().cholesky() else {
            return Ok(None);
        };
        let inv = chol.inverse();
        let d = &stack * DVector::from_column_slice(inv.as_slice());
        let max_d = d.max();
        iterations += 1;
        let gap = (max_d / pf - 1.0).max(options.tolerance);
        let g0 = *first_gap.get_or_insert(gap.max(options.tolerance * 1.0001));
        progress.report(
            ((g0 / gap).ln() / (g0 / options.tolerance).ln()).max(iterations as f64 / options.max_iterations as f64),
        );
        if max_d <= pf * (1.0 + options.tolerance) || iterations >= options.max_iterations {
            let log_det = log_det_spd(&m).unwrap_or(f64::NEG_INFINITY);
            return Ok(Some(ApproximateDesign {
                weights: w.iter().copied().collect(),
                log_det,
                max_variance: max_d,
                efficiency: pf / max_d,
                iterations,
            }));
        }
        w.component_mul_assign(&d);
        w /= w.sum();
    }
}

/// An exact selection from the pool.
#[derive(Debug, Clone, PartialEq)]
pub struct PoolSelection {
    /// The selected candidates' indices (repeats allowed), m of them.
    pub chosen: Vec<usize>,
    /// log det M_X, M_X = Σ A_x.
    pub log_det: f64,
}

/// U = L⁻¹·Fᵀ for M = L·Lᵀ (p × N·k), and each candidate's block G_c = U_cᵀU_c.
fn whitened(
    total: &DMatrix<f64>,
    ft: &DMatrix<f64>,
    rows: &[usize],
    offsets: &[usize],
) -> Option<(DMatrix<f64>, Vec<DMatrix<f64>>)> {
    let l = total.clone().cholesky()?.unpack();
    let u = l.solve_lower_triangular(ft)?;
    let g = rows
        .iter()
        .zip(offsets)
        .map(|(&k, &o)| {
            let uc = u.columns(o, k);
            uc.transpose() * uc
        })
        .collect();
    Some((u, g))
}

/// One start of the Fedorov exchange: for each selected pose x in turn, the candidate c
/// that maximises det(M − A_x + A_c)/det M = det[I + G_c, U_cᵀU_x; −U_xᵀU_c, I − G_x]
/// (the determinant lemma for the rank-2k change, with U = L⁻¹Fᵀ and G_c = U_cᵀU_c of
/// the current M = L·Lᵀ), evaluated as det(I − G_x)·det(I + G_c + Bᵀ(I − G_x)⁻¹B)
/// with B = U_xᵀU_c: O(k·p·N) per pose for the cross products, and U is
/// recomputed only after an accepted exchange; until a sweep changes nothing.
fn fedorov(
    factors: &[DMatrix<f64>],
    ft: &DMatrix<f64>,
    rows: &[usize],
    mut chosen: Vec<usize>,
    sweeps: usize,
) -> Option<PoolSelection> {
    let p = ft.nrows();
    let gram = |c: usize| factors[c].transpose() * &factors[c];
    let mut total = chosen.iter().fold(DMatrix::zeros(p, p), |a, &c| a + gram(c));
    let offsets: Vec<usize> = rows
        .iter()
        .scan(0, |acc, &k| {
            let o = *acc;
            *acc += k;
            Some(o)
        })
        .collect();
    let mut current = whitened(&total, ft, rows, &offsets);
    for _ in 0..sweeps {
        let mut changed = false;
        for i in 0..chosen.len() {
            // A singular start cannot be scored: the start fails.
            let Some((u, g)) = &current else {
                break;
            };
            let x = chosen[i];
            let ux = u.columns(offsets[x], rows[x]);
            let cross = ux.transpose() * u; // k_x × N·k: U_xᵀU_c for every c
            let kx = rows[x];
            // det[I + G_c, U_cᵀU_x; −U_xᵀU_c, I − G_x] = det(I − G_x)·det(I + G_c + Bᵀ·H·B),
            // B = U_xᵀU_c and H = (I − G_x)⁻¹ (a Schur complement; I − G_x is positive
            // definite while M − A_x is).
            let Some(h_chol) = (DMatrix::identity(kx, kx) - &g[x]).cholesky() else {
                continue;
            };
            let det_rest: f64 = h_chol.l_dirty().diagonal().iter().map(|v| v * v).product();
            // H·B for all candidates at once.
            let hb = h_chol.solve(&cross);
            let ratio = |c: usize| {
                let kc = rows[c];
                let b = cross.columns(offsets[c], kc);
                let s = DMatrix::identity(kc, kc) + &g[c] + b.transpose() * hb.columns(offsets[c], kc);
                match s.cholesky() {
                    Some(ch) => det_rest * ch.l_dirty().diagonal().iter().map(|v| v * v).product::<f64>(),
                    None => 0.0,
                }
            };
            let (best, value) =
                (0..factors.len())
                    .map(|c| (c, ratio(c)))
                    .fold((x, 1.0), |a, b| if b.1 > a.1 * (1.0 + 1e-10) { b } else { a });
            if best != x && value > 1.0 + 1e-10 {
                chosen[i] = best;
                total = &total - gram(x) + gram(best);
                current = whitened(&total, ft, rows, &offsets);
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    let log_det = log_det_spd(&total)?;
    Some(PoolSelection { chosen, log_det })
}

/// The exact D-optimal selection of m poses from the pool (module docs): the first
/// start rounds the approximate design (the m heaviest candidates, each repeated by
/// its share), the others start from random subsets; the best log det is kept (the
/// earliest start on ties, whatever the thread count).
pub fn select_from_pool(
    factors: &[DMatrix<f64>],
    m: usize,
    approximate: Option<&ApproximateDesign>,
    options: &PoolOptions,
) -> Result<Option<PoolSelection>> {
    options.validate()?;
    let n = factors.len();
    if n == 0 || m == 0 {
        return Ok(None);
    }
    let ft = stacked(factors);
    let rows: Vec<usize> = factors.iter().map(|f| f.nrows()).collect();
    let rounded = approximate.map(|a| {
        // Rounding: round(m·w_c) copies of each candidate, heaviest first, trimmed or
        // topped up (by weight) to m.
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a_, &b| a.weights[b].total_cmp(&a.weights[a_]));
        let mut chosen = vec![];
        for &c in &order {
            let copies = (a.weights[c] * m as f64).round() as usize;
            chosen.extend(std::iter::repeat_n(c, copies));
        }
        chosen.truncate(m);
        let mut k = 0;
        while chosen.len() < m {
            chosen.push(order[k % n]);
            k += 1;
        }
        chosen
    });
    let results: Vec<Option<(f64, PoolSelection)>> = (0..options.starts)
        .into_par_iter()
        .map(|s| {
            let start = match (&rounded, s) {
                (Some(r), 0) => r.clone(),
                _ => {
                    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(options.seed);
                    rng.set_stream(9000 + s as u64);
                    (0..m).map(|_| rng.random_range(0..n)).collect()
                }
            };
            fedorov(factors, &ft, &rows, start, options.sweeps).map(|sel| (sel.log_det, sel))
        })
        .collect();
    Ok(crate::design::exchange::best_start(results).map(|(_, s)| s))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pool(n: usize, p: usize, k: usize, seed: u64) -> Vec<DMatrix<f64>> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| DMatrix::from_fn(k, p, |_, _| rng.random_range(-1.0f64..1.0)))
            .collect()
    }

    /// On the pool {e_1, …, e_p} (one unit row each) the D-optimal approximate design is
    /// uniform, with d(c) = p exactly.
    #[test]
    fn unit_pool_has_the_uniform_optimum() {
        let p = 5;
        let factors: Vec<DMatrix<f64>> = (0..p)
            .map(|i| DMatrix::from_fn(1, p, |_, j| if i == j { 1.0 } else { 0.0 }))
            .collect();
        let a = approximate_design(&factors, &PoolOptions::default()).unwrap().unwrap();
        assert!(a.weights.iter().all(|w| (w - 0.2).abs() < 1e-12));
        assert!((a.max_variance - p as f64).abs() < 1e-9);
    }

    /// The certificate is sound: no exact design of any start, nor random designs,
    /// beats the bound det(M_X/m) ≤ det M* ≤ det M(w)·(max d/p)^p; and the identity
    /// Σ w_c d(c, w) = p holds.
    #[test]
    fn certificate_bounds_every_design() {
        let (p, k, n, m) = (8, 3, 60, 12);
        let factors = pool(n, p, k, 5);
        let opts = PoolOptions::default();
        let a = approximate_design(&factors, &opts).unwrap().unwrap();
        let bound = a.log_det_bound(p);
        assert!(a.efficiency >= 1.0 / (1.0 + opts.tolerance) - 1e-12);
        let sel = select_from_pool(&factors, m, Some(&a), &opts).unwrap().unwrap();
        let normalised = |ld: f64| ld - p as f64 * (m as f64).ln();
        assert!(
            normalised(sel.log_det) <= bound + 1e-9,
            "{} > {bound}",
            normalised(sel.log_det)
        );
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for _ in 0..200 {
            let pick: Vec<usize> = (0..m).map(|_| rng.random_range(0..n)).collect();
            let mx = pick.iter().fold(DMatrix::zeros(p, p), |acc, &c| {
                acc + factors[c].transpose() * &factors[c]
            });
            let ld = log_det_spd(&mx).unwrap_or(f64::NEG_INFINITY);
            assert!(normalised(ld) <= bound + 1e-9);
            // The exchange beats random selections.
            assert!(ld <= sel.log_det + 1e-9);
        }
        let m_w = factors
            .iter()
            .zip(&a.weights)
            .fold(DMatrix::zeros(p, p), |acc, (f, w)| acc + f.transpose() * f * *w);
        let inv = m_w.cholesky().unwrap().inverse();
        let d: Vec<f64> = factors.iter().map(|f| (f * &inv * f.transpose()).trace()).collect();
        assert!((d.iter().copied().fold(0.0, f64::max) - a.max_variance).abs() < 1e-9);
        let total: f64 = d.iter().zip(&a.weights).map(|(d, w)| d * w).sum();
        assert!((total - p as f64).abs() < 1e-9);
    }
}
