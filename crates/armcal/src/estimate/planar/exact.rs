//! The exact estimator (docs/theory.md §2): written with complex link vectors
//! z_k = (l_k + Δl_k)e^{iΔθ_k}, the model is u_i = Σ_k E_ik z_k (+ z₀), linear in z, so one
//! linear least-squares problem solved by QR gives the global minimiser of (3), with
//! Δl_k = |z_k| − l_k and Δθ_k = arg z_k. A planar fast path: it needs the arm itself.

use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::estimate::identification::{
    check_identifiable, check_inputs, check_plausible, finish, Identification, Method, MAX_CONDITION,
};
use crate::information::{design_row, Covariance, Information};
use crate::linalg::LsAccumulator;
use crate::model::plan::Measurements;
use crate::model::planar::arm::PlanarArm;
use crate::model::planar::geometric_errors::{link_orientations, GeometricErrors};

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
pub fn estimate_exact(arm: &PlanarArm, data: &Measurements) -> Result<Estimate> {
    data.plan.check(arm)?;
    let m = data.m();
    let p = arm.complex_params();
    let mut acc = LsAccumulator::<Complex64>::with_rows_hint(p, m);
    let mut row = vec![Complex64::new(0.0, 0.0); p];
    for (q, xy) in data.plan.poses().zip(data.xy()) {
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
    let errors = GeometricErrors::from_link_vectors(arm, z.as_slice());
    check_plausible(arm, errors.dl.iter().copied())?;
    let dtheta = link_orientations(z.as_slice(), n);
    let dof = 2 * m as i64 - arm.params() as i64;
    let sigma_hat = (dof > 0).then(|| (factor.rss / dof as f64).sqrt());
    let covariance = sigma_hat.map(|s| {
        let h = &rinv * rinv.adjoint();
        Covariance::from_complex(&h, &z.as_slice()[..n], s * s)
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
pub fn identify_exact(arm: &PlanarArm, data: &Measurements) -> Result<Identification> {
    if let Some(noise) = arm.weighted_noise() {
        // Generalised least squares under the robot file's noise model.
        let info = check_inputs(arm, data)?;
        let (errors, _z, cov) = crate::estimate::planar::gls::estimate_gls(arm, data, noise)?;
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
