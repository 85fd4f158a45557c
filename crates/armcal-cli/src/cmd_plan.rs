//! `armcal plan`: design a calibration plan.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Result};
use armcal::criteria::Criterion;
use armcal::design::{design_with, poses_for_target_with, DesignHooks, DesignOptions, DesignedPlan, PlanMethod};
use armcal::information::Information;
use armcal::{Arm, Error};
use serde_json::json;

use crate::common::{count, deg, emit, noise_label, num, positive, print_json, robot, Outputs};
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
    let arm = robot(&a.robot)?;
    let to_stdout = a.output.as_ref().is_some_and(|p| p.as_os_str() == "-");
    if to_stdout && a.json {
        bail!(Error::Options(armcal::error::OptionsError::Conflict(
            "--output - writes the plan CSV to stdout, where --json writes its document: give --output FILE with --json"
        )));
    }
    let opts = DesignOptions {
        method: a.method.into(),
        criterion: a.criterion.into(),
        seed: a.seed,
        starts: a.starts,
        certify: !a.no_certificate,
        ..DesignOptions::default()
    };
    opts.validate().map_err(Error::from)?;
    // The prediction needs a sigma; the design does not (every criterion is scale-free).
    let (arm, sigma) = match a.sigma.or(arm.effective_sigma()) {
        Some(_) => {
            let (arm, s) = crate::common::resolve_sigma(a.sigma, &arm, false)?;
            (arm, Some(s))
        }
        None => (arm, None),
    };
    let cancel = crate::common::cancel_flag();
    let pb = crate::progress::bar(1000, "certificate");
    let progress = |f: f64| pb.set_position((f * 1000.0) as u64);
    let hooks = DesignHooks {
        cancel: Some(cancel),
        progress: Some(&progress),
    };
    let targeted = a.target_dl_std.is_some() || a.target_dtheta_std.is_some();
    let (d, chosen_m) = if targeted {
        let Some(s) = sigma else {
            return Err(Error::Data(armcal::error::DataError::NoSigma).into());
        };
        let (m, d) = poses_for_target_with(
            &arm,
            s,
            a.target_dl_std,
            a.target_dtheta_std.map(f64::to_radians),
            &opts,
            &hooks,
        )?;
        (d, Some(m))
    } else {
        let Some(m) = a.points else {
            bail!(Error::Options(armcal::error::OptionsError::Conflict(
                "give --points M, or a target with --target-dl-std / --target-dtheta-std"
            )));
        };
        if opts.criterion == Criterion::Test {
            let Some(tp) = &a.test_poses else {
                bail!(Error::Options(armcal::error::OptionsError::Conflict(
                    "--criterion test needs --test-poses FILE"
                )));
            };
            let test = armcal::io::read_plan(tp, &arm).map_err(Error::from)?;
            (armcal::design::design_for_test_poses(&arm, m, &opts, &test)?, None)
        } else {
            (design_with(&arm, m, &opts, &hooks)?, None)
        }
    };
    pb.finish_and_clear();
    let info = Information::new(&arm, &d.plan);
    let id = info.identifiability();
    if !id.identifiable() {
        // An unusable plan: the verdict, and no file of any kind.
        eprintln!("armcal: the plan is not identifiable: {id}");
        return Ok(ExitCode::from(1));
    }
    let csv = armcal::io::plan_to_csv(&d.plan);
    let mut outputs = Outputs::default();
    if let Some(p) = &a.svg {
        let title = format!(
            "{}: {} poses, {} plan, D-efficiency {:.4}",
            arm.name().unwrap_or("robot"),
            d.plan.m(),
            d.method.name(),
            d.d_efficiency
        );
        outputs.add(p, armcal::plot::plan_svg(&arm, &d.plan, &title)?);
    }
    if let Some(out) = a.output.as_ref().filter(|_| !to_stdout) {
        outputs.add(out, csv.clone());
    }
    outputs.commit()?;
    if to_stdout {
        emit(None, &csv)?;
    } else if a.json {
        print_json(&to_json(&arm, &d, sigma))?;
    } else {
        print!("{}", render(&arm, &d, sigma, chosen_m));
    }
    Ok(ExitCode::SUCCESS)
}

