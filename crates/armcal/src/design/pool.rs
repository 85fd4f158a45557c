//! Designs over a finite pool of candidate poses: the D-optimal approximate design by
//! a randomized exchange of weights, its Kiefer–Wolfowitz certificate, and an exact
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
//! that holds exactly over the finite pool. The randomized exchange (REX, Harman,
//! Filová and Richtárik 2020; docs/theory.md §7) moves weight between pairs of
//! candidates by the optimal step of each pair, so that det M(w) never decreases, and
//! is stopped when max_c d ≤ p·(1 + tolerance).
//!
//! An exact design of m poses X (repeats allowed) has M_X = Σ_{x∈X} A_x; its D-efficiency
//! against the approximate optimum is (det(M_X/m)/det M*)^{1/p}, and since an exact
//! design is an approximate one, the optimum exact design's efficiency is at most 1.

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;

use crate::design::options::{CancelFlag, DesignHooks, ProgressHook};
use crate::error::{OptionsError, Result};
use crate::linalg::{log_det_spd, small_log_det_spd, solve_lower_transposed_in_place};

/// Options of the pool designs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoolOptions {
    /// Most iterations of the approximate design (each computes every candidate's
    /// variance, then exchanges weight between pairs).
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

/// The D-optimal approximate design over the pool by the randomized exchange algorithm
/// (module docs), from uniform weights. `None` when the pool does not identify every
/// parameter (M of the uniform design is singular).
pub fn approximate_design(factors: &[DMatrix<f64>], options: &PoolOptions) -> Result<Option<ApproximateDesign>> {
    approximate_design_with(factors, options, &DesignHooks::default())
}

/// Seed of the exchange's random pair order: the design depends on the pool alone.
const EXCHANGE_SEED: u64 = 0x5245_5845;

