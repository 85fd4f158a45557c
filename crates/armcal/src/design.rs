//! Optimal calibration plans (docs/theory.md §4): closed forms with efficiency 1, a numerical
//! exact design by coordinate exchange, random plans, and a certificate of efficiency
//! from the equivalence theorem.
//!
//! Every criterion is a function of the complex information matrix G = EᴴE, whose
//! diagonal is fixed at m; G = m·I (condition (21)) is optimal for D, A, E and G at once.
//!
//! - **Fourier plans**: θ_k(p) = φ_p + α_k + 2π·f_k·p/m with f_k distinct mod m gives
//!   G_jk = Σ_p e^{2πi(f_k−f_j)p/m} = 0. Joint k then takes the values
//!   α + 2π·j/s, s = m/gcd(f_k − f_(k−1), m): they fit a joint range of width w when
//!   2π(1 − 1/s) ≤ w.
//! - **Two-level plans**: q_k ∈ {α_k, α_k + π} gives e^{i(θ_k−θ_j)} = ±e^{iconst}; with
//!   P_k the parity of the choices up to link k, G_jk = 0 iff the ±1 vectors (−1)^{P_k}
//!   are orthogonal. They need joint ranges of width ≥ π (|q_j| ≤ 90° when centred).
//! - **Exchange**: each pose's joints are moved in turn to the best value on a line
//!   search; moving one pose is the rank-2 change G' = G − eᴴe + e'ᴴe', so det G' and G'⁻¹
//!   follow from the matrix determinant lemma and Sherman–Morrison at O(p²).
//! - **Certificate**: for the approximate design ξ_a found by a multiplicative algorithm,
//!   det G(ξ*) ≤ det G(ξ_a)·(max_x d(x, ξ_a)/p)^p with d(x, ξ) = e_x G(ξ)⁻¹ e_xᴴ
//!   (AM–GM on the eigenvalues of G(ξ_a)⁻¹G(ξ*)); the maximum is bounded rigorously by
//!   branch and bound over the joint box with a second-order Taylor margin. Since the
//!   best exact m-point plan has G ≤ m·G(ξ*) in determinant, the plan's efficiency
//!   against it is at least (det G/m^p)^{1/p} / (det G(ξ_a)^{1/p}·max d/p).

pub use crate::infeasibility::Infeasibility;

use std::f64::consts::PI;
use std::fmt;
use std::sync::atomic::{AtomicBool, Ordering as AtomicOrdering};

use nalgebra::DMatrix;
use num_complex::Complex64;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::arm::{Arm, JointRange};
use crate::criteria::{a_value, e_value, g_value, log_det, quad, Criterion};
use crate::error::{Error, OptionsError, Result};
use crate::feasible::{wrap_pi, Feasible};
use crate::information::{design_row, Information};
use crate::plan::Plan;
use crate::trig_bound::{self, Budget, TrigForm};
use crate::weighted_design::{best_start, optimize_weighted};

/// How to design the plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlanMethod {
    /// A closed form when one satisfies the constraints, else `Optimize`.
    #[default]
    Auto,
    /// Fourier plan (closed form).
    Fourier,
    /// Two-level ±90° plan (closed form).
    TwoLevel,
    /// Numerical exact design by coordinate exchange.
    Optimize,
    /// Uniform random poses from the feasible set (the baseline).
    Random,
}

impl PlanMethod {
    /// The name on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            PlanMethod::Auto => "auto",
            PlanMethod::Fourier => "fourier",
            PlanMethod::TwoLevel => "two-level",
            PlanMethod::Optimize => "optimize",
            PlanMethod::Random => "random",
        }
    }
}

/// A reason why no plan can reach D-efficiency 1 (docs/theory.md §4).
#[derive(Debug, Clone, PartialEq)]
pub struct Limitation {
    /// The joint (1-based).
    pub joint: usize,
    /// Its range width, degrees.
    pub width_deg: f64,
}

impl fmt::Display for Limitation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "joint {}'s range is {:.1}° wide, less than 180°: c_(j−1,j) ≥ m·cos(q_max) > 0, so no plan reaches D-efficiency 1",
            self.joint, self.width_deg
        )
    }
}

/// The joints whose ranges make efficiency 1 impossible: j ≥ 2 (and j = 1 with a base
/// offset) with a range narrower than π.
pub fn efficiency_limitations(arm: &Arm) -> Vec<Limitation> {
    let first = usize::from(!arm.base_offset());
    arm.limits()
        .iter()
        .enumerate()
        .skip(first)
        .filter(|(_, l)| l.width() < PI - 1e-12)
        .map(|(j, l)| Limitation {
            joint: j + 1,
            width_deg: l.width().to_degrees(),
        })
        .collect()
}

/// Options of plan design (argmin-style: defaults, checked by `validate`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignOptions {
    /// Method.
    pub method: PlanMethod,
    /// Criterion for `Optimize`.
    pub criterion: Criterion,
    /// Seed of random starts and random plans.
    pub seed: u64,
    /// Random starts of the exchange.
    pub starts: usize,
    /// Sweeps over all poses per start, at most.
    pub max_sweeps: usize,
    /// Stop a start when a sweep improves the criterion by less than this (relative).
    /// Default √ε.
    pub tolerance: f64,
    /// Compute the certificate (criterion D).
    pub certify: bool,
    /// Refine the exchange's plan continuously (criteria D and A): all poses at once,
    /// with the exact gradient, the limits and the region kept exactly.
    pub refine: bool,
}

impl Default for DesignOptions {
    fn default() -> Self {
        DesignOptions {
            method: PlanMethod::Auto,
            criterion: Criterion::D,
            seed: 1,
            starts: 10,
            max_sweeps: 200,
            tolerance: f64::EPSILON.sqrt(),
            certify: true,
            refine: true,
        }
    }
}

impl DesignOptions {
    /// Checks the options.
    pub fn validate(&self) -> Result<(), OptionsError> {
        if self.starts == 0 {
            return Err(OptionsError::OutOfRange {
                name: "starts",
                value: 0.0,
                requirement: "at least 1",
            });
        }
        if self.max_sweeps == 0 {
            return Err(OptionsError::OutOfRange {
                name: "max_sweeps",
                value: 0.0,
                requirement: "at least 1",
            });
        }
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Err(OptionsError::OutOfRange {
                name: "tolerance",
                value: self.tolerance,
                requirement: "in (0, 1)",
            });
        }
        Ok(())
    }
}

/// A certificate of D-efficiency against the best plan under the arm's constraints.
#[derive(Debug, Clone, PartialEq)]
pub struct Certificate {
    /// Rigorous lower bound on the plan's D-efficiency relative to the best exact plan
    /// of the same size under the same limits (1 for a proven optimum).
    pub lower_bound: f64,
    /// Rigorous upper bound on max_x d(x, ξ_a) over the joint box (p at an optimum).
    pub max_variance_bound: f64,
    /// Lower bound p / max d on the approximate design's efficiency.
    pub approximate_efficiency: f64,
    /// Support points of the approximate design (weight > 1e-3).
    pub support: usize,
    /// Branch-and-bound cells evaluated.
    pub cells: usize,
    /// True when the bound used the Hadamard inequality alone (efficiency 1).
    pub hadamard: bool,
    /// A proven upper bound on the D-efficiency (against the Hadamard bound) of any plan
    /// of any size under the limits and the region: det G(ξ_a)^{1/p}·max d/p. Below 1
    /// when the constraints exclude efficiency 1; it says what they cost.
    pub best_possible: f64,
    /// True when the branch and bound reached its tolerance; false when the work budget
    /// ran out first (the bound is still proven, only looser).
    pub complete: bool,
}

/// A designed plan with its scores.
#[derive(Debug, Clone)]
pub struct DesignedPlan {
    /// The poses.
    pub plan: Plan,
    /// The method that produced it (`Auto` resolves to the one used).
    pub method: PlanMethod,
    /// The criterion.
    pub criterion: Criterion,
    /// D-efficiency against the Hadamard bound.
    pub d_efficiency: f64,
    /// The certificate (criterion D, when requested).
    pub certificate: Option<Certificate>,
    /// Why efficiency 1 is impossible, if it is.
    pub limitations: Vec<Limitation>,
    /// Why closed forms were not used (for `Auto`).
    pub fallbacks: Vec<Infeasibility>,
    /// True when every pose is inside the region (or there is no region).
    pub inside_region: bool,
}

