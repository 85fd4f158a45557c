//! The iterative estimator: the paper's Steps 1–5 (§III, eqs. (6)–(11)), Gauss–Newton
//! from the nominal model, written once for every [`CalibrationModel`]. It whitens each
//! pose's rows under a noise model (generalised least squares) and weights them for
//! the robust estimator; the planar arm's `identify_iterative` is this estimator with
//! the planar diagnostics around it.

use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::{DMatrix, DVector};

use crate::error::{DataError, Error, Result};
use crate::estimate::identification::{
    check_inputs, check_plausible, finish, Identification, IterativeOptions, Method, Termination, TerminationReport,
};
use crate::estimate::prior::Prior;
use crate::information::matrix::{plan_factor, PlanFactor, WhitenedSystem, CHUNK_POSES};
use crate::information::Covariance;
use crate::linalg::{LsAccumulator, LsFactor};
use crate::model::calibration_model::CalibrationModel;
use crate::model::observation_noise::ObservationNoise;
use crate::model::plan::{Measurements, Plan};
use crate::model::planar::arm::PlanarArm;

/// The generic least-squares fit of a [`CalibrationModel`] to observations.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The estimate π̂, in the layout's order.
    pub params: Vec<f64>,
    /// The residuals y_i ⊖ f(q_i, π̂), m·d values pose by pose (not whitened).
    pub residuals: Vec<f64>,
    /// Σ‖y_i − f(q_i, π̂)‖².
    pub rss: f64,
    /// The whitened (and weighted) residual sum of squares of the last linear solve.
    pub weighted_rss: f64,
    /// The scale s = √(RSS_w/(m·d − p)) (σ̂ without a noise model; ≈ 1 with a right
    /// one); `None` without redundancy.
    pub sigma_hat: Option<f64>,
    /// M⁻¹ = (Σ J̃ᵢᵀJ̃ᵢ)⁻¹ at π̂, from the QR factor of the stacked rows of the last
    /// Gauss–Newton step, whose linearisation point π̂ − δ differs from π̂ by that
    /// converged step (max_j s_j·|δ_j| ≤ `step_tolerance`·L, 1.8·10⁻¹² L by default):
    /// M⁻¹ then differs from its value at π̂ by O(‖δ‖), far below its own rounding.
    pub inverse_information: Option<DMatrix<f64>>,
    /// The covariance of π̂: s²·M⁻¹ (16).
    pub covariance: Option<DMatrix<f64>>,
    /// How the iteration ended.
    pub report: TerminationReport,
    /// The squared condition number (σ_max/σ_min)² of the whitened Jacobian at the
    /// nominal π = 0 with unit columns ([`PlanFactor::condition_number`]), read from the
    /// first step's factor, which is the rank check's; `None` when the fit did not
    /// compute it (a weighted fit, a prior's).
    pub nominal_condition: Option<f64>,
}

/// The residuals y_i ⊖ f(q_i, π) of every pose, m·d values pose by pose (not whitened):
/// a chunk of [`CHUNK_POSES`] poses at a time, the chunks in parallel (each pose's
/// residual is its own, so they are the same whatever the number of threads); stopped
/// with [`Error::Cancelled`] within a chunk once `cancel` is set.
pub(crate) fn residuals_of<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    observations: &[f64],
    params: &[f64],
    cancel: &AtomicBool,
) -> Result<Vec<f64>> {
    use rayon::prelude::*;
    let d = model.obs_dim().max(1);
    let mut residuals = vec![0.0; plan.m() * d];
    residuals
        .par_chunks_mut(CHUNK_POSES * d)
        .enumerate()
        .try_for_each(|(c, out)| {
            if cancel.load(Ordering::Relaxed) {
                return Err(Error::Cancelled);
            }
            let k = out.len() / d;
            let first = c * CHUNK_POSES;
            let n = plan.n();
            let mut f = vec![0.0; k * d];
            model.predict_many(&plan.as_flat()[first * n..(first + k) * n], params, &mut f);
            for (local, (r, f)) in out.chunks_exact_mut(d).zip(f.chunks_exact(d)).enumerate() {
                let i = first + local;
                model.residual(&observations[i * d..(i + 1) * d], f, r);
            }
            Ok(())
        })?;
    Ok(residuals)
}

