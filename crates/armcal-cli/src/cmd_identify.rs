//! `armcal identify`: calibrate from measurements.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use armcal::commands::{IdentifyDocument, IdentifyOutcome, IdentifyRequest};
use armcal::estimate::robust::RobustLoss;
use armcal::estimate::Method;
use armcal::model::robot::LengthUnit;
use armcal::Error;

use crate::common::{commit, describe, emit, outputs, print_json, robot, LayoutArgs};
use crate::table::{sig, Table};

/// Estimator choice on the command line.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
pub enum MethodArg {
    /// Complex linear least squares: exact, no iteration (docs/theory.md §2); a planar
    /// arm's, and its default.
    Exact,
    /// Gauss–Newton (the paper's Steps 1–5); the default of every other robot.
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

impl From<RobustArg> for RobustLoss {
    fn from(r: RobustArg) -> RobustLoss {
        match r {
            RobustArg::Huber => RobustLoss::Huber,
            RobustArg::Tukey => RobustLoss::Tukey,
        }
    }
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
    /// Measurements (CSV: q1..qn then the observed columns, x,y for a planar arm,
    /// x1,y1,z1,… per marker or x,y,z,roll,pitch,yaw for a spatial one; degrees and the
    /// length unit).
    #[arg(long, value_name = "FILE")]
    data: PathBuf,
    /// How --data and --validate are written (a tracker's export as it is).
    #[command(flatten)]
    layout: LayoutArgs,
    /// Estimator; default: exact for a planar arm, iterative for every other robot.
    #[arg(long, value_enum)]
    method: Option<MethodArg>,
    /// Write the identified errors as a TOML errors file (atomically), with σ̂ and the
    /// covariance.
    #[arg(long, short, value_name = "FILE")]
    output: Option<PathBuf>,
    /// Robust identification (IRLS with a median-based scale): down-weights outlier poses.
    #[arg(long, value_enum, value_name = "LOSS", num_args = 0..=1, default_missing_value = "huber")]
    robust: Option<RobustArg>,
    /// Held-out measurements (the same columns as --data): report nominal against
    /// calibrated errors.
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
    let robot = robot(&a.robot)?;
    let layout = a.layout.layout(&robot);
    let data = armcal::io::read_robot_measurements_as(&a.data, &robot, &layout).map_err(Error::from)?;
    let validate = match &a.validate {
        Some(v) => Some(armcal::io::read_robot_measurements_as(v, &robot, &layout).map_err(Error::from)?),
        None => None,
    };
    let request = IdentifyRequest {
        method: a.method.map(Method::from),
        robust: a.robust.map(RobustLoss::from),
        validate,
        ..IdentifyRequest::default()
    };
    let o = armcal::commands::identify(&robot, &data, &request)?;
    let data_name = a.data.display().to_string();
    // Every file is written last, together, once the whole result is known.
    let mut outputs = outputs(&robot, &[Some(&a.data), a.validate.as_ref()]);
    if let Some(path) = &a.report {
        outputs.add(path, o.report_html(&data_name)?);
    }
    if let Some(out) = &a.output {
        outputs.add(out, o.errors_toml(Some(&data_name)));
    }
    if let Some(out) = &a.urdf_out {
        let unit = match a.urdf_unit {
            UnitArg::Mm => LengthUnit::Mm,
            UnitArg::M => LengthUnit::M,
        };
        outputs.add(out, o.urdf(unit)?);
    }
    commit(outputs)?;
    let doc = o.document();
    if a.json {
        print_json(&armcal::commands::to_value(&doc))?;
    } else {
        emit(&render(&o, &doc));
    }
    for w in &o.warnings {
        eprintln!("armcal: warning: {w}");
    }
    Ok(ExitCode::SUCCESS)
}

fn render(o: &IdentifyOutcome, d: &IdentifyDocument) -> String {
    let mut s = format!(
        "armcal identify: {}, {} poses, {} estimator{}, {} identified parameters{}\n\n",
        describe(&o.robot),
        d.m,
        d.method,
        if d.iterations > 0 {
            format!(" ({} iterations)", d.iterations)
        } else {
            String::new()
        },
        d.parameters.len(),
        if d.fixed.is_empty() {
            String::new()
        } else {
            format!(", {} held at zero", d.fixed.len())
        }
    );
    let mut t = Table::new(&["parameter", "estimate", "std error", "95% interval"]);
    for row in o.table_rows() {
        let [est, se, ci] = row.cells("n/a");
        t.row(vec![row.label, est, se, ci]);
    }
    s.push_str(&t.render());
    s.push('\n');
    s.push_str(&format!(
        "σ̂ = {}   RMS residual = {}   max residual = {}   cond = {}\n",
        d.sigma_hat.map_or("n/a (no redundancy: d·m = p)".into(), |v| sig(v, 4)),
        sig(d.rms_residual, 4),
        sig(d.max_residual, 4),
        sig(d.condition_number, 3)
    ));
    s.push_str(&format!(
        "nominal RMS residual = {} (the uncalibrated model on the same data)\n",
        sig(d.nominal_rms_residual, 4)
    ));
    if d.dtheta.is_some() {
        s.push_str("Δθ_k = Δq_1 + … + Δq_k is the link orientation offset; Δq_k are the joint zero offsets.\n");
    }
    if !d.fixed.is_empty() {
        s.push_str("\nHeld at zero (not identifiable, or fixed by the robot file), absorbed into:\n");
        for f in &d.fixed {
            let into = if f.held_by == "fixed" {
                "fixed by the robot file's `fixed`".to_string()
            } else if f.absorbed_into.is_empty() {
                "nothing: no effect on the measurements".to_string()
            } else {
                f.absorbed_into.join(", ")
            };
            s.push_str(&format!("  {}: {}\n", f.name, into));
        }
    }
    if d.parameters.iter().any(|p| p.prior) {
        s.push_str("\n[prior]: MAP estimates; their std errors are posterior standard deviations.\n");
    }
    if let Some(r) = &d.robust {
        s.push_str(&format!(
            "\nRobust IRLS ({}): scale {} after {} iterations; {} poses down-weighted:\n",
            r.loss,
            sig(r.scale, 4),
            r.iterations,
            r.downweighted.len()
        ));
        for p in &r.downweighted {
            s.push_str(&format!(
                "  pose {:>4}: residual {}  weight {:.3}\n",
                p.pose,
                sig(p.residual, 4),
                p.weight
            ));
        }
    }
    if let (Some(val), Some(v)) = (&d.validation, &o.validation) {
        s.push_str(&format!(
            "\nValidation on {} held-out poses (position error at each observed point, length unit):\n",
            val.m
        ));
        let mut t = Table::new(&["model", "RMS", "max", "95th percentile"]);
        for (name, st) in [("nominal", &val.nominal), ("calibrated", &val.calibrated)] {
            t.row(vec![name.into(), sig(st.rms, 4), sig(st.max, 4), sig(st.p95, 4)]);
        }
        s.push_str(&t.render());
        s.push_str(&format!("{}\n", v.verdict()));
    }
    s
}
