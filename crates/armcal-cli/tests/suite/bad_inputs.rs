//! Runs the binary on every file of the malformed-input corpus (tests/bad-inputs, made
//! by make_corpus.py) and checks the exit code, the message, that nothing panicked, and
//! that a failed command left no output file (nor a temporary one) behind.

use std::fs;
use std::path::{Path, PathBuf};

use assert_cmd::Command;
use serde::Deserialize;

#[derive(Deserialize)]
struct Manifest {
    case: Vec<Case>,
}

#[derive(Deserialize)]
struct Case {
    file: String,
    role: String,
    exit: i32,
    message: String,
}

const ROBOT: &str = "lengths = [260.0, 180.0, 120.0, 100.0]\nsigma = 0.1\n";
const LIMITED: &str = "lengths = [260.0, 180.0, 120.0, 100.0]\nsigma = 0.1\njoint_min = [-180, -90, -90, -90]\njoint_max = [180, 90, 90, 90]\n";
const PLAN: &str = "q1,q2,q3,q4\n0,90,90,90\n0,90,-90,90\n0,-90,90,-90\n0,-90,-90,-90\n0,0,45,-45\n";
const ERRORS: &str = "dl = [1.5, -0.6, -0.4, 0.7]\ndq = [0.5, -0.5, 0.7, -0.3]\n";

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/bad-inputs")
}

#[test]
fn every_malformed_input_gets_a_clear_answer() {
    let root = corpus();
    let manifest: Manifest = toml::from_str(&fs::read_to_string(root.join("cases.toml")).unwrap()).unwrap();
    assert!(manifest.case.len() >= 40, "the corpus holds at least 40 cases");
    let work = tempfile::tempdir().unwrap();
    let w = work.path();
    fs::write(w.join("robot.toml"), ROBOT).unwrap();
    fs::write(w.join("limited.toml"), LIMITED).unwrap();
    fs::write(w.join("plan.csv"), PLAN).unwrap();
    fs::write(w.join("errors.toml"), ERRORS).unwrap();
    let mut failures = Vec::new();
    for (i, c) in manifest.case.iter().enumerate() {
        let file = root.join(&c.file);
        let out_dir = w.join(format!("out{i}"));
        fs::create_dir(&out_dir).unwrap();
        let out = out_dir.join("result");
        let mut cmd = Command::cargo_bin("armcal").unwrap();
        match c.role.as_str() {
            "robot" => cmd
                .args(["plan", "--points", "8", "--no-certificate", "--robot"])
                .arg(&file)
                .arg("--output")
                .arg(&out),
            "plan" => cmd
                .arg("evaluate")
                .arg("--robot")
                .arg(w.join("robot.toml"))
                .arg("--plan")
                .arg(&file),
            "plan_limited" => cmd
                .arg("evaluate")
                .arg("--robot")
                .arg(w.join("limited.toml"))
                .arg("--plan")
                .arg(&file),
            "data" => cmd
                .arg("identify")
                .arg("--robot")
                .arg(w.join("robot.toml"))
                .arg("--data")
                .arg(&file)
                .arg("--output")
                .arg(&out),
            "errors" => cmd
                .arg("synth")
                .arg("--robot")
                .arg(w.join("robot.toml"))
                .arg("--plan")
                .arg(w.join("plan.csv"))
                .arg("--errors")
                .arg(&file)
                .arg("--output")
                .arg(&out),
            other => panic!("unknown role {other}"),
        };
        let o = cmd.output().unwrap();
        let code = o.status.code().unwrap_or(-1);
        let stderr = String::from_utf8_lossy(&o.stderr);
        let mut why = Vec::new();
        if code != c.exit {
            why.push(format!("exit {code}, expected {}", c.exit));
        }
        if !stderr.contains(&c.message) {
            why.push(format!("stderr lacks `{}`", c.message));
        }
        if stderr.contains("panicked") {
            why.push("panicked".into());
        }
        if code != 0 && out.exists() {
            why.push("a failed command left an output file".into());
        }
        let leftovers: Vec<_> = fs::read_dir(&out_dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.file_name() != "result")
            .collect();
        if !leftovers.is_empty() {
            why.push(format!("left {} temporary files", leftovers.len()));
        }
        if !why.is_empty() {
            failures.push(format!(
                "{} ({}): {}\n    stderr: {}",
                c.file,
                c.role,
                why.join("; "),
                stderr.trim()
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        manifest.case.len(),
        failures.join("\n")
    );
}

mod hostile {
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
}
