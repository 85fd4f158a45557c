//! Monte Carlo on the planar arm (paper §VI): N noisy repetitions of the experiment,
//! each identified in full by the chosen estimator on the [`PlanSolver`] of the plan (or
//! by GLS under a noise model), and the spread of the estimates beside the prediction.

use std::sync::atomic::AtomicBool;

use num_complex::Complex64;

use crate::error::{DataError, Error, Result};
use crate::estimate::{IterativeOptions, Method};
use crate::information::planar::accuracy::Accuracy;
use crate::information::Information;
use crate::model::joint::wrap_pi;
use crate::model::plan::Plan;
use crate::model::planar::arm::PlanarArm;
use crate::model::planar::geometric_errors::GeometricErrors;
use crate::model::planar::kinematics::position;
use crate::simulation::planar::plan_solver::*;
use crate::simulation::planar::synth::*;
use crate::simulation::streams::*;
use crate::simulation::trials;

/// Options of a Monte Carlo run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationOptions {
    /// Number of trials N.
    pub trials: usize,
    /// Seed of the noise streams.
    pub seed: u64,
    /// Estimator.
    pub method: Method,
    /// Options of the iterative estimator.
    pub iterative: IterativeOptions,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        SimulationOptions {
            trials: 10_000,
            seed: 2011,
            method: Method::Exact,
            iterative: IterativeOptions::default(),
        }
    }
}

impl SimulationOptions {
    /// At least 2 trials (a standard deviation needs two) and valid estimator options.
    pub fn validate(&self) -> Result<()> {
        if self.trials < 2 {
            return Err(crate::error::OptionsError::OutOfRange {
                name: "trials",
                value: self.trials as f64,
                requirement: "at least 2",
            }
            .into());
        }
        self.iterative.validate()?;
        Ok(())
    }
}

/// Empirical statistics of the identified errors over the trials.
#[derive(Debug, Clone, PartialEq)]
pub struct SimulationResult {
    /// Options used.
    pub options: SimulationOptions,
    /// Noise sigma.
    pub sigma: f64,
    /// Standard deviation of Δl_k over the trials.
    pub dl_std: Vec<f64>,
    /// Standard deviation of Δθ_k (rad).
    pub dtheta_std: Vec<f64>,
    /// Standard deviation of Δq_k (rad).
    pub dq_std: Vec<f64>,
    /// Mean of Δl̂_k − Δl_k.
    pub dl_bias: Vec<f64>,
    /// Mean of Δθ̂_k − Δθ_k (rad).
    pub dtheta_bias: Vec<f64>,
    /// Mean of Δq̂_k − Δq_k (rad).
    pub dq_bias: Vec<f64>,
    /// Standard deviation of (x₀, y₀), when identified.
    pub base_std: Option<[f64; 2]>,
    /// Mean of (x̂₀, ŷ₀) − (x₀, y₀), when identified.
    pub base_bias: Option<[f64; 2]>,
    /// Trials in which the iterative estimator did not converge.
    pub not_converged: usize,
    /// Mean iterations per trial.
    pub mean_iterations: f64,
    /// The prediction σ²(ΣJᵀJ)⁻¹.
    pub predicted: Accuracy,
}

#[derive(Clone)]
pub(crate) struct Sums {
    s1: Vec<f64>,
    s2: Vec<f64>,
    not_converged: usize,
    iterations: usize,
}

impl Sums {
    fn new(k: usize) -> Sums {
        Sums {
            s1: vec![0.0; k],
            s2: vec![0.0; k],
            not_converged: 0,
            iterations: 0,
        }
    }
    /// Adds one trial's deviations from the truth: Δl, Δθ, Δq (from Δθ) and the base.
    fn add(
        &mut self,
        truth: &GeometricErrors,
        dtheta_true: &[f64],
        dl: &[f64],
        dtheta: &[f64],
        base: Option<[f64; 2]>,
    ) {
        let n = dl.len();
        let bt = truth.base.unwrap_or([0.0, 0.0]);
        let b = base.unwrap_or([0.0, 0.0]);
        let mut add = |j: usize, d: f64| {
            self.s1[j] += d;
            self.s2[j] += d * d;
        };
        for j in 0..n {
            add(j, dl[j] - truth.dl[j]);
            add(n + j, wrap_pi(dtheta[j] - dtheta_true[j]));
            let dq = if j == 0 { dtheta[0] } else { dtheta[j] - dtheta[j - 1] };
            add(2 * n + j, wrap_pi(dq - truth.dq[j]));
        }
        add(3 * n, b[0] - bt[0]);
        add(3 * n + 1, b[1] - bt[1]);
    }

