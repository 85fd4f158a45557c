//! Synthesis and Monte Carlo for any [`CalibrationModel`], on the one loop of
//! [`monte_carlo`](crate::simulation::trials).
//!
//! A virtual experiment: the robot with parameters π* goes to the commanded poses q_i;
//! the encoders report q_i + ε_q (ε_q ~ N(0, diag σ_q²)); the device measures
//! f(q_i, π*) ⊕ ε with ε ~ N(0, Σ_dev) (by its Cholesky factor). Each trial runs the
//! generic Gauss–Newton iteration with the rows whitened by the noise model, and the
//! spread of π̂ − π* is set beside the prediction M⁻¹ = (Σ J̃ᵢᵀJ̃ᵢ)⁻¹ (16) at π*.
//!
//! The plan's rank is checked once, before the trials, by the QR factor R* of the
//! whitened Jacobian at π*, which also gives M⁻¹ = R*⁻¹R*⁻ᵀ and preconditions every
//! trial's linear steps (`estimate/preconditioned.rs`). Each trial starts from
//! π*: the least-squares optimum it converges to is the one a fit from the nominal
//! model finds (it is unique within O(σ) of π*; a test checks the two agree), and the
//! start saves the iterations that cover the distance from nominal to π*. The spread
//! is that of the estimator, not of its starting point.
//!
//! A trial stops when its numerical error is below 10⁻⁵ of each parameter's predicted
//! standard error (`estimate/preconditioned.rs`, docs/theory.md §7), far below what N
//! trials can resolve, rather than at `fit`'s ε^{3/4}·L: on the UR5 that ends 90 % of
//! the trials one Jacobian earlier (two instead of three Gauss–Newton steps). Without
//! encoder noise every trial fits the commanded plan, whose sines and cosines are
//! computed once ([`pose_trig`]).

use std::sync::atomic::AtomicBool;

use nalgebra::DMatrix;
use rand::Rng;
use rand_distr::StandardNormal;

use crate::error::{DataError, Error, Result};
use crate::estimate::identification::IterativeOptions;
use crate::estimate::preconditioned::{Preconditioner, SharedFit};
use crate::information::matrix::{rank_deficiency, WhitenedSystem};
use crate::model::calibration_model::{pose_trig, CalibrationModel};
use crate::model::observation_noise::ObservationNoise;
use crate::model::plan::Plan;
use crate::simulation::streams::trial_rng;
use crate::simulation::trials::run_trials;

/// Options of a generic Monte Carlo run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModelSimulationOptions {
    /// Trials N (at least 2).
    pub trials: usize,
    /// Seed of the per-trial streams.
    pub seed: u64,
    /// The estimator's options.
    pub iterative: IterativeOptions,
}

impl Default for ModelSimulationOptions {
    fn default() -> Self {
        ModelSimulationOptions {
            trials: 1000,
            seed: 2011,
            iterative: IterativeOptions::default(),
        }
    }
}

/// Empirical statistics of π̂ − π* beside the prediction.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelSimulation {
    /// Trials whose fit succeeded.
    pub trials: usize,
    /// Trials whose fit failed (not converged or rank deficient).
    pub failed: usize,
    /// Mean of π̂_j − π*_j.
    pub bias: Vec<f64>,
    /// Standard deviation of π̂_j over the trials.
    pub std: Vec<f64>,
    /// The predicted standard deviation √(M⁻¹)_jj.
    pub predicted_std: Vec<f64>,
}

/// One virtual experiment (module docs) drawn from `rng`: the reported poses and the
/// m·d observations.
pub fn synthesize_model<M: CalibrationModel + ?Sized, R: Rng + ?Sized>(
    model: &M,
    plan: &Plan,
    truth: &[f64],
    noise: &ObservationNoise,
    rng: &mut R,
) -> Result<(Plan, Vec<f64>)> {
    let exact = exact_observations(model, plan, truth);
    let (reported, obs) = synthesize_from(model, plan, &exact, &device_factor(noise)?, noise, rng)?;
    Ok((reported.unwrap_or_else(|| plan.clone()), obs))
}

/// f(q_i, π*) at every commanded pose: the noise-free experiment, the same in every
/// trial.
fn exact_observations<M: CalibrationModel + ?Sized>(model: &M, plan: &Plan, truth: &[f64]) -> Vec<f64> {
    let d = model.obs_dim();
    let mut exact = vec![0.0; plan.m() * d];
    model.predict_many(plan.as_flat(), truth, &mut exact);
    exact
}

