//! The information matrix (17)–(19), identifiability, and the accuracy of calibration
//! (covariance (16), formulas (24)–(25), docs/theory.md §1, §3 and §5).
//!
//! With E_pk = e^{iθ⁰_k(p)} (plus a column of ones for a base offset) the complex
//! information matrix is G = EᴴE. The paper's real information matrix is
//!
//! ```text
//! ΣJᵢᵀJᵢ = [ L·C·L   −L·S ]      c_jk = Σ_i cos(θ_j − θ_k) = Re G_jk
//!          [ (−L·S)ᵀ   C  ]      s_jk = Σ_i sin(θ_j − θ_k) = −Im G_jk     (18)–(19)
//! ```
//! (the sign of the off-diagonal block is the convention of eq. (8): ∂x/∂Δθ = −l·sin θ).
//! det ΣJᵀJ = Π l_k² · det(G)² and det G ≤ m^n (Hadamard), so the D-efficiency
//! (det G / m^p)^{1/p} lies in [0, 1] and equals 1 exactly under condition (21).

pub use crate::error::identifiability::{Combination, Identifiability};

use nalgebra::{DMatrix, SymmetricEigen};
use num_complex::Complex64;

use crate::linalg::{LsAccumulator, LsFactor};
use crate::model::plan::Plan;
use crate::model::planar::arm::PlanarArm;
use crate::model::planar::kinematics::link_phasors_into;

/// Fills `row` with the complex design row of pose `q`: e^{iθ_1}..e^{iθ_n}, then 1 for
/// the base offset when enabled (docs/theory.md §2).
pub fn design_row(arm: &PlanarArm, q: &[f64], row: &mut [Complex64]) {
    link_phasors_into(q, &mut row[..arm.n()]);
    if arm.base_offset() {
        row[arm.n()] = Complex64::new(1.0, 0.0);
    }
}

/// The complex design matrix E (m × p) of a plan.
pub fn design_matrix(arm: &PlanarArm, plan: &Plan) -> DMatrix<Complex64> {
    let p = arm.complex_params();
    let mut e = DMatrix::zeros(plan.m(), p);
    let mut row = vec![Complex64::new(0.0, 0.0); p];
    for (i, q) in plan.poses().enumerate() {
        design_row(arm, q, &mut row);
        for j in 0..p {
            e[(i, j)] = row[j];
        }
    }
    e
}

/// The information content of a plan for an arm (at the nominal model, where the
/// paper evaluates it).
#[derive(Debug, Clone)]
pub struct Information {
    n: usize,
    m: usize,
    base: bool,
    lengths: Vec<f64>,
    g: DMatrix<Complex64>,
    factor: LsFactor<Complex64>,
    singular: Vec<f64>,
}

impl Information {
    /// Computes G = EᴴE and the QR factor of E for the plan.
    pub fn new(arm: &PlanarArm, plan: &Plan) -> Information {
        let p = arm.complex_params();
        let mut acc = LsAccumulator::<Complex64>::new(p);
        let mut g = DMatrix::<Complex64>::zeros(p, p);
        let mut row = vec![Complex64::new(0.0, 0.0); p];
        for q in plan.poses() {
            design_row(arm, q, &mut row);
            for j in 0..p {
                let cj = row[j].conj();
                for k in 0..p {
                    g[(j, k)] += cj * row[k];
                }
            }
            acc.push_row(&row, Complex64::new(0.0, 0.0));
        }
        let factor = acc.finish();
        let singular = factor.singular_values();
        Information {
            n: arm.n(),
            m: plan.m(),
            base: arm.base_offset(),
            lengths: arm.lengths().to_vec(),
            g,
            factor,
            singular,
        }
    }

    /// Number of links.
    pub fn n(&self) -> usize {
        self.n
    }
    /// Number of poses.
    pub fn m(&self) -> usize {
        self.m
    }
    /// Number of complex unknowns (n, or n+1 with a base offset).
    pub fn complex_params(&self) -> usize {
        self.n + usize::from(self.base)
    }

    /// The complex information matrix G = EᴴE (docs/theory.md §2).
    pub fn complex_matrix(&self) -> &DMatrix<Complex64> {
        &self.g
    }

