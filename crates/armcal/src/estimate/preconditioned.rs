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
//! within the step tolerance the caller gives (a Monte Carlo trial's is scaled to the
//! spread it measures, [`Preconditioner::trial_tolerance`]).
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
    /// min_j s_j·σ_j, σ_j = ‖row j of R*⁻¹‖ = √(M⁻¹)_jj: the smallest predicted
    /// standard error, scaled as the step sizes are.
    least_scaled_std: f64,
}

/// The numerical error a Monte Carlo trial may leave in π̂_j, as a fraction of π̂_j's
/// own predicted standard error σ_j: 10⁻⁵ ([`Preconditioner::trial_tolerance`]).
///
/// N trials estimate σ_j to a relative 1/√(2N) (7·10⁻³ at the default 10⁴, 7·10⁻⁵ at
/// the largest N, 10⁸) and the bias to σ_j/√N (10⁻⁴·σ_j at 10⁸). Errors of at most
/// 10⁻⁵·σ_j in every trial move the sample standard deviation by at most a relative
/// 10⁻⁵ and the mean by at most 10⁻⁵·σ_j, below both at every N. A test runs the same
/// trials at `fit`'s tolerance and checks the statistics agree to that bound.
pub(crate) const SPREAD_TOLERANCE: f64 = 1e-5;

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
        let scaled: Vec<f64> = rinv
            .row_iter()
            .zip(&scales)
            .map(|(row, s)| s * s * row.norm_squared())
            .collect();
        let scaled_inverse_norm = scaled.iter().sum::<f64>().sqrt();
        let least_scaled_std = scaled.iter().copied().fold(f64::INFINITY, f64::min).sqrt();
        Ok(scaled_inverse_norm.is_finite().then_some(Preconditioner {
            r,
            scaled_inverse_norm,
            least_scaled_std,
        }))
    }

    /// The scaled step tolerance of a Monte Carlo trial: τ = max(`step_tolerance`·L,
    /// [`SPREAD_TOLERANCE`]·min_j s_j·σ_j). [`SharedFit::iterate`] stops when its
    /// bound on max_j s_j·|π_j − π̂_j| is below τ, so every parameter's numerical error
    /// is at most 10⁻⁵ of its own predicted standard error σ_j (or within `fit`'s
    /// tolerance, whichever is looser). `fit`'s own tolerance, ε^{3/4}·L, is 4·10⁻⁷ of
    /// the smallest σ_j on the UR5 example (2.5·10⁻⁹ mm against 6.9·10⁻³ mm): there
    /// the trials paid a third Jacobian each for digits the statistics cannot show.
    pub(crate) fn trial_tolerance<M: CalibrationModel + ?Sized>(&self, model: &M, options: &IterativeOptions) -> f64 {
        (options.step_tolerance * model.length_scale()).max(SPREAD_TOLERANCE * self.least_scaled_std)
    }

    /// The least-squares step min_δ ‖J̃*δ − r‖ of the Jacobian this factor was taken
    /// from: with J̃* = Q*R*, δ = R*⁻¹Q*ᵀr = R*⁻¹R*⁻ᵀ(J̃*ᵀr), one product with J̃* and
    /// two triangular solves. It is the first CGLS iteration on J̃* (whose preconditioned
    /// operator Q* is orthogonal, so that iteration is exact) without the products that
    /// only confirm it. `None` when a solve fails.
    fn own_step(&self, j: &DMatrix<f64>, r: &DVector<f64>) -> Option<DVector<f64>> {
        let mut step = DVector::zeros(j.ncols());
        step.gemv_tr(1.0, j, r, 0.0);
        (self.r.tr_solve_upper_triangular_mut(&mut step) && self.r.solve_upper_triangular_mut(&mut step))
            .then_some(step)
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
    let mut g = DVector::zeros(p);
    g.gemv_tr(1.0, j, &s, 0.0);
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

/// What many preconditioned fits of one plan share (the trials of a Monte Carlo): the
/// model, the noise, the iteration cap, the factor `pre`, the scaled tolerance and,
/// optionally, the plan's system at the common start.
pub(crate) struct SharedFit<'a, M: ?Sized> {
    pub model: &'a M,
    pub noise: Option<&'a ObservationNoise>,
    /// The iteration cap (`max_iterations`).
    pub options: &'a IterativeOptions,
    pub pre: &'a Preconditioner,
    /// τ on the scaled step size ‖δ_k‖ = max_j s_j·|δ_j|: `fit`'s is
    /// `step_tolerance`·[`CalibrationModel::length_scale`], a trial's
    /// [`Preconditioner::trial_tolerance`].
    pub tolerance: f64,
    /// The plan's system at the start without observations, the one `pre` was factored
    /// from: the first step then reuses its J̃ (trials that share a plan and a start,
    /// with no encoder noise, share that Jacobian) and solves with `pre` directly
    /// ([`WhitenedSystem::residuals_from`], `Preconditioner::own_step`).
    pub at_start: Option<&'a WhitenedSystem>,
    /// A plan and (sin, cos) of its coordinates
    /// ([`pose_trig`](crate::model::calibration_model::pose_trig)): a fit of that very
    /// plan (the same object; the trials without encoder noise) fills its systems
    /// with them ([`WhitenedSystem::fill_with_trig`]), bit for bit the same systems.
    pub trig: Option<(&'a Plan, &'a [(f64, f64)])>,
}

