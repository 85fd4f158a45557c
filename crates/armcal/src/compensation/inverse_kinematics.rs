//! Inverse kinematics for any [`CalibrationModel`]: the joint coordinates q whose
//! predicted observation f(q, π) is the target, for the identified parameters π.
//!
//! Levenberg–Marquardt on the joint Jacobian J_q = ∂f/∂q: the step δ minimises
//! ‖J_q·δ − (t − f(q))‖² + λ‖δ‖² (solved by QR of [J_q; √λ·I]), q ← clamp(q + δ) to
//! the joint ranges, λ shrinks after a step that lowers the residual and grows after
//! one that does not. It converges to a nearby solution; it does not search for every
//! branch (the planar arm's closed-form branch enumeration does that).

use nalgebra::{DMatrix, DVector};

use crate::error::{DataError, OptionsError, Result};
use crate::model::calibration_model::CalibrationModel;

/// Options of the inverse kinematics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Most iterations.
    pub max_iterations: usize,
    /// Stop when ‖t − f(q)‖ ≤ tolerance·[`CalibrationModel::length_scale`]; default
    /// ε^{3/4} ≈ 1.8e-12.
    pub tolerance: f64,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            max_iterations: 200,
            tolerance: f64::EPSILON.powf(0.75),
        }
    }
}

impl IkOptions {
    /// At least one iteration; a tolerance in [ε, 1).
    pub fn validate(&self) -> Result<(), OptionsError> {
        OptionsError::at_least_one("max_iterations", self.max_iterations)?;
        OptionsError::relative_tolerance("tolerance", self.tolerance)
    }
}

/// The outcome of an inverse kinematics solve.
#[derive(Debug, Clone, PartialEq)]
pub enum IkOutcome {
    /// The target is reached within the tolerance.
    Reached {
        /// The joint coordinates.
        q: Vec<f64>,
        /// ‖t − f(q)‖.
        residual: f64,
        /// Iterations used.
        iterations: usize,
    },
    /// The iteration stopped short: the target is out of reach from this start (or
    /// outside the joint ranges); `q` is the closest point found.
    Unreached {
        /// The closest joint coordinates found.
        q: Vec<f64>,
        /// ‖t − f(q)‖ there.
        residual: f64,
    },
}

impl IkOutcome {
    /// True when the target was reached.
    pub fn was_successful(&self) -> bool {
        matches!(self, IkOutcome::Reached { .. })
    }
}

fn residual<M: CalibrationModel + ?Sized>(model: &M, q: &[f64], params: &[f64], target: &[f64]) -> DVector<f64> {
    let d = model.obs_dim();
    let (mut f, mut r) = (vec![0.0; d], vec![0.0; d]);
    model.predict(q, params, &mut f);
    model.residual(target, &f, &mut r);
    DVector::from_vec(r)
}

/// Solves f(q, π) = `target` from `start` (module docs). Errors: invalid options, or
/// vectors of the wrong length (p parameters, d target coordinates, n joints).
pub fn inverse_kinematics<M: CalibrationModel + ?Sized>(
    model: &M,
    params: &[f64],
    target: &[f64],
    start: &[f64],
    options: &IkOptions,
) -> Result<IkOutcome> {
    options.validate()?;
    let (d, n) = (model.obs_dim(), model.dof());
    for (field, expected, found) in [
        ("params", model.param_count(), params.len()),
        ("target", d, target.len()),
        ("start", n, start.len()),
    ] {
        if expected != found {
            return Err(DataError::Length { field, expected, found }.into());
        }
    }
    let clamp = |q: &mut [f64]| {
        for (a, r) in q.iter_mut().zip(model.joints()) {
            *a = a.clamp(r.min, r.max);
        }
    };
    let mut q = start.to_vec();
    clamp(&mut q);
    let mut r = residual(model, &q, params, target);
    let tol = options.tolerance * model.length_scale();
    let mut lambda: f64 = 1e-3;
    for it in 0..options.max_iterations {
        if r.norm() <= tol {
            return Ok(IkOutcome::Reached {
                residual: r.norm(),
                q,
                iterations: it,
            });
        }
        let mut jq = DMatrix::zeros(d, n);
        model.joint_jacobian(&q, params, jq.as_view_mut());
        let scale = jq.amax().max(f64::MIN_POSITIVE);
        let mut a = DMatrix::zeros(d + n, n);
        a.view_mut((0, 0), (d, n)).copy_from(&jq);
        for j in 0..n {
            a[(d + j, j)] = lambda.sqrt() * scale;
        }
        let mut b = DVector::zeros(d + n);
        b.rows_mut(0, d).copy_from(&r);
        let qr = a.qr();
        let step = qr.r().solve_upper_triangular(&(qr.q().transpose() * b));
        let Some(step) = step else { break };
        let mut trial: Vec<f64> = q.iter().zip(step.iter()).map(|(a, s)| a + s).collect();
        clamp(&mut trial);
        let rt = residual(model, &trial, params, target);
        if rt.norm() < r.norm() {
            q = trial;
            r = rt;
            lambda = (lambda * 0.1).max(1e-15);
        } else {
            lambda *= 10.0;
            if lambda > 1e12 {
                break;
            }
        }
    }
    if r.norm() <= tol {
        return Ok(IkOutcome::Reached {
            residual: r.norm(),
            q,
            iterations: options.max_iterations,
        });
    }
    Ok(IkOutcome::Unreached { residual: r.norm(), q })
}
