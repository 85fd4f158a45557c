//! Simulation: a virtual robot (`synthesize`) and the Monte Carlo engine that measures
//! the spread of identified errors over repeated noisy experiments (paper §VI).
//!
//! Every trial draws iid N(0, σ²) noise on x and y of the true arm's positions and runs
//! the chosen estimator in full. For a fixed plan both estimators share one factored
//! solution operator P = R⁻¹Qᴴ of the complex design E = QR (docs/theory.md §2):
//! - exact: z = P·u;
//! - iterative (Steps 1–5): the Jacobian of (8) at the current estimate is J_ab·T, with
//!   J_ab the constant real form of E and T the 2×2 block map (δl, δθ) ↦ δz per link,
//!   so the Gauss–Newton step is T⁻¹·(P·residual): the same step as a QR solve of (11)
//!   with J at the corrected model, at O(m·p) per iteration and n sin/cos.
//!
//! Trial t draws its noise from PCG64 (128-bit LCG with XSL-RR output) whose state comes
//! from the seed and whose stream (increment) is t: each trial has its own sequence,
//! so results do not depend on the number of threads or on how trials are scheduled.

pub mod model_simulation;
pub mod monte_carlo;

use std::sync::atomic::AtomicBool;

use nalgebra::DMatrix;
use num_complex::Complex64;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rand_pcg::Pcg64;

use crate::error::{DataError, Error, Result};
use crate::estimate::{IterativeOptions, Method};
use crate::information::accuracy::Accuracy;
use crate::information::{design_matrix, Information};
use crate::model::arm::Arm;
use crate::model::geometric_errors::GeometricErrors;
use crate::model::kinematics::position;
use crate::model::noise::NoiseModel;
use crate::model::plan::{Measurements, Plan};

/// A virtual robot: the positions of the arm with errors `truth` at the plan's poses,
/// plus iid N(0, σ²) noise on x and y drawn from ChaCha8 seeded with `seed`.
pub fn synthesize(arm: &Arm, plan: &Plan, truth: &GeometricErrors, sigma: f64, seed: u64) -> Result<Measurements> {
    plan.check(arm)?;
    truth.check(arm)?;
    if !(sigma.is_finite() && sigma >= 0.0) {
        return Err(DataError::BadSigma { value: sigma }.into());
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let xy = plan
        .poses()
        .map(|q| {
            let p = position(arm, q, Some(truth));
            let ex: f64 = rng.sample(StandardNormal);
            let ey: f64 = rng.sample(StandardNormal);
            [p[0] + sigma * ex, p[1] + sigma * ey]
        })
        .collect();
    Ok(Measurements::new(plan.clone(), xy)?)
}

/// The factored solution operator of a fixed plan, shared by every trial.
#[derive(Debug, Clone)]
pub struct PlanSolver {
    n: usize,
    m: usize,
    pc: usize,
    base: bool,
    lengths: Vec<f64>,
    /// E, m×p row-major.
    e: Vec<Complex64>,
    /// P = R⁻¹Qᴴ, p×m row-major.
    pinv: Vec<Complex64>,
    reach: f64,
}

/// One trial's estimate: Δl, Δθ (rad) and the base, and whether the estimator
/// converged.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialEstimate {
    /// Δl_k.
    pub dl: Vec<f64>,
    /// Δθ_k (rad).
    pub dtheta: Vec<f64>,
    /// (x₀, y₀) when identified.
    pub base: Option<[f64; 2]>,
    /// Iterations (0 for exact).
    pub iterations: usize,
    /// False when the iterative estimator hit its limit.
    pub converged: bool,
}

impl PlanSolver {
    /// Factors the plan's complex design matrix once (Householder QR).
    pub fn new(arm: &Arm, plan: &Plan) -> Result<PlanSolver> {
        plan.check(arm)?;
        let info = Information::new(arm, plan);
        let id = info.identifiability();
        if !id.identifiable() {
            return Err(Error::NotIdentifiable(Box::new(id)));
        }
        let e = design_matrix(arm, plan);
        let (m, pc) = e.shape();
        let qr = e.clone().qr();
        let q = qr.q();
        let r = qr.r();
        let pinv: DMatrix<Complex64> = r
            .solve_upper_triangular(&q.adjoint())
            .ok_or_else(|| Error::NotIdentifiable(Box::new(info.identifiability())))?;
        let mut e_rm = Vec::with_capacity(m * pc);
        for i in 0..m {
            for j in 0..pc {
                e_rm.push(e[(i, j)]);
            }
        }
        let mut p_rm = Vec::with_capacity(m * pc);
        for j in 0..pc {
            for i in 0..m {
                p_rm.push(pinv[(j, i)]);
            }
        }
        Ok(PlanSolver {
            n: arm.n(),
            m,
            pc,
            base: arm.base_offset(),
            lengths: arm.lengths().to_vec(),
            e: e_rm,
            pinv: p_rm,
            reach: arm.reach(),
        })
    }

