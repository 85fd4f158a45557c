//! Compensation: joint commands for which the real (identified) arm reaches given
//! targets — inverse kinematics on the calibrated model.
//!
//! For a target t and the identified errors, find q within the joint limits with
//! f(q; ΔΠ̂) = t. With n > 2 joints the solution set is a manifold; among its points the
//! one closest to a reference q_ref is taken (the target's seed, or the middle of the
//! joint ranges): damped Gauss–Newton on the position with a null-space step towards
//! q_ref, Δq = J⁺(t − f) + (I − J⁺J)(q_ref − q), projected onto the joint box, from
//! several starts.

use nalgebra::{DMatrix, DVector};

use crate::arm::{Arm, GeometricErrors};
use crate::information::Covariance;
use crate::kinematics::{identification_jacobian, joint_jacobian, position};

/// One compensated target.
#[derive(Debug, Clone, PartialEq)]
pub struct Command {
    /// The target (x, y).
    pub target: [f64; 2],
    /// The joint command (rad), when the target is reachable.
    pub q: Option<Vec<f64>>,
    /// |f(q) − t| on the identified model.
    pub residual: f64,
    /// Predicted position error at the command from the identification covariance,
    /// √(tr(J·cov·Jᵀ)), when a covariance is known.
    pub predicted_std: Option<f64>,
    /// Why the target cannot be reached, if it cannot.
    pub unreachable: Option<String>,
}

/// Options of the inverse kinematics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompensationOptions {
    /// Accept a command when |f(q) − t| is below this, relative to the arm's reach.
    /// Default 1e3·ε.
    pub tolerance: f64,
    /// Iterations per start.
    pub max_iterations: usize,
    /// Starts besides the reference (spread over the joint box).
    pub extra_starts: usize,
}

impl Default for CompensationOptions {
    fn default() -> Self {
        CompensationOptions {
            tolerance: 1e3 * f64::EPSILON,
            max_iterations: 200,
            extra_starts: 16,
        }
    }
}

/// The reference posture: the middle of each joint's range (0 for an unrestricted joint).
pub fn middle_posture(arm: &Arm) -> Vec<f64> {
    arm.limits()
        .iter()
        .map(|l| if l.is_full() { 0.0 } else { l.middle() })
        .collect()
}

fn project(arm: &Arm, q: &mut [f64]) {
    for (a, l) in q.iter_mut().zip(arm.limits()) {
        if l.is_full() {
            *a = crate::feasible::wrap_pi(*a);
        } else {
            *a = a.clamp(l.min, l.max);
        }
    }
}

fn solve_from(
    arm: &Arm,
    e: &GeometricErrors,
    t: [f64; 2],
    start: &[f64],
    q_ref: &[f64],
    o: &CompensationOptions,
) -> Option<Vec<f64>> {
    let n = arm.n();
    let tol = o.tolerance * arm.reach();
    let mut q = start.to_vec();
    project(arm, &mut q);
    for it in 0..o.max_iterations {
        let f = position(arm, &q, Some(e));
        let r = DVector::from_vec(vec![t[0] - f[0], t[1] - f[1]]);
        let rn = r.norm();
        let j = joint_jacobian(arm, &q, Some(e));
        let jjt = &j * j.transpose();
        // Damped far from the target (robust steps); undamped near it, so that
        // I − J⁺J is an exact projector and the null-space step does not move the tip.
        let far = rn > 1e-3 * arm.reach();
        let chol = |lambda: f64| (&jjt + DMatrix::identity(2, 2) * lambda).cholesky();
        let ch = if far {
            chol(1e-3 * jjt.trace())
        } else {
            chol(0.0).or_else(|| chol(1e-12 * jjt.trace()))
        };
        let ch = ch?;
        let jp = j.transpose() * ch.inverse(); // J⁺
        let mut dq = &jp * &r;
        // Near the target, move along the null space towards the reference.
        if rn < 1e-2 * arm.reach() && n > 2 {
            let dref = DVector::from_iterator(n, q.iter().zip(q_ref).map(|(a, b)| crate::feasible::wrap_pi(b - a)));
            let null = DMatrix::identity(n, n) - &jp * &j;
            dq += null * dref * 0.5;
        }
        for k in 0..n {
            q[k] += dq[k];
        }
        project(arm, &mut q);
        let f = position(arm, &q, Some(e));
        let err = (t[0] - f[0]).hypot(t[1] - f[1]);
        if err <= tol && (dq.norm() < 1e-12 || n <= 2 || it > 20) {
            return Some(q);
        }
    }
    let f = position(arm, &q, Some(e));
    ((t[0] - f[0]).hypot(t[1] - f[1]) <= tol).then_some(q)
}

/// Joint commands that put the identified arm on each target. `seeds` (one per target,
/// optional) set the preferred posture; `covariance` (of the identification) gives the
/// predicted accuracy at each command.
pub fn compensate(
    arm: &Arm,
    errors: &GeometricErrors,
    targets: &[[f64; 2]],
    seeds: Option<&[Vec<f64>]>,
    covariance: Option<&Covariance>,
    opts: &CompensationOptions,
) -> Vec<Command> {
    use rand::SeedableRng;
    let mid = middle_posture(arm);
    let base = errors.base.unwrap_or([0.0, 0.0]);
    let reach: f64 = arm.lengths().iter().zip(&errors.dl).map(|(l, d)| l + d).sum();
    targets
        .iter()
        .enumerate()
        .map(|(i, &t)| {
            let q_ref = seeds.and_then(|s| s.get(i)).cloned().unwrap_or_else(|| mid.clone());
            let dist = (t[0] - base[0]).hypot(t[1] - base[1]);
            if dist > reach * (1.0 + 1e-12) {
                return Command {
                    target: t,
                    q: None,
                    residual: dist - reach,
                    predicted_std: None,
                    unreachable: Some(format!(
                        "{dist:.4} from the base, beyond the calibrated reach {reach:.4}"
                    )),
                };
            }
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(i as u64);
            let mut starts = vec![q_ref.clone()];
            for _ in 0..opts.extra_starts {
                starts.push(
                    arm.limits()
                        .iter()
                        .map(|l| crate::feasible::sample_range(&mut rng, l))
                        .collect(),
                );
            }
            let best = starts
                .iter()
                .filter_map(|s| solve_from(arm, errors, t, s, &q_ref, opts))
                .map(|q| {
                    let d: f64 = q
                        .iter()
                        .zip(&q_ref)
                        .map(|(a, b)| crate::feasible::wrap_pi(a - b).powi(2))
                        .sum();
                    (d, q)
                })
                .min_by(|a, b| a.0.total_cmp(&b.0));
            match best {
                Some((_, q)) => {
                    let f = position(arm, &q, Some(errors));
                    let predicted_std = covariance.map(|c| {
                        c.endeffector_variance(&identification_jacobian(arm, &q, errors))
                            .max(0.0)
                            .sqrt()
                    });
                    Command {
                        target: t,
                        residual: (t[0] - f[0]).hypot(t[1] - f[1]),
                        q: Some(q),
                        predicted_std,
                        unreachable: None,
                    }
                }
                None => Command {
                    target: t,
                    q: None,
                    residual: f64::NAN,
                    predicted_std: None,
                    unreachable: Some("no posture within the joint limits reaches it".into()),
                },
            }
        })
        .collect()
}
