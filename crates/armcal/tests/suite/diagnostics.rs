//! Diagnostics: χ² quantiles, σ̂ consistency, outliers.

use crate::common;

use armcal::estimate::diagnostics::{chi2_quantile, normal_quantile, sigma_consistency};
use armcal::estimate::identify_exact;
use armcal::estimate::warnings::{outlier_threshold, Warning};
use armcal::simulation::synthesize;
use armcal::{GeometricErrors, PlanarArm, PlanarArmSpec, Robot};

/// The warnings of `identify` on a planar arm with σ = `sigma`.
fn warnings(arm: &PlanarArm, sigma: f64, data: &armcal::Measurements) -> Vec<Warning> {
    let arm = PlanarArm::new(PlanarArmSpec {
        sigma: Some(sigma),
        ..arm.spec()
    })
    .unwrap();
    armcal::commands::identify(&Robot::from_arm(arm), data, &Default::default())
        .unwrap()
        .warnings
}

#[test]
fn the_normal_quantile_matches_tables() {
    for (p, z) in [
        (0.5, 0.0),
        (0.975, 1.959_963_984_540_054),
        (0.995, 2.575_829_303_548_901),
        (1e-6, -4.753_424_308_822_899),
    ] {
        assert!(
            (normal_quantile(p) - z).abs() < 1e-8,
            "{p}: {} vs {z}",
            normal_quantile(p)
        );
    }
}

/// The χ² tail against its closed forms: P(χ²₆ > x) = e^{−x/2}(1 + x/2 + x²/8) and
/// P(χ²₃ > x) = erfc(√(x/2)) + √(2x/π)·e^{−x/2}; and the outlier threshold of d
/// coordinates, P(χ²_d > c²) = 1/(100·m), exactly √(2·ln(100·m)) for d = 2.
#[test]
fn outlier_thresholds_are_chi2_quantiles() {
    use armcal::estimate::diagnostics::{chi2_upper_tail, erfc};
    for x in [0.5, 3.0, 10.0, 25.0] {
        let six = (-x / 2.0f64).exp() * (1.0 + x / 2.0 + x * x / 8.0);
        assert!((chi2_upper_tail(6, x) / six - 1.0).abs() < 1e-12, "{x}");
        let three = erfc((x / 2.0f64).sqrt()) + (2.0 * x / std::f64::consts::PI).sqrt() * (-x / 2.0f64).exp();
        assert!((chi2_upper_tail(3, x) / three - 1.0).abs() < 1e-12, "{x}");
    }
    // erfc against its values at 0.5 and 2 (Abramowitz and Stegun, Table 7.1).
    assert!((erfc(0.5) / 0.479_500_122 - 1.0).abs() < 2e-7);
    assert!((erfc(2.0) / 0.004_677_735 - 1.0).abs() < 2e-7);
    assert_eq!(outlier_threshold(30, 2), (2.0 * 3000f64.ln()).sqrt());
    for d in [3, 6, 9] {
        let c = outlier_threshold(30, d);
        assert!((chi2_upper_tail(d, c * c) * 3000.0 - 1.0).abs() < 1e-9, "d = {d}");
    }
}

#[test]
fn wilson_hilferty_matches_chi2_tables() {
    // Tabulated χ² quantiles (0.005 and 0.995) for k = 10, 40, 100.
    for (k, lo, hi, tol) in [
        (10.0, 2.156, 25.188, 0.03),
        (40.0, 20.707, 66.766, 0.01),
        (100.0, 67.328, 140.169, 0.01),
    ] {
        let (a, b) = (chi2_quantile(k, -2.575_829), chi2_quantile(k, 2.575_829));
        assert!((a / lo - 1.0).abs() < tol, "k={k}: {a} vs {lo}");
        assert!((b / hi - 1.0).abs() < tol, "k={k}: {b} vs {hi}");
    }
}

#[test]
fn sigma_consistency_flags_a_wrong_sigma_and_not_a_right_one() {
    let arm = common::paper_arm(4);
    let plan = common::fourier_by_hand(4, 40, false, 0.0);
    let truth = common::paper_errors(4);
    let mut flagged_right = 0;
    for seed in 0..200 {
        let data = synthesize(&arm, &plan, &truth, 0.1, seed).unwrap();
        let r = identify_exact(&arm, &data).unwrap();
        let dof = 2 * 40 - 8;
        if sigma_consistency(r.sigma_hat.unwrap(), 0.1, dof).is_some() {
            flagged_right += 1;
        }
        assert!(
            sigma_consistency(r.sigma_hat.unwrap(), 0.05, dof).is_some(),
            "σ̂ ≈ 0.1 against σ = 0.05"
        );
    }
    // A 99% interval flags about 1% of correct data sets: allow up to 4% of 200 (8).
    assert!(flagged_right <= 8, "{flagged_right} of 200 correct data sets flagged");
}

#[test]
fn a_gross_error_is_an_outlier() {
    let arm = common::paper_arm(3);
    let plan = common::fourier_by_hand(3, 30, false, 0.0);
    let mut data = synthesize(&arm, &plan, &common::paper_errors(3), 0.1, 1).unwrap();
    data.xy_mut()[7][0] += 5.0;
    let w = warnings(&arm, 0.1, &data);
    assert!(w.iter().any(|x| matches!(x, Warning::Outlier { pose: 7, .. })), "{w:?}");
    assert!(outlier_threshold(30, 2) > 3.0);
}

#[test]
fn poorly_identified_parameters_are_reported_in_degrees() {
    // Poses with nearly aligned links identify Δθ poorly; the warning's standard error
    // is the covariance's, in degrees (the unit of every output).
    let arm = PlanarArm::with_lengths(&[260.0, 180.0, 120.0, 100.0]).unwrap();
    let rows: Vec<Vec<f64>> = (0..12)
        .map(|p| {
            let t = p as f64;
            vec![0.3 * t, 0.3 * t.sin(), 0.3 * t.cos(), 0.3 * (2.0 * t).sin()]
        })
        .collect();
    let plan = armcal::Plan::from_rows(4, &rows).unwrap();
    let truth = GeometricErrors::zero(4);
    let data = synthesize(&arm, &plan, &truth, 0.01, 3).unwrap();
    let id = identify_exact(&arm, &data).unwrap();
    let poor: Vec<_> = warnings(&arm, 0.01, &data)
        .into_iter()
        .filter_map(|w| match w {
            Warning::PoorlyIdentified(p) => Some(p),
            _ => None,
        })
        .collect();
    let cov = id.covariance.as_ref().unwrap();
    let theta: Vec<_> = poor.iter().filter(|p| p.name.starts_with("Δθ")).collect();
    assert!(!theta.is_empty(), "{poor:?}");
    for p in theta {
        let k: usize = p.name["Δθ".len()..].parse().unwrap();
        assert!((p.std - cov.dtheta_std()[k - 1].to_degrees()).abs() < 1e-12 * p.std && p.unit == "°");
    }
}
