//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::f64::consts::PI;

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
