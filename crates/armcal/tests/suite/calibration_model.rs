//! The model trait is real: the generic algorithms (Jacobian check, Gauss–Newton,
//! robust IRLS, information and criteria, coordinate exchange, Monte Carlo, inverse
//! kinematics) run unchanged on the planar arm of the paper and on two models defined
//! only here:
//! - `Rpr`: a planar revolute–prismatic–revolute arm whose slide has a zero offset and
//!   a scale (gear-ratio) error, which the planar complex-linear estimator cannot
//!   express;
//! - `Tool`: a 2R arm carrying a tool point whose along-link offset is collinear with
//!   the last link's length error, so the plan can never identify both.

use crate::common;

use std::f64::consts::PI;
use std::sync::atomic::AtomicBool;

use armcal::compensation::inverse_kinematics::{inverse_kinematics, IkOptions, IkOutcome};
use armcal::design::exchange::{exchange, sample_allowed, ExchangeOptions};
use armcal::estimate::robust::{fit_robust, RobustLoss};
use armcal::estimate::{fit, IterativeOptions};
use armcal::information::criterion::Criterion;
use armcal::information::matrix::{criterion_value, information_matrix, rank_deficiency, scaled};
use armcal::model::jacobian_check::check_jacobians;
use armcal::model::joint::JointRange;
use armcal::model::observation_noise::ObservationNoise;
use armcal::model::{CalibrationModel, JointKind, Param, ParamKind, ParamLayout};
use armcal::simulation::monte_carlo::{simulate_model, synthesize_model, ModelSimulationOptions};
use armcal::{Error, GeometricErrors, Information, Measurements, Plan, PlanarArm, PlanarArmSpec};
use nalgebra::DMatrixViewMut;
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Revolute–prismatic–revolute: u = b + (l2 + Δd + (1 + Δs)·q2)·e^{i(q1+Δθ1)}
/// + (l3 + Δl3)·e^{i(q1+Δθ1+q3+Δθ3)}; π = (Δθ1, Δd, Δs, Δθ3, Δl3, x0, y0).
struct Rpr {
    l2: f64,
    l3: f64,
    joints: Vec<JointRange>,
}

impl Rpr {
    fn new(l2: f64, l3: f64, travel: f64) -> Rpr {
        Rpr {
            l2,
            l3,
            joints: vec![
                JointRange { min: -2.9, max: 2.9 },
                JointRange { min: 0.0, max: travel },
                JointRange { min: -2.5, max: 2.5 },
            ],
        }
    }
    fn parts(&self, q: &[f64], p: &[f64]) -> (f64, f64, f64) {
        let reach = self.l2 + p[1] + (1.0 + p[2]) * q[1];
        (q[0] + p[0], q[0] + p[0] + q[2] + p[3], reach)
    }
}

impl CalibrationModel for Rpr {
    fn joints(&self) -> &[JointRange] {
        &self.joints
    }
    fn obs_dim(&self) -> usize {
        2
    }
    fn layout(&self) -> ParamLayout {
        let p = |name: &str, kind, scale| Param {
            name: name.into(),
            kind,
            scale,
        };
        let lever = self.l2 + self.joints[1].max + self.l3;
        ParamLayout {
            params: vec![
                p("Δθ1", ParamKind::Angle, lever),
                p("Δd", ParamKind::Length, 1.0),
                p("Δs", ParamKind::Ratio, self.joints[1].max),
                p("Δθ3", ParamKind::Angle, self.l3),
                p("Δl3", ParamKind::Length, 1.0),
                p("x0", ParamKind::Length, 1.0),
                p("y0", ParamKind::Length, 1.0),
            ],
        }
    }
    fn length_scale(&self) -> f64 {
        self.l2 + self.joints[1].max + self.l3
    }
    fn predict(&self, q: &[f64], p: &[f64], out: &mut [f64]) {
        let (a1, a3, r) = self.parts(q, p);
        let l3 = self.l3 + p[4];
        out[0] = p[5] + r * a1.cos() + l3 * a3.cos();
        out[1] = p[6] + r * a1.sin() + l3 * a3.sin();
    }
    fn param_jacobian(&self, q: &[f64], p: &[f64], mut out: DMatrixViewMut<'_, f64>) {
        let (a1, a3, r) = self.parts(q, p);
        let l3 = self.l3 + p[4];
        let (s1, c1, s3, c3) = (a1.sin(), a1.cos(), a3.sin(), a3.cos());
        let rows = [
            [-r * s1 - l3 * s3, c1, q[1] * c1, -l3 * s3, c3, 1.0, 0.0],
            [r * c1 + l3 * c3, s1, q[1] * s1, l3 * c3, s3, 0.0, 1.0],
        ];
        for (i, row) in rows.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                out[(i, j)] = *v;
            }
        }
    }
    fn joint_jacobian(&self, q: &[f64], p: &[f64], mut out: DMatrixViewMut<'_, f64>) {
        let (a1, a3, r) = self.parts(q, p);
        let l3 = self.l3 + p[4];
        let (s1, c1, s3, c3) = (a1.sin(), a1.cos(), a3.sin(), a3.cos());
        let k = 1.0 + p[2];
        let rows = [
            [-r * s1 - l3 * s3, k * c1, -l3 * s3],
            [r * c1 + l3 * c3, k * s1, l3 * c3],
        ];
        for (i, row) in rows.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                out[(i, j)] = *v;
            }
        }
    }
    fn joint_kind(&self, j: usize) -> JointKind {
        if j == 1 {
            JointKind::Prismatic
        } else {
            JointKind::Revolute
        }
    }
}