    /// Means and standard deviations over `nt` trials.
    fn into_result(
        self,
        nt: f64,
        options: &SimulationOptions,
        sigma: f64,
        base: bool,
        predicted: Accuracy,
    ) -> SimulationResult {
        let k = self.s1.len();
        let n = (k - 2) / 3;
        let mean: Vec<f64> = self.s1.iter().map(|s| s / nt).collect();
        let std: Vec<f64> = (0..k)
            .map(|j| ((self.s2[j] - nt * mean[j] * mean[j]) / (nt - 1.0)).max(0.0).sqrt())
            .collect();
        SimulationResult {
            options: *options,
            sigma,
            dl_std: std[..n].to_vec(),
            dtheta_std: std[n..2 * n].to_vec(),
            dq_std: std[2 * n..3 * n].to_vec(),
            dl_bias: mean[..n].to_vec(),
            dtheta_bias: mean[n..2 * n].to_vec(),
            dq_bias: mean[2 * n..3 * n].to_vec(),
            base_std: base.then(|| [std[3 * n], std[3 * n + 1]]),
            base_bias: base.then(|| [mean[3 * n], mean[3 * n + 1]]),
            not_converged: self.not_converged,
            mean_iterations: self.iterations as f64 / nt,
            predicted,
        }
    }

    fn merge(mut self, o: &Sums) -> Sums {
        for i in 0..self.s1.len() {
            self.s1[i] += o.s1[i];
            self.s2[i] += o.s2[i];
        }
        self.not_converged += o.not_converged;
        self.iterations += o.iterations;
        self
    }
}

/// Monte Carlo: N noisy repetitions of the experiment `plan` on the arm with errors
/// `truth`; statistics of the estimates against the truth, beside the prediction.
/// `progress` is called with the number of trials finished (from worker threads);
/// setting `cancel` stops the run with [`Error::Cancelled`].
pub fn simulate(
    arm: &PlanarArm,
    plan: &Plan,
    truth: &GeometricErrors,
    sigma: f64,
    options: &SimulationOptions,
    progress: &(dyn Fn(usize) + Sync),
    cancel: &AtomicBool,
) -> Result<SimulationResult> {
    options.validate()?;
    truth.check(arm)?;
    if !(sigma.is_finite() && sigma > 0.0) {
        return Err(DataError::BadSigma { value: sigma }.into());
    }
    let info = Information::new(arm, plan);
    let predicted = Accuracy::predict(arm, plan, &info, sigma).map_err(Error::NotIdentifiable)?;
    if let Some(noise) = arm.weighted_noise() {
        return simulate_noise_model(arm, plan, truth, noise, options, predicted, progress, cancel);
    }
    let solver = PlanSolver::new(arm, plan)?;
    let n = arm.n();
    let truth_u: Vec<Complex64> = plan
        .poses()
        .map(|q| {
            let p = position(arm, q, Some(truth));
            Complex64::new(p[0], p[1])
        })
        .collect();
    let dtheta_true = truth.dtheta();
    let k = 3 * n + 2;
    let total = trials::run_trials(
        options.trials,
        progress,
        cancel,
        || {
            (
                Sums::new(k),
                vec![Complex64::new(0.0, 0.0); solver.m()],
                solver.workspace(),
            )
        },
        |(sums, u, ws), t| {
            trial_positions(&truth_u, sigma, options.seed, t as u64, u);
            match options.method {
                Method::Exact => solver.solve_exact_in(u, ws),
                Method::Iterative => solver.solve_iterative_in(u, &options.iterative, ws),
            }
            let est = &ws.est;
            sums.iterations += est.iterations;
            if !est.converged {
                sums.not_converged += 1;
            }
            sums.add(truth, &dtheta_true, &est.dl, &est.dtheta, est.base);
        },
        |acc: Sums, (s, _, _)| acc.merge(s),
        Sums::new(k),
    )?;
    Ok(total.into_result(options.trials as f64, options, sigma, arm.base_offset(), predicted))
}

/// Monte Carlo under a noise model (anisotropic measurement noise, encoder noise): each
/// trial synthesises the data with [`synth_rng`] on its own stream and runs
/// the generalised least-squares estimator in full.
#[allow(clippy::too_many_arguments)]
pub(crate) fn simulate_noise_model(
    arm: &PlanarArm,
    plan: &Plan,
    truth: &GeometricErrors,
    noise: &crate::model::planar::noise::NoiseModel,
    options: &SimulationOptions,
    predicted: Accuracy,
    progress: &(dyn Fn(usize) + Sync),
    cancel: &AtomicBool,
) -> Result<SimulationResult> {
    let n = arm.n();
    let dtheta_true = truth.dtheta();
    let k = 3 * n + 2;
    let total = trials::run_trials(
        options.trials,
        progress,
        cancel,
        || Sums::new(k),
        |sums, t| {
            let mut rng = trial_rng(options.seed, t as u64);
            let data = synth_rng(arm, plan, truth, noise, &mut rng);
            let est = match options.method {
                Method::Exact => crate::estimate::identify_exact(arm, &data),
                Method::Iterative => crate::estimate::identify_iterative(arm, &data, &options.iterative),
            };
            let Ok(est) = est else {
                sums.not_converged += 1;
                return;
            };
            sums.iterations += est.iterations();
            sums.add(truth, &dtheta_true, &est.errors.dl, &est.dtheta, est.errors.base);
        },
        |acc: Sums, s| acc.merge(s),
        Sums::new(k),
    )?;
    let ok = (options.trials - total.not_converged).max(2) as f64;
    Ok(total.into_result(ok, options, noise.covariance[0][0].sqrt(), arm.base_offset(), predicted))
}
