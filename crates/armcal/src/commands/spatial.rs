//! The commands on a spatial robot (SPEC "Extension 2"): plan, evaluate, synth,
//! identify, simulate and compensate, each as a request, a function and a JSON
//! document, written on the generic algorithms of the lower layers through the
//! identified set of the model ([`Subset`]).
//!
//! Every command first fixes the identified set: the parameters that column-pivoted
//! QR of the regressor over seeded random configurations keeps
//! ([`identifiable_set`]); the others are held at zero.

use std::sync::atomic::AtomicBool;

use nalgebra::DMatrix;
use rand::SeedableRng;
use serde::Serialize;

use crate::commands::json::to_value;
use crate::compensation::inverse_kinematics::{inverse_kinematics, IkOptions, IkOutcome};
use crate::design::model_exchange::{exchange, sample_allowed, ExchangeOptions};
use crate::design::model_refine::{refine_d, RefineOptions};
use crate::design::pool::{approximate_design, select_from_pool, ApproximateDesign, PoolOptions};
use crate::error::infeasibility::Infeasibility;
use crate::error::{Error, Result};
use crate::estimate::identification::IterativeOptions;
use crate::estimate::iterative::fit;
use crate::estimate::robust::{fit_robust, RobustLoss};
use crate::information::criteria::Criterion;
use crate::information::identifiable_set::{identifiable_set, IdentifiabilityOptions, IdentifiableSet};
use crate::information::model_information::{information_matrix, pose_rows, rank_deficiency, scaled};
use crate::information::observability::{observability, scaled_singular_values, Observability};
use crate::io::spatial_robot::{SpatialMeasurements, SpatialRobot};
use crate::linalg::log_det_spd;
use crate::model::calibration_model::{CalibrationModel, ParamKind, ParamLayout};
use crate::model::observation_noise::ObservationNoise;
use crate::model::plan::Plan;
use crate::model::spatial::Measure;
use crate::model::subset::Subset;
use crate::simulation::model_simulation::{simulate_model, synthesize_model, ModelSimulationOptions};

/// The observation noise of a spatial robot: σ² on every position coordinate and
/// σ_angle² on every orientation angle (diagonal).
pub fn spatial_noise(robot: &SpatialRobot, sigma: f64) -> ObservationNoise {
    let arm = &robot.arm;
    let d = arm.obs_dim();
    let mut device = DMatrix::identity(d, d) * (sigma * sigma);
    if arm.measure == Measure::Pose {
        for c in 3..6 {
            device[(c, c)] = robot.sigma_angle * robot.sigma_angle;
        }
    }
    ObservationNoise {
        device,
        joint_sigma: vec![0.0; arm.n()],
    }
}

/// The identified set of a spatial robot (module docs), under its noise.
pub fn spatial_identified(robot: &SpatialRobot, seed: u64) -> IdentifiableSet {
    let noise = spatial_noise(robot, robot.sigma);
    identifiable_set(&robot.arm, Some(&noise), &IdentifiabilityOptions { samples: 100, seed })
}

/// A parameter's value in output units: degrees for angles.
fn shown(kind: ParamKind, v: f64) -> f64 {
    if kind == ParamKind::Angle {
        v.to_degrees()
    } else {
        v
    }
}

/// A parameter held at zero and what absorbs it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FixedDocument {
    /// The parameter.
    pub name: String,
    /// The identified parameters that absorb its effect, largest coefficient first.
    pub absorbed_into: Vec<String>,
    /// Their coefficients: π_k moves by coefficient·π_f (in output units).
    pub coefficients: Vec<f64>,
}

/// The fixed parameters of an identified set, for JSON.
pub fn fixed_documents(layout: &ParamLayout, set: &IdentifiableSet) -> Vec<FixedDocument> {
    set.fixed
        .iter()
        .map(|f| {
            let kf = layout.params[f.index].kind;
            FixedDocument {
                name: layout.params[f.index].name.clone(),
                absorbed_into: f
                    .absorbed_into
                    .iter()
                    .map(|(k, _)| layout.params[*k].name.clone())
                    .collect(),
                coefficients: f
                    .absorbed_into
                    .iter()
                    .map(|(k, c)| {
                        // c converts π_f into π_k in internal units (rad, length).
                        shown(layout.params[*k].kind, 1.0) * c / shown(kf, 1.0)
                    })
                    .collect(),
            }
        })
        .collect()
}

