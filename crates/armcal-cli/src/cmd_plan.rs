//! `armcal plan`: design a calibration plan.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Result};
use armcal::commands::{PlanOutcome, PlanRequest};
use armcal::design::{DesignHooks, DesignOptions, PlanMethod};
use armcal::information::criteria::Criterion;
use armcal::Error;

use crate::common::{count, emit, noise_label, positive, print_json, robot, Outputs};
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
    #[arg(long, default_value_t = 1)]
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
    /// Spatial robots: select the M poses from this pool (a plan CSV) instead of the
    /// whole joint box; the bound is then certified by the equivalence theorem.
    #[arg(long, value_name = "POOL.csv")]
    candidates: Option<PathBuf>,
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
    if let Some(sr) = crate::cmd_spatial::spatial_robot(&a.robot)? {
        use crate::cmd_spatial::refuse;
        refuse(
            a.test_poses.is_some() != matches!(a.criterion, CriterionArg::Test),
            "--criterion test and --test-poses FILE go together",
        )?;
        refuse(
            !matches!(a.criterion, CriterionArg::D | CriterionArg::A | CriterionArg::Test)
                || (a.candidates.is_some() && !matches!(a.criterion, CriterionArg::D)),
            "spatial robots take --criterion d, a or test (d with --candidates)",
        )?;
        refuse(
            !matches!(a.method, MethodArg::Auto | MethodArg::Optimize | MethodArg::Random),
            "spatial robots take --method auto, optimize or random (closed forms are planar)",
        )?;
        if a.points.is_none() && a.target_dl_std.is_none() && a.target_dtheta_std.is_none() {
            bail!(Error::Options(armcal::error::OptionsError::Conflict(
                "give --points M, or --target-dl-std / --target-dtheta-std"
            )));
        }
        return crate::cmd_spatial::plan(
            &sr,
            &crate::cmd_spatial::PlanFlags {
                m: a.points,
                target: armcal::commands::spatial::SpatialTarget {
                    length_std: a.target_dl_std,
                    angle_std_deg: a.target_dtheta_std,
                    sigma: a.sigma,
                },
                random: matches!(a.method, MethodArg::Random),
                criterion: a.criterion.into(),
                seed: a.seed,
                starts: a.starts,
                candidates: a.candidates.as_deref(),
                test_poses: a.test_poses.as_deref(),
                certificate: !a.no_certificate,
                output: a.output.as_ref(),
                svg: a.svg.as_ref(),
                json: a.json,
            },
        );
    }
    crate::cmd_spatial::refuse(
        a.candidates.is_some(),
        "--candidates is for spatial robots (a robot file with `urdf`)",
    )?;
    let arm = robot(&a.robot)?;
    let to_stdout = a.output.as_ref().is_some_and(|p| p.as_os_str() == "-");
    if to_stdout && a.json {
        bail!(Error::Options(armcal::error::OptionsError::Conflict(
            "--output - writes the plan CSV to stdout, where --json writes its document: give --output FILE with --json"
        )));
    }
    let test_poses = match &a.test_poses {
        Some(tp) => Some(armcal::io::read_plan(tp, &arm).map_err(Error::from)?),
        None => None,
    };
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
        test_poses,
    };
    let cancel = crate::common::cancel_flag();
    let pb = crate::progress::bar(1000, "certificate");
    let progress = |f: f64| pb.set_position((f * 1000.0) as u64);
    let hooks = DesignHooks {
        cancel: Some(cancel),
        progress: Some(&progress),
    };
    let outcome = armcal::commands::plan(&arm, &request, &hooks);
    pb.finish_and_clear();
    let outcome = outcome?;
    let d = &outcome.designed;
    let csv = armcal::io::plan_to_csv(&outcome.arm, &d.plan);
    let mut outputs = Outputs::default();
    if let Some(p) = &a.svg {
        outputs.add(p, outcome.svg()?);
    }
    if let Some(out) = a.output.as_ref().filter(|_| !to_stdout) {
        outputs.add(out, csv.clone());
    }
    outputs.commit()?;
    if to_stdout {
        emit(None, &csv)?;
    } else if a.json {
        print_json(&outcome.to_json())?;
    } else {
        print!("{}", render(&outcome));
    }
    Ok(ExitCode::SUCCESS)
}

fn render(o: &PlanOutcome) -> String {
    let (arm, d, sigma, chosen_m) = (&o.arm, &o.designed, o.sigma, o.chosen_m);
    let mut s = String::new();
    if let Some(m) = chosen_m {
        s.push_str(&format!("{m} poses reach the target accuracy.\n"));
    }
    s.push_str(&format!(
        "armcal plan: {}, planar, {} links, {} poses, method {} (criterion {})\n",
        arm.name().unwrap_or("robot"),
        arm.n(),
        d.plan.m(),
        d.method.name(),
        d.criterion.name()
    ));
    for f in &d.fallbacks {
        s.push_str(&format!("  closed form not used: {f}\n"));
    }
    s.push('\n');
    let mut t = Table::new(&["quantity", "value"]);
    t.row(vec!["D-efficiency (vs Hadamard bound)".into(), sig(d.d_efficiency, 6)]);
    if let Some(c) = &d.certificate {
        t.row(vec![
            "certified lower bound (vs best plan under limits and region)".into(),
            sig(c.lower_bound, 6),
        ]);
        if c.best_possible < 1.0 - 1e-9 {
            t.row(vec![
                "best D-efficiency any plan can reach here (proven bound)".into(),
                sig(c.best_possible, 6),
            ]);
        }
    }
    t.row(vec![
        "largest |q_j|, j ≥ 2 (deg)".into(),
        sig(d.plan.to_file(arm).max_relative_angle().to_degrees(), 4),
    ]);
    t.row(vec![
        "every pose inside the region".into(),
        if arm.region().is_some() {
            d.inside_region.to_string()
        } else {
            "no region given".into()
        },
    ]);
    s.push_str(&t.render());
    if d.certificate.as_ref().is_some_and(|c| !c.complete) {
        s.push_str("note: the certificate stopped at its work budget (20× the design's work): the bound is proven but may be loose\n");
    }
    for l in o.limitations() {
        s.push_str(&format!("note: {l}\n"));
    }
    match sigma {
        Some(sg) => {
            if let Some(acc) = o.accuracy() {
                s.push_str(&format!("\nPredicted accuracy {}:\n", noise_label(arm, sg)));
                s.push_str(&crate::table::accuracy_table(&acc.covariance));
            }
        }
        None => s.push_str("\nNo predicted accuracy: give `sigma` in the robot file or --sigma S.\n"),
    }
    if d.plan.m() <= 40 {
        s.push_str("\nPoses (deg):\n");
        let mut t = Table::new(&armcal::io::plan_header(arm.n()));
        for q in d.plan.to_file(arm).poses() {
            t.row(q.iter().map(|a| format!("{:.3}", a.to_degrees())).collect());
        }
        s.push_str(&t.render());
    }
    s
}
