//! `plan`: design a calibration plan for any robot, and its JSON document.
//!
//! A planar arm in its joint box takes the planar designer (closed forms, the complex
//! exchange and the certificate, `design::planar::designer`); a pool (`--candidates`) and
//! every other arm take the generic designs of the identified set: the exact
//! selection from the pool with its certificate (`design::pool`), or the coordinate
//! exchange in the joint box with its continuous refinement (`design::exchange`,
//! `design::refine`). The efficiency is [`super::efficiency`]'s, the prediction
//! [`super::prediction`]'s.

use nalgebra::DMatrix;
use serde::Serialize;
use serde_json::Value;

use super::efficiency::{kept_design, planar_efficiency, pool_efficiency, BoundKind, Efficiency};
use super::identified::{factors, identified_set, random_pool, IDENTIFIABILITY_SEED};
use super::json::to_value;
use super::noise::optional_sigma;
use super::prediction::{predict, PredictedDocument, Prediction};
use crate::design::exchange::{exchange, exchange_for_test_poses, ExchangeOptions};
use crate::design::options::{CancelFlag, ProgressHook};
use crate::design::pool::{select_from_pool, PoolOptions};
use crate::design::refine::{refine, RefineCriterion, RefineOptions};
use crate::design::{
    design_for_test_poses, design_with, poses_for_target_with, AccuracyTarget, DesignHooks, DesignOptions,
    DesignedPlan, PlanMethod,
};
use crate::error::infeasibility::Infeasibility;
use crate::error::{DataError, Error, OptionsError, Result};
use crate::information::criterion::Criterion;
use crate::information::matrix::rank_deficiency;
use crate::information::Information;
use crate::limits::MAX_POSES;
use crate::model::calibration_model::{CalibrationModel, JointKind, ParamKind};
use crate::model::plan::Plan;
use crate::model::robot::Robot;
use crate::model::subset::Subset;

/// What to design: m poses, or the smallest m that reaches a target accuracy.
#[derive(Debug, Clone, Default)]
pub struct PlanRequest {
    /// Number of poses m; `None` with a target below.
    pub points: Option<usize>,
    /// Method, criterion, seed, starts, certificate.
    pub options: DesignOptions,
    /// Choose the smallest m whose plan gives σ ≤ this for every length parameter
    /// (Δl_k of a planar arm; length unit).
    pub target_dl_std: Option<f64>,
    /// Choose the smallest m whose plan gives σ ≤ this for every angle parameter
    /// (Δθ_k of a planar arm; degrees).
    pub target_dtheta_std_deg: Option<f64>,
    /// Measurement sigma for the prediction; `None`: the robot's.
    pub sigma: Option<f64>,
    /// Test poses for [`Criterion::Test`].
    pub test_poses: Option<Plan>,
    /// Select the poses from this pool instead of the joint box.
    pub candidates: Option<Plan>,
    /// The payloads (kg) each pose may carry (`--payloads 0,10,20`): the design chooses
    /// every pose's payload with its joints (docs/theory.md §10). A pool's poses are
    /// each taken at every payload. `None`: the robot file's payload.
    pub payloads: Option<Vec<f64>>,
}

impl PlanRequest {
    fn targeted(&self) -> bool {
        self.target_dl_std.is_some() || self.target_dtheta_std_deg.is_some()
    }

