//! The spatial arm (issue targets, one thread, the UR5 of `examples/ur5.toml`, one
//! marker): identification at m = 60 (≤ 2 ms); the exact design from a pool of 500 at
//! m = 30, one start (≤ 50 ms); the approximate design and its certificate over the
//! pool (≤ 0.5 s); the continuous design, m = 30, 10 starts (≤ 2 s); Monte Carlo,
//! 10⁴ trials at m = 60 (≤ 2 s; measured on 10³ trials here and scaled, as criterion
//! needs ten samples).
use std::hint::black_box;
use std::path::Path;

use armcal::commands::spatial::{
    spatial_identified, spatial_identify, spatial_noise, spatial_plan, spatial_simulate, spatial_synth,
    SpatialPlanMethod, SpatialPlanRequest,
};
use armcal::design::pool::{approximate_design, select_from_pool, PoolOptions};
use armcal::estimate::identification::IterativeOptions;
use armcal::information::criteria::Criterion as Crit;
use armcal::information::model_information::pose_rows;
use armcal::io::spatial_robot::read_spatial_robot;
use armcal::model::calibration_model::CalibrationModel;
use armcal::model::plan::Plan;
use armcal::model::subset::Subset;
use armcal::simulation::model_simulation::ModelSimulationOptions;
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
    let robot = read_spatial_robot(&Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/ur5.toml")).unwrap();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    let set = spatial_identified(&robot, 2011);
    let mut truth = vec![0.0; robot.arm.param_count()];
    for (i, &k) in set.kept.iter().enumerate() {
        truth[k] = 1e-3 * (i as f64 - 13.0);
    }
    let plan60 = random_plan(&robot.arm, 60, 1);
    let data = spatial_synth(&robot, &plan60, &truth, robot.sigma, 1).unwrap();
    c.bench_function("spatial identify UR5 m=60", |b| {
        b.iter(|| spatial_identify(black_box(&robot), &data, &IterativeOptions::default(), None, 2011).unwrap())
    });
    let model = Subset {
        model: &robot.arm,
        kept: set.kept.clone(),
    };
    let noise = spatial_noise(&robot, robot.sigma);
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
        b.iter(|| spatial_identified(black_box(&robot), 2011))
    });
    let scales = model.scales();
    let pool = random_plan(&robot.arm, 500, 2);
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
                spatial_plan(
                    &robot,
                    &SpatialPlanRequest {
                        m: 30,
                        method: SpatialPlanMethod::Optimize,
                        criterion: Crit::D,
                        starts: 10,
                        seed: 1,
                        certificate: false,
                        test_poses: None,
                    },
                )
                .unwrap()
            })
        })
    });
    let cancel = std::sync::atomic::AtomicBool::new(false);
    g.bench_function("Monte Carlo 1000 trials m=60", |b| {
        b.iter(|| {
            one.install(|| {
                let o = ModelSimulationOptions {
                    trials: 1000,
                    seed: 1,
                    iterative: IterativeOptions::default(),
                };
                spatial_simulate(&robot, &plan60, &truth, robot.sigma, &o, &|_| {}, &cancel).unwrap()
            })
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
