//! Optimality criteria of calibration plans, all functions of the complex information
//! matrix G = EᴴE (docs/theory.md §2–§3), and the paper's D* criterion (20)–(21) with the
//! Table I conditions.
//!
//! - D: det G (equivalently det ΣJᵀJ = Π l_k²·det(G)²); maximise.
//! - A: tr G⁻¹ = Σ_k E|δz_k|²/(2σ²), unit-consistent since |δz_k|² = δl_k² + l_k²δθ_k²;
//!   minimise.
//! - E: λ_min(G); maximise.
//! - G: max over feasible poses x of e_x G⁻¹ e_xᴴ, the predicted end-effector variance
//!   over 2σ²; minimise. By the equivalence theorem its optimum equals p/m.
//! - D* (paper eq. 20): |det C′| → max and |det S′| → min, satisfied by (21):
//!   c_jk = s_jk = 0 for j ≠ k, which is G = m·I.

use nalgebra::{DMatrix, SymmetricEigen};
use num_complex::Complex64;

pub use crate::information::criterion::Criterion;
use crate::information::Information;
use crate::model::plan::Plan;

/// log det G of a Hermitian positive definite matrix by Cholesky; −∞ when not positive
/// definite.
pub fn log_det(g: &DMatrix<Complex64>) -> f64 {
    match g.clone().cholesky() {
        Some(c) => {
            let l = c.l_dirty();
            (0..g.nrows()).map(|i| 2.0 * l[(i, i)].re.ln()).sum()
        }
        None => f64::NEG_INFINITY,
    }
}

/// tr G⁻¹ (A-criterion); +∞ when singular.
pub fn a_value(g: &DMatrix<Complex64>) -> f64 {
    match g.clone().cholesky() {
        Some(c) => c.inverse().diagonal().iter().map(|v| v.re).sum(),
        None => f64::INFINITY,
    }
}

/// λ_min(G) (E-criterion).
pub fn e_value(g: &DMatrix<Complex64>) -> f64 {
    SymmetricEigen::new(g.clone())
        .eigenvalues
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min)
}

/// max over the rows e_x of `candidates` of e_x G⁻¹ e_xᴴ (G-criterion); +∞ when singular.
pub fn g_value(g: &DMatrix<Complex64>, candidates: &[Vec<Complex64>]) -> f64 {
    let Some(c) = g.clone().cholesky() else {
        return f64::INFINITY;
    };
    let h = c.inverse();
    candidates.iter().map(|e| quad(&h, e)).fold(0.0, f64::max)
}

/// The row form e·H·eᴴ = Σ_jk e_j·H_jk·conj(e_k) for a Hermitian H: with H = G⁻¹ and e
/// a design row, the variance of the predicted position e·ẑ over 2σ².
pub fn quad(h: &DMatrix<Complex64>, e: &[Complex64]) -> f64 {
    let p = e.len();
    let mut s = 0.0;
    for j in 0..p {
        let mut acc = Complex64::new(0.0, 0.0);
        for k in 0..p {
            acc += h[(j, k)] * e[k].conj();
        }
        s += (e[j] * acc).re;
    }
    s
}

/// The test-pose accuracy ρ₀ = σ·√(tr(J₀·(ΣJᵀJ)⁻¹·J₀ᵀ)) = σ·√(2·e₀·G⁻¹·e₀ᴴ) at each test
/// pose (docs/theory.md §5): the predicted end-effector error there after calibration.
pub fn test_pose_accuracy(
    arm: &crate::model::planar::arm::PlanarArm,
    info: &Information,
    sigma: f64,
    test: &Plan,
) -> Option<Vec<f64>> {
    let h = info.inverse()?;
    let mut row = vec![Complex64::new(0.0, 0.0); arm.complex_params()];
    Some(
        test.poses()
            .map(|q| {
                crate::information::design_row(arm, q, &mut row);
                sigma * (2.0 * quad(&h, &row)).max(0.0).sqrt()
            })
            .collect(),
    )
}

/// The two determinants of the paper's D* criterion (20).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DStar {
    /// |det C′|, C′ = C/m: maximise; at most 1 (Hadamard), 1 at the optimum.
    pub det_c: f64,
    /// |det S′|, S′ = S/m: minimise; 0 at the optimum, and for every plan when n is odd.
    pub det_s: f64,
}

/// The paper's D* criterion (20): |det C′| → max and |det S′| → min; the optimum is
/// (1, 0), condition (21).
pub fn d_star(info: &Information) -> DStar {
    DStar {
        det_c: info.det_c_prime().abs(),
        det_s: info.det_s_prime().abs(),
    }
}

/// One Table I condition: Σ_i cos(q_{j+1,i} + … + q_{k,i}) and Σ_i sin(…) for links
/// j < k, which must both vanish for an optimal plan (condition (21)).
#[derive(Debug, Clone, PartialEq)]
pub struct Table1Sum {
    /// Joints summed (1-based, j+1..=k), e.g. [2, 3] for c_23.
    pub joints: Vec<usize>,
    /// Σ cos.
    pub cos_sum: f64,
    /// Σ sin.
    pub sin_sum: f64,
}

/// The sums of Table I for any n: for each pair of links j < k, the sums over the plan
/// of cos and sin of θ_k − θ_j = q_{j+1} + … + q_k (so for n = 2 they are Σcos q_2 and
/// Σsin q_2, for n = 3 also Σcos q_3, Σcos(q_2+q_3), …).
pub fn table1_sums(plan: &Plan) -> Vec<Table1Sum> {
    let n = plan.n();
    let mut out = Vec::new();
    for j in 1..n {
        for k in j + 1..=n {
            let (mut c, mut s) = (0.0, 0.0);
            for q in plan.poses() {
                let a: f64 = q[j..k].iter().sum();
                c += a.cos();
                s += a.sin();
            }
            out.push(Table1Sum {
                joints: (j + 1..=k).collect(),
                cos_sum: c,
                sin_sum: s,
            });
        }
    }
    out
}