    /// Checks the request against the robot, once: the design options, one of m or a
    /// target, test poses with the test-pose criterion and only with it, and the
    /// methods and criteria the robot's design space supports (the closed forms and
    /// the e and g criteria are the planar arm's; a pool is designed D-optimally).
    pub fn validate(&self, robot: &Robot) -> Result<(), OptionsError> {
        self.options.validate()?;
        if self.targeted() && self.points.is_some() {
            return Err(OptionsError::Conflict(
                "give either --points M or a target (--target-dl-std / --target-dtheta-std), not both",
            ));
        }
        if !self.targeted() && self.points.is_none() {
            return Err(OptionsError::Conflict(
                "give --points M, or a target with --target-dl-std / --target-dtheta-std",
            ));
        }
        if let Some(m) = self.points.filter(|&m| m > MAX_POSES) {
            return Err(OptionsError::OutOfRange {
                name: "points",
                value: m as f64,
                requirement: "at most 1000000 (docs/formats.md \"Limits\")",
            });
        }
        let test = self.options.criterion == Criterion::Test;
        if test != self.test_poses.is_some() && !(test && self.targeted()) {
            return Err(OptionsError::Conflict(
                "--criterion test needs --test-poses FILE, and --test-poses goes with --criterion test",
            ));
        }
        for (name, v) in [
            ("target_dl_std", self.target_dl_std),
            ("target_dtheta_std", self.target_dtheta_std_deg),
        ] {
            if let Some(v) = v.filter(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(OptionsError::OutOfRange {
                    name,
                    value: v,
                    requirement: "a finite number > 0",
                });
            }
        }
        let closed_form = matches!(self.options.method, PlanMethod::Fourier | PlanMethod::TwoLevel);
        if self.candidates.is_some() {
            if self.options.criterion != Criterion::D {
                return Err(OptionsError::Conflict(
                    "--candidates selects a D-optimal plan from the pool: give --criterion d",
                ));
            }
            if closed_form || self.options.method == PlanMethod::Random {
                return Err(OptionsError::Conflict(
                    "--candidates selects from the pool: give --method auto or optimize",
                ));
            }
        }
        if robot.planar().is_none() {
            if closed_form {
                return Err(OptionsError::Conflict(
                    "this robot takes --method auto, optimize or random (the closed forms fourier and two-level are the planar arm's)",
                ));
            }
            if matches!(self.options.criterion, Criterion::E | Criterion::G) {
                return Err(OptionsError::Conflict(
                    "this robot takes --criterion d, a or test (e and g are the planar arm's)",
                ));
            }
        }
        Ok(())
    }
}

/// A designed plan, with the robot and sigma its prediction uses.
#[derive(Debug, Clone)]
pub struct PlanOutcome {
    /// The robot, with the request's sigma in force.
    pub robot: Robot,
    /// The plan (model coordinates).
    pub plan: Plan,
    /// The method that made it.
    pub method: &'static str,
    /// The criterion it was optimised for.
    pub criterion: &'static str,
    /// The identified parameters, by index in the model's layout.
    pub kept: Vec<usize>,
    /// The sigma of the prediction, if any is known.
    pub sigma: Option<f64>,
    /// The m chosen for a target accuracy.
    pub chosen_m: Option<usize>,
    /// The D-efficiency and its bound.
    pub efficiency: Efficiency,
    /// The planar designer's plan, with its certificate, limitations and fallbacks.
    pub designed: Option<DesignedPlan>,
    /// The predicted accuracy, with a sigma.
    pub prediction: Option<Prediction>,
}

/// The criterion's name as documents give it.
fn criterion_name(c: Criterion) -> &'static str {
    c.name()
}

/// Designs the plan of `request` for `robot` (module docs).
///
/// Errors: invalid options or sigma; [`Error::NotIdentifiable`] or
/// [`Error::RankDeficient`] when the plan found does not identify every identified
/// parameter (too few poses for the limits); [`Error::Cancelled`].
pub fn plan(robot: &Robot, request: &PlanRequest, hooks: &DesignHooks) -> Result<PlanOutcome> {
    request.validate(robot)?;
    let (robot, sigma) = optional_sigma(request.sigma, robot)?;
    let expanded;
    let (robot, request) = match &request.payloads {
        Some(levels) => {
            let robot = robot.with_payload_levels(levels)?;
            expanded = PlanRequest {
                candidates: request
                    .candidates
                    .as_ref()
                    .map(|c| at_every_payload(&robot, c))
                    .transpose()?,
                ..request.clone()
            };
            (robot, &expanded)
        }
        None => (robot, request),
    };
    let set = identified_set(&robot, IDENTIFIABILITY_SEED)?;
    let mut out = match (robot.planar(), &request.candidates) {
        (Some(arm), None) => {
            let opts = &request.options;
            let (designed, chosen_m) = if request.targeted() {
                let s = sigma.ok_or(Error::Data(DataError::NoSigma))?;
                let target = AccuracyTarget {
                    sigma: s,
                    dl_std: request.target_dl_std,
                    dtheta_std_rad: request.target_dtheta_std_deg.map(f64::to_radians),
                };
                let t = poses_for_target_with(arm, &target, opts, hooks)?;
                (t.designed, Some(t.m))
            } else {
                let m = request.points.unwrap_or(0);
                match (&request.test_poses, opts.criterion) {
                    (Some(test), Criterion::Test) => (design_for_test_poses(arm, m, opts, test)?, None),
                    _ => (design_with(arm, m, opts, hooks)?, None),
                }
            };
            let info = Information::new(arm, &designed.plan);
            let id = info.identifiability();
            if !id.identifiable() {
                return Err(Error::NotIdentifiable(Box::new(id)));
            }
            let cert = designed.certificate.as_ref();
            PlanOutcome {
                plan: designed.plan.clone(),
                method: designed.method.name(),
                criterion: criterion_name(designed.criterion),
                kept: set.kept.clone(),
                sigma,
                chosen_m,
                efficiency: Efficiency {
                    d_efficiency: Some(designed.d_efficiency),
                    bound: cert.map(|c| c.lower_bound),
                    kind: cert.map(|_| BoundKind::Certified),
                    approximate: None,
                },
                designed: Some(designed),
                prediction: None,
                robot: robot.clone(),
            }
        }
        _ if request.targeted() => plan_for_target(&robot, &set.kept, request, sigma, hooks)?,
        _ => design_model(&robot, &set.kept, request, request.points.unwrap_or(0), sigma, hooks)?,
    };
    out.prediction = sigma.and_then(|s| predict(&out.robot, &out.kept, &out.plan, s));
    Ok(out)
}