    /// Number of poses.
    pub fn m(&self) -> usize {
        self.m
    }

    fn apply_pinv(&self, u: &[Complex64], w: &mut [Complex64]) {
        for (j, wj) in w.iter_mut().enumerate() {
            let row = &self.pinv[j * self.m..(j + 1) * self.m];
            let mut acc = Complex64::new(0.0, 0.0);
            for (a, b) in row.iter().zip(u) {
                acc += a * b;
            }
            *wj = acc;
        }
    }

    /// A scratch workspace for the solvers (one per thread).
    pub fn workspace(&self) -> Workspace {
        let c0 = Complex64::new(0.0, 0.0);
        Workspace {
            z: vec![c0; self.pc],
            rot: vec![c0; self.n],
            r: vec![0.0; self.n],
            res: vec![c0; self.m],
            w: vec![c0; self.pc],
            est: TrialEstimate {
                dl: vec![0.0; self.n],
                dtheta: vec![0.0; self.n],
                base: None,
                iterations: 0,
                converged: true,
            },
        }
    }

    /// The exact estimator on positions `u` (x + iy per pose).
    pub fn solve_exact(&self, u: &[Complex64]) -> TrialEstimate {
        let mut ws = self.workspace();
        self.solve_exact_in(u, &mut ws);
        ws.est
    }

    /// The exact estimator into a workspace: z = P·u.
    pub fn solve_exact_in(&self, u: &[Complex64], ws: &mut Workspace) {
        self.apply_pinv(u, &mut ws.z);
        let n = self.n;
        for k in 0..n {
            ws.est.dl[k] = ws.z[k].norm() - self.lengths[k];
            ws.est.dtheta[k] = ws.z[k].arg();
        }
        ws.est.base = self.base.then(|| [ws.z[n].re, ws.z[n].im]);
        ws.est.iterations = 0;
        ws.est.converged = true;
    }

    /// The paper's Gauss–Newton iteration (Steps 1–5) on positions `u`, from ΔΠ = 0.
    pub fn solve_iterative(&self, u: &[Complex64], opts: &IterativeOptions) -> TrialEstimate {
        let mut ws = self.workspace();
        self.solve_iterative_in(u, opts, &mut ws);
        ws.est
    }

    /// The Gauss–Newton iteration into a workspace. Each iteration evaluates model (1)
    /// as u_i = Σ_k E_ik·z_k with the plan's nominal phasors E and the current
    /// z_k = r_k·e^{iφ_k} (n new sin/cos), forms the residuals, solves the linearised
    /// problem with the factored operator P, and maps the step through T⁻¹.
    pub fn solve_iterative_in(&self, u: &[Complex64], opts: &IterativeOptions, ws: &mut Workspace) {
        let n = self.n;
        let pc = self.pc;
        for k in 0..n {
            ws.r[k] = self.lengths[k];
            ws.est.dtheta[k] = 0.0;
            ws.rot[k] = Complex64::new(1.0, 0.0);
            ws.z[k] = Complex64::new(self.lengths[k], 0.0);
        }
        if self.base {
            ws.z[n] = Complex64::new(0.0, 0.0);
        }
        let tol = opts.step_tolerance * self.reach;
        let mut converged = false;
        let mut it = 0;
        while it < opts.max_iterations {
            it += 1;
            // Step 2: model positions; Step 3: residuals and the linear solve (11).
            for (i, ri) in ws.res.iter_mut().enumerate() {
                let row = &self.e[i * pc..(i + 1) * pc];
                let mut acc = u[i];
                for (a, b) in row.iter().zip(&ws.z) {
                    acc -= a * b;
                }
                *ri = acc;
            }
            self.apply_pinv(&ws.res, &mut ws.w);
            // Step 4: correct the model: (δl, δθ) = T⁻¹·w.
            let mut step: f64 = 0.0;
            for k in 0..n {
                let v = ws.w[k] * ws.rot[k].conj();
                let dr = v.re;
                let dphi = v.im / ws.r[k];
                step = step.max(dr.abs()).max((dphi * ws.r[k]).abs());
                ws.r[k] += dr;
                ws.est.dtheta[k] += dphi;
                let (s, c) = ws.est.dtheta[k].sin_cos();
                ws.rot[k] = Complex64::new(c, s);
                ws.z[k] = ws.rot[k] * ws.r[k];
            }
            if self.base {
                step = step.max(ws.w[n].norm());
                let d = ws.w[n];
                ws.z[n] += d;
            }
            // Step 5.
            if !step.is_finite() {
                break;
            }
            if step <= tol {
                converged = true;
                break;
            }
        }
        for k in 0..n {
            ws.est.dl[k] = ws.r[k] - self.lengths[k];
        }
        ws.est.base = self.base.then(|| [ws.z[n].re, ws.z[n].im]);
        ws.est.iterations = it;
        ws.est.converged = converged;
    }
}

