//! Forward kinematics (1) and finite-difference checks of every Jacobian.

use crate::common;

use armcal::model::planar::kinematics::{identification_jacobian, joint_jacobian, link_points, position};
use armcal::GeometricErrors;
use proptest::prelude::*;

#[test]
fn forward_kinematics_matches_model_1_by_hand() {
    let arm = common::paper_arm(2);
    let q = [30f64.to_radians(), 45f64.to_radians()];
    let e = GeometricErrors {
        dl: vec![1.0, -2.0],
        dq: vec![0.01, -0.02],
        base: Some([3.0, 4.0]),
    };
    let t1 = q[0] + 0.01;
    let t2 = t1 + q[1] - 0.02;
    let x = 3.0 + 261.0 * t1.cos() + 178.0 * t2.cos();
    let y = 4.0 + 261.0 * t1.sin() + 178.0 * t2.sin();
    let p = position(&arm, &q, Some(&e));
    assert!((p[0] - x).abs() < 1e-12 && (p[1] - y).abs() < 1e-12);
    let pts = link_points(&arm, &q, Some(&e));
    assert_eq!(pts.len(), 3);
    assert!((pts[2][0] - x).abs() < 1e-12 && (pts[2][1] - y).abs() < 1e-12);
}

fn fd_identification_jacobian_error(seed: u64, n: usize, base: bool) -> f64 {
    let mut r = common::rng(seed);
    let arm = common::random_arm(&mut r, n, base);
    let e = common::random_errors(&mut r, &arm);
    let plan = common::random_plan(&mut r, n, 1);
    let q = plan.pose(0);
    let j = identification_jacobian(&arm, q, &e);
    let p0 = e.to_params(&arm);
    let mut worst: f64 = 0.0;
    for i in 0..p0.len() {
        let h = 1e-6 * if i < n { 1.0 } else { 1.0 + p0[i].abs() };
        let mut pp = p0.clone();
        let mut pm = p0.clone();
        pp[i] += h;
        pm[i] -= h;
        let fp = position(&arm, q, Some(&GeometricErrors::from_params(&arm, &pp)));
        let fm = position(&arm, q, Some(&GeometricErrors::from_params(&arm, &pm)));
        for c in 0..2 {
            let fd = (fp[c] - fm[c]) / (2.0 * h);
            let scale = 1.0 + j[(c, i)].abs();
            worst = worst.max((fd - j[(c, i)]).abs() / scale);
        }
    }
    worst
}

fn fd_joint_jacobian_error(seed: u64, n: usize) -> f64 {
    let mut r = common::rng(seed);
    let arm = common::random_arm(&mut r, n, false);
    let e = common::random_errors(&mut r, &arm);
    let plan = common::random_plan(&mut r, n, 1);
    let q = plan.pose(0).to_vec();
    let j = joint_jacobian(&arm, &q, Some(&e));
    let mut worst: f64 = 0.0;
    for i in 0..n {
        let h = 1e-6;
        let mut qp = q.clone();
        let mut qm = q.clone();
        qp[i] += h;
        qm[i] -= h;
        let fp = position(&arm, &qp, Some(&e));
        let fm = position(&arm, &qm, Some(&e));
        for c in 0..2 {
            let fd = (fp[c] - fm[c]) / (2.0 * h);
            worst = worst.max((fd - j[(c, i)]).abs() / (1.0 + j[(c, i)].abs()));
        }
    }
    worst
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn identification_jacobian_matches_finite_differences(seed in any::<u64>(), n in 1usize..=12, base in any::<bool>()) {
        let err = fd_identification_jacobian_error(seed, n, base);
        prop_assert!(err < 1e-6, "relative FD error {err}");
    }

    #[test]
    fn joint_jacobian_matches_finite_differences(seed in any::<u64>(), n in 1usize..=12) {
        let err = fd_joint_jacobian_error(seed, n);
        prop_assert!(err < 1e-6, "relative FD error {err}");
    }
}

#[test]
fn jacobian_at_nominal_is_paper_eq_8() {
    let arm = common::paper_arm(3);
    let q = [0.3, -0.7, 1.1];
    let j = identification_jacobian(&arm, &q, &GeometricErrors::zero(3));
    let th = [0.3, -0.4, 0.7];
    for k in 0..3 {
        let l = arm.lengths()[k];
        assert!((j[(0, k)] + l * f64::sin(th[k])).abs() < 1e-12);
        assert!((j[(1, k)] - l * f64::cos(th[k])).abs() < 1e-12);
        assert!((j[(0, 3 + k)] - f64::cos(th[k])).abs() < 1e-12);
        assert!((j[(1, 3 + k)] - f64::sin(th[k])).abs() < 1e-12);
    }
}