/// The largest weight that may move from candidate u to v (negative: from v to u),
/// α ∈ [−w_v, w_u], maximising log det(M + α·(A_v − A_u)) (module docs): with
/// G = [F_v; F_u], S = diag(I, −I) and H = G·M⁻¹·Gᵀ, that is Σ_i log(1 + α·μ_i) over the
/// eigenvalues μ of H^{1/2}·S·H^{1/2} (those of S·H), concave in α; its derivative
/// Σ μ_i/(1 + α·μ_i) is found zero by bisection. `None` when nothing should move.
fn best_step(h: &DMatrix<f64>, kv: usize, wu: f64, wv: f64) -> Option<f64> {
    // S·H = S·CᵀC has the eigenvalues of C·S·Cᵀ for H = CᵀC (Cholesky, C = Lᵀ); a
    // singular H takes its square root from its eigenvectors instead.
    let signed = |mut c: DMatrix<f64>| {
        let mut b = c.clone();
        for mut col in b.column_iter_mut().skip(kv) {
            col.neg_mut();
        }
        c = &b * c.transpose();
        c.symmetric_eigen().eigenvalues
    };
    let mu = match h.clone().cholesky() {
        Some(ch) => signed(ch.unpack().transpose()),
        None => {
            let eig = h.clone().symmetric_eigen();
            let root = DMatrix::from_diagonal(&eig.eigenvalues.map(|l| l.max(0.0).sqrt()));
            signed(&eig.eigenvectors * root * eig.eigenvectors.transpose())
        }
    };
    let slope = |a: f64| -> f64 {
        mu.iter()
            .map(|&m| {
                let g = 1.0 + a * m;
                if g <= 0.0 {
                    if m > 0.0 {
                        f64::INFINITY
                    } else {
                        f64::NEG_INFINITY
                    }
                } else {
                    m / g
                }
            })
            .sum()
    };
    let (mut lo, mut hi) = (-wv, wu);
    if slope(0.0).abs() < 1e-14 {
        return None;
    }
    if slope(hi) >= 0.0 {
        return Some(hi);
    }
    if slope(lo) <= 0.0 {
        return Some(lo);
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if slope(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * (wu + wv) {
            break;
        }
    }
    Some(0.5 * (lo + hi))
}

/// [`approximate_design`], stopped with [`crate::Error::Cancelled`] once the hooks'
/// cancel flag is set (checked every iteration), and telling their progress the
/// fraction of the way from the first iteration's gap g₀ = max_c d/p − 1 to the
/// tolerance, on a log scale: ln(g₀/g)/ln(g₀/tolerance) (the largest so far).
///
/// Each iteration (Harman, Filová and Richtárik's randomized exchange, REX, for
/// candidates of several rows) computes the variance function d(c, w) of every
/// candidate, stops when max_c d ≤ p·(1 + tolerance), and otherwise exchanges weight
/// between pairs: first the support's least variance with the pool's largest, then the
/// support in a random order against the support and the 4·p candidates of largest
/// variance, each pair by its optimal step (`best_step`; docs/theory.md §7), with M⁻¹ updated by the
/// Woodbury identity and recomputed from M at the next iteration. log det M(w) never
/// decreases, and weights leave the support exactly. Candidates that Harman and
/// Pronzato's bound rules out are set aside; the stop is checked over every candidate,
/// so the certificate holds over the whole pool. An iteration after which log det did
/// not rise takes a step of the multiplicative algorithm w_c ← w_c·d(c)/p instead, which
/// always raises it (Titterington), so the exchange cannot stall short of the tolerance.
pub fn approximate_design_with(
    factors: &[DMatrix<f64>],
    options: &PoolOptions,
    hooks: &DesignHooks,
) -> Result<Option<ApproximateDesign>> {
    approximate_design_from(factors, None, options, hooks)
}

/// [`approximate_design_with`] from the weights `start` (one per factor, ≥ 0, not all
/// zero; normalized here) instead of uniform ones: a design over a pool continued over
/// the pool and more candidates (the new ones at weight 0). It returns at the first
/// iteration when `start` already meets the tolerance over every candidate, checked
/// without building the iteration's stack (`optimal_at`). A `start`
/// of the wrong length, or without a positive weight, starts from uniform weights.
pub fn approximate_design_from(
    factors: &[DMatrix<f64>],
    start: Option<&[f64]>,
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
    let tolerated = pf * (1.0 + options.tolerance);
    if let Some(w) = start.and_then(|s| normalized(s, n)) {
        if let Some(done) = optimal_at(factors, w, tolerated) {
            return Ok(Some(done));
        }
    }
    let mut stack = DMatrix::zeros(n, p * p);
    for (c, f) in factors.iter().enumerate() {
        let a = f.transpose() * f;
        stack
            .row_mut(c)
            .copy_from(&nalgebra::RowDVector::from_row_slice(a.as_slice()));
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(EXCHANGE_SEED);
    let mut w = start
        .and_then(|s| normalized(s, n))
        .map_or_else(|| DVector::from_element(n, 1.0 / n as f64), DVector::from_vec);
    let mut iterations = 0;
    // Candidates still considered, and whether the screening below may remove more.
    let mut active = vec![true; n];
    let mut screening = true;
    let mut last_log_det = f64::NEG_INFINITY;
    loop {
        if cancel.is_set() {
            return Err(crate::Error::Cancelled);
        }
        let mut m = DMatrix::from_column_slice(p, p, stack.tr_mul(&w).as_slice());
        let Some(chol) = m.clone().cholesky() else {
            return Ok(None);
        };
        let mut inv = chol.inverse();
        let d = &stack * DVector::from_column_slice(inv.as_slice());
        let max_d = d.max();
        let max_active = (0..n).filter(|&c| active[c]).map(|c| d[c]).fold(0.0, f64::max);
        iterations += 1;
        let gap = (max_active / pf - 1.0).max(options.tolerance);
        let g0 = *first_gap.get_or_insert(gap.max(options.tolerance * 1.0001));
        progress.report(
            ((g0 / gap).ln() / (g0 / options.tolerance).ln()).max(iterations as f64 / options.max_iterations as f64),
        );
        if max_d <= tolerated || iterations >= options.max_iterations {
            let log_det = log_det_spd(&m).unwrap_or(f64::NEG_INFINITY);
            return Ok(Some(ApproximateDesign {
                weights: w.iter().copied().collect(),
                log_det,
                max_variance: max_d,
                efficiency: pf / max_d,
                iterations,
            }));
        }
        // An iteration whose exchanges did not raise log det (every pair refused, on a
        // degenerate pool) is followed by a step of the multiplicative algorithm, which
        // always does: the exchange never stalls short of the tolerance.
        let log_det: f64 = chol.l_dirty().diagonal().iter().map(|v| 2.0 * v.ln()).sum();
        let stalled = log_det <= last_log_det + 1e-13 * last_log_det.abs().max(1.0);
        last_log_det = log_det;
        if stalled {
            w.component_mul_assign(&d);
            w /= w.sum();
            continue;
        }
        if max_active <= tolerated {
            // A screened-out candidate's variance exceeds the tolerance: every
            // candidate is considered again, and none is screened any more.
            active.iter_mut().for_each(|a| *a = true);
            screening = false;
        } else if screening {
            // Harman and Pronzato's screening: with ε = max d/p − 1, a candidate of
            // d(c) < p·(1 + ε/2 − √(ε·(4 + ε − 4/p))/2) carries no weight in any
            // D-optimal design (proved for one row per candidate; for several rows the
            // check over every candidate above keeps the certificate exact).
            let eps = max_active / pf - 1.0;
            let below = pf * (1.0 + eps / 2.0 - (eps * (4.0 + eps - 4.0 / pf)).max(0.0).sqrt() / 2.0);
            let mut removed = false;
            for c in 0..n {
                if active[c] && d[c] < below {
                    active[c] = false;
                    removed |= w[c] > 0.0;
                    w[c] = 0.0;
                }
            }
            if removed {
                w /= w.sum();
                m = DMatrix::from_column_slice(p, p, stack.tr_mul(&w).as_slice());
                match m.clone().cholesky() {
                    Some(c) => inv = c.inverse(),
                    None => {
                        // Cannot happen for the D-optimal bound; undo rather than fail.
                        active.iter_mut().for_each(|a| *a = true);
                        screening = false;
                        w = DVector::from_element(n, 1.0 / n as f64);
                        continue;
                    }
                }
            }
        }
        // The pairs of this iteration.
        let support: Vec<usize> = (0..n).filter(|&c| w[c] > 0.0).collect();
        let mut by_variance: Vec<usize> = (0..n).filter(|&c| active[c]).collect();
        let greedy = (4 * p).min(by_variance.len());
        if greedy > 0 {
            by_variance.select_nth_unstable_by(greedy - 1, |a, b| d[*b].total_cmp(&d[*a]));
        }
        let mut partners: Vec<usize> = by_variance[..greedy].to_vec();
        partners.extend(support.iter().copied());
        partners.sort_unstable();
        partners.dedup();
        let least = support.iter().copied().min_by(|a, b| d[*a].total_cmp(&d[*b]));
        let most = partners.iter().copied().max_by(|a, b| d[*a].total_cmp(&d[*b]));
        let mut us = support.clone();
        let mut vs = partners;
        shuffle(&mut us, &mut rng);
        shuffle(&mut vs, &mut rng);
        let rounds = us.len().max(vs.len());
        let pairs = least
            .zip(most)
            .into_iter()
            .chain((0..rounds).map(|l| (us[l % us.len()], vs[l % vs.len()])));
        // Buffers of one pair's Gᵀ (p × 2k), P = M⁻¹Gᵀ and H = G·P, reused.
        let mut gt = DMatrix::zeros(p, 0);
        let mut pm = DMatrix::zeros(p, 0);
        let mut h = DMatrix::zeros(0, 0);
        for (u, v) in pairs {
            if u == v || (w[u] <= 0.0 && w[v] <= 0.0) {
                continue;
            }
            let (fu, fv) = (&factors[u], &factors[v]);
            let (ku, kv) = (fu.nrows(), fv.nrows());
            if gt.ncols() != kv + ku {
                gt = DMatrix::zeros(p, kv + ku);
                pm = DMatrix::zeros(p, kv + ku);
                h = DMatrix::zeros(kv + ku, kv + ku);
            }
            gt.columns_mut(0, kv).tr_copy_from(fv);
            gt.columns_mut(kv, ku).tr_copy_from(fu);
            inv.mul_to(&gt, &mut pm);
            gt.tr_mul_to(&pm, &mut h);
            let Some(alpha) = best_step(&h, kv, w[u], w[v]) else {
                continue;
            };
            if alpha == 0.0 {
                continue;
            }
            // (M + Gᵀ·αS·G)⁻¹ = M⁻¹ − P·(S/α + H)⁻¹·Pᵀ with P = M⁻¹Gᵀ.
            let mut inner = h.clone();
            for i in 0..kv + ku {
                inner[(i, i)] += if i < kv { 1.0 } else { -1.0 } / alpha;
            }
            let Some(solved) = inner.lu().solve(&pm.transpose()) else {
                continue;
            };
            if !solved.iter().all(|x| x.is_finite()) {
                continue;
            }
            inv.gemm(-1.0, &pm, &solved, 1.0);
            w[u] -= alpha;
            w[v] += alpha;
            // A weight moved whole leaves the support exactly.
            if w[u] < 1e-15 {
                w[u] = 0.0;
            }
            if w[v] < 1e-15 {
                w[v] = 0.0;
            }
        }
        let total = w.sum();
        w /= total;
    }
}

/// `start` divided by its sum, when it has `n` finite weights ≥ 0 and a positive sum.
fn normalized(start: &[f64], n: usize) -> Option<Vec<f64>> {
    if start.len() != n || !start.iter().all(|&v| v >= 0.0 && v.is_finite()) {
        return None;
    }
    let total: f64 = start.iter().sum();
    (total > 0.0).then(|| start.iter().map(|&v| v / total).collect())
}

/// The design of weights `w` when it is already optimal to the tolerance, max_c d(c, w)
/// ≤ `tolerated` (the stop of [`approximate_design_from`], found without its p² × N
/// stack of the candidates' A_c): M = Σ_{w_c > 0} w_c·F_cᵀF_c over the support (one
/// product of the rows √w_c·F_c), M = L·Lᵀ, and d(c, w) = tr(M⁻¹F_cᵀF_c) = ‖L⁻¹F_cᵀ‖²_F
/// from one triangular solve with every candidate's rows (p² flops a row, 8·p·N·k bytes
/// rather than 8·p²·N). `None` when M is singular or some candidate's variance exceeds
/// the tolerance.
fn optimal_at(factors: &[DMatrix<f64>], w: Vec<f64>, tolerated: f64) -> Option<ApproximateDesign> {
    let p = factors.first()?.ncols();
    let support: Vec<usize> = (0..factors.len()).filter(|&c| w[c] > 0.0).collect();
    let rows: usize = support.iter().map(|&c| factors[c].nrows()).sum();
    let mut weighted = DMatrix::zeros(rows, p);
    let mut r = 0;
    for &c in &support {
        let f = &factors[c];
        weighted.rows_mut(r, f.nrows()).copy_from(&(f * w[c].sqrt()));
        r += f.nrows();
    }
    let l = weighted.tr_mul(&weighted).cholesky()?.unpack();
    let mut ut = stacked(factors).transpose();
    if !solve_lower_transposed_in_place(&l, &mut ut) {
        return None;
    }
    let u = ut.transpose();
    let mut max_d = 0.0f64;
    let mut col = 0;
    for f in factors {
        let d: f64 = u.columns(col, f.nrows()).iter().map(|v| v * v).sum();
        // A variance above the tolerance, or not a number, is no certificate.
        if d.is_nan() || d > tolerated {
            return None;
        }
        max_d = max_d.max(d);
        col += f.nrows();
    }
    let pf = p as f64;
    Some(ApproximateDesign {
        weights: w,
        log_det: l.diagonal().iter().map(|v| 2.0 * v.ln()).sum(),
        max_variance: max_d,
        efficiency: pf / max_d,
        iterations: 1,
    })
}

/// Fisher–Yates on a ChaCha8 stream.
fn shuffle(v: &mut [usize], rng: &mut impl Rng) {
    for i in (1..v.len()).rev() {
        v.swap(i, rng.random_range(0..=i));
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

/// U = L⁻¹·Fᵀ for M = L·Lᵀ (p × N·k), from the factors stacked as rows F (N·k × p)
/// ([`solve_lower_transposed_in_place`]), and each candidate's block G_c = U_cᵀU_c.
fn whitened(
    total: &DMatrix<f64>,
    f: &DMatrix<f64>,
    rows: &[usize],
    offsets: &[usize],
) -> Option<(DMatrix<f64>, Vec<DMatrix<f64>>)> {
    let l = total.clone().cholesky()?.unpack();
    let mut ut = f.clone();
    if !solve_lower_transposed_in_place(&l, &mut ut) {
        return None;
    }
    let u = ut.transpose();
    let g = rows
        .iter()
        .zip(offsets)
        .map(|(&k, &o)| {
            let uc = u.columns(o, k);
            uc.tr_mul(&uc)
        })
        .collect();
    Some((u, g))
}

/// One start of the Fedorov exchange: for each selected pose x in turn, the candidate c
/// that maximises det(M − A_x + A_c)/det M = det[I + G_c, U_cᵀU_x; −U_xᵀU_c, I − G_x]
/// (the determinant lemma for the rank-2k change, with U = L⁻¹Fᵀ and G_c = U_cᵀU_c of
/// the current M = L·Lᵀ), evaluated as det(I − G_x)·det(I + G_c + Bᵀ(I − G_x)⁻¹B)
/// with B = U_xᵀU_c, the last term as Z_cᵀZ_c with Z_c = L⁻¹B for I − G_x = L·Lᵀ
/// (`docs/spatial.md`, "How the work is organised"): O(k·p·N) per pose for the cross
/// products, and U is recomputed only after an accepted exchange; until a sweep changes
/// nothing.
fn fedorov(
    factors: &[DMatrix<f64>],
    f: &DMatrix<f64>,
    rows: &[usize],
    mut chosen: Vec<usize>,
    sweeps: usize,
) -> Option<PoolSelection> {
    let p = f.ncols();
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
    let mut current = whitened(&total, f, rows, &offsets);
    for _ in 0..sweeps {
        let mut changed = false;
        for i in 0..chosen.len() {
            // A singular start cannot be scored: the start fails.
            let Some((u, g)) = &current else {
                break;
            };
            let x = chosen[i];
            let ux = u.columns(offsets[x], rows[x]);
            let kx = rows[x];
            // det[I + G_c, U_cᵀU_x; −U_xᵀU_c, I − G_x] = det(I − G_x)·det(I + G_c + Bᵀ·H·B),
            // B = U_xᵀU_c and H = (I − G_x)⁻¹ = L⁻ᵀL⁻¹ (a Schur complement; I − G_x is
            // positive definite while M − A_x is). Bᵀ·H·B = Z_cᵀZ_c with
            // Z_c = L⁻¹U_xᵀU_c = W_xᵀU_c, W_xᵀ = L⁻¹U_xᵀ: one small triangular solve,
            // then Uᵀ·W_x for every candidate at once (N·k × k, dot products of columns).
            let Some(h_chol) = (DMatrix::identity(kx, kx) - &g[x]).cholesky() else {
                continue;
            };
            let det_rest: f64 = h_chol.l_dirty().diagonal().iter().map(|v| v * v).product();
            let Some(w) = h_chol.l().solve_lower_triangular(&ux.transpose()) else {
                continue;
            };
            let zt = u.tr_mul(&w.transpose());
            let ratio = |c: usize| {
                let kc = rows[c];
                let z = zt.rows(offsets[c], kc);
                let s = |a: usize, b: usize| f64::from(u8::from(a == b)) + g[c][(a, b)] + z.row(a).dot(&z.row(b));
                let det = small_log_det_spd(kc, s).map(f64::exp);
                det.map_or(0.0, |d| det_rest * d)
            };
            let (best, value) =
                (0..factors.len())
                    .map(|c| (c, ratio(c)))
                    .fold((x, 1.0), |a, b| if b.1 > a.1 * (1.0 + 1e-10) { b } else { a });
            if best != x && value > 1.0 + 1e-10 {
                chosen[i] = best;
                total = &total - gram(x) + gram(best);
                current = whitened(&total, f, rows, &offsets);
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
    // The factors stacked as rows, F (N·k × p).
    let f = stacked(factors).transpose();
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
            fedorov(factors, &f, &rows, start, options.sweeps).map(|sel| (sel.log_det, sel))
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

    /// A start that is already optimal is certified at once (`optimal_at`, without the
    /// stack): the same weights, log det and largest variance as the full iteration
    /// finds from them (to rounding), the variance checked against d(c) = tr(M⁻¹A_c)
    /// computed directly; a start short of the optimum is iterated on as before.
    #[test]
    fn an_optimal_start_is_certified_at_once() {
        let (p, k, n) = (8, 3, 90);
        let factors = pool(n, p, k, 7);
        let opts = PoolOptions::default();
        let full = approximate_design(&factors, &opts).unwrap().unwrap();
        let again = approximate_design_from(&factors, Some(&full.weights), &opts, &DesignHooks::default())
            .unwrap()
            .unwrap();
        assert_eq!(again.iterations, 1);
        let total: f64 = full.weights.iter().sum();
        for (a, b) in again.weights.iter().zip(&full.weights) {
            assert!((a - b / total).abs() <= 1e-15);
        }
        assert!((again.log_det - full.log_det).abs() < 1e-10 * full.log_det.abs().max(1.0));
        let m = factors
            .iter()
            .zip(&again.weights)
            .fold(DMatrix::zeros(p, p), |acc, (f, w)| acc + f.transpose() * f * *w);
        let inv = m.clone().cholesky().unwrap().inverse();
        let d = factors
            .iter()
            .map(|f| (f * &inv * f.transpose()).trace())
            .fold(0.0, f64::max);
        assert!((again.max_variance - d).abs() < 1e-10 * d);
        assert!((again.log_det - log_det_spd(&m).unwrap()).abs() < 1e-10);
        // Uniform weights are not optimal: the exchange runs.
        let uniform = vec![1.0; n];
        let from_uniform = approximate_design_from(&factors, Some(&uniform), &opts, &DesignHooks::default())
            .unwrap()
            .unwrap();
        assert!(from_uniform.iterations > 1);
        assert!(from_uniform.max_variance <= p as f64 * (1.0 + opts.tolerance));
    }

    /// Quadratic regression f(x) = (1, x, x²) on a grid of [−1, 1]: the D-optimal design
    /// puts 1/3 on each of −1, 0 and 1, with det M* = 4/27 (Kiefer and Wolfowitz).
    #[test]
    fn quadratic_regression_has_its_known_optimum() {
        let grid: Vec<f64> = (0..=40).map(|i| -1.0 + i as f64 / 20.0).collect();
        let factors: Vec<DMatrix<f64>> = grid
            .iter()
            .map(|&x| DMatrix::from_row_slice(1, 3, &[1.0, x, x * x]))
            .collect();
        let opts = PoolOptions {
            tolerance: 1e-8,
            ..PoolOptions::default()
        };
        let a = approximate_design(&factors, &opts).unwrap().unwrap();
        assert!((a.log_det - (4.0f64 / 27.0).ln()).abs() < 1e-7, "{}", a.log_det);
        for (c, x) in grid.iter().enumerate() {
            let expected = if [-1.0, 0.0, 1.0].contains(x) { 1.0 / 3.0 } else { 0.0 };
            assert!((a.weights[c] - expected).abs() < 1e-4, "w({x}) = {}", a.weights[c]);
        }
    }

    /// On pools of candidates of one to six rows, the exchange reaches the optimum that
    /// Titterington's multiplicative algorithm (w_c ← w_c·d(c, w)/p, written out here)
    /// approaches: log det within the certificates' gap, and never below it.
    #[test]
    fn the_exchange_agrees_with_the_multiplicative_algorithm() {
        for (p, k, n, seed) in [(4, 1, 40, 1), (8, 3, 200, 2), (12, 6, 120, 3), (16, 3, 150, 4)] {
            let factors = pool(n, p, k, seed);
            let opts = PoolOptions {
                tolerance: 1e-6,
                ..PoolOptions::default()
            };
            let a = approximate_design(&factors, &opts).unwrap().unwrap();
            assert!(a.max_variance <= p as f64 * (1.0 + 1e-6));
            let mut w = vec![1.0 / n as f64; n];
            let mut ld = f64::NEG_INFINITY;
            for _ in 0..20_000 {
                let m = factors
                    .iter()
                    .zip(&w)
                    .fold(DMatrix::zeros(p, p), |acc, (f, w)| acc + f.transpose() * f * *w);
                ld = log_det_spd(&m).unwrap();
                let inv = m.cholesky().unwrap().inverse();
                let d: Vec<f64> = factors.iter().map(|f| (f * &inv * f.transpose()).trace()).collect();
                if d.iter().copied().fold(0.0, f64::max) <= p as f64 * (1.0 + 1e-4) {
                    break;
                }
                w.iter_mut().zip(&d).for_each(|(w, d)| *w *= d / p as f64);
            }
            // Both are within p·ln(1 + tolerance) of the optimum; the exchange's is the
            // tighter, so it may only be higher than the multiplicative one's.
            assert!(a.log_det >= ld - 1e-9, "p={p} k={k}: {} < {ld}", a.log_det);
            assert!(a.log_det - ld <= p as f64 * (1e-4f64).ln_1p() + 1e-9, "p={p} k={k}");
        }
    }
}
