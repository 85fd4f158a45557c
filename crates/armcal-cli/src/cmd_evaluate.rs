//! `armcal evaluate`: score a plan.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Result;
use armcal::commands::{EvaluateDocument, EvaluateOutcome, EvaluateRequest};
use armcal::Error;

use crate::cmd_plan::accuracy_table;
use crate::common::{commit, describe, emit, noise_label, outputs, positive, print_json, robot, seed};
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
    /// Draw the plan (a planar arm's postures, annulus, region, end-effector points;
    /// a spatial arm's observed points in three views) as SVG.
    #[arg(long, value_name = "FILE")]
    svg: Option<PathBuf>,
    /// Draw the predicted end-effector error over a planar arm's workspace as an SVG
    /// heat map.
    #[arg(long, value_name = "FILE")]
    map: Option<PathBuf>,
    /// Test poses (CSV q1..qn, degrees): report the predicted position error
    /// ρ = √(tr(J_x·C·J_xᵀ)) of the calibrated model at each.
    #[arg(long, value_name = "FILE")]
    test_poses: Option<PathBuf>,
    /// The pool the plan was selected from (`plan --candidates`): the reference of the
    /// D-efficiency, as for `plan`.
    #[arg(long, value_name = "POOL.csv")]
    candidates: Option<PathBuf>,
    /// Seed of the reference design over the joint box (`plan --seed`).
    #[arg(long, default_value_t = 1, value_parser = seed, allow_negative_numbers = true)]
    seed: u64,
    /// Print one JSON document instead of the table.
    #[arg(long)]
    json: bool,
}

pub fn run(a: Args) -> Result<ExitCode> {
    let robot = robot(&a.robot)?;
    let plan = armcal::io::read_robot_measurable_plan(&a.plan, &robot).map_err(Error::from)?;
    let read_plan = |p: &PathBuf| armcal::io::read_robot_plan(p, &robot).map_err(Error::from);
    let request = EvaluateRequest {
        sigma: a.sigma,
        test_poses: a.test_poses.as_ref().map(read_plan).transpose()?,
        candidates: a.candidates.as_ref().map(read_plan).transpose()?,
        seed: a.seed,
        map: a.map.is_some(),
    };
    // The box reference's design is kept in the user's cache (docs/formats.md "Cache").
    let store = armcal::commands::FileStore::user();
    let o = armcal::commands::evaluate_stored(
        &robot,
        &plan,
        &request,
        crate::common::cancel_flag(),
        store.as_ref().map(|s| s as &dyn armcal::design::ReferenceStore),
    )?;
    if a.json {
        print_json(&o.to_json())?;
    } else {
        emit(&render(&o));
    }
    if let Some(e) = &o.verdict {
        // An unusable plan: the verdict, and no file of any kind.
        eprintln!("armcal: {e}");
        return Ok(ExitCode::from(1));
    }
    let mut outputs = outputs(&robot, &[Some(&a.plan), a.candidates.as_ref()]);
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
    commit(outputs)?;
    Ok(ExitCode::SUCCESS)
}

fn render(o: &EvaluateOutcome) -> String {
    let d: EvaluateDocument = o.document();
    let mut s = format!(
        "armcal evaluate: {}, {} poses, {} identified parameters\n\n",
        describe(&o.robot),
        d.m,
        d.p
    );
    let mut t = Table::new(&["quantity", "value", "optimum"]);
    let opt = |v: Option<f64>, digits: usize| v.map_or("n/a".into(), |v| sig(v, digits));
    t.row(vec!["identifiable".into(), d.identifiable.to_string(), "true".into()]);
    t.row(vec!["rank".into(), d.rank.to_string(), d.p.to_string()]);
    t.row(vec![
        format!("D-efficiency (vs {})", o.efficiency_reference()),
        opt(d.d_efficiency, 6),
        "1".into(),
    ]);
    if let (Some(b), Some(kind)) = (d.efficiency_bound, d.efficiency_bound_kind) {
        t.row(vec![
            format!("lower bound on the D-efficiency ({kind})"),
            sig(b, 6),
            String::new(),
        ]);
    }
    if let (Some(c), Some(sn), Some(dd)) = (d.det_c, d.det_s, d.det_d) {
        t.row(vec!["det C′".into(), sig(c, 6), "1".into()]);
        t.row(vec!["det S′".into(), sig(sn, 6), "0".into()]);
        t.row(vec!["det D′".into(), sig(dd, 6), "1".into()]);
    }
    if let Some(v) = d.max_offdiag {
        t.row(vec!["max |c_jk|, |s_jk| / m".into(), sig(v, 3), "0".into()]);
    }
    t.row(vec!["log det M (scaled)".into(), opt(d.log_det, 6), String::new()]);
    t.row(vec![
        "condition number of the information".into(),
        sig(d.condition_number, 4),
        "1".into(),
    ]);
    let ob = &d.observability;
    t.row(vec!["O1 (Borm–Menq)".into(), sig(ob.o1, 4), String::new()]);
    t.row(vec!["O2 (Driels–Pathre)".into(), sig(ob.o2, 4), String::new()]);
    t.row(vec!["O3 (Nahvi et al.)".into(), sig(ob.o3, 4), String::new()]);
    t.row(vec!["O4 (Nahvi–Hollerbach)".into(), sig(ob.o4, 4), String::new()]);
    s.push_str(&t.render());
    if d.rank < d.p {
        s.push_str(if d.det_d.is_some() {
            "(D-efficiency and det D′ are 0: the plan does not identify every parameter)\n"
        } else {
            "(the plan does not identify every identified parameter)\n"
        });
    }
    match (&d.predicted, &d.reason) {
        (Some(p), _) => {
            s.push_str(&format!(
                "\nPredicted accuracy after calibration {}:\n",
                noise_label(&p.noise, p.sigma)
            ));
            s.push_str(&accuracy_table(p));
            s.push_str(&format!(
                "end-effector RMS error over the plan's poses: {}\n",
                sig(p.endeffector_rms, 4)
            ));
        }
        (None, Some(r)) => s.push_str(&format!("\nNot usable: {r}\n")),
        (None, None) => s.push_str("\nNo predicted accuracy: give `sigma` in the robot file or --sigma S.\n"),
    }
    if let Some(tp) = &d.test_poses {
        s.push_str("\nPredicted position error ρ = √(tr(J_x·C·J_xᵀ)) at the test poses (length unit):\n");
        let mut t = Table::new(&["test pose", "ρ"]);
        for (i, v) in tp.rho.iter().enumerate() {
            t.row(vec![(i + 1).to_string(), sig(*v, 4)]);
        }
        s.push_str(&t.render());
        s.push_str(&format!("max ρ = {}\n", sig(tp.max, 4)));
    }
    s
}