/// Pose factors F = L⁻¹·J·S (k × p) of the identified set at the nominal parameters.
fn factors<M: CalibrationModel + ?Sized>(
    model: &M,
    poses: &Plan,
    noise: &ObservationNoise,
) -> Vec<Option<DMatrix<f64>>> {
    let scales = model.scales();
    let zero = vec![0.0; scales.len()];
    poses
        .poses()
        .map(|q| {
            let mut f = pose_rows(model, q, &zero, None, Some(noise))?.jacobian;
            for (j, s) in scales.iter().enumerate() {
                f.column_mut(j).scale_mut(*s);
            }
            Some(f)
        })
        .collect()
}

fn plan_log_det(factors: &[DMatrix<f64>]) -> Option<f64> {
    let p = factors.first()?.ncols();
    let m = factors.iter().fold(DMatrix::zeros(p, p), |a, f| a + f.transpose() * f);
    log_det_spd(&m)
}

/// Random allowed poses (seeded), for the estimated optimum over the joint box.
fn random_pool<M: CalibrationModel + ?Sized>(model: &M, count: usize, seed: u64) -> Result<Plan> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(31);
    let rows: Vec<Vec<f64>> = (0..count)
        .map(|_| sample_allowed(model, &mut rng))
        .collect::<Option<_>>()
        .ok_or(Error::Infeasible(Infeasibility::NoFeasiblePose))?;
    Ok(Plan::from_rows(model.dof(), &rows)?)
}

/// How a spatial plan is designed.
#[derive(Debug, Clone, PartialEq)]
pub enum SpatialPlanMethod {
    /// Coordinate exchange in the continuous joint box.
    Optimize,
    /// Uniform random allowed poses.
    Random,
    /// Exact selection from a pool of candidate poses.
    Candidates(Plan),
}

/// A spatial `plan` request.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialPlanRequest {
    /// Poses m.
    pub m: usize,
    /// The method.
    pub method: SpatialPlanMethod,
    /// D or A (the continuous exchange); D for a pool.
    pub criterion: Criterion,
    /// Random starts.
    pub starts: usize,
    /// Seed of everything random.
    pub seed: u64,
    /// Compute the approximate optimum and the efficiency bound.
    pub certificate: bool,
}

/// The outcome of a spatial `plan`.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialPlanOutcome {
    /// The plan.
    pub plan: Plan,
    /// Number of identified parameters p.
    pub p: usize,
    /// The method's name.
    pub method: &'static str,
    /// The criterion's name.
    pub criterion: &'static str,
    /// (det M(plan)/det M*)^{1/p}, M* the best approximate design found (per pose).
    pub d_efficiency: Option<f64>,
    /// The lower bound on the D-efficiency against the true approximate optimum.
    pub efficiency_bound: Option<f64>,
    /// "certified" (a pool: the equivalence theorem) or "estimated" (the joint box:
    /// the optimum over a random pool).
    pub efficiency_bound_kind: &'static str,
    /// Distinct poses (a pool design may repeat one).
    pub distinct: usize,
    /// The approximate design behind the bound.
    pub approximate: Option<ApproximateDesign>,
}

/// The JSON document of a spatial plan (SPEC "Spatial commands and keys").
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpatialPlanDocument {
    /// "spatial".
    pub model: &'static str,
    /// Joints.
    pub n: usize,
    /// Poses.
    pub m: usize,
    /// Identified parameters.
    pub p: usize,
    /// The method.
    pub method: &'static str,
    /// The criterion.
    pub criterion: &'static str,
    /// D-efficiency against the best approximate design found.
    pub d_efficiency: Option<f64>,
    /// Lower bound on the D-efficiency.
    pub efficiency_bound: Option<f64>,
    /// "certified" or "estimated".
    pub efficiency_bound_kind: &'static str,
    /// Distinct poses.
    pub distinct: usize,
    /// The poses (degrees; prismatic joints in the length unit).
    pub poses: Vec<Vec<f64>>,
}