/// Why efficiency 1 is out of reach: narrow joint ranges, and what the certificate
/// proves the limits and the region cost against the Hadamard bound.
fn limitations(d: &DesignedPlan) -> Vec<String> {
    let mut v: Vec<String> = d.limitations.iter().map(|l| l.to_string()).collect();
    if let Some(c) = d.certificate.as_ref().filter(|c| c.best_possible < 1.0 - 1e-9) {
        v.push(format!(
            "under the joint limits and the region no plan can exceed D-efficiency {} against the Hadamard bound (proven by the certificate)",
            sig(c.best_possible, 4)
        ));
    }
    v
}

fn to_json(arm: &Arm, d: &DesignedPlan, sigma: Option<f64>) -> serde_json::Value {
    let info = Information::new(arm, &d.plan);
    let cov = sigma.and_then(|s| {
        armcal::Accuracy::predict(arm, &d.plan, &info, s)
            .ok()
            .map(|a| a.covariance)
    });
    let cert = d.certificate.as_ref();
    json!({
        "n": arm.n(),
        "m": d.plan.m(),
        "method": d.method.name(),
        "criterion": d.criterion.name(),
        "d_efficiency": num(d.d_efficiency),
        "certified_lower_bound": cert.map(|c| num(c.lower_bound)),
        "poses": d.plan.poses().map(deg).collect::<Vec<_>>(),
        "max_abs_q_deg": d.plan.max_relative_angle().to_degrees(),
        "inside_region": d.inside_region,
        "efficiency_one_possible": d.limitations.is_empty() && cert.is_none_or(|c| c.best_possible >= 1.0 - 1e-9),
        "limitations": limitations(d),
        "fallbacks": d.fallbacks.iter().map(|f| f.to_string()).collect::<Vec<_>>(),
        "certificate": cert.map(|c| json!({
            "lower_bound": num(c.lower_bound),
            "max_variance_bound": num(c.max_variance_bound),
            "approximate_efficiency": num(c.approximate_efficiency),
            "support": c.support,
            "cells": c.cells,
            "complete": c.complete,
            "best_possible": num(c.best_possible),
        })),
        "predicted": cov.map(|c| json!({
            "sigma": sigma,
            "dl_std": c.dl_std(),
            "dtheta_std": deg(&c.dtheta_std()),
            "dq_std": deg(&c.dq_std()),
            "base_std": c.base_std(),
            "noise": sigma.map(|s| crate::common::noise_json(arm, s)),
        })),
    })
}

fn render(arm: &Arm, d: &DesignedPlan, sigma: Option<f64>, chosen_m: Option<usize>) -> String {
    let mut s = String::new();
    if let Some(m) = chosen_m {
        s.push_str(&format!("{m} poses reach the target accuracy.\n"));
    }
    s.push_str(&format!(
        "armcal plan: {}, {} links, {} poses, method {} (criterion {})\n",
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
        sig(d.plan.max_relative_angle().to_degrees(), 4),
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
    for l in limitations(d) {
        s.push_str(&format!("note: {l}\n"));
    }
    let info = Information::new(arm, &d.plan);
    match sigma {
        Some(sg) => {
            if let Ok(acc) = armcal::Accuracy::predict(arm, &d.plan, &info, sg) {
                s.push_str(&format!("\nPredicted accuracy {}:\n", noise_label(arm, sg)));
                s.push_str(&crate::table::accuracy_table(&acc.covariance));
            }
        }
        None => s.push_str("\nNo predicted accuracy: give `sigma` in the robot file or --sigma S.\n"),
    }
    if d.plan.m() <= 40 {
        s.push_str("\nPoses (deg):\n");
        let mut t = Table::new(&armcal::io::header(arm.n(), false));
        for q in d.plan.poses() {
            t.row(q.iter().map(|a| format!("{:.3}", a.to_degrees())).collect());
        }
        s.push_str(&t.render());
    }
    s
}
