//! Forward kinematics (1) and the Jacobians of the planar arm.
//!
//! Link k's orientation is θ_k = Σ_{j≤k} (q_j + Δq_j), and its unit phasor is
//! e^{iθ_k}. The end-effector u = x + i·y = z₀ + Σ_k (l_k + Δl_k)·e^{iθ_k}.
//! The identification Jacobian (7)–(8) is taken with respect to the parameters in the
//! library's order (Δθ_1..Δθ_n, Δl_1..Δl_n, x₀, y₀).

use nalgebra::DMatrix;
use num_complex::Complex64;

use crate::model::planar::arm::PlanarArm;

use crate::model::planar::geometric_errors::GeometricErrors;

use crate::model::planar::noise::NoiseModel;

/// Writes the unit phasors e^{iθ_k} of the link orientations of pose `q` into `out`:
/// e^{iθ_k} = e^{iθ_(k−1)}·e^{iq_k}, one sin/cos per joint of the joint angle itself
/// (small arguments are the fast path of sin/cos); the products add at most n·ε of
/// rounding to each phasor.
pub fn link_phasors_into(q: &[f64], out: &mut [Complex64]) {
    let mut acc = Complex64::new(1.0, 0.0);
    for (o, &a) in out.iter_mut().zip(q) {
        let (s, c) = a.sin_cos();
        acc *= Complex64::new(c, s);
        *o = acc;
    }
}

/// End-effector position of the arm at joint angles `q`, model (1). With `errors`
/// `None` this is the nominal model P₀; otherwise the real arm with lengths l_k + Δl_k,
/// joint offsets Δq_k and base (x₀, y₀).
pub fn position(arm: &PlanarArm, q: &[f64], errors: Option<&GeometricErrors>) -> [f64; 2] {
    let mut theta = 0.0;
    let (mut x, mut y) = match errors.and_then(|e| e.base) {
        Some(b) => (b[0], b[1]),
        None => (0.0, 0.0),
    };
    for k in 0..arm.n() {
        theta += q[k] + errors.map_or(0.0, |e| e.dq[k]);
        let l = arm.lengths()[k] + errors.map_or(0.0, |e| e.dl[k]);
        let (s, c) = theta.sin_cos();
        x += l * c;
        y += l * s;
    }
    [x, y]
}

/// Positions of every link end (the joints and the end-effector), starting at the base:
/// n+1 points. Used to draw postures.
pub fn link_points(arm: &PlanarArm, q: &[f64], errors: Option<&GeometricErrors>) -> Vec<[f64; 2]> {
    let mut theta = 0.0;
    let mut p = errors.and_then(|e| e.base).unwrap_or([0.0, 0.0]);
    let mut pts = vec![p];
    for k in 0..arm.n() {
        theta += q[k] + errors.map_or(0.0, |e| e.dq[k]);
        let l = arm.lengths()[k] + errors.map_or(0.0, |e| e.dl[k]);
        p = [p[0] + l * theta.cos(), p[1] + l * theta.sin()];
        pts.push(p);
    }
    pts
}

/// The identification Jacobian J_i of eqs. (7)–(8): the 2×p matrix of ∂(x, y)/∂Π at pose
/// `q`, evaluated at the errors `at` (the nominal model when `at` is zero):
///
/// ```text
/// ∂x/∂Δθ_k = −(l_k+Δl_k)·sin θ_k    ∂x/∂Δl_k = cos θ_k    ∂x/∂x₀ = 1
/// ∂y/∂Δθ_k =  (l_k+Δl_k)·cos θ_k    ∂y/∂Δl_k = sin θ_k    ∂y/∂y₀ = 1
/// ```
/// The base columns are present when the arm identifies a base offset.
pub fn identification_jacobian(arm: &PlanarArm, q: &[f64], at: &GeometricErrors) -> DMatrix<f64> {
    let n = arm.n();
    let mut j = DMatrix::zeros(2, arm.params());
    let mut theta = 0.0;
    for k in 0..n {
        theta += q[k] + at.dq[k];
        let l = arm.lengths()[k] + at.dl[k];
        let (s, c) = theta.sin_cos();
        j[(0, k)] = -l * s;
        j[(1, k)] = l * c;
        j[(0, n + k)] = c;
        j[(1, n + k)] = s;
    }
    if arm.base_offset() {
        j[(0, 2 * n)] = 1.0;
        j[(1, 2 * n + 1)] = 1.0;
    }
    j
}

/// The joint Jacobian ∂(x, y)/∂q (2×n) of the arm with errors `errors` at pose `q`:
/// column j is Σ_{k≥j} (l_k+Δl_k)·(−sin θ_k, cos θ_k).
pub fn joint_jacobian(arm: &PlanarArm, q: &[f64], errors: Option<&GeometricErrors>) -> DMatrix<f64> {
    let n = arm.n();
    let mut j = DMatrix::zeros(2, n);
    let mut theta = 0.0;
    let mut cols = vec![[0.0; 2]; n];
    for k in 0..n {
        theta += q[k] + errors.map_or(0.0, |e| e.dq[k]);
        let l = arm.lengths()[k] + errors.map_or(0.0, |e| e.dl[k]);
        cols[k] = [-l * theta.sin(), l * theta.cos()];
    }
    let mut acc = [0.0; 2];
    for k in (0..n).rev() {
        acc[0] += cols[k][0];
        acc[1] += cols[k][1];
        j[(0, k)] = acc[0];
        j[(1, k)] = acc[1];
    }
    j
}

/// The position covariance Σ_p = Σ_meas + J_q·diag(σ_q²)·J_qᵀ at pose `q` under the
/// noise model: the device's covariance plus the encoder noise carried through the
/// joint Jacobian (8).
pub fn position_covariance(
    noise: &NoiseModel,
    arm: &PlanarArm,
    q: &[f64],
    errors: Option<&GeometricErrors>,
) -> [[f64; 2]; 2] {
    let mut s = noise.covariance;
    if noise.has_joint_noise() {
        let j = joint_jacobian(arm, q, errors);
        for (k, &sq) in noise.joint_sigma.iter().enumerate() {
            let v = sq * sq;
            s[0][0] += v * j[(0, k)] * j[(0, k)];
            s[0][1] += v * j[(0, k)] * j[(1, k)];
            s[1][1] += v * j[(1, k)] * j[(1, k)];
        }
        s[1][0] = s[0][1];
    }
    s
}
