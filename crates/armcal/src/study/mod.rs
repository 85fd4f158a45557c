//! The paper's simulation study (§V–§VI): Tables II and III, Figures 1 and 2, the minimum
//! number of experiments, and the errata — every value computed; the paper's printed
//! values are kept as data beside the code that checks them.

use std::sync::atomic::AtomicBool;

use nalgebra::DMatrix;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::Serialize;

use crate::design::{fourier, poses_for_target, DesignOptions};
use crate::error::{Error, Result};
use crate::estimate::{IterativeOptions, Method};
use crate::information::Information;
use crate::model::arm::{Arm, ArmSpec, GeometricErrors};
use crate::model::feasible::Feasible;
use crate::model::plan::Plan;
use crate::simulation::{simulate, SimulationOptions};

/// The paper's link lengths (mm), §V and §VI.
pub const PAPER_LENGTHS: [f64; 4] = [260.0, 180.0, 120.0, 100.0];
/// The paper's length deviations Δl (mm), §VI.
pub const PAPER_DL: [f64; 4] = [1.5, -0.6, -0.4, 0.7];
/// The paper's joint offsets Δq (degrees), §VI.
pub const PAPER_DQ_DEG: [f64; 4] = [0.5, -0.5, 0.7, -0.3];
/// The paper's measurement sigma (mm), §VI.
pub const PAPER_SIGMA: f64 = 0.1;

/// One printed row of Table III: (n, m, ΔL column (mm), Δq column (deg)), as printed.
struct PrintedRow {
    n: usize,
    m: usize,
    dl: &'static [f64],
    dq: &'static [f64],
}

/// Table III of the paper, "Estimation of identification accuracy of geometrical
/// parameters", transcribed as printed (the Δq column holds Δθ figures, docs/theory.md §1).
const TABLE3_PRINTED: [PrintedRow; 6] = [
    // Table III, row "2-links manipulator", column "3 experimental points".
    PrintedRow {
        n: 2,
        m: 3,
        dl: &[0.058, 0.058],
        dq: &[0.013, 0.018],
    },
    // Table III, row "2-links manipulator", column "20 experimental points".
    PrintedRow {
        n: 2,
        m: 20,
        dl: &[0.058, 0.058],
        dq: &[0.005, 0.007],
    },
    // Table III, row "3-links manipulator", column "3 experimental points".
    PrintedRow {
        n: 3,
        m: 3,
        dl: &[0.058, 0.058, 0.058],
        dq: &[0.013, 0.018, 0.027],
    },
    // Table III, row "3-links manipulator", column "20 experimental points".
    PrintedRow {
        n: 3,
        m: 20,
        dl: &[0.022, 0.022, 0.022],
        dq: &[0.005, 0.007, 0.011],
    },
    // Table III, row "4-links manipulator", column "3 experimental points".
    PrintedRow {
        n: 4,
        m: 3,
        dl: &[0.058, 0.058, 0.058, 0.058],
        dq: &[0.013, 0.018, 0.027, 0.033],
    },
    // Table III, row "4-links manipulator", column "20 experimental points".
    PrintedRow {
        n: 4,
        m: 20,
        dl: &[0.022, 0.022, 0.022, 0.022],
        dq: &[0.005, 0.007, 0.011, 0.013],
    },
];

/// §VI: "to satisfy an accuracy of 0.001 mm for linear parameters it is required to carry
/// out 100 experiments, which will provide accuracy for angular parameters 0.002°,
/// 0.003°, 0.005° and 0.006°".
const SEC6_TARGET_MM: f64 = 0.001;
const SEC6_PRINTED_EXPERIMENTS: usize = 100;
const SEC6_PRINTED_ANGLES_DEG: [f64; 4] = [0.002, 0.003, 0.005, 0.006];
/// §VI: "the identification error reduces from 0.022 mm to 0.005 mm while the experiment
/// number increases from 4 to 20".
const SEC6_PRINTED_REDUCTION_MM: (f64, f64) = (0.022, 0.005);
const SEC6_PRINTED_REDUCTION_M: (usize, usize) = (4, 20);