/// Joint values in output units (degrees for revolute joints).
fn shown_pose<M: CalibrationModel + ?Sized>(model: &M, q: &[f64]) -> Vec<f64> {
    q.iter()
        .enumerate()
        .map(|(j, &v)| match model.joint_kind(j) {
            crate::model::calibration_model::JointKind::Revolute => v.to_degrees(),
            crate::model::calibration_model::JointKind::Prismatic => v,
        })
        .collect()
}

impl SpatialPlanOutcome {
    /// The JSON document.
    pub fn document(&self, robot: &SpatialRobot) -> SpatialPlanDocument {
        SpatialPlanDocument {
            model: "spatial",
            n: self.plan.n(),
            m: self.plan.m(),
            p: self.p,
            method: self.method,
            criterion: self.criterion,
            d_efficiency: self.d_efficiency,
            efficiency_bound: self.efficiency_bound,
            efficiency_bound_kind: self.efficiency_bound_kind,
            distinct: self.distinct,
            poses: self.plan.poses().map(|q| shown_pose(&robot.arm, q)).collect(),
        }
    }
    /// The document as JSON.
    pub fn to_json(&self, robot: &SpatialRobot) -> serde_json::Value {
        to_value(&self.document(robot))
    }
}

fn distinct(plan: &Plan) -> usize {
    let mut rows: Vec<Vec<u64>> = plan.poses().map(|q| q.iter().map(|v| v.to_bits()).collect()).collect();
    rows.sort();
    rows.dedup();
    rows.len()
}

/// Designs a spatial plan (module docs; SPEC `plan`).
pub fn spatial_plan(robot: &SpatialRobot, request: &SpatialPlanRequest) -> Result<SpatialPlanOutcome> {
    let set = spatial_identified(robot, request.seed);
    let model = Subset {
        model: &robot.arm,
        kept: set.kept.clone(),
    };
    let noise = spatial_noise(robot, robot.sigma);
    let p = model.param_count();
    let pool_options = PoolOptions {
        starts: request.starts,
        seed: request.seed,
        ..PoolOptions::default()
    };
    let criterion_name = match request.criterion {
        Criterion::A => "a",
        _ => "d",
    };
    let (plan, method, approximate, kind) = match &request.method {
        SpatialPlanMethod::Candidates(pool) => {
            let f: Vec<DMatrix<f64>> = factors(&model, pool, &noise)
                .into_iter()
                .map(|f| f.unwrap_or_else(|| DMatrix::zeros(model.obs_dim(), p)))
                .collect();
            let approx = approximate_design(&f, &pool_options)?;
            let sel = select_from_pool(&f, request.m, approx.as_ref(), &pool_options)?
                .ok_or(Error::Infeasible(Infeasibility::NoFeasiblePose))?;
            let rows: Vec<Vec<f64>> = sel.chosen.iter().map(|&c| pool.pose(c).to_vec()).collect();
            (Plan::from_rows(model.dof(), &rows)?, "candidates", approx, "certified")
        }
        SpatialPlanMethod::Random => (
            random_pool(&model, request.m, request.seed ^ 0x5eed)?,
            "random",
            None,
            "estimated",
        ),
        SpatialPlanMethod::Optimize => {
            let design = exchange(
                &model,
                request.m,
                Some(&noise),
                &ExchangeOptions {
                    criterion: request.criterion,
                    starts: request.starts,
                    // Eight sweeps find the basin (measured on the UR5: 0.9964 of the
                    // estimated optimum; thirty reach 0.9991 in four times the work),
                    // the refinement below polishes it to 0.9996.
                    sweeps: 8,
                    seed: request.seed,
                },
            )?;
            // The exchange finds the basin; a gradient step on all poses together
            // polishes it (D criterion).
            let plan = match request.criterion {
                Criterion::D => {
                    refine_d(&model, &design.plan, Some(&noise), &RefineOptions::default()).map_or(design.plan, |r| r.0)
                }
                _ => design.plan,
            };
            (plan, "optimize", None, "estimated")
        }
    };
    // The approximate optimum: over the pool given, else over a random pool of the box
    // joined with the plan's own poses.
    let approximate = match (approximate, request.certificate) {
        (Some(a), _) => Some(a),
        (None, false) => None,
        (None, true) => {
            let pool = random_pool(&model, 1000, request.seed)?;
            let joined = Plan::from_flat(model.dof(), [pool.as_flat(), plan.as_flat()].concat())?;
            let f: Vec<DMatrix<f64>> = factors(&model, &joined, &noise).into_iter().flatten().collect();
            approximate_design(&f, &pool_options)?
        }
    };
    let plan_f: Vec<DMatrix<f64>> = factors(&model, &plan, &noise).into_iter().flatten().collect();
    let ld = plan_log_det(&plan_f);
    let per_pose = |ld: f64| ld - p as f64 * (plan.m() as f64).ln();
    let (d_efficiency, efficiency_bound) = match (ld, &approximate) {
        (Some(ld), Some(a)) => (
            Some(((per_pose(ld) - a.log_det) / p as f64).exp()),
            Some(((per_pose(ld) - a.log_det_bound(p)) / p as f64).exp()),
        ),
        _ => (None, None),
    };
    Ok(SpatialPlanOutcome {
        distinct: distinct(&plan),
        plan,
        p,
        method,
        criterion: criterion_name,
        d_efficiency,
        efficiency_bound,
        efficiency_bound_kind: kind,
        approximate,
    })
}

