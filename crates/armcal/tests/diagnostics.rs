//! Diagnostics: χ² quantiles, σ̂ consistency, outliers.

mod common;

use armcal::diagnostics::{chi2_quantile, outlier_threshold, outliers, sigma_consistency};
use armcal::identification::identify_exact;
use armcal::simulation::synthesize;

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
    data.xy[7][0] += 5.0;
    let r = identify_exact(&arm, &data).unwrap();
    let o = outliers(&r, 0.1);
    assert!(o.iter().any(|(i, _, _)| *i == 7), "{o:?}");
    assert!(outlier_threshold(30) > 3.0);
}
