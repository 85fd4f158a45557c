//! `armcal simulate`: Monte Carlo spread of identified errors.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use armcal::commands::SimulateRequest;
use armcal::estimate::IterativeOptions;
use armcal::simulation::{SimulationOptions, SimulationResult};
use armcal::Error;

use crate::cmd_identify::MethodArg;
use crate::common::{count, noise_label, positive, print_json, robot};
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
    /// Noise sigma on x and y (under [noise]: the device's per-coordinate RMS σ,
    /// scaling its covariance); default: the robot file's.
    #[arg(long, value_name = "S", value_parser = positive, allow_negative_numbers = true)]
    sigma: Option<f64>,
    /// Number of trials.
    #[arg(long, default_value_t = 10_000, value_parser = count, allow_negative_numbers = true)]
    trials: usize,
    /// Seed; trial t uses stream t of this seed, whatever the thread count.
    #[arg(long, default_value_t = 2011)]
    seed: u64,
    /// Estimator.
    #[arg(long, value_enum, default_value_t = MethodArg::Exact)]
    method: MethodArg,
    /// Print one JSON document instead of the table.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<ExitCode> {
    if let Some(sr) = crate::cmd_spatial::spatial_robot(&a.robot)? {
        return crate::cmd_spatial::simulate(&sr, &a.plan, &a.errors, a.sigma, a.trials, a.seed, a.json);
    }
    let arm = robot(&a.robot)?;
    let plan = armcal::io::read_plan(&a.plan, &arm).map_err(Error::from)?;
    let truth = armcal::io::read_errors(&a.errors, &arm).map_err(Error::from)?;
    let request = SimulateRequest {
        sigma: a.sigma,
        options: SimulationOptions {
            trials: a.trials,
            seed: a.seed,
            method: a.method.into(),
            iterative: IterativeOptions::default(),
        },
    };
    let pb = crate::progress::bar(a.trials as u64, "trials");
    let cancel = crate::common::cancel_flag();
    let o = armcal::commands::simulate(&arm, &plan, &truth, &request, &|k| pb.inc(k as u64), cancel);
    pb.finish_and_clear();
    let o = o?;
    if a.json {
        print_json(&o.to_json())?;
    } else {
        print!("{}", render(&o.arm, &o.result, &noise_label(&o.arm, o.sigma)));
    }
    if o.result.not_converged > 0 {
        eprintln!(
            "armcal: warning: the iterative estimator did not converge in {} of {} trials",
            o.result.not_converged, a.trials
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn render(arm: &armcal::Arm, r: &SimulationResult, noise: &str) -> String {
    let mut s = format!(
        "armcal simulate: {} trials, {} estimator, σ = {}, seed {}\nprediction {noise}\n\n",
        r.options.trials,
        r.options.method.name(),
        sig(r.sigma, 4),
        r.options.seed
    );
    let c = &r.predicted.covariance;
    let (pl, pt, pq) = (c.dl_std(), c.dtheta_std(), c.dq_std());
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
    for k in 0..r.dl_std.len() {
        t.row(vec![
            (k + 1).to_string(),
            sig(r.dl_std[k], 4),
            sig(pl[k], 4),
            sig(r.dl_bias[k], 2),
            sig(r.dtheta_std[k].to_degrees(), 4),
            sig(pt[k].to_degrees(), 4),
            sig(r.dq_std[k].to_degrees(), 4),
            sig(pq[k].to_degrees(), 4),
            // Under a joint map a bias is the URDF readings' (s_k times model (1)'s).
            sig(arm.offset_sign(k) * r.dq_bias[k].to_degrees(), 2),
        ]);
    }
    s.push_str(&t.render());
    s.push_str(&format!(
        "\nThe relative standard error of a simulated σ is about 1/√(2N) = {:.2}%.\n",
        100.0 / (2.0 * r.options.trials as f64).sqrt()
    ));
    if r.options.method == armcal::Method::Iterative {
        s.push_str(&format!("Iterations per trial: {:.2} on average.\n", r.mean_iterations));
    }
    s
}
