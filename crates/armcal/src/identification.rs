//! Identification of the geometric errors from measurements: the exact complex linear
//! least-squares solution (docs/theory.md §2) and the paper's iterative algorithm (§III,
//! Steps 1–5, eqs. (6)–(11)).
//!
//! Both minimise F = Σ_i ‖P_i − f(Q_i, ΔΠ)‖² of eq. (3). Written with complex link
//! vectors z_k = (l_k + Δl_k)e^{iΔθ_k}, the model is u_i = Σ_k E_ik z_k (+ z₀), linear in
//! z, so the exact estimator solves one linear least-squares problem by QR and reads
//! Δl_k = |z_k| − l_k, Δθ_k = arg z_k. The iterative estimator linearises (6) at the
//! current estimate and repeats the linear solve (11) until the step is negligible.

pub use crate::information::MAX_CONDITION;

pub use crate::termination::{Termination, TerminationReport};

use nalgebra::DVector;
use num_complex::Complex64;

use crate::arm::{Arm, GeometricErrors};
use crate::error::{Error, OptionsError, Result};
use crate::information::{design_row, Covariance, Information};
use crate::kinematics::{identification_jacobian, position};
use crate::linalg::LsAccumulator;
use crate::plan::Measurements;

/// Which estimator to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// The non-iterative complex linear least-squares solution (docs/theory.md §2).
    #[default]
    Exact,
    /// The paper's Gauss–Newton iteration, Steps 1–5.
    Iterative,
}

impl Method {
    /// The name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Method::Exact => "exact",
            Method::Iterative => "iterative",
        }
    }
}

/// Options of the iterative estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IterativeOptions {
    /// Stop after this many iterations (Step 5 gives up).
    pub max_iterations: usize,
    /// Stop when the largest step, in length units (Δl_k and l_k·Δθ_k and the base),
    /// is below `step_tolerance · Σ l_k`. Default ε^{3/4} ≈ 1.8e-12.
    pub step_tolerance: f64,
}

impl Default for IterativeOptions {
    fn default() -> Self {
        IterativeOptions {
            max_iterations: 50,
            step_tolerance: f64::EPSILON.powf(0.75),
        }
    }
}

impl IterativeOptions {
    /// Checks the options: at least one iteration and a tolerance in [ε, 1).
    pub fn validate(&self) -> Result<(), OptionsError> {
        if self.max_iterations == 0 {
            return Err(OptionsError::OutOfRange {
                name: "max_iterations",
                value: 0.0,
                requirement: "at least 1",
            });
        }
        if !(self.step_tolerance >= f64::EPSILON && self.step_tolerance < 1.0) {
            return Err(OptionsError::OutOfRange {
                name: "step_tolerance",
                value: self.step_tolerance,
                requirement: "in [machine epsilon, 1)",
            });
        }
        Ok(())
    }
}

/// The result of an identification.
#[derive(Debug, Clone, PartialEq)]
pub struct Identification {
    /// The estimator used.
    pub method: Method,
    /// Links.
    pub n: usize,
    /// Poses.
    pub m: usize,
    /// The identified errors (Δl, Δq, base).
    pub errors: GeometricErrors,
    /// The identified link orientation offsets Δθ (rad).
    pub dtheta: Vec<f64>,
    /// σ̂ = √(RSS/(2m − p)); `None` when 2m = p (no redundancy).
    pub sigma_hat: Option<f64>,
    /// σ̂²(JᵀJ)⁻¹ with J at the estimate; `None` without σ̂.
    pub covariance: Option<Covariance>,
    /// Residual vectors P_i − f(Q_i, ΔΠ̂).
    pub residuals: Vec<[f64; 2]>,
    /// Residual sum of squares.
    pub rss: f64,
    /// Root mean square of the residual vector lengths.
    pub rms_residual: f64,
    /// Largest residual vector length.
    pub max_residual: f64,
    /// The iteration report (iterative estimator only).
    pub report: Option<TerminationReport>,
    /// Condition number of G = EᴴE for the data's poses.
    pub condition_number: f64,
}

impl Identification {
    /// Iterations used: 0 for the exact estimator.
    pub fn iterations(&self) -> usize {
        self.report.as_ref().map_or(0, |r| r.iterations)
    }
}

/// Identifies the errors with the chosen method.
pub fn identify(arm: &Arm, data: &Measurements, method: Method, options: &IterativeOptions) -> Result<Identification> {
    match method {
        Method::Exact => identify_exact(arm, data),
        // Gauss–Newton from the nominal arm can fail on large errors where the exact
        // estimator, which needs no starting point, does not: say so rather than blame
        // the data.
        Method::Iterative => match identify_iterative(arm, data, options) {
            Err(e @ (Error::NotConverged(_) | Error::Implausible { .. })) if identify_exact(arm, data).is_ok() => {
                Err(Error::IterativeFailed { cause: Box::new(e) })
            }
            r => r,
        },
    }
}

