//! Times exact identification with n = 6 and m = 1,000,000 outside criterion:
//! `cargo run --release -p armcal --example big_exact`.
use armcal::estimate::estimate_exact;
use armcal::simulation::synthesize;
use armcal::{GeometricErrors, Plan, PlanarArm};
use rand::{Rng, SeedableRng};

fn main() {
    let n = 6;
    let m = 1_000_000;
    let lengths: Vec<f64> = (0..n).map(|k| 300.0 - 30.0 * k as f64).collect();
    let arm = PlanarArm::with_lengths(&lengths).expect("valid lengths");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let rows: Vec<Vec<f64>> = (0..m)
        .map(|_| (0..n).map(|_| rng.random_range(-3.0..3.0)).collect())
        .collect();
    let plan = Plan::from_rows(n, &rows).expect("rows of n angles");
    let truth = GeometricErrors {
        dl: vec![0.5; n],
        dq: vec![0.01; n],
        base: None,
    };
    let meas = synthesize(&arm, &plan, &truth, 0.1, 2).expect("valid inputs");
    for _ in 0..5 {
        let t = std::time::Instant::now();
        let e = estimate_exact(&arm, &meas).expect("identifiable");
        println!("{:?}  Δl1 = {:.6}", t.elapsed(), e.errors.dl[0]);
    }
}
