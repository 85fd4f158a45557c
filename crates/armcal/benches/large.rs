//! Large inputs (issue 24, problem 20): `identify` and `evaluate` of the UR5 of
//! `examples/ur5.toml` on 10⁵ poses, the data in memory (the CSV reading is `io`'s
//! benchmark). Both stream the stacked Jacobian a chunk of poses at a time
//! (`tests/large_inputs.rs` bounds their memory); on this 2-core machine a million
//! poses take about ten times these.
use std::hint::black_box;
use std::path::Path;

use armcal::commands::{EvaluateRequest, IdentifyRequest, SynthRequest};
use armcal::Plan;
use criterion::{criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};

fn bench(c: &mut Criterion) {
    let examples = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let robot = armcal::io::read_robot_file(&examples.join("ur5.toml")).unwrap();
    let truth = armcal::io::read_errors_file(&examples.join("ur5-errors.toml"), &robot).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let m = 100_000;
    let rows: Vec<Vec<f64>> = (0..m)
        .map(|_| {
            (0..6)
                .map(|_| rng.random_range(-160.0..160.0f64).to_radians())
                .collect()
        })
        .collect();
    let plan = Plan::from_rows(6, &rows).unwrap();
    let data = armcal::commands::synth(&robot, &plan, &truth, &SynthRequest::default())
        .unwrap()
        .data;
    let mut g = c.benchmark_group("large");
    g.sample_size(10);
    g.bench_function("identify UR5 m=100000", |b| {
        b.iter(|| armcal::commands::identify(&robot, black_box(&data), &IdentifyRequest::default()).unwrap())
    });
    g.bench_function("evaluate UR5 m=100000", |b| {
        b.iter(|| armcal::commands::evaluate(&robot, black_box(&plan), &EvaluateRequest::default()).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
