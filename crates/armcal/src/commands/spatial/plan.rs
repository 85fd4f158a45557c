//! Spatial `plan`: in the joint box (exchange and refinement), at random, or from a pool with its certificate.

use super::identified_model::{factors, plan_log_det, random_pool, spatial_identified, spatial_noise};
use crate::commands::json::to_value;
use crate::design::model_exchange::{exchange, exchange_for_test_poses, ExchangeOptions};
use crate::design::model_refine::{refine, RefineCriterion, RefineOptions};
use crate::design::pool::{approximate_design, select_from_pool, ApproximateDesign, PoolOptions};
use crate::error::infeasibility::Infeasibility;
use crate::error::{Error, Result};
use crate::information::criteria::Criterion;
use crate::io::spatial_robot::SpatialRobot;
use crate::model::calibration_model::CalibrationModel;
use crate::model::plan::Plan;
use crate::model::subset::Subset;
use nalgebra::DMatrix;
use serde::Serialize;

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
    /// Test poses, for the test-pose criterion (minimise the worst predicted error
    /// there).
    pub test_poses: Option<Plan>,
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
        Criterion::Test => "test",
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
        SpatialPlanMethod::Optimize if request.criterion == Criterion::Test => {
            let test = request
                .test_poses
                .as_ref()
                .ok_or(Error::Options(crate::error::OptionsError::Conflict(
                    "the test-pose criterion needs test poses",
                )))?;
            let options = ExchangeOptions {
                criterion: Criterion::D,
                starts: request.starts,
                sweeps: 8,
                seed: request.seed,
            };
            let exchanged = exchange_for_test_poses(&model, request.m, Some(&noise), test, &options)?.plan;
            // Polished on the test-pose criterion itself, which never rises.
            let plan = refine(
                &model,
                &exchanged,
                Some(&noise),
                &RefineCriterion::Test(test),
                &RefineOptions::default(),
            )
            .map_or(exchanged, |r| r.0);
            (plan, "optimize", None, "estimated")
        }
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
            // polishes it, on the plan's own criterion (D or A).
            let criterion = match request.criterion {
                Criterion::A => RefineCriterion::A,
                _ => RefineCriterion::D,
            };
            let plan = refine(
                &model,
                &design.plan,
                Some(&noise),
                &criterion,
                &RefineOptions::default(),
            )
            .map_or(design.plan, |r| r.0);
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
