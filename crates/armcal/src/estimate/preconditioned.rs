//! Gauss–Newton for many fits of one plan (the trials of a Monte Carlo), with each
//! linear step solved by CGLS preconditioned by one fixed QR factor instead of a QR
//! per step.
//!
//! Every trial fits the same poses, and its whitened Jacobian J̃ stays within O(σ) of
//! J̃* = J̃(q, π*), whose triangular factor R* (J̃* = Q*R*) is computed once. With R* as
//! a right preconditioner the operator J̃·R*⁻¹ has singular values 1 + O(‖J̃ − J̃*‖/σ_min(J̃*)),
//! so CGLS (conjugate gradients on the normal equations of min_z ‖J̃R*⁻¹z − r̃‖, run
//! on the products J̃t and J̃ᵀs, never forming J̃ᵀJ̃; Björck, *Numerical Methods for
//! Least Squares Problems*, §7.4) converges to working accuracy in a few iterations.
//! Each costs two products with J̃ and two triangular solves, O(m·d·p), against the
//! O(m·d·p²) of a QR factorisation. The preconditioned operator is close to orthogonal,
//! so nothing is lost to the squared condition number of the normal equations.
//!
//! An inexact inner solve changes the path of the iteration, not where it stops: the
//! CGLS step vanishes exactly when J̃ᵀr̃ = 0, the stationarity condition of the
//! least-squares problem, so the estimate is that of [`fit`](super::iterative::fit) to
//! within the same step tolerance.
//!
//! CGLS stops when the preconditioned gradient g = R*⁻ᵀJ̃ᵀs has fallen by √ε, or
//! when it is so small that what it leaves of the step cannot matter to the stopping
//! rule: the error of z = R*δ is about ‖g‖ (J̃R*⁻¹ is nearly orthogonal), so the error
//! of the scaled step S·δ is at most ‖S·R*⁻¹‖_F·‖g‖, and CGLS stops once that is a
//! tenth of the step tolerance. (Near the optimum J̃ᵀr̃ is at rounding level and no
//! relative reduction is attainable; this floor ends the solve there.) A step whose
//! CGLS reaches neither within p iterations (a Jacobian far from J̃*) is solved by QR
//! of J̃ instead.

use nalgebra::{DMatrix, DVector};

use crate::error::{DataError, Error, Result};
use crate::estimate::identification::{IterativeOptions, Termination, TerminationReport};
use crate::information::matrix::WhitenedSystem;
use crate::model::calibration_model::CalibrationModel;
use crate::model::observation_noise::ObservationNoise;
use crate::model::plan::Plan;

/// Relative tolerance of one CGLS solve on the preconditioned gradient ‖R*⁻ᵀJ̃ᵀs‖:
/// √ε. The outer iteration's error then contracts by at least this factor per step on
/// top of Gauss–Newton's own rate (an inexact Newton method with forcing term √ε).
const INNER_TOLERANCE: f64 = 1.490_116_119_384_765_6e-8;

/// The fixed factor R* of the whitened Jacobian of a plan at one parameter vector
/// (module docs).
#[derive(Debug, Clone)]
pub(crate) struct Preconditioner {
    r: DMatrix<f64>,
    /// ‖S·R*⁻¹‖_F, S = diag of the layout's scales.
    scaled_inverse_norm: f64,
}

impl Preconditioner {
    /// R* from the QR factorisation of J̃(plan, π*); `None` when the plan has fewer rows
    /// than parameters or R* is singular (the plan does not identify π).
    pub(crate) fn at<M: CalibrationModel + ?Sized>(
        model: &M,
        plan: &Plan,
        params: &[f64],
        noise: Option<&ObservationNoise>,
    ) -> Result<Option<Preconditioner>, DataError> {
        let p = params.len();
        let rows = plan.m() * model.obs_dim();
        if rows < p {
            return Ok(None);
        }
        let mut system = WhitenedSystem::new(rows, p);
        system.fill(model, plan, params, None, noise)?;
        let r = system.jacobian.qr().r();
        let Some(rinv) = r.solve_upper_triangular(&DMatrix::identity(p, p)) else {
            return Ok(None);
        };
        let scales = model.scales();
        let scaled_inverse_norm = rinv
            .row_iter()
            .zip(&scales)
            .map(|(row, s)| s * s * row.norm_squared())
            .sum::<f64>()
            .sqrt();
        Ok(scaled_inverse_norm
            .is_finite()
            .then_some(Preconditioner { r, scaled_inverse_norm }))
    }