/// Interruption and progress of a long design (the certificate dominates).
#[derive(Clone, Copy, Default)]
pub struct DesignHooks<'a> {
    /// Polled by the certificate; when set, the design returns [`Error::Cancelled`].
    pub cancel: Option<&'a AtomicBool>,
    /// Called with the fraction of the certificate's budget used (0..=1).
    pub progress: Option<&'a (dyn Fn(f64) + Sync)>,
}

/// Designs a plan of m poses for the arm.
pub fn design(arm: &Arm, m: usize, opts: &DesignOptions) -> Result<DesignedPlan> {
    design_with(arm, m, opts, &DesignHooks::default())
}

/// Work units of one line search of the exchange (about 30 candidate evaluations of
/// O(p_c²) each), to scale the certificate's budget to the design's own work.
fn line_search_work(pc: usize) -> f64 {
    30.0 * (pc * pc) as f64
}

/// [`design`] with a cancel flag and a progress callback for the certificate, whose
/// budget is max([`CERTIFICATE_FLOOR_WORK`], 20 × the exchange's work).
pub fn design_with(arm: &Arm, m: usize, opts: &DesignOptions, hooks: &DesignHooks) -> Result<DesignedPlan> {
    opts.validate()?;
    let work = std::sync::atomic::AtomicUsize::new(0);
    let pc = arm.complex_params();
    if m < pc && opts.method != PlanMethod::Random {
        return Err(Error::Infeasible(Infeasibility::TooFewPoses { m, min: pc }));
    }
    if m == 0 {
        return Err(Error::Infeasible(Infeasibility::TooFewPoses { m, min: pc }));
    }
    let mut fallbacks = Vec::new();
    // Under a noise model that is not iid isotropic (anisotropic device, encoder noise)
    // the closed forms are no longer optimal: optimise the weighted information.
    if let Some(noise) = arm.weighted_noise() {
        if matches!(opts.criterion, Criterion::G | Criterion::Test) {
            return Err(OptionsError::Conflict(
                "under a [noise] model plan supports the criteria d, a and e (on the weighted information)",
            )
            .into());
        }
        if matches!(opts.method, PlanMethod::Auto | PlanMethod::Optimize) {
            let plan = optimize_weighted(
                arm,
                m,
                noise,
                opts.criterion,
                opts.starts,
                opts.max_sweeps.min(60),
                opts.seed,
            )?;
            let info = Information::new(arm, &plan);
            let feas = Feasible::new(arm);
            let inside_region = plan.poses().all(|q| feas.contains(q));
            return Ok(DesignedPlan {
                d_efficiency: info.d_efficiency(),
                plan,
                method: PlanMethod::Optimize,
                criterion: opts.criterion,
                certificate: None,
                limitations: efficiency_limitations(arm),
                fallbacks: vec![Infeasibility::NoiseModel],
                inside_region,
            });
        }
    }
    let (plan, method) = match opts.method {
        PlanMethod::Fourier => (
            fourier(arm, m, opts.seed).map_err(Error::Infeasible)?,
            PlanMethod::Fourier,
        ),
        PlanMethod::TwoLevel => (two_level(arm, m).map_err(Error::Infeasible)?, PlanMethod::TwoLevel),
        PlanMethod::Optimize => (optimize_inner(arm, m, opts, &work)?, PlanMethod::Optimize),
        PlanMethod::Random => (
            random_plan(arm, m, opts.seed).map_err(Error::Infeasible)?,
            PlanMethod::Random,
        ),
        PlanMethod::Auto => match two_level(arm, m) {
            Ok(p) => (p, PlanMethod::TwoLevel),
            Err(e1) => {
                fallbacks.push(e1);
                match fourier(arm, m, opts.seed) {
                    Ok(p) => (p, PlanMethod::Fourier),
                    Err(e2) => {
                        fallbacks.push(e2);
                        (optimize_inner(arm, m, opts, &work)?, PlanMethod::Optimize)
                    }
                }
            }
        },
    };
    let info = Information::new(arm, &plan);
    let d_efficiency = info.d_efficiency();
    let certificate = if opts.certify && opts.criterion == Criterion::D && m >= pc {
        let design_work = work.load(AtomicOrdering::Relaxed) as f64 * line_search_work(pc);
        let copts = CertifyOptions {
            seed: opts.seed,
            work: CERTIFICATE_FLOOR_WORK.max(20.0 * design_work),
            cancel: hooks.cancel,
            progress: hooks.progress,
        };
        Some(certify_with(arm, &plan, &copts)?)
    } else {
        None
    };
    let feas = Feasible::new(arm);
    let inside_region = plan.poses().all(|q| feas.contains(q));
    Ok(DesignedPlan {
        plan,
        method,
        criterion: opts.criterion,
        d_efficiency,
        certificate,
        limitations: efficiency_limitations(arm),
        fallbacks,
        inside_region,
    })
}

/// Designs a plan of m poses for the test-pose criterion (docs/theory.md §5) with
/// [`optimize_for_test_poses`], scored like [`design`].
pub fn design_for_test_poses(arm: &Arm, m: usize, opts: &DesignOptions, test: &Plan) -> Result<DesignedPlan> {
    let pc = arm.complex_params();
    if m < pc {
        return Err(Error::Infeasible(Infeasibility::TooFewPoses { m, min: pc }));
    }
    let plan = optimize_for_test_poses(arm, m, opts, test)?;
    let info = Information::new(arm, &plan);
    let feas = Feasible::new(arm);
    let inside_region = plan.poses().all(|q| feas.contains(q));
    Ok(DesignedPlan {
        inside_region,
        d_efficiency: info.d_efficiency(),
        plan,
        method: PlanMethod::Optimize,
        criterion: Criterion::Test,
        certificate: None,
        limitations: efficiency_limitations(arm),
        fallbacks: Vec::new(),
    })
}

/// Places `values` (given as fractions j/s of a turn) in a joint range: for a full
/// joint wrapped into (−π, π], otherwise shifted so that the set is centred in the range
/// (offset `t` ∈ [0, 1] moves it within its slack).
fn place(range: &JointRange, s: usize, j: usize, t: f64) -> f64 {
    let a = 2.0 * PI * j as f64 / s as f64;
    if range.is_full() {
        wrap_pi(a + 2.0 * PI * t / s as f64)
    } else {
        let span = 2.0 * PI * (1.0 - 1.0 / s as f64);
        let slack = (range.width() - span).max(0.0);
        (range.min + t * slack + a).min(range.max)
    }
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

/// A Fourier plan of m poses (docs/theory.md §4): efficiency 1 whenever the joint ranges
/// admit distinct frequencies. q_1 is chosen per pose to keep the end-effector in the
/// region (without a base offset it does not change G).
pub fn fourier(arm: &Arm, m: usize, seed: u64) -> Result<Plan, Infeasibility> {
    let n = arm.n();
    let base = arm.base_offset();
    let pc = arm.complex_params();
    if m < pc {
        return Err(Infeasibility::TooFewPoses { m, min: pc });
    }
    // Joints that carry a frequency step: 2..n, and 1 with a base offset.
    let first = usize::from(!base);
    let joints: Vec<usize> = (first..n).collect();
    let mut allowed: Vec<Vec<usize>> = Vec::new();
    for &j in &joints {
        let lim = arm.limits()[j];
        let ok: Vec<usize> = (1..m)
            .filter(|&d| {
                let s = m / gcd(d, m);
                lim.is_full() || 2.0 * PI * (1.0 - 1.0 / s as f64) <= lim.width() + 1e-12
            })
            .collect();
        if ok.is_empty() {
            return Err(Infeasibility::FourierJoint {
                joint: j + 1,
                width_deg: lim.width().to_degrees(),
            });
        }
        allowed.push(ok);
    }
    let feas = Feasible::new(arm);
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x005e_edf0_u64);
    let mut solutions = 0usize;
    let mut nodes = 0usize;
    let mut found_freq = false;
    // Depth-first search over frequency steps; for each complete assignment try a few
    // phase placements until every pose fits the region.
    let mut steps = vec![0usize; joints.len()];
    let mut used = vec![false; m];
    used[0] = true; // f = 0: link 1 without a base offset, the base column with one.
    let mut result: Option<Plan> = None;
    #[allow(clippy::too_many_arguments)]
    fn dfs(
        level: usize,
        f: usize,
        allowed: &[Vec<usize>],
        m: usize,
        used: &mut [bool],
        steps: &mut [usize],
        nodes: &mut usize,
        visit: &mut dyn FnMut(&[usize]) -> bool,
    ) -> bool {
        *nodes += 1;
        if *nodes > 200_000 {
            return true;
        }
        if level == allowed.len() {
            return visit(steps);
        }
        for &d in &allowed[level] {
            let nf = (f + d) % m;
            if used[nf] {
                continue;
            }
            used[nf] = true;
            steps[level] = d;
            let stop = dfs(level + 1, nf, allowed, m, used, steps, nodes, visit);
            used[nf] = false;
            if stop {
                return true;
            }
        }
        false
    }
    let mut visit = |steps: &[usize]| -> bool {
        found_freq = true;
        solutions += 1;
        let tries = if arm.region().is_some() { 12 } else { 1 };
        for attempt in 0..tries {
            let ts: Vec<f64> = (0..joints.len())
                .map(|_| if attempt == 0 { 0.5 } else { rng.random::<f64>() })
                .collect();
            let mut rows = Vec::with_capacity(m);
            let mut ok = true;
            for p in 0..m {
                let mut q = vec![0.0; n];
                for (i, &j) in joints.iter().enumerate() {
                    let d = steps[i];
                    let g = gcd(d, m);
                    let s = m / g;
                    let jj = (d * p) % m / g;
                    q[j] = place(&arm.limits()[j], s, jj, ts[i]);
                }
                if !base {
                    let lim = arm.limits()[0];
                    q[0] = match arm.region() {
                        Some(_) => match feas.choose_q1(&q, 0.5) {
                            Some(v) => v,
                            None => {
                                ok = false;
                                break;
                            }
                        },
                        None => {
                            if lim.is_full() {
                                0.0
                            } else {
                                lim.middle()
                            }
                        }
                    };
                } else if !feas.contains(&q) {
                    ok = false;
                    break;
                }
                rows.push(q);
            }
            if ok {
                result = Plan::from_rows(n, &rows).ok();
                return true;
            }
        }
        solutions >= 64
    };
    dfs(0, 0, &allowed, m, &mut used, &mut steps, &mut nodes, &mut visit);
    match result {
        Some(p) => Ok(p),
        None if found_freq => Err(Infeasibility::Region { method: "Fourier" }),
        None => Err(Infeasibility::FourierFrequencies { m }),
    }
}

