//! The designer: [`design`] picks the method for the arm and m (a closed form when the
//! joint ranges admit one, the exchange otherwise, the weighted exchange under a noise
//! model), refines it, and attaches the certificate.

use std::sync::atomic::Ordering as AtomicOrdering;

use crate::design::options::*;
use crate::design::planar::certificate::*;
use crate::design::planar::closed_form::*;
use crate::design::planar::exchange::*;
use crate::design::planar::weighted_exchange::{optimize_weighted, WeightedOptions};
use crate::error::infeasibility::Infeasibility;
use crate::error::{Error, OptionsError, Result};
use crate::information::criterion::Criterion;
use crate::information::Information;
use crate::model::plan::Plan;
use crate::model::planar::arm::PlanarArm;
use crate::model::planar::feasible::Feasible;

/// Designs a plan of m poses for the arm.
pub fn design(arm: &PlanarArm, m: usize, opts: &DesignOptions) -> Result<DesignedPlan> {
    design_with(arm, m, opts, &DesignHooks::default())
}

/// Work units of one line search of the exchange (about 30 candidate evaluations of
/// O(p_c²) each), to scale the certificate's budget to the design's own work.
pub(super) fn line_search_work(pc: usize) -> f64 {
    30.0 * (pc * pc) as f64
}

/// [`design`] with a cancel flag and a progress callback for the certificate, whose
/// budget is max([`CERTIFICATE_FLOOR_WORK`], 20 × the exchange's work).
pub fn design_with(arm: &PlanarArm, m: usize, opts: &DesignOptions, hooks: &DesignHooks) -> Result<DesignedPlan> {
    opts.validate()?;
    let work = std::sync::atomic::AtomicUsize::new(0);
    let pc = arm.complex_params();
    if m < pc && opts.method != PlanMethod::Random {
        return Err(Error::Infeasible(Infeasibility::TooFewPoses { m, min: pc }));
    }
    if m == 0 {
        return Err(Error::Infeasible(Infeasibility::TooFewPoses { m, min: pc }));
    }
    let mut fallbacks = Vec::new();
    // Under a noise model that is not iid isotropic (anisotropic device, encoder noise)
    // the closed forms are no longer optimal: optimise the weighted information.
    if let Some(noise) = arm.weighted_noise() {
        if matches!(opts.criterion, Criterion::G | Criterion::Test) {
            return Err(OptionsError::Conflict(
                "under a [noise] model plan supports the criteria d, a and e (on the weighted information)",
            )
            .into());
        }
        if matches!(opts.method, PlanMethod::Auto | PlanMethod::Optimize) {
            let plan = optimize_weighted(
                arm,
                m,
                noise,
                &WeightedOptions {
                    criterion: opts.criterion,
                    starts: opts.starts,
                    sweeps: opts.max_sweeps.min(60),
                    seed: opts.seed,
                },
            )?;
            let info = Information::new(arm, &plan);
            let feas = Feasible::new(arm);
            let inside_region = plan.poses().all(|q| feas.contains(q));
            return Ok(DesignedPlan {
                d_efficiency: info.d_efficiency(),
                plan,
                method: PlanMethod::Optimize,
                criterion: opts.criterion,
                certificate: None,
                limitations: efficiency_limitations(arm),
                fallbacks: vec![Infeasibility::NoiseModel],
                inside_region,
            });
        }
    }
    let (plan, method) = match opts.method {
        PlanMethod::Fourier => (
            fourier(arm, m, opts.seed).map_err(Error::Infeasible)?,
            PlanMethod::Fourier,
        ),
        PlanMethod::TwoLevel => (two_level(arm, m).map_err(Error::Infeasible)?, PlanMethod::TwoLevel),
        PlanMethod::Optimize => (optimize_inner(arm, m, opts, &work)?, PlanMethod::Optimize),
        PlanMethod::Random => (
            random_plan(arm, m, opts.seed).map_err(Error::Infeasible)?,
            PlanMethod::Random,
        ),
        PlanMethod::Auto => match two_level(arm, m) {
            Ok(p) => (p, PlanMethod::TwoLevel),
            Err(e1) => {
                fallbacks.push(e1);
                match fourier(arm, m, opts.seed) {
                    Ok(p) => (p, PlanMethod::Fourier),
                    Err(e2) => {
                        fallbacks.push(e2);
                        (optimize_inner(arm, m, opts, &work)?, PlanMethod::Optimize)
                    }
                }
            }
        },
    };
    let info = Information::new(arm, &plan);
    let d_efficiency = info.d_efficiency();
    let certificate = if opts.certify && opts.criterion == Criterion::D && m >= pc {
        let design_work = work.load(AtomicOrdering::Relaxed) as f64 * line_search_work(pc);
        let copts = CertifyOptions {
            seed: opts.seed,
            work: CERTIFICATE_FLOOR_WORK.max(20.0 * design_work),
            cancel: hooks.cancel,
            progress: hooks.progress,
        };
        Some(certify_with(arm, &plan, &copts)?)
    } else {
        None
    };
    let feas = Feasible::new(arm);
    let inside_region = plan.poses().all(|q| feas.contains(q));
    Ok(DesignedPlan {
        plan,
        method,
        criterion: opts.criterion,
        d_efficiency,
        certificate,
        limitations: efficiency_limitations(arm),
        fallbacks,
        inside_region,
    })
}

/// Designs a plan of m poses for the test-pose criterion (docs/theory.md §5) with
/// [`optimize_for_test_poses`], scored like [`design`].
pub fn design_for_test_poses(arm: &PlanarArm, m: usize, opts: &DesignOptions, test: &Plan) -> Result<DesignedPlan> {
    let pc = arm.complex_params();
    if m < pc {
        return Err(Error::Infeasible(Infeasibility::TooFewPoses { m, min: pc }));
    }
    let plan = optimize_for_test_poses(arm, m, opts, test)?;
    let info = Information::new(arm, &plan);
    let feas = Feasible::new(arm);
    let inside_region = plan.poses().all(|q| feas.contains(q));
    Ok(DesignedPlan {
        inside_region,
        d_efficiency: info.d_efficiency(),
        plan,
        method: PlanMethod::Optimize,
        criterion: Criterion::Test,
        certificate: None,
        limitations: efficiency_limitations(arm),
        fallbacks: Vec::new(),
    })
}