    /// (J̃*ᵀJ̃*)⁻¹ = R*⁻¹R*⁻ᵀ, the inverse information at π* (16), from the factor.
    pub(crate) fn inverse_gram(&self) -> Option<DMatrix<f64>> {
        let p = self.r.nrows();
        let rinv = self.r.solve_upper_triangular(&DMatrix::identity(p, p))?;
        Some(&rinv * rinv.transpose())
    }
}

/// min_δ ‖Jδ − r‖ by CGLS on J·R⁻¹ (module docs); `None` when the preconditioned
/// gradient fell neither to [`INNER_TOLERANCE`] of its start nor to `floor` within p
/// iterations.
fn cgls(j: &DMatrix<f64>, r: &DVector<f64>, pre: &DMatrix<f64>, floor: f64) -> Option<DVector<f64>> {
    let p = j.ncols();
    let mut z = DVector::zeros(p);
    let mut s = r.clone();
    let mut g = j.tr_mul(&s);
    if !pre.tr_solve_upper_triangular_mut(&mut g) {
        return None;
    }
    let g0 = g.norm();
    if g0 <= floor {
        return Some(z);
    }
    let stop = (INNER_TOLERANCE * g0).max(floor);
    let mut direction = g.clone();
    let mut gamma = g0 * g0;
    let mut t = DVector::zeros(p);
    let mut jt = DVector::zeros(j.nrows());
    for _ in 0..p.max(1) {
        t.copy_from(&direction);
        if !pre.solve_upper_triangular_mut(&mut t) {
            return None;
        }
        jt.gemv(1.0, j, &t, 0.0);
        let curvature = jt.norm_squared();
        if curvature == 0.0 || !curvature.is_finite() {
            return None;
        }
        let alpha = gamma / curvature;
        z.axpy(alpha, &direction, 1.0);
        s.axpy(-alpha, &jt, 1.0);
        g.gemv_tr(1.0, j, &s, 0.0);
        if !pre.tr_solve_upper_triangular_mut(&mut g) {
            return None;
        }
        let next = g.norm_squared();
        if next.sqrt() <= stop {
            return pre.solve_upper_triangular_mut(&mut z).then_some(z);
        }
        direction.axpy(1.0, &g, next / gamma);
        gamma = next;
    }
    None
}

/// min_δ ‖Jδ − r‖ by QR of J, the fallback of [`cgls`].
fn qr_step(j: &DMatrix<f64>, r: &DVector<f64>) -> Option<DVector<f64>> {
    let p = j.ncols();
    let qr = j.clone().qr();
    let mut b = r.clone();
    qr.q_tr_mul(&mut b);
    qr.r().solve_upper_triangular(&b.rows(0, p).into_owned())
}

