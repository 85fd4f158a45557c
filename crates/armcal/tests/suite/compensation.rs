//! Compensation is complete: every target made from a posture within the limits is
//! solved, on random arms with n = 2..8, with and without limits and a base offset; and
//! what is reported unreachable is proven so.

use std::f64::consts::PI;

use armcal::compensation::{compensate, Command, CompensationOptions, Unreachable};
use armcal::model::planar::kinematics::position;
use armcal::{GeometricErrors, PlanarArm, PlanarArmSpec};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn random_case(rng: &mut ChaCha8Rng, n: usize, limited: bool, base: bool) -> (PlanarArm, GeometricErrors) {
    let lengths: Vec<f64> = (0..n).map(|_| rng.random_range(40.0..300.0)).collect();
    let (joint_min, joint_max) = if limited {
        let lo: Vec<f64> = (0..n).map(|_| -rng.random_range(0.4..2.6)).collect();
        let hi: Vec<f64> = (0..n).map(|_| rng.random_range(0.4..2.6)).collect();
        (Some(lo), Some(hi))
    } else {
        (None, None)
    };
    let arm = PlanarArm::new(PlanarArmSpec {
        lengths: lengths.clone(),
        joint_min,
        joint_max,
        base_offset: base,
        ..PlanarArmSpec::default()
    })
    .unwrap();
    let errors = GeometricErrors {
        dl: lengths.iter().map(|l| rng.random_range(-0.01..0.01) * l).collect(),
        dq: (0..n).map(|_| rng.random_range(-0.02..0.02)).collect(),
        base: base.then(|| [rng.random_range(-50.0..50.0), rng.random_range(-50.0..50.0)]),
    };
    (arm, errors)
}

#[test]
fn every_target_from_a_posture_within_the_limits_is_solved() {
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let (mut total, mut solved) = (0usize, 0usize);
    for n in 2..=8 {
        for case in 0..4 {
            let (limited, base) = (case & 1 == 1, case & 2 == 2);
            for _ in 0..3 {
                let (arm, errors) = random_case(&mut rng, n, limited, base);
                let postures: Vec<Vec<f64>> = (0..12)
                    .map(|_| arm.limits().iter().map(|l| rng.random_range(l.min..=l.max)).collect())
                    .collect();
                let targets: Vec<[f64; 2]> = postures.iter().map(|q| position(&arm, q, Some(&errors))).collect();
                let opts = CompensationOptions::default();
                let cmds = compensate(&arm, &errors, &targets, None, None, &opts).unwrap();
                let scale = arm.reach() + errors.base.map_or(0.0, |b| b[0].hypot(b[1]));
                for (c, t) in cmds.iter().zip(&targets) {
                    total += 1;
                    match c {
                        Command::Reached { q, residual, .. } => {
                            solved += 1;
                            assert!(arm.check_pose(1, q).is_ok(), "{q:?} outside the limits");
                            let p = position(&arm, q, Some(&errors));
                            let miss = (p[0] - t[0]).hypot(p[1] - t[1]);
                            // Within the default tolerance 1e-9·scale, and the reported residual is
                            // the true miss (to rounding).
                            assert!(miss <= 1e-9 * scale * 1.01 && (miss - residual).abs() < 1e-11 * scale);
                        }
                        Command::Unreachable { reason, .. } => {
                            panic!("n = {n}, limits {limited}, base {base}: target {t:?} unreachable: {reason}")
                        }
                    }
                }
            }
        }
    }
    assert_eq!(solved, total);
    eprintln!("compensation sweep: {solved} of {total} targets solved");
}

#[test]
fn the_issue_example_is_solved() {
    // An unrestricted 3-link arm, targets 202 and 320 from the base against a reach of 400.
    let arm = PlanarArm::with_lengths(&[150.0, 130.0, 120.0]).unwrap();
    let errors = GeometricErrors {
        dl: vec![0.7, 0.7, -0.8],
        dq: vec![-0.2f64.to_radians(), 0.14f64.to_radians(), 0.19f64.to_radians()],
        base: None,
    };
    let targets = [[-200.0, 30.0], [-250.0, 200.0]];
    let cmds = compensate(&arm, &errors, &targets, None, None, &CompensationOptions::default()).unwrap();
    for (c, t) in cmds.iter().zip(&targets) {
        let q = c.q().unwrap_or_else(|| panic!("{c:?}"));
        let p = position(&arm, q, Some(&errors));
        assert!((p[0] - t[0]).hypot(p[1] - t[1]) < 1e-6);
    }
}