/// Options of the study.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudyOptions {
    /// Monte Carlo trials per Table III case (the paper: 10000).
    pub trials: usize,
    /// Seed of every random stream.
    pub seed: u64,
    /// Random plans for Figure 1 (the paper: 10000 plans of 10 points).
    pub fig1_plans: usize,
    /// Points per Figure 1 plan.
    pub fig1_points: usize,
    /// Random plans per m for Figure 2.
    pub fig2_random_plans: usize,
    /// Monte Carlo trials per m for the optimal plans of Figure 2.
    pub fig2_trials: usize,
    /// Range of m for Figure 2 (the paper: 4 to 100).
    pub fig2_m: (usize, usize),
}

impl Default for StudyOptions {
    fn default() -> Self {
        StudyOptions {
            trials: 10_000,
            seed: 2011,
            fig1_plans: 10_000,
            fig1_points: 10,
            fig2_random_plans: 1000,
            fig2_trials: 2000,
            fig2_m: (4, 100),
        }
    }
}

/// Standard deviations in the units of the tables: lengths in mm, angles in degrees.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stds {
    /// σ(Δl_k), mm.
    pub dl_std: Vec<f64>,
    /// σ(Δθ_k), degrees.
    pub dtheta_std: Vec<f64>,
    /// σ(Δq_k), degrees.
    pub dq_std: Vec<f64>,
}

/// One Table II entry: the information matrix of an optimal plan and its accuracy.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table2Entry {
    /// Links.
    pub n: usize,
    /// Poses of the optimal (Fourier) plan used.
    pub m: usize,
    /// Diagonal of ΣJᵀJ divided by m: (l_1², …, l_n², 1, …, 1).
    pub diagonal_over_m: Vec<f64>,
    /// Largest |off-diagonal| of ΣJᵀJ relative to its largest entry (0 = diagonal).
    pub max_offdiag_relative: f64,
    /// D-efficiency of the plan.
    pub d_efficiency: f64,
    /// σ²(ΣJᵀJ)⁻¹ at σ = 0.1 mm.
    pub computed: Stds,
    /// Formula (25): σ/(√m·l_k) and σ/√m.
    pub formula_25: Stds,
}

/// One Table III case.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Table3Entry {
    /// Links.
    pub n: usize,
    /// Poses.
    pub m: usize,
    /// Whether the plan identifies every parameter.
    pub identifiable: bool,
    /// Why not, when not.
    pub reason: Option<String>,
    /// Monte Carlo results for both estimators (null when not identifiable).
    pub simulated: Option<Simulated>,
    /// σ²(ΣJᵀJ)⁻¹ (null when not identifiable).
    pub predicted: Option<Stds>,
    /// The values the paper prints (its "Δq" column holds Δθ figures).
    pub paper: PaperValues,
    /// Mean iterations of the iterative estimator.
    pub iterative_mean_iterations: Option<f64>,
}

/// Simulated standard deviations of both estimators.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Simulated {
    /// The exact estimator.
    pub exact: Stds,
    /// The paper's iterative estimator.
    pub iterative: Stds,
}

/// Values as printed in the paper.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PaperValues {
    /// ΔL column, mm.
    pub dl_std: Vec<f64>,
    /// Δq column, degrees.
    pub dq_std: Vec<f64>,
}

/// Summary statistics of a sample.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Smallest value.
    pub min: f64,
    /// First quartile.
    pub q1: f64,
    /// Median.
    pub median: f64,
    /// Mean.
    pub mean: f64,
    /// Third quartile.
    pub q3: f64,
    /// Largest value.
    pub max: f64,
}

/// A histogram over [lo, hi] with equal bins.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Histogram {
    /// Bin edges (bins + 1).
    pub edges: Vec<f64>,
    /// Counts per bin.
    pub counts: Vec<usize>,
}

/// One determinant's distribution in Figure 1.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fig1Series {
    /// Name: det_c, det_s or det_d.
    pub name: String,
    /// Summary over the random plans.
    pub summary: Summary,
    /// Histogram.
    pub histogram: Histogram,
    /// The optimal plan's value.
    pub optimal: f64,
    /// Share of random plans within 1% of the optimum.
    pub share_near_optimal: f64,
}

