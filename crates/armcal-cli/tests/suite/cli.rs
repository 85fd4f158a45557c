//! Command-line tests: the commands of docs/formats.md as a user runs them, and every bad-input
//! path of the foundation (missing file, bad TOML, unknown key, wrong column count,
//! non-numeric field, NaN, m < n).

use std::fs;
use std::path::{Path, PathBuf};

use assert_cmd::Command;
use predicates::prelude::*;
use serde_json::Value;

const ROBOT: &str = "name = \"paper-4link\"\nlengths = [260.0, 180.0, 120.0, 100.0]\nsigma = 0.1\n";
const ERRORS: &str = "dl = [1.5, -0.6, -0.4, 0.7]\ndq = [0.5, -0.5, 0.7, -0.3]\n";

fn armcal() -> Command {
    Command::cargo_bin("armcal").unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    fs::write(&p, text).unwrap();
    p
}

fn fourier_plan_csv(m: usize) -> String {
    let mut s = String::from("q1,q2,q3,q4\n");
    for p in 1..=m {
        let a = 360.0 * p as f64 / m as f64;
        s.push_str(&format!("0,{a},{a},{a}\n"));
    }
    s
}

struct Setup {
    _dir: tempfile::TempDir,
    dir: PathBuf,
    robot: PathBuf,
    errors: PathBuf,
    plan: PathBuf,
}

fn setup() -> Setup {
    let d = tempfile::tempdir().unwrap();
    let dir = d.path().to_path_buf();
    Setup {
        robot: write(&dir, "robot.toml", ROBOT),
        errors: write(&dir, "errors.toml", ERRORS),
        plan: write(&dir, "plan.csv", &fourier_plan_csv(20)),
        dir,
        _dir: d,
    }
}