fn check_inputs(arm: &Arm, data: &Measurements) -> Result<Information> {
    data.plan.check(arm)?;
    check_identifiable(arm, &data.plan)
}

/// The plan's information, or why it cannot be used: not identifiable (with the
/// combinations it cannot see) or nearly singular (cond(G) above [`MAX_CONDITION`]).
/// The one verdict of `identify`, `evaluate` and `plan`.
pub fn check_identifiable(arm: &Arm, plan: &crate::plan::Plan) -> Result<Information> {
    let info = Information::new(arm, plan);
    let id = info.identifiability();
    if !id.identifiable() {
        return Err(Error::NotIdentifiable(Box::new(id)));
    }
    let condition = info.condition_number();
    if condition > MAX_CONDITION {
        return Err(Error::IllConditioned {
            condition,
            limit: MAX_CONDITION,
            weakest: info.weakest_direction(),
        });
    }
    Ok(info)
}

/// The least-squares estimate alone: what the exact estimator computes in one pass over
/// the data, with memory O(p²) beyond the input.
#[derive(Debug, Clone, PartialEq)]
pub struct Estimate {
    /// The identified errors (Δl, Δq, base).
    pub errors: GeometricErrors,
    /// Δθ (rad).
    pub dtheta: Vec<f64>,
    /// The complex link vectors z_k = (l_k+Δl_k)e^{iΔθ_k} (and z₀ = x₀ + iy₀).
    pub z: Vec<Complex64>,
    /// Residual sum of squares, from the QR factor (‖Qᴴu‖² beyond the first p entries).
    pub rss: f64,
    /// σ̂ = √(RSS/(2m − p)), `None` when 2m = p.
    pub sigma_hat: Option<f64>,
    /// σ̂²(JᵀJ)⁻¹ with J at the estimate.
    pub covariance: Option<Covariance>,
    /// The triangular factor R of E (p×p): G = RᴴR.
    pub r: nalgebra::DMatrix<Complex64>,
}

/// The exact estimator's core: min ‖u − E z‖ over complex z by a block-accumulated QR
/// (memory O(p²) beyond the input), then Δl_k = |z_k| − l_k, Δθ_k = arg z_k,
/// (x₀, y₀) = z₀. It is the global minimiser of (3): no iteration and no initial guess.
/// Rank deficiency is detected from R (‖R‖_F·‖R⁻¹‖_F against max(m, p)/ε) and confirmed
/// by the SVD before it is reported with the parameters that cannot be identified.
pub fn estimate_exact(arm: &Arm, data: &Measurements) -> Result<Estimate> {
    data.plan.check(arm)?;
    let m = data.m();
    let p = arm.complex_params();
    let mut acc = LsAccumulator::<Complex64>::with_rows_hint(p, m);
    let mut row = vec![Complex64::new(0.0, 0.0); p];
    for (q, xy) in data.plan.poses().zip(&data.xy) {
        design_row(arm, q, &mut row);
        acc.push_row(&row, Complex64::new(xy[0], xy[1]));
    }
    let factor = acc.finish();
    let not_identifiable = || Error::NotIdentifiable(Box::new(Information::new(arm, &data.plan).identifiability()));
    let (rinv, kappa) = factor.inverse_r().ok_or_else(not_identifiable)?;
    // κ_F ≥ κ₂(R) = √cond(G): only a suspicious factor pays for the SVD.
    if m < p || kappa * kappa >= MAX_CONDITION || kappa * (m.max(p) as f64) * f64::EPSILON >= 1.0 {
        check_identifiable(arm, &data.plan)?;
    }
    let z = &rinv * &factor.c;
    let n = arm.n();
    check_plausible(arm, (0..n).map(|k| z[k].norm() - arm.lengths()[k]))?;
    let dl: Vec<f64> = (0..n).map(|k| z[k].norm() - arm.lengths()[k]).collect();
    let dtheta: Vec<f64> = (0..n).map(|k| z[k].arg()).collect();
    let base = arm.base_offset().then(|| [z[n].re, z[n].im]);
    let errors = GeometricErrors::from_dtheta(dl, &dtheta, base);
    let dof = 2 * m as i64 - arm.params() as i64;
    let sigma_hat = (dof > 0).then(|| (factor.rss / dof as f64).sqrt());
    let covariance = sigma_hat.map(|s| {
        let h = &rinv * rinv.adjoint();
        Covariance::from_complex(&h, &z.as_slice()[..n], arm.base_offset(), s * s)
    });
    Ok(Estimate {
        errors,
        dtheta,
        z: z.iter().copied().collect(),
        rss: factor.rss,
        sigma_hat,
        covariance,
        r: factor.r,
    })
}

