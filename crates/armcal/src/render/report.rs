//! Self-contained HTML reports (inline SVG and CSS, no network access).

use crate::study::{Stds, Study};

/// Escapes text for HTML.
pub fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

const CSS: &str = "body{font-family:system-ui,-apple-system,'Segoe UI',sans-serif;max-width:1240px;margin:2em auto;\
padding:0 1em;color:#222;line-height:1.45}h1{font-size:1.7em}h2{margin-top:2em;border-bottom:2px solid #0072b2}\
table{border-collapse:collapse;margin:1em 0;font-size:.92em}th,td{border:1px solid #bbb;padding:.3em .6em;\
text-align:right}th{background:#eef4fa}td.l,th.l{text-align:left}.bad{background:#fde0cf}.ok{background:#e3f3ec}\
figure{margin:1em 0}figcaption{font-size:.9em;color:#444;max-width:1100px}.note{color:#555;font-size:.9em}\
svg{max-width:100%;height:auto}";

fn f(v: f64, d: usize) -> String {
    if v.is_finite() {
        format!("{v:.d$}")
    } else {
        "—".into()
    }
}

fn row_stds(label: &str, s: &Stds, k: usize, class: &str) -> String {
    format!(
        "<tr class=\"{class}\"><td class=\"l\">{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
        esc(label),
        f(s.dl_std[k], 4),
        f(s.dtheta_std[k], 4),
        f(s.dq_std[k], 4)
    )
}

