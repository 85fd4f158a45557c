//! The spatial commands from the command line (docs/spatial.md): plan (box and
//! pool), evaluate, synth, identify with a calibrated URDF, simulate, compensate,
//! their JSON keys, and exit code 2 with the file and line for a bad URDF.

use std::path::{Path, PathBuf};

use assert_cmd::Command;

fn armcal() -> Command {
    Command::cargo_bin("armcal").unwrap()
}

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples").join(name)
}

fn json(out: &[u8]) -> serde_json::Value {
    serde_json::from_slice(out).expect("stdout is one JSON document")
}

/// `armcal synth --sigma 0` of a planar robot: the measurement CSV it prints.
fn noise_free_synth(robot: &Path, plan: &Path, errors: &Path) -> String {
    let out = armcal()
        .args(["synth", "--sigma", "0", "--robot"])
        .arg(robot)
        .arg("--plan")
        .arg(plan)
        .arg("--errors")
        .arg(errors)
        .assert()
        .success();
    String::from_utf8(out.get_output().stdout.clone()).unwrap()
}

/// `armcal identify --json` of `data` on `robot`, with `extra` flags.
fn identify_json(robot: &Path, data: &Path, extra: &[&std::ffi::OsStr]) -> serde_json::Value {
    let out = armcal()
        .args(["identify", "--json", "--robot"])
        .arg(robot)
        .arg("--data")
        .arg(data)
        .args(extra)
        .assert()
        .success();
    json(&out.get_output().stdout)
}

/// The rows of a CSV text below its header, as numbers.
fn csv_rows(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect()
}

