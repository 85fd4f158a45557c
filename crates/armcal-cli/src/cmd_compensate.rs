//! `armcal compensate`: joint commands that put the real arm on target positions.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use armcal::commands::CompensateRequest;
use armcal::Error;

use crate::common::{commit, emit, outputs, print_json, robot, LayoutArgs};
use crate::table::{sig, Table};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Robot file (TOML).
    #[arg(long, value_name = "FILE")]
    robot: PathBuf,
    /// The identified errors (TOML, as written by `identify --output`).
    #[arg(long, value_name = "FILE")]
    errors: PathBuf,
    /// Targets (CSV: x,y for a planar arm, x,y,z or x,y,z,roll,pitch,yaw for a
    /// spatial one, optionally followed by seed postures q1..qn in degrees).
    #[arg(long, value_name = "FILE")]
    targets: PathBuf,
    /// How --targets is written.
    #[command(flatten)]
    layout: LayoutArgs,
    /// Write the joint commands (CSV q1..qn, degrees) here, atomically; only when every
    /// target is reachable.
    #[arg(long, short, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Accept a command when the calibrated arm lands within this distance of the
    /// target (length unit); default: 1e-9 × the calibrated reach (planar arms), ε^{3/4}
    /// × the arm's length scale (others).
    #[arg(long, value_name = "DIST", allow_negative_numbers = true)]
    tolerance: Option<f64>,
    /// Print one JSON document instead of the table.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let robot = robot(&a.robot)?;
    let errors = armcal::io::read_errors_file(&a.errors, &robot).map_err(Error::from)?;
    let targets =
        armcal::io::read_robot_targets_as(&a.targets, &robot, &a.layout.layout(&robot)).map_err(Error::from)?;
    let request = CompensateRequest {
        targets,
        tolerance: a.tolerance,
    };
    let o = armcal::commands::compensate(&robot, &errors, &request)?;
    let d = o.document();
    let unreachable = d.unreachable;
    if let (Some(out), Some(csv)) = (a.output.as_ref().filter(|p| p.as_os_str() != "-"), o.csv()) {
        let mut outputs = outputs(&robot, &[Some(&a.errors), Some(&a.targets)]);
        outputs.add(out, csv);
        commit(outputs)?;
    }
    if a.json {
        print_json(&armcal::commands::to_value(&d))?;
    } else {
        let mut h: Vec<String> = vec!["row".into()];
        h.extend(robot.target_header());
        h.extend(robot.plan_header().into_iter().map(|s| format!("{s} (deg)")));
        h.push("residual".into());
        h.push("predicted σ".into());
        let mut t = Table::new(&h);
        for c in &d.commands {
            let mut r = vec![c.row.to_string()];
            r.extend(c.target.iter().map(|v| sig(*v, 6)));
            match &c.q {
                Some(q) => {
                    r.extend(q.iter().map(|v| format!("{v:.5}")));
                    r.push(c.residual.map_or("n/a".into(), |v| sig(v, 2)));
                    r.push(c.predicted_std.map_or("n/a".into(), |v| sig(v, 3)));
                }
                None => r.extend((0..robot.n() + 2).map(|_| "—".to_string())),
            }
            t.row(r);
        }
        emit(&t.render());
        if errors.covariance.is_none() {
            emit("(no covariance in the errors file: predicted accuracy not available; write it with `identify --output`)\n");
        }
    }
    for row in o.unreachable_rows() {
        eprintln!("armcal: {}: {row}", a.targets.display());
    }
    if unreachable > 0 {
        if a.output.is_some() {
            eprintln!(
                "armcal: {unreachable} of {} targets unreachable: no commands file written",
                d.targets
            );
        }
        return Ok(ExitCode::from(1));
    }
    Ok(ExitCode::SUCCESS)
}