/// Gauss–Newton from `start` with CGLS steps preconditioned by `pre` (module docs),
/// with the tolerance of [`fit`](super::iterative::fit): τ = `step_tolerance`·
/// [`CalibrationModel::length_scale`] on the scaled step size ‖δ_k‖ = max_j s_j·|δ_j|.
/// It stops when ‖δ_k‖ ≤ τ, or when the error the step leaves is below τ by the
/// a-posteriori bound of a linearly convergent iteration, ‖π_{k+1} − π̂‖ ≤
/// ‖δ_k‖·ρ/(1 − ρ) with the observed rate ρ = ‖δ_k‖/‖δ_{k−1}‖ < ½ (Gauss–Newton
/// converges linearly near a non-zero-residual optimum, at a rate of the order of the
/// noise): that saves the evaluation that would only confirm convergence. The
/// report's RSS is the whitened RSS at the start of the last step. For callers that
/// have checked the shapes and the plan's rank (a Monte Carlo trial). `at_start`, when
/// given, is the plan's system at `start` without observations
/// ([`WhitenedSystem::start_from`]): the first step then reuses its J̃ (trials that
/// share a plan and a start, with no encoder noise, share that Jacobian).
pub(crate) fn iterate_preconditioned<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    observations: &[f64],
    noise: Option<&ObservationNoise>,
    options: &IterativeOptions,
    start: &[f64],
    pre: &Preconditioner,
    at_start: Option<&WhitenedSystem>,
) -> Result<(Vec<f64>, TerminationReport)> {
    let scales = model.scales();
    let mut params = start.to_vec();
    let tolerance = options.step_tolerance * model.length_scale();
    let floor = 0.1 * tolerance / pre.scaled_inverse_norm;
    let mut system = WhitenedSystem::new(plan.m() * model.obs_dim(), params.len());
    let mut report = TerminationReport {
        termination: Termination::MaxIterations,
        iterations: 0,
        final_step: f64::INFINITY,
        rss: f64::INFINITY,
    };
    let mut previous: Option<f64> = None;
    for it in 1..=options.max_iterations {
        match at_start.filter(|_| it == 1) {
            Some(first) => system.start_from(first, model, plan, &params, observations, noise)?,
            None => system.fill(model, plan, &params, Some(observations), noise)?,
        }
        report.iterations = it;
        report.rss = system.residual.norm_squared();
        let step = cgls(&system.jacobian, &system.residual, &pre.r, floor)
            .or_else(|| qr_step(&system.jacobian, &system.residual))
            .filter(|s| s.iter().all(|v| v.is_finite()));
        let Some(step) = step else {
            report.termination = Termination::Diverged;
            break;
        };
        let size = step.iter().zip(&scales).map(|(v, s)| (v * s).abs()).fold(0.0, f64::max);
        for (a, dv) in params.iter_mut().zip(step.iter()) {
            *a += dv;
        }
        report.final_step = size;
        // The error left after this step, estimated from the contraction of the last
        // two (module docs); the step itself when there is no rate yet.
        let left = match previous {
            Some(before) if size < 0.5 * before => size * (size / before) / (1.0 - size / before),
            _ => size,
        };
        if size <= tolerance || left <= tolerance {
            report.termination = Termination::Converged;
            break;
        }
        previous = Some(size);
    }
    if !report.was_successful() {
        return Err(Error::NotConverged(Box::new(report)));
    }
    Ok((params, report))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::iterative::fit;
    use crate::model::planar::arm::{PlanarArm, PlanarArmSpec};
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    /// The estimate of a trial (from π*, preconditioned steps, the a-posteriori stop)
    /// is the estimate of Gauss–Newton from the nominal model with QR steps, to the
    /// step tolerance: under isotropic noise, correlated noise and encoder noise (the
    /// per-pose whitening), and with a preconditioner taken far from the data's
    /// parameters (slow CGLS, the QR fallback); a trial that reuses the plan's system at
    /// π* is the same trial, bit for bit.
    #[test]
    fn trial_estimate_is_the_nominal_start_estimate() {
        let arm = PlanarArm::new(PlanarArmSpec {
            lengths: vec![260.0, 180.0, 120.0],
            ..PlanarArmSpec::default()
        })
        .unwrap();
        let rows: Vec<Vec<f64>> = (0..30)
            .map(|i| (0..3).map(|j| ((i * 3 + j) as f64 * 1.7).sin() * 3.0).collect())
            .collect();
        let plan = Plan::from_rows(3, &rows).unwrap();
        let truth = vec![0.001, -0.002, 0.0005, 0.3, -0.2, 0.1];
        let far = vec![0.2, -0.3, 0.25, 40.0, -30.0, 25.0];
        let correlated = ObservationNoise {
            device: nalgebra::DMatrix::from_row_slice(2, 2, &[1e-4, 4e-5, 4e-5, 2e-4]),
            joint_sigma: vec![0.0; 3],
        };
        let encoders = ObservationNoise {
            joint_sigma: vec![1e-4, 2e-4, 1e-4],
            ..ObservationNoise::isotropic(0.01, 2, 3)
        };
        let options = IterativeOptions::default();
        let tolerance = options.step_tolerance * arm.length_scale();
        let scales = arm.scales();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
        for noise in [ObservationNoise::isotropic(0.01, 2, 3), correlated, encoders] {
            let l = noise.device.clone().cholesky().unwrap().l();
            for at in [&truth, &far] {
                let pre = Preconditioner::at(&arm, &plan, at, Some(&noise)).unwrap().unwrap();
                for _ in 0..5 {
                    let mut y = vec![];
                    let mut f = [0.0; 2];
                    for q in plan.poses() {
                        arm.predict(q, &truth, &mut f);
                        let e: [f64; 2] = [StandardNormal.sample(&mut rng), StandardNormal.sample(&mut rng)];
                        y.push(f[0] + l[(0, 0)] * e[0]);
                        y.push(f[1] + l[(1, 0)] * e[0] + l[(1, 1)] * e[1]);
                    }
                    let nominal = fit(&arm, &plan, &y, Some(&noise), None, &options).unwrap().params;
                    let (trial, report) =
                        iterate_preconditioned(&arm, &plan, &y, Some(&noise), &options, &truth, &pre, None).unwrap();
                    assert!(report.was_successful());
                    // The system at π* computed once and reused: the same trial, bit for
                    // bit (for a noise without encoder noise, the only kind it serves).
                    if !noise.has_joint_noise() {
                        let mut at_start = WhitenedSystem::new(plan.m() * 2, 6);
                        at_start.fill(&arm, &plan, &truth, None, Some(&noise)).unwrap();
                        let (again, _) = iterate_preconditioned(
                            &arm,
                            &plan,
                            &y,
                            Some(&noise),
                            &options,
                            &truth,
                            &pre,
                            Some(&at_start),
                        )
                        .unwrap();
                        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                        assert_eq!(bits(&again), bits(&trial));
                    }
                    for j in 0..6 {
                        let gap = (trial[j] - nominal[j]).abs() * scales[j];
                        assert!(gap <= tolerance, "parameter {j}: {gap:e} > {tolerance:e}");
                    }
                }
            }
        }
    }

    /// CGLS with the exact factor of J itself solves in one step, to rounding; with the
    /// factor of a perturbed J it matches the QR solution to its tolerance: the error
    /// of z = Rδ is about ‖g‖ ≤ √ε·‖g₀‖ ≈ √ε·‖z‖ (4√ε allows for the perturbation).
    #[test]
    fn cgls_matches_qr() {
        let j = DMatrix::from_fn(12, 4, |i, k| {
            ((i * 7 + k * 3) % 11) as f64 - 5.0 + if i == k { 9.0 } else { 0.0 }
        });
        let r = DVector::from_fn(12, |i, _| (i as f64).sin());
        let exact = qr_step(&j, &r).unwrap();
        let own = j.clone().qr().r();
        let perturbed = (&j + DMatrix::from_fn(12, 4, |i, k| 1e-3 * ((i + 2 * k) as f64).cos()))
            .qr()
            .r();
        for (pre, tolerance) in [(own, 1e-13), (perturbed, 4.0 * INNER_TOLERANCE)] {
            let x = cgls(&j, &r, &pre, 0.0).unwrap();
            assert!((&x - &exact).norm() <= tolerance * exact.norm(), "{x} vs {exact}");
        }
    }

    /// A zero right-hand side gives a zero step, the stationarity test of the module docs.
    #[test]
    fn cgls_step_vanishes_at_a_stationary_point() {
        let j = DMatrix::from_fn(6, 2, |i, k| (i + 1) as f64 * if k == 0 { 1.0 } else { -0.5 } + k as f64);
        // r orthogonal to the columns of J: Jᵀr = 0.
        let qr = j.clone().qr();
        let mut r = DVector::zeros(6);
        r[5] = 1.0;
        let q = qr.q();
        let r = &r - &q * (q.transpose() * &r);
        let x = cgls(&j, &r, &qr.r(), 0.0).unwrap();
        assert!(x.norm() <= 1e-14, "{x}");
    }
}