/// Figure 1: det(C′), det(S′), det(D′) of random plans against the optimal plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fig1 {
    /// Random plans.
    pub plans: usize,
    /// Points per plan.
    pub points: usize,
    /// The three series.
    pub series: Vec<Fig1Series>,
    /// The raw values: (det_c, det_s, det_d) per plan.
    #[serde(skip)]
    pub samples: Vec<[f64; 3]>,
    /// Median D-efficiency of the random plans.
    pub median_d_efficiency: f64,
}

/// One m of Figure 2.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fig2Point {
    /// Poses.
    pub m: usize,
    /// Optimal plan: formula (25).
    pub optimal_analytic: Stds,
    /// Optimal plan: Monte Carlo (exact estimator).
    pub optimal_simulated: Stds,
    /// Random plans: mean over plans of σ²(ΣJᵀJ)⁻¹ standard deviations.
    pub random_mean: Stds,
    /// Random plans: median over plans.
    pub random_median: Stds,
    /// Random plans that were not identifiable (left out of the averages).
    pub random_unidentifiable: usize,
}

/// Figure 2: accuracy against m for the 4-link arm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fig2 {
    /// Random plans per m.
    pub random_plans: usize,
    /// Trials per m for the optimal plan.
    pub trials: usize,
    /// The curve.
    pub points: Vec<Fig2Point>,
}

/// §VI's minimum number of experiments.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MinimumExperiments {
    /// The paper's target for σ(Δl), mm.
    pub target_dl_std: f64,
    /// The smallest m that reaches it, computed by the plan designer.
    pub computed_m: usize,
    /// The paper's printed m.
    pub paper_m: usize,
    /// σ(Δl) at the paper's m, mm.
    pub dl_std_at_paper_m: f64,
    /// σ(Δθ_k) at the paper's m, degrees (the figures the paper prints).
    pub dtheta_std_at_paper_m: Vec<f64>,
    /// σ(Δθ_k) at the computed m, degrees.
    pub dtheta_std_at_computed_m: Vec<f64>,
}

/// One difference between the paper and the computation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Erratum {
    /// Where in the paper.
    #[serde(rename = "where")]
    pub location: String,
    /// What the paper prints.
    pub paper: String,
    /// What armcal computes.
    pub computed: String,
    /// Why they differ.
    pub explanation: String,
}

/// The whole study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Study {
    /// Trials per Table III case.
    pub trials: usize,
    /// Seed.
    pub seed: u64,
    /// Table II.
    pub table2: Vec<Table2Entry>,
    /// Table III.
    pub table3: Vec<Table3Entry>,
    /// Figure 1.
    pub fig1: Fig1,
    /// Figure 2.
    pub fig2: Fig2,
    /// §VI's minimum number of experiments.
    pub minimum_experiments: MinimumExperiments,
    /// Errata.
    pub errata: Vec<Erratum>,
}

/// The paper's arm with n links.
pub fn paper_arm(n: usize) -> Arm {
    Arm::new(ArmSpec {
        name: Some(format!("paper-{n}link")),
        lengths: PAPER_LENGTHS[..n].to_vec(),
        sigma: Some(PAPER_SIGMA),
        ..ArmSpec::default()
    })
    .expect("the paper's lengths are valid")
}

/// The paper's errors for n links.
pub fn paper_errors(n: usize) -> GeometricErrors {
    GeometricErrors {
        dl: PAPER_DL[..n].to_vec(),
        dq: PAPER_DQ_DEG[..n].iter().map(|d| d.to_radians()).collect(),
        base: None,
    }
}

fn stds_from_cov(c: &crate::information::Covariance) -> Stds {
    Stds {
        dl_std: c.dl_std(),
        dtheta_std: c.dtheta_std().iter().map(|r| r.to_degrees()).collect(),
        dq_std: c.dq_std().iter().map(|r| r.to_degrees()).collect(),
    }
}

