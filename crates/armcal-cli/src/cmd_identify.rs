//! `armcal identify`: calibrate from measurements.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use armcal::commands::IdentifyRequest;
use armcal::estimate::robust::RobustLoss;
use armcal::estimate::Method;
use armcal::{Error, Identification};

use crate::common::{print_json, robot, Outputs};
use crate::table::{sig, Table};

/// Estimator choice on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug, Default)]
pub enum MethodArg {
    /// Complex linear least squares: exact, no iteration (docs/theory.md §2).
    #[default]
    Exact,
    /// The paper's Gauss–Newton iteration (Steps 1–5).
    Iterative,
}

impl From<MethodArg> for Method {
    fn from(m: MethodArg) -> Method {
        match m {
            MethodArg::Exact => Method::Exact,
            MethodArg::Iterative => Method::Iterative,
        }
    }
}

/// Robust loss on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum RobustArg {
    /// Huber weights, k = 1.345.
    Huber,
    /// Tukey's biweight, c = 4.685 (started from Huber).
    Tukey,
}

/// A length unit.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum UnitArg {
    /// Millimetres.
    Mm,
    /// Metres.
    M,
}

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Robot file (TOML).
    #[arg(long, value_name = "FILE")]
    robot: PathBuf,
    /// Measurements (CSV with header q1..qn,x,y; degrees and length unit).
    #[arg(long, value_name = "FILE")]
    data: PathBuf,
    /// Estimator.
    #[arg(long, value_enum, default_value_t = MethodArg::Exact)]
    method: MethodArg,
    /// Write the identified errors as a TOML errors file (atomically).
    #[arg(long, short, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Robust identification (IRLS with a median-based scale): down-weights outlier poses.
    #[arg(long, value_enum, value_name = "LOSS", num_args = 0..=1, default_missing_value = "huber")]
    robust: Option<RobustArg>,
    /// Held-out measurements (CSV q1..qn,x,y): report nominal against calibrated errors.
    #[arg(long, value_name = "FILE")]
    validate: Option<PathBuf>,
    /// Write a self-contained HTML calibration report (atomically).
    #[arg(long, value_name = "FILE")]
    report: Option<PathBuf>,
    /// Write the calibrated robot as URDF (atomically): the nominal URDF with every
    /// identified error applied to the joint origins.
    #[arg(long, value_name = "FILE")]
    urdf_out: Option<PathBuf>,
    /// The length unit of a planar robot file, for --urdf-out (URDF is in metres); a
    /// robot file with `urdf` has its own `unit`.
    #[arg(long, value_enum, default_value_t = UnitArg::Mm)]
    urdf_unit: UnitArg,
    /// Print one JSON document instead of the table.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<ExitCode> {
    if let Some(sr) = crate::cmd_spatial::spatial_robot(&a.robot)? {
        return crate::cmd_spatial::identify(
            &sr,
            &crate::cmd_spatial::IdentifyFlags {
                data: &a.data,
                validate: a.validate.as_deref(),
                output: a.output.as_ref(),
                urdf_out: a.urdf_out.as_ref(),
                report: a.report.as_ref(),
                robust: a.robust.map(|l| match l {
                    RobustArg::Huber => RobustLoss::Huber,
                    RobustArg::Tukey => RobustLoss::Tukey,
                }),
                json: a.json,
            },
        );
    }
    let arm = robot(&a.robot)?;
    let data = armcal::io::read_measurements(&a.data, &arm).map_err(Error::from)?;
    let validate = match &a.validate {
        Some(v) => Some(armcal::io::read_measurements(v, &arm).map_err(Error::from)?),
        None => None,
    };
    let request = IdentifyRequest {
        method: a.method.into(),
        robust: a.robust.map(|l| match l {
            RobustArg::Huber => RobustLoss::Huber,
            RobustArg::Tukey => RobustLoss::Tukey,
        }),
        validate,
        ..IdentifyRequest::default()
    };
    let o = armcal::commands::identify(&arm, &data, &request)?;
    let res = &o.result;
    // Every file is written last, together, once the whole result is known.
    let mut outputs = Outputs::default();
    if let Some(path) = &a.report {
        let name = a.data.display().to_string();
        let rep = armcal::render::report::CalibrationReport {
            arm: &arm,
            data: &data,
            result: res,
            data_name: &name,
            sigma: arm.sigma(),
        };
        outputs.add(path, armcal::render::report::calibration_html(&rep)?);
    }
    if let Some(out) = &a.output {
        let toml = o.errors_toml(Some(&a.data.display().to_string()));
        outputs.add(out, toml);
    }
    if let Some(out) = &a.urdf_out {
        let per_metre = match a.urdf_unit {
            UnitArg::Mm => 1000.0,
            UnitArg::M => 1.0,
        };
        let urdf = armcal::io::urdf_out::planar_robot_urdf_text(&a.robot, &arm, &res.errors, per_metre)
            .map_err(Error::from)?;
        outputs.add(out, urdf);
    }
    outputs.commit()?;
    if a.json {
        print_json(&o.to_json())?;
    } else {
        print!("{}", render(&arm, res));
        if let Some(r) = &o.robust {
            println!(
                "\nRobust IRLS: scale {} after {} iterations; {} poses down-weighted:",
                sig(r.scale, 4),
                r.iterations,
                r.downweighted.len()
            );
            for (i, d, w) in &r.downweighted {
                println!("  pose {:>4}: residual {}  weight {:.3}", i + 1, sig(*d, 4), w);
            }
        }
        if let Some(val) = &o.validation {
            println!(
                "\nValidation on {} held-out poses (position error, length unit):",
                val.m
            );
            let mut t = Table::new(&["model", "RMS", "max", "95th percentile"]);
            for (name, s) in [("nominal", &val.nominal), ("calibrated", &val.calibrated)] {
                t.row(vec![name.into(), sig(s.rms, 4), sig(s.max, 4), sig(s.p95, 4)]);
            }
            print!("{}", t.render());
            println!("improvement: {:.1}% lower RMS error", val.improvement_percent);
        }
    }
    for w in &o.warnings {
        eprintln!("armcal: warning: {w}");
    }
    Ok(ExitCode::SUCCESS)
}

fn render(arm: &armcal::Arm, r: &Identification) -> String {
    let mut s = String::new();
    s.push_str(&format!(
        "armcal identify: {}, planar, {} links, {} poses, {} estimator{}\n\n",
        arm.name().unwrap_or("robot"),
        r.n,
        r.m,
        r.method.name(),
        r.report.as_ref().map_or(String::new(), |rep| format!(" ({rep})"))
    ));
    let mut t = Table::new(&["parameter", "estimate", "std error", "95% interval"]);
    for row in armcal::estimate::diagnostics::parameter_rows(arm, r) {
        let [est, se, ci] = row.cells("n/a");
        t.row(vec![row.label, est, se, ci]);
    }
    s.push_str(&t.render());
    s.push('\n');
    s.push_str(&format!(
        "σ̂ = {}   RMS residual = {}   max residual = {}   cond(G) = {}\n",
        r.sigma_hat.map_or("n/a (no redundancy: 2m = p)".into(), |v| sig(v, 4)),
        sig(r.rms_residual, 4),
        sig(r.max_residual, 4),
        sig(r.condition_number, 3)
    ));
    s.push_str("Δθ_k = Δq_1 + … + Δq_k is the link orientation offset; Δq_k are the joint zero offsets.\n");
    s
}
