//! Figures 1 and 2: the D* criterion over random plans, and the accuracy against m for
//! optimal and random plans.

use std::sync::atomic::AtomicBool;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::error::Result;
use crate::estimate::{IterativeOptions, Method};
use crate::information::Information;
use crate::model::plan::Plan;
use crate::model::planar::arm::PlanarArm;
use crate::model::planar::feasible::Feasible;
use crate::simulation::{simulate, SimulationOptions};

use crate::study::paper::*;
use crate::study::results::*;
use crate::study::tables::*;

pub(crate) fn summary(v: &mut [f64]) -> Summary {
    v.sort_by(f64::total_cmp);
    let q = |f: f64| -> f64 {
        let pos = f * (v.len() - 1) as f64;
        let (i, t) = (pos.floor() as usize, pos - pos.floor());
        if i + 1 < v.len() {
            v[i] * (1.0 - t) + v[i + 1] * t
        } else {
            v[i]
        }
    };
    Summary {
        min: v[0],
        q1: q(0.25),
        median: q(0.5),
        mean: v.iter().sum::<f64>() / v.len() as f64,
        q3: q(0.75),
        max: v[v.len() - 1],
    }
}

pub(crate) fn histogram(v: &[f64], lo: f64, hi: f64, bins: usize) -> Histogram {
    let mut counts = vec![0; bins];
    for &x in v {
        let t = ((x - lo) / (hi - lo) * bins as f64).floor();
        let i = (t.max(0.0) as usize).min(bins - 1);
        counts[i] += 1;
    }
    Histogram {
        edges: (0..=bins).map(|i| lo + (hi - lo) * i as f64 / bins as f64).collect(),
        counts,
    }
}

pub(crate) fn random_plan_stream(arm: &PlanarArm, m: usize, seed: u64, stream: u64) -> Plan {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    let feas = Feasible::new(arm);
    let rows: Vec<Vec<f64>> = (0..m)
        .map(|_| {
            feas.sample(&mut rng, 1)
                .expect("an unrestricted arm accepts every pose")
        })
        .collect();
    Plan::from_rows(arm.n(), &rows).expect("rows have n angles")
}

/// Figure 1: the 4-link arm over random plans of 10 points.
pub fn fig1(opts: &StudyOptions) -> Fig1 {
    let arm = paper_arm(4);
    let samples: Vec<[f64; 3]> = (0..opts.fig1_plans)
        .into_par_iter()
        .map(|i| {
            let plan = random_plan_stream(&arm, opts.fig1_points, opts.seed, 10_000_000 + i as u64);
            let info = Information::new(&arm, &plan);
            [info.det_c_prime(), info.det_s_prime(), info.det_d_prime()]
        })
        .collect();
    let optimal = {
        let plan = paper_plan(&arm, opts.fig1_points);
        let info = Information::new(&arm, &plan);
        [info.det_c_prime(), info.det_s_prime(), info.det_d_prime()]
    };
    let names = ["det_c", "det_s", "det_d"];
    let mut series = Vec::new();
    for k in 0..3 {
        let mut v: Vec<f64> = samples.iter().map(|s| s[k]).collect();
        let near = v.iter().filter(|x| (*x - optimal[k]).abs() <= 0.01).count() as f64 / v.len() as f64;
        let s = summary(&mut v);
        // det(S′) concentrates near 0: bin it up to its 98th percentile (the last bin
        // holds the tail); det(C′) and det(D′) over [0, 1].
        let hi = if names[k] == "det_s" {
            v[((v.len() - 1) as f64 * 0.98) as usize].max(1e-6)
        } else {
            s.max.max(optimal[k]).max(1.0) * 1.0001
        };
        series.push(Fig1Series {
            name: names[k].into(),
            histogram: histogram(&v, 0.0_f64.min(s.min), hi, 40),
            summary: s,
            optimal: optimal[k],
            share_near_optimal: near,
        });
    }
    let mut eff: Vec<f64> = samples.iter().map(|s| s[2].max(0.0).powf(1.0 / 8.0)).collect();
    let median_d_efficiency = summary(&mut eff).median;
    Fig1 {
        plans: opts.fig1_plans,
        points: opts.fig1_points,
        series,
        samples,
        median_d_efficiency,
    }
}

pub(crate) fn mean_median(v: &[Vec<f64>]) -> (Vec<f64>, Vec<f64>) {
    let k = v.first().map_or(0, |x| x.len());
    let mut mean = vec![0.0; k];
    let mut median = vec![0.0; k];
    for j in 0..k {
        let mut col: Vec<f64> = v.iter().map(|x| x[j]).collect();
        mean[j] = col.iter().sum::<f64>() / col.len().max(1) as f64;
        col.sort_by(f64::total_cmp);
        median[j] = if col.is_empty() { f64::NAN } else { col[col.len() / 2] };
    }
    (mean, median)
}

/// Figure 2: accuracy of the 4-link arm against m for optimal and random plans.
pub fn fig2(opts: &StudyOptions, cancel: &AtomicBool) -> Result<Fig2> {
    let arm = paper_arm(4);
    let truth = paper_errors(4);
    let (lo, hi) = opts.fig2_m;
    let points: Result<Vec<Fig2Point>> = (lo.max(4)..=hi)
        .into_par_iter()
        .map(|m| {
            let plan = paper_plan(&arm, m);
            let so = SimulationOptions {
                trials: opts.fig2_trials,
                seed: opts.seed ^ (m as u64) << 32,
                method: Method::Exact,
                iterative: IterativeOptions::default(),
            };
            let sim = simulate(&arm, &plan, &truth, PAPER_SIGMA, &so, &|_| {}, cancel)?;
            let mut rand: Vec<Stds> = Vec::new();
            let mut bad = 0;
            for i in 0..opts.fig2_random_plans {
                let p = random_plan_stream(&arm, m, opts.seed, ((m as u64) << 24) + i as u64);
                match Information::new(&arm, &p).covariance(PAPER_SIGMA) {
                    Ok(c) => rand.push(stds_from_cov(&c)),
                    Err(_) => bad += 1,
                }
            }
            let (dlm, dlmed) = mean_median(&rand.iter().map(|s| s.dl_std.clone()).collect::<Vec<_>>());
            let (dtm, dtmed) = mean_median(&rand.iter().map(|s| s.dtheta_std.clone()).collect::<Vec<_>>());
            let (dqm, dqmed) = mean_median(&rand.iter().map(|s| s.dq_std.clone()).collect::<Vec<_>>());
            Ok(Fig2Point {
                m,
                optimal_analytic: formula_25(&arm, m, PAPER_SIGMA),
                optimal_simulated: sim_stds(&sim),
                random_mean: Stds {
                    dl_std: dlm,
                    dtheta_std: dtm,
                    dq_std: dqm,
                },
                random_median: Stds {
                    dl_std: dlmed,
                    dtheta_std: dtmed,
                    dq_std: dqmed,
                },
                random_unidentifiable: bad,
            })
        })
        .collect();
    Ok(Fig2 {
        random_plans: opts.fig2_random_plans,
        trials: opts.fig2_trials,
        points: points?,
    })
}