/// Checks the shapes handed to a generic algorithm: n angles per pose, m·d
/// observations, m weights.
pub(crate) fn check_lengths<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    observations: &[f64],
    weights: Option<&[f64]>,
) -> Result<(), DataError> {
    let m = plan.m();
    if m == 0 {
        return Err(DataError::Empty);
    }
    if plan.n() != model.dof() {
        return Err(DataError::PoseWidth {
            pose: 1,
            expected: model.dof(),
            found: plan.n(),
        });
    }
    let need = |field, expected: usize, found: usize| {
        if expected == found {
            Ok(())
        } else {
            Err(DataError::Length { field, expected, found })
        }
    };
    need("observations", m * model.obs_dim(), observations.len())?;
    if let Some(w) = weights {
        need("weights", m, w.len())?;
    }
    Ok(())
}

/// Gauss–Newton (Steps 1–5) for any model: start from π = 0 (the nominal robot); at
/// the current estimate form the whitened rows J̃ᵢ and residuals r̃ᵢ = L⁻¹(yᵢ − f(qᵢ, π))
/// of every pose, weighted by √wᵢ; solve min ‖J̃δ − r̃‖ by QR (11); π ← π + δ; stop when
/// max_j s_j·|δ_j| ≤ `step_tolerance`·[`CalibrationModel::length_scale`]. The plan must
/// identify every parameter: a rank-deficient stack is refused with the combinations it
/// cannot see ([`Error::RankDeficient`]). `observations` holds m·d values, pose by pose.
/// The rows are streamed a chunk of poses at a time into the QR factor, so memory does
/// not grow with m beyond the data itself.
pub fn fit<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    observations: &[f64],
    noise: Option<&ObservationNoise>,
    weights: Option<&[f64]>,
    options: &IterativeOptions,
) -> Result<Fit> {
    fit_with(
        model,
        plan,
        observations,
        noise,
        weights,
        options,
        &AtomicBool::new(false),
    )
}

/// [`fit`], stopped with [`Error::Cancelled`] within one chunk of poses once `cancel` is
/// set (Ctrl-C).
pub fn fit_with<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    observations: &[f64],
    noise: Option<&ObservationNoise>,
    weights: Option<&[f64]>,
    options: &IterativeOptions,
    cancel: &AtomicBool,
) -> Result<Fit> {
    options.validate()?;
    check_lengths(model, plan, observations, weights)?;
    if weights.is_some() {
        // The rank is the plan's, whatever the weights (a zero weight is an outlier).
        let zero = vec![0.0; model.layout().len()];
        if let Some(verdict) = plan_factor(model, plan, &zero, noise, cancel)?.deficiency(model) {
            return Err(Error::RankDeficient(Box::new(verdict)));
        }
        return gauss_newton(
            model,
            plan,
            observations,
            noise,
            weights,
            None,
            options,
            cancel,
            |_, _| Ok(()),
        );
    }
    // Unweighted, the first step's rows are the plan's at π = 0: its factor gives the
    // rank verdict and the condition number, without a pass of its own.
    let mut nominal = None;
    let mut fit = gauss_newton(
        model,
        plan,
        observations,
        noise,
        None,
        None,
        options,
        cancel,
        |first, condition| {
            // A well-conditioned factor is of full rank by a bound; the SVD's verdict
            // otherwise.
            if !first.full_rank_by(condition, &model.scales()) {
                if let Some(verdict) = first.deficiency(model) {
                    return Err(Error::RankDeficient(Box::new(verdict)));
                }
            }
            nominal = Some(condition);
            Ok(())
        },
    )?;
    fit.nominal_condition = nominal;
    Ok(fit)
}

