//! Exact identification: n = 4, m = 20 (target ≤ 2 µs) and n = 6, m = 1,000,000
//! (target ≤ 150 ms on one thread).
use std::hint::black_box;

use armcal::estimate::{estimate_exact, identify_exact, identify_iterative, IterativeOptions};
use armcal::simulation::synthesize;
use armcal::{GeometricErrors, Plan, PlanarArm};
use criterion::{criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};

fn data(n: usize, m: usize) -> (PlanarArm, armcal::Measurements) {
    let lengths: Vec<f64> = (0..n).map(|k| 300.0 - 30.0 * k as f64).collect();
    let arm = PlanarArm::with_lengths(&lengths).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let rows: Vec<Vec<f64>> = (0..m)
        .map(|_| (0..n).map(|_| rng.random_range(-3.0..3.0)).collect())
        .collect();
    let plan = Plan::from_rows(n, &rows).unwrap();
    let truth = GeometricErrors {
        dl: vec![0.5; n],
        dq: vec![0.01; n],
        base: None,
    };
    let meas = synthesize(&arm, &plan, &truth, 0.1, 2).unwrap();
    (arm, meas)
}

fn bench(c: &mut Criterion) {
    let (arm, meas) = data(4, 20);
    c.bench_function("estimate_exact n=4 m=20", |b| {
        b.iter(|| estimate_exact(black_box(&arm), black_box(&meas)).unwrap())
    });
    c.bench_function("identify_exact n=4 m=20", |b| {
        b.iter(|| identify_exact(black_box(&arm), black_box(&meas)).unwrap())
    });
    c.bench_function("identify_iterative n=4 m=20", |b| {
        b.iter(|| identify_iterative(black_box(&arm), black_box(&meas), &IterativeOptions::default()).unwrap())
    });
    // The generic Gauss–Newton through the model trait, with its rank verdict (the
    // path a spatial model takes), and the generic D exchange for the same arm.
    let y: Vec<f64> = meas.observations.clone();
    c.bench_function("generic fit (trait) n=4 m=20", |b| {
        b.iter(|| {
            armcal::estimate::fit(
                black_box(&arm),
                &meas.plan,
                &y,
                None,
                None,
                &IterativeOptions::default(),
            )
            .unwrap()
        })
    });
    let exchange = armcal::design::exchange::ExchangeOptions {
        starts: 1,
        ..Default::default()
    };
    c.bench_function("generic exchange (trait) n=4 m=20, one start", |b| {
        b.iter(|| armcal::design::exchange::exchange(black_box(&arm), 20, None, &exchange).unwrap())
    });
    // The work of one `armcal.identify(arm, meas)` call from Python (and of
    // `armcal identify --json` after reading its files): the command and its JSON
    // document, on the inputs of crates/armcal-py/bench/bench.py.
    let paper = armcal::study::paper_arm(4);
    let robot = armcal::Robot::from_arm(paper.clone());
    let design = armcal::design::DesignOptions {
        certify: false,
        ..Default::default()
    };
    let plan20 = armcal::design::design(&paper, 20, &design).unwrap().plan;
    let meas20 = synthesize(&paper, &plan20, &armcal::study::paper_errors(4), 0.1, 7).unwrap();
    let request = armcal::commands::IdentifyRequest::default();
    c.bench_function("commands_identify n=4 m=20 (with its JSON)", |b| {
        b.iter(|| {
            armcal::commands::identify(black_box(&robot), black_box(&meas20), &request)
                .unwrap()
                .to_json()
        })
    });
    // The same call without the document: what the command computes, apart from the
    // JSON it is serialised to.
    c.bench_function("commands_identify n=4 m=20 (without its JSON)", |b| {
        b.iter(|| armcal::commands::identify(black_box(&robot), black_box(&meas20), &request).unwrap())
    });
    let (arm6, big) = data(6, 1_000_000);
    let mut g = c.benchmark_group("large");
    g.sample_size(10);
    g.bench_function("estimate_exact n=6 m=1e6", |b| {
        b.iter(|| estimate_exact(black_box(&arm6), black_box(&big)).unwrap())
    });
    g.bench_function("identify_exact n=6 m=1e6", |b| {
        b.iter(|| identify_exact(black_box(&arm6), black_box(&big)).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
