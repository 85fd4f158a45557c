//! One Monte Carlo trial, n = 4, m = 20: exact (target ≤ 1 µs) and iterative (≤ 2 µs),
//! noise generation included; and the whole 10000-trial `simulate` on one thread.
use std::hint::black_box;
use std::sync::atomic::AtomicBool;

use armcal::design::fourier;
use armcal::estimate::{IterativeOptions, Method};
use armcal::model::planar::kinematics::position;
use armcal::simulation::{simulate, trial_positions, PlanSolver, SimulationOptions};
use armcal::study::{paper_arm, paper_errors};
use criterion::{criterion_group, criterion_main, Criterion};
use num_complex::Complex64;

fn bench(c: &mut Criterion) {
    let arm = paper_arm(4);
    let plan = fourier(&arm, 20, 1).unwrap();
    let truth = paper_errors(4);
    let solver = PlanSolver::new(&arm, &plan).unwrap();
    let tu: Vec<Complex64> = plan
        .poses()
        .map(|q| {
            let p = position(&arm, q, Some(&truth));
            Complex64::new(p[0], p[1])
        })
        .collect();
    let mut u = vec![Complex64::new(0.0, 0.0); 20];
    let opts = IterativeOptions::default();
    let mut t = 0u64;
    c.bench_function("noise only n=4 m=20", |b| {
        b.iter(|| {
            t += 1;
            trial_positions(&tu, 0.1, 1, t, &mut u);
            black_box(&u);
        })
    });
    c.bench_function("trial exact n=4 m=20", |b| {
        b.iter(|| {
            t += 1;
            trial_positions(&tu, 0.1, 1, t, &mut u);
            black_box(solver.solve_exact(&u))
        })
    });
    c.bench_function("trial iterative n=4 m=20", |b| {
        b.iter(|| {
            t += 1;
            trial_positions(&tu, 0.1, 1, t, &mut u);
            black_box(solver.solve_iterative(&u, &opts))
        })
    });
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let mut g = c.benchmark_group("simulate 10000 trials, one thread");
    g.sample_size(10);
    for method in [Method::Exact, Method::Iterative] {
        let so = SimulationOptions {
            trials: 10_000,
            seed: 1,
            method,
            iterative: opts,
        };
        g.bench_function(method.name(), |b| {
            b.iter(|| {
                pool.install(|| simulate(&arm, &plan, &truth, 0.1, &so, &|_| {}, &AtomicBool::new(false)).unwrap())
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
