//! `armcal simulate`: Monte Carlo spread of identified errors.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use armcal::commands::{SimulateDocument, SimulateRequest};
use armcal::estimate::{IterativeOptions, Method};
use armcal::Error;

use crate::cmd_identify::MethodArg;
use crate::common::{count, describe, emit, noise_label, positive, print_json, robot, seed};
use crate::table::{sig, Table};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Robot file (TOML).
    #[arg(long, value_name = "FILE")]
    robot: PathBuf,
    /// Plan (CSV with header q1..qn, degrees).
    #[arg(long, value_name = "FILE")]
    plan: PathBuf,
    /// The true geometric errors (TOML errors file).
    #[arg(long, value_name = "FILE")]
    errors: PathBuf,
    /// Noise sigma on each measured coordinate (under [noise]: the device's
    /// per-coordinate RMS σ, scaling its covariance); default: the robot file's.
    #[arg(long, value_name = "S", value_parser = positive, allow_negative_numbers = true)]
    sigma: Option<f64>,
    /// Number of trials (at most 10⁸).
    #[arg(long, default_value_t = 10_000, value_parser = count, allow_negative_numbers = true)]
    trials: usize,
    /// Seed; trial t uses stream t of this seed, whatever the thread count.
    #[arg(long, default_value_t = 2011, value_parser = seed, allow_negative_numbers = true)]
    seed: u64,
    /// Estimator; default: exact for a planar arm, iterative for every other robot.
    #[arg(long, value_enum)]
    method: Option<MethodArg>,
    /// Print one JSON document instead of the table.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let robot = robot(&a.robot)?;
    let plan = armcal::io::read_robot_plan(&a.plan, &robot).map_err(Error::from)?;
    let truth = armcal::io::read_errors_file(&a.errors, &robot).map_err(Error::from)?;
    let request = SimulateRequest {
        sigma: a.sigma,
        trials: a.trials,
        seed: a.seed,
        method: a.method.map(Method::from),
        iterative: IterativeOptions::default(),
    };
    request.validate(&robot)?;
    let pb = crate::progress::bar(a.trials as u64, "trials");
    let cancel = crate::common::cancel_flag();
    let o = armcal::commands::simulate(&robot, &plan, &truth, &request, &|k| pb.inc(k as u64), cancel);
    pb.finish_and_clear();
    let o = o?;
    let d = o.document();
    if a.json {
        print_json(&armcal::commands::to_value(&d))?;
    } else {
        emit(&render(&describe(&o.robot), &d));
    }
    if d.not_converged > 0 {
        eprintln!(
            "armcal: warning: the estimator did not converge in {} of {} trials",
            d.not_converged, d.trials
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn render(robot: &str, d: &SimulateDocument) -> String {
    let mut s = format!(
        "armcal simulate: {robot}, {} poses, {} trials, {} estimator, σ = {}, seed {}\nprediction {}\n\n",
        d.m,
        d.trials,
        d.method,
        sig(d.sigma, 4),
        d.seed,
        noise_label(&d.noise, d.sigma)
    );
    let p = &d.predicted;
    match (&d.dl_std, &d.dtheta_std, &d.dq_std, &d.dl_bias, &d.dq_bias) {
        (Some(dl), Some(dt), Some(dq), Some(bl), Some(bq)) => {
            let (pl, pt, pq) = (
                p.dl_std.clone().unwrap_or_default(),
                p.dtheta_std.clone().unwrap_or_default(),
                p.dq_std.clone().unwrap_or_default(),
            );
            let mut t = Table::new(&[
                "link",
                "σ(Δl) sim",
                "σ(Δl) pred",
                "bias Δl",
                "σ(Δθ)° sim",
                "σ(Δθ)° pred",
                "σ(Δq)° sim",
                "σ(Δq)° pred",
                "bias Δq°",
            ]);
            for k in 0..dl.len() {
                t.row(vec![
                    (k + 1).to_string(),
                    sig(dl[k], 4),
                    sig(pl[k], 4),
                    sig(bl[k], 2),
                    sig(dt[k], 4),
                    sig(pt[k], 4),
                    sig(dq[k], 4),
                    sig(pq[k], 4),
                    sig(bq[k], 2),
                ]);
            }
            s.push_str(&t.render());
        }
        _ => {
            let mut t = Table::new(&["parameter", "bias", "MC std", "predicted std", "ratio"]);
            for q in &d.parameters {
                t.row(vec![
                    q.name.clone(),
                    sig(q.bias, 3),
                    sig(q.std, 4),
                    sig(q.predicted_std, 4),
                    sig(q.std / q.predicted_std, 4),
                ]);
            }
            s.push_str(&t.render());
        }
    }
    s.push_str(&format!(
        "\nThe relative standard error of a simulated σ is about 1/√(2N) = {:.2}%.\n",
        100.0 / (2.0 * d.trials as f64).sqrt()
    ));
    if let (Some(it), "iterative") = (d.mean_iterations, d.method) {
        s.push_str(&format!("Iterations per trial: {it:.2} on average.\n"));
    }
    s
}
