//! Plan design: a closed form, n = 50, m = 1000 (target ≤ 5 ms); `optimize`, n = 4,
//! m = 20, ±60°, 10 starts, one thread (≤ 1 s); the certificate, n = 4 (≤ 1 s); the
//! whole default `plan` under a field of view, certificate included (≤ 1 s): n = 4,
//! m = 12, ±120°, a 200 × 200 box, and n = 2 with a base offset, m = 20.
use std::hint::black_box;

use armcal::design::{certify, design, fourier, optimize, two_level, DesignOptions, PlanMethod};
use armcal::{PlanarArm, PlanarArmSpec, Region};
use criterion::{criterion_group, criterion_main, Criterion};

fn limited() -> PlanarArm {
    let d = 60f64.to_radians();
    let pi = std::f64::consts::PI;
    PlanarArm::new(PlanarArmSpec {
        lengths: vec![260.0, 180.0, 120.0, 100.0],
        joint_min: Some(vec![-pi, -d, -d, -d]),
        joint_max: Some(vec![pi, d, d, d]),
        ..PlanarArmSpec::default()
    })
    .unwrap()
}

fn bench(c: &mut Criterion) {
    let lengths: Vec<f64> = (0..50).map(|k| 100.0 + k as f64).collect();
    let arm50 = PlanarArm::with_lengths(&lengths).unwrap();
    c.bench_function("fourier n=50 m=1000", |b| {
        b.iter(|| fourier(black_box(&arm50), 1000, 1).unwrap())
    });
    let arm8 = PlanarArm::with_lengths(&[1.0; 8]).unwrap();
    c.bench_function("two-level n=8 m=1024", |b| {
        b.iter(|| two_level(black_box(&arm8), 1024).unwrap())
    });
    let arm = limited();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let opts = DesignOptions {
        method: PlanMethod::Optimize,
        starts: 10,
        certify: false,
        ..DesignOptions::default()
    };
    let plan = optimize(&arm, 20, &opts).unwrap();
    let mut g = c.benchmark_group("slow");
    g.sample_size(10);
    g.bench_function("optimize n=4 m=20 ±60° 10 starts, one thread", |b| {
        b.iter(|| pool.install(|| optimize(black_box(&arm), 20, &opts).unwrap()))
    });
    g.bench_function("certificate n=4 m=20 ±60°", |b| {
        b.iter(|| certify(black_box(&arm), &plan, 1))
    });
    let r = 120f64.to_radians();
    let boxed = PlanarArm::new(PlanarArmSpec {
        lengths: vec![260.0, 180.0, 120.0, 100.0],
        joint_min: Some(vec![-r; 4]),
        joint_max: Some(vec![r; 4]),
        region: Some(Region {
            x: [400.0, 600.0],
            y: [-100.0, 100.0],
        }),
        ..PlanarArmSpec::default()
    })
    .unwrap();
    g.bench_function("plan n=4 m=12 ±120° small box, defaults with certificate", |b| {
        b.iter(|| design(black_box(&boxed), 12, &DesignOptions::default()).unwrap())
    });
    let based = PlanarArm::new(PlanarArmSpec {
        lengths: vec![300.0, 200.0],
        base_offset: true,
        region: Some(Region {
            x: [100.0, 500.0],
            y: [100.0, 500.0],
        }),
        ..PlanarArmSpec::default()
    })
    .unwrap();
    g.bench_function("plan n=2 m=20 base offset, box, defaults with certificate", |b| {
        b.iter(|| design(black_box(&based), 20, &DesignOptions::default()).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
