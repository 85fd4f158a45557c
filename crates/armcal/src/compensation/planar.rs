//! The planar arm's compensation: joint commands for which the real (identified) arm
//! reaches given targets — inverse kinematics on the calibrated model, complete within
//! the joint limits.
//!
//! For a target t and the identified errors, find q within the joint limits with
//! u(q) = t on the calibrated model u(q) = b + Σ z_k e^{iθ_k} ([`crate::model::planar::reach`]). With
//! n > 2 joints the solutions form a manifold; among the solutions found the one
//! closest to a reference q_ref (the target's seed, or the middle of the joint ranges)
//! is taken.
//!
//! 1. **Proven reasons first.** |t − b| beyond the outer radius or inside the inner
//!    radius of the reachable annulus ([`crate::model::planar::reach::radii`], proven bounds) cannot be
//!    reached by any posture.
//! 2. **Local solves** from q_ref and seeded starts: projected Levenberg–Marquardt on
//!    ‖t − u(q)‖ with the joints at a limit that the step pushes outwards held fixed.
//! 3. **A complete search** when no local solve succeeds: branch and bound over the
//!    joint box, each cell excluded when its centre's image lies farther from t than
//!    the enclosure radius of [`crate::model::planar::reach::LinkVectors::enclosure_radius`], a local
//!    solve from every cell kept. When every cell is excluded, no posture within the
//!    limits reaches t: that is a proof, not a failed search.
//! 4. **The preferred posture**: from each solution, steps along the null space of the
//!    Jacobian towards q_ref, each followed by a local solve back onto u(q) = t.

use nalgebra::{Matrix2, Vector2};
use num_complex::Complex64;
use rand::SeedableRng;

use crate::error::OptionsError;
use crate::information::Covariance;
use crate::model::joint::wrap_pi;
use crate::model::joint::JointRange;
use crate::model::planar::arm::PlanarArm;
use crate::model::planar::geometric_errors::GeometricErrors;
use crate::model::planar::kinematics::identification_jacobian;
use crate::model::planar::reach::{radii_within, LinkVectors, Radii};

/// Why a target cannot be reached. Every reason but [`Unreachable::NotFound`] is proven.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Unreachable {
    /// The target is farther from the base than the calibrated arm reaches.
    BeyondReach {
        /// |t − b|.
        distance: f64,
        /// The outer radius of the reachable annulus.
        reach: f64,
    },
    /// The target is closer to the base than any posture within the limits comes.
    InsideHole {
        /// |t − b|.
        distance: f64,
        /// The inner radius of the reachable annulus.
        inner: f64,
    },
    /// Every posture within the joint limits misses the target: the branch and bound
    /// excluded every cell of the joint box.
    OutsideLimits {
        /// Cells examined.
        cells: usize,
    },
    /// The search budget ran out before a posture was found or the target was proven
    /// unreachable (raise `max_cells`).
    NotFound {
        /// Cells examined.
        cells: usize,
    },
}

impl std::fmt::Display for Unreachable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let g = |v: f64| {
            format!("{:.6}", v)
                .trim_end_matches('0')
                .trim_end_matches('.')
                .to_string()
        };
        match self {
            Unreachable::BeyondReach { distance, reach } => write!(
                f,
                "{} from the base, beyond the calibrated reach {}",
                g(*distance),
                g(*reach)
            ),
            Unreachable::InsideHole { distance, inner } => write!(
                f,
                "{} from the base, inside the inner radius {} that no posture within the joint limits comes closer than",
                g(*distance),
                g(*inner)
            ),
            Unreachable::OutsideLimits { cells } => write!(
                f,
                "no posture within the joint limits reaches it (proven: all {cells} cells of the joint box excluded)"
            ),
            Unreachable::NotFound { cells } => write!(
                f,
                "no posture found after searching {cells} cells of the joint box, and not proven unreachable; raise the search budget"
            ),
        }
    }
}

