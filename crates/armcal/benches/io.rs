//! The measurement CSV reader on a 1,000,000-line file (target ≥ 100 MB/s).
use std::hint::black_box;
use std::path::Path;

use armcal::PlanarArm;
use criterion::{criterion_group, criterion_main, Criterion, Throughput};

fn bench(c: &mut Criterion) {
    let arm = PlanarArm::with_lengths(&[260.0, 180.0, 120.0, 100.0]).unwrap();
    let mut text = String::from("q1,q2,q3,q4,x,y\n");
    for i in 0..1_000_000u64 {
        let a = (i % 3600) as f64 / 10.0 - 180.0;
        text.push_str(&format!(
            "{a},{:.3},{:.3},{:.3},{:.6},{:.6}\n",
            -a / 2.0,
            a / 3.0,
            a / 4.0,
            300.0 + a,
            200.0 - a
        ));
    }
    let mut g = c.benchmark_group("csv");
    g.sample_size(10);
    g.throughput(Throughput::Bytes(text.len() as u64));
    g.bench_function("measurements 1e6 lines", |b| {
        b.iter(|| armcal::io::parse_measurements(black_box(&text), Path::new("bench.csv"), &arm).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