/// The reproduce report: Tables II and III, Figures 1 and 2 beside the paper's
/// captions, the minimum number of experiments and the errata.
pub fn reproduce_html(study: &Study, fig1_svg: &str, fig2_svg: &str) -> String {
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"/>");
    h.push_str("<title>armcal reproduce: Klimchik et al. 2011</title>");
    h.push_str(&format!("<style>{CSS}</style></head><body>"));
    h.push_str("<h1>Design of Experiments for Calibration of Planar Anthropomorphic Manipulators — reproduced</h1>");
    h.push_str(&format!(
        "<p>Klimchik, Wu, Caro, Pashkevich (AIM 2011), recomputed by armcal {}: arms l = 260, 180, 120, 100 mm; \
         errors Δl = 1.5, −0.6, −0.4, 0.7 mm, Δq = 0.5, −0.5, 0.7, −0.3°; σ = 0.1 mm; {} Monte Carlo trials per \
         case; seed {}. Every number below is computed; the paper's printed values are shown beside them.</p>",
        env!("CARGO_PKG_VERSION"),
        study.trials,
        study.seed
    ));
    // Table II.
    h.push_str("<h2>Table II — information matrix and accuracy under optimal plans</h2>");
    h.push_str(
        "<p class=\"note\">Paper: ΣJᵀJ = diag(m·l₁², …, m·lₙ², m, …, m) and σ_q = σ/(√m·lᵢ), σ_L = σ/√m. \
                Computed with Fourier plans of m poses.</p>",
    );
    h.push_str("<table><tr><th class=\"l\">arm</th><th>m</th><th class=\"l\">diag(ΣJᵀJ)/m</th><th>max |off-diag| / max</th><th>D-efficiency</th><th class=\"l\">σ(Δl) mm computed / (25)</th><th class=\"l\">σ(Δθ) deg computed / (25)</th></tr>");
    for e in &study.table2 {
        let diag: Vec<String> = e.diagonal_over_m.iter().map(|v| format!("{v:.0}")).collect();
        let dl: Vec<String> = e
            .computed
            .dl_std
            .iter()
            .zip(&e.formula_25.dl_std)
            .map(|(a, b)| format!("{a:.4}/{b:.4}"))
            .collect();
        let dt: Vec<String> = e
            .computed
            .dtheta_std
            .iter()
            .zip(&e.formula_25.dtheta_std)
            .map(|(a, b)| format!("{a:.4}/{b:.4}"))
            .collect();
        h.push_str(&format!(
            "<tr><td class=\"l\">{}-link</td><td>{}</td><td class=\"l\">({})</td><td>{:.1e}</td><td>{:.12}</td><td class=\"l\">{}</td><td class=\"l\">{}</td></tr>",
            e.n,
            e.m,
            diag.join(", "),
            e.max_offdiag_relative,
            e.d_efficiency,
            dl.join(", "),
            dt.join(", ")
        ));
    }
    h.push_str("</table>");
    // Table III.
    h.push_str("<h2>Table III — identification accuracy: simulated, predicted and printed</h2>");
    h.push_str("<p class=\"note\">Standard deviations over the Monte Carlo trials of the exact estimator and of the paper's \
                iterative one, the prediction σ²(ΣJᵀJ)⁻¹, and the paper's values (its \"Δq\" column holds Δθ figures, docs/theory.md §1). \
                Orange: the paper's value differs from the computation by more than one unit in its last digit.</p>");
    for e in &study.table3 {
        h.push_str(&format!("<h3>{}-link arm, {} points</h3>", e.n, e.m));
        match (&e.simulated, &e.predicted) {
            (Some(sim), Some(pred)) => {
                h.push_str("<table><tr><th class=\"l\">link</th><th class=\"l\">source</th><th>σ(Δl) mm</th><th>σ(Δθ) deg</th><th>σ(Δq) deg</th></tr>");
                for k in 0..e.n {
                    let bad_l = (e.paper.dl_std[k] - pred.dl_std[k]).abs() > 0.001 + 1e-9;
                    let bad_t = (e.paper.dq_std[k] - pred.dtheta_std[k]).abs() > 0.001 + 1e-9;
                    h.push_str(&format!("<tr><td class=\"l\" rowspan=\"4\">{}</td>", k + 1));
                    h.push_str(&row_stds("simulated, exact", &sim.exact, k, "").replacen("<tr class=\"\">", "", 1));
                    h.push_str(&row_stds("simulated, iterative", &sim.iterative, k, ""));
                    h.push_str(&row_stds("predicted σ²(ΣJᵀJ)⁻¹", pred, k, "ok"));
                    h.push_str(&format!(
                        "<tr><td class=\"l\">paper</td><td class=\"{}\">{:.3}</td><td class=\"{}\">{:.3}</td><td>—</td></tr>",
                        if bad_l { "bad" } else { "" },
                        e.paper.dl_std[k],
                        if bad_t { "bad" } else { "" },
                        e.paper.dq_std[k]
                    ));
                }
                h.push_str("</table>");
                if let Some(it) = e.iterative_mean_iterations {
                    h.push_str(&format!(
                        "<p class=\"note\">Iterative estimator: {it:.2} iterations per trial on average.</p>"
                    ));
                }
            }
            _ => {
                h.push_str(&format!(
                    "<p class=\"bad\">Not identifiable — not simulated: {}. The paper prints ΔL = {:?} mm, Δq = {:?} deg.</p>",
                    esc(e.reason.as_deref().unwrap_or("")),
                    e.paper.dl_std,
                    e.paper.dq_std
                ));
            }
        }
    }
    // Figure 1.
    let f1 = &study.fig1;
    h.push_str("<h2>Figure 1 — determinants of random plans</h2><figure>");
    h.push_str(fig1_svg);
    h.push_str(&format!(
        "<figcaption><b>Paper's caption:</b> \"Determinant values of matrix D′ for 4-links manipulator for random \
         calibration plans with 10 experimental points.\" <b>Computed:</b> {} random plans of {} points; optimal plans \
         have det(C′) = 1, det(S′) = 0, det(D′) = 1. Median D-efficiency of the random plans: {:.3}.</figcaption></figure>",
        f1.plans, f1.points, f1.median_d_efficiency
    ));
    h.push_str("<table><tr><th class=\"l\">quantity</th><th>min</th><th>Q1</th><th>median</th><th>mean</th><th>Q3</th><th>max</th><th>optimal</th></tr>");
    for s in &f1.series {
        let u = &s.summary;
        h.push_str(&format!(
            "<tr><td class=\"l\">{}</td><td>{:.4}</td><td>{:.4}</td><td>{:.4}</td><td>{:.4}</td><td>{:.4}</td><td>{:.4}</td><td>{:.0}</td></tr>",
            esc(&s.name),
            u.min,
            u.q1,
            u.median,
            u.mean,
            u.q3,
            u.max,
            s.optimal
        ));
    }
    h.push_str("</table>");
    // Figure 2.
    let f2 = &study.fig2;
    h.push_str("<h2>Figure 2 — accuracy against the number of poses</h2><figure>");
    h.push_str(fig2_svg);
    h.push_str(&format!(
        "<figcaption><b>Paper's caption:</b> \"Identification accuracy for the geometrical parameters identification of \
         4-links manipulator with optimal experiment planning: 'x' are experimental values corresponding to the optimal \
         calibration plan, 'o' are experimental values corresponding to the standard calibration plan, '1' is analytical \
         curve corresponding to the optimal plan, '2' is an average experimental curve corresponding to 10000 random \
         calibration plans.\" <b>Computed:</b> optimal (Fourier) plans with {} Monte Carlo trials per m; random plans: mean \
         over {} random plans per m of σ²(ΣJᵀJ)⁻¹.</figcaption></figure>",
        f2.trials, f2.random_plans
    ));
    // Minimum experiments.
    let me = &study.minimum_experiments;
    h.push_str("<h2>Minimum number of experiments (§VI)</h2>");
    h.push_str(&format!(
        "<p>For σ(Δl) ≤ {} mm the plan designer needs <b>m = {}</b> poses (the paper says {}). At m = {}, σ(Δl) = {:.4} mm and \
         σ(Δθ) = {} deg; at m = {}, σ(Δθ) = {} deg.</p>",
        me.target_dl_std,
        me.computed_m,
        me.paper_m,
        me.paper_m,
        me.dl_std_at_paper_m,
        me.dtheta_std_at_paper_m.iter().map(|v| format!("{v:.4}")).collect::<Vec<_>>().join(", "),
        me.computed_m,
        me.dtheta_std_at_computed_m.iter().map(|v| format!("{v:.5}")).collect::<Vec<_>>().join(", ")
    ));
    // Errata.
    h.push_str("<h2>Errata</h2><table><tr><th class=\"l\">where</th><th class=\"l\">paper</th><th class=\"l\">computed</th><th class=\"l\">explanation</th></tr>");
    for e in &study.errata {
        h.push_str(&format!(
            "<tr><td class=\"l\">{}</td><td class=\"l bad\">{}</td><td class=\"l ok\">{}</td><td class=\"l\">{}</td></tr>",
            esc(&e.location),
            esc(&e.paper),
            esc(&e.computed),
            esc(&e.explanation)
        ));
    }
    h.push_str("</table></body></html>\n");
    h
}