#[test]
fn spatial_workflow_end_to_end() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    let robot = example("ur5.toml");
    // A pool, then a certified selection from it.
    armcal()
        .args(["plan", "--points", "80", "--method", "random", "--no-certificate", "-o"])
        .arg(p("pool.csv"))
        .arg("--robot")
        .arg(&robot)
        .assert()
        .success();
    let out = armcal()
        .args(["plan", "--points", "30", "--json", "--starts", "2", "--candidates"])
        .arg(p("pool.csv"))
        .arg("-o")
        .arg(p("plan.csv"))
        .arg("--robot")
        .arg(&robot)
        .assert()
        .success();
    let doc = json(&out.get_output().stdout);
    for key in [
        "n",
        "m",
        "p",
        "method",
        "criterion",
        "d_efficiency",
        "efficiency_bound",
        "efficiency_bound_kind",
        "poses",
    ] {
        assert!(doc.get(key).is_some(), "plan JSON lacks {key}");
    }
    assert_eq!(doc["efficiency_bound_kind"], "certified");
    assert_eq!(doc["p"], 27);
    let out = armcal()
        .arg("evaluate")
        .arg("--robot")
        .arg(&robot)
        .arg("--plan")
        .arg(p("plan.csv"))
        .arg("--json")
        .assert()
        .success();
    let doc = json(&out.get_output().stdout);
    for key in [
        "n",
        "m",
        "p",
        "identifiable",
        "rank",
        "log_det",
        "d_efficiency",
        "condition_number",
        "observability",
        "predicted",
    ] {
        assert!(doc.get(key).is_some(), "evaluate JSON lacks {key}");
    }
    for key in ["o1", "o2", "o3", "o4"] {
        assert!(doc["observability"][key].as_f64().unwrap() > 0.0);
    }
    armcal()
        .arg("synth")
        .arg("--robot")
        .arg(&robot)
        .arg("--plan")
        .arg(p("plan.csv"))
        .arg("--errors")
        .arg(example("ur5-errors.toml"))
        .arg("-o")
        .arg(p("meas.csv"))
        .assert()
        .success();
    let out = armcal()
        .arg("identify")
        .arg("--robot")
        .arg(&robot)
        .arg("--data")
        .arg(p("meas.csv"))
        .arg("--urdf-out")
        .arg(p("cal.urdf"))
        .arg("-o")
        .arg(p("est.toml"))
        .arg("--json")
        .assert()
        .success();
    let doc = json(&out.get_output().stdout);
    for key in [
        "n",
        "m",
        "method",
        "iterations",
        "parameters",
        "fixed",
        "sigma_hat",
        "rms_residual",
        "max_residual",
        "condition_number",
    ] {
        assert!(doc.get(key).is_some(), "identify JSON lacks {key}");
    }
    assert_eq!(doc["parameters"].as_array().unwrap().len(), 27);
    assert_eq!(doc["fixed"].as_array().unwrap().len(), 45 - 27);
    let urdf = std::fs::read_to_string(p("cal.urdf")).unwrap();
    assert!(urdf.contains("armcal_marker1"));
    // The errors file of every robot: the estimate, σ̂ and the covariance of what was
    // identified, which compensate reads back to predict each command's accuracy.
    let est = std::fs::read_to_string(p("est.toml")).unwrap();
    let est: toml::Value = toml::from_str(&est).unwrap();
    assert!(est["sigma_hat"].as_float().unwrap() > 0.0);
    assert_eq!(est["covariance"]["names"].as_array().unwrap().len(), 27);
    assert_eq!(est["covariance"]["matrix"].as_array().unwrap().len(), 27);
    // The pictures: the plan in three views, the calibration report; a gross outlier
    // is down-weighted by the robust fit.
    armcal()
        .args(["plan", "--points", "30", "--starts", "1", "--no-certificate", "--svg"])
        .arg(p("plan.svg"))
        .arg("--robot")
        .arg(&robot)
        .assert()
        .success();
    assert!(std::fs::read_to_string(p("plan.svg")).unwrap().contains("<svg"));
    let meas = std::fs::read_to_string(p("meas.csv")).unwrap();
    let mut lines: Vec<String> = meas.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = lines[4].split(',').map(str::to_string).collect();
    let z: f64 = cells.last().unwrap().parse().unwrap();
    *cells.last_mut().unwrap() = format!("{}", z + 5.0);
    lines[4] = cells.join(",");
    std::fs::write(p("outlier.csv"), lines.join("\n") + "\n").unwrap();
    let out = armcal()
        .arg("identify")
        .arg("--robot")
        .arg(&robot)
        .arg("--data")
        .arg(p("outlier.csv"))
        .args(["--robust", "tukey", "--json", "--report"])
        .arg(p("report.html"))
        .assert()
        .success();
    let doc = json(&out.get_output().stdout);
    let worst = doc["robust"]["downweighted"]
        .as_array()
        .unwrap()
        .iter()
        .min_by(|a, b| a["weight"].as_f64().unwrap().total_cmp(&b["weight"].as_f64().unwrap()))
        .unwrap()
        .clone();
    assert_eq!(worst["pose"], 4, "{doc}");
    assert!(worst["weight"].as_f64().unwrap() < 0.05);
    let html = std::fs::read_to_string(p("report.html")).unwrap();
    // The one report of every robot: its sections, with the spatial arm's residuals per
    // pose, the parameters held at zero and the poses in three views.
    for section in [
        "Warnings",
        "Identified errors",
        "Correlation matrix",
        "Held at zero",
        "Residuals",
        "Before and after calibration",
        "The measured poses",
    ] {
        assert!(html.contains(section), "{section}");
    }
    assert_eq!(
        html.matches("<svg").count(),
        4,
        "correlation, residuals, before/after, poses"
    );
    // Compensation on the identified errors: a target the arm reaches.
    std::fs::write(p("targets.csv"), "x,y,z\n300,200,400\n-250,350,300\n").unwrap();
    let out = armcal()
        .arg("compensate")
        .arg("--robot")
        .arg(&robot)
        .arg("--errors")
        .arg(p("est.toml"))
        .arg("--targets")
        .arg(p("targets.csv"))
        .arg("--json")
        .assert()
        .success();
    let doc = json(&out.get_output().stdout);
    let commands = doc["commands"].as_array().unwrap();
    assert_eq!(commands.len(), 2);
    for c in commands {
        assert!(c["predicted_std"].as_f64().unwrap() > 0.0, "{c}");
    }
}

