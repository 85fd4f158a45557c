//! Identification: noise-free recovery, exact == iterative, covariance σ̂²(JᵀJ)⁻¹.

use crate::common;

use armcal::estimate::{identify_exact, identify_iterative, IterativeOptions, Termination};
use armcal::model::planar::kinematics::{identification_jacobian, position};
use armcal::simulation::synthesize;
use armcal::{Error, GeometricErrors, Measurements, Plan, PlanarArm, PlanarArmSpec};
use nalgebra::DMatrix;
use proptest::prelude::*;

fn noise_free(arm: &PlanarArm, plan: &Plan, e: &GeometricErrors) -> Measurements {
    synthesize(arm, plan, e, 0.0, 0).unwrap()
}

/// max over parameters of |estimate − truth| / (1 + |truth|) in length units
/// (angles scaled by the link length).
fn recovery_error(arm: &PlanarArm, est: &GeometricErrors, truth: &GeometricErrors) -> f64 {
    let (te, tt) = (est.dtheta(), truth.dtheta());
    let mut worst: f64 = 0.0;
    for k in 0..arm.n() {
        let scale = 1.0 + truth.dl[k].abs();
        worst = worst.max((est.dl[k] - truth.dl[k]).abs() / scale);
        worst = worst.max((te[k] - tt[k]).abs() / (1.0 + tt[k].abs()));
    }
    if let (Some(a), Some(b)) = (est.base, truth.base) {
        worst = worst
            .max((a[0] - b[0]).abs() / (1.0 + b[0].abs()))
            .max((a[1] - b[1]).abs() / (1.0 + b[1].abs()));
    }
    worst
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Over random arms (n in 1..=12), random plans with m ≥ n and random errors, both
    /// estimators recover the truth from noise-free data to 1e-9.
    #[test]
    fn noise_free_recovery(seed in any::<u64>(), n in 1usize..=12, extra in 0usize..10, base in any::<bool>()) {
        let mut r = common::rng(seed);
        let arm = common::random_arm(&mut r, n, base);
        let m = arm.complex_params() + extra + 1;
        let plan = common::random_plan(&mut r, n, m);
        let truth = common::random_errors(&mut r, &arm);
        let data = noise_free(&arm, &plan, &truth);
        let ex = identify_exact(&arm, &data).unwrap();
        prop_assert!(recovery_error(&arm, &ex.errors, &truth) < 1e-9, "exact: {:?} vs {:?}", ex.errors, truth);
        let it = identify_iterative(&arm, &data, &IterativeOptions::default()).unwrap();
        prop_assert!(recovery_error(&arm, &it.errors, &truth) < 1e-9, "iterative: {:?} vs {:?}", it.errors, truth);
    }

    /// On noisy data the two estimators reach the same minimiser of (3) to 1e-9.
    #[test]
    fn exact_equals_iterative_on_noisy_data(seed in any::<u64>(), n in 1usize..=8, extra in 1usize..20, base in any::<bool>()) {
        let mut r = common::rng(seed);
        let arm = common::random_arm(&mut r, n, base);
        let m = arm.complex_params() + extra;
        let plan = common::random_plan(&mut r, n, m);
        let truth = common::random_errors(&mut r, &arm);
        let data = synthesize(&arm, &plan, &truth, 0.1, seed).unwrap();
        let ex = identify_exact(&arm, &data).unwrap();
        let it = identify_iterative(&arm, &data, &IterativeOptions::default()).unwrap();
        prop_assert!(recovery_error(&arm, &it.errors, &ex.errors) < 1e-9);
        prop_assert!((ex.rss - it.rss).abs() <= 1e-9 * (1.0 + ex.rss));
    }
}

#[test]
fn paper_arm_noise_free_recovery_both_methods() {
    for n in 2..=4 {
        let arm = common::paper_arm(n);
        let plan = common::fourier_by_hand(n, 20, false, 0.1);
        let truth = common::paper_errors(n);
        let data = noise_free(&arm, &plan, &truth);
        for res in [
            identify_exact(&arm, &data).unwrap(),
            identify_iterative(&arm, &data, &IterativeOptions::default()).unwrap(),
        ] {
            assert!(recovery_error(&arm, &res.errors, &truth) < 1e-12, "{:?}", res.errors);
            assert!(res.rms_residual < 1e-9);
        }
    }
}

