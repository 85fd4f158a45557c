//! The commands on a spatial robot file (TOML with `urdf`, SPEC "Extension 2"): each
//! command's `run` hands its resolved flags here when the robot file is spatial.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{bail, Result};
use armcal::commands::spatial::{
    spatial_compensate, spatial_evaluate, spatial_identify, spatial_plan, spatial_simulate, spatial_synth,
    SpatialPlanMethod, SpatialPlanRequest,
};
use armcal::compensation::inverse_kinematics::IkOutcome;
use armcal::error::OptionsError;
use armcal::estimate::identification::IterativeOptions;
use armcal::information::criteria::Criterion;
use armcal::io::spatial_robot::{
    read_spatial_errors, read_spatial_measurements, read_spatial_plan, read_spatial_targets, spatial_errors_to_toml,
    spatial_measurements_to_csv, spatial_plan_to_csv, SpatialRobot,
};
use armcal::model::calibration_model::CalibrationModel;
use armcal::model::spatial::Measure;
use armcal::simulation::model_simulation::ModelSimulationOptions;
use armcal::Error;

use crate::common::{emit, print_json, Outputs};
use crate::table::{sig, Table};

/// Reads the robot file as a spatial robot when it has a `urdf` key and its chain is
/// not the planar arm of model (1) (a planar chain goes the planar way).
pub fn spatial_robot(path: &Path) -> Result<Option<SpatialRobot>> {
    let text = armcal::io::read_text(path).map_err(Error::from)?;
    if !armcal::io::spatial_robot::is_spatial(&text) {
        return Ok(None);
    }
    let robot = armcal::io::spatial_robot::parse_spatial_robot(&text, path).map_err(Error::from)?;
    Ok(robot.planar.is_err().then_some(robot))
}

/// Refuses a flag that spatial robots do not take (yet).
pub fn refuse(given: bool, what: &'static str) -> Result<()> {
    if given {
        bail!(Error::Options(OptionsError::Conflict(what)));
    }
    Ok(())
}

fn header(robot: &SpatialRobot, command: &str) -> String {
    let measure = match &robot.arm.measure {
        Measure::Position { markers } => format!("{} marker(s)", markers.len()),
        Measure::Pose => "full pose".into(),
    };
    let why = robot
        .planar
        .as_ref()
        .err()
        .map_or(String::new(), |r| format!("; not planar: {r}"));
    format!(
        "armcal {command}: {} (spatial, {} joints, {} from {} to {}, unit {}{why})\n",
        robot.name,
        robot.arm.n(),
        measure,
        robot.arm.chain.base_link,
        robot.arm.chain.tip_link,
        robot.unit.symbol()
    )
}

/// The resolved flags of a spatial `plan`.
pub struct PlanFlags<'a> {
    /// The poses asked for; `None`: the least that reach `target`.
    pub m: Option<usize>,
    pub target: armcal::commands::spatial::SpatialTarget,
    pub random: bool,
    pub criterion: Criterion,
    pub seed: u64,
    pub starts: usize,
    pub candidates: Option<&'a Path>,
    pub test_poses: Option<&'a Path>,
    pub certificate: bool,
    pub output: Option<&'a PathBuf>,
    pub svg: Option<&'a PathBuf>,
    pub json: bool,
}

pub fn plan(robot: &SpatialRobot, f: &PlanFlags) -> Result<ExitCode> {
    let method = match (f.candidates, f.random) {
        (Some(pool), _) => SpatialPlanMethod::Candidates(read_spatial_plan(pool, &robot.arm).map_err(Error::from)?),
        (None, true) => SpatialPlanMethod::Random,
        (None, false) => SpatialPlanMethod::Optimize,
    };
    let request = SpatialPlanRequest {
        m: f.m.unwrap_or(0),
        method,
        criterion: f.criterion,
        starts: f.starts,
        seed: f.seed,
        certificate: f.certificate,
        test_poses: match f.test_poses {
            Some(p) => Some(read_spatial_plan(p, &robot.arm).map_err(Error::from)?),
            None => None,
        },
    };
    let out = match f.m {
        Some(_) => spatial_plan(robot, &request)?,
        None => armcal::commands::spatial::spatial_plan_for_target(robot, &request, &f.target)?,
    };
    let csv = spatial_plan_to_csv(&robot.arm, &out.plan);
    let to_stdout = f.output.is_some_and(|p| p.as_os_str() == "-");
    let mut outputs = Outputs::default();
    if let Some(p) = f.output.filter(|_| !to_stdout) {
        outputs.add(p, csv.clone());
    }
    if let Some(p) = f.svg {
        outputs.add(p, out.svg(robot)?);
    }
    outputs.commit()?;
    if to_stdout {
        emit(None, &csv)?;
    } else if f.json {
        print_json(&out.to_json(robot))?;
    } else {
        let mut s = String::new();
        if f.m.is_none() {
            s.push_str(&format!("{} poses reach the target accuracy.\n", out.plan.m()));
        }
        s.push_str(&header(robot, "plan"));
        s.push_str(&format!(
            "{} poses ({} distinct), method {}, criterion {}, {} identified parameters\n\n",
            out.plan.m(),
            out.distinct,
            out.method,
            out.criterion,
            out.p
        ));
        let mut t = Table::new(&["quantity", "value"]);
        t.row(vec![
            "D-efficiency (vs best approximate design found)".into(),
            out.d_efficiency.map_or("n/a".into(), |v| sig(v, 6)),
        ]);
        t.row(vec![
            format!("lower bound on the D-efficiency ({})", out.efficiency_bound_kind),
            out.efficiency_bound.map_or("n/a".into(), |v| sig(v, 6)),
        ]);
        s.push_str(&t.render());
        print!("{s}");
    }
    Ok(ExitCode::SUCCESS)
}

