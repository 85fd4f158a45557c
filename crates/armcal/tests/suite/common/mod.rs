//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::f64::consts::PI;

use std::path::{Path, PathBuf};

use armcal::commands::{SimulateRequest, SynthRequest};
use armcal::error::FileError;
use armcal::model::plan::Measurements;
use armcal::model::robot::{Errors, Robot};
use armcal::{GeometricErrors, Plan, PlanarArm, PlanarArmSpec};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The paper's arms: l = 260, 180, 120, 100 mm, truncated to n links.
pub fn paper_arm(n: usize) -> PlanarArm {
    PlanarArm::with_lengths(&[260.0, 180.0, 120.0, 100.0][..n]).unwrap()
}

/// The paper's errors: Δl = 1.5, −0.6, −0.4, 0.7 mm; Δq = 0.5°, −0.5°, 0.7°, −0.3°.
pub fn paper_errors(n: usize) -> GeometricErrors {
    GeometricErrors {
        dl: [1.5, -0.6, -0.4, 0.7][..n].to_vec(),
        dq: [0.5f64, -0.5, 0.7, -0.3][..n].iter().map(|d| d.to_radians()).collect(),
        base: None,
    }
}

/// A Fourier plan built by hand from docs/theory.md §4: θ_k(p) = φ_p + 2π·f_k·p/m with
/// f_k = k − 1 (or k with a base offset).
pub fn fourier_by_hand(n: usize, m: usize, base: bool, phase: f64) -> Plan {
    let rows: Vec<Vec<f64>> = (0..m)
        .map(|p| {
            let theta: Vec<f64> = (0..n)
                .map(|k| {
                    let f = if base { k + 1 } else { k } as f64;
                    phase * (p as f64) + 2.0 * PI * f * p as f64 / m as f64
                })
                .collect();
            let mut q = vec![0.0; n];
            for k in 0..n {
                q[k] = if k == 0 { theta[0] } else { theta[k] - theta[k - 1] };
            }
            if base {
                // With a base offset the common rotation must be constant.
                q[0] = 2.0 * PI * p as f64 / m as f64;
            }
            q
        })
        .collect();
    Plan::from_rows(n, &rows).unwrap()
}

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A random arm with n links of lengths in [10, 500].
pub fn random_arm(rng: &mut ChaCha8Rng, n: usize, base: bool) -> PlanarArm {
    let lengths = (0..n).map(|_| rng.random_range(10.0..500.0)).collect();
    PlanarArm::new(PlanarArmSpec {
        lengths,
        base_offset: base,
        ..PlanarArmSpec::default()
    })
    .unwrap()
}

/// A random plan with angles uniform in (−π, π].
pub fn random_plan(rng: &mut ChaCha8Rng, n: usize, m: usize) -> Plan {
    let rows: Vec<Vec<f64>> = (0..m)
        .map(|_| (0..n).map(|_| rng.random_range(-PI..PI)).collect())
        .collect();
    Plan::from_rows(n, &rows).unwrap()
}

/// Random errors: Δl up to 1% of the length, Δq up to 1°.
pub fn random_errors(rng: &mut ChaCha8Rng, arm: &PlanarArm) -> GeometricErrors {
    GeometricErrors {
        dl: arm
            .lengths()
            .iter()
            .map(|l| rng.random_range(-0.01..0.01) * l)
            .collect(),
        dq: (0..arm.n())
            .map(|_| rng.random_range(-1.0f64..1.0).to_radians())
            .collect(),
        base: arm
            .base_offset()
            .then(|| [rng.random_range(-50.0..50.0), rng.random_range(-50.0..50.0)]),
    }
}

/// The repository's examples/.
pub fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

/// Writes `text` to `dir/name`.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The example FANUC LR Mate 200iD robot file with `extra` among its top-level keys.
pub fn lrmate_with(extra: &str, dir: &Path) -> Result<Robot, FileError> {
    let text = std::fs::read_to_string(examples().join("lrmate200id.toml"))
        .unwrap()
        .replace(
            "urdf = \"lrmate200id.urdf\"",
            &format!("urdf = {:?}", examples().join("lrmate200id.urdf").display().to_string()),
        );
    // Top-level keys go before the first table.
    let text = text.replacen("\n[[coupling]]\n", &format!("\n{extra}\n[[coupling]]\n"), 1);
    let path = write(dir, "robot.toml", &text);
    armcal::io::read_robot_file(&path)
}

/// A plan of allowed poses (the readings' box, and the URDF's limits on θ = C·q).
pub fn allowed_plan(robot: &Robot, m: usize, seed: u64) -> Plan {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut rows = vec![];
    while rows.len() < m {
        let q: Vec<f64> = robot
            .model()
            .joints()
            .iter()
            .map(|r| {
                if r.max > r.min {
                    rng.random_range(r.min..r.max)
                } else {
                    r.min
                }
            })
            .collect();
        if robot.model().pose_allowed(&q) {
            rows.push(q);
        }
    }
    Plan::from_rows(robot.n(), &rows).unwrap()
}

/// Simulates `trials` identifications of `plan` under `truth` and checks the spread of
/// every identified parameter against its predicted σ: with N trials the sample
/// standard deviation has relative standard error 1/√(2(N − 1)); 5 of them are allowed
/// (a 1-in-3·10⁶ miss per parameter) plus 2 % for the model's nonlinearity at σ, and the
/// bias must be within 5 standard errors of the mean. The parameters' names.
pub fn spread_matches_prediction(robot: &Robot, plan: &Plan, truth: Vec<f64>, trials: usize) -> Vec<String> {
    let request = SimulateRequest {
        trials,
        seed: 2011,
        ..SimulateRequest::default()
    };
    let cancel = std::sync::atomic::AtomicBool::new(false);
    let doc = armcal::commands::simulate(robot, plan, &Errors::of(truth), &request, &|_| {}, &cancel)
        .unwrap()
        .document();
    assert_eq!(doc.failed, 0);
    let tol = 5.0 / (2.0 * (trials as f64 - 1.0)).sqrt() + 0.02;
    for p in &doc.parameters {
        let ratio = p.std / p.predicted_std;
        assert!((ratio - 1.0).abs() < tol, "{}: ratio {ratio}", p.name);
        assert!(
            p.bias.abs() < 5.0 * p.predicted_std / (trials as f64).sqrt() + 1e-12,
            "{} bias {}",
            p.name,
            p.bias
        );
    }
    doc.parameters.iter().map(|p| p.name.clone()).collect()
}

/// Measurements of `plan` under `truth` with noise σ (`commands::synth`, seeded).
pub fn synth(robot: &Robot, plan: &Plan, truth: &[f64], sigma: f64, seed: u64) -> Measurements {
    let request = SynthRequest {
        sigma: Some(sigma),
        seed,
    };
    armcal::commands::synth(robot, plan, &Errors::of(truth.to_vec()), &request)
        .unwrap()
        .data
}
