//! Simulation: a virtual robot (`synthesize`) and the Monte Carlo engine that measures
//! the spread of identified errors over repeated noisy experiments (paper §VI).
//!
//! Every trial draws iid N(0, σ²) noise on x and y of the true arm's positions and runs
//! the chosen estimator in full. For a fixed plan both estimators share one factored
//! solution operator P = R⁻¹Qᴴ of the complex design E = QR (NOTES.md §2):
//! - exact: z = P·u;
//! - iterative (Steps 1–5): the Jacobian of (8) at the current estimate is J_ab·T, with
//!   J_ab the constant real form of E and T the 2×2 block map (δl, δθ) ↦ δz per link,
//!   so the Gauss–Newton step is T⁻¹·(P·residual): the same step as a QR solve of (11)
//!   with J at the corrected model, at O(m·p) per iteration and n sin/cos.
//!
//! Trial t draws its noise from ChaCha8 seeded with the seed, on stream t: results do
//! not depend on the number of threads or on how trials are scheduled.

use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::DMatrix;
use num_complex::Complex64;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;

use crate::arm::{Arm, GeometricErrors};
use crate::error::{DataError, Error, Result};
use crate::identification::{IterativeOptions, Method};
use crate::information::{design_matrix, Accuracy, Information};
use crate::kinematics::position;
use crate::plan::{Measurements, Plan};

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

    /// The exact estimator on positions `u` (x + iy per pose).
    pub fn solve_exact(&self, u: &[Complex64]) -> TrialEstimate {
        let mut z = vec![Complex64::new(0.0, 0.0); self.pc];
        self.apply_pinv(u, &mut z);
        let n = self.n;
        TrialEstimate {
            dl: (0..n).map(|k| z[k].norm() - self.lengths[k]).collect(),
            dtheta: (0..n).map(|k| z[k].arg()).collect(),
            base: self.base.then(|| [z[n].re, z[n].im]),
            iterations: 0,
            converged: true,
        }
    }

    /// The paper's Gauss–Newton iteration (Steps 1–5) on positions `u`, from ΔΠ = 0.
    pub fn solve_iterative(&self, u: &[Complex64], opts: &IterativeOptions) -> TrialEstimate {
        let n = self.n;
        let mut r: Vec<f64> = self.lengths.clone();
        let mut phi = vec![0.0; n];
        let mut z: Vec<Complex64> = r.iter().map(|&l| Complex64::new(l, 0.0)).collect();
        let mut rot = vec![Complex64::new(1.0, 0.0); n];
        if self.base {
            z.push(Complex64::new(0.0, 0.0));
        }
        let mut res = vec![Complex64::new(0.0, 0.0); self.m];
        let mut w = vec![Complex64::new(0.0, 0.0); self.pc];
        let tol = opts.step_tolerance * self.reach;
        let mut converged = false;
        let mut it = 0;
        while it < opts.max_iterations {
            it += 1;
            // Step 2: model positions; Step 3: residuals and the linear solve (11).
            for (i, ri) in res.iter_mut().enumerate() {
                let row = &self.e[i * self.pc..(i + 1) * self.pc];
                let mut acc = u[i];
                for (a, b) in row.iter().zip(&z) {
                    acc -= a * b;
                }
                *ri = acc;
            }
            self.apply_pinv(&res, &mut w);
            // Step 4: correct the model: (δl, δθ) = T⁻¹·w.
            let mut step: f64 = 0.0;
            for k in 0..n {
                let v = w[k] * rot[k].conj();
                let dr = v.re;
                let dphi = v.im / r[k];
                step = step.max(dr.abs()).max((dphi * r[k]).abs());
                r[k] += dr;
                phi[k] += dphi;
                let (s, c) = phi[k].sin_cos();
                rot[k] = Complex64::new(c, s);
                z[k] = rot[k] * r[k];
            }
            if self.base {
                step = step.max(w[n].norm());
                z[n] += w[n];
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
        TrialEstimate {
            dl: (0..n).map(|k| r[k] - self.lengths[k]).collect(),
            dtheta: phi,
            base: self.base.then(|| [z[n].re, z[n].im]),
            iterations: it,
            converged,
        }
    }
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

/// Trials per parallel work unit (fixed, so that sums are added in the same order
/// whatever the thread count).
const CHUNK: usize = 512;

/// Draws the noisy positions of trial `t` into `u`.
pub fn trial_positions(truth_u: &[Complex64], sigma: f64, seed: u64, t: u64, u: &mut [Complex64]) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(t);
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
    let solver = PlanSolver::new(arm, plan)?;
    let info = Information::new(arm, plan);
    let predicted = Accuracy::predict(arm, plan, &info, sigma).map_err(Error::NotIdentifiable)?;
    let n = arm.n();
    let truth_u: Vec<Complex64> = plan
        .poses()
        .map(|q| {
            let p = position(arm, q, Some(truth));
            Complex64::new(p[0], p[1])
        })
        .collect();
    let dtheta_true = truth.dtheta();
    let base_true = truth.base.unwrap_or([0.0, 0.0]);
    let k = 3 * n + 2;
    let chunks: Vec<(usize, usize)> = (0..options.trials)
        .step_by(CHUNK)
        .map(|s| (s, (s + CHUNK).min(options.trials)))
        .collect();
    let partial: Vec<Option<Sums>> = chunks
        .par_iter()
        .map(|&(a, b)| {
            if cancel.load(Ordering::Relaxed) {
                return None;
            }
            let mut sums = Sums::new(k);
            let mut u = vec![Complex64::new(0.0, 0.0); solver.m()];
            let mut d = vec![0.0; k];
            for t in a..b {
                trial_positions(&truth_u, sigma, options.seed, t as u64, &mut u);
                let est = match options.method {
                    Method::Exact => solver.solve_exact(&u),
                    Method::Iterative => solver.solve_iterative(&u, &options.iterative),
                };
                sums.iterations += est.iterations;
                if !est.converged {
                    sums.not_converged += 1;
                }
                for j in 0..n {
                    d[j] = est.dl[j] - truth.dl[j];
                    d[n + j] = wrap(est.dtheta[j] - dtheta_true[j]);
                    let dq_est = if j == 0 {
                        est.dtheta[0]
                    } else {
                        est.dtheta[j] - est.dtheta[j - 1]
                    };
                    d[2 * n + j] = wrap(dq_est - truth.dq[j]);
                }
                let b = est.base.unwrap_or([0.0, 0.0]);
                d[3 * n] = b[0] - base_true[0];
                d[3 * n + 1] = b[1] - base_true[1];
                for j in 0..k {
                    sums.s1[j] += d[j];
                    sums.s2[j] += d[j] * d[j];
                }
            }
            progress(b - a);
            Some(sums)
        })
        .collect();
    let mut total = Sums::new(k);
    for p in &partial {
        match p {
            Some(s) => total = total.merge(s),
            None => return Err(Error::Cancelled),
        }
    }
    let nt = options.trials as f64;
    let mean: Vec<f64> = total.s1.iter().map(|s| s / nt).collect();
    let std: Vec<f64> = (0..k)
        .map(|j| ((total.s2[j] - nt * mean[j] * mean[j]) / (nt - 1.0)).max(0.0).sqrt())
        .collect();
    Ok(SimulationResult {
        options: *options,
        sigma,
        dl_std: std[..n].to_vec(),
        dtheta_std: std[n..2 * n].to_vec(),
        dq_std: std[2 * n..3 * n].to_vec(),
        dl_bias: mean[..n].to_vec(),
        dtheta_bias: mean[n..2 * n].to_vec(),
        dq_bias: mean[2 * n..3 * n].to_vec(),
        base_std: arm.base_offset().then(|| [std[3 * n], std[3 * n + 1]]),
        not_converged: total.not_converged,
        mean_iterations: total.iterations as f64 / nt,
        predicted,
    })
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
