//! `armcal plan`: design a calibration plan.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Result};
use armcal::commands::{PlanDocument, PlanOutcome, PlanRequest, PredictedDocument};
use armcal::design::{DesignHooks, DesignOptions, PlanMethod};
use armcal::information::criterion::Criterion;
use armcal::Error;

use crate::common::{commit, count, describe, emit, noise_label, outputs, positive, print_json, robot, seed};
use crate::table::{sig, Table};

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum MethodArg {
    /// A closed form when one fits the limits and region, else optimize.
    Auto,
    /// Fourier plan: frequencies distinct modulo m.
    Fourier,
    /// Two-level ±90° plan (factorial or balanced fraction).
    TwoLevel,
    /// Numerical exact design by coordinate exchange.
    Optimize,
    /// Uniform random feasible poses (the baseline).
    Random,
}

impl From<MethodArg> for PlanMethod {
    fn from(m: MethodArg) -> Self {
        match m {
            MethodArg::Auto => PlanMethod::Auto,
            MethodArg::Fourier => PlanMethod::Fourier,
            MethodArg::TwoLevel => PlanMethod::TwoLevel,
            MethodArg::Optimize => PlanMethod::Optimize,
            MethodArg::Random => PlanMethod::Random,
        }
    }
}

#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum CriterionArg {
    /// D-optimal: maximise det G.
    D,
    /// A-optimal: minimise tr G⁻¹.
    A,
    /// E-optimal: maximise λ_min(G).
    E,
    /// G-optimal: minimise the worst predicted end-effector variance.
    G,
    /// Test-pose criterion: minimise the worst predicted error at --test-poses.
    Test,
}

impl From<CriterionArg> for Criterion {
    fn from(c: CriterionArg) -> Self {
        match c {
            CriterionArg::D => Criterion::D,
            CriterionArg::A => Criterion::A,
            CriterionArg::E => Criterion::E,
            CriterionArg::G => Criterion::G,
            CriterionArg::Test => Criterion::Test,
        }
    }
}

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Robot file (TOML).
    #[arg(long, value_name = "FILE")]
    robot: PathBuf,
    /// Number of poses M (or give --target-dl-std / --target-dtheta-std).
    #[arg(long, value_name = "M", value_parser = count, allow_negative_numbers = true,
          conflicts_with_all = ["target_dl_std", "target_dtheta_std"])]
    points: Option<usize>,
    /// Design method.
    #[arg(long, value_enum, default_value_t = MethodArg::Auto)]
    method: MethodArg,
    /// Optimality criterion for --method optimize.
    #[arg(long, value_enum, default_value_t = CriterionArg::D)]
    criterion: CriterionArg,
    /// Seed of the random starts and random plans.
    #[arg(long, default_value_t = 1, value_parser = seed, allow_negative_numbers = true)]
    seed: u64,
    /// Random starts of the exchange algorithm.
    #[arg(long, default_value_t = 10, value_parser = count, allow_negative_numbers = true)]
    starts: usize,
    /// Choose the smallest M whose optimal plan gives σ(Δl_k) ≤ X (length unit).
    #[arg(long, value_name = "X", value_parser = positive, allow_negative_numbers = true)]
    target_dl_std: Option<f64>,
    /// Choose the smallest M whose optimal plan gives σ(Δθ_k) ≤ Y (degrees).
    #[arg(long, value_name = "Y", value_parser = positive, allow_negative_numbers = true)]
    target_dtheta_std: Option<f64>,
    /// Measurement sigma for the predicted accuracy (under [noise]: the device's
    /// per-coordinate RMS σ, scaling its covariance); default: the robot file's.
    #[arg(long, value_name = "S", value_parser = positive, allow_negative_numbers = true)]
    sigma: Option<f64>,
    /// Test poses (CSV q1..qn, degrees) for --criterion test.
    #[arg(long, value_name = "FILE")]
    test_poses: Option<PathBuf>,
    /// Select the M poses from this pool (a plan CSV) instead of the whole joint box;
    /// the bound is then certified by the equivalence theorem.
    #[arg(long, value_name = "POOL.csv")]
    candidates: Option<PathBuf>,
    /// Let the design choose each pose's payload (kg) among these, with its joints (an
    /// arm with compliant joints, whose plans have a `payload` column).
    #[arg(long, value_name = "KG,...", value_delimiter = ',', num_args = 1..)]
    payloads: Option<Vec<f64>>,
    /// Skip the efficiency certificate.
    #[arg(long)]
    no_certificate: bool,
    /// Draw the plan (postures, annulus, region, end-effector points) as SVG.
    #[arg(long, value_name = "FILE")]
    svg: Option<PathBuf>,
    /// Write the plan CSV here (atomically); `-` writes it to stdout.
    #[arg(long, short, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Print one JSON document instead of the table.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let robot = robot(&a.robot)?;
    let to_stdout = a.output.as_ref().is_some_and(|p| p.as_os_str() == "-");
    if to_stdout && a.json {
        bail!(Error::Options(armcal::error::OptionsError::Conflict(
            "--output - writes the plan CSV to stdout, where --json writes its document: give --output FILE with --json"
        )));
    }
    let read_plan = |p: &PathBuf| armcal::io::read_robot_plan(p, &robot).map_err(Error::from);
    let request = PlanRequest {
        points: a.points,
        options: DesignOptions {
            method: a.method.into(),
            criterion: a.criterion.into(),
            seed: a.seed,
            starts: a.starts,
            certify: !a.no_certificate,
            ..DesignOptions::default()
        },
        target_dl_std: a.target_dl_std,
        target_dtheta_std_deg: a.target_dtheta_std,
        sigma: a.sigma,
        test_poses: a.test_poses.as_ref().map(read_plan).transpose()?,
        candidates: a.candidates.as_ref().map(read_plan).transpose()?,
        payloads: a.payloads,
    };
    let cancel = crate::common::cancel_flag();
    // Thousandths of the design's work; from worker threads, so the largest is kept.
    let pb = crate::progress::bar(1000, "design");
    let reached = std::sync::atomic::AtomicU64::new(0);
    let progress = |f: f64| {
        let t = (f * 1000.0) as u64;
        if reached.fetch_max(t, std::sync::atomic::Ordering::Relaxed) < t {
            pb.set_position(t);
        }
    };
    let store = armcal::commands::FileStore::user();
    let hooks = DesignHooks {
        cancel: Some(cancel),
        progress: Some(&progress),
        store: store.as_ref().map(|s| s as &dyn armcal::design::ReferenceStore),
    };
    let outcome = armcal::commands::plan(&robot, &request, &hooks);
    pb.finish_and_clear();
    let outcome = outcome?;
    let csv = armcal::io::robot_plan_csv(&outcome.robot, &outcome.plan);
    let mut outputs = outputs(&outcome.robot, &[a.candidates.as_ref()]);
    if let Some(p) = &a.svg {
        outputs.add(p, outcome.svg()?);
    }
    if let Some(out) = a.output.as_ref().filter(|_| !to_stdout) {
        outputs.add(out, csv.clone());
    }
    commit(outputs)?;
    if to_stdout {
        emit(&csv);
    } else if a.json {
        print_json(&outcome.to_json())?;
    } else {
        emit(&render(&outcome));
    }
    Ok(ExitCode::SUCCESS)
}

