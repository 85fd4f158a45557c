//! `armcal simulate` and `armcal reproduce` from the command line.

use std::fs;

use assert_cmd::Command;
use serde_json::Value;

fn armcal() -> Command {
    Command::cargo_bin("armcal").unwrap()
}

fn reproduce_json(threads: &str, dir: Option<&std::path::Path>) -> Vec<u8> {
    let mut c = armcal();
    c.env("RAYON_NUM_THREADS", threads)
        .args(["reproduce", "--trials", "400", "--random-plans", "300", "--json"]);
    if let Some(d) = dir {
        c.arg("--out").arg(d);
    }
    let out = c.output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    out.stdout
}

#[test]
fn reproduce_is_deterministic_across_thread_counts_and_writes_its_files() {
    let dir = tempfile::tempdir().unwrap();
    let a = reproduce_json("1", Some(dir.path()));
    let b = reproduce_json("2", None);
    assert_eq!(a, b, "the JSON output must not depend on the thread count");
    let v: Value = serde_json::from_slice(&a).unwrap();
    for key in ["trials", "seed", "table2", "table3", "fig1", "fig2", "errata"] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    let t3 = v["table3"].as_array().unwrap();
    assert_eq!(t3.len(), 6);
    for e in t3 {
        for key in ["n", "m", "identifiable", "reason", "simulated", "predicted", "paper"] {
            assert!(e.get(key).is_some(), "table3 entry lacks {key}");
        }
        if e["identifiable"] == false {
            assert!(e["simulated"].is_null() && e["reason"].is_string());
        } else {
            assert!(e["reason"].is_null());
            for k in ["dl_std", "dtheta_std", "dq_std"] {
                assert!(e["simulated"]["exact"][k].is_array() && e["simulated"]["iterative"][k].is_array());
            }
        }
    }
    for e in v["errata"].as_array().unwrap() {
        for key in ["where", "paper", "computed", "explanation"] {
            assert!(e[key].is_string());
        }
    }
    for f in [
        "table2.csv",
        "table3.csv",
        "fig1.csv",
        "fig2.csv",
        "errata.csv",
        "fig1.svg",
        "fig2.svg",
        "index.html",
        "reproduce.json",
    ] {
        let p = dir.path().join(f);
        assert!(p.exists(), "{f} missing");
        let text = fs::read_to_string(&p).unwrap();
        if f.ends_with(".svg") {
            roxmltree::Document::parse(&text).unwrap();
        }
        if f.ends_with(".html") {
            let o = roxmltree::ParsingOptions {
                allow_dtd: true,
                ..Default::default()
            };
            roxmltree::Document::parse_with_options(&text, o).unwrap();
        }
    }
    // No temporary files are left behind.
    for e in fs::read_dir(dir.path()).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().to_string();
        assert!(!name.ends_with(".tmp"), "{name}");
    }
}

#[test]
fn simulate_json_matches_spec_and_threads() {
    let dir = tempfile::tempdir().unwrap();
    let robot = dir.path().join("r.toml");
    fs::write(&robot, "lengths = [260.0, 180.0, 120.0, 100.0]\nsigma = 0.1\n").unwrap();
    let errors = dir.path().join("e.toml");
    fs::write(&errors, "dl = [1.5, -0.6, -0.4, 0.7]\ndq = [0.5, -0.5, 0.7, -0.3]\n").unwrap();
    let plan = dir.path().join("p.csv");
    armcal()
        .args(["plan", "--robot"])
        .arg(&robot)
        .args(["--points", "20", "--method", "fourier", "--output"])
        .arg(&plan)
        .assert()
        .success();
    let run = |threads: &str, method: &str| {
        let out = armcal()
            .env("RAYON_NUM_THREADS", threads)
            .args(["simulate", "--robot"])
            .arg(&robot)
            .arg("--plan")
            .arg(&plan)
            .arg("--errors")
            .arg(&errors)
            .args(["--trials", "4000", "--method", method, "--json"])
            .output()
            .unwrap();
        assert!(out.status.success());
        out.stdout
    };
    for method in ["exact", "iterative"] {
        let a = run("1", method);
        assert_eq!(a, run("2", method));
        let v: Value = serde_json::from_slice(&a).unwrap();
        for key in [
            "trials",
            "seed",
            "sigma",
            "method",
            "dl_std",
            "dtheta_std",
            "dq_std",
            "dl_bias",
            "dtheta_bias",
            "dq_bias",
            "predicted",
        ] {
            assert!(v.get(key).is_some(), "missing {key}");
        }
        let sim = v["dl_std"][0].as_f64().unwrap();
        let pred = v["predicted"]["dl_std"][0].as_f64().unwrap();
        assert!((sim / pred - 1.0).abs() < 4.0 / (8000f64).sqrt());
    }
}