/// The maximum a posteriori fit under a zero-mean Gaussian `prior` (`estimate::prior`,
/// docs/theory.md §8): Gauss–Newton on the whitened rows with the prior's rows
/// appended. The plan must identify the parameters without a prior (the stacked system
/// then has full rank); `covariance` is the posterior (J̃ᵀJ̃ + Λ⁻¹)⁻¹ at π̂, with σ as
/// the noise model states it (no rescaling by σ̂), and `sigma_hat` is `None`.
pub fn fit_map_with<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    observations: &[f64],
    noise: Option<&ObservationNoise>,
    prior: &Prior,
    options: &IterativeOptions,
    cancel: &AtomicBool,
) -> Result<Fit> {
    options.validate()?;
    check_lengths(model, plan, observations, None)?;
    let free = crate::model::subset::Subset {
        model,
        kept: prior.free(),
    };
    if !free.kept.is_empty() {
        let zero = vec![0.0; free.kept.len()];
        if let Some(verdict) = plan_factor(&free, plan, &zero, noise, cancel)?.deficiency(&free) {
            return Err(Error::RankDeficient(Box::new(verdict)));
        }
    }
    gauss_newton(
        model,
        plan,
        observations,
        noise,
        None,
        Some(prior),
        options,
        cancel,
        |_, _| Ok(()),
    )
}

/// What a Gauss–Newton iteration solves: the model, the plan and its observations, the
/// noise model, the weights and the prior.
struct System<'a, M: CalibrationModel + ?Sized> {
    model: &'a M,
    plan: &'a Plan,
    observations: &'a [f64],
    noise: Option<&'a ObservationNoise>,
    weights: Option<&'a [f64]>,
    prior: Option<&'a Prior>,
}

/// The normal equations of one step, G·δ = g with G = J̃ᵀJ̃ and g = J̃ᵀr̃, and r̃ᵀr̃.
struct NormalEquations {
    gram: DMatrix<f64>,
    rhs: DVector<f64>,
    rss: f64,
}

/// Poses per chunk of a fit's steps, each chunk's rows filled, factored (or summed into
/// the normal equations) by one thread: a few hundred kilobytes of rows, which stay in
/// cache, and so little a thread that the memory grows with the data alone.
const FIT_CHUNK_POSES: usize = 512;

/// How a step was solved, kept for the last step's M⁻¹.
enum Solver {
    /// The QR factor of the stacked rows: M⁻¹ = R⁻¹R⁻ᵀ.
    Qr(LsFactor<f64>),
    /// The Cholesky factor of the normal equations' G: M⁻¹ = G⁻¹.
    Normal(nalgebra::Cholesky<f64, nalgebra::Dyn>),
}

impl Solver {
    /// M⁻¹ of the step's rows.
    fn inverse(self) -> Option<DMatrix<f64>> {
        match self {
            Solver::Qr(factor) => factor.inverse_gram(),
            Solver::Normal(chol) => Some(chol.inverse()),
        }
    }
}

/// The largest squared condition number (σ_max/σ_min)² of the first step's whitened
/// Jacobian with unit columns for which the later steps solve the normal equations
/// rather than a QR factor: their relative error is then at most about 10⁶·ε ≈ 10⁻¹⁰
/// (Cholesky's error grows with the condition of the equilibrated G, van der Sluis),
/// which changes neither the iteration's fixed point J̃ᵀr̃ = 0 nor, beyond 10⁻¹⁰ of
/// itself, the covariance G⁻¹.
const NORMAL_EQUATIONS_CONDITION: f64 = 1e6;