/// The JSON document of a spatial `evaluate` (SPEC keys).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpatialEvaluateDocument {
    /// "spatial".
    pub model: &'static str,
    /// Joints.
    pub n: usize,
    /// Poses.
    pub m: usize,
    /// Identified parameters.
    pub p: usize,
    /// Whether the plan identifies every parameter of the identified set.
    pub identifiable: bool,
    /// Why not, when it does not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Numerical rank of the plan's regressor.
    pub rank: usize,
    /// log det of the scaled information M_s.
    pub log_det: Option<f64>,
    /// D-efficiency against the approximate optimum over a random pool of the box.
    pub d_efficiency: Option<f64>,
    /// σ_max/σ_min of the column-scaled regressor.
    pub condition_number: f64,
    /// O1–O4.
    pub observability: ObservabilityDocument,
    /// The predicted accuracy.
    pub predicted: SpatialPredictedDocument,
}

/// O1–O4 for JSON.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ObservabilityDocument {
    /// Borm and Menq.
    pub o1: f64,
    /// Driels and Pathre.
    pub o2: f64,
    /// Nahvi et al.
    pub o3: f64,
    /// Nahvi and Hollerbach.
    pub o4: f64,
}

impl From<Observability> for ObservabilityDocument {
    fn from(o: Observability) -> Self {
        ObservabilityDocument {
            o1: o.o1,
            o2: o.o2,
            o3: o.o3,
            o4: o.o4,
        }
    }
}

/// One parameter's predicted standard deviation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParamStd {
    /// The name.
    pub name: String,
    /// σ (length unit, or degrees).
    pub std: f64,
}

/// The predicted accuracy of a spatial plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpatialPredictedDocument {
    /// σ used.
    pub sigma: f64,
    /// Per identified parameter.
    pub parameters: Vec<ParamStd>,
    /// RMS over 200 seeded random poses of the predicted position error of the
    /// calibrated model, √(tr(J_x·C·J_xᵀ)/3) per point.
    pub endeffector_rms: Option<f64>,
}

