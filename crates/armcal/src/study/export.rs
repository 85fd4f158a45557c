//! The study's tables as CSV text, written with the `csv` crate (the same bytes
//! `reproduce --out DIR` has always written: numbers to fixed decimals, the errata's
//! free text always quoted). No file is touched here: the caller writes them.

use crate::error::{FileError, Result};
use crate::study::results::Study;

/// One CSV document of the study: its file name and its text.
#[derive(Debug, Clone, PartialEq)]
pub struct CsvExport {
    /// The file name, e.g. `table3.csv`.
    pub name: &'static str,
    /// The CSV text, header first.
    pub text: String,
}

/// Builds a CSV document: the header (plain names, never quoted), then the rows of
/// formatted cells through a `csv` writer, quoting every field with `quote_all` and only
/// where needed otherwise.
fn document(name: &'static str, header: &[String], rows: &[Vec<String>], quote_all: bool) -> Result<CsvExport> {
    let style = if quote_all {
        csv::QuoteStyle::Always
    } else {
        csv::QuoteStyle::Necessary
    };
    let fail = |message: String| FileError::Csv {
        path: name.into(),
        line: 0,
        message,
    };
    let mut w = csv::WriterBuilder::new().quote_style(style).from_writer(Vec::new());
    for r in rows {
        w.write_record(r).map_err(|e| fail(e.to_string()))?;
    }
    let body = w.into_inner().map_err(|e| fail(e.to_string()))?;
    let mut text = header.join(",");
    text.push('\n');
    text.push_str(&String::from_utf8(body).map_err(|e| fail(e.to_string()))?);
    Ok(CsvExport { name, text })
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// Table II: per n, m and parameter, G's diagonal over m and the standard deviation
/// computed from σ²(ΣJᵀJ)⁻¹ beside formula (25).
fn table2(s: &Study) -> Result<CsvExport> {
    let header = strings(&[
        "n",
        "m",
        "parameter",
        "diag_over_m",
        "computed_std",
        "formula_25_std",
        "unit",
    ]);
    let mut rows = Vec::new();
    for e in &s.table2 {
        for k in 0..e.n {
            rows.push(vec![
                e.n.to_string(),
                e.m.to_string(),
                format!("dtheta{}", k + 1),
                format!("{:.6}", e.diagonal_over_m[k]),
                format!("{:.8}", e.computed.dtheta_std[k]),
                format!("{:.8}", e.formula_25.dtheta_std[k]),
                "deg".into(),
            ]);
        }
        for k in 0..e.n {
            rows.push(vec![
                e.n.to_string(),
                e.m.to_string(),
                format!("dl{}", k + 1),
                format!("{:.6}", e.diagonal_over_m[e.n + k]),
                format!("{:.8}", e.computed.dl_std[k]),
                format!("{:.8}", e.formula_25.dl_std[k]),
                "mm".into(),
            ]);
        }
    }
    document("table2.csv", &header, &rows, false)
}

/// Table III: per case and link, the Monte Carlo spread of both estimators, the
/// prediction and the paper's printed value (empty cells where nothing is identifiable).
fn table3(s: &Study) -> Result<CsvExport> {
    let header = strings(&[
        "n",
        "m",
        "link",
        "identifiable",
        "dl_std_exact",
        "dl_std_iterative",
        "dl_std_predicted",
        "dl_std_paper",
        "dtheta_std_exact",
        "dtheta_std_iterative",
        "dtheta_std_predicted",
        "dq_std_paper",
        "dq_std_exact",
        "dq_std_predicted",
    ]);
    let f6 = |v: f64| format!("{v:.6}");
    let mut rows = Vec::new();
    for e in &s.table3 {
        for k in 0..e.n {
            let (n, m, link) = (e.n.to_string(), e.m.to_string(), (k + 1).to_string());
            let (pl, pq) = (e.paper.dl_std[k].to_string(), e.paper.dq_std[k].to_string());
            rows.push(match (&e.simulated, &e.predicted) {
                (Some(sim), Some(p)) => vec![
                    n,
                    m,
                    link,
                    "true".into(),
                    f6(sim.exact.dl_std[k]),
                    f6(sim.iterative.dl_std[k]),
                    f6(p.dl_std[k]),
                    pl,
                    f6(sim.exact.dtheta_std[k]),
                    f6(sim.iterative.dtheta_std[k]),
                    f6(p.dtheta_std[k]),
                    pq,
                    f6(sim.exact.dq_std[k]),
                    f6(p.dq_std[k]),
                ],
                _ => {
                    let e = String::new;
                    vec![
                        n,
                        m,
                        link,
                        "false".into(),
                        e(),
                        e(),
                        e(),
                        pl,
                        e(),
                        e(),
                        e(),
                        pq,
                        e(),
                        e(),
                    ]
                }
            });
        }
    }
    document("table3.csv", &header, &rows, false)
}

/// Figure 1's histograms, and its raw determinants per random plan.
fn fig1(s: &Study) -> Result<[CsvExport; 2]> {
    let mut rows = Vec::new();
    for ser in &s.fig1.series {
        for i in 0..ser.histogram.counts.len() {
            rows.push(vec![
                ser.name.to_string(),
                format!("{:.6}", ser.histogram.edges[i]),
                format!("{:.6}", ser.histogram.edges[i + 1]),
                ser.histogram.counts[i].to_string(),
            ]);
        }
    }
    let hist = document(
        "fig1.csv",
        &strings(&["series", "bin_lo", "bin_hi", "count"]),
        &rows,
        false,
    )?;
    let samples: Vec<Vec<String>> = s
        .fig1
        .samples
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let mut r = vec![(i + 1).to_string()];
            r.extend(v.iter().map(|x| format!("{x:.8}")));
            r
        })
        .collect();
    let raw = document(
        "fig1_samples.csv",
        &strings(&["plan", "det_c", "det_s", "det_d"]),
        &samples,
        false,
    )?;
    Ok([hist, raw])
}

