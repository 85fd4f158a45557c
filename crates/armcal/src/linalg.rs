//! Least-squares building blocks: a QR factor accumulated block by block, so that a
//! problem with millions of rows needs O(p²) memory beyond its input.
//!
//! For rows (a_i, y_i) the accumulator keeps the triangular factor R and c = Qᴴy of
//! the rows seen so far: stacking [R; A_block] and [c; y_block] and refactoring gives
//! the factor of all rows (a TSQR-style update). The residual sum of squares is the
//! squared norm of the discarded part of Qᴴy. Nothing here forms normal equations.

use nalgebra::{ComplexField, DMatrix, DVector, Matrix3};

/// Rows processed per block: large enough to amortise the refactorisation, small
/// enough to stay in cache.
const BLOCK_ROWS: usize = 256;

/// Accumulates the QR factor of a tall least-squares problem row by row.
#[derive(Debug, Clone)]
pub(crate) struct LsAccumulator<T: ComplexField<RealField = f64>> {
    p: usize,
    block: usize,
    stack: DMatrix<T>,
    rhs: DVector<T>,
    filled: usize,
    rss: f64,
    rows: usize,
}

/// The triangular factor of a least-squares problem: A = Q·R, c = (Qᴴy)[..p].
#[derive(Debug, Clone)]
pub(crate) struct LsFactor<T: ComplexField<RealField = f64>> {
    /// Upper triangular p×p factor.
    pub r: DMatrix<T>,
    /// First p entries of Qᴴy.
    pub c: DVector<T>,
    /// Residual sum of squares min ‖A x − y‖².
    pub rss: f64,
    /// Number of rows.
    pub rows: usize,
}

impl<T: ComplexField<RealField = f64>> LsAccumulator<T> {
    /// An accumulator for p unknowns.
    pub fn new(p: usize) -> Self {
        Self::with_rows_hint(p, BLOCK_ROWS)
    }

    /// An accumulator for p unknowns and about `rows` rows: small problems get a block
    /// of their own size, so that they are factored in one QR without padding.
    pub fn with_rows_hint(p: usize, rows: usize) -> Self {
        let block = rows.clamp(1, BLOCK_ROWS);
        LsAccumulator {
            p,
            block,
            stack: DMatrix::zeros(p + block, p),
            rhs: DVector::zeros(p + block),
            filled: 0,
            rss: 0.0,
            rows: 0,
        }
    }

    /// Adds one row a (p entries) with observation y.
    pub fn push_row(&mut self, a: &[T], y: T) {
        let i = self.p + self.filled;
        for (j, v) in a.iter().enumerate() {
            self.stack[(i, j)] = v.clone();
        }
        self.rhs[i] = y;
        self.filled += 1;
        self.rows += 1;
        if self.filled == self.block {
            self.flush();
        }
    }

    /// Adds the rows of `a` (r × p) with observations `y` (r), in pieces that fill the
    /// block: the same factor as r calls of [`push_row`](Self::push_row), with the rows
    /// copied a column at a time.
    pub fn push_rows(&mut self, a: nalgebra::DMatrixView<'_, T>, y: nalgebra::DVectorView<'_, T>) {
        let mut at = 0;
        while at < a.nrows() {
            let take = (self.block - self.filled).min(a.nrows() - at);
            let i = self.p + self.filled;
            self.stack.view_mut((i, 0), (take, self.p)).copy_from(&a.rows(at, take));
            self.rhs.rows_mut(i, take).copy_from(&y.rows(at, take));
            self.filled += take;
            self.rows += take;
            at += take;
            if self.filled == self.block {
                self.flush();
            }
        }
    }

    /// Adds the rows of another problem through its factor: min ‖A₂x − y₂‖² =
    /// ‖R₂x − c₂‖² + rss₂, so R₂'s rows are pushed with c₂, and its rss and row count
    /// are added (a tall problem factored in pieces, the pieces joined in order).
    pub fn push_factor(&mut self, f: &LsFactor<T>) {
        let rows = self.rows + f.rows;
        self.push_rows(f.r.as_view(), f.c.as_view());
        self.rows = rows;
        self.rss += f.rss;
    }

