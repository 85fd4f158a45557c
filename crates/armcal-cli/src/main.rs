//! `armcal`: the command-line interface of the armcal library.
//!
//! A thin layer, after ripgrep: clap parses raw arguments, each command resolves them
//! into library inputs (files read, units converted), calls the library, and prints.
//! Library errors are typed; only here do they become messages and exit codes
//! (0 success, 1 unusable result, 2 bad usage or input).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod cmd_compensate;
mod cmd_evaluate;
mod cmd_identify;
mod cmd_plan;
mod cmd_reproduce;
mod cmd_simulate;
mod cmd_synth;
mod common;
mod progress;
mod table;

/// Design calibration experiments for robot arms (planar n-link arms, serial arms from
/// URDF), and calibrate them.
#[derive(Parser, Debug)]
#[command(name = "armcal", version, about, long_about = None, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Design a calibration plan of M poses within the joint limits and the region.
    Plan(cmd_plan::Args),
    /// Score a plan: information matrix, criteria, predicted accuracy, identifiability.
    Evaluate(cmd_evaluate::Args),
    /// Simulate measurements of a plan on an arm with given true errors.
    Synth(cmd_synth::Args),
    /// Calibrate: identify the geometric errors from measurements.
    Identify(cmd_identify::Args),
    /// Monte Carlo: the spread of identified errors over N noisy repetitions.
    Simulate(cmd_simulate::Args),
    /// The paper's study: Tables II and III, Figures 1 and 2, and its errata.
    Reproduce(cmd_reproduce::Args),
    /// Joint commands that put the real (identified) arm on target positions.
    Compensate(cmd_compensate::Args),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Plan(a) => cmd_plan::run(a),
        Command::Evaluate(a) => cmd_evaluate::run(a),
        Command::Synth(a) => cmd_synth::run(a),
        Command::Identify(a) => cmd_identify::run(a),
        Command::Simulate(a) => cmd_simulate::run(a),
        Command::Reproduce(a) => cmd_reproduce::run(a),
        Command::Compensate(a) => cmd_compensate::run(a),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("armcal: error: {}", common::message(&e));
            ExitCode::from(common::exit_code(&e))
        }
    }
}
