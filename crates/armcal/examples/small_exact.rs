//! Profiling helper: exact identification with n = 4, m = 20, repeated.
use armcal::estimate::estimate_exact;
use armcal::simulation::synthesize;
use armcal::{GeometricErrors, Plan, PlanarArm};
use rand::{Rng, SeedableRng};

fn main() {
    let arm = PlanarArm::with_lengths(&[300.0, 270.0, 240.0, 210.0]).expect("valid lengths");
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let rows: Vec<Vec<f64>> = (0..20)
        .map(|_| (0..4).map(|_| rng.random_range(-3.0..3.0)).collect())
        .collect();
    let plan = Plan::from_rows(4, &rows).expect("rows of n angles");
    let truth = GeometricErrors {
        dl: vec![0.5; 4],
        dq: vec![0.01; 4],
        base: None,
    };
    let meas = synthesize(&arm, &plan, &truth, 0.1, 2).expect("valid inputs");
    let t = std::time::Instant::now();
    let mut s = 0.0;
    for _ in 0..300_000 {
        s += estimate_exact(&arm, &meas).expect("identifiable").errors.dl[0];
    }
    println!("{:?} per call ({s})", t.elapsed() / 300_000);
}
