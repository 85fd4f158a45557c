//! `armcal reproduce`: the paper's study on its built-in arms.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use armcal::study::{self, StudyOptions};
use armcal::Error;

use crate::common::emit;
use crate::table::{sig, Table};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Monte Carlo trials per Table III case (the paper: 10000).
    #[arg(long, default_value_t = 10_000)]
    trials: usize,
    /// Seed of every random stream.
    #[arg(long, default_value_t = 2011, value_parser = crate::common::seed, allow_negative_numbers = true)]
    seed: u64,
    /// Random plans for Figure 1 (Figure 2 uses a tenth of them per m).
    #[arg(long, default_value_t = 10_000)]
    random_plans: usize,
    /// Write CSV tables, SVG figures, index.html and reproduce.json into this folder.
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Print one JSON document instead of the summary.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let opts = StudyOptions {
        trials: a.trials,
        seed: a.seed,
        fig2_trials: (a.trials / 5).max(100),
        fig1_plans: a.random_plans,
        fig2_random_plans: (a.random_plans / 10).max(1),
        ..StudyOptions::default()
    };
    let pb = crate::progress::bar((10 * a.trials) as u64, "Table III");
    let cancel = crate::common::cancel_flag();
    let s = study::run(&opts, &|k| pb.inc(k as u64), cancel)?;
    if cancel.load(std::sync::atomic::Ordering::SeqCst) {
        return Err(Error::Cancelled.into());
    }
    pb.finish_and_clear();
    let json = serde_json::to_value(&s)?;
    if let Some(dir) = &a.out {
        write_dir(dir, &s, &json)?;
    }
    if a.json {
        crate::common::print_json(&json)?;
    } else {
        emit(&render(&s));
        if let Some(dir) = &a.out {
            emit(&format!(
                "\nWrote {}/index.html with the tables, figures and errata.\n",
                dir.display()
            ));
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn write(dir: &Path, name: &str, text: &str) -> Result<()> {
    // Stop between files on Ctrl-C: every file written is complete (atomic rename).
    if crate::common::cancel_flag().load(std::sync::atomic::Ordering::SeqCst) {
        return Err(Error::Cancelled.into());
    }
    let p = dir.join(name);
    armcal::io::write_atomic(&p, text.as_bytes())
        .map_err(Error::from)
        .with_context(|| format!("writing {}", p.display()))
}

fn write_dir(dir: &Path, s: &study::Study, json: &serde_json::Value) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|source| {
        Error::from(armcal::error::FileError::Io {
            path: dir.to_path_buf(),
            source,
        })
    })?;
    // Render everything first: a failure leaves no file behind.
    let fig1 = armcal::render::plot::fig1_svg(&s.fig1)?;
    let fig2 = armcal::render::plot::fig2_svg(&s.fig2)?;
    let html = armcal::render::report::reproduce_html(s, &fig1, &fig2);
    for csv in armcal::study::export::csv_exports(s)? {
        write(dir, csv.name, &csv.text)?;
    }
    write(dir, "fig1.svg", &fig1)?;
    write(dir, "fig2.svg", &fig2)?;
    write(dir, "reproduce.json", &serde_json::to_string_pretty(json)?)?;
    write(dir, "index.html", &html)?;
    Ok(())
}