/// The pool's poses, each at every payload level of `robot` (`plan --candidates` with
/// `--payloads`). Errors: more than 10⁶ poses in all.
fn at_every_payload(robot: &Robot, pool: &Plan) -> Result<Plan> {
    let (Some((k, _)), Some(levels)) = (robot.payload_column(), robot.payload_levels()) else {
        return Ok(pool.clone());
    };
    let total = pool.m().saturating_mul(levels.len());
    if total > MAX_POSES {
        return Err(Error::Options(OptionsError::OutOfRange {
            name: "candidates",
            value: total as f64,
            requirement: "at most 1000000 poses times payloads (docs/formats.md \"Limits\")",
        }));
    }
    let mut q = Vec::with_capacity(total * pool.n());
    for pose in pool.poses() {
        for &m in levels {
            let at = q.len() + k;
            q.extend_from_slice(pose);
            q[at] = m;
        }
    }
    Ok(Plan::from_flat(pool.n(), q)?)
}

/// Sweeps of each start of the coordinate exchange before the continuous refinement
/// polishes its best plan. In the joint box three find the basin and the refinement
/// (L-BFGS on all poses, `design/refine.rs`) climbs it: measured on 25 plans (UR5,
/// Panda, LR Mate with its coupled motors; m = 20–60; five seeds) against eight sweeps
/// and the steepest ascent used before, (1/p)·log det M was higher in 24 (by 8·10⁻⁶ to
/// 5.6·10⁻³) and lower in one (Panda, m = 20, by 3.5·10⁻³), in half the time; for the
/// test poses (UR5, 10 of them, seeds 1–3) the worst variance was 0.3–0.9 % lower in
/// 0.43 of the time; for A (UR5 seeds 1–3, Panda seeds 1–2) tr M⁻¹ was lower in all. Under a field of view eight: poses held at the region's edge are
/// moved by the exchange, not by the refinement (UR5 in a box of the workspace, seeds
/// 1–3: three sweeps ended 0.007–0.012 lower, eight 10⁻⁴ higher than before).
fn exchange_sweeps(robot: &Robot) -> usize {
    if robot.has_region() {
        8
    } else {
        3
    }
}