    fn flush(&mut self) {
        if self.filled == 0 {
            return;
        }
        let p = self.p;
        let k = p + self.filled;
        // A full block is the whole buffer: one copy of its storage, not an element-wise
        // one of its rows.
        let qr = if k == self.stack.nrows() {
            self.stack.clone().qr()
        } else {
            let mut head = DMatrix::zeros(k, p);
            head.copy_from(&self.stack.rows(0, k));
            head.qr()
        };
        let mut b = DVector::zeros(k);
        b.copy_from(&self.rhs.rows(0, k));
        qr.q_tr_mul(&mut b);
        let r = qr.r();
        self.stack.view_mut((0, 0), (p, p)).copy_from(&r.view((0, 0), (p, p)));
        for i in 0..p {
            self.rhs[i] = b[i].clone();
        }
        self.rss += b
            .rows(p, self.filled)
            .iter()
            .map(|v| v.clone().modulus_squared())
            .sum::<f64>();
        self.filled = 0;
    }

    /// The factor of every row pushed.
    pub fn finish(mut self) -> LsFactor<T> {
        self.flush();
        let p = self.p;
        LsFactor {
            r: self.stack.view((0, 0), (p, p)).into_owned(),
            c: self.rhs.rows(0, p).into_owned(),
            rss: self.rss,
            rows: self.rows,
        }
    }
}

impl<T: ComplexField<RealField = f64>> LsFactor<T> {
    /// Singular values of R (equal to those of A), in descending order.
    pub fn singular_values(&self) -> Vec<f64> {
        let mut s: Vec<f64> = self.r.clone().singular_values().iter().copied().collect();
        s.sort_by(|a, b| b.total_cmp(a));
        s
    }

    /// Numerical rank of A: singular values above max(rows, p)·ε·σ_max (the tolerance
    /// scales with the problem size, as in LAPACK's and faer's rank decisions).
    pub fn rank(&self) -> usize {
        rank_of(&self.singular_values(), self.rows.max(self.p()))
    }

    /// The least-squares solution R⁻¹c, when R is non-singular.
    pub fn solve(&self) -> Option<DVector<T>> {
        self.r.solve_upper_triangular(&self.c)
    }

    /// (AᴴA)⁻¹ = R⁻¹R⁻ᴴ, computed from the triangular factor (no normal equations).
    pub fn inverse_gram(&self) -> Option<DMatrix<T>> {
        let p = self.p();
        let rinv = self.r.solve_upper_triangular(&DMatrix::identity(p, p))?;
        Some(&rinv * rinv.adjoint())
    }

    /// R⁻¹ when R is non-singular, with the Frobenius condition estimate
    /// ‖R‖_F·‖R⁻¹‖_F ≥ κ₂(R) (at most √p·κ₂… p·κ₂), cheap for small p.
    pub fn inverse_r(&self) -> Option<(DMatrix<T>, f64)> {
        let p = self.p();
        let rinv = self.r.solve_upper_triangular(&DMatrix::identity(p, p))?;
        let kappa = self.r.norm() * rinv.norm();
        kappa.is_finite().then_some((rinv, kappa))
    }

    /// Number of unknowns.
    pub fn p(&self) -> usize {
        self.r.ncols()
    }
}

/// Rank from descending singular values with the size-scaled tolerance
/// max(rows, p)·ε·σ_max.
pub(crate) fn rank_of(sv: &[f64], size: usize) -> usize {
    let smax = sv.first().copied().unwrap_or(0.0);
    if smax <= 0.0 || !smax.is_finite() {
        return 0;
    }
    let tol = size as f64 * f64::EPSILON * smax;
    sv.iter().filter(|&&s| s > tol).count()
}

/// Householder QR with column pivoting (Businger–Golub, LAPACK's `geqp3`): at step i the
/// remaining column of largest norm is moved to position i, so |R_11| ≥ |R_22| ≥ … and
/// the leading r columns of A·P span its numerical range. nalgebra's `ColPivQR` pivots
/// on the largest single entry of the trailing block instead, which does not reveal
/// the rank in this sense; hence this routine.
pub(crate) struct PivotedQr {
    /// R (min(m, p) × p, upper triangular) of A·P = Q·R.
    pub r: DMatrix<f64>,
    /// perm[i]: the column of A at position i of A·P.
    pub perm: Vec<usize>,
}