/// Scores a spatial plan (SPEC `evaluate`); a plan that cannot identify the set is
/// reported with `identifiable: false`, not refused.
pub fn spatial_evaluate(robot: &SpatialRobot, plan: &Plan, sigma: f64, seed: u64) -> Result<SpatialEvaluateDocument> {
    let set = spatial_identified(robot, seed);
    let model = Subset {
        model: &robot.arm,
        kept: set.kept.clone(),
    };
    let noise = spatial_noise(robot, sigma);
    let p = model.param_count();
    let layout = model.layout();
    let sv = scaled_singular_values(&model, plan, Some(&noise));
    let deficiency = rank_deficiency(&model, plan, &vec![0.0; p], Some(&noise));
    let rank = deficiency.as_ref().map_or(p, |d| d.rank);
    let info = information_matrix(&model, plan, &vec![0.0; p], Some(&noise))
        .ok_or(crate::error::DataError::BadCovariance { pose: 1 })?;
    let log_det = log_det_spd(&scaled(&info, &layout.scales()));
    let covariance = info.clone().cholesky().map(|c| c.inverse());
    let parameters = match &covariance {
        Some(c) if deficiency.is_none() => layout
            .params
            .iter()
            .enumerate()
            .map(|(j, prm)| ParamStd {
                name: prm.name.clone(),
                std: shown(prm.kind, c[(j, j)].max(0.0).sqrt()),
            })
            .collect(),
        _ => vec![],
    };
    let endeffector_rms = match &covariance {
        Some(c) if deficiency.is_none() => {
            let test = random_pool(&model, 200, seed ^ 0xe7a1)?;
            let d = model.obs_dim();
            let mut total = 0.0;
            let mut count = 0usize;
            let zero = vec![0.0; p];
            let mut j = DMatrix::zeros(d, p);
            for q in test.poses() {
                model.param_jacobian(q, &zero, j.as_view_mut());
                let v = &j * c * j.transpose();
                let points = if robot.arm.measure == Measure::Pose { 1 } else { d / 3 };
                for k in 0..points {
                    total += (0..3).map(|r| v[(3 * k + r, 3 * k + r)]).sum::<f64>() / 3.0;
                    count += 1;
                }
            }
            Some((total / count.max(1) as f64).sqrt())
        }
        _ => None,
    };
    let d_efficiency = match (log_det, deficiency.is_none()) {
        (Some(_), true) => {
            let pool = random_pool(&model, 1000, seed)?;
            let f: Vec<DMatrix<f64>> = factors(&model, &pool, &noise).into_iter().flatten().collect();
            let plan_f: Vec<DMatrix<f64>> = factors(&model, plan, &noise).into_iter().flatten().collect();
            match (approximate_design(&f, &PoolOptions::default())?, plan_log_det(&plan_f)) {
                (Some(a), Some(ld)) => Some(((ld - p as f64 * (plan.m() as f64).ln() - a.log_det) / p as f64).exp()),
                _ => None,
            }
        }
        _ => None,
    };
    let (smax, smin) = (sv.first().copied().unwrap_or(0.0), sv.last().copied().unwrap_or(0.0));
    Ok(SpatialEvaluateDocument {
        model: "spatial",
        n: plan.n(),
        m: plan.m(),
        p,
        identifiable: deficiency.is_none(),
        reason: deficiency.map(|d| Error::RankDeficient(Box::new(d)).to_string()),
        rank,
        log_det,
        d_efficiency,
        condition_number: if smin > 0.0 { smax / smin } else { f64::INFINITY },
        observability: observability(&model, plan, Some(&noise)).into(),
        predicted: SpatialPredictedDocument {
            sigma,
            parameters,
            endeffector_rms,
        },
    })
}

/// Simulated measurements of a plan on the robot with the true errors `truth` (the
/// full parameter vector), with noise σ (0: noise-free).
pub fn spatial_synth(
    robot: &SpatialRobot,
    plan: &Plan,
    truth: &[f64],
    sigma: f64,
    seed: u64,
) -> Result<SpatialMeasurements> {
    let mut noise = spatial_noise(robot, sigma);
    if sigma == 0.0 {
        noise.device.fill(0.0);
    }
    let mut rng = crate::simulation::streams::trial_rng(seed, 0);
    let (_, observations) = synthesize_model(&robot.arm, plan, truth, &noise, &mut rng)?;
    Ok(SpatialMeasurements {
        plan: plan.clone(),
        observations,
    })
}

