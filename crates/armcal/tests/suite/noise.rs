//! Noise models: generalised least squares is unbiased, its spread matches the
//! predicted (Σ AᵀΣ⁻¹A)⁻¹, and it is more efficient than ordinary least squares.

use crate::common;

use std::sync::atomic::AtomicBool;

use armcal::estimate::planar::gls::predicted_covariance;
use armcal::estimate::{estimate_exact, identify_exact, IterativeOptions, Method};
use armcal::simulation::synth_rng;
use armcal::simulation::{simulate, trial_rng, SimulationOptions};
use armcal::{NoiseModel, PlanarArm, PlanarArmSpec};

fn noisy_arm(joint_sigma_deg: f64) -> PlanarArm {
    PlanarArm::new(PlanarArmSpec {
        lengths: vec![260.0, 180.0, 120.0, 100.0],
        noise: Some(NoiseModel {
            covariance: [[0.01, 0.006], [0.006, 0.04]],
            joint_sigma: vec![joint_sigma_deg.to_radians(); 4],
        }),
        ..PlanarArmSpec::default()
    })
    .unwrap()
}

#[test]
fn gls_is_unbiased_and_matches_the_predicted_covariance() {
    let arm = noisy_arm(0.005);
    let plan = common::fourier_by_hand(4, 20, false, 0.3);
    let truth = common::paper_errors(4);
    let trials = 4000;
    for method in [Method::Exact, Method::Iterative] {
        let opts = SimulationOptions {
            trials,
            seed: 8,
            method,
            iterative: IterativeOptions::default(),
        };
        let r = simulate(&arm, &plan, &truth, 0.1, &opts, &|_| {}, &AtomicBool::new(false)).unwrap();
        let c = &r.predicted.covariance;
        let tol = 4.0 / (2.0 * trials as f64).sqrt();
        for k in 0..4 {
            for (sim, pred) in [
                (r.dl_std[k], c.dl_std()[k]),
                (r.dtheta_std[k], c.dtheta_std()[k]),
                (r.dq_std[k], c.dq_std()[k]),
            ] {
                assert!(
                    (sim / pred - 1.0).abs() < tol,
                    "{method:?} link {}: {sim} vs {pred}",
                    k + 1
                );
            }
            assert!(
                r.dl_bias[k].abs() < 4.0 * c.dl_std()[k] / (trials as f64).sqrt(),
                "bias Δl{}",
                k + 1
            );
            assert!(
                r.dq_bias[k].abs() < 4.0 * c.dq_std()[k] / (trials as f64).sqrt(),
                "bias Δq{}",
                k + 1
            );
        }
    }
}

#[test]
fn gls_is_more_efficient_than_ordinary_least_squares() {
    let arm = noisy_arm(0.02);
    let plan = common::fourier_by_hand(4, 20, false, 0.3);
    let truth = common::paper_errors(4);
    let noise = arm.noise().unwrap().clone();
    let (mut v_gls, mut v_ols) = (0.0, 0.0);
    for t in 0..1500 {
        let mut rng = trial_rng(3, t);
        let data = synth_rng(&arm, &plan, &truth, &noise, &mut rng);
        let g = identify_exact(&arm, &data).unwrap();
        let o = estimate_exact(&arm, &data).unwrap(); // the complex (unweighted) estimator
        for k in 0..4 {
            v_gls += (g.errors.dl[k] - truth.dl[k]).powi(2) + (260.0 * (g.dtheta[k] - truth.dtheta()[k])).powi(2);
            v_ols += (o.errors.dl[k] - truth.dl[k]).powi(2) + (260.0 * (o.dtheta[k] - truth.dtheta()[k])).powi(2);
        }
    }
    assert!(v_gls < 0.9 * v_ols, "GLS {v_gls} vs OLS {v_ols}");
    // The prediction differs from the isotropic one at the device's RMS σ: the
    // correlated, anisotropic device and the encoder noise change the spreads.
    let gls = predicted_covariance(&arm, &plan, &noise).unwrap();
    let iid = armcal::Information::new(&arm, &plan)
        .covariance(noise.device_sigma())
        .unwrap();
    let rel = gls
        .dl_std()
        .iter()
        .zip(iid.dl_std())
        .map(|(a, b)| (a - b).abs() / b)
        .fold(0.0, f64::max);
    assert!(rel > 0.05, "GLS and iid predictions differ by only {rel}");
}

#[test]
fn synth_draws_encoder_noise_on_the_joint_readings() {
    let arm = noisy_arm(0.1);
    let plan = common::fourier_by_hand(4, 10, false, 0.0);
    let truth = common::paper_errors(4);
    let d = armcal::simulation::synthesize_noise(&arm, &plan, &truth, arm.noise().unwrap(), 1).unwrap();
    let moved = d
        .plan
        .as_flat()
        .iter()
        .zip(plan.as_flat())
        .filter(|(a, b)| (*a - *b).abs() > 1e-9)
        .count();
    assert_eq!(moved, 40, "every joint reading carries encoder noise");
}