/// Figure 2: per m and curve, σ(Δl_k) (mm) and σ(Δθ_k) (deg).
fn fig2(s: &Study) -> Result<CsvExport> {
    let n = s.fig2.points.first().map_or(0, |p| p.optimal_analytic.dl_std.len());
    let mut header = strings(&["m", "curve"]);
    header.extend((1..=n).map(|k| format!("dl{k}_std_mm")));
    header.extend((1..=n).map(|k| format!("dtheta{k}_std_deg")));
    let mut rows = Vec::new();
    for p in &s.fig2.points {
        for (name, st) in [
            ("optimal_analytic", &p.optimal_analytic),
            ("optimal_simulated", &p.optimal_simulated),
            ("random_mean", &p.random_mean),
            ("random_median", &p.random_median),
        ] {
            let mut r = vec![p.m.to_string(), name.to_string()];
            r.extend(st.dl_std.iter().chain(&st.dtheta_std).map(|x| format!("{x:.8}")));
            rows.push(r);
        }
    }
    document("fig2.csv", &header, &rows, false)
}

/// The errata, one per row, every text field quoted.
fn errata(s: &Study) -> Result<CsvExport> {
    let rows: Vec<Vec<String>> = s
        .errata
        .iter()
        .map(|e| {
            vec![
                e.location.clone(),
                e.paper.clone(),
                e.computed.clone(),
                e.explanation.clone(),
            ]
        })
        .collect();
    document(
        "errata.csv",
        &strings(&["where", "paper", "computed", "explanation"]),
        &rows,
        true,
    )
}

/// Every CSV document of the study, in the order `reproduce --out` writes them.
pub fn csv_exports(s: &Study) -> Result<Vec<CsvExport>> {
    let [f1, f1s] = fig1(s)?;
    Ok(vec![table2(s)?, table3(s)?, f1, f1s, fig2(s)?, errata(s)?])
}
