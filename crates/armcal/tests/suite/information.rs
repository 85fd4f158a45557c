//! The information matrix (17)–(19), D-efficiency and accuracy (16), (24)–(25).

use crate::common;

use armcal::information::Information;
use armcal::model::planar::kinematics::identification_jacobian;
use armcal::Accuracy;
use armcal::GeometricErrors;
use nalgebra::DMatrix;
use proptest::prelude::*;

fn sum_jtj(arm: &armcal::PlanarArm, plan: &armcal::Plan) -> DMatrix<f64> {
    let zero = GeometricErrors::zero(arm.n());
    let p = arm.params();
    let mut a = DMatrix::zeros(p, p);
    for q in plan.poses() {
        let j = identification_jacobian(arm, q, &zero);
        a += j.transpose() * j;
    }
    a
}

/// Table II: under an optimal plan ΣJᵀJ = diag(m·l_1², …, m·l_n², m, …, m).
#[test]
fn table_2_information_matrices_are_diagonal() {
    for n in 2..=4 {
        for m in [n, 5, 20] {
            let arm = common::paper_arm(n);
            let plan = common::fourier_by_hand(n, m, false, 0.37);
            let info = Information::new(&arm, &plan);
            let a = info.real_matrix();
            let direct = sum_jtj(&arm, &plan);
            for i in 0..2 * n {
                for j in 0..2 * n {
                    let expected = if i != j {
                        0.0
                    } else if i < n {
                        m as f64 * arm.lengths()[i].powi(2)
                    } else {
                        m as f64
                    };
                    let scale = m as f64 * 260f64.powi(2);
                    assert!(
                        (a[(i, j)] - expected).abs() < 1e-9 * scale,
                        "n={n} m={m} ({i},{j}) {}",
                        a[(i, j)]
                    );
                    assert!((direct[(i, j)] - expected).abs() < 1e-9 * scale);
                }
            }
            assert!((info.d_efficiency() - 1.0).abs() < 1e-12);
            assert!(info.max_offdiag() < 1e-12);
            assert!((info.det_d_prime() - 1.0).abs() < 1e-10);
            assert!((info.det_c_prime() - 1.0).abs() < 1e-10);
            assert!(info.det_s_prime().abs() < 1e-10);
            // The D* criterion (20) at its optimum (1, 0).
            let d = armcal::information::planar::criteria::d_star(&info);
            assert!((d.det_c - 1.0).abs() < 1e-10 && d.det_s < 1e-10);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Over random plans the D* criterion (20) stays in its bounds: C′ = C/m is positive
    /// semi-definite with unit diagonal, so 0 ≤ |det C′| ≤ 1 (Hadamard), and S′ is
    /// skew-symmetric, so |det S′| = 0 whenever n is odd.
    #[test]
    fn d_star_stays_in_its_bounds(seed in any::<u64>(), n in 1usize..=6, m in 1usize..=30) {
        let mut r = common::rng(seed);
        let arm = common::random_arm(&mut r, n, false);
        let plan = common::random_plan(&mut r, n, m);
        let d = armcal::information::planar::criteria::d_star(&Information::new(&arm, &plan));
        let (dc, ds) = (d.det_c, d.det_s);
        prop_assert!((0.0..=1.0 + 1e-9).contains(&dc), "|det C′| = {dc}");
        if n % 2 == 1 {
            prop_assert!(ds < 1e-9, "n = {n}: |det S′| = {ds}");
        }
    }
}

/// Formula (25) for Δθ and Δl, and docs/theory.md §1 for Δq.
#[test]
fn formula_25_and_dq_accuracy_under_an_optimal_plan() {
    let sigma = 0.1;
    for n in 2..=4 {
        for m in [n, 20, 37] {
            let arm = common::paper_arm(n);
            let plan = common::fourier_by_hand(n, m, false, 0.0);
            let info = Information::new(&arm, &plan);
            let acc = Accuracy::predict(&arm, &plan, &info, sigma).unwrap();
            let c = &acc.covariance;
            let sm = sigma / (m as f64).sqrt();
            for k in 0..n {
                let l = arm.lengths()[k];
                assert!((c.dl_std()[k] - sm).abs() < 1e-12 * sm);
                assert!((c.dtheta_std()[k] - sm / l).abs() < 1e-12 * sm / l);
                let dq = if k == 0 {
                    sm / l
                } else {
                    sm * (1.0 / (l * l) + 1.0 / arm.lengths()[k - 1].powi(2)).sqrt()
                };
                assert!((c.dq_std()[k] - dq).abs() < 1e-12 * dq);
            }
            // docs/theory.md §5: E|δp|² = 2nσ²/m at every pose.
            let expected = (2.0 * n as f64 * sigma * sigma / m as f64).sqrt();
            assert!((acc.endeffector_rms - expected).abs() < 1e-12 * expected);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Over random arms and plans: the block form (19) equals ΣJᵀJ summed directly;
    /// det ΣJᵀJ = Π l_k²·det(G)²; the trace is m(Σl² + n); the D-efficiency is in [0,1];
    /// the covariance is σ²(ΣJᵀJ)⁻¹.
    #[test]
    fn information_identities(seed in any::<u64>(), n in 1usize..=7, extra in 0usize..12, base in any::<bool>()) {
        let mut r = common::rng(seed);
        let arm = common::random_arm(&mut r, n, base);
        let m = arm.complex_params() + extra;
        let plan = common::random_plan(&mut r, n, m);
        let info = Information::new(&arm, &plan);
        let a = info.real_matrix();
        let direct = sum_jtj(&arm, &plan);
        let scale = a.amax();
        prop_assert!((&a - &direct).amax() < 1e-10 * scale);
        let g = info.complex_matrix();
        let prod_l2: f64 = arm.lengths().iter().map(|l| l * l).product();
        let det_g = g.determinant().re;
        let det_a = a.determinant();
        prop_assert!((det_a - prod_l2 * det_g * det_g).abs() <= 1e-7 * det_a.abs().max(prod_l2 * det_g * det_g) + 1e-300);
        if !base {
            let tr: f64 = m as f64 * (arm.lengths().iter().map(|l| l * l).sum::<f64>() + n as f64);
            prop_assert!((a.trace() - tr).abs() < 1e-9 * tr);
        }
        let eff = info.d_efficiency();
        prop_assert!((0.0..=1.0).contains(&eff));
        let p = arm.params() as f64;
        prop_assert!((info.det_d_prime() - eff.powf(p)).abs() < 1e-8);
        // Covariance against σ² times the inverse of ΣJᵀJ summed directly, by its
        // Cholesky factor. (Not by nalgebra's SVD pseudo-inverse of the real matrix: on
        // seed 14565842976508568602 that one is off by 1.6e-4 at a condition number of
        // 3.8e7, where this inverse, the QR covariance and the SVD of the direct sum
        // agree to 1e-10.)
        if let Ok(cov) = info.covariance(0.2) {
            let eigen = direct.clone().symmetric_eigen().eigenvalues;
            let cond = eigen.max() / eigen.min();
            let inv = direct.clone().cholesky().unwrap().inverse() * 0.04;
            for i in 0..a.nrows() {
                // Both inverses carry rounding errors of order cond·ε (relative): the
                // tolerance grows with the condition number of the random plan.
                let tol = inv[(i, i)] * (1e-7f64).max(1e3 * f64::EPSILON * cond);
                prop_assert!((cov.matrix[(i, i)] - inv[(i, i)]).abs() < tol, "{} vs {} (cond {cond:e}, tol {tol:e})", cov.matrix[(i, i)], inv[(i, i)]);
            }
        }
    }
}

#[test]
fn a_optimality_on_the_raw_matrix_cannot_rank_plans() {
    // docs/theory.md §3: the trace of ΣJᵀJ is m·(Σl² + n) for every plan.
    let arm = common::paper_arm(4);
    let mut r = common::rng(3);
    let traces: Vec<f64> = (0..10)
        .map(|_| {
            Information::new(&arm, &common::random_plan(&mut r, 4, 10))
                .real_matrix()
                .trace()
        })
        .collect();
    let expected = 10.0 * (260f64.powi(2) + 180f64.powi(2) + 120f64.powi(2) + 100f64.powi(2) + 4.0);
    for t in traces {
        assert!((t - expected).abs() < 1e-8 * expected);
    }
}

#[test]
fn det_s_is_zero_for_odd_n() {
    let arm = common::paper_arm(3);
    let mut r = common::rng(5);
    for _ in 0..5 {
        let info = Information::new(&arm, &common::random_plan(&mut r, 3, 10));
        assert_eq!(info.det_s_prime(), 0.0);
        // S is skew-symmetric, so its determinant computed directly also vanishes.
        assert!((info.s() / 10.0).determinant().abs() < 1e-12);
    }
}

#[test]
fn random_plan_efficiency_medians_match_notes() {
    // docs/theory.md §4: n = 4 random plans have median D-efficiency ≈ 0.51 (m=4), 0.81 (m=8),
    // 0.92 (m=20), 0.97 (m=50). An independent numpy run (20000 plans each) gives
    // 0.491, 0.798, 0.926, 0.971: the figures of docs/theory.md §4 (first stated as "about 0.51, 0.81, 0.92, 0.97") hold to ±0.02. With 8001 plans the
    // median's standard error is below 0.005, so ±0.025 around those figures holds.
    let arm = common::paper_arm(4);
    let mut r = common::rng(11);
    for (m, want) in [(4usize, 0.51), (8, 0.81), (20, 0.92), (50, 0.97)] {
        let mut v: Vec<f64> = (0..8001)
            .map(|_| Information::new(&arm, &common::random_plan(&mut r, 4, m)).d_efficiency())
            .collect();
        v.sort_by(f64::total_cmp);
        let median = v[4000];
        assert!((median - want).abs() < 0.025, "m={m}: median {median}");
    }
}

#[test]
fn condition_number_and_rank() {
    let arm = common::paper_arm(4);
    let plan = common::fourier_by_hand(4, 8, false, 0.0);
    let info = Information::new(&arm, &plan);
    assert!((info.condition_number() - 1.0).abs() < 1e-10);
    assert_eq!(info.rank(), 8);
    let plan = common::fourier_by_hand(4, 3, false, 0.0);
    let info = Information::new(&arm, &plan);
    assert_eq!(info.rank(), 6);
    assert!(!info.identifiability().identifiable());
    assert!(info.covariance(0.1).is_err());
}