/// A generic design of m poses on the identified set `kept` (module docs): from the
/// pool, at random, or in the joint box; refused when it does not identify the set.
fn design_model(
    robot: &Robot,
    kept: &[usize],
    request: &PlanRequest,
    m: usize,
    sigma: Option<f64>,
    hooks: &DesignHooks,
) -> Result<PlanOutcome> {
    let cancel = CancelFlag(hooks.cancel);
    let opts = &request.options;
    // The progress of the stages, as parts of the whole (measured on the UR5 and the
    // Panda, one thread: the exchange 0.16–0.29 s, the refinement 0.14–0.21 s, the
    // reference design 0.25–0.85 s the first time for a robot and 10 ms once stored;
    // a pool's approximate design half, its exact selection the rest).
    let stage = |lo: f64, hi: f64| move |f: f64| ProgressHook(hooks.progress).report(lo + (hi - lo) * f);
    let (exchanged, refined) = if opts.certify { (0.35, 0.65) } else { (0.55, 1.0) };
    let exchange_progress = stage(0.0, exchanged);
    let refine_progress = stage(exchanged, refined);
    let reference_progress = stage(refined, 1.0);
    let pool_progress = stage(0.0, 0.5);
    let refine_options = RefineOptions {
        cancel,
        progress: ProgressHook(Some(&refine_progress)),
        ..RefineOptions::default()
    };
    let model = Subset {
        model: robot.model(),
        kept: kept.to_vec(),
    };
    let noise = robot.noise(sigma.unwrap_or(1.0));
    let p = model.param_count();
    let pool_options = PoolOptions {
        starts: opts.starts,
        seed: opts.seed,
        ..PoolOptions::default()
    };
    if m == 0 {
        return Err(Error::Infeasible(Infeasibility::TooFewPoses {
            m,
            min: p.div_ceil(model.obs_dim()),
        }));
    }
    let (plan, method, approximate) = match &request.candidates {
        Some(pool) => {
            let f: Vec<DMatrix<f64>> = factors(&model, pool, &noise)
                .into_iter()
                .map(|f| f.unwrap_or_else(|| DMatrix::zeros(model.obs_dim(), p)))
                .collect();
            // Kept in the store, as `evaluate --candidates` reads it (the same design).
            let approx = kept_design(
                &f,
                &pool_options,
                &DesignHooks {
                    progress: Some(&pool_progress),
                    ..*hooks
                },
                |_| Ok(None),
            )?;
            let sel = select_from_pool(&f, m, approx.as_ref(), &pool_options)?.ok_or(Error::Infeasible(
                Infeasibility::Pool {
                    poses: pool.m(),
                    params: p,
                    min: p.div_ceil(model.obs_dim()),
                },
            ))?;
            let rows: Vec<Vec<f64>> = sel.chosen.iter().map(|&c| pool.pose(c).to_vec()).collect();
            (Plan::from_rows(model.dof(), &rows)?, "candidates", approx)
        }
        None if opts.method == PlanMethod::Random => (random_pool(&model, m, opts.seed ^ 0x5eed)?, "random", None),
        None if opts.criterion == Criterion::Test => {
            let test = request
                .test_poses
                .as_ref()
                .ok_or(Error::Options(OptionsError::Conflict(
                    "--criterion test needs --test-poses FILE",
                )))?;
            let options = ExchangeOptions {
                criterion: Criterion::D,
                starts: opts.starts,
                sweeps: exchange_sweeps(robot),
                seed: opts.seed,
                cancel,
                progress: ProgressHook(Some(&exchange_progress)),
            };
            let exchanged = exchange_for_test_poses(&model, m, Some(&noise), test, &options)?.plan;
            // Polished on the test-pose criterion itself, which never rises.
            let plan = refine(
                &model,
                &exchanged,
                Some(&noise),
                &RefineCriterion::Test(test),
                &refine_options,
            )
            .map_or(exchanged, |r| r.0);
            (plan, "optimize", None)
        }
        None => {
            let design = exchange(
                &model,
                m,
                Some(&noise),
                &ExchangeOptions {
                    criterion: opts.criterion,
                    starts: opts.starts,
                    sweeps: exchange_sweeps(robot),
                    seed: opts.seed,
                    cancel,
                    progress: ProgressHook(Some(&exchange_progress)),
                },
            )?;
            // The exchange finds the basin; a quasi-Newton ascent on all poses
            // together climbs it, on the plan's own criterion (D or A).
            let criterion = match opts.criterion {
                Criterion::A => RefineCriterion::A,
                _ => RefineCriterion::D,
            };
            let plan = if opts.refine {
                refine(&model, &design.plan, Some(&noise), &criterion, &refine_options).map_or(design.plan, |r| r.0)
            } else {
                design.plan
            };
            (plan, "optimize", None)
        }
    };
    if cancel.is_set() {
        return Err(Error::Cancelled);
    }
    let plan = as_written(robot, plan);
    if let Some(verdict) = rank_deficiency(&model, &plan, &vec![0.0; p], Some(&noise)) {
        return Err(Error::RankDeficient(Box::new(verdict)));
    }
    let reference = DesignHooks {
        progress: Some(&reference_progress),
        ..*hooks
    };
    let mut efficiency = match (&request.candidates, opts.certify) {
        (Some(pool), _) => pool_efficiency(&model, &noise, &plan, Some(pool), opts.seed, approximate, &reference)?,
        (None, true) => pool_efficiency(&model, &noise, &plan, None, opts.seed, None, &reference)?,
        (None, false) => Efficiency::default(),
    };
    ProgressHook(hooks.progress).report(1.0);
    // A planar arm's D-efficiency is always against the Hadamard bound.
    if let Some(d) = planar_efficiency(robot, &plan) {
        efficiency.d_efficiency = Some(d);
    }
    Ok(PlanOutcome {
        robot: robot.clone(),
        plan,
        method,
        criterion: criterion_name(match opts.criterion {
            Criterion::A | Criterion::Test => opts.criterion,
            _ => Criterion::D,
        }),
        kept: kept.to_vec(),
        sigma,
        chosen_m: None,
        efficiency,
        designed: None,
        prediction: None,
    })
}

