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

mod tracker_exports {
    //! A tracker's export read as it is written (issue 23, docs/formats.md "Measurement
    //! layouts"): space separated, no header, three SMRs' nine coordinates first, six
    //! unused columns, then J1–J6 in radians. `identify --columns … --delimiter space
    //! --angle-unit rad` (or the robot file's `[data]`) must give the very estimate that
    //! armcal's own CSV of the same measurements gives; a header in another order is read
    //! by its names; every refusal names the column, never a whole line.

    use std::fs;
    use std::path::Path;

    use assert_cmd::Command;
    use serde_json::Value;

    const ROBOT: &str = r#"name = "ur5-3smr"
    urdf = "ur5.urdf"
    base_link = "base_link"
    tip_link = "tool0"
    unit = "mm"
    sigma = 0.02
    errors = "placement"
    [measure]
    kind = "position"
    markers = [[0.0, 60.0, 40.0], [50.0, -30.0, 35.0], [-45.0, -35.0, 60.0]]
    "#;

    const COLUMNS: &str = "q1=16,q2=17,q3=18,q4=19,q5=20,q6=21,x1=1,y1=2,z1=3,x2=4,y2=5,z2=6,x3=7,y3=8,z3=9";

    fn armcal(dir: &Path) -> Command {
        let mut c = Command::cargo_bin("armcal").unwrap();
        c.current_dir(dir);
        c
    }

