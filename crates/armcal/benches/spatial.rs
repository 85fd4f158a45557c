//! The spatial arm (issue targets, one thread, the UR5 of `examples/ur5.toml`, one
//! marker): identification at m = 60 (≤ 2 ms); the exact design from a pool of 500 at
//! m = 30, one start (≤ 50 ms); the approximate design and its certificate over the
//! pool (≤ 0.5 s); the continuous design, m = 30, 10 starts (≤ 2 s); Monte Carlo,
//! 10⁴ trials at m = 60 (≤ 2 s; measured on 10³ trials here and scaled, as criterion
//! needs ten samples).
use std::hint::black_box;
use std::path::Path;

use armcal::commands::{identified_set, IdentifyRequest, PlanRequest, SimulateRequest, SynthRequest};
use armcal::design::pool::{approximate_design, select_from_pool, PoolOptions};
use armcal::design::{DesignHooks, DesignOptions, PlanMethod};
use armcal::estimate::identification::IterativeOptions;
use armcal::information::matrix::pose_rows;
use armcal::model::calibration_model::CalibrationModel;
use armcal::model::plan::Plan;
use armcal::model::robot::Errors;
use armcal::model::subset::Subset;
use criterion::{criterion_group, criterion_main, Criterion};
use rand::{Rng, SeedableRng};

fn random_plan<M: CalibrationModel>(model: &M, m: usize, seed: u64) -> Plan {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let rows: Vec<Vec<f64>> = (0..m)
        .map(|_| model.joints().iter().map(|r| rng.random_range(r.min..r.max)).collect())
        .collect();
    Plan::from_rows(model.dof(), &rows).unwrap()
}

fn bench(c: &mut Criterion) {
    let robot =
        armcal::io::read_robot_file(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/ur5.toml")).unwrap();
    let arm = robot.spatial().unwrap();
    let sigma = robot.sigma().unwrap();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let set = identified_set(&robot, 2011).unwrap();
    let mut truth = vec![0.0; arm.param_count()];
    for (i, &k) in set.kept.iter().enumerate() {
        truth[k] = 1e-3 * (i as f64 - 13.0);
    }
    let truth = Errors::of(truth);
    let plan60 = random_plan(arm, 60, 1);
    let request = SynthRequest {
        sigma: Some(sigma),
        seed: 1,
    };
    let data = armcal::commands::synth(&robot, &plan60, &truth, &request).unwrap().data;
    // The command as the CLI and Python call it: the fit, its summary and warnings (the
    // warnings' reference design is computed once per robot, on the first call).
    c.bench_function("spatial identify UR5 m=60", |b| {
        b.iter(|| armcal::commands::identify(black_box(&robot), &data, &IdentifyRequest::default()).unwrap())
    });
    let model = Subset {
        model: arm,
        kept: set.kept.clone(),
    };
    let noise = robot.noise(sigma);
    c.bench_function("spatial fit on the identified set (no set search) m=60", |b| {
        b.iter(|| {
            armcal::estimate::iterative::fit(
                black_box(&model),
                &data.plan,
                &data.observations,
                Some(&noise),
                None,
                &IterativeOptions::default(),
            )
            .unwrap()
        })
    });
    c.bench_function("spatial identified set (100 configurations, pivoted QR)", |b| {
        b.iter(|| identified_set(black_box(&robot), 2011).unwrap())
    });
    let scales = model.scales();
    let pool = random_plan(arm, 500, 2);
    let zero = vec![0.0; scales.len()];
    let factors: Vec<_> = pool
        .poses()
        .map(|q| {
            let mut f = pose_rows(&model, q, &zero, None, Some(&noise)).unwrap().jacobian;
            for (j, s) in scales.iter().enumerate() {
                f.column_mut(j).scale_mut(*s);
            }
            f
        })
        .collect();
    let opts = PoolOptions {
        starts: 1,
        ..PoolOptions::default()
    };
    let approx = approximate_design(&factors, &opts).unwrap().unwrap();
    let mut g = c.benchmark_group("spatial design");
    g.sample_size(10);
    g.bench_function("pool 500, approximate design + certificate", |b| {
        b.iter(|| one.install(|| approximate_design(black_box(&factors), &opts).unwrap()))
    });
    g.bench_function("pool 500, exact m=30, one random start", |b| {
        b.iter(|| one.install(|| select_from_pool(black_box(&factors), 30, None, &opts).unwrap()))
    });
    g.bench_function("pool 500, exact m=30, rounded approximate start", |b| {
        b.iter(|| one.install(|| select_from_pool(black_box(&factors), 30, Some(&approx), &opts).unwrap()))
    });
    g.bench_function("continuous m=30, 10 starts", |b| {
        b.iter(|| {
            one.install(|| {
                let request = PlanRequest {
                    points: Some(30),
                    options: DesignOptions {
                        method: PlanMethod::Optimize,
                        starts: 10,
                        seed: 1,
                        certify: false,
                        ..DesignOptions::default()
                    },
                    ..PlanRequest::default()
                };
                armcal::commands::plan(&robot, &request, &DesignHooks::default()).unwrap()
            })
        })
    });
    let cancel = std::sync::atomic::AtomicBool::new(false);
    g.bench_function("Monte Carlo 1000 trials m=60", |b| {
        b.iter(|| {
            one.install(|| {
                let o = SimulateRequest {
                    trials: 1000,
                    seed: 1,
                    ..SimulateRequest::default()
                };
                armcal::commands::simulate(&robot, &plan60, &truth, &o, &|_| {}, &cancel).unwrap()
            })
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