/// The plan as its file reads back: the poses through the robot's readings and back
/// ([`Robot::plan_rows`], [`Robot::plan_from_rows`]; a file writes every digit of a
/// reading) until they no longer change, at most four times (radians → degrees →
/// radians settles in two). What `plan` reports is then what `evaluate` computes from
/// the file, to the bit, and `evaluate` finds the reference design `plan` kept.
fn as_written(robot: &Robot, plan: Plan) -> Plan {
    let mut plan = plan;
    for _ in 0..4 {
        let Ok(back) = robot.plan_from_rows(&robot.plan_rows(&plan).concat()) else {
            break;
        };
        let same = back
            .as_flat()
            .iter()
            .zip(plan.as_flat())
            .all(|(a, b)| a.to_bits() == b.to_bits());
        plan = back;
        if same {
            break;
        }
    }
    plan
}

/// Most plans designed in one search for a target.
const MAX_DESIGNS: usize = 16;

/// The worst ratio σ_j/target_j of a plan's prediction; infinite when it does not
/// identify the set.
fn worst_ratio(robot: &Robot, kept: &[usize], plan: &Plan, sigma: f64, request: &PlanRequest) -> f64 {
    let Some(pred) = predict(robot, kept, plan, sigma) else {
        return f64::INFINITY;
    };
    let layout = robot.model().layout();
    kept.iter()
        .enumerate()
        .filter_map(|(a, &j)| {
            let sd = pred.covariance[(a, a)].max(0.0).sqrt();
            match layout.params[j].kind {
                ParamKind::Angle => request.target_dtheta_std_deg.map(|t| sd.to_degrees() / t),
                _ => request.target_dl_std.map(|t| sd / t),
            }
        })
        .fold(0.0, f64::max)
}

/// The least m whose designed plan predicts every identified length parameter to
/// σ ≤ `target_dl_std` and every angle parameter to σ ≤ `target_dtheta_std`, at σ.
///
/// Replicating a plan k times divides every σ_j by √k, so a plan of m poses with worst
/// ratio r = max_j σ_j/target_j suggests m·r² poses; the search designs there, then
/// bisects between the largest m that missed and the smallest that reached, designing
/// each (a designed plan is not exactly monotone in m; the answer is the least m found
/// to reach the target).
fn plan_for_target(
    robot: &Robot,
    kept: &[usize],
    request: &PlanRequest,
    sigma: Option<f64>,
    hooks: &DesignHooks,
) -> Result<PlanOutcome> {
    let s = sigma.ok_or(Error::Data(DataError::NoSigma))?;
    let model = Subset {
        model: robot.model(),
        kept: kept.to_vec(),
    };
    let (p, d) = (model.param_count(), model.obs_dim());
    // Each design of the search reports nothing; the search tells 1 − 2⁻ᵏ after its
    // k-th (their number is not known in advance).
    let quiet = DesignHooks {
        progress: None,
        ..*hooks
    };
    let designs = std::cell::Cell::new(0);
    let design = |m: usize| -> Result<(PlanOutcome, f64)> {
        let out = design_model(robot, kept, request, m, sigma, &quiet)?;
        designs.set(designs.get() + 1);
        ProgressHook(hooks.progress).report(1.0 - 0.5f64.powi(designs.get()));
        let r = worst_ratio(robot, kept, &out.plan, s, request);
        Ok((out, r))
    };
    // The fewest poses that can identify the set, with some redundancy to start.
    let least = p.div_ceil(d).max(1);
    let mut m = (3 * p).div_ceil(2 * d).max(least);
    let mut missed = least - 1;
    let mut reached: Option<(usize, PlanOutcome)> = None;
    let mut last_miss = (m, f64::INFINITY);
    for _ in 0..MAX_DESIGNS {
        let (out, r) = match design(m) {
            Ok(v) => v,
            Err(Error::RankDeficient(_)) => (design_model(robot, kept, request, m + 1, sigma, &quiet)?, f64::INFINITY),
            Err(e) => return Err(e),
        };
        if r <= 1.0 {
            reached = Some((m, out));
        } else {
            missed = missed.max(m);
            last_miss = (m, r);
        }
        let next = match &reached {
            Some((best, _)) if *best <= missed + 1 => break,
            Some((best, _)) => missed + (best - missed) / 2,
            None if r.is_finite() => ((m as f64 * r * r).ceil() as usize).max(m + 1),
            None => 2 * m,
        };
        m = next;
    }
    let (m, mut out) = reached.ok_or(Error::Infeasible(Infeasibility::TargetAccuracy {
        m: last_miss.0,
        ratio: last_miss.1,
    }))?;
    out.chosen_m = Some(m);
    Ok(out)
}