/// One identified parameter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimateDocument {
    /// The name.
    pub name: String,
    /// The estimate (length unit, or degrees).
    pub estimate: f64,
    /// Its standard deviation.
    pub std: Option<f64>,
}

/// The JSON document of a spatial `identify` (SPEC keys).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpatialIdentifyDocument {
    /// "spatial".
    pub model: &'static str,
    /// Joints.
    pub n: usize,
    /// Poses.
    pub m: usize,
    /// "iterative" (Gauss–Newton, GLS).
    pub method: &'static str,
    /// Gauss–Newton iterations.
    pub iterations: usize,
    /// The identified parameters.
    pub parameters: Vec<EstimateDocument>,
    /// The parameters held at zero and what absorbs them.
    pub fixed: Vec<FixedDocument>,
    /// √(RSS/(d·m − p)).
    pub sigma_hat: Option<f64>,
    /// RMS of the position residual vectors (length unit).
    pub rms_residual: f64,
    /// Largest position residual (length unit).
    pub max_residual: f64,
    /// Largest orientation residual (degrees), for pose measurements.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_angle_residual: Option<f64>,
    /// σ_max/σ_min of the column-scaled regressor of the plan.
    pub condition_number: f64,
    /// The robust reweighting, when asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robust: Option<SpatialRobustDocument>,
}

/// What a robust identification did.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpatialRobustDocument {
    /// "huber" or "tukey".
    pub loss: &'static str,
    /// The robust scale of the whitened residuals (≈ 1 when σ is right).
    pub scale: f64,
    /// Reweightings run.
    pub reweightings: usize,
    /// Poses with weight below 1.
    pub downweighted: Vec<DownweightedPose>,
}

/// One down-weighted pose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DownweightedPose {
    /// 1-based pose.
    pub pose: usize,
    /// Its weight in [0, 1).
    pub weight: f64,
}

/// The outcome of a spatial identification.
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialIdentifyOutcome {
    /// The full parameter vector (fixed ones at zero).
    pub params: Vec<f64>,
    /// Each pose's position residual (length unit; the RMS over its markers).
    pub pose_residuals: Vec<f64>,
    /// The document.
    pub document: SpatialIdentifyDocument,
}