impl<M: CalibrationModel + ?Sized> System<'_, M> {
    /// The results of `each` on every chunk of [`FIT_CHUNK_POSES`] poses, its rows (whitened,
    /// weighted by √w_i, with their residuals) filled at `params`, given with their
    /// count: the chunks in parallel when there are several (their partition and
    /// order fixed by the plan alone, so the results do not depend on the threads).
    fn chunks<T: Send>(
        &self,
        params: &[f64],
        cancel: &AtomicBool,
        each: impl Fn(&WhitenedSystem, usize) -> T + Sync,
    ) -> Result<Vec<T>> {
        use rayon::prelude::*;
        let d = self.model.obs_dim();
        let p = params.len();
        let m = self.plan.m();
        // A chunk of poses at a time: memory O(chunk·d·p + p²) a thread, whatever m.
        let chunk = FIT_CHUNK_POSES.min(m).max(1);
        let fill = |rows: &mut WhitenedSystem, start: usize| -> Result<T> {
            if cancel.load(Ordering::Relaxed) {
                return Err(Error::Cancelled);
            }
            let poses = start..(start + chunk).min(m);
            let k = poses.len();
            rows.fill_poses(
                self.model,
                self.plan,
                poses,
                params,
                Some(self.observations),
                self.noise,
            )?;
            if let Some(w) = self.weights {
                for local in 0..k * d {
                    let s = w[start + local / d].sqrt();
                    rows.jacobian.row_mut(local).scale_mut(s);
                    rows.residual[local] *= s;
                }
            }
            Ok(each(rows, k * d))
        };
        let starts: Vec<usize> = (0..m).step_by(chunk).collect();
        if starts.len() <= 1 {
            return Ok(vec![fill(&mut WhitenedSystem::new(chunk * d, p), 0)?]);
        }
        starts
            .par_iter()
            .map_init(|| WhitenedSystem::new(chunk * d, p), |rows, &start| fill(rows, start))
            .collect()
    }

    /// The QR factor of the stacked rows at `params` (and the prior's rows): each chunk
    /// its own factor, joined in the plan's order ([`LsAccumulator::push_factor`]).
    fn factor(&self, params: &[f64], cancel: &AtomicBool) -> Result<LsFactor<f64>> {
        let p = params.len();
        let mut pieces = self.chunks(params, cancel, |rows, n| {
            let mut acc = LsAccumulator::<f64>::with_rows_hint(p, n);
            acc.push_rows(rows.jacobian.rows(0, n), rows.residual.rows(0, n));
            acc
        })?;
        let mut acc = if pieces.len() == 1 {
            pieces.remove(0)
        } else {
            let mut acc = LsAccumulator::<f64>::with_rows_hint(p, (pieces.len() + 1) * p);
            for piece in pieces {
                acc.push_factor(&piece.finish());
            }
            acc
        };
        if let Some(prior) = self.prior {
            prior.push_rows(params, &mut acc);
        }
        Ok(acc.finish())
    }

    /// The normal equations at `params`, the chunks' sums added in the plan's order
    /// (no prior: its fits keep QR).
    fn normal(&self, params: &[f64], cancel: &AtomicBool) -> Result<NormalEquations> {
        let p = params.len();
        let pieces = self.chunks(params, cancel, |rows, n| {
            // Jᵀ once, so that both products are the blocked kind.
            let j = rows.jacobian.rows(0, n);
            let jt = j.transpose();
            let r = rows.residual.rows(0, n);
            (&jt * j, &jt * r, r.norm_squared())
        })?;
        let mut sum = NormalEquations {
            gram: DMatrix::zeros(p, p),
            rhs: DVector::zeros(p),
            rss: 0.0,
        };
        for (gram, rhs, rss) in pieces {
            sum.gram += gram;
            sum.rhs += rhs;
            sum.rss += rss;
        }
        Ok(sum)
    }
}