fn formula_25(arm: &Arm, m: usize, sigma: f64) -> Stds {
    let s = sigma / (m as f64).sqrt();
    let l = arm.lengths();
    Stds {
        dl_std: vec![s; arm.n()],
        dtheta_std: l.iter().map(|l| (s / l).to_degrees()).collect(),
        // docs/theory.md §1: σ(Δq_k) = (σ/√m)·√(1/l_k² + 1/l_(k−1)²).
        dq_std: (0..arm.n())
            .map(|k| {
                let v = if k == 0 {
                    1.0 / (l[0] * l[0])
                } else {
                    1.0 / (l[k] * l[k]) + 1.0 / (l[k - 1] * l[k - 1])
                };
                (s * v.sqrt()).to_degrees()
            })
            .collect(),
    }
}

/// An optimal plan of the paper's kind for (n, m): a Fourier plan when m ≥ n, else the
/// same construction with m poses (not identifiable: too few poses).
fn paper_plan(arm: &Arm, m: usize) -> Plan {
    match fourier(arm, m, 1) {
        Ok(p) => p,
        Err(_) => {
            // m < n: θ_k(p) = 2π·(k−1)·p/m, which cannot make n columns orthogonal.
            let rows: Vec<Vec<f64>> = (0..m)
                .map(|p| {
                    (0..arm.n())
                        .map(|k| {
                            if k == 0 {
                                0.0
                            } else {
                                2.0 * std::f64::consts::PI * p as f64 / m as f64
                            }
                        })
                        .collect()
                })
                .collect();
            Plan::from_rows(arm.n(), &rows).expect("rows have n angles")
        }
    }
}