/// One compensated target.
#[derive(Debug, Clone, PartialEq)]
pub enum Command {
    /// A joint command that reaches the target on the identified model.
    Reached {
        /// The target (x, y).
        target: [f64; 2],
        /// The joint command (rad).
        q: Vec<f64>,
        /// |u(q) − t| on the identified model (at most the tolerance).
        residual: f64,
        /// Predicted position error at the command from the identification covariance,
        /// √(tr(J·cov·Jᵀ)), when a covariance is known.
        predicted_std: Option<f64>,
    },
    /// The target cannot be reached, with the reason.
    Unreachable {
        /// The target (x, y).
        target: [f64; 2],
        /// Why.
        reason: Unreachable,
    },
}

impl Command {
    /// The target.
    pub fn target(&self) -> [f64; 2] {
        match self {
            Command::Reached { target, .. } | Command::Unreachable { target, .. } => *target,
        }
    }
    /// The joint command, when the target is reached.
    pub fn q(&self) -> Option<&[f64]> {
        match self {
            Command::Reached { q, .. } => Some(q),
            Command::Unreachable { .. } => None,
        }
    }
}

/// Options of the inverse kinematics (argmin-style: defaults, checked by `validate`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CompensationOptions {
    /// Accept a command when |u(q) − t| is at most this (length unit). `None`: 1e-9
    /// times the problem scale Σ|z_k| + |b|, far below any measuring device's noise
    /// and far above the rounding error of the model (about 1e-15 of the scale).
    pub tolerance: Option<f64>,
    /// Iterations of one local solve.
    pub max_iterations: usize,
    /// Seeded starts besides the reference.
    pub extra_starts: usize,
    /// Cells the complete search may examine per target.
    pub max_cells: usize,
}

impl Default for CompensationOptions {
    fn default() -> Self {
        CompensationOptions {
            tolerance: None,
            max_iterations: 100,
            extra_starts: 16,
            max_cells: 200_000,
        }
    }
}

impl CompensationOptions {
    /// Checks the options.
    pub fn validate(&self) -> Result<(), OptionsError> {
        if let Some(t) = self.tolerance {
            if !(t.is_finite() && t > 0.0) {
                return Err(OptionsError::OutOfRange {
                    name: "tolerance",
                    value: t,
                    requirement: "a finite positive length",
                });
            }
        }
        OptionsError::at_least_one("max_iterations", self.max_iterations)?;
        OptionsError::at_least_one("max_cells", self.max_cells)
    }

    /// The tolerance in force for the arm with link vectors `lv`.
    pub fn tolerance_for(&self, lv: &LinkVectors) -> f64 {
        self.tolerance.unwrap_or(1e-9 * lv.scale())
    }
}

/// The reference posture: the middle of each joint's range (0 for an unrestricted joint).
pub fn middle_posture(arm: &PlanarArm) -> Vec<f64> {
    arm.limits()
        .iter()
        .map(|l| if l.is_full() { 0.0 } else { l.middle() })
        .collect()
}

/// The IK problem of one arm: link vectors, limits, tolerance.
struct Solver<'a> {
    lv: LinkVectors,
    limits: &'a [JointRange],
    tol: f64,
    opts: &'a CompensationOptions,
}

