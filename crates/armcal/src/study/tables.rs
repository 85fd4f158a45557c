//! Tables II and III: the information matrix of an optimal plan with the accuracy of
//! formula (25), and the Monte Carlo spread of both estimators beside the prediction.

use std::sync::atomic::AtomicBool;

use nalgebra::DMatrix;

use crate::design::{fourier, poses_for_target, AccuracyTarget, DesignOptions};
use crate::error::{Error, Result};
use crate::estimate::{IterativeOptions, Method};
use crate::information::Information;
use crate::model::plan::Plan;
use crate::model::planar::arm::PlanarArm;
use crate::simulation::{simulate, SimulationOptions};

use crate::study::paper::*;
use crate::study::results::*;

pub(crate) fn stds_from_cov(c: &crate::information::Covariance) -> Stds {
    Stds {
        dl_std: c.dl_std(),
        dtheta_std: c.dtheta_std().iter().map(|r| r.to_degrees()).collect(),
        dq_std: c.dq_std().iter().map(|r| r.to_degrees()).collect(),
    }
}

pub(crate) fn formula_25(arm: &PlanarArm, m: usize, sigma: f64) -> Stds {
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
pub(crate) fn paper_plan(arm: &PlanarArm, m: usize) -> Plan {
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

pub(crate) fn sim_stds(r: &crate::simulation::SimulationResult) -> Stds {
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

/// §VI: the smallest m for σ(Δl) ≤ 0.001 mm.
pub fn minimum_experiments() -> Result<MinimumExperiments> {
    let arm = paper_arm(4);
    let dopts = DesignOptions {
        certify: false,
        ..DesignOptions::default()
    };
    let target = AccuracyTarget {
        sigma: PAPER_SIGMA,
        dl_std: Some(SEC6_TARGET_MM),
        dtheta_std_rad: None,
    };
    let m = poses_for_target(&arm, &target, &dopts)?.m;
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

/// The information matrix of an optimal plan as a dense matrix, for display.
pub fn table2_matrix(n: usize, m: usize) -> DMatrix<f64> {
    let arm = paper_arm(n);
    Information::new(&arm, &paper_plan(&arm, m)).real_matrix()
}