/// `evaluate --map` draws a planar arm's workspace: a spatial arm is refused before any
/// work, with what to give instead, and no file is written.
#[test]
fn evaluate_map_is_refused_for_a_spatial_arm() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.csv");
    armcal()
        .args(["plan", "--points", "30", "--method", "random", "--no-certificate", "-o"])
        .arg(&plan)
        .arg("--robot")
        .arg(example("ur5.toml"))
        .assert()
        .success();
    let out = armcal()
        .arg("evaluate")
        .arg("--robot")
        .arg(example("ur5.toml"))
        .arg("--plan")
        .arg(&plan)
        .arg("--map")
        .arg(dir.path().join("map.svg"))
        .assert()
        .code(2);
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(err.contains("--map") && err.contains("--test-poses"), "{err}");
    assert!(!dir.path().join("map.svg").exists());
}

#[test]
fn bad_urdf_exits_2_naming_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = std::fs::read_to_string(example("ur5.urdf")).unwrap().replace(
        "<axis xyz=\"0 0 1\"/>\n    <limit lower=\"-6.283185307179586\" upper=\"6.283185307179586\" effort=\"150\"",
        "<axis xyz=\"0 0 3\"/>\n    <limit lower=\"-6.283185307179586\" upper=\"6.283185307179586\" effort=\"150\"",
    );
    std::fs::write(dir.path().join("ur5.urdf"), urdf).unwrap();
    std::fs::write(dir.path().join("r.toml"), "urdf = \"ur5.urdf\"\ntip_link = \"tool0\"\n").unwrap();
    let out = armcal()
        .args(["plan", "--points", "30", "--robot"])
        .arg(dir.path().join("r.toml"))
        .assert()
        .code(2);
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(
        err.contains("ur5.urdf:16:") && err.contains("shoulder_pan_joint") && err.contains("has length 3"),
        "{err}"
    );
}

/// `identify --urdf-out` for a planar arm: the calibrated chain as URDF in metres
/// (`--urdf-unit mm`, the default), with the marker link.
#[test]
fn planar_identify_writes_a_calibrated_urdf() {
    let dir = tempfile::tempdir().unwrap();
    let robot = example("paper-4link.toml");
    let plan = dir.path().join("plan.csv");
    armcal()
        .arg("plan")
        .arg("--robot")
        .arg(&robot)
        .args(["--points", "12", "-o"])
        .arg(&plan)
        .assert()
        .success();
    let meas = dir.path().join("meas.csv");
    armcal()
        .arg("synth")
        .arg("--robot")
        .arg(&robot)
        .arg("--plan")
        .arg(&plan)
        .arg("--errors")
        .arg(example("paper-errors.toml"))
        .arg("-o")
        .arg(&meas)
        .assert()
        .success();
    let urdf = dir.path().join("cal.urdf");
    armcal()
        .arg("identify")
        .arg("--robot")
        .arg(&robot)
        .arg("--data")
        .arg(&meas)
        .arg("--urdf-out")
        .arg(&urdf)
        .assert()
        .success();
    let text = std::fs::read_to_string(&urdf).unwrap();
    assert!(text.contains("joint4") && text.contains("armcal_marker1"), "{text}");
}