use nalgebra::DMatrix;

use crate::estimate::diagnostics::ParameterRow;
use crate::estimate::report::FitSummary;
use crate::estimate::warnings::Warning;
use crate::model::plan::Measurements;
use crate::model::robot::Robot;
use crate::render::plot::PlotError;

/// What a calibration report shows: the robot and its data, and what the
/// identification computed (the report draws; it computes nothing).
#[derive(Debug, Clone, Copy)]
pub struct CalibrationReport<'a> {
    /// The robot.
    pub robot: &'a Robot,
    /// The measurements.
    pub data: &'a Measurements,
    /// Name of the measurement file.
    pub data_name: &'a str,
    /// The estimator's name.
    pub method: &'a str,
    /// Its iterations.
    pub iterations: usize,
    /// The expected measurement sigma (robot file), if known.
    pub sigma: Option<f64>,
    /// The estimate: the model's full parameter vector.
    pub params: &'a [f64],
    /// The residual summary.
    pub summary: &'a FitSummary,
    /// The table of identified errors.
    pub rows: &'a [ParameterRow],
    /// The names of the covariance's parameters, and their correlation matrix.
    pub correlation: Option<(&'a [String], &'a DMatrix<f64>)>,
    /// The parameters held at zero, and what absorbs each.
    pub fixed: &'a [(String, Vec<String>)],
    /// The warnings.
    pub warnings: &'a [Warning],
    /// λ_max/λ_min of the equilibrated information of the data's poses.
    pub condition_number: f64,
}

