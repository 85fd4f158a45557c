//! Every reachable target compensated, and every output honest: one test per defect a
//! new user hit (each failed before its fix).

use std::fs;
use std::path::{Path, PathBuf};

use assert_cmd::Command;
use serde_json::Value;

fn armcal() -> Command {
    Command::cargo_bin("armcal").unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    fs::write(&p, text).unwrap();
    p
}

fn run(args: &[&str]) -> (i32, String, String) {
    let o = armcal().args(args).output().unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The files in a folder (temporary files included), sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

const ROBOT4: &str = "lengths = [260.0, 180.0, 120.0, 100.0]\nsigma = 0.1\n";
/// The paper's errors.
const ERRORS4: &str = "dl = [1.5, -0.6, -0.4, 0.7]\ndq = [0.5, -0.5, 0.7, -0.3]\n";
/// The two-level plan of 8 poses (efficiency 1 for 4 links).
const PLAN8: &str = "q1,q2,q3,q4\n0,-90,-90,-90\n0,90,90,-90\n0,-90,90,90\n0,90,-90,90\n0,-90,-90,90\n0,90,90,90\n0,-90,90,-90\n0,90,-90,-90\n";

#[test]
fn compensate_solves_the_reachable_targets_of_the_issue() {
    let t = tempfile::tempdir().unwrap();
    let arm = write(t.path(), "arm.toml", "lengths = [150.0, 130.0, 120.0]\nsigma = 0.1\n");
    let err = write(t.path(), "err.toml", "dl = [0.7, 0.7, -0.8]\ndq = [-0.2, 0.14, 0.19]\n");
    let tgt = write(t.path(), "tgt.csv", "x,y\n-200,30\n-250,200\n");
    let (code, out, e) = run(&[
        "compensate",
        "--robot",
        s(&arm),
        "--errors",
        s(&err),
        "--targets",
        s(&tgt),
        "--json",
    ]);
    assert_eq!(code, 0, "{e}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["unreachable"], 0);
    for c in v["commands"].as_array().unwrap() {
        assert!(c["residual"].as_f64().unwrap() < 1e-9 * 400.0);
    }
    // --tolerance is a length; a negative one is a range error, not clap's confusion.
    let (code, _, e) = run(&[
        "compensate",
        "--robot",
        s(&arm),
        "--errors",
        s(&err),
        "--targets",
        s(&tgt),
        "--tolerance",
        "-1",
    ]);
    assert_eq!(code, 2);
    assert!(e.contains("tolerance"), "{e}");
    // A 1-link arm off its circle: the reason is the radius, not the joint limits.
    let one = write(t.path(), "one.toml", "lengths = [100.0]\n");
    let e1 = write(t.path(), "e1.toml", "dl = [0.0]\ndq = [0.0]\n");
    let t1 = write(t.path(), "t1.csv", "x,y\n50,0\n");
    let (code, _, e) = run(&[
        "compensate",
        "--robot",
        s(&one),
        "--errors",
        s(&e1),
        "--targets",
        s(&t1),
    ]);
    assert_eq!(code, 1);
    assert!(e.contains("inner radius") && !e.contains("joint limits reaches"), "{e}");
}

#[test]
fn failed_commands_leave_no_file_of_any_kind() {
    let t = tempfile::tempdir().unwrap();
    let robot = write(t.path(), "r.toml", ROBOT4);
    // plan: 3 random poses cannot identify a 4-link arm.
    let (code, _, e) = run(&[
        "plan",
        "--robot",
        s(&robot),
        "--points",
        "3",
        "--method",
        "random",
        "--svg",
        s(&t.path().join("p.svg")),
        "--output",
        s(&t.path().join("p.csv")),
    ]);
    assert_eq!(code, 1, "{e}");
    assert_eq!(listing(t.path()), vec!["r.toml"]);
    // evaluate --svg on a plan that does not identify.
    let bad = write(t.path(), "bad.csv", "q1,q2,q3,q4\n0,10,20,30\n0,40,50,60\n");
    let (code, _, _) = run(&[
        "evaluate",
        "--robot",
        s(&robot),
        "--plan",
        s(&bad),
        "--svg",
        s(&t.path().join("e.svg")),
    ]);
    assert_eq!(code, 1);
    assert!(!t.path().join("e.svg").exists());
    // identify: the report is not left behind when the errors file cannot be written.
    let plan = write(t.path(), "plan.csv", PLAN8);
    let errs = write(t.path(), "errs.toml", ERRORS4);
    let meas = t.path().join("meas.csv");
    let (code, _, e) = run(&[
        "synth",
        "--robot",
        s(&robot),
        "--plan",
        s(&plan),
        "--errors",
        s(&errs),
        "--output",
        s(&meas),
    ]);
    assert_eq!(code, 0, "{e}");
    let before = listing(t.path());
    let (code, _, _) = run(&[
        "identify",
        "--robot",
        s(&robot),
        "--data",
        s(&meas),
        "--report",
        s(&t.path().join("r.html")),
        "--output",
        "/nonexistent/x.toml",
    ]);
    assert_eq!(code, 2);
    assert_eq!(listing(t.path()), before);
}

#[test]
fn one_verdict_for_degenerate_plans_and_zeros_printed_as_zeros() {
    let t = tempfile::tempdir().unwrap();
    let robot = write(t.path(), "r.toml", ROBOT4);
    let mut csv = String::from("q1,q2,q3,q4\n");
    for i in 0..10 {
        let j = 1e-9 * i as f64;
        csv.push_str(&format!("{j},{},{},{}\n", 30.0 + j, 30.0 - j, 30.0 + 2.0 * j));
    }
    let plan = write(t.path(), "deg.csv", &csv);
    let (code, out, e) = run(&["evaluate", "--robot", s(&robot), "--plan", s(&plan), "--json"]);
    assert_eq!(code, 1, "{e}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["identifiable"], false);
    assert!(v["reason"].as_str().is_some());
    // A plan that does not identify: efficiency and det D′ are exactly 0, not 8e-47.
    let bad = write(t.path(), "bad.csv", "q1,q2,q3,q4\n0,10,20,30\n0,40,50,60\n");
    let (_, out, _) = run(&["evaluate", "--robot", s(&robot), "--plan", s(&bad), "--json"]);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["d_efficiency"].as_f64(), Some(0.0));
    assert_eq!(v["det_d"].as_f64(), Some(0.0));
    let (_, out, _) = run(&["evaluate", "--robot", s(&robot), "--plan", s(&bad)]);
    assert!(
        !out.contains("e-4") && !out.contains("-0\n") && out.contains("are 0"),
        "{out}"
    );
}

#[test]
fn sigma_under_a_noise_model_scales_the_device_and_labels_say_so() {
    let t = tempfile::tempdir().unwrap();
    let robot = write(
        t.path(),
        "n.toml",
        "lengths = [260.0, 180.0, 120.0, 100.0]\n[noise]\ncovariance = [[0.04, 0.0], [0.0, 0.01]]\n",
    );
    let mut csv = String::from("q1,q2,q3,q4\n");
    for p in 1..=12 {
        let a = 360.0 * p as f64 / 12.0;
        csv.push_str(&format!("0,{a},{a},{a}\n"));
    }
    let plan = write(t.path(), "p.csv", &csv);
    let get = |extra: &[&str]| -> Value {
        let mut a = vec!["evaluate", "--robot", s(&robot), "--plan", s(&plan), "--json"];
        a.extend_from_slice(extra);
        let (code, out, e) = run(&a);
        assert_eq!(code, 0, "{e}");
        serde_json::from_str(&out).unwrap()
    };
    let base = get(&[]);
    let half = get(&["--sigma", "0.5"]);
    // Device σ = √((0.04 + 0.01)/2); --sigma 0.5 scales the covariance, so every
    // standard error scales by 0.5/σ.
    let sd = (0.025f64).sqrt();
    assert!((base["predicted"]["sigma"].as_f64().unwrap() - sd).abs() < 1e-12);
    assert_eq!(base["predicted"]["noise"]["kind"], "noise-table");
    let r = half["predicted"]["dl_std"][0].as_f64().unwrap() / base["predicted"]["dl_std"][0].as_f64().unwrap();
    assert!((r - 0.5 / sd).abs() < 1e-9, "ratio {r}");
    let (_, out, _) = run(&["evaluate", "--robot", s(&robot), "--plan", s(&plan)]);
    assert!(out.contains("[noise] model") && !out.contains("σ²(ΣJᵀJ)⁻¹"), "{out}");
    // plan without any sigma designs, and does not pretend σ = 1.
    let bare = write(t.path(), "b.toml", "lengths = [260.0, 180.0, 120.0, 100.0]\n");
    let (code, out, _) = run(&["plan", "--robot", s(&bare), "--points", "8"]);
    assert_eq!(code, 0);
    assert!(!out.contains("σ = 1") && out.contains("No predicted accuracy"), "{out}");
    let (_, out, _) = run(&["plan", "--robot", s(&bare), "--points", "8", "--json"]);
    let v: Value = serde_json::from_str(&out).unwrap();
    assert!(v["predicted"].is_null());
}

#[test]
fn evaluate_refuses_poses_outside_the_field_of_view() {
    let t = tempfile::tempdir().unwrap();
    let robot = write(
        t.path(),
        "r.toml",
        "lengths = [260.0, 180.0, 120.0, 100.0]\nsigma = 0.1\n[region]\nx = [0.0, 700.0]\ny = [0.0, 700.0]\n",
    );
    let plan = write(
        t.path(),
        "p.csv",
        "q1,q2,q3,q4\n0,0,0,0\n180,0,0,0\n90,90,90,90\n45,10,10,10\n",
    );
    let (code, _, e) = run(&["evaluate", "--robot", s(&robot), "--plan", s(&plan)]);
    assert_eq!(code, 2);
    assert!(e.contains(":3:") && e.contains("outside the [region]"), "{e}");
}

#[test]
fn bad_inputs_are_refused_and_explained_once() {
    let t = tempfile::tempdir().unwrap();
    let plan = write(t.path(), "p.csv", "q1,q2,q3,q4\n0,90,90,90\n");
    let check = |name: &str, robot: &str, errors: Option<&str>, want: &str| {
        let r = write(t.path(), &format!("{name}.toml"), robot);
        let (code, _, e) = match errors {
            None => run(&["evaluate", "--robot", s(&r), "--plan", s(&plan)]),
            Some(et) => {
                let ef = write(t.path(), &format!("{name}-e.toml"), et);
                let tg = write(t.path(), "t.csv", "x,y\n300,300\n");
                run(&["compensate", "--robot", s(&r), "--errors", s(&ef), "--targets", s(&tg)])
            }
        };
        assert_eq!(code, 2, "{name}: {e}");
        assert!(e.contains(want), "{name}: {e}");
    };
    check(
        "shape",
        "lengths = [1.0, 1.0, 1.0, 1.0]\n[noise]\ncovariance = [[0.01,0],[0,0.01],[1,1]]\n",
        None,
        "2×2",
    );
    check(
        "notpd",
        "lengths = [1.0, 1.0, 1.0, 1.0]\n[noise]\ncovariance = [[1.0,2.0],[2.0,1.0]]\n",
        None,
        "positive definite",
    );
    check("type", "lengths = \"260,180,120,100\"\n", None, "`lengths`");
    check(
        "dup",
        "lengths = [1.0]\nlengths = [2.0]\n",
        None,
        "duplicate key `lengths`",
    );
    let r4 = "lengths = [100.0, 100.0]\nsigma = 0.1\n";
    check("dl", r4, Some("dl = [-300.0, 0.0]\ndq = [0.0, 0.0]\n"), "dl[1]");
    check("dq", r4, Some("dl = [0.0, 0.0]\ndq = [400.0, 0.0]\n"), "dq[1]");
    let cov = |m: &str| format!("dl = [0.0, 0.0]\ndq = [0.0, 0.0]\ncovariance = {m}\n");
    check(
        "negdiag",
        r4,
        Some(&cov("[[-1.0,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]")),
        "negative variance",
    );
    check(
        "notpsd",
        r4,
        Some(&cov("[[1.0,2,0,0],[2,1,0,0],[0,0,1,0],[0,0,0,1]]")),
        "positive semi-definite",
    );
    // A missing file is said once.
    let (code, _, e) = run(&["evaluate", "--robot", "/nonexistent.toml", "--plan", s(&plan)]);
    assert_eq!(code, 2);
    assert_eq!(e.matches("No such file").count(), 1, "{e}");
    // Negative numbers get a range error.
    let robot = write(t.path(), "ok.toml", ROBOT4);
    for args in [
        ["--points", "8", "--sigma", "-1"],
        ["--points", "-3", "--sigma", "0.1"],
        ["--points", "8", "--seed", "-1"],
    ] {
        let flag = args[2];
        let mut a = vec!["plan", "--robot", s(&robot)];
        a.extend_from_slice(&args);
        let (code, _, e) = run(&a);
        assert_eq!(code, 2);
        assert!(
            e.contains("out of range") && !e.contains("unexpected argument"),
            "{flag}: {e}"
        );
    }
    // Conflicting options are refused, not silently dropped.
    let (code, _, e) = run(&["plan", "--robot", s(&robot), "--points", "8", "--target-dl-std", "0.01"]);
    assert_eq!(code, 2, "{e}");
    let (code, _, e) = run(&["plan", "--robot", s(&robot), "--points", "8", "--output", "-", "--json"]);
    assert_eq!(code, 2);
    assert!(e.contains("--json"), "{e}");
}

#[test]
fn synth_takes_json() {
    let t = tempfile::tempdir().unwrap();
    let robot = write(t.path(), "r.toml", ROBOT4);
    let plan = write(t.path(), "p.csv", "q1,q2,q3,q4\n0,90,90,90\n0,-90,90,-90\n");
    let errs = write(t.path(), "e.toml", ERRORS4);
    let (code, out, e) = run(&[
        "synth",
        "--robot",
        s(&robot),
        "--plan",
        s(&plan),
        "--errors",
        s(&errs),
        "--json",
    ]);
    assert_eq!(code, 0, "{e}");
    let v: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["measurements"].as_array().unwrap().len(), 2);
    assert_eq!(v["measurements"][0].as_array().unwrap().len(), 6);
}

#[test]
fn small_units_keep_their_digits() {
    // The paper's arm in metres: Δl2 = −0.0006 m with a standard error near 4e-5 m.
    let t = tempfile::tempdir().unwrap();
    let robot = write(
        t.path(),
        "m.toml",
        "lengths = [0.26, 0.18, 0.12, 0.10]\nsigma = 0.0001\n",
    );
    let plan = write(t.path(), "p.csv", PLAN8);
    let errs = write(
        t.path(),
        "e.toml",
        "dl = [0.0015, -0.0006, -0.0004, 0.0007]\ndq = [0.5, -0.5, 0.7, -0.3]\n",
    );
    let meas = t.path().join("meas.csv");
    assert_eq!(
        run(&[
            "synth",
            "--robot",
            s(&robot),
            "--plan",
            s(&plan),
            "--errors",
            s(&errs),
            "--seed",
            "7",
            "--output",
            s(&meas)
        ])
        .0,
        0
    );
    let (code, out, e) = run(&["identify", "--robot", s(&robot), "--data", s(&meas)]);
    assert_eq!(code, 0, "{e}");
    let line = out.lines().find(|l| l.starts_with("Δl2")).unwrap();
    // Seven decimals: the third significant digit of a 3.7e-5 standard error.
    let est = line.split_whitespace().nth(2).unwrap();
    assert!(est.len() >= "-0.0005736".len(), "{line}");
    assert!(!e.contains("0.0000 is outside"), "{e}");
}

#[test]
fn the_annulus_is_exact_and_large_plans_are_decimated() {
    let t = tempfile::tempdir().unwrap();
    let robot = write(
        t.path(),
        "s.toml",
        "lengths = [260.0, 180.0, 120.0, 100.0]\njoint_min = [-180, -60, -60, -60]\njoint_max = [180, 60, 60, 60]\nsigma = 0.1\n",
    );
    let svg = t.path().join("p.svg");
    let (code, _, e) = run(&[
        "plan",
        "--robot",
        s(&robot),
        "--points",
        "20",
        "--no-certificate",
        "--svg",
        s(&svg),
    ]);
    assert_eq!(code, 0, "{e}");
    let text = fs::read_to_string(&svg).unwrap();
    // The radii from a 2° grid over q2..q4 (corners included), computed here
    // independently: sampling could only approach them from inside.
    let l = [260.0f64, 180.0, 120.0, 100.0];
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for a in (-60..=60).step_by(2) {
        for b in (-60..=60).step_by(2) {
            for c in (-60..=60).step_by(2) {
                let th = [0.0, a as f64, (a + b) as f64, (a + b + c) as f64].map(f64::to_radians);
                let (x, y) = (0..4).fold((0.0, 0.0), |(x, y), k| (x + l[k] * th[k].cos(), y + l[k] * th[k].sin()));
                lo = lo.min(x.hypot(y));
                hi = hi.max(x.hypot(y));
            }
        }
    }
    let label = format!("{lo:.0} ≤ r ≤ {hi:.0}");
    assert!(text.contains(&label), "annulus label not exact");
    // 100 000 poses: the picture is decimated and says so.
    let mut csv = String::from("q1,q2,q3,q4\n");
    for p in 0..100_000 {
        let g = |k: usize| ((p * k) % 120) as f64 - 60.0;
        csv.push_str(&format!("{},{},{},{}\n", (p % 360) as i64 - 180, g(37), g(53), g(71)));
    }
    let big = write(t.path(), "big.csv", &csv);
    let svg2 = t.path().join("big.svg");
    let (code, _, e) = run(&["evaluate", "--robot", s(&robot), "--plan", s(&big), "--svg", s(&svg2)]);
    assert_eq!(code, 0, "{e}");
    let size = fs::metadata(&svg2).unwrap().len();
    assert!(size < 3_000_000, "plan SVG of {size} bytes");
    assert!(fs::read_to_string(&svg2).unwrap().contains("every 500th"));
}