/// The exact estimator with its diagnostics: [`estimate_exact`], then the residual
/// vectors from model (1) at the estimate and the condition number of G = RᴴR.
pub fn identify_exact(arm: &Arm, data: &Measurements) -> Result<Identification> {
    if let Some(noise) = arm.weighted_noise() {
        // Generalised least squares under the robot file's noise model.
        let info = check_inputs(arm, data)?;
        let (errors, _z, cov) = crate::gls::estimate_gls(arm, data, noise)?;
        check_plausible(arm, errors.dl.iter().copied())?;
        let dtheta = errors.dtheta();
        return finish(
            arm,
            data,
            Method::Exact,
            errors,
            dtheta,
            None,
            info.condition_number(),
            |_| cov,
        );
    }
    let est = estimate_exact(arm, data)?;
    let sv = est.r.clone().singular_values();
    let (smax, smin) = sv
        .iter()
        .fold((0.0f64, f64::INFINITY), |(a, b), &s| (a.max(s), b.min(s)));
    let condition_number = if smin > 0.0 {
        (smax / smin).powi(2)
    } else {
        f64::INFINITY
    };
    let cov = est.covariance.clone();
    let rss_qr = est.sigma_hat;
    let mut r = finish(
        arm,
        data,
        Method::Exact,
        est.errors,
        est.dtheta,
        None,
        condition_number,
        |_| cov,
    )?;
    // σ̂ from the QR residual and from the recomputed residuals agree to rounding; keep
    // the QR one, which is the one the covariance used.
    r.sigma_hat = rss_qr;
    Ok(r)
}

/// The paper's iterative identification (Steps 1–5): start from ΔΠ = 0; compute the
/// model positions (1) and the residuals ΔP_i; solve the linearised problem (11),
/// J_a·δ ≈ ΔP_a, by QR with J of (8) evaluated at the corrected model; update ΔΠ; repeat
/// until the step is below the tolerance.
pub fn identify_iterative(arm: &Arm, data: &Measurements, options: &IterativeOptions) -> Result<Identification> {
    options.validate()?;
    let info = check_inputs(arm, data)?;
    let n = arm.n();
    let p = arm.params();
    let with_base = arm.base_offset();
    let mut params = vec![0.0; p];
    let scale_len = arm.reach();
    let mut report = TerminationReport {
        termination: Termination::MaxIterations,
        iterations: 0,
        final_step: f64::INFINITY,
        rss: f64::INFINITY,
    };
    for it in 1..=options.max_iterations {
        let current = GeometricErrors::from_params(n, &params, with_base);
        let mut acc = LsAccumulator::<f64>::new(p);
        for (q, xy) in data.plan.poses().zip(&data.xy) {
            let f = position(arm, q, Some(&current));
            let j = identification_jacobian(arm, q, &current);
            let (r0, r1, d0, d1) = weighted_rows(arm, q, &current, &j, [xy[0] - f[0], xy[1] - f[1]]);
            acc.push_row(&r0, d0);
            acc.push_row(&r1, d1);
        }
        let factor = acc.finish();
        report.iterations = it;
        report.rss = factor.rss;
        let Some(step) = factor.solve() else {
            report.termination = Termination::Diverged;
            break;
        };
        if step.iter().any(|v| !v.is_finite()) {
            report.termination = Termination::Diverged;
            break;
        }
        let size = step_size(arm, &params, &step);
        for (a, d) in params.iter_mut().zip(step.iter()) {
            *a += d;
        }
        report.final_step = size;
        if size <= options.step_tolerance * scale_len {
            report.termination = Termination::Converged;
            break;
        }
    }
    if !report.was_successful() {
        return Err(Error::NotConverged(Box::new(report)));
    }
    let errors = GeometricErrors::from_params(n, &params, with_base);
    check_plausible(arm, errors.dl.iter().copied())?;
    let dtheta = params[..n].to_vec();
    // Covariance with J at the final estimate.
    let at = errors.clone();
    let cov_factor = {
        let mut acc = LsAccumulator::<f64>::new(p);
        for q in data.plan.poses() {
            let j = identification_jacobian(arm, q, &at);
            let (r0, r1, _, _) = weighted_rows(arm, q, &at, &j, [0.0, 0.0]);
            acc.push_row(&r0, 0.0);
            acc.push_row(&r1, 0.0);
        }
        acc.finish()
    };
    let inv = cov_factor.inverse_gram();
    // Under a noise model the scale is that of the whitened residuals (≈ 1 when the
    // model is right): s² = RSS_w/(2m − p), RSS_w from the last linear solve.
    let weighted = arm.weighted_noise().is_some();
    let dof = (2 * data.m()).saturating_sub(p).max(1) as f64;
    let s_w2 = report.rss / dof;
    let mut result = finish(
        arm,
        data,
        Method::Iterative,
        errors,
        dtheta,
        Some(report),
        info.condition_number(),
        |s2| {
            inv.as_ref()
                .map(|m| Covariance::from_real(n, with_base, m * if weighted { s_w2 } else { s2 }))
        },
    )?;
    if let Some(r) = result.report.as_mut() {
        r.rss = result.rss;
    }
    Ok(result)
}

