//! `armcal synth`: a virtual robot that measures a plan.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use armcal::Error;

use crate::common::{emit, robot, sigma};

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
    /// Noise sigma on x and y (length unit; 0 for noise-free); default: the robot file's.
    #[arg(long, value_name = "S")]
    sigma: Option<f64>,
    /// Seed of the noise.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write the measurements CSV here (atomically) instead of stdout.
    #[arg(long, short, value_name = "FILE")]
    output: Option<PathBuf>,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let arm = robot(&a.robot)?;
    let plan = armcal::io::read_plan(&a.plan, &arm).map_err(Error::from)?;
    let errors = armcal::io::read_errors(&a.errors, &arm).map_err(Error::from)?;
    let data = match (arm.noise(), a.sigma) {
        // The robot file's [noise] model (anisotropic device, encoder noise on the readings).
        (Some(nm), None) => armcal::gls::synthesize_noise(&arm, &plan, &errors, nm, a.seed)?,
        _ => {
            let s = sigma(a.sigma, &arm, true)?;
            armcal::simulation::synthesize(&arm, &plan, &errors, s, a.seed)?
        }
    };
    emit(a.output.as_ref(), &armcal::io::measurements_to_csv(&data))?;
    Ok(ExitCode::SUCCESS)
}