    /// C = \[c_jk\] of eq. (18) over the links (n × n).
    pub fn c(&self) -> DMatrix<f64> {
        DMatrix::from_fn(self.n, self.n, |j, k| self.g[(j, k)].re)
    }

    /// S = \[s_jk\] of eq. (18), s_jk = Σ sin(θ_j − θ_k) (n × n, skew-symmetric).
    pub fn s(&self) -> DMatrix<f64> {
        DMatrix::from_fn(self.n, self.n, |j, k| -self.g[(j, k)].im)
    }

    /// The real information matrix ΣJᵢᵀJᵢ of eqs. (17)–(19), at the nominal model, in
    /// the order (Δθ, Δl, x₀, y₀).
    pub fn real_matrix(&self) -> DMatrix<f64> {
        let n = self.n;
        let p = 2 * self.complex_params();
        let l = &self.lengths;
        let mut a = DMatrix::zeros(p, p);
        for j in 0..n {
            for k in 0..n {
                let c = self.g[(j, k)].re;
                let s = -self.g[(j, k)].im;
                a[(j, k)] = l[j] * l[k] * c; // L·C·L
                a[(j, n + k)] = -l[j] * s; // Σ(−l_j sin θ_j cos θ_k + l_j cos θ_j sin θ_k)
                a[(n + j, k)] = l[k] * s; // transpose entry: −l_k·s_kj = l_k·s_jk
                a[(n + j, n + k)] = c;
            }
        }
        if self.base {
            // Column of ones: G_{k,0} = Σ e^{-iθ_k}.
            for k in 0..n {
                let g = self.g[(k, n)]; // Σ e^{-iθ_k}
                let sum_cos = g.re;
                let sum_sin = -g.im;
                // ∂x/∂Δθ_k·1 summed: Σ −l_k sin θ_k ; ∂y/∂Δθ_k: Σ l_k cos θ_k
                a[(k, 2 * n)] = -l[k] * sum_sin;
                a[(k, 2 * n + 1)] = l[k] * sum_cos;
                a[(n + k, 2 * n)] = sum_cos;
                a[(n + k, 2 * n + 1)] = sum_sin;
            }
            for i in 0..2 * n {
                a[(2 * n, i)] = a[(i, 2 * n)];
                a[(2 * n + 1, i)] = a[(i, 2 * n + 1)];
            }
            a[(2 * n, 2 * n)] = self.m as f64;
            a[(2 * n + 1, 2 * n + 1)] = self.m as f64;
        }
        a
    }

    /// D′: the information matrix (19) normalised by the link lengths and by m, so that
    /// an optimal plan gives the identity (paper §V, Fig. 1).
    pub fn normalized(&self) -> DMatrix<f64> {
        let n = self.n;
        let mut d = self.real_matrix();
        let p = d.nrows();
        let scale: Vec<f64> = (0..p)
            .map(|i| if i < n { 1.0 / self.lengths[i] } else { 1.0 })
            .collect();
        for i in 0..p {
            for j in 0..p {
                d[(i, j)] *= scale[i] * scale[j] / self.m as f64;
            }
        }
        d
    }

    /// det(C′) with C′ = C/m (docs/theory.md §3: the paper's "/n" is a misprint).
    pub fn det_c_prime(&self) -> f64 {
        clean_determinant(&(self.c() / self.m as f64))
    }

    /// det(S′) with S′ = S/m. Zero for every plan when n is odd (S is skew-symmetric).
    pub fn det_s_prime(&self) -> f64 {
        if self.n % 2 == 1 {
            return 0.0;
        }
        clean_determinant(&(self.s() / self.m as f64))
    }

    /// det(D′) = (det G / m^p)² (docs/theory.md §3): exactly 0 when the plan does not
    /// identify every parameter.
    pub fn det_d_prime(&self) -> f64 {
        if self.rank() < self.params() {
            return 0.0;
        }
        clean_determinant(&self.normalized())
    }

    /// log det G, from the QR factor of E: Σ 2·log|R_kk|. −∞ when singular.
    pub fn log_det_g(&self) -> f64 {
        (0..self.complex_params())
            .map(|k| 2.0 * self.factor.r[(k, k)].norm().ln())
            .sum()
    }