/// The smallest set of `c` mutually orthogonal balanced ±1 columns of length m₀ (the
/// first being all +1), found by depth-first search over m₀ = 1, 2, 4, 8, 12, 16, or by
/// Sylvester's construction beyond. Columns are bit masks (bit p set: −1 at pose p).
pub fn two_level_fraction(c: usize) -> Option<(usize, Vec<u64>)> {
    if c == 1 {
        return Some((1, vec![0]));
    }
    for m0 in [2usize, 4, 8, 12, 16] {
        if m0 < c {
            continue;
        }
        let half = m0 / 2;
        let cands: Vec<u64> = (0u64..(1u64 << m0))
            .filter(|v| v & 1 == 0 && v.count_ones() as usize == half)
            .collect();
        let mut chosen = vec![0u64];
        if search_fraction(&cands, &mut chosen, c, half, 0, &mut 0usize) {
            return Some((m0, chosen));
        }
    }
    // Sylvester–Hadamard: column k of H_{2^r} is the parity of (p & k).
    let m0 = c.next_power_of_two();
    if m0 > 64 {
        return None;
    }
    let cols = (0..c as u64)
        .map(|k| {
            (0..m0 as u64)
                .filter(|p| (p & k).count_ones() % 2 == 1)
                .fold(0u64, |acc, p| acc | (1 << p))
        })
        .collect();
    Some((m0, cols))
}

fn search_fraction(
    cands: &[u64],
    chosen: &mut Vec<u64>,
    c: usize,
    half: usize,
    from: usize,
    nodes: &mut usize,
) -> bool {
    if chosen.len() == c {
        return true;
    }
    *nodes += 1;
    if *nodes > 2_000_000 {
        return false;
    }
    for i in from..cands.len() {
        let v = cands[i];
        if chosen.iter().skip(1).all(|&u| (u ^ v).count_ones() as usize == half) {
            chosen.push(v);
            if search_fraction(cands, chosen, c, half, i + 1, nodes) {
                return true;
            }
            chosen.pop();
        }
    }
    false
}

/// A two-level plan (docs/theory.md §4): q_j ∈ {α_j, α_j + π} for j ≥ 2 (and j = 1 with a
/// base offset), α_j centring the pair in the joint's range (±90° for a symmetric or
/// unrestricted joint). For m = 2^(c−1) it is the full factorial; otherwise the smallest
/// balanced fraction found by search, repeated m/m₀ times with q_1 spread over the
/// admissible rotations.
pub fn two_level(arm: &Arm, m: usize) -> Result<Plan, Infeasibility> {
    let n = arm.n();
    let base = arm.base_offset();
    let pc = arm.complex_params();
    if m < pc {
        return Err(Infeasibility::TooFewPoses { m, min: pc });
    }
    let first = usize::from(!base);
    for j in first..n {
        let l = arm.limits()[j];
        if l.width() < PI - 1e-12 {
            return Err(Infeasibility::TwoLevelJoint {
                joint: j + 1,
                width_deg: l.width().to_degrees(),
            });
        }
    }
    let alpha = |j: usize| -> f64 {
        let l = arm.limits()[j];
        if l.is_full() {
            -PI / 2.0
        } else {
            l.min + 0.5 * (l.width() - PI)
        }
    };
    // Parity columns P: without a base, P_1 ≡ 0 is the constant column; with a base, the
    // base column is the constant and P_1..P_n are free.
    let c = pc;
    // Column parities P_col(p): the full factorial uses the bits of p directly (any
    // size); a fraction stores its columns as bit masks over its m₀ ≤ 64 poses.
    let full = c > 1 && c <= 24 && m == 1usize << (c - 1);
    let (m0, cols): (usize, Vec<u64>) = if full {
        (m, Vec::new())
    } else {
        two_level_fraction(c).ok_or(Infeasibility::TwoLevelFraction { columns: c })?
    };
    let column_parity = |col: usize, p: usize| -> u64 {
        if col == 0 {
            0
        } else if full {
            ((p >> (col - 1)) & 1) as u64
        } else {
            (cols[col] >> p) & 1
        }
    };
    if !m.is_multiple_of(m0) {
        return Err(Infeasibility::TwoLevelSize { m, fraction: m0 });
    }
    let reps = m / m0;
    let feas = Feasible::new(arm);
    let mut rows = Vec::with_capacity(m);
    for r in 0..reps {
        for p in 0..m0 {
            // Parities of the links: column index 0 is the constant.
            let parity = |link: usize| column_parity(if base { link + 1 } else { link }, p);
            let mut q = vec![0.0; n];
            for j in first..n {
                let b = if j == 0 { parity(0) } else { parity(j) ^ parity(j - 1) };
                q[j] = alpha(j) + PI * b as f64;
            }
            if !base {
                let t = (r as f64 + 0.5) / reps as f64;
                let lim = arm.limits()[0];
                q[0] = match arm.region() {
                    Some(_) => feas
                        .choose_q1(&q, t)
                        .ok_or(Infeasibility::Region { method: "two-level" })?,
                    None if lim.is_full() => wrap_pi(2.0 * PI * (t - 0.5)),
                    None => lim.min + t * lim.width(),
                };
            } else if !feas.contains(&q) {
                return Err(Infeasibility::Region { method: "two-level" });
            }
            rows.push(q);
        }
    }
    Plan::from_rows(n, &rows).map_err(|_| Infeasibility::NoFeasiblePose)
}

/// m poses drawn uniformly from the feasible set.
pub fn random_plan(arm: &Arm, m: usize, seed: u64) -> Result<Plan, Infeasibility> {
    let feas = Feasible::new(arm);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let rows: Option<Vec<Vec<f64>>> = (0..m).map(|_| feas.sample(&mut rng, 100_000)).collect();
    let rows = rows.ok_or(Infeasibility::NoFeasiblePose)?;
    Plan::from_rows(arm.n(), &rows).map_err(|_| Infeasibility::NoFeasiblePose)
}

