//! `armcal synth`: a virtual robot that measures a plan.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use armcal::Error;

use crate::common::{commit, emit, non_negative, outputs, print_json, robot, seed};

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
    /// Noise sigma on each measured coordinate (length unit; 0 for noise-free; under
    /// [noise]: the device's per-coordinate RMS σ, scaling its covariance); default:
    /// the robot file's.
    #[arg(long, value_name = "S", value_parser = non_negative, allow_negative_numbers = true)]
    sigma: Option<f64>,
    /// Seed of the noise.
    #[arg(long, default_value_t = 1, value_parser = seed, allow_negative_numbers = true)]
    seed: u64,
    /// Write the measurements CSV here (atomically) instead of stdout.
    #[arg(long, short, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Print one JSON document (the measurements, the sigma and the noise model)
    /// instead of the CSV.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let robot = robot(&a.robot)?;
    let plan = armcal::io::read_robot_measurable_plan(&a.plan, &robot).map_err(Error::from)?;
    let errors = armcal::io::read_errors_file(&a.errors, &robot).map_err(Error::from)?;
    let request = armcal::commands::SynthRequest {
        sigma: a.sigma,
        seed: a.seed,
    };
    let o = armcal::commands::synth(&robot, &plan, &errors, &request)?;
    let csv = o.csv();
    let output = a.output.as_ref().filter(|p| p.as_os_str() != "-");
    if let Some(out) = output {
        let mut outputs = outputs(&robot, &[Some(&a.plan), Some(&a.errors)]);
        outputs.add(out, csv.clone());
        commit(outputs)?;
    }
    if a.json {
        print_json(&o.to_json())?;
    } else if output.is_none() {
        emit(&csv);
    }
    Ok(ExitCode::SUCCESS)
}