    /// The D-efficiency (det ΣJᵀJ / (m^{2n}·Π l_k²))^{1/(2n)} = (det G / m^p)^{1/p},
    /// against the Hadamard bound; 1 is a proven optimum (docs/theory.md §3).
    pub fn d_efficiency(&self) -> f64 {
        if self.rank() < self.params() {
            return 0.0;
        }
        let p = self.complex_params() as f64;
        let v = ((self.log_det_g() - p * (self.m as f64).ln()) / p).exp();
        if v.is_finite() {
            v.min(1.0)
        } else {
            0.0
        }
    }

    /// max over j≠k of |c_jk| and |s_jk|, divided by m (with the base column's sums
    /// Σcos θ_k and Σsin θ_k included when the base offset is identified).
    pub fn max_offdiag(&self) -> f64 {
        let p = self.complex_params();
        let mut mx: f64 = 0.0;
        for j in 0..p {
            for k in 0..p {
                if j != k {
                    let g = self.g[(j, k)];
                    mx = mx.max(g.re.abs()).max(g.im.abs());
                }
            }
        }
        mx / self.m as f64
    }

    /// λ_max/λ_min of G, from the singular values of E (free of units). Infinite when
    /// singular.
    pub fn condition_number(&self) -> f64 {
        let smax = self.singular.first().copied().unwrap_or(0.0);
        let smin = self.singular.last().copied().unwrap_or(0.0);
        if smin <= 0.0 {
            f64::INFINITY
        } else {
            (smax / smin).powi(2)
        }
    }

    /// Rank of ΣJᵀJ: twice the complex rank of E, 2n (2n+2) when identifiable.
    pub fn rank(&self) -> usize {
        2 * self.factor.rank()
    }

    /// Number of real parameters p.
    pub fn params(&self) -> usize {
        2 * self.complex_params()
    }

    /// Which parameters the plan identifies (docs/theory.md §6: n orthogonal columns need
    /// m ≥ n).
    pub fn identifiability(&self) -> Identifiability {
        let rank = self.rank();
        let params = self.params();
        let mut unidentified = Vec::new();
        if rank < params {
            // Null space of the normalised information matrix D′ (unit-consistent):
            // directions along which the measurements do not change.
            let d = self.normalized();
            let eig = SymmetricEigen::new(d);
            let mut idx: Vec<usize> = (0..params).collect();
            idx.sort_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]));
            let names = param_labels(self.n, self.base);
            for &i in idx.iter().take(params - rank) {
                let v = eig.eigenvectors.column(i);
                let big = v.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
                let mut terms: Vec<(String, f64)> = v
                    .iter()
                    .zip(&names)
                    .filter(|(c, _)| c.abs() > 1e-6 * big)
                    .map(|(&c, name)| (name.clone(), c))
                    .collect();
                // Sign convention: the largest coefficient positive.
                if let Some(max) = terms.iter().map(|t| t.1).max_by(|a, b| a.abs().total_cmp(&b.abs())) {
                    if max < 0.0 {
                        for t in &mut terms {
                            t.1 = -t.1;
                        }
                    }
                }
                unidentified.push(Combination { terms });
            }
        }
        Identifiability {
            n: self.n,
            m: self.m,
            base: self.base,
            params,
            rank,
            min_poses: self.complex_params(),
            unidentified,
        }
    }

    /// The least identified direction: the eigenvector of the smallest eigenvalue of the
    /// normalised information matrix D′ (in l_k·Δθ_k, Δl_k, x₀, y₀).
    pub fn weakest_direction(&self) -> Combination {
        let eig = SymmetricEigen::new(self.normalized());
        let i = (0..eig.eigenvalues.len())
            .min_by(|&a, &b| eig.eigenvalues[a].total_cmp(&eig.eigenvalues[b]))
            .unwrap_or(0);
        let v = eig.eigenvectors.column(i);
        let big = v.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
        let names = param_labels(self.n, self.base);
        Combination {
            terms: v
                .iter()
                .zip(&names)
                .filter(|(c, _)| c.abs() > 1e-3 * big)
                .map(|(&c, name)| (name.clone(), c))
                .collect(),
        }
    }

    /// The covariance σ²(ΣJᵀJ)⁻¹ of eq. (16) at the nominal model, or the
    /// identifiability report when the plan is rank deficient.
    pub fn covariance(&self, sigma: f64) -> Result<Covariance, Box<Identifiability>> {
        let id = self.identifiability();
        if !id.identifiable() {
            return Err(Box::new(id));
        }
        let h = self.factor.inverse_gram().ok_or_else(|| Box::new(id.clone()))?;
        let z: Vec<Complex64> = self.lengths.iter().map(|&l| Complex64::new(l, 0.0)).collect();
        Ok(Covariance::from_complex(&h, &z, sigma * sigma))
    }

    /// G⁻¹ = R⁻¹R⁻ᴴ when the plan is identifiable.
    pub fn inverse(&self) -> Option<DMatrix<Complex64>> {
        if self.factor.rank() < self.complex_params() {
            return None;
        }
        self.factor.inverse_gram()
    }
}