/// The Cholesky factor L of Σ_dev = L·Lᵀ that colours the standard normal draws;
/// Σ_dev = 0 (a noise-free experiment) is its own factor.
fn device_factor(noise: &ObservationNoise) -> Result<DMatrix<f64>> {
    if noise.device.iter().all(|&v| v == 0.0) {
        return Ok(noise.device.clone());
    }
    Ok(noise
        .device
        .clone()
        .cholesky()
        .ok_or(DataError::BadCovariance { pose: 1 })?
        .l())
}

/// The noise of one experiment around its noise-free observations `exact`: per pose,
/// d device draws coloured by `l`, then one encoder draw per joint. The reported poses
/// are `None` when the encoders are exact (σ_q = 0: they report the commanded plan;
/// the draws are made all the same, so that a trial's stream does not depend on σ_q).
fn synthesize_from<M: CalibrationModel + ?Sized, R: Rng + ?Sized>(
    model: &M,
    plan: &Plan,
    exact: &[f64],
    l: &DMatrix<f64>,
    noise: &ObservationNoise,
    rng: &mut R,
) -> Result<(Option<Plan>, Vec<f64>)> {
    let d = model.obs_dim();
    let exact_encoders = !noise.has_joint_noise();
    let mut reported = Vec::with_capacity(if exact_encoders { 0 } else { plan.as_flat().len() });
    let mut obs = vec![0.0; plan.m() * d];
    let (mut e, mut delta) = (vec![0.0; d], vec![0.0; d]);
    for (i, q) in plan.poses().enumerate() {
        for v in e.iter_mut() {
            *v = rng.sample(StandardNormal);
        }
        for k in 0..d {
            delta[k] = (0..=k).map(|c| l[(k, c)] * e[c]).sum::<f64>();
        }
        model.displace(&exact[i * d..(i + 1) * d], &delta, &mut obs[i * d..(i + 1) * d]);
        for (j, &a) in q.iter().enumerate() {
            let s = noise.joint_sigma.get(j).copied().unwrap_or(0.0);
            let eq: f64 = rng.sample(StandardNormal);
            if !exact_encoders {
                reported.push(a + s * eq);
            }
        }
    }
    let reported = (!exact_encoders)
        .then(|| Plan::from_flat(plan.n(), reported))
        .transpose()?;
    Ok((reported, obs))
}

/// Monte Carlo for any model (module docs): N trials on [`trial_rng`] streams, so the
/// result does not depend on the thread count.
pub fn simulate_model<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    truth: &[f64],
    noise: &ObservationNoise,
    options: &ModelSimulationOptions,
    progress: &(dyn Fn(usize) + Sync),
    cancel: &AtomicBool,
) -> Result<ModelSimulation> {
    simulate_to(model, plan, truth, noise, options, progress, cancel, Tolerance::Spread)
}

/// The step tolerance of the trials: scaled to the predicted spread
/// ([`Preconditioner::trial_tolerance`]), or `fit`'s own (the tests' reference).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Tolerance {
    Spread,
    #[cfg(test)]
    Fit,
}