fn render(o: &PlanOutcome) -> String {
    let d: PlanDocument = o.document();
    let mut s = String::new();
    if let Some(m) = d.chosen_m {
        s.push_str(&format!("{m} poses reach the target accuracy.\n"));
    }
    s.push_str(&format!(
        "armcal plan: {}, {} poses ({} distinct), method {} (criterion {}), {} identified parameters\n",
        describe(&o.robot),
        d.m,
        d.distinct,
        d.method,
        d.criterion,
        d.p
    ));
    for f in &d.fallbacks {
        s.push_str(&format!("  closed form not used: {f}\n"));
    }
    s.push('\n');
    let mut t = Table::new(&["quantity", "value"]);
    let opt = |v: Option<f64>| v.map_or("n/a".into(), |v| sig(v, 6));
    t.row(vec![
        format!("D-efficiency (vs {})", o.efficiency_reference()),
        opt(d.d_efficiency),
    ]);
    if let Some(b) = d.certified_lower_bound {
        t.row(vec![
            "certified lower bound (vs best plan under limits and region)".into(),
            sig(b, 6),
        ]);
    } else if let (Some(b), Some(kind)) = (d.efficiency_bound, d.efficiency_bound_kind) {
        t.row(vec![format!("lower bound on the D-efficiency ({kind})"), sig(b, 6)]);
    }
    if let Some(c) = d.certificate.as_ref().filter(|c| c.best_possible < 1.0 - 1e-9) {
        t.row(vec![
            "best D-efficiency any plan can reach here (proven bound)".into(),
            sig(c.best_possible, 6),
        ]);
    }
    t.row(vec!["largest |q_j|, j ≥ 2 (deg)".into(), sig(d.max_abs_q_deg, 4)]);
    t.row(vec![
        "every pose inside the region".into(),
        if !o.robot.has_region() {
            "no region given".into()
        } else {
            d.inside_region.to_string()
        },
    ]);
    s.push_str(&t.render());
    if d.certificate.as_ref().is_some_and(|c| !c.complete) {
        s.push_str("note: the certificate stopped at its work budget (20× the design's work): the bound is proven but may be loose\n");
    }
    for l in &d.limitations {
        s.push_str(&format!("note: {l}\n"));
    }
    match &d.predicted {
        Some(p) => {
            s.push_str(&format!("\nPredicted accuracy {}:\n", noise_label(&p.noise, p.sigma)));
            s.push_str(&accuracy_table(p));
        }
        None => s.push_str("\nNo predicted accuracy: give `sigma` in the robot file or --sigma S.\n"),
    }
    if d.m <= 40 {
        s.push_str("\nPoses (deg):\n");
        let mut t = Table::new(&o.robot.plan_header());
        for q in &d.poses {
            t.row(q.iter().map(|a| format!("{a:.3}")).collect());
        }
        s.push_str(&t.render());
    }
    s
}

/// The predicted standard deviations: a planar arm's Δl, Δθ and Δq per link, every
/// other robot's identified parameters.
pub fn accuracy_table(p: &PredictedDocument) -> String {
    match (&p.dl_std, &p.dtheta_std, &p.dq_std) {
        (Some(dl), Some(dt), Some(dq)) => {
            let mut t = Table::new(&["link", "σ(Δl)", "σ(Δθ) deg", "σ(Δq) deg"]);
            for k in 0..dl.len() {
                t.row(vec![(k + 1).to_string(), sig(dl[k], 4), sig(dt[k], 4), sig(dq[k], 4)]);
            }
            let mut s = t.render();
            if let Some(b) = p.base_std {
                s.push_str(&format!("σ(x0) = {}, σ(y0) = {}\n", sig(b[0], 4), sig(b[1], 4)));
            }
            s
        }
        _ => {
            let mut t = Table::new(&["parameter", "σ (length unit, deg)"]);
            for q in &p.parameters {
                t.row(vec![q.name.clone(), sig(q.std, 4)]);
            }
            t.render()
        }
    }
}