/// A 2R arm with a tool point (t_x, t_y) in link 2's frame:
/// u = (l1+Δl1)e^{iθ1} + (l2+Δl2)e^{iθ2} + (t_x+Δt_x + i·t_y)e^{iθ2};
/// π = (Δθ1, Δθ2, Δl1, Δl2, Δtx). Δl2 and Δtx move the tip identically.
struct Tool {
    l: [f64; 2],
    t: [f64; 2],
    joints: Vec<JointRange>,
}

impl CalibrationModel for Tool {
    fn joints(&self) -> &[JointRange] {
        &self.joints
    }
    fn obs_dim(&self) -> usize {
        2
    }
    fn layout(&self) -> ParamLayout {
        let names = ["Δθ1", "Δθ2", "Δl1", "Δl2", "Δtx"];
        let kinds = [ParamKind::Angle, ParamKind::Angle];
        ParamLayout {
            params: names
                .iter()
                .enumerate()
                .map(|(j, n)| Param {
                    name: n.to_string(),
                    kind: if j < 2 { kinds[j] } else { ParamKind::Length },
                    scale: match j {
                        0 => self.l[0] + self.l[1],
                        1 => self.l[1],
                        _ => 1.0,
                    },
                })
                .collect(),
        }
    }
    fn length_scale(&self) -> f64 {
        self.l[0] + self.l[1]
    }
    fn predict(&self, q: &[f64], p: &[f64], out: &mut [f64]) {
        let a1 = q[0] + p[0];
        let a2 = a1 + q[1] + p[1];
        let (l1, l2) = (self.l[0] + p[2], self.l[1] + p[3] + self.t[0] + p[4]);
        let ty = self.t[1];
        out[0] = l1 * a1.cos() + l2 * a2.cos() - ty * a2.sin();
        out[1] = l1 * a1.sin() + l2 * a2.sin() + ty * a2.cos();
    }
    fn param_jacobian(&self, q: &[f64], p: &[f64], mut out: DMatrixViewMut<'_, f64>) {
        let a1 = q[0] + p[0];
        let a2 = a1 + q[1] + p[1];
        let (l1, l2) = (self.l[0] + p[2], self.l[1] + p[3] + self.t[0] + p[4]);
        let ty = self.t[1];
        let (s1, c1, s2, c2) = (a1.sin(), a1.cos(), a2.sin(), a2.cos());
        let dx2 = -l2 * s2 - ty * c2;
        let dy2 = l2 * c2 - ty * s2;
        let rows = [[-l1 * s1 + dx2, dx2, c1, c2, c2], [l1 * c1 + dy2, dy2, s1, s2, s2]];
        for (i, row) in rows.iter().enumerate() {
            for (j, v) in row.iter().enumerate() {
                out[(i, j)] = *v;
            }
        }
    }
    fn joint_jacobian(&self, q: &[f64], p: &[f64], mut out: DMatrixViewMut<'_, f64>) {
        let mut jp = nalgebra::DMatrix::zeros(2, 5);
        self.param_jacobian(q, p, jp.as_view_mut());
        // ∂/∂q_k = ∂/∂Δθ_k for this model.
        out.copy_from(&jp.columns(0, 2));
    }
}