/// The coordinate-exchange state of one start.
struct Exchange<'a> {
    arm: &'a Arm,
    feas: Feasible<'a>,
    criterion: Criterion,
    candidates: &'a [Vec<Complex64>],
    pc: usize,
    q: Vec<Vec<f64>>,
    e: Vec<Vec<Complex64>>,
    g: DMatrix<Complex64>,
    b: DMatrix<Complex64>,
}

impl<'a> Exchange<'a> {
    fn new(arm: &'a Arm, criterion: Criterion, candidates: &'a [Vec<Complex64>], q: Vec<Vec<f64>>) -> Self {
        let pc = arm.complex_params();
        let e: Vec<Vec<Complex64>> = q
            .iter()
            .map(|qq| {
                let mut r = vec![Complex64::new(0.0, 0.0); pc];
                design_row(arm, qq, &mut r);
                r
            })
            .collect();
        let mut x = Exchange {
            arm,
            feas: Feasible::new(arm),
            criterion,
            candidates,
            pc,
            q,
            e,
            g: DMatrix::zeros(pc, pc),
            b: DMatrix::zeros(pc, pc),
        };
        x.refresh();
        x
    }

    /// Recomputes G and G⁻¹ from scratch (a small ridge keeps a singular start usable).
    fn refresh(&mut self) {
        let pc = self.pc;
        let mut g = DMatrix::<Complex64>::zeros(pc, pc);
        for r in &self.e {
            for j in 0..pc {
                for k in 0..pc {
                    g[(j, k)] += r[j].conj() * r[k];
                }
            }
        }
        self.g = g;
        self.b = match self.g.clone().cholesky() {
            Some(c) => c.inverse(),
            None => {
                // A singular start: a small ridge keeps the updates defined until the
                // exchange has made G regular.
                let mut gg = self.g.clone();
                for i in 0..pc {
                    gg[(i, i)] += 1e-9 * self.e.len() as f64;
                }
                gg.cholesky()
                    .map(|c| c.inverse())
                    .unwrap_or_else(|| DMatrix::identity(pc, pc))
            }
        };
    }

    /// The criterion value to maximise for an information matrix.
    fn value_of(&self, g: &DMatrix<Complex64>) -> f64 {
        match self.criterion {
            Criterion::D => log_det(g),
            Criterion::A => -a_value(g),
            Criterion::E => e_value(g),
            Criterion::G | Criterion::Test => -g_value(g, self.candidates),
        }
    }

    fn value(&self) -> f64 {
        self.value_of(&self.g)
    }

    /// Is pose `q` feasible? Without a base offset only the relative joints matter and
    /// q_1 is chosen at the end.
    fn feasible(&self, q: &[f64]) -> bool {
        if self.arm.base_offset() {
            self.feas.contains(q)
        } else {
            self.feas.relative_feasible(q)
        }
    }

    /// The new design row for pose i with joint j moved by δ: columns of links ≥ j turn
    /// by e^{iδ}.
    fn moved_row(&self, i: usize, j: usize, delta: f64) -> Vec<Complex64> {
        let w = Complex64::from_polar(1.0, delta);
        let mut r = self.e[i].clone();
        for v in r.iter_mut().take(self.arm.n()).skip(j) {
            *v *= w;
        }
        r
    }

    /// det(G')/det(G) for replacing row e by e' (rank-2 matrix determinant lemma):
    /// (1 + e'Be'ᴴ)(1 − eBeᴴ) + |e'Beᴴ|².
    fn det_ratio(&self, e_old: &[Complex64], e_new: &[Complex64]) -> f64 {
        let bn = mul(&self.b, e_new);
        let nn = dot(e_new, &bn).re;
        let on = dot(e_old, &bn); // e·B·e′ᴴ = conj(e′·B·eᴴ)
        let oo = dot(e_old, &mul(&self.b, e_old)).re;
        (1.0 + nn) * (1.0 - oo) + on.norm_sqr()
    }

    /// tr(G'⁻¹) for replacing row e by e', in O(p²) by two Sherman–Morrison steps:
    /// adding e' gives B₁ = B − (Be′ᴴ)(e′B)/(1 + e′Be′ᴴ) with
    /// tr B₁ = tr B − ‖Be′ᴴ‖²/(1 + e′Be′ᴴ); removing e then adds
    /// ‖B₁eᴴ‖²/(1 − eB₁eᴴ), where B₁eᴴ = Beᴴ − Be′ᴴ·(e′Beᴴ)/(1 + e′Be′ᴴ).
    fn trace_after(&self, e_old: &[Complex64], e_new: &[Complex64]) -> f64 {
        let bn = mul(&self.b, e_new);
        let bo = mul(&self.b, e_old);
        let d_nn = 1.0 + dot(e_new, &bn).re;
        let tr_b: f64 = (0..self.pc).map(|k| self.b[(k, k)].re).sum();
        let norm2 = |v: &[Complex64]| v.iter().map(|c| c.norm_sqr()).sum::<f64>();
        let tr1 = tr_b - norm2(&bn) / d_nn;
        let c = dot(e_new, &bo); // e′·B·eᴴ
        let b1o: Vec<Complex64> = bo.iter().zip(&bn).map(|(o, nv)| o - nv * (c / d_nn)).collect();
        let d_oo = 1.0 - (dot(e_old, &bo).re - c.norm_sqr() / d_nn);
        if d_oo <= 1e-12 {
            return f64::INFINITY; // removing the pose would make G singular
        }
        tr1 + norm2(&b1o) / d_oo
    }

    /// The closed-form best δ for D along joint j of pose i: the ratio is
    /// const + 2·Re(e^{iδ}K), maximal at δ = −arg K.
    fn d_optimal_delta(&self, i: usize, j: usize) -> f64 {
        let e = &self.e[i];
        let n = self.arm.n();
        let mut a = e.clone();
        let mut bvec = vec![Complex64::new(0.0, 0.0); self.pc];
        for k in j..n {
            bvec[k] = e[k];
            a[k] = Complex64::new(0.0, 0.0);
        }
        let ba = mul(&self.b, &a);
        let be = mul(&self.b, e);
        let c1 = dot(&bvec, &ba); // b·B·aᴴ (as Σ conj(b)… see dot)
        let d = dot(e, &be).re;
        let beta0 = dot(&a, &be);
        let beta1 = dot(&bvec, &be);
        // With w = e^{iδ}: e'Be'ᴴ = const + 2Re(w·c1) and e'Beᴴ = β₀ + w·β₁, so the
        // ratio is const + 2Re(w·K).
        let k = c1 * (1.0 - d) + beta1 * beta0.conj();
        -k.arg()
    }

    /// Applies the move: Sherman–Morrison for adding e'ᴴe' and removing eᴴe, O(p²).
    fn apply(&mut self, i: usize, j: usize, delta: f64, new_q: f64) {
        let e_new = self.moved_row(i, j, delta);
        let e_old = std::mem::replace(&mut self.e[i], e_new.clone());
        self.q[i][j] = new_q;
        for a in 0..self.pc {
            for c in 0..self.pc {
                self.g[(a, c)] += e_new[a].conj() * e_new[c] - e_old[a].conj() * e_old[c];
            }
        }
        sherman_morrison(&mut self.b, &e_new, 1.0);
        sherman_morrison(&mut self.b, &e_old, -1.0);
    }