/// Rejects estimates with |Δl_k| ≥ l_k/2: a link half or one and a half times its
/// nominal length is not a manufacturing error but a sign that the data belong to
/// another arm, unit or frame.
fn check_plausible(arm: &Arm, dl: impl Iterator<Item = f64>) -> Result<()> {
    for (k, (d, &l)) in dl.zip(arm.lengths()).enumerate() {
        if !d.is_finite() || d.abs() >= 0.5 * l {
            return Err(Error::Implausible {
                what: format!("Δl{} = {d:.6e} for a link of nominal length {l}", k + 1),
            });
        }
    }
    Ok(())
}

/// The two Gauss–Newton rows of a pose and its residual, whitened by W = L⁻¹ of the
/// position covariance Σ_p at the current estimate when the robot has a non-isotropic
/// noise model (generalised least squares); unchanged otherwise.
fn weighted_rows(
    arm: &Arm,
    q: &[f64],
    at: &GeometricErrors,
    j: &nalgebra::DMatrix<f64>,
    r: [f64; 2],
) -> (Vec<f64>, Vec<f64>, f64, f64) {
    let r0: Vec<f64> = j.row(0).iter().copied().collect();
    let r1: Vec<f64> = j.row(1).iter().copied().collect();
    match arm.weighted_noise() {
        None => (r0, r1, r[0], r[1]),
        Some(nm) => {
            let w = crate::arm::NoiseModel::whitener(crate::kinematics::position_covariance(nm, arm, q, Some(at)));
            let a: Vec<f64> = r0.iter().map(|v| w[0][0] * v).collect();
            let b: Vec<f64> = r0.iter().zip(&r1).map(|(x, y)| w[1][0] * x + w[1][1] * y).collect();
            (a, b, w[0][0] * r[0], w[1][0] * r[0] + w[1][1] * r[1])
        }
    }
}

/// Step size in length units: max over k of |δΔl_k|, (l_k+Δl_k)·|δΔθ_k| and |δbase|.
fn step_size(arm: &Arm, params: &[f64], step: &DVector<f64>) -> f64 {
    let n = arm.n();
    let mut s: f64 = 0.0;
    for k in 0..n {
        let l = arm.lengths()[k] + params[n + k];
        s = s.max((step[k] * l).abs()).max(step[n + k].abs());
    }
    for v in step.iter().skip(2 * n) {
        s = s.max(v.abs());
    }
    s
}

#[allow(clippy::too_many_arguments)]
fn finish(
    arm: &Arm,
    data: &Measurements,
    method: Method,
    errors: GeometricErrors,
    dtheta: Vec<f64>,
    report: Option<TerminationReport>,
    condition_number: f64,
    covariance: impl FnOnce(f64) -> Option<Covariance>,
) -> Result<Identification> {
    let m = data.m();
    let residuals: Vec<[f64; 2]> = data
        .plan
        .poses()
        .zip(&data.xy)
        .map(|(q, xy)| {
            let f = position(arm, q, Some(&errors));
            [xy[0] - f[0], xy[1] - f[1]]
        })
        .collect();
    let rss: f64 = residuals.iter().map(|r| r[0] * r[0] + r[1] * r[1]).sum();
    let rms_residual = (rss / m as f64).sqrt();
    let max_residual = residuals.iter().map(|r| r[0].hypot(r[1])).fold(0.0, f64::max);
    let dof = 2 * m as i64 - arm.params() as i64;
    let sigma_hat = (dof > 0).then(|| (rss / dof as f64).sqrt());
    let covariance = sigma_hat.and_then(|s| covariance(s * s));
    Ok(Identification {
        method,
        n: arm.n(),
        m,
        errors,
        dtheta,
        sigma_hat,
        covariance,
        residuals,
        rss,
        rms_residual,
        max_residual,
        report,
        condition_number,
    })
}