/// A URDF chain that is model (1) runs the planar way (docs/spatial.md: "planar" in the table,
/// `"model": "planar"` in JSON, the planar files): a closed-form plan, noise-free
/// measurements `q1..q3,x,y`, exact identification of the errors, and a calibrated
/// URDF that is the user's own with the errors applied.
#[test]
fn planar_urdf_chain_runs_the_planar_way() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    let robot = example("planar3.toml");
    let out = armcal()
        .args(["plan", "--points", "12"])
        .arg("--robot")
        .arg(&robot)
        .arg("-o")
        .arg(p("plan.csv"))
        .assert()
        .success();
    let table = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(table.contains("planar3, planar, 3 links"), "{table}");
    std::fs::write(p("errors.toml"), "dl = [0.3, -0.2, 0.1]\ndq = [0.05, -0.04, 0.03]\n").unwrap();
    let meas = noise_free_synth(&robot, &p("plan.csv"), &p("errors.toml"));
    std::fs::write(p("meas.csv"), &meas).unwrap();
    assert!(meas.starts_with("q1,q2,q3,x,y"), "{meas}");
    let urdf_out = p("calibrated.urdf");
    let doc = identify_json(&robot, &p("meas.csv"), &["--urdf-out".as_ref(), urdf_out.as_os_str()]);
    assert_eq!(doc["model"], "planar");
    assert_eq!(doc["method"], "exact");
    for (k, (dl, dq)) in [(0.3, 0.05), (-0.2, -0.04), (0.1, 0.03)].into_iter().enumerate() {
        assert!((doc["dl"][k].as_f64().unwrap() - dl).abs() < 1e-9, "{doc}");
        assert!((doc["dq"][k].as_f64().unwrap() - dq).abs() < 1e-9, "{doc}");
    }
    let urdf = std::fs::read_to_string(p("calibrated.urdf")).unwrap();
    assert!(
        urdf.contains("\"shoulder\"") && urdf.contains("armcal_marker1"),
        "{urdf}"
    );
    // The calibrated URDF is planar too, through a joint map: its errors turned the
    // joints' origins, so its links are off +x at zero. Measured at its marker link, it
    // is the truth: noise-free data from it at the same readings are the measurements,
    // and identifying them on it finds no error.
    std::fs::write(
        p("calibrated.toml"),
        "urdf = \"calibrated.urdf\"\ntip_link = \"armcal_marker1\"\nsigma = 0.02\n[measure]\nkind = \"position\"\nmarkers = [[0.0, 0.0, 0.0]]\n",
    )
    .unwrap();
    std::fs::write(p("none.toml"), "dl = [0.0, 0.0, 0.0]\ndq = [0.0, 0.0, 0.0]\n").unwrap();
    let again = noise_free_synth(&p("calibrated.toml"), &p("plan.csv"), &p("none.toml"));
    let (a, b) = (csv_rows(&meas), csv_rows(&again));
    assert_eq!(a.len(), b.len());
    for (ra, rb) in a.iter().zip(&b) {
        for (x, y) in ra.iter().zip(rb) {
            assert!((x - y).abs() < 1e-9, "{ra:?} vs {rb:?}");
        }
    }
    let doc = identify_json(&p("calibrated.toml"), &p("meas.csv"), &[]);
    assert_eq!(doc["model"], "planar");
    for k in 0..3 {
        assert!(doc["dl"][k].as_f64().unwrap().abs() < 1e-9, "{doc}");
        assert!(doc["dq"][k].as_f64().unwrap().abs() < 1e-9, "{doc}");
    }
}

/// `identify --validate` on a spatial robot: the held-out errors of the nominal and the
/// calibrated model (the keys of `validation`, docs/formats.md), in the JSON and the table.
#[test]
fn spatial_identify_validates_on_held_out_poses() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    let robot = example("ur5.toml");
    for (name, m, seed) in [("plan.csv", "60", "1"), ("held.csv", "30", "2")] {
        armcal()
            .args([
                "plan",
                "--method",
                "random",
                "--no-certificate",
                "--points",
                m,
                "--seed",
                seed,
                "-o",
            ])
            .arg(p(name))
            .arg("--robot")
            .arg(&robot)
            .assert()
            .success();
    }
    for (plan, out, seed) in [("plan.csv", "meas.csv", "3"), ("held.csv", "held-meas.csv", "4")] {
        armcal()
            .args(["synth", "--seed", seed, "--plan"])
            .arg(p(plan))
            .arg("--errors")
            .arg(example("ur5-errors.toml"))
            .arg("-o")
            .arg(p(out))
            .arg("--robot")
            .arg(&robot)
            .assert()
            .success();
    }
    let run = |json: bool| {
        let mut c = armcal();
        c.args(["identify", "--data"])
            .arg(p("meas.csv"))
            .arg("--validate")
            .arg(p("held-meas.csv"))
            .arg("--robot")
            .arg(&robot);
        if json {
            c.arg("--json");
        }
        c.assert().success().get_output().stdout.clone()
    };
    let doc = json(&run(true));
    let v = &doc["validation"];
    assert_eq!(v["m"], 30);
    for key in ["rms", "max", "p95"] {
        assert!(v["nominal"][key].as_f64().unwrap() > v["calibrated"][key].as_f64().unwrap());
    }
    assert!(v["improvement_percent"].as_f64().unwrap() > 80.0, "{v}");
    let table = String::from_utf8(run(false)).unwrap();
    assert!(table.contains("Validation on 30 held-out poses"), "{table}");
}