    /// A folder with the robot, a plan, noise-free measurements in armcal's CSV and the
    /// same measurements as a tracker writes them.
    fn setup() -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        let w = dir.path();
        let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
        fs::copy(examples.join("ur5.urdf"), w.join("ur5.urdf")).unwrap();
        fs::write(w.join("robot.toml"), ROBOT).unwrap();
        fs::write(
            w.join("errors.toml"),
            "[errors]\nd_px_base = 0.4\nd_pz_elbow_joint = 0.25\nd_phiy_wrist_1_joint = -0.02\nd_py_marker2 = 0.3\n",
        )
        .unwrap();
        armcal(w)
            .args([
                "plan",
                "--robot",
                "robot.toml",
                "--points",
                "36",
                "--method",
                "random",
                "-o",
                "plan.csv",
            ])
            .assert()
            .success();
        armcal(w)
            .args([
                "synth",
                "--robot",
                "robot.toml",
                "--plan",
                "plan.csv",
                "--errors",
                "errors.toml",
            ])
            .args(["--sigma", "0", "-o", "meas.csv"])
            .assert()
            .success();
        let csv = fs::read_to_string(w.join("meas.csv")).unwrap();
        let mut export = String::new();
        for line in csv.lines().skip(1) {
            let v: Vec<f64> = line.split(',').map(|f| f.parse().unwrap()).collect();
            let (q, xyz) = v.split_at(6);
            let mut fields: Vec<String> = xyz.iter().map(|x| format!("{x:.17e}")).collect();
            fields.extend(["0", "1", "-1", "7.5", "0", "3"].map(String::from));
            fields.extend(q.iter().map(|a| format!("{:.17e}", a.to_radians())));
            export.push_str(&fields.join("   "));
            export.push('\n');
        }
        fs::write(w.join("tracker.txt"), export).unwrap();
        dir
    }

    fn estimates(doc: &Value) -> Vec<(String, f64)> {
        doc["parameters"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| (p["name"].as_str().unwrap().to_string(), p["estimate"].as_f64().unwrap()))
            .collect()
    }

    fn identify(dir: &Path, args: &[&str]) -> Value {
        let out = armcal(dir)
            .args(["identify", "--robot", "robot.toml", "--json"])
            .args(args)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice(&out.stdout).unwrap()
    }

    #[test]
    fn a_tracker_export_gives_the_estimate_of_armcals_own_file() {
        let dir = setup();
        let w = dir.path();
        let own = estimates(&identify(w, &["--data", "meas.csv"]));
        let export = estimates(&identify(
            w,
            &[
                "--data",
                "tracker.txt",
                "--columns",
                COLUMNS,
                "--delimiter",
                "space",
                "--angle-unit",
                "rad",
            ],
        ));
        // The delimiter is found without the flag too.
        let auto = estimates(&identify(
            w,
            &["--data", "tracker.txt", "--columns", COLUMNS, "--angle-unit", "rad"],
        ));
        assert_eq!(own.len(), export.len());
        for ((n, a), ((m, b), (_, c))) in own.iter().zip(export.iter().zip(&auto)) {
            assert_eq!(n, m);
            assert!(
                (a - b).abs() <= 1e-9 * (1.0 + a.abs()),
                "{n}: {a} from the CSV, {b} from the export"
            );
            assert_eq!(b, c);
        }
        // The noise-free data are recovered: d_px_base = 0.4 mm.
        let px = own.iter().find(|(n, _)| n == "d_px_base").unwrap().1;
        assert!((px - 0.4).abs() < 1e-9, "{px}");
        // The same layout from the robot file's [data] table.
        let mut robot = ROBOT.to_string();
        robot.push_str(&format!(
            "[data]\ndelimiter = \"space\"\nangle_unit = \"rad\"\ncolumns = {{ {} }}\n",
            COLUMNS.replace(',', ", ").replace('=', " = ")
        ));
        fs::write(w.join("robot.toml"), robot).unwrap();
        let from_file = estimates(&identify(w, &["--data", "tracker.txt"]));
        assert_eq!(from_file, export);
    }

    #[test]
    fn a_header_is_read_by_its_names_and_a_missing_column_is_named() {
        let dir = setup();
        let w = dir.path();
        let csv = fs::read_to_string(w.join("meas.csv")).unwrap();
        // Columns reversed, one extra column, a semicolon delimiter.
        let mut shuffled = String::new();
        for (i, line) in csv.lines().enumerate() {
            let mut f: Vec<&str> = line.split(',').collect();
            f.reverse();
            f.push(if i == 0 { "temperature" } else { "21.5" });
            shuffled.push_str(&f.join(";"));
            shuffled.push('\n');
        }
        fs::write(w.join("shuffled.csv"), &shuffled).unwrap();
        let own = estimates(&identify(w, &["--data", "meas.csv"]));
        let by_name = estimates(&identify(w, &["--data", "shuffled.csv"]));
        assert_eq!(own, by_name);
        // A header without z3: the message names z3 and does not echo the line.
        let broken = shuffled.replacen("z3", "zz", 1);
        fs::write(w.join("broken.csv"), &broken).unwrap();
        let out = armcal(w)
            .args(["identify", "--robot", "robot.toml", "--data", "broken.csv"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2));
        assert!(err.contains("broken.csv:1: column `z3` is not in the header"), "{err}");
        assert!(!err.contains("temperature"), "the line is echoed: {err}");
        // A tracker export without --columns: the row width, and the hint.
        let out = armcal(w)
            .args(["identify", "--robot", "robot.toml", "--data", "tracker.txt"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2));
        assert!(err.contains("tracker.txt:1: 21 fields, expected 15"), "{err}");
        // A column map naming a column this robot does not have, and one beyond the row.
        for (columns, message) in [
            (
                format!("{COLUMNS},w1=3"),
                "column `w1` is not a column of this robot's table",
            ),
            (
                COLUMNS.replace("q6=21", "q6=40"),
                "tracker.txt:1: 21 fields, expected 40",
            ),
            (
                COLUMNS.replace(",q6=21", ""),
                "column `q6` is not given by the column map",
            ),
        ] {
            let out = armcal(w)
                .args([
                    "identify",
                    "--robot",
                    "robot.toml",
                    "--data",
                    "tracker.txt",
                    "--angle-unit",
                    "rad",
                ])
                .args(["--columns", &columns])
                .output()
                .unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{err}");
            assert!(err.contains(message), "{columns}: {err}");
        }
    }

    #[test]
    fn a_wrong_convention_is_named_with_its_number() {
        let dir = setup();
        let w = dir.path();
        // The radian readings read as degrees: the fit fails or the warnings name the unit.
        let out = armcal(w)
            .args([
                "identify",
                "--robot",
                "robot.toml",
                "--json",
                "--data",
                "tracker.txt",
                "--columns",
                COLUMNS,
            ])
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
        assert!(
            text.contains("look like radians read as degrees") || text.contains("angle_unit"),
            "{text}"
        );
        // Data in metres read by a robot file in mm: the nominal residual is ~1000× off.
        let csv = fs::read_to_string(w.join("meas.csv")).unwrap();
        let mut metres = String::new();
        for (i, line) in csv.lines().enumerate() {
            if i == 0 {
                metres.push_str(line);
            } else {
                let f: Vec<String> = line
                    .split(',')
                    .enumerate()
                    .map(|(c, v)| {
                        if c < 6 {
                            v.to_string()
                        } else {
                            format!("{}", v.parse::<f64>().unwrap() / 1000.0)
                        }
                    })
                    .collect();
                metres.push_str(&f.join(","));
            }
            metres.push('\n');
        }
        fs::write(w.join("metres.csv"), metres).unwrap();
        let out = armcal(w)
            .args(["identify", "--robot", "robot.toml", "--json", "--data", "metres.csv"])
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
        assert!(text.contains("the uncalibrated model misses the data"), "{text}");
        assert!(text.contains("mm against m"), "{text}");
    }
}

mod the_readme_walk {
    //! The README's walk from a raw tracker export to a calibrated URDF (issue 23):
    //! examples/lrmate200id.toml, a FANUC whose controller reads J3 relative to J2
    //! ([[coupling]]), three SMRs, the industrial recipe (offsets, base, markers); the
    //! export examples/lrmate200id-tracker.txt was made by `armcal synth` from
    //! examples/lrmate200id-truth.toml and examples/lrmate200id-export.py. Without the
    //! coupling, and with the markers swapped, the failure names the cause with its
    //! number.

    use std::fs;
    use std::path::{Path, PathBuf};

    use assert_cmd::Command;
    use serde_json::Value;

    const COLUMNS: &str = "x1=1,y1=2,z1=3,x2=4,y2=5,z2=6,x3=7,y3=8,z3=9,q1=16,q2=17,q3=18,q4=19,q5=20,q6=21";