/// Identifies the errors of a spatial robot (module docs; SPEC `identify`): generic
/// Gauss–Newton on the identified set, rows whitened by σ and σ_angle.
pub fn spatial_identify(
    robot: &SpatialRobot,
    data: &SpatialMeasurements,
    options: &IterativeOptions,
    robust: Option<RobustLoss>,
    seed: u64,
) -> Result<SpatialIdentifyOutcome> {
    let set = spatial_identified(robot, seed);
    let model = Subset {
        model: &robot.arm,
        kept: set.kept.clone(),
    };
    let noise = spatial_noise(robot, robot.sigma);
    let (f, robust_doc) = match robust {
        None => (
            fit(&model, &data.plan, &data.observations, Some(&noise), None, options)?,
            None,
        ),
        Some(loss) => {
            let r = fit_robust(&model, &data.plan, &data.observations, Some(&noise), loss, options)?;
            let downweighted = r
                .weights
                .iter()
                .enumerate()
                .filter(|(_, &w)| w < 1.0)
                .map(|(i, &w)| DownweightedPose { pose: i + 1, weight: w })
                .collect();
            let doc = SpatialRobustDocument {
                loss: match loss {
                    RobustLoss::Huber => "huber",
                    RobustLoss::Tukey => "tukey",
                },
                scale: r.scale,
                reweightings: r.iterations,
                downweighted,
            };
            (r.fit, Some(doc))
        }
    };
    let layout = model.layout();
    let full_layout = robot.arm.layout();
    let parameters = layout
        .params
        .iter()
        .enumerate()
        .map(|(j, prm)| EstimateDocument {
            name: prm.name.clone(),
            estimate: shown(prm.kind, f.params[j]),
            std: f
                .covariance
                .as_ref()
                .map(|c| shown(prm.kind, c[(j, j)].max(0.0).sqrt())),
        })
        .collect();
    let d = model.obs_dim();
    let m = data.plan.m();
    let pose = robot.arm.measure == Measure::Pose;
    let mut norms = vec![];
    let mut pose_residuals = Vec::with_capacity(m);
    let mut max_angle: f64 = 0.0;
    for i in 0..m {
        let r = &f.residuals[i * d..(i + 1) * d];
        let before = norms.len();
        if pose {
            norms.push((r[0] * r[0] + r[1] * r[1] + r[2] * r[2]).sqrt());
            max_angle = max_angle.max((r[3] * r[3] + r[4] * r[4] + r[5] * r[5]).sqrt().to_degrees());
        } else {
            norms.extend(r.chunks(3).map(|c| (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt()));
        }
        let own = &norms[before..];
        pose_residuals.push((own.iter().map(|v| v * v).sum::<f64>() / own.len() as f64).sqrt());
    }
    let rms = (norms.iter().map(|v| v * v).sum::<f64>() / norms.len().max(1) as f64).sqrt();
    let sigma_hat = (d * m)
        .checked_sub(model.param_count())
        .filter(|&v| v > 0)
        .map(|v| (f.rss / v as f64).sqrt());
    let sv = scaled_singular_values(&model, &data.plan, Some(&noise));
    let (smax, smin) = (sv.first().copied().unwrap_or(0.0), sv.last().copied().unwrap_or(0.0));
    Ok(SpatialIdentifyOutcome {
        params: model.expand(&f.params),
        pose_residuals,
        document: SpatialIdentifyDocument {
            model: "spatial",
            n: data.plan.n(),
            m,
            method: "iterative",
            iterations: f.report.iterations,
            parameters,
            fixed: fixed_documents(&full_layout, &set),
            sigma_hat,
            rms_residual: rms,
            max_residual: norms.iter().copied().fold(0.0, f64::max),
            max_angle_residual: pose.then_some(max_angle),
            condition_number: if smin > 0.0 { smax / smin } else { f64::INFINITY },
            robust: robust_doc,
        },
    })
}

/// One parameter's Monte Carlo statistics.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpreadDocument {
    /// The name.
    pub name: String,
    /// Mean of π̂ − π*.
    pub bias: f64,
    /// Standard deviation over the trials.
    pub std: f64,
    /// The predicted √(M⁻¹)_jj.
    pub predicted_std: f64,
}

/// The JSON document of a spatial `simulate`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SpatialSimulateDocument {
    /// "spatial".
    pub model: &'static str,
    /// Joints.
    pub n: usize,
    /// Poses.
    pub m: usize,
    /// Successful trials.
    pub trials: usize,
    /// Failed trials.
    pub failed: usize,
    /// Per identified parameter.
    pub parameters: Vec<SpreadDocument>,
}

/// Monte Carlo of a spatial plan: `trials` virtual experiments on the robot with
/// errors `truth` (full vector; its fixed entries are dropped: the truth lies in the
/// identified set), each identified by Gauss–Newton.
pub fn spatial_simulate(
    robot: &SpatialRobot,
    plan: &Plan,
    truth: &[f64],
    sigma: f64,
    options: &ModelSimulationOptions,
    progress: &(dyn Fn(usize) + Sync),
    cancel: &AtomicBool,
) -> Result<SpatialSimulateDocument> {
    let set = spatial_identified(robot, options.seed);
    let model = Subset {
        model: &robot.arm,
        kept: set.kept.clone(),
    };
    let noise = spatial_noise(robot, sigma);
    let kept_truth: Vec<f64> = set.kept.iter().map(|&k| truth[k]).collect();
    let s = simulate_model(&model, plan, &kept_truth, &noise, options, progress, cancel)?;
    let layout = model.layout();
    Ok(SpatialSimulateDocument {
        model: "spatial",
        n: plan.n(),
        m: plan.m(),
        trials: s.trials,
        failed: s.failed,
        parameters: layout
            .params
            .iter()
            .enumerate()
            .map(|(j, prm)| SpreadDocument {
                name: prm.name.clone(),
                bias: shown(prm.kind, s.bias[j]),
                std: shown(prm.kind, s.std[j]),
                predicted_std: shown(prm.kind, s.predicted_std[j]),
            })
            .collect(),
    })
}