/// Factors `a` (module docs of [`PivotedQr`]).
pub(crate) fn pivoted_qr(mut a: DMatrix<f64>) -> PivotedQr {
    let (m, p) = a.shape();
    let k = m.min(p);
    let mut perm: Vec<usize> = (0..p).collect();
    // Squared norms of the trailing columns, downdated after each step
    // (‖a_j[i+1..]‖² = ‖a_j[i..]‖² − r_ij²) and recomputed where cancellation has eaten
    // their accuracy (LAPACK's dlaqp2 safeguard).
    let mut norms: Vec<f64> = (0..p).map(|j| a.column(j).norm_squared()).collect();
    let mut fresh = norms.clone();
    for i in 0..k {
        // The largest remaining norm; among columns within 1e-8 of it (ties up to the
        // rounding of the downdates) the first, so the choice is stable.
        let top = (i..p).map(|j| norms[j]).fold(0.0, f64::max);
        let best = (i..p).find(|&j| norms[j] >= top * (1.0 - 1e-8)).unwrap_or(i);
        a.swap_columns(i, best);
        perm.swap(i, best);
        norms.swap(i, best);
        fresh.swap(i, best);
        let mut v: DVector<f64> = a.view((i, i), (m - i, 1)).column(0).clone_owned();
        let alpha = -v[0].signum() * v.norm();
        if alpha == 0.0 {
            break;
        }
        v[0] -= alpha;
        let vv = v.norm_squared();
        for j in i..p {
            let mut col = a.view_mut((i, j), (m - i, 1));
            let s = 2.0 * v.dot(&col.column(0)) / vv;
            col.column_mut(0).axpy(-s, &v, 1.0);
        }
        for j in i + 1..p {
            norms[j] -= a[(i, j)] * a[(i, j)];
            if norms[j] <= 1e-4 * fresh[j] {
                norms[j] = if i + 1 < m {
                    a.view((i + 1, j), (m - i - 1, 1)).norm_squared()
                } else {
                    0.0
                };
                fresh[j] = norms[j];
            }
        }
    }
    PivotedQr {
        r: a.rows(0, k).upper_triangle(),
        perm,
    }
}

/// log det M of a symmetric positive definite M, from its Cholesky factor
/// (2·Σ log L_ii); `None` when M is not positive definite.
pub(crate) fn log_det_spd(m: &DMatrix<f64>) -> Option<f64> {
    let c = m.clone().cholesky()?;
    Some(c.l_dirty().diagonal().iter().map(|v| 2.0 * v.ln()).sum())
}

/// [`log_det_spd`] of the small k × k matrix with entries `entry(a, b)`, as the design
/// loops score each candidate's I + (…): on the stack for k = 3 (a spatial point's rows,
/// where a heap matrix and the general product would cost more than the arithmetic).
pub(crate) fn small_log_det_spd(k: usize, entry: impl Fn(usize, usize) -> f64) -> Option<f64> {
    if k == 3 {
        let c = Matrix3::from_fn(entry).cholesky()?;
        Some(c.l_dirty().diagonal().iter().map(|v| 2.0 * v.ln()).sum())
    } else {
        let c = DMatrix::from_fn(k, k, entry).cholesky()?;
        Some(c.l_dirty().diagonal().iter().map(|v| 2.0 * v.ln()).sum())
    }
}

