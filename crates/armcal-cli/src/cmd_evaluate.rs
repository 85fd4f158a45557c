//! `armcal evaluate`: score a plan.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use armcal::commands::{EvaluateOutcome, EvaluateRequest};
use armcal::Error;

use crate::common::{noise_label, positive, print_json, robot, Outputs};
use crate::table::{sig, Table};

#[derive(clap::Args, Debug)]
pub struct Args {
    /// Robot file (TOML).
    #[arg(long, value_name = "FILE")]
    robot: PathBuf,
    /// Plan (CSV with header q1..qn, degrees).
    #[arg(long, value_name = "FILE")]
    plan: PathBuf,
    /// Measurement sigma (length unit; under [noise]: the device's per-coordinate RMS σ,
    /// scaling its covariance); default: the robot file's.
    #[arg(long, value_name = "S", value_parser = positive, allow_negative_numbers = true)]
    sigma: Option<f64>,
    /// Draw the plan (postures, annulus, region, end-effector points) as SVG.
    #[arg(long, value_name = "FILE")]
    svg: Option<PathBuf>,
    /// Draw the predicted end-effector error over the workspace as an SVG heat map.
    #[arg(long, value_name = "FILE")]
    map: Option<PathBuf>,
    /// Test poses (CSV q1..qn, degrees): report ρ₀ = σ·√(tr(J₀·(ΣJᵀJ)⁻¹·J₀ᵀ)) at each.
    #[arg(long, value_name = "FILE")]
    test_poses: Option<PathBuf>,
    /// Print one JSON document instead of the table.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<ExitCode> {
    if let Some(sr) = crate::cmd_spatial::spatial_robot(&a.robot)? {
        use crate::cmd_spatial::refuse;
        refuse(
            a.map.is_some(),
            "--map draws the accuracy over a planar arm's workspace; for a spatial robot give the poses to predict at with --test-poses",
        )?;
        return crate::cmd_spatial::evaluate(
            &sr,
            &a.plan,
            a.sigma,
            a.test_poses.as_deref(),
            a.svg.as_ref(),
            2011,
            a.json,
        );
    }
    let arm = robot(&a.robot)?;
    let plan = armcal::io::read_measurable_plan(&a.plan, &arm).map_err(Error::from)?;
    let test_poses = match &a.test_poses {
        Some(tp) => Some(armcal::io::read_plan(tp, &arm).map_err(Error::from)?),
        None => None,
    };
    let request = EvaluateRequest {
        sigma: a.sigma,
        test_poses,
    };
    let o = armcal::commands::evaluate(&arm, &plan, &request)?;
    // The map needs σ as the prediction does.
    let sigma = || o.sigma.ok_or(Error::Data(armcal::error::DataError::NoSigma));
    if a.map.is_some() {
        sigma()?;
    }
    if a.json {
        print_json(&o.to_json())?;
    } else {
        print!("{}", render(&o));
        if o.sigma.is_none() && o.verdict.is_none() {
            println!("\nNo predicted accuracy: give `sigma` in the robot file or --sigma S.");
        }
        if let Some(r) = &o.test_pose_rho {
            println!("\nTest-pose accuracy ρ₀ = σ·√(tr(J₀·(ΣJᵀJ)⁻¹·J₀ᵀ)) (length unit):");
            let mut t = Table::new(&["test pose", "ρ₀"]);
            for (i, v) in r.iter().enumerate() {
                t.row(vec![(i + 1).to_string(), sig(*v, 4)]);
            }
            print!("{}", t.render());
            println!("max ρ₀ = {}", sig(r.iter().copied().fold(0.0, f64::max), 4));
        }
    }
    if let Some(e) = &o.verdict {
        // An unusable plan: the verdict, and no file of any kind.
        eprintln!("armcal: {e}");
        return Ok(ExitCode::from(1));
    }
    let mut outputs = Outputs::default();
    if let Some(p) = &a.svg {
        outputs.add(p, o.svg()?);
    }
    if let Some(p) = &a.map {
        outputs.add(
            p,
            o.accuracy_map()
                .ok_or(Error::Data(armcal::error::DataError::NoSigma))??,
        );
    }
    outputs.commit()?;
    Ok(ExitCode::SUCCESS)
}

fn render(o: &EvaluateOutcome) -> String {
    let (arm, plan, info, acc) = (&o.arm, &o.plan, &o.information, o.accuracy.as_ref());
    let reason = o.reason();
    let reason = reason.as_deref();
    let mut s = format!(
        "armcal evaluate: {}, planar, {} links, {} poses\n\n",
        arm.name().unwrap_or("robot"),
        info.n(),
        info.m()
    );
    let mut t = Table::new(&["quantity", "value", "optimum"]);
    t.row(vec!["identifiable".into(), reason.is_none().to_string(), "true".into()]);
    t.row(vec![
        "rank of ΣJᵀJ".into(),
        info.rank().to_string(),
        info.params().to_string(),
    ]);
    t.row(vec!["D-efficiency".into(), sig(info.d_efficiency(), 6), "1".into()]);
    t.row(vec!["det C′".into(), sig(info.det_c_prime(), 6), "1".into()]);
    t.row(vec!["det S′".into(), sig(info.det_s_prime(), 6), "0".into()]);
    t.row(vec!["det D′".into(), sig(info.det_d_prime(), 6), "1".into()]);
    t.row(vec![
        "max |c_jk|, |s_jk| / m".into(),
        sig(info.max_offdiag(), 3),
        "0".into(),
    ]);
    t.row(vec![
        "condition number of G".into(),
        sig(info.condition_number(), 4),
        "1".into(),
    ]);
    t.row(vec![
        "largest |q_j|, j ≥ 2 (deg)".into(),
        sig(plan.to_file(arm).max_relative_angle().to_degrees(), 4),
        String::new(),
    ]);
    s.push_str(&t.render());
    if info.rank() < info.params() {
        s.push_str("(D-efficiency and det D′ are 0: the plan does not identify every parameter)\n");
    }
    match (acc, reason) {
        (Some(a), _) => {
            s.push_str(&format!(
                "\nPredicted accuracy after calibration {}:\n",
                noise_label(arm, a.sigma)
            ));
            s.push_str(&crate::table::accuracy_table(&a.covariance));
            if let Some(b) = a.covariance.base_std() {
                s.push_str(&format!("σ(x0) = {}, σ(y0) = {}\n", sig(b[0], 4), sig(b[1], 4)));
            }
            s.push_str(&format!(
                "end-effector RMS error over the plan's poses: {}\n",
                sig(a.endeffector_rms, 4)
            ));
        }
        (None, Some(r)) => s.push_str(&format!("\nNot usable: {r}\n")),
        (None, None) => {}
    }
    s
}