/// Joint commands that put marker 1 (or the tool frame) of the calibrated robot
/// `params` on each target (x, y, z[, rotation vector]): damped Gauss–Newton IK from
/// the middle of the joint ranges, then from 8 seeded random starts, within the limits.
pub fn spatial_compensate(
    robot: &SpatialRobot,
    params: &[f64],
    targets: &[Vec<f64>],
    seed: u64,
) -> Result<Vec<IkOutcome>> {
    let arm = &robot.arm;
    // Marker 1 only: a one-marker view of the arm.
    let single = match &arm.measure {
        Measure::Position { markers } if markers.len() > 1 => {
            let mut a = arm.clone();
            a.measure = Measure::Position {
                markers: vec![markers[0]],
            };
            Some(a)
        }
        _ => None,
    };
    let model = single.as_ref().unwrap_or(arm);
    let params: Vec<f64> = match &single {
        Some(one) => {
            // Drop the other markers' offsets.
            let keep = one.param_count();
            params[..keep].to_vec()
        }
        None => params.to_vec(),
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let middle: Vec<f64> = model.joints().iter().map(|r| r.middle()).collect();
    targets
        .iter()
        .map(|t| {
            let mut best = inverse_kinematics(model, &params, t, &middle, &IkOptions::default())?;
            for _ in 0..8 {
                if best.was_successful() {
                    break;
                }
                let start = sample_allowed(model, &mut rng).unwrap_or_else(|| middle.clone());
                let next = inverse_kinematics(model, &params, t, &start, &IkOptions::default())?;
                let better = match (&next, &best) {
                    (IkOutcome::Reached { .. }, _) => true,
                    (IkOutcome::Unreached { residual: a, .. }, IkOutcome::Unreached { residual: b, .. }) => a < b,
                    _ => false,
                };
                if better {
                    best = next;
                }
            }
            Ok(best)
        })
        .collect()
}

#[cfg(feature = "render")]
impl SpatialPlanOutcome {
    /// The plan's observed points in three orthographic views (SVG).
    pub fn svg(&self, robot: &SpatialRobot) -> std::result::Result<String, crate::render::plot::PlotError> {
        let title = format!(
            "{}: {} poses ({}), D-efficiency {}",
            robot.name,
            self.plan.m(),
            self.method,
            self.d_efficiency.map_or("n/a".into(), |v| format!("{v:.4}"))
        );
        crate::render::spatial_plot::spatial_plan_svg(&robot.arm, &self.plan, &title)
    }
}

#[cfg(feature = "render")]
impl SpatialIdentifyOutcome {
    /// The HTML calibration report: parameters with intervals, what is held at zero,
    /// the residual of each pose and the poses in three views.
    pub fn report_html(
        &self,
        robot: &SpatialRobot,
        data: &SpatialMeasurements,
        data_name: &str,
    ) -> std::result::Result<String, crate::render::plot::PlotError> {
        use crate::render::spatial_plot::{spatial_report_html, ParameterRow, SpatialReport};
        let doc = &self.document;
        spatial_report_html(&SpatialReport {
            name: &robot.name,
            arm: &robot.arm,
            plan: &data.plan,
            data_name,
            parameters: doc
                .parameters
                .iter()
                .map(|p| ParameterRow {
                    name: p.name.clone(),
                    estimate: p.estimate,
                    std: p.std,
                })
                .collect(),
            fixed: doc
                .fixed
                .iter()
                .map(|f| (f.name.clone(), f.absorbed_into.clone()))
                .collect(),
            residuals: self.pose_residuals.clone(),
            sigma_hat: doc.sigma_hat,
            iterations: doc.iterations,
        })
    }
}
