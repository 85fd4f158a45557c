//! `compensate`, `identify --robust` and `identify --validate` from the command line.

use std::fs;

use assert_cmd::Command;
use predicates::prelude::*;
use serde_json::Value;

fn armcal() -> Command {
    Command::cargo_bin("armcal").unwrap()
}

#[test]
fn synth_identify_compensate_round_trip() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    fs::write(p.join("r.toml"), "lengths = [260.0, 180.0, 120.0]\nsigma = 0.1\n").unwrap();
    fs::write(p.join("e.toml"), "dl = [1.5, -0.6, -0.4]\ndq = [0.5, -0.5, 0.7]\n").unwrap();
    let run = |args: &[&str]| armcal().current_dir(p).args(args).assert().success();
    run(&["plan", "--robot", "r.toml", "--points", "12", "--output", "plan.csv"]);
    run(&[
        "synth", "--robot", "r.toml", "--plan", "plan.csv", "--errors", "e.toml", "--output", "m.csv",
    ]);
    run(&[
        "identify", "--robot", "r.toml", "--data", "m.csv", "--output", "id.toml",
    ]);
    assert!(fs::read_to_string(p.join("id.toml"))
        .unwrap()
        .contains("covariance = ["));
    fs::write(p.join("t.csv"), "x,y\n300,200\n-150,350\n").unwrap();
    let out = armcal()
        .current_dir(p)
        .args([
            "compensate",
            "--robot",
            "r.toml",
            "--errors",
            "id.toml",
            "--targets",
            "t.csv",
            "--output",
            "cmd.csv",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["unreachable"], 0);
    for c in v["commands"].as_array().unwrap() {
        assert!(c["predicted_std"].as_f64().unwrap() > 0.0);
        assert!(c["residual"].as_f64().unwrap() < 1e-9);
    }
    // The commands are a plan: measure them on the true arm and check the landing.
    run(&[
        "synth",
        "--robot",
        "r.toml",
        "--plan",
        "cmd.csv",
        "--errors",
        "e.toml",
        "--sigma",
        "0",
        "--output",
        "landed.csv",
    ]);
    let landed = fs::read_to_string(p.join("landed.csv")).unwrap();
    let rows: Vec<Vec<f64>> = landed
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    for (r, t) in rows.iter().zip([[300.0, 200.0], [-150.0, 350.0]]) {
        let err = (r[3] - t[0]).hypot(r[4] - t[1]);
        assert!(err < 0.5, "landed {err} from the target");
    }
}

#[test]
fn compensate_reports_unreachable_rows_and_exits_1() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    fs::write(p.join("r.toml"), "lengths = [260.0, 180.0]\n").unwrap();
    fs::write(p.join("e.toml"), "dl = [0.0, 0.0]\ndq = [0.0, 0.0]\n").unwrap();
    fs::write(p.join("t.csv"), "x,y\n300,200\n1000,0\n").unwrap();
    armcal()
        .current_dir(p)
        .args([
            "compensate",
            "--robot",
            "r.toml",
            "--errors",
            "e.toml",
            "--targets",
            "t.csv",
            "--output",
            "cmd.csv",
        ])
        .assert()
        .code(1)
        .stderr(predicate::str::contains(
            "t.csv: row 2: target (1000, 0) is unreachable",
        ));
    assert!(!p.join("cmd.csv").exists());
}

#[test]
fn robust_and_validate_flags() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    fs::write(p.join("r.toml"), "lengths = [260.0, 180.0, 120.0]\nsigma = 0.1\n").unwrap();
    fs::write(p.join("e.toml"), "dl = [1.5, -0.6, -0.4]\ndq = [0.5, -0.5, 0.7]\n").unwrap();
    let run = |args: &[&str]| armcal().current_dir(p).args(args).assert().success();
    run(&[
        "plan", "--robot", "r.toml", "--points", "30", "--method", "fourier", "--output", "plan.csv",
    ]);
    run(&[
        "synth", "--robot", "r.toml", "--plan", "plan.csv", "--errors", "e.toml", "--output", "m.csv",
    ]);
    run(&[
        "plan", "--robot", "r.toml", "--points", "25", "--method", "random", "--seed", "4", "--output", "v.csv",
    ]);
    run(&[
        "synth", "--robot", "r.toml", "--plan", "v.csv", "--errors", "e.toml", "--seed", "9", "--output", "vm.csv",
    ]);
    // A gross outlier in pose 5.
    let text = fs::read_to_string(p.join("m.csv")).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut f: Vec<String> = lines[5].split(',').map(String::from).collect();
    let x: f64 = f[3].parse().unwrap();
    f[3] = format!("{}", x + 8.0);
    lines[5] = f.join(",");
    fs::write(p.join("m.csv"), lines.join("\n") + "\n").unwrap();
    // Plain LS warns about σ̂ and the outlier; robust down-weights pose 5.
    armcal()
        .current_dir(p)
        .args(["identify", "--robot", "r.toml", "--data", "m.csv"])
        .assert()
        .success()
        .stderr(predicate::str::contains("outside the 99% interval").and(predicate::str::contains("pose 5")));
    let out = armcal()
        .current_dir(p)
        .args([
            "identify",
            "--robot",
            "r.toml",
            "--data",
            "m.csv",
            "--robust",
            "tukey",
            "--validate",
            "vm.csv",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["robust"]["downweighted"][0]["pose"], 5);
    assert!(v["validation"]["improvement_percent"].as_f64().unwrap() > 80.0);
    assert!(
        v["validation"]["calibrated"]["rms"].as_f64().unwrap() < v["validation"]["nominal"]["rms"].as_f64().unwrap()
    );
}