/// [`simulate_model`] with the trials' step tolerance chosen.
fn simulate_to<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    truth: &[f64],
    noise: &ObservationNoise,
    options: &ModelSimulationOptions,
    progress: &(dyn Fn(usize) + Sync),
    cancel: &AtomicBool,
    tolerance: Tolerance,
) -> Result<ModelSimulation> {
    options.iterative.validate()?;
    let p = model.layout().len();
    if truth.len() != p {
        return Err(DataError::Length {
            field: "truth",
            expected: p,
            found: truth.len(),
        }
        .into());
    }
    if options.trials < 2 {
        return Err(crate::error::OptionsError::OutOfRange {
            name: "trials",
            value: options.trials as f64,
            requirement: "at least 2",
        }
        .into());
    }
    if let Some(verdict) = rank_deficiency(model, plan, truth, Some(noise)) {
        return Err(Error::RankDeficient(Box::new(verdict)));
    }
    let singular = || Error::Data(DataError::BadCovariance { pose: 1 });
    let pre = Preconditioner::at(model, plan, truth, Some(noise))?.ok_or_else(singular)?;
    let predicted = pre.inverse_gram().ok_or_else(singular)?;
    let tolerance = match tolerance {
        Tolerance::Spread => pre.trial_tolerance(model, &options.iterative),
        #[cfg(test)]
        Tolerance::Fit => options.iterative.step_tolerance * model.length_scale(),
    };
    let (exact, l) = (exact_observations(model, plan, truth), device_factor(noise)?);
    let predicted_std = (0..p).map(|j| predicted[(j, j)].max(0.0).sqrt()).collect();
    // Every trial starts at π* on the same plan: without encoder noise its whitened
    // Jacobian there is the same for all of them, computed once.
    let at_start = if noise.has_joint_noise() {
        None
    } else {
        let mut system = WhitenedSystem::new(plan.m() * model.obs_dim(), p);
        system.fill(model, plan, truth, None, Some(noise))?;
        Some(system)
    };
    // Without encoder noise every trial fits the commanded plan: its sines and cosines
    // once, not once per trial.
    let trig = (!noise.has_joint_noise()).then(|| pose_trig(plan.as_flat()));
    let shared = SharedFit {
        model,
        noise: Some(noise),
        options: &options.iterative,
        pre: &pre,
        tolerance,
        at_start: at_start.as_ref(),
        trig: trig.as_deref().map(|t| (plan, t)),
    };
    // Per chunk: Σ(π̂ − π*), Σ(π̂ − π*)², successes, failures, and the trials' system.
    let new_state = || (vec![0.0; p], vec![0.0; p], 0usize, 0usize, shared.workspace(plan));
    let (s1, s2, ok, failed) = run_trials(
        options.trials,
        progress,
        cancel,
        new_state,
        |(s1, s2, ok, failed, system), t| {
            let mut rng = trial_rng(options.seed, t as u64);
            let fitted = synthesize_from(model, plan, &exact, &l, noise, &mut rng)
                .and_then(|(reported, obs)| shared.iterate(reported.as_ref().unwrap_or(plan), &obs, truth, system));
            match fitted {
                Ok((estimate, _)) => {
                    for j in 0..p {
                        let e = estimate[j] - truth[j];
                        s1[j] += e;
                        s2[j] += e * e;
                    }
                    *ok += 1;
                }
                Err(_) => *failed += 1,
            }
        },
        |(mut a1, mut a2, aok, af), (s1, s2, ok, failed, _)| {
            for j in 0..p {
                a1[j] += s1[j];
                a2[j] += s2[j];
            }
            (a1, a2, aok + ok, af + failed)
        },
        (vec![0.0; p], vec![0.0; p], 0usize, 0usize),
    )?;
    let nt = ok.max(2) as f64;
    let bias: Vec<f64> = s1.iter().map(|s| s / nt).collect();
    let std = (0..p)
        .map(|j| ((s2[j] - nt * bias[j] * bias[j]) / (nt - 1.0)).max(0.0).sqrt())
        .collect();
    Ok(ModelSimulation {
        trials: ok,
        failed,
        bias,
        std,
        predicted_std,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The same trials at the spread-scaled tolerance and at `fit`'s give the same
    /// statistics to the bound [`SPREAD_TOLERANCE`](crate::estimate::preconditioned)
    /// promises: every trial's estimate is within 10⁻⁵·σ_j of its optimum, so the mean
    /// and the standard deviation move by at most that (plus `fit`'s own tolerance).
    #[test]
    fn the_trial_tolerance_leaves_the_statistics_unchanged() {
        let (arm, plan) = crate::estimate::preconditioned::three_link_fixture(f64::cos, 1.3);
        let truth = vec![0.002, -0.001, 0.0015, 0.4, -0.3, 0.2];
        let noise = ObservationNoise::isotropic(0.5, 2, 3);
        let options = ModelSimulationOptions {
            trials: 400,
            ..ModelSimulationOptions::default()
        };
        let cancel = AtomicBool::new(false);
        let run = |tolerance| simulate_to(&arm, &plan, &truth, &noise, &options, &|_| {}, &cancel, tolerance).unwrap();
        let (spread, fit) = (run(Tolerance::Spread), run(Tolerance::Fit));
        assert_eq!((spread.trials, spread.failed), (400, 0));
        assert_eq!(spread.predicted_std, fit.predicted_std);
        let fit_tolerance = options.iterative.step_tolerance * arm.length_scale();
        let scales = arm.scales();
        for j in 0..truth.len() {
            let bound = 1e-5 * spread.predicted_std[j] + 2.0 * fit_tolerance / scales[j];
            for (a, b, what) in [
                (spread.bias[j], fit.bias[j], "bias"),
                (spread.std[j], fit.std[j], "std"),
            ] {
                assert!(
                    (a - b).abs() <= bound,
                    "parameter {j}: {what} {a:e} vs {b:e}, bound {bound:e}"
                );
            }
        }
    }
}
