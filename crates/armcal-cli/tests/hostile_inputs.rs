//! Runs the binary on every case of the hostile-input corpus (tests/bad-inputs/hostile,
//! made by make.py; issue 24) in a copy of its folder, and checks the exit code, the
//! message, that nothing panicked or aborted, that no file was left behind, and that
//! every input is unchanged.

use std::fs;
use std::path::{Path, PathBuf};
use std::time::Duration;

use assert_cmd::Command;
use serde::Deserialize;

#[derive(Deserialize)]
struct Manifest {
    case: Vec<Case>,
}

#[derive(Deserialize)]
struct Case {
    name: String,
    args: Vec<String>,
    exit: i32,
    message: String,
    setup: Option<String>,
}

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/bad-inputs/hostile")
}

/// Every file of a folder with its bytes.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut v: Vec<(PathBuf, Vec<u8>)> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| {
            let b = fs::read(&p).unwrap();
            (p, b)
        })
        .collect();
    v.sort();
    v
}

#[test]
fn every_hostile_input_gets_a_clear_answer() {
    let root = corpus();
    let manifest: Manifest = toml::from_str(&fs::read_to_string(root.join("cases.toml")).unwrap()).unwrap();
    assert!(manifest.case.len() >= 30, "the corpus holds every case of issue 24");
    let mut failures = Vec::new();
    for c in &manifest.case {
        let work = tempfile::tempdir().unwrap();
        let w = work.path();
        for e in fs::read_dir(&root).unwrap() {
            let p = e.unwrap().path();
            fs::copy(&p, w.join(p.file_name().unwrap())).unwrap();
        }
        if c.setup.as_deref() == Some("fifo") {
            let status = std::process::Command::new("mkfifo")
                .arg(w.join("fifo.urdf"))
                .status()
                .unwrap();
            assert!(status.success());
        }
        let before = snapshot(w);
        let out = Command::cargo_bin("armcal")
            .unwrap()
            .current_dir(w)
            .args(&c.args)
            .timeout(Duration::from_secs(60))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        let code = out.status.code();
        let mut problems = vec![];
        if code != Some(c.exit) {
            problems.push(format!("exit {code:?}, expected {}", c.exit));
        }
        if !stderr.contains(&c.message) {
            problems.push(format!("message lacks `{}`", c.message));
        }
        if stderr.contains("panicked") || stderr.contains("overflow") || stderr.contains("memory allocation") {
            problems.push("crashed".into());
        }
        if snapshot(w) != before {
            problems.push("a file was written or changed".into());
        }
        if !problems.is_empty() {
            failures.push(format!(
                "{}: {}\n  stderr: {}",
                c.name,
                problems.join("; "),
                stderr.trim()
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} case(s) failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
