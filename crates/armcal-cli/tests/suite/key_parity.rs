//! One document per command for every robot: `plan`, `evaluate`, `synth`, `identify`,
//! `simulate` and `compensate` print the same keys, at every depth, for a planar arm
//! (examples/paper-4link.toml), a planar URDF chain (examples/planar3.toml) and a
//! spatial arm (examples/ur5.toml); a key that does not apply is `null`, never absent.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use assert_cmd::Command;
use serde_json::Value;

fn example(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples").join(name)
}

/// A command's JSON document (exit 0, or 1 with a document, as `compensate` with an
/// unreachable target).
fn run(args: &[&str], dir: &Path) -> Value {
    let out = Command::cargo_bin("armcal")
        .unwrap()
        .current_dir(dir)
        .args(args)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.code().is_some_and(|c| c <= 1),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| panic!("{args:?}: {e}"))
}

/// The key paths of a document: `a`, `a.b`, and `a[].c` for the keys of the objects in
/// an array (arrays of numbers add nothing); and the paths whose value is `null` or an
/// empty array, which have no keys below them to compare.
#[derive(Default)]
struct Keys {
    all: BTreeSet<String>,
    null: BTreeSet<String>,
}

fn paths(v: &Value, prefix: &str, out: &mut Keys) {
    match v {
        Value::Object(map) => {
            for (k, item) in map {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                out.all.insert(p.clone());
                if item.is_null() || item.as_array().is_some_and(|a| a.is_empty()) {
                    out.null.insert(p.clone());
                }
                paths(item, &p, out);
            }
        }
        Value::Array(items) => {
            for item in items.iter().filter(|i| i.is_object()) {
                paths(item, &format!("{prefix}[]"), out);
            }
        }
        _ => {}
    }
}

fn key_paths(v: &Value) -> Keys {
    let mut out = Keys::default();
    paths(v, "", &mut out);
    out
}

/// The paths one document has and the other lacks, but for those below a key that is
/// `null` (a subdocument that does not apply) or an empty list in the other.
fn differences(a: &Keys, b: &Keys) -> Vec<String> {
    let below_null = |p: &str, k: &Keys| {
        k.null
            .iter()
            .any(|n| p.starts_with(&format!("{n}.")) || p.starts_with(&format!("{n}[]")))
    };
    let mut out: Vec<String> = a
        .all
        .difference(&b.all)
        .filter(|p| !below_null(p, b))
        .cloned()
        .collect();
    out.extend(b.all.difference(&a.all).filter(|p| !below_null(p, a)).cloned());
    out
}

struct Case {
    name: &'static str,
    robot: PathBuf,
    errors: PathBuf,
    targets: &'static str,
}

#[test]
fn every_command_has_the_same_keys_for_every_robot() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cases = [
        Case {
            name: "planar arm",
            robot: example("paper-4link.toml"),
            errors: example("paper-errors.toml"),
            targets: "x,y\n300,200\n5000,0\n",
        },
        Case {
            name: "planar URDF chain",
            robot: example("planar3.toml"),
            errors: example("planar3-errors.toml"),
            targets: "x,y\n300,100\n5000,0\n",
        },
        Case {
            name: "spatial arm",
            robot: example("ur5.toml"),
            errors: example("ur5-errors.toml"),
            targets: "x,y,z\n300,200,400\n5000,0,0\n",
        },
    ];
    let mut docs: Vec<Vec<(&str, Value)>> = Vec::new();
    for (i, c) in cases.iter().enumerate() {
        let s = |p: &Path| p.display().to_string();
        let file = |n: &str| d.join(format!("{i}-{n}"));
        let robot = s(&c.robot);
        let errors = s(&c.errors);
        let (plan, meas, held, est, targets) = (
            file("plan.csv"),
            file("meas.csv"),
            file("held.csv"),
            file("est.toml"),
            file("targets.csv"),
        );
        std::fs::write(&targets, c.targets).unwrap();
        let mut out = vec![];
        out.push((
            "plan",
            run(
                &[
                    "plan",
                    "--robot",
                    &robot,
                    "--points",
                    "30",
                    "--starts",
                    "2",
                    "--output",
                    &s(&plan),
                ],
                d,
            ),
        ));
        out.push((
            "evaluate",
            run(&["evaluate", "--robot", &robot, "--plan", &s(&plan)], d),
        ));
        out.push((
            "synth",
            run(
                &[
                    "synth",
                    "--robot",
                    &robot,
                    "--plan",
                    &s(&plan),
                    "--errors",
                    &errors,
                    "--output",
                    &s(&meas),
                ],
                d,
            ),
        ));
        run(
            &[
                "synth",
                "--robot",
                &robot,
                "--plan",
                &s(&plan),
                "--errors",
                &errors,
                "--seed",
                "2",
                "--output",
                &s(&held),
            ],
            d,
        );
        out.push((
            "identify",
            run(
                &[
                    "identify",
                    "--robot",
                    &robot,
                    "--data",
                    &s(&meas),
                    "--validate",
                    &s(&held),
                    "--output",
                    &s(&est),
                ],
                d,
            ),
        ));
        out.push((
            "identify --robust",
            run(&["identify", "--robot", &robot, "--data", &s(&meas), "--robust"], d),
        ));
        out.push((
            "simulate",
            run(
                &[
                    "simulate",
                    "--robot",
                    &robot,
                    "--plan",
                    &s(&plan),
                    "--errors",
                    &errors,
                    "--trials",
                    "20",
                ],
                d,
            ),
        ));
        out.push((
            "compensate",
            run(
                &[
                    "compensate",
                    "--robot",
                    &robot,
                    "--errors",
                    &s(&est),
                    "--targets",
                    &s(&targets),
                ],
                d,
            ),
        ));
        assert_eq!(
            out[0].1["model"],
            if i < 2 { "planar" } else { "spatial" },
            "{}",
            c.name
        );
        docs.push(out);
    }
    for k in 0..docs[0].len() {
        let command = docs[0][k].0;
        let keys: Vec<Keys> = docs.iter().map(|d| key_paths(&d[k].1)).collect();
        for (c, other) in cases.iter().zip(&keys).skip(1) {
            let missing = differences(&keys[0], other);
            assert!(
                missing.is_empty(),
                "{command}: {} and {} differ in {missing:?}",
                cases[0].name,
                c.name
            );
        }
    }
    // What must hold whatever the robot: the documents' one shape.
    for robot in &docs {
        let by = |name: &str| &robot.iter().find(|(n, _)| *n == name).unwrap().1;
        let id = by("identify");
        assert!(id["warnings"].is_array() && id["converged"].as_bool() == Some(true));
        assert!(id["sigma_scale"].as_f64().is_some() && id["nominal_rms_residual"].as_f64().is_some());
        let p = id["parameters"].as_array().unwrap();
        assert_eq!(id["covariance"].as_array().unwrap().len(), p.len());
        let comp = by("compensate");
        assert_eq!(comp["unreachable"], 1);
        assert!(comp["q"][1].is_null() && comp["commands"][1]["reason"].is_string());
        // The plan's own D-efficiency, from evaluate.
        let (a, b) = (
            by("plan")["d_efficiency"].as_f64(),
            by("evaluate")["d_efficiency"].as_f64(),
        );
        assert!((a.unwrap() - b.unwrap()).abs() <= 1e-9 * a.unwrap(), "{a:?} vs {b:?}");
    }
}