/// Gauss–Newton from `start` (π = 0 when `None`), until max_j s_j·|δ_j| ≤
/// `step_tolerance`·L. Every step solves the normal equations G·δ = J̃ᵀr̃ by Cholesky,
/// G = RᵀR, when the first step's squared condition allows it
/// ([`NORMAL_EQUATIONS_CONDITION`], read from that R); otherwise, and always under a
/// prior or when G is not positive definite, δ = R⁻¹c from the QR factor of the
/// whitened rows at π. `first` sees the first step's factor R (Cholesky's or QR's) and
/// its condition number ([`PlanFactor::condition_number`]); its error ends the
/// iteration. Returns π̂,
/// how it ended, and M⁻¹ of the last step's rows (at π̂ − δ, the converged last step).
fn newton<M: CalibrationModel + ?Sized>(
    system: &System<'_, M>,
    options: &IterativeOptions,
    start: Option<&[f64]>,
    cancel: &AtomicBool,
    first: impl FnOnce(&PlanFactor, f64) -> Result<()>,
) -> Result<(Vec<f64>, TerminationReport, Option<DMatrix<f64>>)> {
    let System { model, plan, prior, .. } = *system;
    let scales = model.scales();
    let p = scales.len();
    let mut params = start.map_or_else(|| vec![0.0; p], <[f64]>::to_vec);
    let tolerance = options.step_tolerance * model.length_scale();
    let mut report = TerminationReport {
        termination: Termination::MaxIterations,
        iterations: 0,
        final_step: f64::INFINITY,
        rss: f64::INFINITY,
    };
    let mut first = Some(first);
    // The last step's solver (its M⁻¹ is the fit's), and whether the steps after the
    // first solve the normal equations.
    let mut last = None;
    let mut normal = false;
    for it in 1..=options.max_iterations {
        // The first step tries the normal equations too (without a prior): when their
        // Cholesky factor is well conditioned, it is the QR factor's R up to rounding
        // of relative size ε·κ² ≤ 10⁶·ε, and serves the rank check and the condition
        // number; the QR factor is computed otherwise, from a second pass.
        let from_normal = if normal || (first.is_some() && prior.is_none()) {
            let ne = system.normal(&params, cancel)?;
            ne.gram.cholesky().and_then(|chol| {
                if !normal {
                    let at_start = PlanFactor {
                        r: chol.l().transpose(),
                        rows: plan.m() * model.obs_dim(),
                        m: plan.m(),
                        singular_noise: false,
                    };
                    let condition = at_start.condition_number();
                    if condition > NORMAL_EQUATIONS_CONDITION {
                        return None;
                    }
                    normal = true;
                    if let Some(check) = first.take() {
                        if let Err(e) = check(&at_start, condition) {
                            return Some(Err(e));
                        }
                    }
                }
                let step = chol.solve(&ne.rhs);
                // The residual left by the step: r̃ᵀr̃ − gᵀδ.
                let rss = (ne.rss - ne.rhs.dot(&step)).max(0.0);
                Some(Ok((Some(step), rss, Solver::Normal(chol))))
            })
        } else {
            None
        }
        .transpose()?;
        let (step, rss, solver) = match from_normal {
            Some(s) => s,
            None => {
                let factor = system.factor(&params, cancel)?;
                if let Some(check) = first.take() {
                    let at_start = PlanFactor {
                        r: factor.r.clone(),
                        rows: factor.rows,
                        m: plan.m(),
                        singular_noise: false,
                    };
                    let condition = at_start.condition_number();
                    check(&at_start, condition)?;
                    normal = prior.is_none() && condition <= NORMAL_EQUATIONS_CONDITION;
                }
                (factor.solve(), factor.rss, Solver::Qr(factor))
            }
        };
        report.iterations = it;
        report.rss = rss;
        let Some(step) = step.filter(|s| s.iter().all(|v| v.is_finite())) else {
            report.termination = Termination::Diverged;
            break;
        };
        let size = step.iter().zip(&scales).map(|(v, s)| (v * s).abs()).fold(0.0, f64::max);
        for (a, dv) in params.iter_mut().zip(step.iter()) {
            *a += dv;
        }
        report.final_step = size;
        last = Some(solver);
        if size <= tolerance {
            report.termination = Termination::Converged;
            break;
        }
    }
    match last {
        Some(solver) if report.was_successful() => Ok((params, report, solver.inverse())),
        _ => Err(Error::NotConverged(Box::new(report))),
    }
}

