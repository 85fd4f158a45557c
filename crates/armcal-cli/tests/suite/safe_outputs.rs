//! Outputs never destroy a file (issue 24, problems 8–10): an output that is an input is
//! refused by any name; a FIFO, a device or a link to one is written in place, never
//! replaced; the two outputs of one run come from that run under concurrency.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Stdio;

use assert_cmd::Command;

fn hostile() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/bad-inputs/hostile")
}

/// A folder with the corpus's 3-joint arm, its plan and measurements of it.
fn workdir() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    for f in ["arm.urdf", "arm.toml", "plan.csv", "errors.toml"] {
        fs::copy(hostile().join(f), dir.path().join(f)).unwrap();
    }
    armcal(dir.path())
        .args([
            "synth",
            "--robot",
            "arm.toml",
            "--plan",
            "plan.csv",
            "--errors",
            "errors.toml",
            "-o",
            "meas.csv",
        ])
        .assert()
        .success();
    armcal(dir.path())
        .args([
            "synth",
            "--robot",
            "arm.toml",
            "--plan",
            "plan.csv",
            "--errors",
            "errors.toml",
            "--seed",
            "2",
        ])
        .args(["-o", "meas2.csv"])
        .assert()
        .success();
    dir
}

fn armcal(dir: &Path) -> Command {
    let mut c = Command::cargo_bin("armcal").unwrap();
    c.current_dir(dir);
    c
}

#[test]
fn an_output_that_is_an_input_is_refused_and_the_input_kept() {
    let dir = workdir();
    let w = dir.path();
    std::os::unix::fs::symlink("arm.urdf", w.join("alias.urdf")).unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec![
                "identify",
                "--robot",
                "arm.toml",
                "--data",
                "meas.csv",
                "--urdf-out",
                "arm.urdf",
            ],
            "arm.urdf",
        ),
        (
            vec![
                "identify",
                "--robot",
                "arm.toml",
                "--data",
                "meas.csv",
                "--urdf-out",
                "./alias.urdf",
            ],
            "arm.urdf",
        ),
        (
            vec![
                "identify", "--robot", "arm.toml", "--data", "meas.csv", "-o", "meas.csv",
            ],
            "meas.csv",
        ),
        (
            vec![
                "identify", "--robot", "arm.toml", "--data", "meas.csv", "-o", "arm.toml",
            ],
            "arm.toml",
        ),
        (
            vec![
                "synth",
                "--robot",
                "arm.toml",
                "--plan",
                "plan.csv",
                "--errors",
                "errors.toml",
                "-o",
                "plan.csv",
            ],
            "plan.csv",
        ),
        (
            vec!["plan", "--robot", "arm.toml", "--points", "12", "-o", "arm.toml"],
            "arm.toml",
        ),
    ];
    for (args, input) in cases {
        let before = fs::read(w.join(input)).unwrap();
        let out = armcal(w).args(&args).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains("writing it would destroy the input"),
            "{args:?}: {stderr}"
        );
        assert_eq!(fs::read(w.join(input)).unwrap(), before, "{args:?} changed {input}");
    }
    assert!(fs::symlink_metadata(w.join("alias.urdf"))
        .unwrap()
        .file_type()
        .is_symlink());
}

#[test]
fn special_files_are_written_in_place() {
    use std::os::unix::fs::FileTypeExt;
    let dir = workdir();
    let w = dir.path();
    // A FIFO: the reader gets the plan, and the FIFO stays a FIFO.
    let fifo = w.join("plan.fifo");
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let reader = std::process::Command::new("cat")
        .arg(&fifo)
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    armcal(w)
        .args(["plan", "--robot", "arm.toml", "--points", "12", "-o", "plan.fifo"])
        .assert()
        .success();
    let got = reader.wait_with_output().unwrap();
    let text = String::from_utf8(got.stdout).unwrap();
    assert!(text.starts_with("q1,q2,q3\n") && text.lines().count() == 13, "{text}");
    assert!(fs::metadata(&fifo).unwrap().file_type().is_fifo());
    // A link to the process's stdout: the caller's pipe gets the CSV.
    let out = armcal(w)
        .args(["plan", "--robot", "arm.toml", "--points", "12", "-o", "/proc/self/fd/1"])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("q1,q2,q3\n"));
    // /dev/stdout when the shell sent stdout to a file: that file gets the CSV (it is
    // not replaced under the shell's feet).
    let shell = std::process::Command::new("sh")
        .current_dir(w)
        .arg("-c")
        .arg(format!(
            "{} plan --robot arm.toml --points 12 -o /dev/stdout > redirected.csv",
            assert_cmd::cargo::cargo_bin("armcal").display()
        ))
        .status()
        .unwrap();
    assert!(shell.success());
    let redirected = fs::read_to_string(w.join("redirected.csv")).unwrap();
    assert!(redirected.contains("q1,q2,q3\n"), "{redirected}");
    // /dev/null stays the device (run as root, a rename would replace it).
    armcal(w)
        .args(["plan", "--robot", "arm.toml", "--points", "12", "-o", "/dev/null"])
        .assert()
        .success();
    assert!(fs::metadata("/dev/null").unwrap().file_type().is_char_device());
}

#[test]
fn the_outputs_of_one_run_come_from_that_run() {
    let dir = workdir();
    let w = dir.path();
    // Each data set alone: its errors file and its URDF.
    let mut alone = vec![];
    for data in ["meas.csv", "meas2.csv"] {
        armcal(w)
            .args([
                "identify",
                "--robot",
                "arm.toml",
                "--data",
                data,
                "-o",
                "e.toml",
                "--urdf-out",
                "c.urdf",
            ])
            .assert()
            .success();
        alone.push((fs::read(w.join("e.toml")).unwrap(), fs::read(w.join("c.urdf")).unwrap()));
    }
    assert_ne!(alone[0], alone[1]);
    let bin = assert_cmd::cargo::cargo_bin("armcal");
    for round in 0..20 {
        let runs: Vec<_> = ["meas.csv", "meas2.csv"]
            .iter()
            .map(|data| {
                std::process::Command::new(&bin)
                    .current_dir(w)
                    .args(["identify", "--robot", "arm.toml", "--data", data, "-o", "e.toml"])
                    .args(["--urdf-out", "c.urdf"])
                    .stdout(Stdio::null())
                    .spawn()
                    .unwrap()
            })
            .collect();
        for mut r in runs {
            assert!(r.wait().unwrap().success());
        }
        let pair = (fs::read(w.join("e.toml")).unwrap(), fs::read(w.join("c.urdf")).unwrap());
        assert!(
            alone.contains(&pair),
            "round {round}: the errors file and the URDF are from different runs"
        );
    }
}