/// Scratch space of the fixed-plan solvers, reused across trials.
#[derive(Debug, Clone)]
pub struct Workspace {
    z: Vec<Complex64>,
    rot: Vec<Complex64>,
    r: Vec<f64>,
    res: Vec<Complex64>,
    w: Vec<Complex64>,
    /// The last estimate.
    pub est: TrialEstimate,
}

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
    /// Trials in which the iterative estimator did not converge.
    pub not_converged: usize,
    /// Mean iterations per trial.
    pub mean_iterations: f64,
    /// The prediction σ²(ΣJᵀJ)⁻¹.
    pub predicted: Accuracy,
}

#[derive(Clone)]
struct Sums {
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
            add(n + j, wrap(dtheta[j] - dtheta_true[j]));
            let dq = if j == 0 { dtheta[0] } else { dtheta[j] - dtheta[j - 1] };
            add(2 * n + j, wrap(dq - truth.dq[j]));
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

/// SplitMix64, to spread a 64-bit seed over PCG's 128-bit state.
fn splitmix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = x;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The noise generator of trial `t`: PCG64 with state from `seed` and stream `t`.
pub fn trial_rng(seed: u64, t: u64) -> Pcg64 {
    let state = (u128::from(splitmix(seed)) << 64) | u128::from(splitmix(seed ^ 0xA5A5_A5A5_A5A5_A5A5));
    Pcg64::new(state, u128::from(t))
}

/// Draws the noisy positions of trial `t` into `u`.
pub fn trial_positions(truth_u: &[Complex64], sigma: f64, seed: u64, t: u64, u: &mut [Complex64]) {
    let mut rng = trial_rng(seed, t);
    for (o, c) in u.iter_mut().zip(truth_u) {
        let ex: f64 = rng.sample(StandardNormal);
        let ey: f64 = rng.sample(StandardNormal);
        *o = Complex64::new(c.re + sigma * ex, c.im + sigma * ey);
    }
}

/// Monte Carlo: N noisy repetitions of the experiment `plan` on the arm with errors
/// `truth`; statistics of the estimates against the truth, beside the prediction.
/// `progress` is called with the number of trials finished (from worker threads);
/// setting `cancel` stops the run with [`Error::Cancelled`].
pub fn simulate(
    arm: &Arm,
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
    let total = monte_carlo::run_trials(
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
fn simulate_noise_model(
    arm: &Arm,
    plan: &Plan,
    truth: &GeometricErrors,
    noise: &crate::model::noise::NoiseModel,
    options: &SimulationOptions,
    predicted: Accuracy,
    progress: &(dyn Fn(usize) + Sync),
    cancel: &AtomicBool,
) -> Result<SimulationResult> {
    let n = arm.n();
    let dtheta_true = truth.dtheta();
    let k = 3 * n + 2;
    let total = monte_carlo::run_trials(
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

/// Wraps an angle difference into (−π, π].
fn wrap(a: f64) -> f64 {
    use std::f64::consts::PI;
    let mut x = a % (2.0 * PI);
    if x > PI {
        x -= 2.0 * PI;
    } else if x <= -PI {
        x += 2.0 * PI;
    }
    x
}

/// Measurements of the true arm under the noise model: the arm goes to the commanded
/// angles q; the encoders report q + ε_q (ε_q ~ N(0, diag σ_q²)); the device measures
/// f(q) + ε with ε ~ N(0, Σ_meas).
pub fn synthesize_noise(
    arm: &Arm,
    plan: &Plan,
    truth: &GeometricErrors,
    noise: &NoiseModel,
    seed: u64,
) -> Result<Measurements> {
    plan.check(arm)?;
    truth.check(arm)?;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    Ok(synth_rng(arm, plan, truth, noise, &mut rng))
}

/// As [`synthesize_noise`], with the caller's generator (one per Monte Carlo trial).
pub fn synth_rng<R: Rng>(
    arm: &Arm,
    plan: &Plan,
    truth: &GeometricErrors,
    noise: &NoiseModel,
    rng: &mut R,
) -> Measurements {
    let c = noise.covariance;
    let l00 = c[0][0].sqrt();
    let l10 = c[1][0] / l00;
    let l11 = (c[1][1] - l10 * l10).max(0.0).sqrt();
    let mut q_read = Vec::with_capacity(plan.m() * arm.n());
    let mut xy = Vec::with_capacity(plan.m());
    for q in plan.poses() {
        let p = position(arm, q, Some(truth));
        let (g0, g1): (f64, f64) = (rng.sample(StandardNormal), rng.sample(StandardNormal));
        xy.push([p[0] + l00 * g0, p[1] + l10 * g0 + l11 * g1]);
        for (a, s) in q.iter().zip(&noise.joint_sigma) {
            let g: f64 = rng.sample(StandardNormal);
            q_read.push(a + s * g);
        }
    }
    let plan = Plan::from_flat(arm.n(), q_read).expect("n angles per pose");
    Measurements { plan, xy }
}