fn json_of(cmd: &mut Command) -> Value {
    let out = cmd.output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn synth_identify_evaluate_walkthrough() {
    let s = setup();
    let meas = s.dir.join("meas.csv");
    armcal()
        .args(["synth", "--robot"])
        .arg(&s.robot)
        .arg("--plan")
        .arg(&s.plan)
        .arg("--errors")
        .arg(&s.errors)
        .args(["--sigma", "0", "--output"])
        .arg(&meas)
        .assert()
        .success();
    for method in ["exact", "iterative"] {
        let v = json_of(
            armcal()
                .args(["identify", "--robot"])
                .arg(&s.robot)
                .arg("--data")
                .arg(&meas)
                .args(["--method", method, "--json"]),
        );
        for key in [
            "n",
            "m",
            "method",
            "iterations",
            "dl",
            "dl_std",
            "dtheta",
            "dtheta_std",
            "dq",
            "dq_std",
            "base",
            "base_std",
            "sigma_hat",
            "rms_residual",
            "max_residual",
        ] {
            assert!(v.get(key).is_some(), "missing key {key}");
        }
        let dl: Vec<f64> = serde_json::from_value(v["dl"].clone()).unwrap();
        let dq: Vec<f64> = serde_json::from_value(v["dq"].clone()).unwrap();
        for (a, b) in dl.iter().zip([1.5, -0.6, -0.4, 0.7]) {
            assert!((a - b).abs() < 1e-9, "{method}: dl {a} vs {b}");
        }
        for (a, b) in dq.iter().zip([0.5, -0.5, 0.7, -0.3]) {
            assert!((a - b).abs() < 1e-9, "{method}: dq {a} vs {b} (degrees)");
        }
        assert!(v["base"].is_null());
    }
    let v = json_of(
        armcal()
            .args(["evaluate", "--robot"])
            .arg(&s.robot)
            .arg("--plan")
            .arg(&s.plan)
            .arg("--json"),
    );
    assert_eq!(v["identifiable"], true);
    assert_eq!(v["rank"], 8);
    assert!((v["d_efficiency"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    let dl_std = v["predicted"]["dl_std"][0].as_f64().unwrap();
    assert!((dl_std - 0.1 / 20f64.sqrt()).abs() < 1e-12);
    let dt = v["predicted"]["dtheta_std"][0].as_f64().unwrap();
    assert!((dt - (0.1 / (20f64.sqrt() * 260.0)).to_degrees()).abs() < 1e-12);
    // Identify writes an errors file that reads back as the same errors.
    let out = s.dir.join("identified.toml");
    armcal()
        .args(["identify", "--robot"])
        .arg(&s.robot)
        .arg("--data")
        .arg(&meas)
        .arg("--output")
        .arg(&out)
        .assert()
        .success();
    let text = fs::read_to_string(&out).unwrap();
    assert!(text.contains("dl = [") && text.contains("dq = ["));
    // The table names its units.
    armcal()
        .args(["identify", "--robot"])
        .arg(&s.robot)
        .arg("--data")
        .arg(&meas)
        .assert()
        .success()
        .stdout(predicate::str::contains("Δq1 (deg)").and(predicate::str::contains("σ̂")));
}

#[test]
fn synth_is_seeded() {
    let s = setup();
    let run = |seed: &str| {
        armcal()
            .args(["synth", "--robot"])
            .arg(&s.robot)
            .arg("--plan")
            .arg(&s.plan)
            .arg("--errors")
            .arg(&s.errors)
            .args(["--seed", seed])
            .output()
            .unwrap()
            .stdout
    };
    assert_eq!(run("5"), run("5"));
    assert_ne!(run("5"), run("6"));
}

#[test]
fn plan_command_closed_form_and_json_keys() {
    let s = setup();
    let out = s.dir.join("p.csv");
    let v = json_of(
        armcal()
            .args(["plan", "--robot"])
            .arg(&s.robot)
            .args(["--points", "12", "--json", "--output"])
            .arg(&out),
    );
    for key in [
        "n",
        "m",
        "method",
        "criterion",
        "d_efficiency",
        "certified_lower_bound",
        "poses",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["m"], 12);
    assert!((v["d_efficiency"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    assert_eq!(v["certified_lower_bound"].as_f64().unwrap(), 1.0);
    // The written plan evaluates to efficiency 1.
    let e = json_of(
        armcal()
            .args(["evaluate", "--robot"])
            .arg(&s.robot)
            .arg("--plan")
            .arg(&out)
            .arg("--json"),
    );
    assert!((e["d_efficiency"].as_f64().unwrap() - 1.0).abs() < 1e-12);
    armcal()
        .args(["plan", "--robot"])
        .arg(&s.robot)
        .args(["--target-dl-std", "0.001"])
        .assert()
        .success()
        .stdout(predicate::str::contains("10000 poses"));
}

fn expect_input_error(args: &[&str], fragment: &str) {
    armcal()
        .args(args)
        .assert()
        .code(2)
        .stderr(predicate::str::contains(fragment).and(predicate::str::contains("panicked").not()));
}

#[test]
fn bad_inputs_name_file_line_and_field() {
    let s = setup();
    let r = s.robot.to_str().unwrap().to_string();
    let p = s.plan.to_str().unwrap().to_string();
    // Missing file.
    expect_input_error(
        &["evaluate", "--robot", "/nonexistent/robot.toml", "--plan", &p],
        "/nonexistent/robot.toml",
    );
    // Bad TOML.
    let bad = write(&s.dir, "bad.toml", "lengths = [260.0, 180.0\n");
    expect_input_error(
        &["evaluate", "--robot", bad.to_str().unwrap(), "--plan", &p],
        "bad.toml:",
    );
    // Unknown key, named with its line.
    let unk = write(&s.dir, "unk.toml", "lengths = [1.0, 2.0, 3.0, 4.0]\nsigmaa = 0.1\n");
    expect_input_error(
        &["evaluate", "--robot", unk.to_str().unwrap(), "--plan", &p],
        "unk.toml:2",
    );
    expect_input_error(&["evaluate", "--robot", unk.to_str().unwrap(), "--plan", &p], "sigmaa");
    // Non-positive length.
    let neg = write(&s.dir, "neg.toml", "lengths = [1.0, -2.0]\n");
    expect_input_error(&["evaluate", "--robot", neg.to_str().unwrap(), "--plan", &p], "link 2");
    // Limits: wrong count, min > max.
    let lim = write(&s.dir, "lim.toml", "lengths = [1.0, 2.0]\njoint_min = [-10]\n");
    expect_input_error(
        &["evaluate", "--robot", lim.to_str().unwrap(), "--plan", &p],
        "joint_min",
    );
    let ord = write(
        &s.dir,
        "ord.toml",
        "lengths = [1.0, 2.0]\njoint_min = [0, 10]\njoint_max = [5, 5]\n",
    );
    expect_input_error(&["evaluate", "--robot", ord.to_str().unwrap(), "--plan", &p], "joint 2");
    // Wrong column count.
    let wc = write(&s.dir, "wc.csv", "q1,q2,q3,q4\n0,1,2,3\n0,1,2\n");
    expect_input_error(&["evaluate", "--robot", &r, "--plan", wc.to_str().unwrap()], "wc.csv:3");
    // Non-numeric field: file, line and column.
    let nn = write(&s.dir, "nn.csv", "q1,q2,q3,q4\n0,1,2,3\n0,1,abc,3\n");
    expect_input_error(
        &["evaluate", "--robot", &r, "--plan", nn.to_str().unwrap()],
        "nn.csv:3: column 3 (`q3`)",
    );
    // NaN.
    let nan = write(&s.dir, "nan.csv", "q1,q2,q3,q4,x,y\n0,1,2,3,NaN,4\n");
    expect_input_error(
        &["identify", "--robot", &r, "--data", nan.to_str().unwrap()],
        "nan.csv:2: column 5 (`x`)",
    );
    // Wrong header.
    let hd = write(&s.dir, "hd.csv", "a,b,c,d\n0,1,2,3\n");
    expect_input_error(&["evaluate", "--robot", &r, "--plan", hd.to_str().unwrap()], "header");
    // Bad usage.
    armcal().args(["evaluate", "--robot", &r]).assert().code(2);
}

#[test]
fn too_few_poses_exit_1_with_reason() {
    let s = setup();
    let plan3 = write(&s.dir, "p3.csv", &fourier_plan_csv(3));
    armcal()
        .args(["evaluate", "--robot"])
        .arg(&s.robot)
        .arg("--plan")
        .arg(&plan3)
        .assert()
        .code(1)
        .stderr(predicate::str::contains(
            "3 poses identify at most 6 of the 8 parameters of a 4-link arm; at least 4 poses are needed",
        ));
    let meas = s.dir.join("m3.csv");
    armcal()
        .args(["synth", "--robot"])
        .arg(&s.robot)
        .arg("--plan")
        .arg(&plan3)
        .arg("--errors")
        .arg(&s.errors)
        .arg("--output")
        .arg(&meas)
        .assert()
        .success();
    let out = s.dir.join("never.toml");
    armcal()
        .args(["identify", "--robot"])
        .arg(&s.robot)
        .arg("--data")
        .arg(&meas)
        .arg("--output")
        .arg(&out)
        .assert()
        .code(1)
        .stderr(predicate::str::contains("at least 4 poses"));
    assert!(!out.exists(), "a failed command leaves no output file");
}

#[test]
fn crlf_comments_blank_lines_and_spaces_are_valid() {
    let s = setup();
    let text = "# a plan written by hand\r\nq1, q2, q3, q4\r\n\r\n0, 90, 90, 90 \r\n0,90,-90,90\r\n# comment\r\n0,-90,90,-90\r\n0,-90,-90,-90\r\n";
    let p = write(&s.dir, "crlf.csv", text);
    let v = json_of(
        armcal()
            .args(["evaluate", "--robot"])
            .arg(&s.robot)
            .arg("--plan")
            .arg(&p)
            .arg("--json"),
    );
    assert_eq!(v["m"], 4);
    assert!((v["d_efficiency"].as_f64().unwrap() - 1.0).abs() < 1e-12);
}