#[test]
fn plans_under_encoder_noise_avoid_large_joint_jacobians() {
    // σ_q = 0.05° turns into 0.5 mm at a 600 mm radius: stretched poses are worth less.
    let arm = PlanarArm::new(PlanarArmSpec {
        lengths: vec![260.0, 180.0, 120.0],
        noise: Some(NoiseModel {
            covariance: [[0.01, 0.0], [0.0, 0.01]],
            joint_sigma: vec![0.05f64.to_radians(); 3],
        }),
        ..PlanarArmSpec::default()
    })
    .unwrap();
    let noise = arm.noise().unwrap().clone();
    let opts = armcal::design::DesignOptions {
        seed: 4,
        starts: 4,
        ..Default::default()
    };
    let d = armcal::design::design(&arm, 12, &opts).unwrap();
    assert!(d
        .fallbacks
        .iter()
        .any(|f| matches!(f, armcal::design::Infeasibility::NoiseModel)));
    // The closed-form plan, optimal for iid noise, is beaten under this noise model.
    let plain = PlanarArm::with_lengths(&[260.0, 180.0, 120.0]).unwrap();
    let fourier = armcal::design::fourier(&plain, 12, 1).unwrap();
    let (lw, lf) = (
        armcal::estimate::planar::gls::weighted_log_det(&arm, &d.plan, &noise),
        armcal::estimate::planar::gls::weighted_log_det(&arm, &fourier, &noise),
    );
    assert!(lw > lf + 0.1, "weighted plan log det {lw} vs Fourier {lf}");
    // And the optimiser moved to shorter reaches, where J_q is smaller.
    let radius = |p: &armcal::Plan| -> f64 {
        p.poses()
            .map(|q| {
                let x = armcal::model::planar::kinematics::position(&plain, q, None);
                x[0].hypot(x[1])
            })
            .sum::<f64>()
            / p.m() as f64
    };
    assert!(
        radius(&d.plan) < radius(&fourier),
        "{} vs {}",
        radius(&d.plan),
        radius(&fourier)
    );
    let (cw, cf) = (
        predicted_covariance(&arm, &d.plan, &noise).unwrap(),
        predicted_covariance(&arm, &fourier, &noise).unwrap(),
    );
    let sum = |c: &armcal::Covariance| c.dl_std().iter().sum::<f64>();
    assert!(sum(&cw) < sum(&cf));
}

#[test]
fn weighted_a_and_e_criteria_and_the_noise_model_warning() {
    let arm = PlanarArm::new(PlanarArmSpec {
        lengths: vec![260.0, 180.0, 120.0],
        noise: Some(NoiseModel {
            covariance: [[0.01, 0.0], [0.0, 0.01]],
            joint_sigma: vec![0.05f64.to_radians(); 3],
        }),
        ..PlanarArmSpec::default()
    })
    .unwrap();
    let noise = arm.noise().unwrap().clone();
    let plain = PlanarArm::with_lengths(&[260.0, 180.0, 120.0]).unwrap();
    let fourier = armcal::design::fourier(&plain, 12, 1).unwrap();
    let info = |p: &armcal::Plan| {
        p.poses()
            .map(|q| armcal::estimate::planar::gls::pose_information(&arm, q, &noise))
            .fold(nalgebra::DMatrix::zeros(6, 6), |a, b| a + b)
    };
    for crit in [
        armcal::information::criterion::Criterion::A,
        armcal::information::criterion::Criterion::E,
    ] {
        let opts = armcal::design::DesignOptions {
            criterion: crit,
            seed: 5,
            starts: 3,
            ..Default::default()
        };
        let d = armcal::design::design(&arm, 12, &opts).unwrap();
        let (vd, vf) = (
            armcal::estimate::planar::gls::weighted_value(&info(&d.plan), crit),
            armcal::estimate::planar::gls::weighted_value(&info(&fourier), crit),
        );
        assert!(vd > vf, "{crit:?}: {vd} vs Fourier {vf}");
    }
    let g = armcal::design::DesignOptions {
        criterion: armcal::information::criterion::Criterion::G,
        ..Default::default()
    };
    assert!(
        armcal::design::design(&arm, 12, &g).is_err(),
        "G under a noise model is refused, not silently unweighted"
    );
    // Data three times noisier than the model: the whitened scale warns.
    let plan = armcal::design::fourier(&plain, 20, 1).unwrap();
    let noisier = NoiseModel {
        covariance: [[0.09, 0.0], [0.0, 0.09]],
        joint_sigma: noise.joint_sigma.clone(),
    };
    let data = armcal::simulation::synthesize_noise(&arm, &plan, &common::paper_errors(3), &noisier, 2).unwrap();
    let robot = armcal::Robot::from_arm(arm.clone());
    let w = armcal::commands::identify(&robot, &data, &Default::default())
        .unwrap()
        .warnings;
    assert!(
        w.iter().any(
            |x| matches!(x, armcal::estimate::warnings::Warning::NoiseModelMismatch { scale, .. } if *scale > 1.0)
        ),
        "{w:?}"
    );
    assert!(
        w.iter().any(|x| x.to_string().contains("whitened residual scale")),
        "{w:?}"
    );
    let clean = armcal::simulation::synthesize_noise(&arm, &plan, &common::paper_errors(3), &noise, 2).unwrap();
    assert!(!armcal::commands::identify(&robot, &clean, &Default::default())
        .unwrap()
        .warnings
        .iter()
        .any(|x| matches!(x, armcal::estimate::warnings::Warning::NoiseModelMismatch { .. })));
}
