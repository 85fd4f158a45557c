//! The Monte Carlo engine: spread against the predicted covariance, with tolerances from
//! the number of trials; the fixed-plan solvers against the general estimators.

use crate::common;

use std::sync::atomic::AtomicBool;

use armcal::estimate::{identify_exact, identify_iterative, IterativeOptions, Method};
use armcal::simulation::{simulate, synthesize, trial_positions, PlanSolver, SimulationOptions};
use armcal::{GeometricErrors, PlanarArm, PlanarArmSpec};
use num_complex::Complex64;

/// For N trials the relative standard error of a sample standard deviation is about
/// 1/√(2N); the checks allow 4 of them. The bias must be within 4·σ/√N.
fn check_spread(arm: &PlanarArm, plan: &armcal::Plan, truth: &GeometricErrors, method: Method, trials: usize) {
    let sigma = 0.1;
    let opts = SimulationOptions {
        trials,
        seed: 99,
        method,
        iterative: IterativeOptions::default(),
    };
    let r = simulate(arm, plan, truth, sigma, &opts, &|_| {}, &AtomicBool::new(false)).unwrap();
    let tol = 4.0 / (2.0 * trials as f64).sqrt();
    let c = &r.predicted.covariance;
    let pairs = [
        (&r.dl_std, c.dl_std()),
        (&r.dtheta_std, c.dtheta_std()),
        (&r.dq_std, c.dq_std()),
    ];
    for (sim, pred) in pairs {
        for k in 0..arm.n() {
            let rel = sim[k] / pred[k] - 1.0;
            assert!(
                rel.abs() < tol,
                "{method:?} link {}: simulated {} vs predicted {} ({rel:+.4}, tol {tol:.4})",
                k + 1,
                sim[k],
                pred[k]
            );
        }
    }
    for (bias, pred) in [(&r.dl_bias, c.dl_std()), (&r.dq_bias, c.dq_std())] {
        for k in 0..arm.n() {
            assert!(
                bias[k].abs() < 4.0 * pred[k] / (trials as f64).sqrt(),
                "bias {} vs σ {}",
                bias[k],
                pred[k]
            );
        }
    }
    assert_eq!(r.not_converged, 0);
}

#[test]
fn monte_carlo_spread_matches_prediction_on_optimal_plans() {
    for n in 2..=4 {
        let arm = common::paper_arm(n);
        let plan = common::fourier_by_hand(n, 20, false, 0.2);
        for method in [Method::Exact, Method::Iterative] {
            check_spread(&arm, &plan, &common::paper_errors(n), method, 20_000);
        }
    }
}

#[test]
fn monte_carlo_spread_matches_prediction_on_random_plans_with_base() {
    let mut r = common::rng(17);
    let arm = common::random_arm(&mut r, 3, true);
    let plan = common::random_plan(&mut r, 3, 15);
    let truth = common::random_errors(&mut r, &arm);
    check_spread(&arm, &plan, &truth, Method::Exact, 20_000);
    check_spread(&arm, &plan, &truth, Method::Iterative, 5_000);
}

#[test]
fn plan_solver_agrees_with_the_general_estimators() {
    let mut r = common::rng(23);
    for base in [false, true] {
        let arm = common::random_arm(&mut r, 4, base);
        let plan = common::random_plan(&mut r, 4, 12);
        let truth = common::random_errors(&mut r, &arm);
        let solver = PlanSolver::new(&arm, &plan).unwrap();
        for seed in 0..5 {
            let data = synthesize(&arm, &plan, &truth, 0.3, seed).unwrap();
            let u: Vec<Complex64> = data.xy().iter().map(|p| Complex64::new(p[0], p[1])).collect();
            let ex = identify_exact(&arm, &data).unwrap();
            let it = identify_iterative(&arm, &data, &IterativeOptions::default()).unwrap();
            let fe = solver.solve_exact(&u);
            let fi = solver.solve_iterative(&u, &IterativeOptions::default());
            assert!(fi.converged);
            let th = ex.dtheta.clone();
            for k in 0..4 {
                for (a, b) in [
                    (fe.dl[k], ex.errors.dl[k]),
                    (fi.dl[k], it.errors.dl[k]),
                    (fi.dl[k], ex.errors.dl[k]),
                ] {
                    assert!((a - b).abs() < 1e-9, "dl {a} vs {b}");
                }
                for (a, b) in [(fe.dtheta[k], th[k]), (fi.dtheta[k], th[k])] {
                    assert!((a - b).abs() < 1e-11, "dθ {a} vs {b}");
                }
            }
            if base {
                let (a, b) = (fe.base.unwrap(), ex.errors.base.unwrap());
                assert!((a[0] - b[0]).abs() < 1e-9 && (a[1] - b[1]).abs() < 1e-9);
            }
        }
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let arm = common::paper_arm(4);
    let plan = common::fourier_by_hand(4, 20, false, 0.0);
    let truth = common::paper_errors(4);
    let opts = SimulationOptions {
        trials: 3000,
        seed: 5,
        method: Method::Iterative,
        iterative: IterativeOptions::default(),
    };
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| simulate(&arm, &plan, &truth, 0.1, &opts, &|_| {}, &AtomicBool::new(false)).unwrap())
    };
    let a = run(1);
    let b = run(3);
    assert_eq!(a.dl_std, b.dl_std);
    assert_eq!(a.dq_bias, b.dq_bias);
}

#[test]
fn trial_streams_are_reproducible_and_distinct() {
    let truth = vec![Complex64::new(1.0, 2.0); 5];
    let mut a = vec![Complex64::new(0.0, 0.0); 5];
    let mut b = a.clone();
    trial_positions(&truth, 0.1, 1, 7, &mut a);
    trial_positions(&truth, 0.1, 1, 7, &mut b);
    assert_eq!(a, b);
    trial_positions(&truth, 0.1, 1, 8, &mut b);
    assert_ne!(a, b);
}

#[test]
fn cancel_stops_the_run() {
    let arm = PlanarArm::new(PlanarArmSpec {
        lengths: vec![1.0, 1.0],
        ..PlanarArmSpec::default()
    })
    .unwrap();
    let plan = common::fourier_by_hand(2, 4, false, 0.0);
    let r = simulate(
        &arm,
        &plan,
        &GeometricErrors::zero(2),
        0.1,
        &SimulationOptions::default(),
        &|_| {},
        &AtomicBool::new(true),
    );
    assert!(matches!(r, Err(armcal::Error::Cancelled)));
}