/// Labels of the normalised parameters used in identifiability messages: l_k·Δθ_k is
/// the end-of-link displacement, so every label is a length.
fn param_labels(n: usize, base: bool) -> Vec<String> {
    let mut v: Vec<String> = (1..=n).map(|k| format!("l{k}·Δθ{k}")).collect();
    v.extend((1..=n).map(|k| format!("Δl{k}")));
    if base {
        v.push("x0".into());
        v.push("y0".into());
    }
    v
}

/// A covariance of the real parameters (Δθ_1..Δθ_n, Δl_1..Δl_n, x₀, y₀), with the
/// derived standard deviations.
#[derive(Debug, Clone, PartialEq)]
pub struct Covariance {
    n: usize,
    base: bool,
    /// p×p covariance matrix (rad², length², rad·length).
    pub matrix: DMatrix<f64>,
}

impl Covariance {
    /// The covariance of (Δθ, Δl, base) for the complex linear model with
    /// H = (EᴴE)⁻¹, noise variance σ² per coordinate, evaluated at the link vectors
    /// z_k = (l_k+Δl_k)e^{iΔθ_k}. This equals σ²(ΣJᵀJ)⁻¹ with J of eq. (8) evaluated at
    /// z: with z = a + ib, cov(a, b) = σ²·[[Re H, −Im H], [Im H, Re H]], and
    /// Δl_k = |z_k| − l_k, Δθ_k = arg z_k map it by their Jacobian. `z` holds the n link
    /// vectors; H is n×n, or (n+1)×(n+1) when a base offset z₀ is identified.
    pub fn from_complex(h: &DMatrix<Complex64>, z: &[Complex64], sigma2: f64) -> Covariance {
        let pc = h.nrows();
        // cov(a, b) interleaved per unknown: σ²·[[Re H, −Im H], [Im H, Re H]].
        let cov_ab = DMatrix::from_fn(2 * pc, 2 * pc, |i, j| {
            let hh = h[(i / 2, j / 2)];
            sigma2
                * match (i % 2, j % 2) {
                    (0, 0) | (1, 1) => hh.re,
                    (0, 1) => -hh.im,
                    _ => hh.im,
                }
        });
        Covariance::from_ab(&cov_ab, z)
    }

    /// The covariance of (Δθ, Δl, x₀, y₀) from that of the real unknowns
    /// (a_0, b_0, a_1, b_1, …), z_u = a_u + i·b_u, evaluated at the link vectors z
    /// (n entries): the delta method through Δθ_k = arg z_k, Δl_k = |z_k| − l_k,
    /// (x₀, y₀) = (a_n, b_n), whose Jacobian rows are (−sin φ/r, cos φ/r), (cos φ, sin φ).
    /// The base is identified when cov(a, b) has more than the 2n rows of the links.
    pub fn from_ab(cov_ab: &DMatrix<f64>, z: &[Complex64]) -> Covariance {
        let n = z.len();
        let base = cov_ab.nrows() > 2 * n;
        let p = 2 * (n + usize::from(base));
        // For every real parameter: its complex unknown and its coefficients on (a, b).
        let mut rows: Vec<(usize, f64, f64)> = vec![(0, 0.0, 0.0); p];
        for k in 0..n {
            let r = z[k].norm();
            let (s, c) = (z[k].im / r, z[k].re / r);
            rows[k] = (k, -s / r, c / r); // Δθ_k
            rows[n + k] = (k, c, s); // Δl_k
        }
        if base {
            rows[2 * n] = (n, 1.0, 0.0);
            rows[2 * n + 1] = (n, 0.0, 1.0);
        }
        let matrix = DMatrix::from_fn(p, p, |i, j| {
            let (u, ai, bi) = rows[i];
            let (v, aj, bj) = rows[j];
            ai * (cov_ab[(2 * u, 2 * v)] * aj + cov_ab[(2 * u, 2 * v + 1)] * bj)
                + bi * (cov_ab[(2 * u + 1, 2 * v)] * aj + cov_ab[(2 * u + 1, 2 * v + 1)] * bj)
        });
        Covariance { n, base, matrix }
    }

