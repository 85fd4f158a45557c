//! Synthesis and Monte Carlo for any [`CalibrationModel`], on the one loop of
//! [`monte_carlo`](crate::simulation::monte_carlo).
//!
//! A virtual experiment: the robot with parameters π* goes to the commanded poses q_i;
//! the encoders report q_i + ε_q (ε_q ~ N(0, diag σ_q²)); the device measures
//! f(q_i, π*) ⊕ ε with ε ~ N(0, Σ_dev) (by its Cholesky factor). Each trial runs the
//! generic Gauss–Newton iteration with the rows whitened by the noise model (the plan's
//! rank is checked once, before the trials; each trial starts from the nominal
//! model, as a real identification does), and the
//! spread of π̂ − π* is set beside the prediction M⁻¹ = (Σ J̃ᵢᵀJ̃ᵢ)⁻¹ (16) at π*.

use std::sync::atomic::AtomicBool;

use rand::Rng;
use rand_distr::StandardNormal;

use crate::error::{DataError, Error, Result};
use crate::estimate::identification::IterativeOptions;
use crate::estimate::iterative::iterate;
use crate::information::model_information::information_matrix;
use crate::model::calibration_model::CalibrationModel;
use crate::model::observation_noise::ObservationNoise;
use crate::model::plan::Plan;
use crate::simulation::monte_carlo::run_trials;
use crate::simulation::streams::trial_rng;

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
    let d = model.obs_dim();
    // Σ_dev = 0 is a noise-free experiment; otherwise its Cholesky factor L colours the
    // standard normal draws.
    let l = if noise.device.iter().all(|&v| v == 0.0) {
        noise.device.clone()
    } else {
        noise
            .device
            .clone()
            .cholesky()
            .ok_or(DataError::BadCovariance { pose: 1 })?
            .l()
    };
    let mut reported = Vec::with_capacity(plan.as_flat().len());
    let mut obs = vec![0.0; plan.m() * d];
    let (mut f, mut delta) = (vec![0.0; d], vec![0.0; d]);
    for (i, q) in plan.poses().enumerate() {
        model.predict(q, truth, &mut f);
        let e: Vec<f64> = (0..d).map(|_| rng.sample(StandardNormal)).collect();
        for k in 0..d {
            delta[k] = (0..=k).map(|c| l[(k, c)] * e[c]).sum::<f64>();
        }
        model.displace(&f, &delta, &mut obs[i * d..(i + 1) * d]);
        for (j, &a) in q.iter().enumerate() {
            let s = noise.joint_sigma.get(j).copied().unwrap_or(0.0);
            let eq: f64 = rng.sample(StandardNormal);
            reported.push(a + s * eq);
        }
    }
    Ok((Plan::from_flat(plan.n(), reported)?, obs))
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
    let info = information_matrix(model, plan, truth, Some(noise)).ok_or(DataError::BadCovariance { pose: 1 })?;
    let predicted =
        info.cholesky().map(|c| c.inverse()).ok_or_else(
            || match crate::information::model_information::rank_deficiency(model, plan, truth, Some(noise)) {
                Some(v) => Error::RankDeficient(Box::new(v)),
                None => Error::Data(DataError::BadCovariance { pose: 1 }),
            },
        )?;
    let predicted_std = (0..p).map(|j| predicted[(j, j)].max(0.0).sqrt()).collect();
    // Per chunk: Σ(π̂ − π*), Σ(π̂ − π*)², successes, failures.
    let new_state = || (vec![0.0; p], vec![0.0; p], 0usize, 0usize);
    let (s1, s2, ok, failed) = run_trials(
        options.trials,
        progress,
        cancel,
        new_state,
        |(s1, s2, ok, failed), t| {
            let mut rng = trial_rng(options.seed, t as u64);
            let fitted = synthesize_model(model, plan, truth, noise, &mut rng).and_then(|(reported, obs)| {
                iterate(model, &reported, &obs, Some(noise), None, &options.iterative, None)
            });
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
        |(mut a1, mut a2, aok, af), (s1, s2, ok, failed)| {
            for j in 0..p {
                a1[j] += s1[j];
                a2[j] += s2[j];
            }
            (a1, a2, aok + ok, af + failed)
        },
        new_state(),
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