    /// One line search on joint j of pose i; returns the improvement made.
    fn line_search(&mut self, i: usize, j: usize, rng: &mut ChaCha8Rng) -> f64 {
        let lim = self.arm.limits()[j];
        let cur = self.q[i][j];
        let mut cands: Vec<f64> = Vec::with_capacity(40);
        let grid = 24;
        for t in 0..grid {
            let v = if lim.is_full() {
                -PI + 2.0 * PI * (t as f64 + rng.random::<f64>()) / grid as f64
            } else {
                lim.min + lim.width() * t as f64 / (grid - 1) as f64
            };
            cands.push(v);
        }
        if self.criterion == Criterion::D {
            let star = cur + self.d_optimal_delta(i, j);
            cands.push(if lim.is_full() {
                wrap_pi(star)
            } else {
                star.clamp(lim.min, lim.max)
            });
        }
        for h in [1e-2, 1e-3] {
            cands.push(if lim.is_full() {
                wrap_pi(cur + h)
            } else {
                (cur + h).min(lim.max)
            });
            cands.push(if lim.is_full() {
                wrap_pi(cur - h)
            } else {
                (cur - h).max(lim.min)
            });
        }
        let base_val = self.value();
        let score = |x: &Self, v: f64| -> Option<f64> {
            let mut qq = x.q[i].clone();
            qq[j] = v;
            if !x.feasible(&qq) {
                return None;
            }
            let e_new = x.moved_row(i, j, v - cur);
            Some(match x.criterion {
                Criterion::D => {
                    let r = x.det_ratio(&x.e[i], &e_new);
                    if r > 0.0 {
                        base_val + r.ln()
                    } else {
                        f64::NEG_INFINITY
                    }
                }
                Criterion::A => -x.trace_after(&x.e[i], &e_new),
                _ => {
                    let mut g = x.g.clone();
                    let e_old = &x.e[i];
                    for a in 0..x.pc {
                        for c in 0..x.pc {
                            g[(a, c)] += e_new[a].conj() * e_new[c] - e_old[a].conj() * e_old[c];
                        }
                    }
                    x.value_of(&g)
                }
            })
        };
        let mut best = (base_val, cur);
        for &v in &cands {
            if let Some(s) = score(self, v) {
                if s > best.0 + 1e-14 * best.0.abs().max(1.0) {
                    best = (s, v);
                }
            }
        }
        // Golden-section refinement around the best point for the non-closed-form criteria.
        if self.criterion != Criterion::D && best.1 != cur {
            let span = if lim.is_full() { 2.0 * PI } else { lim.width() } / grid as f64;
            let (mut lo, mut hi) = (best.1 - span, best.1 + span);
            if !lim.is_full() {
                lo = lo.max(lim.min);
                hi = hi.min(lim.max);
            }
            let gr = 0.5 * (5f64.sqrt() - 1.0);
            for _ in 0..16 {
                let x1 = hi - gr * (hi - lo);
                let x2 = lo + gr * (hi - lo);
                let f1 = score(self, if lim.is_full() { wrap_pi(x1) } else { x1 }).unwrap_or(f64::NEG_INFINITY);
                let f2 = score(self, if lim.is_full() { wrap_pi(x2) } else { x2 }).unwrap_or(f64::NEG_INFINITY);
                if f1 > f2 {
                    hi = x2;
                } else {
                    lo = x1;
                }
                let mid = 0.5 * (lo + hi);
                let mid = if lim.is_full() { wrap_pi(mid) } else { mid };
                if let Some(s) = score(self, mid) {
                    if s > best.0 {
                        best = (s, mid);
                    }
                }
            }
        }
        if best.1 != cur {
            self.apply(i, j, best.1 - cur, best.1);
            best.0 - base_val
        } else {
            0.0
        }
    }
}

#[inline]
fn mul(b: &DMatrix<Complex64>, e: &[Complex64]) -> Vec<Complex64> {
    // B·eᴴ as a column: (B·eᴴ)_j = Σ_k B_jk·conj(e_k).
    let p = e.len();
    (0..p).map(|j| (0..p).map(|k| b[(j, k)] * e[k].conj()).sum()).collect()
}

#[inline]
fn dot(e: &[Complex64], v: &[Complex64]) -> Complex64 {
    // e·v = Σ_j e_j·v_j, so dot(e, mul(B, f)) = e·B·fᴴ.
    e.iter().zip(v).map(|(a, b)| a * b).sum()
}

/// B ← (G ± eᴴe)⁻¹ from B = G⁻¹ by Sherman–Morrison: B ∓ (B eᴴ)(e B)/(1 ± e B eᴴ).
fn sherman_morrison(b: &mut DMatrix<Complex64>, e: &[Complex64], sign: f64) {
    let be = mul(b, e); // B eᴴ (column)
    let denom = 1.0 + sign * dot(e, &be).re;
    let p = e.len();
    // e B (row) = (B eᴴ)ᴴ since B is Hermitian.
    for j in 0..p {
        for k in 0..p {
            let v = be[j] * be[k].conj() * (sign / denom);
            b[(j, k)] -= v;
        }
    }
}

fn candidates_for_g(arm: &Arm, seed: u64) -> Vec<Vec<Complex64>> {
    let feas = Feasible::new(arm);
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x9e37);
    let pc = arm.complex_params();
    (0..400)
        .filter_map(|_| feas.sample(&mut rng, 10_000))
        .map(|q| {
            let mut r = vec![Complex64::new(0.0, 0.0); pc];
            design_row(arm, &q, &mut r);
            r
        })
        .collect()
}

/// Numerical exact design by coordinate exchange from `opts.starts` random feasible
/// starts (each on its own random stream, so the result does not depend on threads).
pub fn optimize(arm: &Arm, m: usize, opts: &DesignOptions) -> Result<Plan> {
    optimize_inner(arm, m, opts, &std::sync::atomic::AtomicUsize::new(0))
}

fn optimize_inner(arm: &Arm, m: usize, opts: &DesignOptions, work: &std::sync::atomic::AtomicUsize) -> Result<Plan> {
    if opts.criterion == Criterion::Test {
        return Err(
            OptionsError::Conflict("the test-pose criterion needs test poses: use optimize_for_test_poses").into(),
        );
    }
    let candidates = if opts.criterion == Criterion::G {
        candidates_for_g(arm, opts.seed)
    } else {
        Vec::new()
    };
    optimize_counted(arm, m, opts, candidates, work)
}

/// Numerical exact design for the test-pose criterion (docs/theory.md §5): minimises the
/// largest predicted end-effector variance over the test poses `test`, under the
/// full-rank constraint (a singular G scores −∞, so every accepted plan identifies
/// all parameters).
pub fn optimize_for_test_poses(arm: &Arm, m: usize, opts: &DesignOptions, test: &Plan) -> Result<Plan> {
    test.check(arm)?;
    let pc = arm.complex_params();
    let rows = test
        .poses()
        .map(|q| {
            let mut r = vec![Complex64::new(0.0, 0.0); pc];
            design_row(arm, q, &mut r);
            r
        })
        .collect();
    let o = DesignOptions {
        criterion: Criterion::Test,
        ..*opts
    };
    optimize_with(arm, m, &o, rows)
}

fn optimize_with(arm: &Arm, m: usize, opts: &DesignOptions, candidates: Vec<Vec<Complex64>>) -> Result<Plan> {
    optimize_counted(arm, m, opts, candidates, &std::sync::atomic::AtomicUsize::new(0))
}

/// [`optimize_with`], adding the number of line searches done to `work` (a sum over the
/// starts, so the same whatever the thread count).
fn optimize_counted(
    arm: &Arm,
    m: usize,
    opts: &DesignOptions,
    candidates: Vec<Vec<Complex64>>,
    work: &std::sync::atomic::AtomicUsize,
) -> Result<Plan> {
    opts.validate()?;
    let n = arm.n();
    let feas = Feasible::new(arm);
    let first = usize::from(!arm.base_offset());
    let results: Vec<Option<(f64, Vec<Vec<f64>>)>> = (0..opts.starts)
        .into_par_iter()
        .map(|s| {
            let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
            rng.set_stream(1000 + s as u64);
            let q: Option<Vec<Vec<f64>>> = (0..m).map(|_| feas.sample(&mut rng, 100_000)).collect();
            let mut x = Exchange::new(arm, opts.criterion, &candidates, q?);
            let mut prev = x.value();
            for _sweep in 0..opts.max_sweeps {
                for i in 0..m {
                    for j in first..n {
                        x.line_search(i, j, &mut rng);
                    }
                }
                x.refresh();
                work.fetch_add(m * (n - first), AtomicOrdering::Relaxed);
                let v = x.value();
                if (v - prev).abs() <= opts.tolerance * prev.abs().max(1.0) {
                    prev = v;
                    break;
                }
                prev = v;
            }
            let mut rows = x.q;
            for q in rows.iter_mut() {
                for (j, a) in q.iter_mut().enumerate() {
                    if arm.limits()[j].is_full() {
                        *a = wrap_pi(*a);
                    }
                }
            }
            if !arm.base_offset() {
                spread_first_joint(arm, &mut rows).ok()?;
            }
            // All poses at once, the limits and the region kept exactly; the better
            // of the exchange's plan and the refined one is kept.
            if opts.refine {
                if let Some(r) = crate::refine::refine(arm, &rows, opts.criterion) {
                    prev = Exchange::new(arm, opts.criterion, &candidates, r.clone()).value();
                    rows = r;
                }
            }
            Some((prev, rows))
        })
        .collect();
    let best = best_start(results).ok_or(Error::Infeasible(Infeasibility::NoFeasiblePose))?;
    Ok(Plan::from_rows(n, &best.1)?)
}

