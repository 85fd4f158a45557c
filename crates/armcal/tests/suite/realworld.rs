//! Robust identification, validation and compensation.

use crate::common;

use armcal::compensation::{compensate, Command, CompensationOptions, Unreachable};
use armcal::estimate::identify_exact;
use armcal::estimate::robust::{identify_robust, RobustLoss};
use armcal::estimate::validation::validate;
use armcal::model::planar::kinematics::position;
use armcal::simulation::synthesize;
use rand::{Rng, SeedableRng};

/// Largest |estimate − truth| in units of the predicted standard deviation.
fn z_max(est: &armcal::GeometricErrors, truth: &armcal::GeometricErrors, cov: &armcal::Covariance) -> f64 {
    let (te, tt) = (est.dtheta(), truth.dtheta());
    let mut z: f64 = 0.0;
    for k in 0..est.n() {
        z = z.max((est.dl[k] - truth.dl[k]).abs() / cov.dl_std()[k]);
        z = z.max((te[k] - tt[k]).abs() / cov.dtheta_std()[k]);
    }
    z
}

#[test]
fn robust_identification_survives_ten_percent_gross_outliers() {
    let arm = common::paper_arm(4);
    let plan = common::fourier_by_hand(4, 60, false, 0.1);
    let truth = common::paper_errors(4);
    let pred = armcal::Information::new(&arm, &plan).covariance(0.1).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut plain_fails = 0;
    for seed in 0..20 {
        let mut data = synthesize(&arm, &plan, &truth, 0.1, seed).unwrap();
        // 10% of the poses get gross errors of 2-10 mm (a tracker losing its target).
        for i in 0..6 {
            let k = (seed as usize * 7 + i * 10) % 60;
            let a: f64 = rng.random_range(0.0..std::f64::consts::TAU);
            let d = rng.random_range(2.0..10.0);
            data.xy_mut()[k][0] += d * a.cos();
            data.xy_mut()[k][1] += d * a.sin();
        }
        let plain = identify_exact(&arm, &data).unwrap();
        if z_max(&plain.errors, &truth, &pred) > 5.0 {
            plain_fails += 1;
        }
        for loss in [RobustLoss::Huber, RobustLoss::Tukey] {
            let r = identify_robust(&arm, &data, loss).unwrap();
            let z = z_max(&r.result.errors, &truth, &pred);
            // Tukey rejects the outliers: the clean-data spread (6 of 8 parameters within 4σ
            // would be a weaker claim); Huber only bounds their influence.
            let lim = if loss == RobustLoss::Tukey { 4.5 } else { 8.0 };
            assert!(z < lim, "{loss:?} seed {seed}: {z:.2}σ from the truth");
            if loss == RobustLoss::Tukey {
                assert!(
                    r.downweighted.len() >= 6,
                    "the six outliers are down-weighted: {:?}",
                    r.downweighted
                );
            }
        }
    }
    assert!(
        plain_fails >= 15,
        "plain least squares is thrown off by the outliers ({plain_fails}/20)"
    );
}

#[test]
fn validation_shows_the_improvement_on_held_out_poses() {
    let arm = common::paper_arm(4);
    let truth = common::paper_errors(4);
    let plan = common::fourier_by_hand(4, 20, false, 0.0);
    let data = synthesize(&arm, &plan, &truth, 0.1, 1).unwrap();
    let id = identify_exact(&arm, &data).unwrap();
    let mut r = common::rng(4);
    let held = synthesize(&arm, &common::random_plan(&mut r, 4, 50), &truth, 0.1, 2).unwrap();
    let v = validate(&armcal::Robot::from_arm(arm.clone()), &id.errors.to_params(&arm), &held).unwrap();
    assert!(v.nominal.rms > 1.0 && v.calibrated.rms < 0.3, "{v:?}");
    assert!(v.improvement_percent > 90.0);
    assert!(v.calibrated.p95 <= v.calibrated.max && v.calibrated.rms <= v.calibrated.max);
}