#[test]
fn huge_errors_exact_is_right_iterative_converges_or_says_so() {
    let arm = common::paper_arm(4);
    let plan = common::fourier_by_hand(4, 20, false, 0.0);
    let truth = GeometricErrors {
        dl: arm.lengths().iter().map(|l| 0.3 * l).collect(),
        dq: vec![30f64.to_radians(); 4],
        base: None,
    };
    let data = noise_free(&arm, &plan, &truth);
    let ex = identify_exact(&arm, &data).unwrap();
    assert!(recovery_error(&arm, &ex.errors, &truth) < 1e-9);
    match identify_iterative(&arm, &data, &IterativeOptions::default()) {
        Ok(it) => assert!(recovery_error(&arm, &it.errors, &truth) < 1e-9),
        // Saying so is honest only when the returned point is not the optimum, which
        // the exact estimator shows has RSS ≈ 0 on noise-free data.
        Err(Error::NotConverged(r)) => {
            let exact_rss = ex.rms_residual.powi(2) * (2 * data.m()) as f64;
            assert!(
                r.rss > 1e6 * exact_rss.max(1e-24),
                "{r}: RSS {} at the optimum {exact_rss}",
                r.rss
            );
        }
        Err(e) => panic!("unexpected error {e}"),
    }
    let opts = IterativeOptions {
        max_iterations: 1,
        ..IterativeOptions::default()
    };
    match identify_iterative(&arm, &data, &opts) {
        Err(Error::NotConverged(r)) => {
            assert_eq!(r.termination, Termination::MaxIterations);
            assert_eq!(r.iterations, 1);
        }
        other => panic!("one iteration cannot converge on 30° errors: {other:?}"),
    }
}

#[test]
fn standard_errors_are_sigma_hat_squared_times_inverse_jtj_at_the_estimate() {
    let mut r = common::rng(7);
    for base in [false, true] {
        let arm = common::random_arm(&mut r, 3, base);
        let plan = common::random_plan(&mut r, 3, 12);
        let truth = common::random_errors(&mut r, &arm);
        let data = synthesize(&arm, &plan, &truth, 0.5, 3).unwrap();
        let ex = identify_exact(&arm, &data).unwrap();
        let p = arm.params();
        let mut j = DMatrix::zeros(2 * plan.m(), p);
        for (i, q) in plan.poses().enumerate() {
            j.view_mut((2 * i, 0), (2, p))
                .copy_from(&identification_jacobian(&arm, q, &ex.errors));
        }
        // σ̂² from the definition, (JᵀJ)⁻¹ from the SVD of J (independent of the QR path).
        let rss: f64 = plan
            .poses()
            .zip(data.xy())
            .map(|(q, xy)| {
                let f = position(&arm, q, Some(&ex.errors));
                (xy[0] - f[0]).powi(2) + (xy[1] - f[1]).powi(2)
            })
            .sum();
        let s2 = rss / (2 * plan.m() - p) as f64;
        assert!((ex.sigma_hat.unwrap().powi(2) - s2).abs() < 1e-12 * s2);
        let svd = j.svd(false, true);
        let v = svd.v_t.unwrap().transpose();
        let sinv = DMatrix::from_diagonal(&svd.singular_values.map(|s| 1.0 / (s * s)));
        let expected = &v * sinv * v.transpose() * s2;
        let got = &ex.covariance.as_ref().unwrap().matrix;
        for a in 0..p {
            for b in 0..p {
                let tol = 1e-9 * (expected[(a, a)] * expected[(b, b)]).sqrt();
                assert!(
                    (got[(a, b)] - expected[(a, b)]).abs() < tol,
                    "({a},{b}) {} vs {}",
                    got[(a, b)],
                    expected[(a, b)]
                );
            }
        }
        // The iterative estimator's covariance is computed from the real Jacobian directly.
        let it = identify_iterative(&arm, &data, &IterativeOptions::default()).unwrap();
        let gi = &it.covariance.as_ref().unwrap().matrix;
        for a in 0..p {
            assert!((gi[(a, a)] - expected[(a, a)]).abs() < 1e-8 * expected[(a, a)]);
        }
    }
}

#[test]
fn too_few_poses_is_not_identifiable_with_a_clear_reason() {
    let arm = common::paper_arm(4);
    let plan = common::fourier_by_hand(4, 3, false, 0.0);
    let data = noise_free(&arm, &plan, &common::paper_errors(4));
    match identify_exact(&arm, &data) {
        Err(Error::NotIdentifiable(id)) => {
            let msg = id.to_string();
            assert!(
                msg.contains(
                    "3 poses identify at most 6 of the 8 parameters of a 4-link arm; at least 4 poses are needed"
                ),
                "{msg}"
            );
            assert_eq!(id.rank, 6);
            assert_eq!(id.unidentified.len(), 2);
        }
        other => panic!("expected NotIdentifiable, got {other:?}"),
    }
}

#[test]
fn identical_poses_name_what_cannot_be_identified() {
    let arm = common::paper_arm(2);
    let plan = Plan::from_rows(2, &vec![vec![0.1, 0.5]; 5]).unwrap();
    let data = noise_free(&arm, &plan, &common::paper_errors(2));
    let err = identify_iterative(&arm, &data, &IterativeOptions::default()).unwrap_err();
    let Error::NotIdentifiable(id) = err else {
        panic!("{err:?}")
    };
    assert_eq!(id.rank, 2);
    assert!(id.to_string().contains("identify only 2 of the 4"), "{id}");
    assert_eq!(id.unidentified.len(), 2);
}