impl<M: CalibrationModel + ?Sized> SharedFit<'_, M> {
    /// A system of the right shape for [`iterate`](Self::iterate) to work in, reused
    /// from one fit to the next.
    pub(crate) fn workspace(&self, plan: &Plan) -> WhitenedSystem {
        WhitenedSystem::new(plan.m() * self.model.obs_dim(), self.model.layout().len())
    }

    /// Gauss–Newton from `start` with CGLS steps preconditioned by `pre` (module
    /// docs), in `system` (from [`workspace`](Self::workspace)). It stops when ‖δ_k‖ ≤
    /// τ, or when the error the step leaves is below τ by the a-posteriori bound of a
    /// linearly convergent iteration, ‖π_{k+1} − π̂‖ ≤ ‖δ_k‖·ρ/(1 − ρ) with the observed
    /// rate ρ = ‖δ_k‖/‖δ_{k−1}‖ < ½ (Gauss–Newton converges linearly near a
    /// non-zero-residual optimum, at a rate of the order of the noise): that saves the
    /// evaluation that would only confirm convergence. The report's RSS is the
    /// whitened RSS at the start of the last step. For callers that have checked the
    /// shapes and the plan's rank (a Monte Carlo trial).
    pub(crate) fn iterate(
        &self,
        plan: &Plan,
        observations: &[f64],
        start: &[f64],
        system: &mut WhitenedSystem,
    ) -> Result<(Vec<f64>, TerminationReport)> {
        let SharedFit {
            model,
            noise,
            options,
            pre,
            tolerance,
            at_start,
            trig,
        } = *self;
        let trig = trig.filter(|(own, _)| std::ptr::eq(*own, plan)).map(|(_, t)| t);
        let scales = model.scales();
        let mut params = start.to_vec();
        let floor = 0.1 * tolerance / pre.scaled_inverse_norm;
        let mut report = TerminationReport {
            termination: Termination::MaxIterations,
            iterations: 0,
            final_step: f64::INFINITY,
            rss: f64::INFINITY,
        };
        let mut previous: Option<f64> = None;
        for it in 1..=options.max_iterations {
            let step = match at_start.filter(|_| it == 1) {
                Some(first) => {
                    system.residuals_from(first, model, plan, &params, observations, noise)?;
                    pre.own_step(&first.jacobian, &system.residual)
                }
                None => {
                    match trig {
                        Some(trig) => system.fill_with_trig(model, plan, trig, &params, Some(observations), noise)?,
                        None => system.fill(model, plan, &params, Some(observations), noise)?,
                    }
                    cgls(&system.jacobian, &system.residual, &pre.r, floor)
                        .or_else(|| qr_step(&system.jacobian, &system.residual))
                }
            };
            report.iterations = it;
            report.rss = system.residual.norm_squared();
            let step = step.filter(|s| s.iter().all(|v| v.is_finite()));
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
}

/// A 3-link planar arm (260, 180, 120) and a 30-pose plan q_ij = 3·wave(k·(3i + j)):
/// the fixture of the tests of the preconditioned fits and of the Monte Carlo.
#[cfg(test)]
pub(crate) fn three_link_fixture(wave: fn(f64) -> f64, k: f64) -> (crate::model::planar::arm::PlanarArm, Plan) {
    use crate::model::planar::arm::{PlanarArm, PlanarArmSpec};
    let arm = PlanarArm::new(PlanarArmSpec {
        lengths: vec![260.0, 180.0, 120.0],
        ..PlanarArmSpec::default()
    })
    .unwrap();
    let rows: Vec<Vec<f64>> = (0..30)
        .map(|i| (0..3).map(|j| wave((i * 3 + j) as f64 * k) * 3.0).collect())
        .collect();
    (arm, Plan::from_rows(3, &rows).unwrap())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::estimate::iterative::fit;
    use crate::model::planar::arm::PlanarArm;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    /// The fits of `arm` under `noise` with `pre`, to `tolerance`, with no shared start.
    fn shared<'a>(
        arm: &'a PlanarArm,
        noise: &'a ObservationNoise,
        options: &'a IterativeOptions,
        pre: &'a Preconditioner,
        tolerance: f64,
    ) -> SharedFit<'a, PlanarArm> {
        SharedFit {
            model: arm,
            noise: Some(noise),
            options,
            pre,
            tolerance,
            at_start: None,
            trig: None,
        }
    }

    /// One fit of `shared`'s kind, in a fresh workspace or in `reused`.
    fn iterate_in(
        shared: &SharedFit<'_, PlanarArm>,
        plan: &Plan,
        y: &[f64],
        start: &[f64],
        reused: Option<&mut WhitenedSystem>,
    ) -> (Vec<f64>, TerminationReport) {
        let mut fresh = shared.workspace(plan);
        shared.iterate(plan, y, start, reused.unwrap_or(&mut fresh)).unwrap()
    }

    /// The estimate of a trial (from π*, preconditioned steps, the a-posteriori stop)
    /// is the estimate of Gauss–Newton from the nominal model with QR steps, to the
    /// step tolerance: under isotropic noise, correlated noise and encoder noise (the
    /// per-pose whitening), and with a preconditioner taken far from the data's
    /// parameters (slow CGLS, the QR fallback); and for a trial that reuses the plan's
    /// system at π* (its first step solved with the factor of that system). A workspace
    /// reused from the fits before gives the same fit, bit for bit.
    #[test]
    fn trial_estimate_is_the_nominal_start_estimate() {
        let (arm, plan) = three_link_fixture(f64::sin, 1.7);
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
        let mut reused = WhitenedSystem::new(plan.m() * 2, 6);
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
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
                    let mut shared = shared(&arm, &noise, &options, &pre, tolerance);
                    let (trial, report) = iterate_in(&shared, &plan, &y, &truth, None);
                    assert!(report.was_successful());
                    let (again, _) = iterate_in(&shared, &plan, &y, &truth, Some(&mut reused));
                    assert_eq!(bits(&again), bits(&trial));
                    let mut trials = vec![trial];
                    // The system at π* computed once and reused, with the factor taken
                    // there (for a noise without encoder noise, the only kind it serves).
                    if !noise.has_joint_noise() && at == &truth {
                        let mut at_start = WhitenedSystem::new(plan.m() * 2, 6);
                        at_start.fill(&arm, &plan, &truth, None, Some(&noise)).unwrap();
                        shared.at_start = Some(&at_start);
                        let (first, _) = iterate_in(&shared, &plan, &y, &truth, None);
                        let (again, _) = iterate_in(&shared, &plan, &y, &truth, Some(&mut reused));
                        assert_eq!(bits(&again), bits(&first));
                        trials.push(first);
                    }
                    for (trial, j) in trials.iter().flat_map(|t| (0..6).map(move |j| (t, j))) {
                        let gap = (trial[j] - nominal[j]).abs() * scales[j];
                        assert!(gap <= tolerance, "parameter {j}: {gap:e} > {tolerance:e}");
                    }
                }
            }
        }
    }

    /// A trial at its own tolerance ([`Preconditioner::trial_tolerance`]) leaves each
    /// parameter within 10⁻⁵ of its predicted standard error σ_j = √(M⁻¹)_jj of the
    /// least-squares optimum (`fit` from the nominal model at its own tolerance), and
    /// it takes fewer Gauss–Newton steps than at `fit`'s tolerance: the looser stop is
    /// used, and it is kept.
    #[test]
    fn a_trial_at_its_tolerance_is_within_a_fraction_of_the_spread() {
        let (arm, plan) = three_link_fixture(f64::cos, 1.3);
        let truth = vec![0.002, -0.001, 0.0015, 0.4, -0.3, 0.2];
        let noise = ObservationNoise::isotropic(0.5, 2, 3);
        let options = IterativeOptions::default();
        let fit_tolerance = options.step_tolerance * arm.length_scale();
        let pre = Preconditioner::at(&arm, &plan, &truth, Some(&noise)).unwrap().unwrap();
        let tolerance = pre.trial_tolerance(&arm, &options);
        assert!(tolerance > 10.0 * fit_tolerance, "{tolerance:e} vs {fit_tolerance:e}");
        let covariance = pre.inverse_gram().unwrap();
        let scales = arm.scales();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let (mut steps, mut fit_steps) = (0, 0);
        for _ in 0..40 {
            let y: Vec<f64> = plan
                .poses()
                .flat_map(|q| {
                    let mut f = [0.0; 2];
                    arm.predict(q, &truth, &mut f);
                    f.map(|v| {
                        let e: f64 = StandardNormal.sample(&mut rng);
                        v + 0.5 * e
                    })
                })
                .collect();
            let optimum = fit(&arm, &plan, &y, Some(&noise), None, &options).unwrap().params;
            let run = |tolerance| {
                iterate_in(
                    &shared(&arm, &noise, &options, &pre, tolerance),
                    &plan,
                    &y,
                    &truth,
                    None,
                )
            };
            let (trial, report) = run(tolerance);
            steps += report.iterations;
            fit_steps += run(fit_tolerance).1.iterations;
            for j in 0..6 {
                let sigma = covariance[(j, j)].sqrt();
                let gap = (trial[j] - optimum[j]).abs();
                let bound = SPREAD_TOLERANCE * sigma + fit_tolerance / scales[j];
                assert!(gap <= bound, "parameter {j}: {gap:e} > {bound:e} (σ = {sigma:e})");
            }
        }
        assert!(
            steps < fit_steps,
            "{steps} steps at the trial tolerance, {fit_steps} at fit's"
        );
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