impl Solver<'_> {
    fn project(&self, q: &mut [f64]) {
        for (a, l) in q.iter_mut().zip(self.limits) {
            *a = if l.is_full() {
                wrap_pi(*a)
            } else {
                a.clamp(l.min, l.max)
            };
        }
    }

    /// The difference q_ref − q, the short way round for unrestricted joints.
    fn towards(&self, q: &[f64], q_ref: &[f64]) -> Vec<f64> {
        q.iter()
            .zip(q_ref)
            .zip(self.limits)
            .map(|((a, b), l)| if l.is_full() { wrap_pi(b - a) } else { b - a })
            .collect()
    }

    fn distance2(&self, q: &[f64], q_ref: &[f64]) -> f64 {
        self.towards(q, q_ref).iter().map(|d| d * d).sum()
    }

    /// Joints free to move along `dir`: not at a limit that `dir` pushes beyond.
    fn free(&self, q: &[f64], dir: &[f64]) -> Vec<bool> {
        q.iter()
            .zip(dir)
            .zip(self.limits)
            .map(|((&a, &d), l)| l.is_full() || !((a <= l.min && d < 0.0) || (a >= l.max && d > 0.0)))
            .collect()
    }

    /// J_F·J_Fᵀ (2×2) of the free joints, and the real 2×n Jacobian columns.
    fn normal(jac: &[Complex64], free: &[bool]) -> Matrix2<f64> {
        let mut a = Matrix2::zeros();
        for (c, &f) in jac.iter().zip(free) {
            if f {
                a[(0, 0)] += c.re * c.re;
                a[(0, 1)] += c.re * c.im;
                a[(1, 1)] += c.im * c.im;
            }
        }
        a[(1, 0)] = a[(0, 1)];
        a
    }

    /// dq_F = J_Fᵀ (J_F J_Fᵀ + λI)⁻¹ r on the free joints (Cholesky solve).
    fn step(jac: &[Complex64], free: &[bool], r: Complex64, lambda: f64) -> Option<Vec<f64>> {
        let a = Self::normal(jac, free) + Matrix2::identity() * lambda;
        let y = a.cholesky()?.solve(&Vector2::new(r.re, r.im));
        Some(
            jac.iter()
                .zip(free)
                .map(|(c, &f)| if f { c.re * y[0] + c.im * y[1] } else { 0.0 })
                .collect(),
        )
    }

    /// Projected Levenberg–Marquardt from `q0`: a posture within the limits with
    /// |u(q) − t| ≤ tol, or None.
    fn local(&self, t: Complex64, q0: &[f64]) -> Option<Vec<f64>> {
        let n = self.lv.n();
        let mut q = q0.to_vec();
        self.project(&mut q);
        let mut jac = vec![Complex64::new(0.0, 0.0); n];
        let mut u = self.lv.position_jacobian(&q, &mut jac);
        let mut rn = (t - u).norm();
        let mut mu = 1e-6;
        for _ in 0..self.opts.max_iterations {
            // Polish well below the tolerance (Newton converges quadratically), so that
            // the command is as exact as the model's rounding allows.
            if rn <= 1e-6 * self.tol {
                return Some(q);
            }
            let r = t - u;
            let scale = Self::normal(&jac, &vec![true; n]).trace().max(f64::MIN_POSITIVE);
            // The unconstrained step, then again with the joints it pushes past a limit
            // held fixed, until the free set is stable.
            let mut free = vec![true; n];
            let mut dq = Self::step(&jac, &free, r, mu * scale)?;
            for _ in 0..n {
                let f2 = self.free(&q, &dq);
                let f2: Vec<bool> = f2.iter().zip(&free).map(|(a, b)| *a && *b).collect();
                if f2 == free {
                    break;
                }
                free = f2;
                if !free.iter().any(|&f| f) {
                    return None;
                }
                dq = Self::step(&jac, &free, r, mu * scale)?;
            }
            let mut cand: Vec<f64> = q.iter().zip(&dq).map(|(a, d)| a + d).collect();
            self.project(&mut cand);
            let mut jc = vec![Complex64::new(0.0, 0.0); n];
            let uc = self.lv.position_jacobian(&cand, &mut jc);
            let rc = (t - uc).norm();
            if rc < rn {
                q = cand;
                u = uc;
                jac = jc;
                rn = rc;
                mu = (mu * 0.1).max(1e-15);
            } else if rn <= self.tol {
                return Some(q);
            } else {
                mu *= 10.0;
                if mu > 1e8 {
                    return None;
                }
            }
        }
        (rn <= self.tol).then_some(q)
    }

    /// From a solution, steps along the null space of the free joints' Jacobian towards
    /// q_ref, each projected back onto u(q) = t; returns the last solution that came
    /// closer.
    fn prefer(&self, t: Complex64, mut q: Vec<f64>, q_ref: &[f64]) -> Vec<f64> {
        let n = self.lv.n();
        if n <= 2 {
            return q;
        }
        let mut jac = vec![Complex64::new(0.0, 0.0); n];
        let mut dist = self.distance2(&q, q_ref);
        for _ in 0..60 {
            self.lv.position_jacobian(&q, &mut jac);
            let d = self.towards(&q, q_ref);
            let free = self.free(&q, &d);
            // Null-space projection of d on the free joints: d − J_Fᵀ(J_F J_Fᵀ)⁻¹J_F d.
            let jd = jac
                .iter()
                .zip(&d)
                .zip(&free)
                .filter(|(_, &f)| f)
                .fold(Complex64::new(0.0, 0.0), |s, ((c, x), _)| s + c * *x);
            let Some(back) = Self::step(&jac, &free, jd, 1e-14 * Self::normal(&jac, &free).trace()) else {
                return q;
            };
            let nd: Vec<f64> = d
                .iter()
                .zip(&back)
                .zip(&free)
                .map(|((x, b), &f)| if f { x - b } else { 0.0 })
                .collect();
            let norm = nd.iter().map(|x| x * x).sum::<f64>().sqrt();
            if norm < 1e-10 {
                return q;
            }
            let mut alpha = (0.3 / norm).min(1.0);
            let mut moved = false;
            while alpha > 1e-6 {
                let cand: Vec<f64> = q.iter().zip(&nd).map(|(a, x)| a + alpha * x).collect();
                if let Some(c) = self.local(t, &cand) {
                    let dc = self.distance2(&c, q_ref);
                    if dc < dist * (1.0 - 1e-12) {
                        q = c;
                        dist = dc;
                        moved = true;
                        break;
                    }
                }
                alpha *= 0.5;
            }
            if !moved {
                return q;
            }
        }
        q
    }

    /// The complete search (module documentation, step 3): a posture reaching t, or the
    /// proof that none within the limits does.
    fn search(&self, t: Complex64) -> Result<Vec<f64>, Unreachable> {
        let n = self.lv.n();
        let ranges: Vec<(f64, f64)> = self
            .limits
            .iter()
            .map(|l| {
                if l.is_full() {
                    (-std::f64::consts::PI, std::f64::consts::PI)
                } else {
                    (l.min, l.max)
                }
            })
            .collect();
        // Lever arm of each joint: the reach of the links it turns, to split where the
        // enclosure shrinks most.
        let lever: Vec<f64> = (0..n).map(|j| self.lv.z[j..].iter().map(|z| z.norm()).sum()).collect();
        struct Cell {
            gap: f64,
            center: Vec<f64>,
            half: Vec<f64>,
        }
        let mut cells = 0usize;
        let mut stack = Vec::new();
        let center: Vec<f64> = ranges.iter().map(|(a, b)| 0.5 * (a + b)).collect();
        let half: Vec<f64> = ranges.iter().map(|(a, b)| 0.5 * (b - a)).collect();
        let gap = (self.lv.position(&center) - t).norm() - self.lv.enclosure_radius(&half);
        stack.push(Cell { gap, center, half });
        // Depth-first with the more promising child last (popped first): memory stays
        // O(n·depth) and a solution is reached quickly.
        while let Some(c) = stack.pop() {
            cells += 1;
            if cells > self.opts.max_cells {
                return Err(Unreachable::NotFound { cells: cells - 1 });
            }
            if c.gap > self.tol {
                continue;
            }
            if let Some(q) = self.local(t, &c.center) {
                return Ok(q);
            }
            let a = (0..n)
                .max_by(|&x, &y| (c.half[x] * lever[x]).total_cmp(&(c.half[y] * lever[y])))
                .unwrap_or(0);
            let mut kids: Vec<Cell> = [-1.0, 1.0]
                .iter()
                .map(|s| {
                    let mut center = c.center.clone();
                    let mut half = c.half.clone();
                    half[a] *= 0.5;
                    center[a] += s * half[a];
                    let gap = (self.lv.position(&center) - t).norm() - self.lv.enclosure_radius(&half);
                    Cell { gap, center, half }
                })
                .collect();
            kids.sort_by(|x, y| y.gap.total_cmp(&x.gap));
            stack.extend(kids);
        }
        Err(Unreachable::OutsideLimits { cells })
    }
}