#[test]
fn base_offset_needs_n_plus_one_poses_and_is_recovered() {
    let arm = PlanarArm::new(PlanarArmSpec {
        lengths: vec![260.0, 180.0],
        base_offset: true,
        ..PlanarArmSpec::default()
    })
    .unwrap();
    let mut truth = common::paper_errors(2);
    truth.base = Some([12.5, -3.25]);
    let plan = common::fourier_by_hand(2, 2, true, 0.0);
    let data = noise_free(&arm, &plan, &truth);
    assert!(matches!(identify_exact(&arm, &data), Err(Error::NotIdentifiable(_))));
    let plan = common::fourier_by_hand(2, 6, true, 0.0);
    let data = noise_free(&arm, &plan, &truth);
    let ex = identify_exact(&arm, &data).unwrap();
    assert!(recovery_error(&arm, &ex.errors, &truth) < 1e-12);
}

#[test]
fn iterative_options_validate() {
    assert!(IterativeOptions::default().validate().is_ok());
    assert!(IterativeOptions {
        max_iterations: 0,
        ..Default::default()
    }
    .validate()
    .is_err());
    assert!(IterativeOptions {
        step_tolerance: 0.0,
        ..Default::default()
    }
    .validate()
    .is_err());
    assert!(IterativeOptions {
        step_tolerance: f64::NAN,
        ..Default::default()
    }
    .validate()
    .is_err());
}

#[test]
fn one_link_and_links_of_very_different_scales() {
    for lengths in [vec![250.0], vec![1000.0, 1.0]] {
        let arm = PlanarArm::with_lengths(&lengths).unwrap();
        let n = arm.n();
        let plan = common::fourier_by_hand(n, 7, false, 0.3);
        let truth = GeometricErrors {
            dl: lengths.iter().map(|l| 0.01 * l).collect(),
            dq: vec![0.01; n],
            base: None,
        };
        let data = noise_free(&arm, &plan, &truth);
        let ex = identify_exact(&arm, &data).unwrap();
        let it = identify_iterative(&arm, &data, &IterativeOptions::default()).unwrap();
        assert!(recovery_error(&arm, &ex.errors, &truth) < 1e-9);
        assert!(recovery_error(&arm, &it.errors, &truth) < 1e-9);
    }
}

#[test]
fn degenerate_numerics_get_clear_errors() {
    // Nearly singular: four poses a hair apart (cond(G) ≈ 1e15).
    let arm = common::paper_arm(2);
    let rows: Vec<Vec<f64>> = (0..4).map(|k| vec![0.0, 0.5 + 1e-7 * k as f64]).collect();
    let plan = Plan::from_rows(2, &rows).unwrap();
    let data = noise_free(&arm, &plan, &common::paper_errors(2));
    for r in [
        identify_exact(&arm, &data),
        identify_iterative(&arm, &data, &IterativeOptions::default()),
    ] {
        match r {
            Err(Error::IllConditioned { condition, .. }) => assert!(condition > 1e12),
            other => panic!("expected IllConditioned, got {other:?}"),
        }
    }
    // Measurements near 1e12: not this arm's, in whatever unit.
    let plan = common::fourier_by_hand(2, 8, false, 0.0);
    let xy: Vec<[f64; 2]> = (0..8).map(|i| [1e12 + i as f64, 1e12]).collect();
    let data = Measurements::new(plan, xy).unwrap();
    assert!(matches!(identify_exact(&arm, &data), Err(Error::Implausible { .. })));
    assert!(identify_iterative(&arm, &data, &IterativeOptions::default()).is_err());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// The identify command takes a planar arm's residuals from the exact estimator
    /// (P_i − f(Q_i, ΔΠ̂)); over random arms, plans, errors and noise they are the
    /// generic y ⊖ f(q, π) of the calibration model at the reported estimate.
    #[test]
    fn the_exact_estimators_residuals_are_the_models(seed in any::<u64>(), n in 1usize..=8, base in any::<bool>()) {
        let mut rng = common::rng(seed);
        let arm = common::random_arm(&mut rng, n, base);
        let m = arm.params() + 6;
        let plan = common::random_plan(&mut rng, n, m);
        let truth = common::random_errors(&mut rng, &arm);
        // Noise small beside the shortest link, so that every estimate is one model (1)
        // admits (|Δl_k| < l_k/2) and the command returns it.
        let shortest = arm.lengths().iter().copied().fold(f64::INFINITY, f64::min);
        let data = synthesize(&arm, &plan, &truth, 1e-4 * shortest, seed).unwrap();
        let robot = armcal::Robot::from_arm(arm.clone());
        let out = armcal::commands::identify(&robot, &data, &armcal::commands::IdentifyRequest::default());
        prop_assert!(out.is_ok(), "{:?}", out.err());
        let out = out.unwrap();
        let generic = armcal::estimate::report::residuals(robot.model(), &data, &out.params);
        prop_assert_eq!(out.summary.residuals.len(), generic.len());
        for (a, b) in out.summary.residuals.iter().zip(&generic) {
            prop_assert!((a - b).abs() <= 1e-9 * arm.reach(), "{} vs {}", a, b);
        }
    }
}