/// X = F·L⁻ᵀ in place, for a lower triangular L (p × p) and F (r × p): Xᵀ = L⁻¹Fᵀ, the
/// forward substitution of L·Xᵀ = Fᵀ for all r right-hand sides at once. Column j of X
/// is (F_j − Σ_{i<j} L_ji·X_i)/L_jj with the terms subtracted in the order i = 0, 1, …:
/// the operations of nalgebra's `solve_lower_triangular` one right-hand side at a time,
/// bit for bit, each here an update of a whole contiguous column, which vectorises
/// across the right-hand sides (r = N·k of a pool of N candidates). `false`, with `f`
/// partly overwritten, when some L_jj is zero.
pub(crate) fn solve_lower_transposed_in_place(l: &DMatrix<f64>, f: &mut DMatrix<f64>) -> bool {
    let (r, p) = f.shape();
    debug_assert_eq!(l.shape(), (p, p));
    let data = f.as_mut_slice();
    for j in 0..p {
        let (done, rest) = data.split_at_mut(j * r);
        let xj = &mut rest[..r];
        for i in 0..j {
            let lji = -l[(j, i)];
            for (y, x) in xj.iter_mut().zip(&done[i * r..(i + 1) * r]) {
                *y += lji * x;
            }
        }
        let d = l[(j, j)];
        if d == 0.0 {
            return false;
        }
        xj.iter_mut().for_each(|y| *y /= d);
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// A random problem of `rows` rows and p unknowns, entries uniform in (−1, 1).
    fn random_problem(p: usize, rows: usize, seed: u64) -> (DMatrix<f64>, DVector<f64>) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let a = DMatrix::from_fn(rows, p, |_, _| rng.random_range(-1.0f64..1.0));
        let y = DVector::from_fn(rows, |_, _| rng.random_range(-1.0f64..1.0));
        (a, y)
    }

    /// The substitution across right-hand sides is nalgebra's one at a time, bit for
    /// bit, and X·Lᵀ = F to rounding; a zero on L's diagonal is refused.
    #[test]
    fn the_transposed_substitution_is_the_substitution_of_each_right_hand_side() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(41);
        for (p, r) in [(1, 4), (7, 30), (27, 1500)] {
            let a = DMatrix::from_fn(p + 5, p, |_, _| rng.random_range(-1.0f64..1.0));
            let l = a.tr_mul(&a).cholesky().unwrap().unpack();
            let f = DMatrix::from_fn(r, p, |_, _| rng.random_range(-3.0f64..3.0));
            let mut x = f.clone();
            assert!(solve_lower_transposed_in_place(&l, &mut x));
            let one_at_a_time = l.solve_lower_triangular(&f.transpose()).unwrap();
            assert_eq!(x.transpose(), one_at_a_time, "p={p} r={r}");
            let gap = (&x * l.transpose() - &f).abs().max();
            assert!(gap < 1e-12 * p as f64, "p={p} r={r}: {gap:e}");
        }
        let mut l = DMatrix::<f64>::identity(3, 3);
        l[(1, 1)] = 0.0;
        assert!(!solve_lower_transposed_in_place(
            &l,
            &mut DMatrix::from_element(2, 3, 1.0)
        ));
    }

    /// Rows pushed in blocks (across the accumulator's flushes, blocks of 1 to 700 rows)
    /// give the factor of the same rows pushed one at a time: the same RᵀR, c's norm and
    /// residual sum of squares, to rounding.
    #[test]
    fn rows_pushed_in_blocks_give_the_factor_of_rows_pushed_one_by_one() {
        let (p, rows) = (9, 1500);
        let (a, y) = random_problem(p, rows, 7);
        let mut one = LsAccumulator::<f64>::new(p);
        let mut row = vec![0.0; p];
        for i in 0..rows {
            row.iter_mut().enumerate().for_each(|(j, v)| *v = a[(i, j)]);
            one.push_row(&row, y[i]);
        }
        let one = one.finish();
        let mut blocks = LsAccumulator::<f64>::new(p);
        let mut at = 0;
        for size in [1, 255, 700, 3, 541].iter().cycle() {
            let take = (*size).min(rows - at);
            blocks.push_rows(a.rows(at, take), y.rows(at, take));
            at += take;
            if at == rows {
                break;
            }
        }
        let blocks = blocks.finish();
        assert_eq!(blocks.rows, rows);
        let gram = |r: &DMatrix<f64>| r.tr_mul(r);
        assert!((gram(&blocks.r) - gram(&one.r)).abs().max() < 1e-10 * gram(&one.r).abs().max());
        assert!((blocks.rss - one.rss).abs() < 1e-10 * one.rss);
        assert!((blocks.c.norm() - one.c.norm()).abs() < 1e-10 * one.c.norm());
    }

    /// A tall problem factored in pieces (of 1 to 700 rows, one of them fewer rows than
    /// unknowns), the pieces' factors joined in order, is the problem factored whole:
    /// the same rows, solution, RᵀR and residual sum of squares, to rounding, and the
    /// solution against the normal equations' (a reference from the formula).
    #[test]
    fn factors_of_pieces_join_into_the_factor_of_the_whole() {
        let (p, rows) = (7, 1800);
        let (a, y) = random_problem(p, rows, 11);
        let mut whole = LsAccumulator::<f64>::new(p);
        whole.push_rows(a.as_view(), y.as_view());
        let whole = whole.finish();
        let mut joined = LsAccumulator::<f64>::new(p);
        let mut at = 0;
        for size in [700, 3, 541, 1, 555] {
            let mut piece = LsAccumulator::<f64>::with_rows_hint(p, size);
            piece.push_rows(a.rows(at, size), y.rows(at, size));
            joined.push_factor(&piece.finish());
            at += size;
        }
        assert_eq!(at, rows);
        let joined = joined.finish();
        assert_eq!(joined.rows, rows);
        let gram = |r: &DMatrix<f64>| r.tr_mul(r);
        assert!((gram(&joined.r) - gram(&whole.r)).abs().max() < 1e-10 * gram(&whole.r).abs().max());
        assert!((joined.rss - whole.rss).abs() < 1e-10 * whole.rss);
        let normal = a.tr_mul(&a).cholesky().unwrap().solve(&a.tr_mul(&y));
        let x = joined.solve().unwrap();
        assert!((&x - &whole.solve().unwrap()).norm() < 1e-12 * x.norm());
        assert!((&x - &normal).norm() < 1e-10 * x.norm());
        let rss = (&a * &x - &y).norm_squared();
        assert!((joined.rss - rss).abs() < 1e-10 * rss);
    }
}