/// Distinct poses of a plan (a pool design may repeat one).
fn distinct(plan: &Plan) -> usize {
    let mut rows: Vec<Vec<u64>> = plan.poses().map(|q| q.iter().map(|v| v.to_bits()).collect()).collect();
    rows.sort();
    rows.dedup();
    rows.len()
}

impl PlanOutcome {
    /// Why efficiency 1 is out of reach (a planar arm): narrow joint ranges, and what
    /// the certificate proves the limits and the region cost against the Hadamard
    /// bound.
    pub fn limitations(&self) -> Vec<String> {
        let Some(d) = &self.designed else {
            return vec![];
        };
        let mut v: Vec<String> = d.limitations.iter().map(|l| l.to_string()).collect();
        if let Some(c) = d.certificate.as_ref().filter(|c| c.best_possible < 1.0 - 1e-9) {
            v.push(format!(
                "under the joint limits and the region no plan can exceed D-efficiency {} against the Hadamard bound (proven by the certificate)",
                crate::estimate::diagnostics::significant(c.best_possible, 4)
            ));
        }
        v
    }

    /// What the D-efficiency is measured against, in words.
    pub fn efficiency_reference(&self) -> &'static str {
        super::efficiency::reference_name(&self.robot, self.method == "candidates")
    }

    /// The plan's poses as readings in file units (degrees; the length unit for a
    /// prismatic joint).
    pub fn poses(&self) -> Vec<Vec<f64>> {
        self.robot.plan_rows(&self.plan)
    }

    /// The plan drawn as SVG (`plan --svg`), titled with the method and the
    /// D-efficiency: a planar arm's postures, annulus, region and points; a spatial
    /// arm's observed points in three views.
    #[cfg(feature = "render")]
    pub fn svg(&self) -> Result<String, crate::render::plot::PlotError> {
        let title = format!(
            "{}: {} poses, {} plan, D-efficiency {}",
            self.robot.name(),
            self.plan.m(),
            self.method,
            self.efficiency.d_efficiency.map_or("n/a".into(), |v| format!("{v:.4}"))
        );
        crate::render::plan_picture(&self.robot, &self.plan, &title)
    }

    /// The document of `plan --json` (docs/formats.md).
    pub fn to_json(&self) -> Value {
        to_value(&self.document())
    }

    /// The document of `plan --json`.
    pub fn document(&self) -> PlanDocument {
        let robot = &self.robot;
        let d = self.designed.as_ref();
        let cert = d.and_then(|d| d.certificate.as_ref());
        let rows = self.poses();
        let max_abs_q_deg = rows
            .iter()
            .flat_map(|r| {
                r.iter()
                    .enumerate()
                    .skip(1)
                    .filter(|(j, _)| robot.joint_kind(*j) == JointKind::Revolute)
                    .map(|(_, v)| v.abs())
            })
            .fold(0.0, f64::max);
        let inside_region = match d {
            Some(d) => d.inside_region,
            None => self.plan.poses().all(|q| robot.model().pose_allowed(q)),
        };
        PlanDocument {
            model: robot.kind(),
            n: robot.joint_count(),
            m: self.plan.m(),
            p: self.kept.len(),
            method: self.method,
            criterion: self.criterion,
            d_efficiency: self.efficiency.d_efficiency,
            certified_lower_bound: robot.planar().and(cert.map(|c| c.lower_bound)),
            efficiency_bound: self.efficiency.bound,
            efficiency_bound_kind: self.efficiency.kind.map(BoundKind::name),
            distinct: distinct(&self.plan),
            poses: rows,
            max_abs_q_deg,
            inside_region,
            efficiency_one_possible: d
                .map(|d| d.limitations.is_empty() && cert.is_none_or(|c| c.best_possible >= 1.0 - 1e-9)),
            limitations: self.limitations(),
            fallbacks: d.map_or(vec![], |d| d.fallbacks.iter().map(|f| f.to_string()).collect()),
            certificate: cert.map(|c| CertificateDocument {
                lower_bound: c.lower_bound,
                max_variance_bound: c.max_variance_bound,
                approximate_efficiency: c.approximate_efficiency,
                support: c.support,
                cells: c.cells,
                complete: c.complete,
                best_possible: c.best_possible,
            }),
            chosen_m: self.chosen_m,
            payloads: robot.payload_levels().map(<[f64]>::to_vec),
            predicted: self.prediction.as_ref().map(|p| PredictedDocument::of(robot, p)),
        }
    }
}

