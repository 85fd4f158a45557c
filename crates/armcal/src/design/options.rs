//! The vocabulary of plan design: the methods, the options (checked by `validate`),
//! the certificate and the designed plan, and the limits on efficiency an arm's joint
//! ranges impose.

use std::f64::consts::PI;
use std::fmt;
use std::sync::atomic::AtomicBool;

use crate::error::infeasibility::Infeasibility;
use crate::error::{OptionsError, Result};
use crate::information::criterion::Criterion;
use crate::model::plan::Plan;
use crate::model::planar::arm::PlanarArm;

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
pub fn efficiency_limitations(arm: &PlanarArm) -> Vec<Limitation> {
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
        OptionsError::at_least_one("starts", self.starts)?;
        OptionsError::at_least_one("max_sweeps", self.max_sweeps)?;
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

/// A store of approximate designs (their weights), by a key that the caller derives
/// from everything the design depends on: the candidates' factors, bit for bit, and
/// the algorithm's options. A store may forget anything; `load` returns exactly the
/// weights `save` was given, or nothing.
pub trait ReferenceStore: Sync {
    /// The weights saved under `key`, if any.
    fn load(&self, key: u128) -> Option<Vec<f64>>;
    /// Keeps `weights` under `key` (failures are ignored: the store is a cache).
    fn save(&self, key: u128, weights: &[f64]);
}

/// Interruption, progress and the reference store of a long design.
#[derive(Clone, Copy, Default)]
pub struct DesignHooks<'a> {
    /// Polled by the design's loops; when set, the design returns [`Error::Cancelled`](crate::error::Error::Cancelled).
    pub cancel: Option<&'a AtomicBool>,
    /// Called with the fraction of the work done (0..=1, never decreasing): a planar
    /// arm's certificate; a generic model's exchange, refinement and reference design
    /// (`commands::plan`).
    pub progress: Option<&'a (dyn Fn(f64) + Sync)>,
    /// Where the D-efficiency's reference design over a box's random pool is kept
    /// between calls (`commands::efficiency`); `None`: computed every time. The results
    /// are the same either way.
    pub store: Option<&'a dyn ReferenceStore>,
}

/// A progress callback of a long design, called with the fraction of its work done
/// (0..=1, never decreasing; possibly from worker threads): `None` reports nothing.
/// Two hooks are equal when they are the same callback.
#[derive(Clone, Copy, Default)]
pub struct ProgressHook<'a>(pub Option<&'a (dyn Fn(f64) + Sync)>);

impl ProgressHook<'_> {
    /// Reports `fraction` (clamped to 0..=1).
    pub fn report(&self, fraction: f64) {
        if let Some(p) = self.0 {
            p(fraction.clamp(0.0, 1.0));
        }
    }
}

impl fmt::Debug for ProgressHook<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(if self.0.is_some() {
            "ProgressHook(Some(..))"
        } else {
            "ProgressHook(None)"
        })
    }
}

impl PartialEq for ProgressHook<'_> {
    fn eq(&self, other: &Self) -> bool {
        match (self.0, other.0) {
            (Some(a), Some(b)) => std::ptr::addr_eq(a, b),
            (None, None) => true,
            _ => false,
        }
    }
}

/// A cancel flag that a long design polls (Ctrl-C sets it): `None` never cancels.
/// Two flags are equal when they are the same flag.
#[derive(Debug, Clone, Copy, Default)]
pub struct CancelFlag<'a>(pub Option<&'a AtomicBool>);

impl CancelFlag<'_> {
    /// True once the flag is set.
    pub fn is_set(&self) -> bool {
        self.0.is_some_and(|c| c.load(std::sync::atomic::Ordering::Relaxed))
    }
}

impl PartialEq for CancelFlag<'_> {
    fn eq(&self, other: &Self) -> bool {
        match (self.0, other.0) {
            (Some(a), Some(b)) => std::ptr::eq(a, b),
            (None, None) => true,
            _ => false,
        }
    }
}