    fn examples() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
    }

    fn armcal(dir: &Path) -> Command {
        let mut c = Command::cargo_bin("armcal").unwrap();
        c.current_dir(dir);
        c
    }

    fn setup() -> tempfile::TempDir {
        let dir = tempfile::tempdir().unwrap();
        for f in [
            "lrmate200id.toml",
            "lrmate200id.urdf",
            "lrmate200id-tracker.txt",
            "lrmate200id-check.txt",
            "lrmate200id-targets.csv",
        ] {
            fs::copy(examples().join(f), dir.path().join(f)).unwrap();
        }
        dir
    }

    /// The three commands: a plan the robot file accepts back, the identification from
    /// the raw export (validated on held-out poses: the calibrated RMS near the noise,
    /// far below the nominal one; each identified offset within 5 standard errors of
    /// the truth), and the compensated readings of the targets.
    #[test]
    fn three_commands_from_the_raw_export_to_a_calibrated_urdf() {
        let dir = setup();
        let w = dir.path();
        armcal(w)
            .args([
                "plan",
                "--robot",
                "lrmate200id.toml",
                "--points",
                "36",
                "-o",
                "plan.csv",
            ])
            .assert()
            .success();
        armcal(w)
            .args(["evaluate", "--robot", "lrmate200id.toml", "--plan", "plan.csv"])
            .assert()
            .success();
        let out = armcal(w)
            .args([
                "identify",
                "--robot",
                "lrmate200id.toml",
                "--data",
                "lrmate200id-tracker.txt",
                "--columns",
                COLUMNS,
                "--delimiter",
                "space",
                "--validate",
                "lrmate200id-check.txt",
                "-o",
                "lrmate-errors.toml",
                "--urdf-out",
                "lrmate-calibrated.urdf",
                "--json",
            ])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let doc: Value = serde_json::from_slice(&out.stdout).unwrap();
        assert_eq!(doc["m"], 36);
        let v = &doc["validation"];
        assert_eq!(v["m"], 12);
        let calibrated = v["calibrated"]["rms"].as_f64().unwrap();
        // Noise of σ = 0.03 per coordinate: a point's RMS distance is σ√3 = 0.052.
        assert!(calibrated < 0.08, "{calibrated}");
        assert!(v["nominal"]["rms"].as_f64().unwrap() > 20.0 * calibrated);
        let truth = fs::read_to_string(examples().join("lrmate200id-truth.toml")).unwrap();
        let truth: toml::Table = toml::from_str(&truth).unwrap();
        for p in doc["parameters"].as_array().unwrap() {
            let name = p["name"].as_str().unwrap();
            if !name.starts_with("d_q_joint") || name == "d_q_joint_6" {
                continue;
            }
            let t = truth["errors"][name].as_float().unwrap();
            let (e, s) = (p["estimate"].as_f64().unwrap(), p["std"].as_f64().unwrap());
            assert!((e - t).abs() < 5.0 * s, "{name}: {e} ± {s} vs {t}");
        }
        assert!(fs::read_to_string(w.join("lrmate-calibrated.urdf"))
            .unwrap()
            .contains("armcal_marker3"));
        armcal(w)
            .args([
                "compensate",
                "--robot",
                "lrmate200id.toml",
                "--errors",
                "lrmate-errors.toml",
                "--targets",
                "lrmate200id-targets.csv",
            ])
            .assert()
            .success();
    }

    fn identify_stderr(w: &Path, robot: &str, columns: &str) -> String {
        let out = armcal(w)
            .args([
                "identify",
                "--robot",
                robot,
                "--data",
                "lrmate200id-tracker.txt",
                "--columns",
                columns,
            ])
            .output()
            .unwrap();
        format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        )
    }

    /// The export without the robot file's coupling fails, and the message gives the
    /// coupling with the RMS it brings; with markers 1 and 2 swapped the message gives
    /// the order.
    #[test]
    fn a_missing_coupling_and_a_marker_order_are_named_with_their_numbers() {
        let dir = setup();
        let w = dir.path();
        let text = fs::read_to_string(w.join("lrmate200id.toml")).unwrap();
        let start = text.find("\n[[coupling]]").unwrap();
        let end = text.find("\n[measure]").unwrap();
        fs::write(w.join("uncoupled.toml"), format!("{}{}", &text[..start], &text[end..])).unwrap();
        let e = identify_stderr(w, "uncoupled.toml", COLUMNS);
        assert!(
            e.contains("with θ(joint_3) = q(joint_3) + q(joint_2)")
                && e.contains("add [[coupling]] joint = \"joint_3\", plus = \"joint_2\", factor = 1"),
            "{e}"
        );
        let swapped = "x2=1,y2=2,z2=3,x1=4,y1=5,z1=6,x3=7,y3=8,z3=9,q1=16,q2=17,q3=18,q4=19,q5=20,q6=21";
        let e = identify_stderr(w, "lrmate200id.toml", swapped);
        assert!(e.contains("in the order 2, 1, 3"), "{e}");
    }
}