/// Solves one target (module documentation).
fn solve_target(s: &Solver, radii: &Radii, t: [f64; 2], q_ref: &[f64], row: usize) -> Result<Vec<f64>, Unreachable> {
    let tc = Complex64::new(t[0], t[1]);
    let distance = (tc - s.lv.base).norm();
    if distance > radii.outer + s.tol {
        return Err(Unreachable::BeyondReach {
            distance,
            reach: radii.outer,
        });
    }
    if distance < radii.inner - s.tol {
        return Err(Unreachable::InsideHole {
            distance,
            inner: radii.inner,
        });
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(row as u64);
    let mut starts = vec![q_ref.to_vec()];
    for _ in 0..s.opts.extra_starts {
        starts.push(
            s.limits
                .iter()
                .map(|l| crate::model::planar::feasible::sample_range(&mut rng, l))
                .collect(),
        );
    }
    let mut found: Vec<Vec<f64>> = starts.iter().filter_map(|q0| s.local(tc, q0)).collect();
    if found.is_empty() {
        found.push(s.search(tc)?);
    }
    // The nearest few raw solutions, each moved towards the reference.
    found.sort_by(|a, b| s.distance2(a, q_ref).total_cmp(&s.distance2(b, q_ref)));
    found.truncate(4);
    let best = found
        .into_iter()
        .map(|q| s.prefer(tc, q, q_ref))
        .min_by(|a, b| s.distance2(a, q_ref).total_cmp(&s.distance2(b, q_ref)));
    best.ok_or(Unreachable::NotFound { cells: 0 })
}

/// Joint commands that put the identified arm on each target. `seeds` (one per target,
/// optional) set the preferred posture; `covariance` (of the identification) gives the
/// predicted accuracy at each command. The options must be valid
/// ([`CompensationOptions::validate`]).
pub fn compensate(
    arm: &PlanarArm,
    errors: &GeometricErrors,
    targets: &[[f64; 2]],
    seeds: Option<&[Vec<f64>]>,
    covariance: Option<&Covariance>,
    opts: &CompensationOptions,
) -> Result<Vec<Command>, crate::error::Error> {
    opts.validate()?;
    errors.check(arm)?;
    let lv = LinkVectors::new(arm, Some(errors));
    let solver = Solver {
        tol: opts.tolerance_for(&lv),
        lv,
        limits: arm.limits(),
        opts,
    };
    // Loose radii suffice: a target between them and the true ones is settled by the
    // complete search.
    let radii = radii_within(arm, Some(errors), 20_000);
    let mid = middle_posture(arm);
    Ok(targets
        .iter()
        .enumerate()
        .map(|(i, &t)| {
            let q_ref = seeds.and_then(|s| s.get(i)).map_or(mid.as_slice(), |v| v.as_slice());
            match solve_target(&solver, &radii, t, q_ref, i) {
                Ok(q) => {
                    let u = solver.lv.position(&q);
                    let predicted_std = covariance.map(|c| {
                        c.endeffector_variance(&identification_jacobian(arm, &q, errors))
                            .max(0.0)
                            .sqrt()
                    });
                    Command::Reached {
                        target: t,
                        residual: (u - Complex64::new(t[0], t[1])).norm(),
                        q,
                        predicted_std,
                    }
                }
                Err(reason) => Command::Unreachable { target: t, reason },
            }
        })
        .collect())
}