fn render(s: &study::Study) -> String {
    let mut o = String::new();
    o.push_str("armcal reproduce: Klimchik, Wu, Caro, Pashkevich (AIM 2011), every value computed\n");
    o.push_str(&format!(
        "σ = 0.1 mm, {} trials per case, seed {}\n\n",
        s.trials, s.seed
    ));
    o.push_str("Table II: ΣJᵀJ under optimal plans (m = 20) is diagonal:\n");
    let mut t = Table::new(&["arm", "diag(ΣJᵀJ)/m", "max|off-diag|/max", "D-eff"]);
    for e in &s.table2 {
        let d: Vec<String> = e.diagonal_over_m.iter().map(|v| format!("{v:.0}")).collect();
        t.row(vec![
            format!("{}-link", e.n),
            d.join(", "),
            sig(e.max_offdiag_relative, 2),
            sig(e.d_efficiency, 12),
        ]);
    }
    o.push_str(&t.render());
    o.push_str("\nTable III: σ of the identified errors (Δl in mm, Δθ in degrees)\n");
    let mut t = Table::new(&[
        "case",
        "link",
        "Δl exact",
        "Δl iter",
        "Δl pred",
        "Δl paper",
        "Δθ exact",
        "Δθ iter",
        "Δθ pred",
        "\"Δq\" paper",
        "Δq pred",
    ]);
    for e in &s.table3 {
        for k in 0..e.n {
            let case = if k == 0 {
                format!("{} links, {} pts", e.n, e.m)
            } else {
                String::new()
            };
            match (&e.simulated, &e.predicted) {
                (Some(sim), Some(p)) => t.row(vec![
                    case,
                    (k + 1).to_string(),
                    format!("{:.4}", sim.exact.dl_std[k]),
                    format!("{:.4}", sim.iterative.dl_std[k]),
                    format!("{:.4}", p.dl_std[k]),
                    format!("{:.3}", e.paper.dl_std[k]),
                    format!("{:.4}", sim.exact.dtheta_std[k]),
                    format!("{:.4}", sim.iterative.dtheta_std[k]),
                    format!("{:.4}", p.dtheta_std[k]),
                    format!("{:.3}", e.paper.dq_std[k]),
                    format!("{:.4}", p.dq_std[k]),
                ]),
                _ => t.row(vec![
                    case,
                    (k + 1).to_string(),
                    "n/a".into(),
                    "n/a".into(),
                    "n/a".into(),
                    format!("{:.3}", e.paper.dl_std[k]),
                    "n/a".into(),
                    "n/a".into(),
                    "n/a".into(),
                    format!("{:.3}", e.paper.dq_std[k]),
                    "n/a".into(),
                ]),
            }
        }
    }
    o.push_str(&t.render());
    for e in s.table3.iter().filter(|e| !e.identifiable) {
        o.push_str(&format!(
            "  {} links, {} points: not identifiable: {}\n",
            e.n,
            e.m,
            e.reason.as_deref().unwrap_or("")
        ));
    }
    o.push_str(&format!(
        "\nFigure 1: {} random plans of {} points (optimal plan: 1, 0, 1)\n",
        s.fig1.plans, s.fig1.points
    ));
    let mut t = Table::new(&["quantity", "min", "median", "mean", "max", "optimal"]);
    for ser in &s.fig1.series {
        let u = &ser.summary;
        t.row(vec![
            ser.name.clone(),
            sig(u.min, 3),
            sig(u.median, 3),
            sig(u.mean, 3),
            sig(u.max, 3),
            format!("{:.0}", ser.optimal),
        ]);
    }
    o.push_str(&t.render());
    o.push_str(&format!(
        "median D-efficiency of the random plans: {:.3}\n",
        s.fig1.median_d_efficiency
    ));
    o.push_str("\nFigure 2: σ(Δl₁) (mm) and σ(Δθ₄) (deg) against m\n");
    let mut t = Table::new(&[
        "m",
        "Δl opt analytic",
        "Δl opt sim",
        "Δl random mean",
        "Δθ4 opt",
        "Δθ4 opt sim",
        "Δθ4 random mean",
    ]);
    for p in s
        .fig2
        .points
        .iter()
        .filter(|p| [4, 5, 8, 10, 20, 50, 100].contains(&p.m))
    {
        t.row(vec![
            p.m.to_string(),
            sig(p.optimal_analytic.dl_std[0], 4),
            sig(p.optimal_simulated.dl_std[0], 4),
            sig(p.random_mean.dl_std[0], 4),
            sig(p.optimal_analytic.dtheta_std[3], 4),
            sig(p.optimal_simulated.dtheta_std[3], 4),
            sig(p.random_mean.dtheta_std[3], 4),
        ]);
    }
    o.push_str(&t.render());
    let me = &s.minimum_experiments;
    o.push_str(&format!(
        "\nMinimum experiments for σ(Δl) ≤ {} mm: {} (the paper says {}, which gives {:.4} mm)\n",
        me.target_dl_std, me.computed_m, me.paper_m, me.dl_std_at_paper_m
    ));
    o.push_str(&format!("\nErrata ({}):\n", s.errata.len()));
    for (i, e) in s.errata.iter().enumerate() {
        o.push_str(&format!(
            "{:>2}. {}\n    paper:    {}\n    computed: {}\n    why:      {}\n",
            i + 1,
            e.location,
            e.paper,
            e.computed,
            e.explanation
        ));
    }
    o
}