fn summary(v: &mut [f64]) -> Summary {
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

fn histogram(v: &[f64], lo: f64, hi: f64, bins: usize) -> Histogram {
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

fn random_plan_stream(arm: &Arm, m: usize, seed: u64, stream: u64) -> Plan {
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

/// Table II: ΣJᵀJ under optimal plans of the 2-, 3- and 4-link arms, and formula (25).
pub fn table2(m: usize) -> Vec<Table2Entry> {
    (2..=4)
        .map(|n| {
            let arm = paper_arm(n);
            let plan = paper_plan(&arm, m);
            let info = Information::new(&arm, &plan);
            let a = info.real_matrix();
            let p = a.nrows();
            let amax = a.amax();
            let mut off: f64 = 0.0;
            for i in 0..p {
                for j in 0..p {
                    if i != j {
                        off = off.max(a[(i, j)].abs() / amax);
                    }
                }
            }
            let cov = info
                .covariance(PAPER_SIGMA)
                .expect("m ≥ n Fourier plans are identifiable");
            Table2Entry {
                n,
                m,
                diagonal_over_m: (0..p).map(|i| a[(i, i)] / m as f64).collect(),
                max_offdiag_relative: off,
                d_efficiency: info.d_efficiency(),
                computed: stds_from_cov(&cov),
                formula_25: formula_25(&arm, m, PAPER_SIGMA),
            }
        })
        .collect()
}

fn sim_stds(r: &crate::simulation::SimulationResult) -> Stds {
    Stds {
        dl_std: r.dl_std.clone(),
        dtheta_std: r.dtheta_std.iter().map(|v| v.to_degrees()).collect(),
        dq_std: r.dq_std.iter().map(|v| v.to_degrees()).collect(),
    }
}

/// Table III: Monte Carlo of both estimators for n = 2, 3, 4 and m = 3, 20.
pub fn table3(opts: &StudyOptions, progress: &(dyn Fn(usize) + Sync), cancel: &AtomicBool) -> Result<Vec<Table3Entry>> {
    let mut out = Vec::new();
    for row in &TABLE3_PRINTED {
        let arm = paper_arm(row.n);
        let truth = paper_errors(row.n);
        let plan = paper_plan(&arm, row.m);
        let info = Information::new(&arm, &plan);
        let id = info.identifiability();
        let paper = PaperValues {
            dl_std: row.dl.to_vec(),
            dq_std: row.dq.to_vec(),
        };
        if !id.identifiable() {
            out.push(Table3Entry {
                n: row.n,
                m: row.m,
                identifiable: false,
                reason: Some(id.to_string()),
                simulated: None,
                predicted: None,
                paper,
                iterative_mean_iterations: None,
            });
            continue;
        }
        let cov = info.covariance(PAPER_SIGMA).map_err(Error::NotIdentifiable)?;
        let run = |method| {
            let so = SimulationOptions {
                trials: opts.trials,
                seed: opts.seed,
                method,
                iterative: IterativeOptions::default(),
            };
            simulate(&arm, &plan, &truth, PAPER_SIGMA, &so, progress, cancel)
        };
        let ex = run(Method::Exact)?;
        let it = run(Method::Iterative)?;
        out.push(Table3Entry {
            n: row.n,
            m: row.m,
            identifiable: true,
            reason: None,
            simulated: Some(Simulated {
                exact: sim_stds(&ex),
                iterative: sim_stds(&it),
            }),
            predicted: Some(stds_from_cov(&cov)),
            paper,
            iterative_mean_iterations: Some(it.mean_iterations),
        });
    }
    Ok(out)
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

fn mean_median(v: &[Vec<f64>]) -> (Vec<f64>, Vec<f64>) {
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

/// §VI: the smallest m for σ(Δl) ≤ 0.001 mm.
pub fn minimum_experiments() -> Result<MinimumExperiments> {
    let arm = paper_arm(4);
    let dopts = DesignOptions {
        certify: false,
        ..DesignOptions::default()
    };
    let (m, _) = poses_for_target(&arm, PAPER_SIGMA, Some(SEC6_TARGET_MM), None, &dopts)?;
    let at = |mm: usize| formula_25(&arm, mm, PAPER_SIGMA);
    let paper_m = SEC6_PRINTED_EXPERIMENTS;
    Ok(MinimumExperiments {
        target_dl_std: SEC6_TARGET_MM,
        computed_m: m,
        paper_m,
        dl_std_at_paper_m: at(paper_m).dl_std[0],
        dtheta_std_at_paper_m: at(paper_m).dtheta_std,
        dtheta_std_at_computed_m: at(m).dtheta_std,
    })
}

/// A list as printed in the paper (shortest round-trip form: 0.058, not 0.0580).
fn printed_list(v: &[f64], unit: &str) -> String {
    let s: Vec<String> = v.iter().map(|x| format!("{x}")).collect();
    format!("{} {unit}", s.join(", "))
}

fn fmt_list(v: &[f64], unit: &str) -> String {
    let s: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
    format!("{} {unit}", s.join(", "))
}

/// The errata: every printed figure that the computation contradicts, each with the
/// computed value (docs/theory.md §6 and what the computation finds besides).
pub fn errata(table3: &[Table3Entry], minimum: &MinimumExperiments) -> Vec<Erratum> {
    let mut out = Vec::new();
    // Table III, checked entry by entry against the prediction (one unit in the last
    // printed digit, 0.001, is allowed for rounding).
    for e in table3 {
        let loc = format!("Table III, {}-link arm, {} points", e.n, e.m);
        match &e.predicted {
            None => out.push(Erratum {
                location: loc,
                paper: format!(
                    "ΔL = {}; Δq = {}",
                    printed_list(&e.paper.dl_std, "mm"),
                    printed_list(&e.paper.dq_std, "deg")
                ),
                computed: "not identifiable".into(),
                explanation: e.reason.clone().unwrap_or_default()
                    + ": 2n unknowns need n orthogonal columns of E, so m ≥ n (docs/theory.md §6)",
            }),
            Some(p) => {
                let bad_l: Vec<usize> = (0..e.n)
                    .filter(|&k| (e.paper.dl_std[k] - p.dl_std[k]).abs() > 0.001 + 1e-9)
                    .collect();
                if !bad_l.is_empty() {
                    out.push(Erratum {
                        location: format!("{loc}, ΔL"),
                        paper: printed_list(&e.paper.dl_std, "mm"),
                        computed: fmt_list(&p.dl_std, "mm"),
                        explanation: format!(
                            "σ/√m = 0.1/√{} = {:.4} mm under an optimal plan (formula 25)",
                            e.m, p.dl_std[0]
                        ),
                    });
                }
                let bad_t: Vec<usize> = (0..e.n)
                    .filter(|&k| (e.paper.dq_std[k] - p.dtheta_std[k]).abs() > 0.001 + 1e-9)
                    .collect();
                if !bad_t.is_empty() {
                    out.push(Erratum {
                        location: format!("{loc}, Δq"),
                        paper: printed_list(&e.paper.dq_std, "deg"),
                        computed: fmt_list(&p.dtheta_std, "deg"),
                        explanation: "σ/(√m·l_k) under an optimal plan (formula 25)".into(),
                    });
                }
            }
        }
    }
    // The Δq column holds Δθ figures.
    if let Some(e) = table3.iter().find(|e| e.n == 4 && e.m == 20) {
        if let Some(p) = &e.predicted {
            out.push(Erratum {
                location: "Table III, column \"Δq\" (all rows)".into(),
                paper: format!("Δq = {} (4 links, 20 points)", printed_list(&e.paper.dq_std, "deg")),
                computed: format!(
                    "σ(Δθ) = {}; σ(Δq) = {}",
                    fmt_list(&p.dtheta_std, "deg"),
                    fmt_list(&p.dq_std, "deg")
                ),
                explanation: "formula (25) gives the accuracy of the link orientation offsets Δθ_k; the joint offsets \
                              Δq_k = Δθ_k − Δθ_(k−1) have σ(Δq_k) = (σ/√m)·√(1/l_k² + 1/l_(k−1)²) (docs/theory.md §1)"
                    .into(),
            });
        }
    }
    out.push(Erratum {
        location: "§VI, experiments for 0.001 mm".into(),
        paper: format!(
            "{} experiments, giving {} for the angles",
            minimum.paper_m,
            printed_list(&SEC6_PRINTED_ANGLES_DEG, "deg")
        ),
        computed: format!(
            "{} experiments; {} experiments give σ(Δl) = {:.4} mm and σ(Δθ) = {}",
            minimum.computed_m,
            minimum.paper_m,
            minimum.dl_std_at_paper_m,
            fmt_list(&minimum.dtheta_std_at_paper_m, "deg")
        ),
        explanation: format!(
            "σ/√m ≤ {} needs m ≥ (0.1/{})² = {}; the printed angular figures are those of m = {}",
            SEC6_TARGET_MM, SEC6_TARGET_MM, minimum.computed_m, minimum.paper_m
        ),
    });
    let (m0, m1) = SEC6_PRINTED_REDUCTION_M;
    let s = |m: usize| PAPER_SIGMA / (m as f64).sqrt();
    out.push(Erratum {
        location: "§VI, reduction of the length error from 4 to 20 experiments".into(),
        paper: format!(
            "{} mm → {} mm",
            SEC6_PRINTED_REDUCTION_MM.0, SEC6_PRINTED_REDUCTION_MM.1
        ),
        computed: format!("{:.4} mm → {:.4} mm", s(m0), s(m1)),
        explanation: format!("σ/√m with σ = 0.1 mm at m = {m0} and m = {m1}"),
    });
    // C' = C/m, not C/n.
    let arm = paper_arm(4);
    let plan = paper_plan(&arm, 20);
    let info = Information::new(&arm, &plan);
    let det_c_over_n = (info.c() / 4.0).determinant();
    out.push(Erratum {
        location: "§V, eq. (20): C′ = [c_jk/n], S′ = [s_jk/n]".into(),
        paper: "normalisation by n".into(),
        computed: format!(
            "optimal plan, n = 4, m = 20: det(C/n) = {det_c_over_n:.1}, det(C/m) = {:.6}",
            info.det_c_prime()
        ),
        explanation:
            "the diagonal of C is m, so the normalisation that makes the optimum det C′ = 1 is C/m (docs/theory.md §3)"
                .into(),
    });
    // det S' vanishes for odd n.
    let arm3 = paper_arm(3);
    let max_det_s3 = (0..200)
        .map(|i| {
            let p = random_plan_stream(&arm3, 10, 1, i);
            (Information::new(&arm3, &p).s() / 10.0).determinant().abs()
        })
        .fold(0.0, f64::max);
    out.push(Erratum {
        location: "§V, eq. (20): |det S′| → min".into(),
        paper: "a criterion for every n".into(),
        computed: format!("3 links, 200 random plans: max |det S′| = {max_det_s3:.1e}"),
        explanation:
            "S is skew-symmetric, so det S′ = 0 for every plan when n is odd: the criterion says nothing (docs/theory.md §3)"
                .into(),
    });
    // The D criterion does apply.
    out.push(Erratum {
        location: "§V: \"the D-criterion is also not applicable here in its direct form\"".into(),
        paper: "D-criterion not applicable".into(),
        computed: format!(
            "det ΣJᵀJ = Πl_k²·det(G)² ≤ Πl_k²·m^(2n); optimal plan: D-efficiency = {:.12}",
            info.d_efficiency()
        ),
        explanation:
            "with G = EᴴE, Hadamard's inequality bounds det G by m^n with equality iff (21): the plain D criterion \
                      applies and agrees with D* (docs/theory.md §3)"
                .into(),
    });
    // Base frame.
    let arm_b = Arm::new(ArmSpec {
        lengths: PAPER_LENGTHS.to_vec(),
        base_offset: true,
        ..ArmSpec::default()
    })
    .expect("valid arm");
    let info_b = Information::new(&arm_b, &plan);
    out.push(Erratum {
        location: "§II, model (1)".into(),
        paper: "no base frame".into(),
        computed: format!(
            "with a base offset (x₀, y₀) the paper's optimal plan (q₁ constant) has rank {} of {}",
            info_b.rank(),
            arm_b.params()
        ),
        explanation:
            "a laser tracker measures in its own frame; the base position must be identified too, and a plan \
                      with constant q₁ cannot separate it from link 1 (docs/theory.md §2; armcal's Fourier plans use f_k = k)"
                .into(),
    });
    out.push(Erratum {
        location: "§IV, after eq. (15): E(ε_a·ε_aᵀ) = σ²·I_2n".into(),
        paper: "identity of size 2n × 2n".into(),
        computed: format!("ε_a stacks 2m = {} errors for m = 20", 2 * 20),
        explanation: "the noise covariance is σ²·I_2m; (16) follows with that size".into(),
    });
    out.push(Erratum {
        location: "§IV, eq. (18): A_jj = m·l_j·l_k".into(),
        paper: "m·l_j·l_k".into(),
        computed: {
            let a = info.real_matrix();
            format!("ΣJᵀJ_11 = {:.1} = m·l_1² = {:.1}", a[(0, 0)], 20.0 * 260f64.powi(2))
        },
        explanation: "on the diagonal j = k, so A_jj = m·l_j²".into(),
    });
    out.push(Erratum {
        location: "§III, P_0i after eq. (6)".into(),
        paper: "P_0i = [Σ l_k cos θ_k, −Σ l_k sin θ_k]ᵀ".into(),
        computed: "y = +Σ l_k sin θ_k (model 1)".into(),
        explanation: "a sign typo: the nominal position is model (1) with zero errors".into(),
    });
    out.push(Erratum {
        location: "Table I, 3-link notation".into(),
        paper: "s_3i = sin(q_2i + q_3i)".into(),
        computed: "s_23i = sin(q_2i + q_3i)".into(),
        explanation: "a label typo: s_3i is sin q_3i, defined just before".into(),
    });
    out
}

/// Runs the whole study.
pub fn run(opts: &StudyOptions, progress: &(dyn Fn(usize) + Sync), cancel: &AtomicBool) -> Result<Study> {
    if opts.trials < 2 || opts.fig2_trials < 2 || opts.fig1_plans == 0 || opts.fig2_random_plans == 0 {
        return Err(crate::error::OptionsError::OutOfRange {
            name: "trials",
            value: opts.trials as f64,
            requirement: "at least 2 trials and 1 plan",
        }
        .into());
    }
    let table2 = table2(20);
    let table3 = table3(opts, progress, cancel)?;
    let fig1 = fig1(opts);
    let fig2 = fig2(opts, cancel)?;
    let minimum_experiments = minimum_experiments()?;
    let errata = errata(&table3, &minimum_experiments);
    Ok(Study {
        trials: opts.trials,
        seed: opts.seed,
        table2,
        table3,
        fig1,
        fig2,
        minimum_experiments,
        errata,
    })
}

/// The information matrix of an optimal plan as a dense matrix, for display.
pub fn table2_matrix(n: usize, m: usize) -> DMatrix<f64> {
    let arm = paper_arm(n);
    Information::new(&arm, &paper_plan(&arm, m)).real_matrix()
}