#[test]
fn compensation_lands_within_the_predicted_accuracy() {
    // synth → identify → compensate → forward kinematics of the TRUE arm, repeated: the
    // mean squared landing error matches the predicted E|δp|² (each ratio ~ χ²₂/2 with
    // unit variance; 4 standard errors of the mean over 300 repetitions ≈ 0.23).
    let arm = common::paper_arm(3);
    let truth = common::paper_errors(3);
    let plan = common::fourier_by_hand(3, 12, false, 0.0);
    let targets = [[300.0, 200.0], [-150.0, 350.0], [100.0, -400.0]];
    let (mut sq, mut pred) = (0.0, 0.0);
    let reps = 300;
    for seed in 0..reps {
        let data = synthesize(&arm, &plan, &truth, 0.1, seed).unwrap();
        let id = identify_exact(&arm, &data).unwrap();
        let cmds = compensate(
            &arm,
            &id.errors,
            &targets,
            None,
            id.covariance.as_ref(),
            &CompensationOptions::default(),
        )
        .unwrap();
        for c in &cmds {
            let Command::Reached {
                target,
                q,
                residual,
                predicted_std,
            } = c
            else {
                panic!("reachable target reported unreachable: {c:?}");
            };
            assert!(*residual < 1e-6, "IK residual {residual}");
            let p = position(&arm, q, Some(&truth));
            sq += (p[0] - target[0]).powi(2) + (p[1] - target[1]).powi(2);
            // The covariance used σ̂; the prediction with σ itself is what we average.
            pred += predicted_std.unwrap().powi(2) * (0.1 / id.sigma_hat.unwrap()).powi(2);
        }
    }
    let ratio = sq / pred;
    assert!(
        (ratio - 1.0).abs() < 0.25,
        "mean squared landing error / predicted = {ratio:.3}"
    );
}

#[test]
fn compensation_honours_limits_seeds_and_reports_unreachable_targets() {
    let d = 60f64.to_radians();
    let pi = std::f64::consts::PI;
    let arm = armcal::PlanarArm::new(armcal::PlanarArmSpec {
        lengths: vec![260.0, 180.0, 120.0, 100.0],
        joint_min: Some(vec![-pi, -d, -d, -d]),
        joint_max: Some(vec![pi, d, d, d]),
        ..Default::default()
    })
    .unwrap();
    let e = common::paper_errors(4);
    let targets = [[400.0, 300.0], [200.0, 0.0], [900.0, 0.0]];
    let c = compensate(&arm, &e, &targets, None, None, &CompensationOptions::default()).unwrap();
    let q = c[0].q().unwrap();
    assert!(arm.check_pose(1, q).is_ok(), "within the limits: {q:?}");
    assert!(
        matches!(
            c[1],
            Command::Unreachable {
                reason: Unreachable::InsideHole { .. },
                ..
            }
        ),
        "inside the unreachable inner disc: {:?}",
        c[1]
    );
    assert!(
        matches!(
            c[2],
            Command::Unreachable {
                reason: Unreachable::BeyondReach { .. },
                ..
            }
        ),
        "{:?}",
        c[2]
    );
    if let Command::Unreachable { reason, .. } = &c[2] {
        assert!(reason.to_string().contains("beyond the calibrated reach"));
    }
    // Two seeds give two different postures for the same target (redundancy resolved
    // towards the seed).
    let s1 = vec![vec![0.5, 0.8, 0.6, 0.2]];
    let s2 = vec![vec![0.2, 0.2, 0.6, 0.9]];
    let a = compensate(
        &arm,
        &e,
        &targets[..1],
        Some(&s1),
        None,
        &CompensationOptions::default(),
    )
    .unwrap();
    let b = compensate(
        &arm,
        &e,
        &targets[..1],
        Some(&s2),
        None,
        &CompensationOptions::default(),
    )
    .unwrap();
    let (qa, qb) = (a[0].q().unwrap(), b[0].q().unwrap());
    let dist = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(p, q)| (p - q).powi(2)).sum::<f64>().sqrt();
    assert!(dist(qa, &s1[0]) < dist(qb, &s1[0]) && dist(qb, &s2[0]) < dist(qa, &s2[0]));
}