fn rpr() -> Rpr {
    Rpr::new(300.0, 250.0, 200.0)
}

fn paper_arm() -> PlanarArm {
    PlanarArm::new(PlanarArmSpec {
        lengths: vec![260.0, 220.0, 180.0, 140.0],
        base_offset: true,
        ..Default::default()
    })
    .unwrap()
}

/// Small errors in scaled units: |s_j·π_j| ≤ `size`.
fn random_params<M: CalibrationModel>(model: &M, rng: &mut ChaCha8Rng, size: f64) -> Vec<f64> {
    model
        .layout()
        .params
        .iter()
        .map(|p| rng.random_range(-size..size) / p.scale)
        .collect()
}

fn random_plan<M: CalibrationModel>(model: &M, rng: &mut ChaCha8Rng, m: usize) -> Plan {
    let rows: Vec<Vec<f64>> = (0..m).map(|_| sample_allowed(model, rng).unwrap()).collect();
    Plan::from_rows(model.dof(), &rows).unwrap()
}

fn noise_free<M: CalibrationModel>(model: &M, plan: &Plan, truth: &[f64]) -> Vec<f64> {
    let d = model.obs_dim();
    let mut y = vec![0.0; plan.m() * d];
    for (i, q) in plan.poses().enumerate() {
        model.predict(q, truth, &mut y[i * d..(i + 1) * d]);
    }
    y
}

/// max_j s_j·|a_j − b_j| (length units).
fn scaled_gap<M: CalibrationModel>(model: &M, a: &[f64], b: &[f64]) -> f64 {
    model
        .layout()
        .scales()
        .iter()
        .zip(a.iter().zip(b))
        .map(|(s, (x, y))| s * (x - y).abs())
        .fold(0.0, f64::max)
}

// ---- the generic suite, run for every model -------------------------------------

fn jacobians_match<M: CalibrationModel>(model: &M, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..20 {
        let q = sample_allowed(model, &mut rng).unwrap();
        let p = random_params(model, &mut rng, 2.0);
        let c = check_jacobians(model, &q, &p);
        assert!(c.param < 1e-7 && c.joint < 1e-7, "{c:?} at q = {q:?}");
    }
}

fn recovers_noise_free<M: CalibrationModel>(model: &M, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let p = model.layout().len();
    let truth = random_params(model, &mut rng, 1.0);
    let plan = random_plan(model, &mut rng, p + 3);
    let y = noise_free(model, &plan, &truth);
    let f = fit(model, &plan, &y, None, None, &IterativeOptions::default()).unwrap();
    assert!(f.report.was_successful());
    let gap = scaled_gap(model, &f.params, &truth);
    assert!(gap < 1e-9 * model.length_scale(), "gap {gap:e}");
    assert!(f.rss < 1e-18 * model.length_scale().powi(2) * plan.m() as f64);
}

fn robust_rejects_an_outlier<M: CalibrationModel>(model: &M, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let p = model.layout().len();
    let truth = random_params(model, &mut rng, 1.0);
    let plan = random_plan(model, &mut rng, 4 * p);
    let noise = ObservationNoise::isotropic(0.01, model.obs_dim(), model.dof());
    let (reported, mut y) = synthesize_model(model, &plan, &truth, &noise, &mut rng).unwrap();
    y[0] += 5.0; // 500 σ on one coordinate of pose 1
    let plain = fit(model, &reported, &y, None, None, &IterativeOptions::default()).unwrap();
    for loss in [RobustLoss::Huber, RobustLoss::Tukey] {
        let r = fit_robust(model, &reported, &y, None, loss, &IterativeOptions::default()).unwrap();
        assert!(
            r.weights[0] < 0.05,
            "{loss:?}: the outlier keeps weight {}",
            r.weights[0]
        );
        assert!(r.weights[1..].iter().all(|&w| w > 0.3), "{loss:?}: {:?}", r.weights);
        let (g_plain, g_robust) = (
            scaled_gap(model, &plain.params, &truth),
            scaled_gap(model, &r.fit.params, &truth),
        );
        assert!(
            g_robust < 0.2 * g_plain,
            "{loss:?}: robust {g_robust:e}, plain {g_plain:e}"
        );
        // The robust scale is near σ = 0.01 (the median of 4p poses, so within 40 %).
        assert!((r.scale / 0.01 - 1.0).abs() < 0.4, "scale {}", r.scale);
    }
}