pub fn evaluate(
    robot: &SpatialRobot,
    plan_path: &Path,
    sigma: Option<f64>,
    test_poses: Option<&Path>,
    svg: Option<&PathBuf>,
    seed: u64,
    json: bool,
) -> Result<ExitCode> {
    let plan = read_spatial_plan(plan_path, &robot.arm).map_err(Error::from)?;
    let test = match test_poses {
        Some(p) => Some(read_spatial_plan(p, &robot.arm).map_err(Error::from)?),
        None => None,
    };
    let doc = spatial_evaluate(robot, &plan, sigma.unwrap_or(robot.sigma), test.as_ref(), seed)?;
    if let Some(p) = svg {
        let title = format!(
            "{}: {} poses, D-efficiency {}",
            robot.name,
            plan.m(),
            doc.d_efficiency.map_or("n/a".into(), |v| format!("{v:.4}"))
        );
        let mut outputs = Outputs::default();
        outputs.add(
            p,
            armcal::render::spatial_plot::spatial_plan_svg(&robot.arm, &plan, &title)?,
        );
        outputs.commit()?;
    }
    if json {
        print_json(&serde_json::to_value(&doc)?)?;
        return Ok(ExitCode::SUCCESS);
    }
    let mut s = header(robot, "evaluate");
    s.push_str(&format!(
        "{} poses, {} identified parameters, rank {}\n\n",
        doc.m, doc.p, doc.rank
    ));
    if let Some(r) = &doc.reason {
        s.push_str(&format!("not identifiable: {r}\n"));
    }
    let mut t = Table::new(&["quantity", "value"]);
    let opt = |v: Option<f64>| v.map_or("n/a".into(), |v| sig(v, 6));
    t.row(vec!["log det M (scaled)".into(), opt(doc.log_det)]);
    t.row(vec![
        "D-efficiency (estimated optimum over the box)".into(),
        opt(doc.d_efficiency),
    ]);
    t.row(vec![
        "condition number (column-scaled)".into(),
        sig(doc.condition_number, 4),
    ]);
    t.row(vec!["O1 (Borm–Menq)".into(), sig(doc.observability.o1, 4)]);
    t.row(vec!["O2 (Driels–Pathre)".into(), sig(doc.observability.o2, 4)]);
    t.row(vec!["O3 (Nahvi et al.)".into(), sig(doc.observability.o3, 4)]);
    t.row(vec!["O4 (Nahvi–Hollerbach)".into(), sig(doc.observability.o4, 4)]);
    t.row(vec![
        "predicted end-effector RMS error".into(),
        opt(doc.predicted.endeffector_rms),
    ]);
    if let Some(tp) = &doc.test_poses {
        t.row(vec![
            format!("predicted position σ at the {} test poses: RMS / worst", tp.m),
            format!("{} / {}", sig(tp.rms, 4), sig(tp.worst, 4)),
        ]);
    }
    s.push_str(&t.render());
    if !doc.predicted.parameters.is_empty() {
        s.push_str(&format!(
            "\nPredicted σ at σ = {} per coordinate (length unit, degrees):\n",
            sig(doc.predicted.sigma, 4)
        ));
        let mut t = Table::new(&["parameter", "std"]);
        for p in &doc.predicted.parameters {
            t.row(vec![p.name.clone(), sig(p.std, 4)]);
        }
        s.push_str(&t.render());
    }
    print!("{s}");
    Ok(if doc.identifiable {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

pub fn synth(
    robot: &SpatialRobot,
    plan_path: &Path,
    errors: &Path,
    sigma: Option<f64>,
    seed: u64,
    output: Option<&PathBuf>,
    json: bool,
) -> Result<ExitCode> {
    let plan = read_spatial_plan(plan_path, &robot.arm).map_err(Error::from)?;
    let truth = read_spatial_errors(errors, &robot.arm).map_err(Error::from)?;
    let sigma = sigma.unwrap_or(robot.sigma);
    let data = spatial_synth(robot, &plan, &truth, sigma, seed)?;
    let csv = spatial_measurements_to_csv(&robot.arm, &data);
    if json {
        // As for a planar arm: the document on stdout, the CSV only into a file.
        if let Some(out) = output.filter(|p| p.as_os_str() != "-") {
            let mut outputs = Outputs::default();
            outputs.add(out, csv);
            outputs.commit()?;
        }
        print_json(&serde_json::to_value(
            armcal::commands::spatial::spatial_synth_document(robot, &data, sigma, seed),
        )?)?;
        return Ok(ExitCode::SUCCESS);
    }
    emit(output.filter(|p| p.as_os_str() != "-"), &csv)?;
    Ok(ExitCode::SUCCESS)
}

/// The resolved flags of a spatial `identify`.
pub struct IdentifyFlags<'a> {
    pub data: &'a Path,
    pub validate: Option<&'a Path>,
    pub output: Option<&'a PathBuf>,
    pub urdf_out: Option<&'a PathBuf>,
    pub report: Option<&'a PathBuf>,
    pub robust: Option<armcal::estimate::robust::RobustLoss>,
    pub json: bool,
}

pub fn identify(robot: &SpatialRobot, f: &IdentifyFlags) -> Result<ExitCode> {
    let IdentifyFlags {
        data: data_path,
        validate,
        output,
        urdf_out,
        report,
        robust,
        json,
    } = *f;
    let data = read_spatial_measurements(data_path, &robot.arm).map_err(Error::from)?;
    let held_out = match validate {
        Some(v) => Some(read_spatial_measurements(v, &robot.arm).map_err(Error::from)?),
        None => None,
    };
    let mut out = spatial_identify(robot, &data, &IterativeOptions::default(), robust, 2011)?;
    if let Some(h) = &held_out {
        out = out.with_validation(robot, h)?;
    }
    let mut outputs = Outputs::default();
    if let Some(p) = output {
        let comment = format!("identified by armcal from {}", data_path.display());
        outputs.add(p, spatial_errors_to_toml(&robot.arm, &out.params, Some(&comment)));
    }
    if let Some(p) = urdf_out {
        outputs.add(
            p,
            armcal::io::urdf_out::calibrated_urdf_text(robot, &out.params).map_err(Error::from)?,
        );
    }
    if let Some(p) = report {
        outputs.add(p, out.report_html(robot, &data, &data_path.display().to_string())?);
    }
    outputs.commit()?;
    let doc = &out.document;
    if json {
        print_json(&serde_json::to_value(doc)?)?;
        return Ok(ExitCode::SUCCESS);
    }
    let mut s = header(robot, "identify");
    s.push_str(&format!(
        "{} poses, Gauss–Newton (GLS) in {} iterations, {} identified parameters, {} held at zero\n\n",
        doc.m,
        doc.iterations,
        doc.parameters.len(),
        doc.fixed.len()
    ));
    let mut t = Table::new(&["parameter", "estimate", "std error", "95% interval"]);
    for p in &doc.parameters {
        let (se, ci) = match p.std {
            Some(sd) => (
                sig(sd, 3),
                format!(
                    "[{}, {}]",
                    sig(p.estimate - 1.96 * sd, 4),
                    sig(p.estimate + 1.96 * sd, 4)
                ),
            ),
            None => ("n/a".into(), "n/a".into()),
        };
        t.row(vec![p.name.clone(), sig(p.estimate, 5), se, ci]);
    }
    s.push_str(&t.render());
    s.push_str(&format!(
        "\nσ̂ = {}   RMS residual = {}   max residual = {}   cond = {}\n",
        doc.sigma_hat.map_or("n/a".into(), |v| sig(v, 4)),
        sig(doc.rms_residual, 4),
        sig(doc.max_residual, 4),
        sig(doc.condition_number, 4)
    ));
    if let Some(val) = &doc.validation {
        s.push_str(&format!(
            "\nValidation on {} held-out poses (position error at each observed point, {}):\n",
            val.m,
            robot.unit.symbol()
        ));
        let mut t = Table::new(&["model", "RMS", "max", "95th percentile"]);
        for (name, st) in [("nominal", &val.nominal), ("calibrated", &val.calibrated)] {
            t.row(vec![name.into(), sig(st.rms, 4), sig(st.max, 4), sig(st.p95, 4)]);
        }
        s.push_str(&t.render());
        s.push_str(&format!(
            "improvement: {:.1}% lower RMS error\n",
            val.improvement_percent
        ));
    }
    if !doc.fixed.is_empty() {
        s.push_str("\nHeld at zero (not identifiable), absorbed into:\n");
        for f in &doc.fixed {
            let into = if f.absorbed_into.is_empty() {
                "nothing: no effect on the measurements".to_string()
            } else {
                f.absorbed_into.join(", ")
            };
            s.push_str(&format!("  {}: {}\n", f.name, into));
        }
    }
    print!("{s}");
    Ok(ExitCode::SUCCESS)
}

pub fn simulate(
    robot: &SpatialRobot,
    plan_path: &Path,
    errors: &Path,
    sigma: Option<f64>,
    trials: usize,
    seed: u64,
    json: bool,
) -> Result<ExitCode> {
    let plan = read_spatial_plan(plan_path, &robot.arm).map_err(Error::from)?;
    let truth = read_spatial_errors(errors, &robot.arm).map_err(Error::from)?;
    let cancel = crate::common::cancel_flag();
    let pb = crate::progress::bar(trials as u64, "trials");
    let progress = |k: usize| pb.inc(k as u64);
    let opts = ModelSimulationOptions {
        trials,
        seed,
        iterative: IterativeOptions::default(),
    };
    let doc = spatial_simulate(
        robot,
        &plan,
        &truth,
        sigma.unwrap_or(robot.sigma),
        &opts,
        &progress,
        cancel,
    );
    pb.finish_and_clear();
    let doc = doc?;
    if json {
        print_json(&serde_json::to_value(&doc)?)?;
        return Ok(ExitCode::SUCCESS);
    }
    let mut s = header(robot, "simulate");
    s.push_str(&format!(
        "{} trials ({} failed), {} poses\n\n",
        doc.trials, doc.failed, doc.m
    ));
    let mut t = Table::new(&["parameter", "bias", "MC std", "predicted std", "ratio"]);
    for p in &doc.parameters {
        t.row(vec![
            p.name.clone(),
            sig(p.bias, 3),
            sig(p.std, 4),
            sig(p.predicted_std, 4),
            sig(p.std / p.predicted_std, 4),
        ]);
    }
    s.push_str(&t.render());
    print!("{s}");
    Ok(ExitCode::SUCCESS)
}

pub fn compensate(
    robot: &SpatialRobot,
    errors: &Path,
    targets: &Path,
    tolerance: Option<f64>,
    output: Option<&PathBuf>,
    json: bool,
) -> Result<ExitCode> {
    let params = read_spatial_errors(errors, &robot.arm).map_err(Error::from)?;
    let rows = read_spatial_targets(targets, &robot.arm).map_err(Error::from)?;
    let options = armcal::commands::spatial::SpatialCompensateOptions {
        tolerance,
        ..Default::default()
    };
    let outcomes = spatial_compensate(robot, &params, &rows, &options)?;
    let mut unreached = vec![];
    let mut rows_q = vec![];
    for (i, o) in outcomes.iter().enumerate() {
        match o {
            IkOutcome::Reached { q, .. } => rows_q.push(q.clone()),
            IkOutcome::Unreached { residual, .. } => unreached.push((i + 1, *residual)),
        }
    }
    if !unreached.is_empty() {
        bail!(Error::Unreachable {
            rows: unreached.iter().map(|u| u.0).collect(),
            residuals: unreached.iter().map(|u| u.1).collect(),
        });
    }
    let plan = armcal::model::plan::Plan::from_rows(robot.arm.n(), &rows_q)?;
    let csv = spatial_plan_to_csv(&robot.arm, &plan);
    if json {
        let mut outputs = Outputs::default();
        if let Some(p) = output {
            outputs.add(p, csv);
        }
        outputs.commit()?;
        let doc = serde_json::json!({
            "model": "spatial",
            "n": robot.arm.n(),
            "k": plan.m(),
            "commands": plan.poses().map(|q| q.iter().enumerate().map(|(j, v)| match robot.arm.joint_kind(j) {
                armcal::model::calibration_model::JointKind::Revolute => v.to_degrees(),
                armcal::model::calibration_model::JointKind::Prismatic => *v,
            }).collect::<Vec<f64>>()).collect::<Vec<_>>(),
        });
        print_json(&doc)?;
    } else {
        emit(output.filter(|p| p.as_os_str() != "-"), &csv)?;
    }
    Ok(ExitCode::SUCCESS)
}
