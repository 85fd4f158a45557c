//! `armcal evaluate`: score a plan.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use armcal::information::{Accuracy, Information};
use armcal::{Arm, Error, Plan};
use serde_json::json;

use crate::common::{deg, noise_label, num, positive, print_json, resolve_sigma, robot, Outputs};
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
    let arm = robot(&a.robot)?;
    let plan = armcal::io::read_measurable_plan(&a.plan, &arm).map_err(Error::from)?;
    // The criteria are scale-free; the prediction (and the map and test poses) need σ.
    let (arm, s) = match a.sigma.or(arm.effective_sigma()) {
        Some(_) => {
            let (arm, s) = resolve_sigma(a.sigma, &arm, false)?;
            (arm, Some(s))
        }
        None => (arm, None),
    };
    let needs_sigma = a.map.is_some() || a.test_poses.is_some();
    let s_req = || s.ok_or(Error::Data(armcal::error::DataError::NoSigma));
    if needs_sigma {
        s_req()?;
    }
    let info = Information::new(&arm, &plan);
    // One verdict with identify: identifiable and not nearly singular.
    let verdict = armcal::identification::check_identifiable(&arm, &plan).err();
    let acc = match (&verdict, s) {
        (None, Some(s)) => Accuracy::predict(&arm, &plan, &info, s).ok(),
        _ => None,
    };
    let rho = match (&a.test_poses, &verdict) {
        (Some(tp), None) => {
            let test = armcal::io::read_plan(tp, &arm).map_err(Error::from)?;
            armcal::criteria::test_pose_accuracy(&arm, &info, s_req()?, &test)
        }
        _ => None,
    };
    let reason = verdict.as_ref().map(|e| e.to_string());
    if a.json {
        let mut v = to_json(&info, acc.as_ref(), reason.as_deref());
        if let Some(r) = &rho {
            v["test_poses"] = json!({ "rho": r, "max": r.iter().copied().fold(0.0, f64::max) });
        }
        if let (Some(p), Some(s)) = (v.get_mut("predicted").filter(|p| !p.is_null()), s) {
            p["noise"] = crate::common::noise_json(&arm, s);
        }
        print_json(&v)?;
    } else {
        print!("{}", render(&arm, &plan, &info, acc.as_ref(), reason.as_deref()));
        if s.is_none() && verdict.is_none() {
            println!("\nNo predicted accuracy: give `sigma` in the robot file or --sigma S.");
        }
        if let Some(r) = &rho {
            println!("\nTest-pose accuracy ρ₀ = σ·√(tr(J₀·(ΣJᵀJ)⁻¹·J₀ᵀ)) (length unit):");
            let mut t = Table::new(&["test pose", "ρ₀"]);
            for (i, v) in r.iter().enumerate() {
                t.row(vec![(i + 1).to_string(), sig(*v, 4)]);
            }
            print!("{}", t.render());
            println!("max ρ₀ = {}", sig(r.iter().copied().fold(0.0, f64::max), 4));
        }
    }
    if let Some(e) = &verdict {
        // An unusable plan: the verdict, and no file of any kind.
        eprintln!("armcal: {e}");
        return Ok(ExitCode::from(1));
    }
    let mut outputs = Outputs::default();
    if let Some(p) = &a.svg {
        let title = format!(
            "{}: {} poses, D-efficiency {:.4}",
            arm.name().unwrap_or("robot"),
            plan.m(),
            info.d_efficiency()
        );
        outputs.add(p, armcal::plot::plan_svg(&arm, &plan, &title)?);
    }
    if let Some(p) = &a.map {
        outputs.add(p, armcal::plot::accuracy_map_svg(&arm, &plan, s_req()?, 1_500_000, 1)?);
    }
    outputs.commit()?;
    Ok(ExitCode::SUCCESS)
}

/// The JSON document of docs/formats.md `evaluate --json`.
pub fn to_json(info: &Information, acc: Option<&Accuracy>, reason: Option<&str>) -> serde_json::Value {
    json!({
        "n": info.n(),
        "m": info.m(),
        "identifiable": reason.is_none(),
        "rank": info.rank(),
        "reason": reason,
        "det_c": num(info.det_c_prime()),
        "det_s": num(info.det_s_prime()),
        "det_d": num(info.det_d_prime()),
        "d_efficiency": num(info.d_efficiency()),
        "max_offdiag": num(info.max_offdiag()),
        "condition_number": num(info.condition_number()),
        "predicted": acc.map(|a| json!({
            "sigma": a.sigma,
            "dl_std": a.covariance.dl_std(),
            "dtheta_std": deg(&a.covariance.dtheta_std()),
            "dq_std": deg(&a.covariance.dq_std()),
            "base_std": a.covariance.base_std(),
            "endeffector_rms": a.endeffector_rms,
        })),
    })
}

fn render(arm: &Arm, plan: &Plan, info: &Information, acc: Option<&Accuracy>, reason: Option<&str>) -> String {
    let mut s = format!(
        "armcal evaluate: {}, {} links, {} poses\n\n",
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
        sig(plan.max_relative_angle().to_degrees(), 4),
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
