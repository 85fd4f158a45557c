//! `armcal compensate`: joint commands that put the real arm on target positions.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use armcal::commands::CompensateRequest;
use armcal::compensation::{Command, CompensationOptions};
use armcal::Error;

use crate::common::{emit, print_json, robot};
use crate::table::{sig, Table};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Robot file (TOML).
    #[arg(long, value_name = "FILE")]
    robot: PathBuf,
    /// The identified errors (TOML, as written by `identify --output`).
    #[arg(long, value_name = "FILE")]
    errors: PathBuf,
    /// Targets (CSV with header x,y, or x,y,q1..qn with seed postures in degrees).
    #[arg(long, value_name = "FILE")]
    targets: PathBuf,
    /// Write the joint commands (CSV q1..qn, degrees) here, atomically; only when every
    /// target is reachable.
    #[arg(long, short, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Accept a command when the identified arm lands within this distance of the
    /// target (length unit); default 1e-9 × (Σ|z_k| + |base|), the calibrated reach.
    #[arg(long, value_name = "DIST", allow_negative_numbers = true)]
    tolerance: Option<f64>,
    /// Print one JSON document instead of the table.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<ExitCode> {
    if let Some(sr) = crate::cmd_spatial::spatial_robot(&a.robot)? {
        return crate::cmd_spatial::compensate(&sr, &a.errors, &a.targets, a.tolerance, a.output.as_ref(), a.json);
    }
    let arm = robot(&a.robot)?;
    let (errors, cov) = armcal::io::read_errors_with_covariance(&a.errors, &arm).map_err(Error::from)?;
    let (targets, seeds) = armcal::io::read_targets(&a.targets, &arm).map_err(Error::from)?;
    let request = CompensateRequest {
        targets,
        seeds,
        covariance: cov,
        options: CompensationOptions {
            tolerance: a.tolerance,
            ..CompensationOptions::default()
        },
    };
    let o = armcal::commands::compensate(&arm, &errors, &request)?;
    let cmds = &o.commands;
    let unreachable = o.unreachable();
    if let (Some(out), Some(plan)) = (&a.output, o.plan()) {
        emit(Some(out), &armcal::io::plan_to_csv(&arm, &plan))?;
    }
    if a.json {
        print_json(&o.to_json())?;
    } else {
        let mut h: Vec<String> = vec!["row".into(), "x".into(), "y".into()];
        h.extend(
            armcal::io::plan_header(arm.n())
                .into_iter()
                .map(|s| format!("{s} (deg)")),
        );
        h.push("residual".into());
        h.push("predicted σ".into());
        let mut t = Table::new(&h);
        for (i, c) in cmds.iter().enumerate() {
            let target = c.target();
            let mut r = vec![(i + 1).to_string(), sig(target[0], 6), sig(target[1], 6)];
            match c {
                Command::Reached {
                    q,
                    residual,
                    predicted_std,
                    ..
                } => {
                    r.extend(o.file_pose(q).iter().map(|v| format!("{:.5}", v.to_degrees())));
                    r.push(sig(*residual, 2));
                    r.push(predicted_std.map_or("n/a".into(), |v| sig(v, 3)));
                }
                Command::Unreachable { .. } => {
                    r.extend((0..arm.n() + 2).map(|_| "—".to_string()));
                }
            }
            t.row(r);
        }
        print!("{}", t.render());
        if request.covariance.is_none() {
            println!("(no covariance in the errors file: predicted accuracy not available; write it with `identify --output`)");
        }
    }
    for row in o.unreachable_rows() {
        eprintln!("armcal: {}: {row}", a.targets.display());
    }
    if unreachable > 0 {
        if a.output.is_some() {
            eprintln!(
                "armcal: {unreachable} of {} targets unreachable: no commands file written",
                cmds.len()
            );
        }
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}