/// The iteration of [`fit`], for callers that have checked the shapes, the options and
/// the rank already (the planar arm's verdict is its own).
fn gauss_newton<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    observations: &[f64],
    noise: Option<&ObservationNoise>,
    weights: Option<&[f64]>,
    prior: Option<&Prior>,
    options: &IterativeOptions,
    cancel: &AtomicBool,
    first: impl FnOnce(&PlanFactor, f64) -> Result<()>,
) -> Result<Fit> {
    let d = model.obs_dim();
    let m = plan.m();
    let system = System {
        model,
        plan,
        observations,
        noise,
        weights,
        prior,
    };
    // M⁻¹ of the last step, at π̂ less that converged step (`Fit::inverse_information`).
    let (params, report, inverse_information) = newton(&system, options, None, cancel, first)?;
    let p = params.len();
    let residuals = residuals_of(model, plan, observations, &params, cancel)?;
    let rss = residuals.iter().map(|r| r * r).sum();
    let dof = (m * d).checked_sub(p).filter(|&v| v > 0);
    if prior.is_some() {
        return Ok(Fit {
            params,
            residuals,
            rss,
            weighted_rss: report.rss,
            sigma_hat: None,
            covariance: inverse_information.clone(),
            inverse_information,
            report,
            nominal_condition: None,
        });
    }
    let sigma_hat = dof.map(|v| (report.rss / v as f64).sqrt());
    let covariance = sigma_hat.and_then(|s| inverse_information.as_ref().map(|mi| mi * (s * s)));
    Ok(Fit {
        params,
        residuals,
        rss,
        weighted_rss: report.rss,
        sigma_hat,
        inverse_information,
        covariance,
        report,
        nominal_condition: None,
    })
}

/// The paper's iterative identification (Steps 1–5) of the planar arm: [`fit`] with the
/// arm as its model (J of (8) evaluated at the corrected model, rows whitened under
/// the robot file's noise model), then the planar diagnostics: plausibility, the
/// residual vectors, σ̂ and the covariance σ̂²(JᵀJ)⁻¹ at the estimate.
pub fn identify_iterative(arm: &PlanarArm, data: &Measurements, options: &IterativeOptions) -> Result<Identification> {
    options.validate()?;
    let info = check_inputs(arm, data)?;
    let n = arm.n();
    let noise = arm.weighted_noise().map(ObservationNoise::from);
    let observations: Vec<f64> = data.observations.clone();
    // The rank verdict is the planar one of check_inputs, with its own message.
    let fit = gauss_newton(
        arm,
        &data.plan,
        &observations,
        noise.as_ref(),
        None,
        None,
        options,
        &AtomicBool::new(false),
        |_, _| Ok(()),
    )?;
    let errors = arm.errors_from_params(&fit.params);
    check_plausible(arm, errors.dl.iter().copied())?;
    let dtheta = fit.params[..n].to_vec();
    // Under a noise model the scale is that of the whitened residuals (≈ 1 when the
    // model is right): s² = RSS_w/(2m − p), RSS_w from the last linear solve.
    let weighted = noise.is_some();
    let dof = (2 * data.m()).saturating_sub(arm.params()).max(1) as f64;
    let s_w2 = fit.weighted_rss / dof;
    let inv = fit.inverse_information;
    let mut result = finish(
        arm,
        data,
        Method::Iterative,
        errors,
        dtheta,
        Some(fit.report),
        info.condition_number(),
        |s2| {
            inv.as_ref()
                .map(|m| Covariance::from_real(n, m * if weighted { s_w2 } else { s2 }))
        },
    )?;
    if let Some(r) = result.report.as_mut() {
        r.rss = result.rss;
    }
    Ok(result)
}