    /// Wraps a real covariance matrix given in the library's parameter order for n
    /// links: 2n × 2n, or (2n+2) × (2n+2) with the base offset (x₀, y₀) last.
    pub fn from_real(n: usize, matrix: DMatrix<f64>) -> Covariance {
        let base = matrix.nrows() > 2 * n;
        Covariance { n, base, matrix }
    }

    /// Standard deviations of Δθ_k (rad).
    pub fn dtheta_std(&self) -> Vec<f64> {
        (0..self.n).map(|k| self.matrix[(k, k)].max(0.0).sqrt()).collect()
    }
    /// Standard deviations of Δl_k (length unit).
    pub fn dl_std(&self) -> Vec<f64> {
        (0..self.n)
            .map(|k| self.matrix[(self.n + k, self.n + k)].max(0.0).sqrt())
            .collect()
    }
    /// Covariance of the joint offsets Δq = A·Δθ with Δq_1 = Δθ_1,
    /// Δq_k = Δθ_k − Δθ_(k−1) (docs/theory.md §1): cov(Δq) = A·cov(Δθ)·Aᵀ.
    pub fn dq_covariance(&self) -> DMatrix<f64> {
        let n = self.n;
        let ct = self.matrix.view((0, 0), (n, n));
        let a = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                1.0
            } else if j + 1 == i {
                -1.0
            } else {
                0.0
            }
        });
        &a * ct * a.transpose()
    }
    /// Standard deviations of Δq_k (rad).
    pub fn dq_std(&self) -> Vec<f64> {
        let c = self.dq_covariance();
        (0..self.n).map(|k| c[(k, k)].max(0.0).sqrt()).collect()
    }
    /// Standard deviations of (x₀, y₀), when a base offset is identified.
    pub fn base_std(&self) -> Option<[f64; 2]> {
        self.base.then(|| {
            let i = 2 * self.n;
            [
                self.matrix[(i, i)].max(0.0).sqrt(),
                self.matrix[(i + 1, i + 1)].max(0.0).sqrt(),
            ]
        })
    }
    /// The correlation matrix.
    pub fn correlation(&self) -> DMatrix<f64> {
        let p = self.matrix.nrows();
        DMatrix::from_fn(p, p, |i, j| {
            let d = (self.matrix[(i, i)] * self.matrix[(j, j)]).sqrt();
            if d > 0.0 {
                self.matrix[(i, j)] / d
            } else {
                0.0
            }
        })
    }
    /// Predicted end-effector variance tr(J₀·cov·J₀ᵀ) at a pose with identification
    /// Jacobian `j0` (2×p).
    pub fn endeffector_variance(&self, j0: &DMatrix<f64>) -> f64 {
        (j0 * &self.matrix * j0.transpose()).trace()
    }
}

/// det A, or exactly 0 when |det A| is within rounding of zero: below
/// 16·k·ε·Π_j ‖a_j‖ (Hadamard's bound on |det A| scaled by the rounding of a k×k
/// elimination). A singular matrix so prints 0, not −3.6e-189 or −0.0.
fn clean_determinant(a: &DMatrix<f64>) -> f64 {
    let k = a.nrows();
    let hadamard: f64 = a.column_iter().map(|c| c.norm()).product();
    let d = a.clone().determinant();
    if d.abs() <= 16.0 * k as f64 * f64::EPSILON * hadamard {
        0.0
    } else {
        d
    }
}

/// The largest condition number of G = EᴴE that identification accepts: beyond it the
/// estimates lose more than 12 of the 16 digits to rounding and are dominated by noise.
pub const MAX_CONDITION: f64 = 1e12;
