//! Virtual experiments on the planar arm: the true arm's positions at the plan's poses
//! with iid noise, or under a `[noise]` model (anisotropic device noise and encoder
//! noise).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::error::{DataError, Result};
use crate::model::plan::{Measurements, Plan};
use crate::model::planar::arm::PlanarArm;
use crate::model::planar::geometric_errors::GeometricErrors;
use crate::model::planar::kinematics::position;
use crate::model::planar::noise::NoiseModel;

/// A virtual robot: the positions of the arm with errors `truth` at the plan's poses,
/// plus iid N(0, σ²) noise on x and y drawn from ChaCha8 seeded with `seed`.
pub fn synthesize(
    arm: &PlanarArm,
    plan: &Plan,
    truth: &GeometricErrors,
    sigma: f64,
    seed: u64,
) -> Result<Measurements> {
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

/// Measurements of the true arm under the noise model: the arm goes to the commanded
/// angles q; the encoders report q + ε_q (ε_q ~ N(0, diag σ_q²)); the device measures
/// f(q) + ε with ε ~ N(0, Σ_meas).
pub fn synthesize_noise(
    arm: &PlanarArm,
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
    arm: &PlanarArm,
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
    Measurements {
        plan,
        observations: xy.into_iter().flatten().collect(),
    }
}
