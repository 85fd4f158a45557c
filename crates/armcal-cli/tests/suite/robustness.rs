//! No lost data: interrupted runs leave no partial output, an existing output file is
//! replaced only by a complete new one; degenerate numerics get a clear answer.

use std::fs;
use std::process::{Command as Proc, Stdio};
use std::time::Duration;

use assert_cmd::cargo::cargo_bin;
use assert_cmd::Command;
use predicates::prelude::*;

/// User + system CPU seconds of a running process (Linux `/proc/PID/stat`).
fn cpu_seconds(pid: u32) -> f64 {
    let stat = fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    // Fields after the parenthesised command name: state is field 3, utime 14, stime 15.
    let rest = stat.rsplit_once(')').map_or("", |(_, r)| r);
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|v| v.parse::<f64>().ok()).unwrap_or(0.0);
    // /proc reports clock ticks of USER_HZ, which the kernel ABI fixes at 100.
    (ticks(11) + ticks(12)) / 100.0
}

/// Sends SIGINT once the child has computed for `cpu` seconds of CPU time: a condition
/// on the child's own progress, not a sleep that a slow machine could outrun.
fn sigint_after(mut cmd: Proc, cpu: Duration) -> i32 {
    let mut child = cmd.stdout(Stdio::null()).stderr(Stdio::piped()).spawn().unwrap();
    while cpu_seconds(child.id()) < cpu.as_secs_f64() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the command ended before it was interrupted"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let st = Proc::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(st.success());
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    out.status.code().unwrap_or(-1)
}

#[test]
fn interrupted_reproduce_leaves_no_partial_output() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("rep");
    let mut cmd = Proc::new(cargo_bin("armcal"));
    cmd.args(["reproduce", "--trials", "3000000", "--out"]).arg(&out);
    let code = sigint_after(cmd, Duration::from_millis(500));
    assert_eq!(code, 130, "interrupted runs exit with 128 + SIGINT");
    let files: Vec<_> = fs::read_dir(&out)
        .map(|r| r.filter_map(|e| e.ok()).collect())
        .unwrap_or_default();
    assert!(files.is_empty(), "an interrupted reproduce wrote {} files", files.len());
}

#[test]
fn interrupted_simulate_exits_130() {
    let d = tempfile::tempdir().unwrap();
    fs::write(
        d.path().join("r.toml"),
        "lengths = [260.0, 180.0, 120.0, 100.0]\nsigma = 0.1\n",
    )
    .unwrap();
    fs::write(
        d.path().join("e.toml"),
        "dl = [1.5, -0.6, -0.4, 0.7]\ndq = [0.5, -0.5, 0.7, -0.3]\n",
    )
    .unwrap();
    let mut plan = String::from("q1,q2,q3,q4\n");
    for p in 1..=20 {
        let a = 18.0 * p as f64;
        plan.push_str(&format!("0,{a},{a},{a}\n"));
    }
    fs::write(d.path().join("p.csv"), plan).unwrap();
    let mut cmd = Proc::new(cargo_bin("armcal"));
    cmd.current_dir(d.path()).args([
        "simulate",
        "--robot",
        "r.toml",
        "--plan",
        "p.csv",
        "--errors",
        "e.toml",
        "--trials",
        "100000000",
        "--method",
        "iterative",
    ]);
    assert_eq!(sigint_after(cmd, Duration::from_millis(500)), 130);
}