/// `plan --target-dl-std/--target-dtheta-std` on a spatial robot chooses M, and
/// `synth --json`, `evaluate --svg` and `compensate --tolerance` apply to it.
#[test]
fn spatial_target_synth_json_svg_and_tolerance() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    let robot = example("ur5.toml");
    let out = armcal()
        .args([
            "plan",
            "--target-dl-std",
            "0.05",
            "--target-dtheta-std",
            "0.02",
            "--starts",
            "1",
            "-o",
        ])
        .arg(p("plan.csv"))
        .arg("--robot")
        .arg(&robot)
        .assert()
        .success();
    let table = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    assert!(table.contains("poses reach the target accuracy"), "{table}");
    let out = armcal()
        .args(["synth", "--json", "--sigma", "0", "--plan"])
        .arg(p("plan.csv"))
        .arg("--errors")
        .arg(example("ur5-errors.toml"))
        .arg("--robot")
        .arg(&robot)
        .assert()
        .success();
    let doc = json(&out.get_output().stdout);
    assert_eq!(doc["model"], "spatial");
    assert_eq!(doc["header"][6], "x1");
    let rows = doc["measurements"].as_array().unwrap();
    assert_eq!(rows.len(), doc["m"].as_u64().unwrap() as usize);
    armcal()
        .args(["evaluate", "--plan"])
        .arg(p("plan.csv"))
        .arg("--svg")
        .arg(p("plan.svg"))
        .arg("--robot")
        .arg(&robot)
        .assert()
        .success();
    assert!(std::fs::read_to_string(p("plan.svg")).unwrap().contains("<svg"));
    // Targets: the marker positions of the first three measured poses.
    let targets: String = std::iter::once("x,y,z\n".to_string())
        .chain(rows.iter().take(3).map(|r| format!("{},{},{}\n", r[6], r[7], r[8])))
        .collect();
    std::fs::write(p("targets.csv"), targets).unwrap();
    let out = armcal()
        .args(["compensate", "--json", "--tolerance", "0.001", "--errors"])
        .arg(example("ur5-errors.toml"))
        .arg("--targets")
        .arg(p("targets.csv"))
        .arg("--robot")
        .arg(&robot)
        .assert()
        .success();
    assert_eq!(json(&out.get_output().stdout)["k"], 3);
    armcal()
        .args(["compensate", "--tolerance", "-1", "--errors"])
        .arg(example("ur5-errors.toml"))
        .arg("--targets")
        .arg(p("targets.csv"))
        .arg("--robot")
        .arg(&robot)
        .assert()
        .code(2);
}