/// Chooses q_1 for every pose (it does not change G without a base offset): poses that
/// repeat the same relative configuration get rotations spread over the admissible
/// range, so that the measuring device sees distinct positions.
fn spread_first_joint(arm: &Arm, rows: &mut [Vec<f64>]) -> Result<()> {
    let feas = Feasible::new(arm);
    let key = |q: &[f64]| -> Vec<i64> { q[1..].iter().map(|a| (a * 1e6).round() as i64).collect() };
    let mut groups: std::collections::BTreeMap<Vec<i64>, Vec<usize>> = std::collections::BTreeMap::new();
    for (i, q) in rows.iter().enumerate() {
        groups.entry(key(q)).or_default().push(i);
    }
    let lim = arm.limits()[0];
    for members in groups.values() {
        let k = members.len();
        for (r, &i) in members.iter().enumerate() {
            let t = (r as f64 + 0.5) / k as f64;
            let q = &mut rows[i];
            q[0] = match arm.region() {
                Some(_) => feas
                    .choose_q1(q, t)
                    .ok_or(Error::Infeasible(Infeasibility::NoFeasiblePose))?,
                None if lim.is_full() => wrap_pi(2.0 * PI * (t - 0.5) * (1.0 - 1.0 / k as f64)),
                None => lim.min + t * lim.width(),
            };
        }
    }
    Ok(())
}

/// True when the pose is feasible for the certificate: within the limits and the
/// region, q_1 free to turn into the region when there is no base offset.
fn pose_feasible(arm: &Arm, feas: &Feasible, q: &[f64]) -> bool {
    if arm.base_offset() {
        feas.contains(q)
    } else {
        feas.relative_feasible(q)
    }
}

/// The joints that change d(x, ξ) = e_x H e_xᴴ: 2..n without a base offset (q_1 only
/// rotates every column by the same phase), 1..n with one.
fn relevant_joints(arm: &Arm) -> Vec<usize> {
    let first = usize::from(!arm.base_offset());
    (first..arm.n()).collect()
}

/// The work a certificate may do, in units of p_c² complex multiply-adds (one row of
/// the multiplicative algorithm, or one branch-and-bound cell per variable joint).
///
/// The default floor certifies a 4-link arm completely (about 0.2 s on a 2-core
/// machine); for larger arms the budget is 20 times the design's own work, so that the
/// certificate costs at most about 20× the design and reports the bound reached.
pub const CERTIFICATE_FLOOR_WORK: f64 = 2.0e9;

/// How a certificate is computed: its seed, its work budget, and its interruption.
#[derive(Clone, Copy)]
pub struct CertifyOptions<'a> {
    /// Seed of the random candidate poses.
    pub seed: u64,
    /// Work budget, in the units of [`CERTIFICATE_FLOOR_WORK`].
    pub work: f64,
    /// Polled during the computation; when set, [`certify_with`] returns
    /// [`Error::Cancelled`].
    pub cancel: Option<&'a AtomicBool>,
    /// Called with the fraction of the budget used so far (0..=1).
    pub progress: Option<&'a (dyn Fn(f64) + Sync)>,
}

impl CertifyOptions<'_> {
    /// The default budget for `seed`, not interruptible.
    pub fn new(seed: u64) -> CertifyOptions<'static> {
        CertifyOptions {
            seed,
            work: CERTIFICATE_FLOOR_WORK,
            cancel: None,
            progress: None,
        }
    }

    fn cancelled(&self) -> bool {
        self.cancel.is_some_and(|c| c.load(AtomicOrdering::Relaxed))
    }
}

/// Tracks the work a certificate has done against its budget.
struct Meter<'a> {
    opts: &'a CertifyOptions<'a>,
    used: f64,
    /// True once the budget cut a phase short.
    truncated: bool,
}

impl Meter<'_> {
    fn add(&mut self, units: f64) -> Result<()> {
        self.used += units;
        if let Some(p) = self.opts.progress {
            p((self.used / self.opts.work).min(1.0));
        }
        if self.opts.cancelled() {
            return Err(Error::Cancelled);
        }
        Ok(())
    }
    fn left(&self) -> f64 {
        (self.opts.work - self.used).max(0.0)
    }
}

/// The approximate D-optimal design on a candidate set by the multiplicative algorithm
/// w_i ← w_i·d_i/p, for at most `iters` iterations or `work` units, or until
/// max_i d_i ≤ p·(1 + `stop`) (the equivalence theorem's optimality); returns the
/// weights and G(ξ) = Σ w_i e_iᴴe_i. Any weights give a valid certificate; more
/// iterations give a tighter one.
fn multiplicative(
    rows: &[Vec<Complex64>],
    iters: usize,
    work: f64,
    stop: f64,
    meter: &mut Meter,
) -> Result<(Vec<f64>, DMatrix<Complex64>)> {
    let pc = rows[0].len();
    let nrows = rows.len();
    let per_iter = 2.0 * (nrows * pc * pc) as f64;
    let affordable = (work / per_iter).floor().max(1.0) as usize;
    if affordable < iters {
        meter.truncated = true;
    }
    let iters = iters.min(affordable);
    let mut w = vec![1.0 / nrows as f64; nrows];
    let accumulate = |w: &[f64]| {
        let mut g = DMatrix::<Complex64>::zeros(pc, pc);
        for (r, &wi) in rows.iter().zip(w) {
            if wi < 1e-14 {
                continue;
            }
            for j in 0..pc {
                for k in 0..pc {
                    g[(j, k)] += r[j].conj() * r[k] * wi;
                }
            }
        }
        g
    };
    for it in 0..iters {
        let g = accumulate(&w);
        let Some(ch) = g.cholesky() else { break };
        let h = ch.inverse();
        let mut maxd: f64 = 0.0;
        for (r, wi) in rows.iter().zip(w.iter_mut()) {
            let d = quad(&h, r);
            maxd = maxd.max(d);
            *wi *= d / pc as f64;
        }
        let s: f64 = w.iter().sum();
        for wi in w.iter_mut() {
            *wi /= s;
        }
        if it % 16 == 15 || it + 1 == iters {
            meter.add((it % 16 + 1) as f64 * per_iter)?;
        }
        if maxd <= pc as f64 * (1.0 + stop) {
            break;
        }
    }
    let g = accumulate(&w);
    Ok((w, g))
}