/// The commands for `targets` with the default options.
fn solve(arm: &PlanarArm, errors: &GeometricErrors, targets: &[[f64; 2]]) -> Vec<Command> {
    compensate(arm, errors, targets, None, None, &CompensationOptions::default()).unwrap()
}

/// The reason a command is unreachable, if it is.
fn reason(c: &Command) -> Option<Unreachable> {
    match c {
        Command::Unreachable { reason, .. } => Some(*reason),
        Command::Reached { .. } => None,
    }
}

/// An arm with the given lengths and joint ranges (degrees).
fn limited(lengths: &[f64], min_deg: &[f64], max_deg: &[f64]) -> PlanarArm {
    let rad = |v: &[f64]| Some(v.iter().map(|d| d.to_radians()).collect());
    PlanarArm::new(PlanarArmSpec {
        lengths: lengths.to_vec(),
        joint_min: rad(min_deg),
        joint_max: rad(max_deg),
        ..PlanarArmSpec::default()
    })
    .unwrap()
}

#[test]
fn unreachable_targets_are_proven_with_the_true_reason() {
    // Two links at |q2| ≤ 60°: the inner radius is |l1 + l2·e^{i60°}| exactly.
    let d = 60f64.to_radians();
    let arm = limited(&[200.0, 100.0], &[-180.0, -60.0], &[180.0, 60.0]);
    let inner = (200.0f64 + 100.0 * d.cos()).hypot(100.0 * d.sin());
    let targets = [
        [inner - 1e-3, 0.0],
        [inner + 1e-3, 0.0],
        [300.0 + 1e-3, 0.0],
        [0.0, 300.0 - 1e-3],
    ];
    let c = solve(&arm, &GeometricErrors::zero(2), &targets);
    assert!(
        matches!(reason(&c[0]), Some(Unreachable::InsideHole { .. })),
        "{:?}",
        c[0]
    );
    assert!(c[1].q().is_some() && c[3].q().is_some(), "{:?} {:?}", c[1], c[3]);
    assert!(
        matches!(reason(&c[2]), Some(Unreachable::BeyondReach { .. })),
        "{:?}",
        c[2]
    );
    // q1 limited to [0°, 90°]: a target at −45° in the annulus is outside every posture
    // the limits allow, and the search proves it.
    let arm = limited(&[200.0, 100.0, 50.0], &[0.0, -60.0, -60.0], &[90.0, 60.0, 60.0]);
    let a = -PI / 4.0;
    let c = solve(&arm, &GeometricErrors::zero(3), &[[320.0 * a.cos(), 320.0 * a.sin()]]);
    assert!(
        matches!(reason(&c[0]), Some(Unreachable::OutsideLimits { .. })),
        "{:?}",
        c[0]
    );
    // A 1-link arm reaches only its circle: off it, the reason is the radius.
    let one = PlanarArm::with_lengths(&[100.0]).unwrap();
    let c = solve(&one, &GeometricErrors::zero(1), &[[50.0, 0.0], [0.0, 100.0]]);
    assert!(
        matches!(reason(&c[0]), Some(Unreachable::InsideHole { .. })),
        "{:?}",
        c[0]
    );
    assert!(c[1].q().is_some());
}

#[test]
fn options_are_validated() {
    let arm = PlanarArm::with_lengths(&[1.0, 1.0]).unwrap();
    let bad = CompensationOptions {
        tolerance: Some(-1.0),
        ..CompensationOptions::default()
    };
    assert!(compensate(&arm, &GeometricErrors::zero(2), &[[1.0, 1.0]], None, None, &bad).is_err());
    // Errors of the wrong length are refused, not a panic.
    let short = GeometricErrors::zero(1);
    assert!(compensate(&arm, &short, &[[1.0, 1.0]], None, None, &CompensationOptions::default()).is_err());
}