/// `examples/wall2.toml`, a 2R arm about the base +y axis, is planar in the (x, z)
/// plane: its measurements' x and y columns are the base x and z, checked against the
/// forward kinematics by hand (a turn q about +y takes +x to (cos q, 0, −sin q)), and
/// errors in the readings' terms come back from data made with them.
#[test]
fn an_arm_on_a_wall_is_planar_in_the_xz_plane() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    let robot = example("wall2.toml");
    let out = armcal()
        .args(["plan", "--points", "8", "--robot"])
        .arg(&robot)
        .arg("-o")
        .arg(p("plan.csv"))
        .assert()
        .success();
    assert!(String::from_utf8_lossy(&out.get_output().stdout).contains("wall2, planar, 2 links"));
    for (name, errors) in [
        ("none.toml", "dl = [0.0, 0.0]\ndq = [0.0, 0.0]\n"),
        ("some.toml", "dl = [0.4, -0.3]\ndq = [0.05, -0.02]\n"),
    ] {
        std::fs::write(p(name), errors).unwrap();
    }
    let nominal = noise_free_synth(&robot, &p("plan.csv"), &p("none.toml"));
    assert!(nominal.starts_with("q1,q2,x,y"), "{nominal}");
    for v in csv_rows(&nominal) {
        let (q1, q12) = (v[0].to_radians(), (v[0] + v[1]).to_radians());
        let x = 400.0 * q1.cos() + 300.0 * q12.cos();
        let z = -400.0 * q1.sin() - 300.0 * q12.sin();
        assert!(
            (v[2] - x).abs() < 1e-9 && (v[3] - z).abs() < 1e-9,
            "{v:?}: want {x}, {z}"
        );
    }
    std::fs::write(p("meas.csv"), noise_free_synth(&robot, &p("plan.csv"), &p("some.toml"))).unwrap();
    let urdf_out = p("calibrated.urdf");
    let doc = identify_json(&robot, &p("meas.csv"), &["--urdf-out".as_ref(), urdf_out.as_os_str()]);
    assert_eq!(doc["model"], "planar");
    for (k, (dl, dq)) in [(0.4, 0.05), (-0.3, -0.02)].into_iter().enumerate() {
        assert!((doc["dl"][k].as_f64().unwrap() - dl).abs() < 1e-9, "{doc}");
        assert!((doc["dq"][k].as_f64().unwrap() - dq).abs() < 1e-9, "{doc}");
    }
    assert!(std::fs::read_to_string(p("calibrated.urdf"))
        .unwrap()
        .contains("armcal_marker1"));
}

/// A payload per pose from the command line (docs/formats.md "Joint compliance"): `plan
/// --payloads 0,7` writes a `payload` column using both, `synth` keeps it, and
/// `identify` of those files estimates the stiffness k_J that one payload cannot
/// (noise-free, to 1e-6 µrad/(N·m)), with no `compliance_payload` warning.
#[test]
fn payloads_chosen_by_plan_go_through_synth_and_identify() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    let text = std::fs::read_to_string(example("lrmate200id.toml"))
        .unwrap()
        .replace(
            "urdf = \"lrmate200id.urdf\"",
            &format!("urdf = {:?}", example("lrmate200id.urdf").display().to_string()),
        )
        .replacen("\n[[coupling]]\n", "\ncompliance = [\"joint_2\"]\n\n[[coupling]]\n", 1);
    std::fs::write(p("lr.toml"), text).unwrap();
    armcal()
        .args([
            "plan",
            "--points",
            "40",
            "--starts",
            "2",
            "--no-certificate",
            "--payloads",
            "0,7",
            "--robot",
        ])
        .arg(p("lr.toml"))
        .arg("-o")
        .arg(p("plan.csv"))
        .assert()
        .success();
    let plan = std::fs::read_to_string(p("plan.csv")).unwrap();
    assert!(plan.starts_with("q1,q2,q3,q4,q5,q6,payload\n"), "{plan}");
    let payloads: Vec<f64> = csv_rows(&plan).iter().map(|r| r[6]).collect();
    assert!(payloads.contains(&0.0) && payloads.contains(&7.0), "{payloads:?}");
    std::fs::write(
        p("truth.toml"),
        "[errors]\nk_joint_2 = 60.0\nc_joint_2_tip = 3.0\nd_q_joint_3 = 0.01\n",
    )
    .unwrap();
    let data = noise_free_synth(&p("lr.toml"), &p("plan.csv"), &p("truth.toml"));
    assert!(data.starts_with("q1,q2,q3,q4,q5,q6,payload,x1,"), "{data}");
    std::fs::write(p("data.csv"), &data).unwrap();
    let doc = identify_json(&p("lr.toml"), &p("data.csv"), &[]);
    let k = doc["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .find(|q| q["name"] == "k_joint_2")
        .expect("k_joint_2 is identified");
    assert!((k["estimate"].as_f64().unwrap() - 60.0).abs() < 1e-6, "{k}");
    assert!(doc["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .all(|w| w["kind"] != "compliance_payload"));
}