/// A self-contained HTML calibration report for any robot (inline SVG and CSS, no
/// network): the robot and data, the warnings, the identified errors with standard
/// errors and 95 % intervals, the correlation matrix, the parameters held at zero, the
/// residuals (a planar arm's on its workspace and against N(0, σ̂²); every robot's per
/// pose), the position errors per pose before and after calibration, and the poses.
pub fn calibration_html(rep: &CalibrationReport<'_>) -> Result<String, PlotError> {
    let (robot, data, s) = (rep.robot, rep.data, rep.summary);
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"/>");
    h.push_str(&format!(
        "<title>armcal calibration report: {}</title>",
        esc(robot.name())
    ));
    h.push_str(&format!("<style>{CSS}</style></head><body>"));
    h.push_str(&format!("<h1>Calibration report — {}</h1>", esc(robot.name())));
    h.push_str("<h2>Robot and data</h2><table>");
    let mut rows: Vec<(&str, String)> = vec![
        ("model", robot.kind().to_string()),
        ("joints", robot.joint_count().to_string()),
    ];
    if let Some(arm) = robot.planar() {
        let lengths: Vec<String> = arm.lengths().iter().map(|l| format!("{l}")).collect();
        rows.push(("nominal lengths", lengths.join(", ")));
        rows.push(("base offset identified", arm.base_offset().to_string()));
    }
    if let Some(arm) = robot.spatial() {
        rows.push((
            "chain",
            format!("{} to {}", esc(&arm.chain.base_link), esc(&arm.chain.tip_link)),
        ));
    }
    let opt = |v: Option<f64>| v.map_or("n/a".into(), |v| crate::estimate::diagnostics::significant(v, 5));
    rows.extend([
        (
            "measurements",
            format!("{} poses from {}", data.m(), esc(rep.data_name)),
        ),
        ("estimator", format!("{} ({} iterations)", rep.method, rep.iterations)),
        (
            "expected σ (robot file)",
            rep.sigma.map_or("not given".into(), |s| format!("{s}")),
        ),
        ("σ̂", opt(s.sigma_hat)),
        (
            "RMS / max residual",
            format!("{:.5} / {:.5}", s.rms_residual, s.max_residual),
        ),
        ("nominal RMS residual", format!("{:.5}", s.nominal_rms_residual)),
        ("condition number", format!("{:.4}", rep.condition_number)),
    ]);
    for (k, v) in rows {
        h.push_str(&format!(
            "<tr><th class=\"l\">{}</th><td class=\"l\">{}</td></tr>",
            esc(k),
            v
        ));
    }
    h.push_str("</table>");
    h.push_str("<h2>Warnings</h2>");
    if rep.warnings.is_empty() {
        h.push_str("<p class=\"ok\">None: σ̂ agrees with σ, no outlier poses, every parameter well identified.</p>");
    } else {
        h.push_str("<ul>");
        for w in rep.warnings {
            h.push_str(&format!("<li class=\"bad\">{}</li>", esc(&w.to_string())));
        }
        h.push_str("</ul>");
    }
    h.push_str("<h2>Identified errors</h2><table><tr><th class=\"l\">parameter</th><th>estimate</th><th>standard error</th><th>95% interval</th></tr>");
    for row in rep.rows {
        let [est, se, ci] = row.cells("—");
        h.push_str(&format!(
            "<tr><td class=\"l\">{}</td><td>{est}</td><td>{se}</td><td>{ci}</td></tr>",
            esc(&row.label)
        ));
    }
    h.push_str("</table>");
    if let Some((names, corr)) = rep.correlation {
        h.push_str("<h2>Correlation matrix</h2><figure>");
        h.push_str(&crate::render::plot::correlation_svg(names, corr)?);
        h.push_str("<figcaption>Correlations of the identified errors. Strong correlations mean the poses do not separate those parameters.</figcaption></figure>");
    }
    if !rep.fixed.is_empty() {
        h.push_str("<h2>Held at zero (not identifiable, or fixed by the robot file)</h2><table><tr><th class=\"l\">parameter</th><th class=\"l\">absorbed into</th></tr>");
        for (name, into) in rep.fixed {
            let into = if into.is_empty() {
                "nothing (no effect on the measurements)".to_string()
            } else {
                into.join(", ")
            };
            h.push_str(&format!(
                "<tr><td class=\"l\">{}</td><td class=\"l\">{}</td></tr>",
                esc(name),
                esc(&into)
            ));
        }
        h.push_str("</table>");
    }
    h.push_str("<h2>Residuals</h2><figure>");
    match robot.planar() {
        Some(arm) => {
            let xy: Vec<[f64; 2]> = s.residuals.as_chunks::<2>().0.to_vec();
            h.push_str(&crate::render::plot::residuals_svg(
                arm,
                &data.plan,
                &xy,
                &arm.errors_from_params(rep.params),
            )?);
            h.push_str("<figcaption>Residual vector (measured − calibrated model) at each pose, drawn from the measured position; the bar gives the scale.</figcaption></figure>");
            if let Some(sh) = s.sigma_hat {
                h.push_str("<figure>");
                h.push_str(&crate::render::plot::residual_histogram_svg(&xy, sh)?);
                h.push_str("</figure>");
            }
        }
        None => {
            h.push_str(&crate::render::spatial_plot::pose_residuals_svg(
                &s.pose_residuals,
                s.sigma_hat,
            )?);
            h.push_str("<figcaption>The position residual of each pose (the RMS over its observed points).</figcaption></figure>");
        }
    }
    let nominal = crate::estimate::report::residuals(robot.model(), data, &vec![0.0; rep.params.len()]);
    let d = robot.model().obs_dim();
    let nominal: Vec<f64> = nominal
        .chunks_exact(d)
        .map(|r| {
            let e: Vec<f64> = crate::estimate::report::point_errors(robot, r).collect();
            (e.iter().map(|v| v * v).sum::<f64>() / e.len().max(1) as f64).sqrt()
        })
        .collect();
    let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt();
    h.push_str("<h2>Before and after calibration</h2><figure>");
    h.push_str(&crate::render::plot::pose_errors_svg(&nominal, &s.pose_residuals)?);
    h.push_str(&format!(
        "<figcaption>RMS position error per pose: nominal model {:.4}, calibrated model {:.4} ({:.1}% lower).</figcaption></figure>",
        rms(&nominal),
        rms(&s.pose_residuals),
        100.0 * (1.0 - rms(&s.pose_residuals) / rms(&nominal).max(1e-300))
    ));
    if robot.spatial().is_some() {
        h.push_str("<h2>The measured poses</h2>");
        h.push_str(&crate::render::plan_picture(
            robot,
            &data.plan,
            "Observed points of the nominal arm",
        )?);
    }
    h.push_str(&format!(
        "<p class=\"note\">Generated by armcal {}.</p></body></html>\n",
        env!("CARGO_PKG_VERSION")
    ));
    Ok(h)
}