fn exchange_beats_random_plans<M: CalibrationModel>(model: &M, m: usize) {
    let opts = ExchangeOptions {
        starts: 4,
        sweeps: 20,
        ..Default::default()
    };
    let design = exchange(model, m, None, &opts).unwrap();
    assert_eq!(design.plan.m(), m);
    assert!(design.plan.poses().all(|q| model.pose_allowed(q)));
    let zero = vec![0.0; model.layout().len()];
    let scales = model.layout().scales();
    let d_of = |plan: &Plan| {
        let mi = information_matrix(model, plan, &zero, None).unwrap();
        criterion_value(Criterion::D, &scaled(&mi, &scales)).unwrap()
    };
    // The reported value is the plan's own.
    assert!((d_of(&design.plan) - design.value).abs() < 1e-9 * design.value.abs().max(1.0));
    assert!(rank_deficiency(model, &design.plan, &zero, None).is_none());
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    let best_random = (0..50)
        .map(|_| d_of(&random_plan(model, &mut rng, m)))
        .fold(f64::NEG_INFINITY, f64::max);
    assert!(
        design.value > best_random,
        "exchange {} vs best of 50 random {}",
        design.value,
        best_random
    );
    // The same seed gives the same plan, whatever the thread count.
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let again = one.install(|| exchange(model, m, None, &opts).unwrap());
    assert_eq!(again, design);
    // A and E designs start from the D exchange of the same seed, so they are at least
    // as good as the D design on their own criterion.
    for (c, better) in [(Criterion::A, -1.0), (Criterion::E, 1.0)] {
        let other = exchange(model, m, None, &ExchangeOptions { criterion: c, ..opts }).unwrap();
        let mi = information_matrix(model, &design.plan, &zero, None).unwrap();
        let on_d = criterion_value(c, &scaled(&mi, &scales)).unwrap();
        assert!(
            better * (other.value - on_d) >= -1e-12 * on_d.abs(),
            "{c:?}: {} vs {}",
            other.value,
            on_d
        );
    }
}

/// Monte Carlo spread against the predicted covariance: the sample standard deviation
/// of N trials has relative standard error 1/√(2(N−1)); allow 5 of them plus 2 % for
/// the model's nonlinearity at σ = 0.05. The mean error is within 5 predicted
/// standard errors σ_j/√N.
fn monte_carlo_matches_prediction<M: CalibrationModel>(model: &M, noise: &ObservationNoise, m: usize) {
    let n_trials = 2000;
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let truth = random_params(model, &mut rng, 1.0);
    let plan = exchange(
        model,
        m,
        Some(noise),
        &ExchangeOptions {
            starts: 2,
            ..Default::default()
        },
    )
    .unwrap()
    .plan;
    let opts = ModelSimulationOptions {
        trials: n_trials,
        ..Default::default()
    };
    let sim = simulate_model(model, &plan, &truth, noise, &opts, &|_| {}, &AtomicBool::new(false)).unwrap();
    assert_eq!(sim.failed, 0);
    let tol = 5.0 / (2.0 * (n_trials as f64 - 1.0)).sqrt() + 0.02;
    for j in 0..truth.len() {
        let ratio = sim.std[j] / sim.predicted_std[j];
        assert!(
            (ratio - 1.0).abs() < tol,
            "param {j}: std {} vs predicted {}",
            sim.std[j],
            sim.predicted_std[j]
        );
        assert!(sim.bias[j].abs() < 5.0 * sim.predicted_std[j] / (n_trials as f64).sqrt() + 1e-12);
    }
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let again = one.install(|| simulate_model(model, &plan, &truth, noise, &opts, &|_| {}, &AtomicBool::new(false)));
    assert_eq!(again.unwrap(), sim);
}

