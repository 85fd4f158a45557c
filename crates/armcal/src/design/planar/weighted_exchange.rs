//! Exact design under a noise model (`[noise]`): the coordinate exchange on the
//! weighted information M = Σ_p A_pᵀ Σ_p⁻¹ A_p of [`crate::information::planar::weighted`], for the D, A and
//! E criteria. [`crate::design`] calls it when the robot's noise is not iid.

use nalgebra::DMatrix;
use num_complex::Complex64;
use rand::RngCore;

use crate::design::exchange::{exchange_core, ExchangeProblem, RankUpdate};
use crate::error::infeasibility::Infeasibility;
use crate::error::{Error, Result};
use crate::information::criterion::Criterion;
use crate::information::design_row;
use crate::information::planar::weighted::weighted_value;
use crate::information::planar::weighted::whitened_rows;
use crate::model::plan::Plan;
use crate::model::planar::arm::PlanarArm;
use crate::model::planar::kinematics::position_covariance;
use crate::model::planar::noise::NoiseModel;

/// Exact design under a noise model for the D, A or E criterion on the weighted
/// information (log det M, −tr M⁻¹, λ_min M): the one coordinate exchange
/// ([`exchange_core`]) with M = Σ_p A_pᵀΣ_p⁻¹A_p, from `starts` random feasible plans
/// (each on its own stream). Encoder noise makes poses with a large joint Jacobian less
/// informative, and the exchange moves away from them. Joint 1 is searched too: encoder
/// noise on q_1 turns the whole arm.
pub fn optimize_weighted(arm: &PlanarArm, m: usize, noise: &NoiseModel, options: &WeightedOptions) -> Result<Plan> {
    let feas = crate::model::planar::feasible::Feasible::new(arm);
    let pc = arm.complex_params();
    let pose = |q: &[f64]| {
        let mut row = vec![Complex64::new(0.0, 0.0); pc];
        design_row(arm, q, &mut row);
        let w = NoiseModel::whitener(position_covariance(noise, arm, q, None));
        let (mut rx, mut ry) = (vec![0.0; 2 * pc], vec![0.0; 2 * pc]);
        whitened_rows(&row, w, [0.0, 0.0], &mut rx, &mut ry);
        Some(DMatrix::from_fn(2, 2 * pc, |i, j| if i == 0 { rx[j] } else { ry[j] }))
    };
    let criterion = options.criterion;
    let value = |mat: &DMatrix<f64>| weighted_value(mat, criterion);
    let sample = |rng: &mut dyn RngCore| feas.sample(rng, 100_000);
    let allowed = |q: &[f64]| feas.contains(q);
    let pb = ExchangeProblem {
        joints: arm.limits(),
        turns: vec![true; arm.n()],
        levels: vec![None; arm.n()],
        sample: &sample,
        allowed: &allowed,
        pose: &pose,
        poses: None,
        value: &value,
        update: matches!(criterion, Criterion::D).then_some((RankUpdate::LogDet, 1.0)),
        cancel: crate::design::options::CancelFlag::default(),
        progress: crate::design::options::ProgressHook::default(),
    };
    let best = exchange_core(&pb, None, m, options.starts, options.sweeps, options.seed, 5000)
        .ok_or(Error::Infeasible(Infeasibility::NoFeasiblePose))?;
    Ok(Plan::from_rows(arm.n(), &best.1)?)
}

/// Options of [`optimize_weighted`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeightedOptions {
    /// D, A or E (G and the test criterion fall back to D).
    pub criterion: Criterion,
    /// Random starts.
    pub starts: usize,
    /// Most sweeps per start.
    pub sweeps: usize,
    /// Seed.
    pub seed: u64,
}
