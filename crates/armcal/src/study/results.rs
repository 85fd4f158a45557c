//! What the study computes: the options and the result types (serialised as
//! `reproduce --json`).

use serde::Serialize;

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
