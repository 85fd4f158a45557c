//! The paper's study: computed tables, errata, and well-formed figures and report.

use std::sync::atomic::AtomicBool;

use armcal::study::{self, StudyOptions};

fn small() -> StudyOptions {
    StudyOptions {
        trials: 2000,
        fig1_plans: 500,
        fig2_random_plans: 50,
        fig2_trials: 200,
        fig2_m: (4, 30),
        ..StudyOptions::default()
    }
}

#[test]
fn study_tables_errata_and_report() {
    let s = study::run(&small(), &|_| {}, &AtomicBool::new(false)).unwrap();
    // Table II: diag(m·l², m) computed.
    let t4 = s.table2.iter().find(|e| e.n == 4).unwrap();
    for (a, b) in t4
        .diagonal_over_m
        .iter()
        .zip([67600.0, 32400.0, 14400.0, 10000.0, 1.0, 1.0, 1.0, 1.0])
    {
        assert!((a - b).abs() < 1e-8 * b);
    }
    // Table III: 4 links, 3 points is not identifiable, with the reason, and not simulated.
    let bad = s.table3.iter().find(|e| e.n == 4 && e.m == 3).unwrap();
    assert!(!bad.identifiable && bad.simulated.is_none());
    assert!(bad.reason.as_deref().unwrap().contains("at least 4 poses"));
    // Simulated against predicted within 4 standard errors of 1/√(2N).
    let tol = 4.0 / (2.0 * 2000f64).sqrt();
    for e in s.table3.iter().filter(|e| e.identifiable) {
        let sim = e.simulated.as_ref().unwrap();
        let p = e.predicted.as_ref().unwrap();
        for k in 0..e.n {
            for est in [&sim.exact, &sim.iterative] {
                assert!((est.dl_std[k] / p.dl_std[k] - 1.0).abs() < tol);
                assert!((est.dtheta_std[k] / p.dtheta_std[k] - 1.0).abs() < tol);
            }
        }
    }
    // Errata: the 4-link/3-point case, the 10000 experiments, the 2-link/20-point ΔL.
    let has = |w: &str, c: &str| {
        s.errata
            .iter()
            .any(|e| e.location.contains(w) && e.computed.contains(c))
    };
    assert!(has("4-link arm, 3 points", "not identifiable"));
    assert!(has("0.001 mm", "10000 experiments"));
    assert!(has("2-link arm, 20 points, ΔL", "0.0224"));
    assert_eq!(s.minimum_experiments.computed_m, 10_000);
    // Figure 1: the optimum (1, 0, 1) and random plans below it.
    let d = s.fig1.series.iter().find(|x| x.name == "det_d").unwrap();
    assert_eq!(d.optimal.round(), 1.0);
    assert!(d.summary.max < 1.0);
    #[cfg(feature = "render")]
    pictures_and_report(&s);
}

/// The figures and the report of the study are well-formed, self-contained XML.
#[cfg(feature = "render")]
fn pictures_and_report(s: &armcal::study::Study) {
    let f1 = armcal::render::plot::fig1_svg(&s.fig1).unwrap();
    let f2 = armcal::render::plot::fig2_svg(&s.fig2).unwrap();
    for svg in [&f1, &f2] {
        let doc = roxmltree::Document::parse(svg).unwrap();
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        assert!(
            doc.descendants().filter(|n| n.has_tag_name("text")).count() > 10,
            "axis labels and titles"
        );
    }
    let html = armcal::render::report::reproduce_html(s, &f1, &f2);
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..Default::default()
    };
    let doc = roxmltree::Document::parse_with_options(&html, opts).unwrap();
    assert_eq!(doc.root_element().tag_name().name(), "html");
    assert!(doc.descendants().filter(|n| n.has_tag_name("svg")).count() == 2);
    // Self-contained: no external resources.
    assert!(!html.contains("src=\"http") && !html.contains("href=\"http"));
    assert!(html.contains("Errata"));
}