fn ik_reaches_what_the_model_predicts<M: CalibrationModel>(model: &M, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let params = random_params(model, &mut rng, 1.0);
    let mut reached = 0;
    for _ in 0..20 {
        let q = sample_allowed(model, &mut rng).unwrap();
        let mut target = vec![0.0; model.obs_dim()];
        model.predict(&q, &params, &mut target);
        let start: Vec<f64> = q
            .iter()
            .zip(model.joints())
            .map(|(a, r)| (a + 0.05 * (r.max - r.min) * rng.random_range(-1.0..1.0)).clamp(r.min, r.max))
            .collect();
        match inverse_kinematics(model, &params, &target, &start, &IkOptions::default()).unwrap() {
            IkOutcome::Reached { q: sol, residual, .. } => {
                let mut f = vec![0.0; model.obs_dim()];
                model.predict(&sol, &params, &mut f);
                let miss = f.iter().zip(&target).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
                assert!(miss < 1e-9 * model.length_scale() && residual <= miss * 2.0 + 1e-300);
                assert!(sol.iter().zip(model.joints()).all(|(a, r)| r.contains(*a)));
                reached += 1;
            }
            IkOutcome::Unreached { .. } => {}
        }
    }
    // From a start within 5 % of the range, nearly every target is reached.
    assert!(reached >= 17, "reached {reached} of 20");
    // A target beyond the reach is reported, not faked.
    let far = vec![10.0 * model.length_scale(); model.obs_dim()];
    let out = inverse_kinematics(model, &params, &far, &vec![0.0; model.dof()], &IkOptions::default()).unwrap();
    assert!(!out.was_successful());
    // A target of the wrong size is an error naming the vector, not a panic.
    let err = inverse_kinematics(
        model,
        &params,
        &far[..1],
        &vec![0.0; model.dof()],
        &IkOptions::default(),
    );
    assert!(err.unwrap_err().to_string().contains("`target` has 1 entries"));
}

// ---- the planar arm, the RPR arm and the tool arm --------------------------------

#[test]
fn jacobians_of_every_model_match_finite_differences() {
    jacobians_match(&paper_arm(), 1);
    jacobians_match(&rpr(), 2);
    jacobians_match(
        &Tool {
            l: [300.0, 200.0],
            t: [40.0, 25.0],
            joints: vec![JointRange::FULL; 2],
        },
        3,
    );
}

#[test]
fn generic_fit_recovers_noise_free_parameters() {
    recovers_noise_free(&paper_arm(), 4);
    recovers_noise_free(&rpr(), 5);
}

#[test]
fn generic_robust_fit_rejects_an_outlier() {
    robust_rejects_an_outlier(&paper_arm(), 6);
    robust_rejects_an_outlier(&rpr(), 7);
}

#[test]
fn generic_exchange_beats_random_plans() {
    exchange_beats_random_plans(&paper_arm(), 10);
    exchange_beats_random_plans(&rpr(), 8);
}

/// The exchange, the refinement and the approximate design tell their progress: every
/// fraction in [0, 1], the largest exactly 1 once the work is done, and the exchange
/// once per sweep at most (starts × sweeps, a start that converges counting its rest).
/// The hooks change nothing: the same plan with and without them.
#[test]
fn designs_tell_their_progress_and_the_hooks_change_nothing() {
    use armcal::design::options::{DesignHooks, ProgressHook};
    use armcal::design::pool::{approximate_design_with, PoolOptions};
    use armcal::design::refine::{refine, RefineCriterion, RefineOptions};
    use std::sync::Mutex;
    let arm = paper_arm();
    let seen = Mutex::new(Vec::new());
    let tell = |f: f64| seen.lock().unwrap().push(f);
    let quiet = ExchangeOptions {
        starts: 3,
        sweeps: 5,
        ..Default::default()
    };
    let told = ExchangeOptions {
        progress: ProgressHook(Some(&tell)),
        ..quiet
    };
    let plain = exchange(&arm, 10, None, &quiet).unwrap();
    let reported = exchange(&arm, 10, None, &told).unwrap();
    assert_eq!(plain, reported);
    let check = |what: &str, most: usize| {
        let mut v = seen.lock().unwrap();
        assert!(!v.is_empty() && v.len() <= most, "{what}: {} calls", v.len());
        assert!(v.iter().all(|f| (0.0..=1.0).contains(f)), "{what}: {v:?}");
        let top = v.iter().copied().fold(0.0, f64::max);
        assert_eq!(top, 1.0, "{what}: {v:?}");
        v.clear();
    };
    check("exchange", 3 * 5);

    let options = RefineOptions {
        progress: ProgressHook(Some(&tell)),
        ..RefineOptions::default()
    };
    let refined = refine(&arm, &plain.plan, None, &RefineCriterion::D, &options).unwrap();
    let unreported = refine(&arm, &plain.plan, None, &RefineCriterion::D, &RefineOptions::default()).unwrap();
    assert_eq!(refined, unreported);
    check("refine", options.max_iterations + 1);

    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let pool = random_plan(&arm, &mut rng, 200);
    let zero = vec![0.0; arm.param_count()];
    let factors: Vec<nalgebra::DMatrix<f64>> = pool
        .poses()
        .map(|q| {
            let mut j = nalgebra::DMatrix::zeros(arm.obs_dim(), arm.param_count());
            arm.param_jacobian(q, &zero, j.as_view_mut());
            j
        })
        .collect();
    let hooks = DesignHooks {
        progress: Some(&tell),
        ..DesignHooks::default()
    };
    let approx = approximate_design_with(&factors, &PoolOptions::default(), &hooks)
        .unwrap()
        .unwrap();
    assert!(approx.max_variance <= arm.param_count() as f64 * (1.0 + PoolOptions::default().tolerance));
    check("approximate design", PoolOptions::default().max_iterations);
}