#[test]
fn an_existing_output_is_replaced_only_by_a_complete_new_one() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    fs::write(p.join("r.toml"), "lengths = [260.0, 180.0]\nsigma = 0.1\n").unwrap();
    fs::write(p.join("bad.csv"), "q1,q2,x,y\n0,0,440,0\n").unwrap();
    fs::write(
        p.join("good.csv"),
        "q1,q2,x,y\n0,0,440,0\n0,90,260,180\n0,180,80,0\n90,90,-180,260\n",
    )
    .unwrap();
    let out = p.join("errors.toml");
    fs::write(&out, "previous result\n").unwrap();
    Command::cargo_bin("armcal")
        .unwrap()
        .current_dir(p)
        .args([
            "identify",
            "--robot",
            "r.toml",
            "--data",
            "bad.csv",
            "--output",
            "errors.toml",
        ])
        .assert()
        .code(1);
    assert_eq!(
        fs::read_to_string(&out).unwrap(),
        "previous result\n",
        "a failed run keeps the old file"
    );
    Command::cargo_bin("armcal")
        .unwrap()
        .current_dir(p)
        .args([
            "identify",
            "--robot",
            "r.toml",
            "--data",
            "good.csv",
            "--output",
            "errors.toml",
        ])
        .assert()
        .success();
    let text = fs::read_to_string(&out).unwrap();
    assert!(text.contains("dl = [") && text.contains("dq = ["), "{text}");
    let leftovers = fs::read_dir(p)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .count();
    assert_eq!(leftovers, 0);
}

#[test]
fn nearly_singular_plans_exit_1_with_an_explanation() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path();
    fs::write(p.join("r.toml"), "lengths = [260.0, 180.0]\nsigma = 0.1\n").unwrap();
    // Four poses whose q2 differ by 1e-5 degrees: G has a condition number near 1e15.
    let mut data = String::from("q1,q2,x,y\n");
    for k in 0..4 {
        let q2: f64 = 30.0 + 1e-5 * k as f64;
        let t = q2.to_radians();
        data.push_str(&format!("0,{q2},{},{}\n", 260.0 + 180.0 * t.cos(), 180.0 * t.sin()));
    }
    fs::write(p.join("d.csv"), data).unwrap();
    Command::cargo_bin("armcal")
        .unwrap()
        .current_dir(p)
        .args(["identify", "--robot", "r.toml", "--data", "d.csv"])
        .assert()
        .code(1)
        .stderr(predicate::str::contains("nearly degenerate").and(predicate::str::contains("condition number")));
}

#[test]
fn interrupted_certificate_exits_130_with_no_output() {
    // A 12-link arm at ±60°: the certificate runs for seconds; Ctrl-C ends it.
    let d = tempfile::tempdir().unwrap();
    fs::write(
        d.path().join("r.toml"),
        "lengths = [100,90,80,70,60,50,40,30,20,10,8,6]\njoint_min = [-180,-60,-60,-60,-60,-60,-60,-60,-60,-60,-60,-60]\njoint_max = [180,60,60,60,60,60,60,60,60,60,60,60]\nsigma = 0.1\n",
    )
    .unwrap();
    let mut cmd = Proc::new(cargo_bin("armcal"));
    cmd.current_dir(d.path()).args([
        "plan", "--robot", "r.toml", "--points", "12", "--output", "p.csv", "--svg", "p.svg",
    ]);
    let code = sigint_after(cmd, Duration::from_millis(1500));
    assert_eq!(code, 130);
    let files: Vec<_> = fs::read_dir(d.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name())
        .collect();
    assert_eq!(
        files,
        vec![std::ffi::OsString::from("r.toml")],
        "no output, no temporary file"
    );
}

#[test]
fn interrupted_spatial_design_exits_130_with_no_output() {
    // The UR5's continuous design with many starts runs for seconds; Ctrl-C ends the
    // exchange (it polls the flag at every pose of every sweep).
    let d = tempfile::tempdir().unwrap();
    let robot = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/ur5.toml");
    let mut cmd = Proc::new(cargo_bin("armcal"));
    cmd.current_dir(d.path())
        .args(["plan", "--robot"])
        .arg(&robot)
        .args(["--points", "300", "--starts", "40", "--output", "p.csv"]);
    assert_eq!(sigint_after(cmd, Duration::from_millis(1500)), 130);
    assert_eq!(
        fs::read_dir(d.path()).unwrap().count(),
        0,
        "no output, no temporary file"
    );
}