/// The document of `plan --json` (docs/formats.md): the poses, the plan's efficiency
/// and its bound, and the predicted accuracy. The same keys for every robot, `null`
/// where a key does not apply.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanDocument {
    /// "planar" (model (1): a planar robot file or a planar URDF chain) or "spatial".
    pub model: &'static str,
    /// Joints n.
    pub n: usize,
    /// Poses m.
    pub m: usize,
    /// Identified parameters p.
    pub p: usize,
    /// The method that made the plan.
    pub method: &'static str,
    /// The criterion it was optimised for.
    pub criterion: &'static str,
    /// D-efficiency against the reference of `commands::efficiency`.
    pub d_efficiency: Option<f64>,
    /// A planar arm's certified lower bound on the efficiency against the best exact
    /// plan under its limits and region.
    pub certified_lower_bound: Option<f64>,
    /// A lower bound on the D-efficiency against the best design of the space.
    pub efficiency_bound: Option<f64>,
    /// "certified" or "estimated".
    pub efficiency_bound_kind: Option<&'static str>,
    /// Distinct poses.
    pub distinct: usize,
    /// The poses (readings: degrees, the length unit for a prismatic joint).
    pub poses: Vec<Vec<f64>>,
    /// Largest |q_j| over the plan for revolute joints j ≥ 2 (deg).
    pub max_abs_q_deg: f64,
    /// Whether every pose is inside the region (and the joint limits).
    pub inside_region: bool,
    /// Whether a planar arm's joint ranges admit efficiency 1 against the Hadamard bound.
    pub efficiency_one_possible: Option<bool>,
    /// Why they do not.
    pub limitations: Vec<String>,
    /// Methods tried and abandoned, with why.
    pub fallbacks: Vec<String>,
    /// A planar arm's certificate, when computed.
    pub certificate: Option<CertificateDocument>,
    /// The m chosen for a target accuracy.
    pub chosen_m: Option<usize>,
    /// The payloads (kg) the design chose each pose's among, when each pose carries
    /// one (the plan's `payload` column: an arm with compliant joints); `null`
    /// otherwise.
    pub payloads: Option<Vec<f64>>,
    /// The predicted accuracy, with a sigma.
    pub predicted: Option<PredictedDocument>,
}

/// The certificate of `plan --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CertificateDocument {
    /// The certified lower bound on the efficiency.
    pub lower_bound: f64,
    /// The bound on max_x d(x, ξ_a).
    pub max_variance_bound: f64,
    /// The plan's efficiency against the approximate design.
    pub approximate_efficiency: f64,
    /// Support points of the approximate design.
    pub support: usize,
    /// Branch-and-bound cells.
    pub cells: usize,
    /// Whether the search finished within its budget.
    pub complete: bool,
    /// The best efficiency any plan can have.
    pub best_possible: f64,
}