#[test]
fn generic_monte_carlo_matches_the_predicted_covariance() {
    let rpr = rpr();
    monte_carlo_matches_prediction(&rpr, &ObservationNoise::isotropic(0.05, 2, 3), 12);
    // Anisotropic device noise and encoder noise: the prediction is the whitened one.
    let noise = ObservationNoise {
        device: nalgebra::DMatrix::from_row_slice(2, 2, &[0.004, 0.001, 0.001, 0.0016]),
        joint_sigma: vec![1e-4, 0.02, 2e-4],
    };
    monte_carlo_matches_prediction(&rpr, &noise, 12);
    monte_carlo_matches_prediction(&paper_arm(), &ObservationNoise::isotropic(0.05, 2, 4), 12);
}

#[test]
fn generic_inverse_kinematics_reaches_predicted_targets() {
    ik_reaches_what_the_model_predicts(&paper_arm(), 8);
    ik_reaches_what_the_model_predicts(&rpr(), 9);
}

#[test]
fn a_rank_deficient_model_is_refused_with_the_combination_named() {
    let tool = Tool {
        l: [300.0, 200.0],
        t: [40.0, 25.0],
        joints: vec![JointRange::FULL; 2],
    };
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let plan = random_plan(&tool, &mut rng, 12);
    let truth = random_params(&tool, &mut rng, 1.0);
    let y = noise_free(&tool, &plan, &truth);
    let err = fit(&tool, &plan, &y, None, None, &IterativeOptions::default()).unwrap_err();
    let Error::RankDeficient(v) = &err else {
        panic!("expected a rank deficiency, got {err}");
    };
    assert_eq!((v.params, v.rank, v.unidentified.len()), (5, 4, 1));
    let terms = &v.unidentified[0].terms;
    let names: Vec<&str> = terms.iter().map(|t| t.0.as_str()).collect();
    assert_eq!(names, ["Δl2", "Δtx"], "{err}");
    // Δl2 − Δtx: equal and opposite coefficients of 1/√2.
    assert!((terms[0].1 - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-9);
    assert!((terms[1].1 + std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-9);
    let msg = err.to_string();
    assert!(
        msg.contains("identify only 4 of the 5 parameters") && msg.contains("Δtx"),
        "{msg}"
    );
    // Too few poses: the message counts observations.
    let short = Plan::from_rows(2, &[[0.1, 0.2], [0.5, -0.3]]).unwrap();
    let e2 = fit(
        &tool,
        &short,
        &noise_free(&tool, &short, &truth),
        None,
        None,
        &IterativeOptions::default(),
    );
    assert!(e2
        .unwrap_err()
        .to_string()
        .contains("4 observations, fewer than the 5 parameters"));
}

#[test]
fn generic_algorithms_on_the_planar_arm_agree_with_its_fast_paths() {
    let arm = paper_arm();
    let mut rng = common::rng(12);
    let plan = common::random_plan(&mut rng, 4, 15);
    let truth = common::random_errors(&mut rng, &arm);
    let data = armcal::simulation::synthesize(&arm, &plan, &truth, 0.1, 3).unwrap();
    // The generic information at the nominal model is the real matrix of (17)–(19).
    let zero = vec![0.0; arm.params()];
    let generic = information_matrix(&arm, &plan, &zero, None).unwrap();
    let planar = Information::new(&arm, &plan).real_matrix();
    assert!((&generic - &planar).amax() < 1e-9 * planar.amax());
    // The generic Gauss–Newton reaches the exact estimator's global minimiser.
    let y: Vec<f64> = data.observations.clone();
    let f = fit(&arm, &plan, &y, None, None, &IterativeOptions::default()).unwrap();
    let exact = armcal::estimate::identify_exact(&arm, &data).unwrap();
    let ge = arm.errors_from_params(&f.params);
    let gap = |a: &GeometricErrors, b: &GeometricErrors| {
        a.dl.iter()
            .zip(&b.dl)
            .chain(a.dq.iter().zip(&b.dq))
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    assert!(gap(&ge, &exact.errors) < 1e-9, "{ge:?} vs {:?}", exact.errors);
    assert!((f.rss - exact.rss).abs() < 1e-9 * exact.rss);
    // And its covariance is the exact estimator's (σ̂²(JᵀJ)⁻¹ at the estimate).
    let cov = f.covariance.unwrap();
    let exact_cov = exact.covariance.unwrap();
    let n = arm.n();
    for k in 0..n {
        let (a, b) = (cov[(n + k, n + k)].sqrt(), exact_cov.dl_std()[k]);
        assert!((a / b - 1.0).abs() < 1e-6, "dl{k}: {a} vs {b}");
    }
    // A field of view narrows the generic sampler and the exchange like the planar one.
    let boxed = PlanarArm::new(PlanarArmSpec {
        lengths: vec![260.0, 220.0, 180.0, 140.0],
        region: Some(armcal::Region {
            x: [200.0, 700.0],
            y: [-200.0, 300.0],
        }),
        ..Default::default()
    })
    .unwrap();
    let d = exchange(
        &boxed,
        10,
        None,
        &ExchangeOptions {
            starts: 2,
            ..Default::default()
        },
    )
    .unwrap();
    let planar_measurable = Measurements::new(d.plan.clone(), vec![[0.0, 0.0]; 10]).unwrap();
    assert!(planar_measurable.plan.check_measurable(&boxed).is_ok());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// Over random RPR geometries, errors and plans: the Jacobians match central
    /// differences, and the generic fit recovers noise-free parameters to 1e-9.
    #[test]
    fn random_rpr_arms(l2 in 50.0f64..500.0, l3 in 20.0f64..400.0, travel in 20.0f64..400.0, seed in any::<u64>()) {
        let model = Rpr::new(l2, l3, travel);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let q = sample_allowed(&model, &mut rng).unwrap();
        let p = random_params(&model, &mut rng, 1.0);
        let c = check_jacobians(&model, &q, &p);
        prop_assert!(c.param < 1e-7 && c.joint < 1e-7, "{:?}", c);
        let plan = random_plan(&model, &mut rng, 10);
        let y = noise_free(&model, &plan, &p);
        let f = fit(&model, &plan, &y, None, None, &IterativeOptions::default()).unwrap();
        prop_assert!(scaled_gap(&model, &f.params, &p) < 1e-9 * model.length_scale());
    }

    /// Over random planar arms the trait's Jacobians match central differences and the
    /// trait's prediction is model (1).
    #[test]
    fn random_planar_arms_through_the_trait(seed in any::<u64>(), n in 1usize..=6, base in any::<bool>()) {
        let mut r = common::rng(seed);
        let arm = common::random_arm(&mut r, n, base);
        let q: Vec<f64> = (0..n).map(|_| r.random_range(-PI..PI)).collect();
        let e = common::random_errors(&mut r, &arm);
        let params = e.to_params(&arm);
        let c = check_jacobians(&arm, &q, &params);
        // Rounding in a central difference is ε·|f|/h with h = ε^{1/3}/s: for six long
        // links (|f| up to Σl ≈ 3000, s up to Σl) it reaches 1e-7 of max |J| (seed
        // 17075986286417238493 gave 1.01e-7), so the bound is 1e-6.
        prop_assert!(c.param < 1e-6 && c.joint < 1e-6, "{:?}", c);
        let mut f = [0.0; 2];
        arm.predict(&q, &params, &mut f);
        let direct = armcal::model::planar::kinematics::position(&arm, &q, Some(&e));
        prop_assert!((f[0] - direct[0]).abs() < 1e-9 * arm.reach() && (f[1] - direct[1]).abs() < 1e-9 * arm.reach());
    }
}