/// The candidate poses of the approximate design: the plan's poses, a grid over the
/// relevant joints (at most about 2000 points), and random feasible poses.
fn certificate_candidates(arm: &Arm, plan: &Plan, seed: u64) -> Vec<Vec<f64>> {
    let feas = Feasible::new(arm);
    let dims = relevant_joints(arm);
    let mut poses: Vec<Vec<f64>> = plan.poses().map(|q| q.to_vec()).collect();
    let levels: usize = match dims.len() {
        0 => 1,
        1 => 61,
        2 => 15,
        3 => 7,
        4 => 5,
        5..=6 => 3,
        // 3^d grows past the candidates the multiplicative algorithm can weigh:
        // random poses cover higher dimensions better than a grid of corners.
        _ => 0,
    };
    if levels > 0 {
        let total = levels.pow(dims.len() as u32);
        for idx in 0..total {
            let mut q = vec![0.0; arm.n()];
            let mut rem = idx;
            for &j in &dims {
                let l = arm.limits()[j];
                let i = rem % levels;
                rem /= levels;
                let (lo, hi) = if l.is_full() {
                    (-PI, PI * (1.0 - 2.0 / levels as f64))
                } else {
                    (l.min, l.max)
                };
                q[j] = if levels == 1 {
                    0.0
                } else {
                    lo + (hi - lo) * i as f64 / (levels - 1) as f64
                };
            }
            // Under a region only feasible grid points are candidates: the approximate
            // design must be one the measuring device can see.
            if arm.region().is_none() || pose_feasible(arm, &feas, &q) {
                poses.push(q);
            }
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xce27);
    for _ in 0..1500 {
        if let Some(q) = feas.sample(&mut rng, 1000) {
            poses.push(q);
        }
    }
    poses
}

/// Certifies a plan's D-efficiency against the best plan of the same size under the
/// arm's joint limits, with the default budget ([`certify_with`]).
pub fn certify(arm: &Arm, plan: &Plan, seed: u64) -> Certificate {
    match certify_with(arm, plan, &CertifyOptions::new(seed)) {
        Ok(c) => c,
        // Not interruptible: the only error is cancellation.
        Err(_) => unreachable!("a certificate without a cancel flag cannot be cancelled"),
    }
}

/// Certifies a plan's D-efficiency against the best plan of the same size under the
/// arm's joint limits (module documentation), within the work budget of `opts`. The
/// region is not used in the bound on max d, which makes the bound valid (the joint
/// box contains the feasible set) but conservative when the region cuts off the
/// optimum. When the budget runs out the bound reached so far is reported (it is
/// valid, only looser) and [`Certificate::complete`] is false.
pub fn certify_with(arm: &Arm, plan: &Plan, opts: &CertifyOptions) -> Result<Certificate> {
    let info = Information::new(arm, plan);
    let pc = arm.complex_params();
    let m = plan.m() as f64;
    let eff = info.d_efficiency();
    if eff >= 1.0 - 1e-12 {
        return Ok(Certificate {
            lower_bound: 1.0,
            max_variance_bound: pc as f64,
            approximate_efficiency: 1.0,
            support: plan.m(),
            cells: 0,
            hadamard: true,
            best_possible: 1.0,
            complete: true,
        });
    }
    let feas = Feasible::new(arm);
    let mut meter = Meter {
        opts,
        used: 0.0,
        truncated: false,
    };
    let dims = relevant_joints(arm);
    let d = dims.len().max(1) as f64;
    let mut poses = certificate_candidates(arm, plan, opts.seed);
    let to_row = |q: &[f64]| {
        let mut r = vec![Complex64::new(0.0, 0.0); pc];
        design_row(arm, q, &mut r);
        r
    };
    let mut rows: Vec<Vec<Complex64>> = poses.iter().map(|q| to_row(q)).collect();
    // 60% of the budget for the approximate design (four rounds), the rest for the bound.
    let round_work = 0.15 * opts.work;
    // The weights need converge only about as far as the bound on max d is resolved:
    // 1e-7 without a region; 3e-4 under one, where the bound is resolved to 1e-2·p
    // (the box bound, at 1e-5·p, then still certifies a 4-link arm at ±60° to 0.997).
    let stop = if arm.region().is_some() { 3e-4 } else { 1e-7 };
    let (mut w, mut g) = multiplicative(&rows, 3000, round_work, stop, &mut meter)?;
    // Refine: move the heaviest support points by local ascent of d(x, ξ) and re-weight.
    for _round in 0..3 {
        let Some(h) = g.clone().cholesky().map(|c| c.inverse()) else {
            break;
        };
        let var = TrigForm::new(&h, arm.n(), arm.base_offset(), dims.clone());
        let mut order: Vec<usize> = (0..rows.len()).collect();
        order.sort_by(|&a, &b| w[b].total_cmp(&w[a]));
        let mut extra = Vec::new();
        for &i in order.iter().take(24) {
            let mut x: Vec<f64> = dims.iter().map(|&j| poses[i][j]).collect();
            let mut step = 0.05;
            let mut evals = 0usize;
            for _ in 0..200 {
                let (v, gr) = var.value_grad(&x);
                let mut y = x.clone();
                for (a, &j) in dims.iter().enumerate() {
                    let l = arm.limits()[j];
                    y[a] += step * gr[a].signum() * gr[a].abs().min(1.0);
                    if !l.is_full() {
                        y[a] = y[a].clamp(l.min, l.max);
                    }
                }
                evals += 2;
                let mut qy = poses[i].clone();
                for (a, &j) in dims.iter().enumerate() {
                    qy[j] = y[a];
                }
                if var.value_grad(&y).0 > v && (arm.region().is_none() || pose_feasible(arm, &feas, &qy)) {
                    x = y;
                } else {
                    step *= 0.5;
                    if step < 1e-9 {
                        break;
                    }
                }
            }
            meter.add(evals as f64 * (pc * pc) as f64 * d)?;
            let mut q = poses[i].clone();
            for (a, &j) in dims.iter().enumerate() {
                q[j] = x[a];
            }
            extra.push(q);
        }
        for q in extra {
            rows.push(to_row(&q));
            poses.push(q);
        }
        let budget = round_work.min(meter.left() - 0.4 * opts.work).max(0.0);
        if budget <= 0.0 {
            meter.truncated = true;
            break;
        }
        let r = multiplicative(&rows, 3000, budget, stop, &mut meter)?;
        w = r.0;
        g = r.1;
    }
    let Some(h) = g.clone().cholesky().map(|c| c.inverse()) else {
        return Ok(Certificate {
            lower_bound: eff,
            max_variance_bound: f64::INFINITY,
            approximate_efficiency: 0.0,
            support: 0,
            cells: 0,
            hadamard: true,
            best_possible: 1.0,
            complete: false,
        });
    };
    // Under a region the branch and bound also splits joint 1 (which does not change
    // d without a base offset, but moves the end-effector), so that feasibility is
    // tested on the actual tip.
    let box_dims = dims.clone();
    let dims: Vec<usize> = if arm.region().is_some() {
        (0..arm.n()).collect()
    } else {
        dims
    };
    let d = dims.len().max(1) as f64;
    let form = TrigForm::new(&h, arm.n(), arm.base_offset(), dims.clone());
    let box_ranges = trig_bound::ranges(arm.limits(), &dims);
    let per_cell = (pc * pc) as f64 * d;
    let max_cells = ((meter.left() / per_cell) as usize).clamp(1000, 4_000_000);
    let used_before = meter.used;
    let progress = |cells: usize| {
        if let Some(p) = opts.progress {
            p(((used_before + cells as f64 * per_cell) / opts.work).min(1.0));
        }
    };
    let budget = Budget {
        max_cells,
        cancel: opts.cancel,
        progress: Some(&progress),
    };
    // Under a region the bound is over the feasible set: cells whose end-effector
    // enclosure misses the region are dropped (reach::cell_meets_region).
    let nominal = crate::reach::LinkVectors::new(arm, None);
    let full_pose = |x: &[f64]| {
        let mut q = vec![0.0; arm.n()];
        for (a, &j) in dims.iter().enumerate() {
            q[j] = x[a];
        }
        q
    };
    let may_contain = |c: &[f64], h: &[f64]| {
        arm.region()
            .is_none_or(|r| crate::reach::cell_meets_region(&nominal, r, Some(arm.limits()[0]), &dims, c, h))
    };
    let contains = |x: &[f64]| feas.contains(&full_pose(x));
    let eval = |x: &[f64]| {
        arm.region()
            .map_or_else(Vec::new, |r| crate::reach::region_constraints(&nominal, r, &dims, x))
    };
    let filter = trig_bound::CellFilter {
        may_contain: &may_contain,
        contains: &contains,
        constraints: Some(trig_bound::Constraints {
            eval: &eval,
            hess: crate::reach::region_constraint_hessian(&nominal, &dims),
        }),
    };
    let filter = arm.region().is_some().then_some(&filter);
    // Under a region d(x, ξ_a) stays within a fraction of a percent of p over much of
    // the feasible set, which cells must then cover: a tolerance of 1e-2·p (at most 1%
    // of the bound) keeps the certificate well under a second.
    let tol = if filter.is_some() { 1e-2 } else { 1e-5 } * pc as f64;
    // The candidates are feasible poses: d at them is attained, which starts the
    // search's best value where a small feasible set has few feasible cell centres.
    let attained = rows.iter().map(|r| quad(&h, r)).fold(f64::NEG_INFINITY, f64::max);
    // Under a region, the bound over the whole joint box is valid too (it contains the
    // feasible set) and, resolved to 1e-5·p, is sometimes the tighter of the two: the
    // smaller is kept.
    let over_box = match filter {
        Some(_) => {
            let box_form = TrigForm::new(&h, arm.n(), arm.base_offset(), box_dims.clone());
            let box_budget = Budget {
                max_cells: max_cells.min(400_000),
                ..budget
            };
            let r = trig_bound::ranges(arm.limits(), &box_dims);
            let b = trig_bound::max_bound_capped(
                &box_form,
                &r,
                1e-5 * pc as f64,
                f64::INFINITY,
                &box_budget,
                None,
                attained,
            );
            if b.cancelled {
                return Err(Error::Cancelled);
            }
            Some(b)
        }
        None => None,
    };
    let bound = trig_bound::max_bound_capped(&form, &box_ranges, tol, f64::INFINITY, &budget, filter, attained);
    if bound.cancelled {
        return Err(Error::Cancelled);
    }
    let (vbar, cells, converged) = match over_box {
        Some(b) => (
            b.upper.min(bound.upper),
            b.cells + bound.cells,
            (b.converged && b.upper <= bound.upper) || bound.converged,
        ),
        None => (bound.upper, bound.cells, bound.converged),
    };
    let log_det_a = log_det(&g);
    let pcf = pc as f64;
    let log_bound = (info.log_det_g() - pcf * m.ln()) / pcf - log_det_a / pcf - (vbar / pcf).ln();
    let lb = log_bound.exp().min(1.0);
    Ok(Certificate {
        best_possible: ((log_det_a / pcf).exp() * vbar / pcf).min(1.0),
        lower_bound: lb.max(eff),
        max_variance_bound: vbar,
        approximate_efficiency: (pcf / vbar).min(1.0),
        support: w.iter().filter(|&&x| x > 1e-3).count(),
        cells,
        hadamard: lb <= eff,
        complete: converged && !meter.truncated,
    })
}

/// The smallest m whose optimal plan reaches the target standard deviations at
/// measurement sigma σ: σ(Δl_k) ≤ `dl_std` and σ(Δθ_k) ≤ `dtheta_std` (rad) for all k.
/// Under an optimal plan (25) gives m = ⌈(σ/X)²⌉ and ⌈(σ/(Y·l_min))²⌉; when limits
/// prevent efficiency 1 the designed plan is evaluated and m is increased until the
/// prediction meets the targets.
pub fn poses_for_target(
    arm: &Arm,
    sigma: f64,
    dl_std: Option<f64>,
    dtheta_std: Option<f64>,
    opts: &DesignOptions,
) -> Result<(usize, DesignedPlan)> {
    poses_for_target_with(arm, sigma, dl_std, dtheta_std, opts, &DesignHooks::default())
}

/// [`poses_for_target`] with the cancel flag and progress of [`design_with`] for each
/// design it tries.
pub fn poses_for_target_with(
    arm: &Arm,
    sigma: f64,
    dl_std: Option<f64>,
    dtheta_std: Option<f64>,
    opts: &DesignOptions,
    hooks: &DesignHooks,
) -> Result<(usize, DesignedPlan)> {
    let lmin = arm.lengths().iter().copied().fold(f64::INFINITY, f64::min);
    let need = |ratio: f64| -> usize {
        let x = ratio * ratio;
        (x * (1.0 - 1e-12)).ceil() as usize
    };
    let mut m = arm.complex_params();
    for (t, name) in [(dl_std, "target_dl_std"), (dtheta_std, "target_dtheta_std")] {
        if let Some(t) = t {
            if !(t.is_finite() && t > 0.0) {
                return Err(OptionsError::OutOfRange {
                    name,
                    value: t,
                    requirement: "a finite positive number",
                }
                .into());
            }
        }
    }
    if let Some(x) = dl_std {
        m = m.max(need(sigma / x));
    }
    if let Some(y) = dtheta_std {
        m = m.max(need(sigma / (y * lmin)));
    }
    for _ in 0..20 {
        let d = design_with(arm, m, opts, hooks)?;
        let info = Information::new(arm, &d.plan);
        let cov = info.covariance(sigma).map_err(Error::NotIdentifiable)?;
        let worst_l = cov.dl_std().iter().copied().fold(0.0, f64::max);
        let worst_t = cov.dtheta_std().iter().copied().fold(0.0, f64::max);
        let mut ratio: f64 = 1.0;
        if let Some(x) = dl_std {
            ratio = ratio.max(worst_l / x);
        }
        if let Some(y) = dtheta_std {
            ratio = ratio.max(worst_t / y);
        }
        if ratio <= 1.0 + 1e-9 {
            return Ok((m, d));
        }
        m = ((m as f64) * ratio * ratio).ceil() as usize + 1;
    }
    Err(Error::Infeasible(Infeasibility::NoFeasiblePose))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4-link arm and m random poses.
    fn random_poses(seed: u64, m: usize) -> (Arm, Vec<Vec<f64>>, ChaCha8Rng) {
        let arm = Arm::with_lengths(&[3.0, 2.0, 1.5, 1.0]).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let q: Vec<Vec<f64>> = (0..m)
            .map(|_| (0..4).map(|_| rng.random_range(-PI..PI)).collect())
            .collect();
        (arm, q, rng)
    }

    fn max_abs_diff(a: &DMatrix<Complex64>, b: &DMatrix<Complex64>) -> f64 {
        (a - b).iter().map(|c| c.norm()).fold(0.0, f64::max)
    }

    /// The rank-1 Sherman–Morrison step, both signs, against the inverse from scratch.
    #[test]
    fn sherman_morrison_matches_the_inverse_of_the_updated_matrix() {
        let (arm, q, mut rng) = random_poses(11, 7);
        let x = Exchange::new(&arm, Criterion::A, &[], q);
        for sign in [1.0, -1.0] {
            for _ in 0..5 {
                // A row small enough that G − eᴴe stays positive definite.
                let e: Vec<Complex64> = (0..4)
                    .map(|_| Complex64::new(rng.random_range(-0.3..0.3), rng.random_range(-0.3..0.3)))
                    .collect();
                let mut g = x.g.clone();
                for a in 0..4 {
                    for c in 0..4 {
                        g[(a, c)] += e[a].conj() * e[c] * sign;
                    }
                }
                let mut b = x.b.clone();
                sherman_morrison(&mut b, &e, sign);
                let exact = g.clone().try_inverse().unwrap();
                let scale = exact.iter().map(|c| c.norm()).fold(0.0, f64::max);
                assert!(max_abs_diff(&b, &exact) < 1e-10 * scale, "sign {sign}");
            }
        }
    }

    /// A sequence of applied moves keeps G and B = G⁻¹ equal to their recomputation.
    #[test]
    fn applied_moves_keep_g_and_its_inverse_exact() {
        let (arm, q, mut rng) = random_poses(12, 9);
        let mut x = Exchange::new(&arm, Criterion::A, &[], q);
        for _ in 0..40 {
            let i = rng.random_range(0..9);
            let j = rng.random_range(0..4);
            let delta = rng.random_range(-1.0..1.0);
            let new_q = x.q[i][j] + delta;
            x.apply(i, j, delta, new_q);
        }
        let plan = Plan::from_rows(4, &x.q).unwrap();
        let g = Information::new(&arm, &plan).complex_matrix().clone();
        let scale_g = g.iter().map(|c| c.norm()).fold(0.0, f64::max);
        assert!(max_abs_diff(&x.g, &g) < 1e-10 * scale_g);
        let exact = g.try_inverse().unwrap();
        let scale_b = exact.iter().map(|c| c.norm()).fold(0.0, f64::max);
        assert!(max_abs_diff(&x.b, &exact) < 1e-8 * scale_b);
    }

    /// The O(p²) rank-2 formulas against recomputation from scratch.
    #[test]
    fn rank_two_updates_match_recomputation() {
        let arm = Arm::with_lengths(&[3.0, 2.0, 1.5, 1.0]).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let q: Vec<Vec<f64>> = (0..9)
            .map(|_| (0..4).map(|_| rng.random_range(-PI..PI)).collect())
            .collect();
        let x = Exchange::new(&arm, Criterion::A, &[], q);
        for i in 0..9 {
            for j in 1..4 {
                let delta = rng.random_range(-2.0..2.0);
                let e_new = x.moved_row(i, j, delta);
                let mut g = x.g.clone();
                for a in 0..4 {
                    for c in 0..4 {
                        g[(a, c)] += e_new[a].conj() * e_new[c] - x.e[i][a].conj() * x.e[i][c];
                    }
                }
                let tr = a_value(&g);
                let fast = x.trace_after(&x.e[i], &e_new);
                assert!((fast - tr).abs() < 1e-9 * tr, "trace {fast} vs {tr}");
                let ratio = (log_det(&g) - log_det(&x.g)).exp();
                let fast = x.det_ratio(&x.e[i], &e_new);
                assert!((fast - ratio).abs() < 1e-9 * ratio, "det ratio {fast} vs {ratio}");
            }
        }
    }
}
