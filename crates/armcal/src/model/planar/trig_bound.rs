//! Rigorous bounds on a trigonometric quadratic form over a joint box, by branch and
//! bound.
//!
//! Every quantity armcal must bound over the joint box has the form
//!
//! ```text
//! f(q) = Re(e_q·H·e_qᴴ),   e_q = (e^{iθ_1(q)}, …, e^{iθ_n(q)}, [1]),   θ_k = Σ_{j≤k} q_j
//! ```
//!
//! for a Hermitian H:
//! - the variance function d(x, ξ) = e_x·G(ξ)⁻¹·e_xᴴ of the equivalence theorem
//!   (H = G(ξ)⁻¹, `docs/theory.md` §4), whose maximum certifies a plan;
//! - the squared distance of the tip from the base, |Σ_k z_k e^{iθ_k}|² (H = z̄zᵀ with the
//!   calibrated link vectors z_k), whose extremes are the radii of the reachable annulus.
//!
//! On a cell with centre c and half-widths h, Taylor's theorem with a bound on the
//! second derivatives gives
//!
//! ```text
//! f(q) ≤ f(c) + Σ_a |∂_a f(c)|·h_a + ½ Σ_ab M_ab·h_a·h_b,   M_ab ≥ max |∂²f/∂q_a∂q_b|
//! ```
//!
//! with M_ab = Σ_{c,c'} |H_cc'|·|χ_a(c') − χ_a(c)|·|χ_b(c') − χ_b(c)|, χ_a(c) = 1 when
//! joint a turns column c. Cells are split best-first until the largest bound is within
//! the tolerance of the best value found, so the returned bound is proven.

use std::cmp::Ordering as CmpOrdering;
use std::collections::BinaryHeap;
use std::f64::consts::PI;
use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::DMatrix;
use num_complex::Complex64;

use crate::model::joint::JointRange;

/// The form f(x) = Re(e·H·eᴴ) as a function of the joints that change it.
pub(crate) struct TrigForm<'a> {
    h: &'a DMatrix<Complex64>,
    /// Number of links (phasor columns); a further column of ones when `base`.
    n: usize,
    base: bool,
    /// The joints (0-based) that are variables; the others stay at 0.
    pub dims: Vec<usize>,
    /// chi[a][c] = 1 when joint dims[a] turns column c.
    chi: Vec<Vec<f64>>,
    /// Bounds on |∂²f/∂x_a∂x_b|.
    hess: Vec<Vec<f64>>,
}

impl<'a> TrigForm<'a> {
    /// The form for H of size n (or n+1 with `base`), varying the joints `dims`.
    pub fn new(h: &'a DMatrix<Complex64>, n: usize, base: bool, dims: Vec<usize>) -> Self {
        let pc = n + usize::from(base);
        debug_assert_eq!(h.nrows(), pc);
        let chi: Vec<Vec<f64>> = dims
            .iter()
            .map(|&j| (0..pc).map(|c| if c < n && j <= c { 1.0 } else { 0.0 }).collect())
            .collect();
        let d = dims.len();
        let mut hess = vec![vec![0.0; d]; d];
        for a in 0..d {
            for b in 0..d {
                let mut s = 0.0;
                for c in 0..pc {
                    for c2 in 0..pc {
                        let fa = chi[a][c2] - chi[a][c];
                        let fb = chi[b][c2] - chi[b][c];
                        s += h[(c, c2)].norm() * (fa * fb).abs();
                    }
                }
                hess[a][b] = s;
            }
        }
        TrigForm {
            h,
            n,
            base,
            dims,
            chi,
            hess,
        }
    }

    fn row(&self, x: &[f64]) -> Vec<Complex64> {
        let mut q = vec![0.0; self.n];
        for (a, &j) in self.dims.iter().enumerate() {
            q[j] = x[a];
        }
        let mut r = Vec::with_capacity(self.n + 1);
        let mut th = 0.0;
        for &qq in &q {
            th += qq;
            r.push(Complex64::from_polar(1.0, th));
        }
        if self.base {
            r.push(Complex64::new(1.0, 0.0));
        }
        r
    }

    /// f(x) and its gradient with respect to the variable joints.
    pub fn value_grad(&self, x: &[f64]) -> (f64, Vec<f64>) {
        let e = self.row(x);
        let pc = e.len();
        let mut v = 0.0;
        let mut g = vec![0.0; self.dims.len()];
        for c in 0..pc {
            for c2 in 0..pc {
                // Row form e·H·eᴴ: the term e_c·H_cc2·conj(e_c2) ∝ e^{i(θ_c − θ_c2)}.
                let t = e[c] * self.h[(c, c2)] * e[c2].conj();
                v += t.re;
                for (a, ga) in g.iter_mut().enumerate() {
                    let f = self.chi[a][c] - self.chi[a][c2];
                    if f != 0.0 {
                        // ∂/∂x_a Re(t) = Re(i·f·t) = −f·Im t.
                        *ga += -(t.im) * f;
                    }
                }
            }
        }
        (v, g)
    }
}

/// How much work a bound may do, and how it is interrupted.
#[derive(Clone, Copy)]
pub struct Budget<'a> {
    /// Cells evaluated at most; past it the bound reached so far is returned.
    pub max_cells: usize,
    /// Polled every few thousand cells; when set the search stops with `cancelled`.
    pub cancel: Option<&'a AtomicBool>,
    /// Called with the number of cells evaluated since the last call.
    pub progress: Option<&'a (dyn Fn(usize) + Sync)>,
}

impl Budget<'_> {
    /// A budget of `max_cells` cells, not interruptible.
    pub fn cells(max_cells: usize) -> Budget<'static> {
        Budget {
            max_cells,
            cancel: None,
            progress: None,
        }
    }

    pub(crate) fn cancelled(&self) -> bool {
        self.cancel.is_some_and(|c| c.load(Ordering::Relaxed))
    }
}

/// The outcome of a branch and bound.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bound {
    /// A proven upper bound on max f over the box.
    pub upper: f64,
    /// The largest value of f found (a lower bound on the maximum).
    pub best: f64,
    /// Cells evaluated.
    pub cells: usize,
    /// True when upper − best reached the tolerance (false: the budget ran out first).
    pub converged: bool,
    /// True when the cancel flag stopped the search.
    pub cancelled: bool,
}

#[derive(PartialEq)]
struct Cell {
    ub: f64,
    center: Vec<f64>,
    half: Vec<f64>,
    /// The dimension to split (under a constraint: the largest term of the bound).
    split: Option<usize>,
}
impl Eq for Cell {}
impl PartialOrd for Cell {
    fn partial_cmp(&self, o: &Self) -> Option<CmpOrdering> {
        Some(self.cmp(o))
    }
}
impl Ord for Cell {
    fn cmp(&self, o: &Self) -> CmpOrdering {
        self.ub.total_cmp(&o.ub)
    }
}

/// The box of the variable joints: a joint's range, or (−π, π] for a full turn.
pub(crate) fn ranges(limits: &[JointRange], dims: &[usize]) -> Vec<(f64, f64)> {
    dims.iter()
        .map(|&j| {
            let l = limits[j];
            if l.is_full() {
                (-PI, PI)
            } else {
                (l.min, l.max)
            }
        })
        .collect()
}

/// A restriction of the box to a feasible subset (the joint box ∩ the poses whose
/// end-effector the measuring device sees): the bound is then over that subset.
pub(crate) struct CellFilter<'a> {
    /// False only when no point of the cell (centre, half-widths) is feasible: the cell
    /// is dropped. Must never be false for a cell holding a feasible point.
    pub may_contain: &'a dyn Fn(&[f64], &[f64]) -> bool,
    /// True when the point is feasible: only feasible values count as attained.
    pub contains: &'a dyn Fn(&[f64]) -> bool,
    /// The smooth constraints g_i(x) ≤ 0 that define the feasible set (values and
    /// gradients at a point), with a common bound on their second derivatives. For
    /// every μ ≥ 0, max over cell ∩ {g_i ≤ 0} of f ≤ max over the cell of f − μ·g_i: the
    /// bound of a cell takes the most nearly active g_i and μ = max(0, ∇f·∇g/|∇g|²),
    /// which cancels the first-order term where the maximum sits on the edge of the
    /// feasible set, so that such cells converge quadratically, not linearly.
    pub constraints: Option<Constraints<'a>>,
}

/// The constraints' values g_i(x) and gradients ∇g_i(x) at a point.
pub(crate) type ConstraintValues = Vec<(f64, Vec<f64>)>;

/// Smooth constraints g_i(x) ≤ 0 for [`CellFilter`].
pub(crate) struct Constraints<'a> {
    /// (g_i(x), ∇g_i(x)) for every constraint.
    pub eval: &'a dyn Fn(&[f64]) -> ConstraintValues,
    /// M_ab ≥ |∂²g_i/∂x_a∂x_b| for every i.
    pub hess: Vec<Vec<f64>>,
}

/// A proven upper bound on max over the box of f (module documentation), to within
/// `tol` of the best value found unless the budget runs out first.
pub(crate) fn max_bound(form: &TrigForm, ranges: &[(f64, f64)], tol: f64, budget: &Budget) -> Bound {
    max_bound_capped(form, ranges, tol, f64::INFINITY, budget, None, f64::NEG_INFINITY)
}

/// [`max_bound`] for a form known never to exceed `cap` (for example −|u|² ≤ 0): cell
/// bounds are clipped to it, so a maximum attained at the cap converges at once
/// instead of covering the whole set where it is attained.
///
/// With a `filter`, cells without a feasible point are dropped and only feasible
/// centres count as attained, so the bound is over the feasible subset of the box
/// (−∞ when the filter drops every cell). `attained` is a value of f known to be
/// attained at a feasible point (−∞ if none), which starts the best value found.
pub(crate) fn max_bound_capped(
    form: &TrigForm,
    ranges: &[(f64, f64)],
    tol: f64,
    cap: f64,
    budget: &Budget,
    filter: Option<&CellFilter>,
    attained: f64,
) -> Bound {
    let d = form.dims.len();
    if d == 0 {
        let v = form.value_grad(&[]).0;
        return Bound {
            upper: v,
            best: v,
            cells: 1,
            converged: true,
            cancelled: false,
        };
    }
    let constraints = filter.and_then(|f| f.constraints.as_ref());
    let bound = |c: &[f64], hh: &[f64]| -> (f64, f64, Option<usize>) {
        let (v, g) = form.value_grad(c);
        let Some(con) = constraints else {
            let mut ub = v;
            for a in 0..d {
                ub += g[a].abs() * hh[a];
                for b in 0..d {
                    ub += 0.5 * form.hess[a][b] * hh[a] * hh[b];
                }
            }
            return (v, ub.min(cap), None);
        };
        // The Lagrangian bound on f − Σμ_i·g_i for the two most nearly active
        // constraints (a corner of the region has two), μ from the least-squares fit of
        // ∇f by their gradients when both are ≥ 0, else the best single one.
        let mut cs = (con.eval)(c);
        cs.sort_by(|a, b| b.0.total_cmp(&a.0));
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let zero = vec![0.0; d];
        let (g1, d1) = cs.first().map_or((0.0, zero.as_slice()), |(v, x)| (*v, x.as_slice()));
        let (g2, d2) = cs.get(1).map_or((0.0, zero.as_slice()), |(v, x)| (*v, x.as_slice()));
        let (a11, a12, a22) = (dot(d1, d1), dot(d1, d2), dot(d2, d2));
        let (b1, b2) = (dot(&g, d1), dot(&g, d2));
        let det = a11 * a22 - a12 * a12;
        let pair = (det > 1e-12 * a11 * a22).then(|| ((a22 * b1 - a12 * b2) / det, (a11 * b2 - a12 * b1) / det));
        let (mu1, mu2) = match pair {
            Some((m1, m2)) if m1 >= 0.0 && m2 >= 0.0 => (m1, m2),
            _ if a11 > 0.0 => ((b1 / a11).max(0.0), 0.0),
            _ => (0.0, 0.0),
        };
        let mu = mu1 + mu2;
        let gi = mu1 * g1 + mu2 * g2;
        let dg: Vec<f64> = (0..d).map(|a| mu1 * d1[a] + mu2 * d2[a]).collect();
        let gi = if mu > 0.0 { gi / mu } else { g1 };
        let dg: Vec<f64> = if mu > 0.0 {
            dg.iter().map(|x| x / mu).collect()
        } else {
            d1.to_vec()
        };
        let dg = dg.as_slice();
        // Both μ = 0 and μ* are valid; the smaller bound is kept (μ*·g_i raises the bound
        // of a cell well inside the feasible set).
        let with = |mu: f64| {
            let mut terms = vec![0.0; d];
            for a in 0..d {
                let ga = g[a] - mu * dg.get(a).copied().unwrap_or(0.0);
                terms[a] += ga.abs() * hh[a];
                for b in 0..d {
                    terms[a] += 0.5 * (form.hess[a][b] + mu * con.hess[a][b]) * hh[a] * hh[b];
                }
            }
            (v - mu * gi + terms.iter().sum::<f64>(), terms)
        };
        let (ub0, t0) = with(0.0);
        let (ub, terms) = if mu > 0.0 {
            let (ub1, t1) = with(mu);
            if ub1 < ub0 {
                (ub1, t1)
            } else {
                (ub0, t0)
            }
        } else {
            (ub0, t0)
        };
        // Where the cell may cross the constraint's edge, split also where the
        // constraint varies most (in joint 1 without a base offset, for example, which
        // moves the end-effector but not f): each dimension's share of both bounds.
        let tg: Vec<f64> = (0..d)
            .map(|a| {
                dg.get(a).map_or(0.0, |x| x.abs()) * hh[a]
                    + (0..d).map(|b| 0.5 * con.hess[a][b] * hh[a] * hh[b]).sum::<f64>()
            })
            .collect();
        let (sf, sg) = (terms.iter().sum::<f64>(), tg.iter().sum::<f64>());
        let straddles = gi + sg > 0.0;
        let score = |a: usize| {
            let f_share = if sf > 0.0 { terms[a] / sf } else { 0.0 };
            let g_share = if straddles && sg > 0.0 { tg[a] / sg } else { 0.0 };
            f_share + g_share
        };
        let split = (0..d).max_by(|&x, &y| score(x).total_cmp(&score(y)));
        (v, ub.min(cap), split)
    };
    // Evaluates a cell: its bound goes on the heap, its centre's value into `best`.
    let visit = |center: Vec<f64>, half: Vec<f64>, heap: &mut BinaryHeap<Cell>, best: &mut f64, cells: &mut usize| {
        *cells += 1;
        if filter.is_some_and(|f| !(f.may_contain)(&center, &half)) {
            return;
        }
        let (v, ub, split) = bound(&center, &half);
        if filter.is_none_or(|f| (f.contains)(&center)) {
            *best = best.max(v);
        }
        heap.push(Cell {
            ub,
            center,
            half,
            split,
        });
    };
    let mut heap = BinaryHeap::new();
    let mut best = attained;
    let mut cells = 0usize;
    let mut reported = 0usize;
    let report = |cells: usize, reported: &mut usize| {
        if let Some(p) = budget.progress {
            p(cells - *reported);
        }
        *reported = cells;
    };
    // Initial grid: k cells per dimension.
    let k: usize = match d {
        1 => 64,
        2 => 16,
        3 => 8,
        4 => 5,
        5..=6 => 3,
        _ => 2,
    };
    let total = k.pow(d as u32);
    for idx in 0..total {
        let mut rem = idx;
        let mut c = vec![0.0; d];
        let mut hh = vec![0.0; d];
        for a in 0..d {
            let i = rem % k;
            rem /= k;
            let w = (ranges[a].1 - ranges[a].0) / k as f64;
            hh[a] = 0.5 * w;
            c[a] = ranges[a].0 + (i as f64 + 0.5) * w;
        }
        visit(c, hh, &mut heap, &mut best, &mut cells);
    }
    let stop = |top: &Cell, best: f64, cells: usize, converged: bool, cancelled: bool| Bound {
        upper: top.ub.max(best),
        best,
        cells,
        converged,
        cancelled,
    };
    while let Some(top) = heap.pop() {
        let converged = top.ub - best <= tol;
        if converged || cells >= budget.max_cells {
            report(cells, &mut reported);
            return stop(&top, best, cells, converged, false);
        }
        if cells - reported >= 4096 {
            report(cells, &mut reported);
            if budget.cancelled() {
                return stop(&top, best, cells, false, true);
            }
        }
        // Split along the dimension with the largest second-order contribution.
        let a = top
            .split
            .or_else(|| {
                (0..d).max_by(|&x, &y| {
                    let sx: f64 = top.half[x] * (form.hess[x][x] * top.half[x] + 1e-12);
                    let sy: f64 = top.half[y] * (form.hess[y][y] * top.half[y] + 1e-12);
                    sx.total_cmp(&sy)
                })
            })
            .unwrap_or(0);
        for s in [-1.0, 1.0] {
            let mut c = top.center.clone();
            let mut hh = top.half.clone();
            hh[a] *= 0.5;
            c[a] += s * hh[a];
            visit(c, hh, &mut heap, &mut best, &mut cells);
        }
    }
    report(cells, &mut reported);
    Bound {
        upper: best,
        best,
        cells,
        converged: true,
        cancelled: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The bound is never below the form's value at any sampled point, and within the
    /// tolerance of the best sample once converged.
    #[test]
    fn bound_is_above_every_sample_and_tight() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for trial in 0..20 {
            let n = 2 + trial % 3;
            let a = DMatrix::from_fn(n, n, |_, _| {
                Complex64::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0))
            });
            let h = &a * a.adjoint();
            let dims: Vec<usize> = (1..n).collect();
            let limits: Vec<JointRange> = (0..n)
                .map(|_| {
                    let w = rng.random_range(0.3..3.0);
                    JointRange { min: -w, max: w }
                })
                .collect();
            let form = TrigForm::new(&h, n, false, dims.clone());
            let r = ranges(&limits, &dims);
            let b = max_bound(&form, &r, 1e-6, &Budget::cells(1_000_000));
            // Converged: the bound is within the tolerance of a value attained.
            assert!(b.converged && b.upper - b.best <= 1e-6 * (1.0 + 1e-9), "{b:?}");
            for _ in 0..20000 {
                let x: Vec<f64> = r.iter().map(|&(lo, hi)| rng.random_range(lo..=hi)).collect();
                let v = form.value_grad(&x).0;
                assert!(v <= b.upper + 1e-9, "sample {v} above the bound {}", b.upper);
            }
        }
    }

    /// The gradient of the form against central finite differences.
    #[test]
    fn gradient_matches_finite_differences() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
        let n = 4;
        let a = DMatrix::from_fn(n + 1, n + 1, |_, _| {
            Complex64::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0))
        });
        let h = &a * a.adjoint();
        let form = TrigForm::new(&h, n, true, (0..n).collect());
        let x: Vec<f64> = (0..n).map(|_| rng.random_range(-PI..PI)).collect();
        let (_, g) = form.value_grad(&x);
        for k in 0..n {
            let step = 1e-6;
            let mut xp = x.clone();
            xp[k] += step;
            let mut xm = x.clone();
            xm[k] -= step;
            let fd = (form.value_grad(&xp).0 - form.value_grad(&xm).0) / (2.0 * step);
            assert!(
                (fd - g[k]).abs() < 1e-6 * (1.0 + g[k].abs()),
                "∂f/∂x{k}: {} vs {fd}",
                g[k]
            );
        }
    }

    /// Under constraints (the disk x₁² + x₂² ≤ r² in angle space, Lagrangian bound on),
    /// the bound is never below the form at a sampled feasible point, and it is tight.
    #[test]
    fn constrained_bound_is_above_every_feasible_sample() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for _ in 0..10 {
            let n = 3;
            let a = DMatrix::from_fn(n, n, |_, _| {
                Complex64::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0))
            });
            let h = &a * a.adjoint();
            let dims = vec![1usize, 2];
            let form = TrigForm::new(&h, n, false, dims.clone());
            let r2: f64 = rng.random_range(0.2..2.0);
            let eval = |x: &[f64]| vec![(x[0] * x[0] + x[1] * x[1] - r2, vec![2.0 * x[0], 2.0 * x[1]])];
            let may = |c: &[f64], hh: &[f64]| {
                // The nearest point of the cell to the origin.
                let d2: f64 = c.iter().zip(hh).map(|(ci, hi)| (ci.abs() - hi).max(0.0).powi(2)).sum();
                d2 <= r2
            };
            let inside = |x: &[f64]| x[0] * x[0] + x[1] * x[1] <= r2;
            let filter = CellFilter {
                may_contain: &may,
                contains: &inside,
                constraints: Some(Constraints {
                    eval: &eval,
                    hess: vec![vec![2.0, 0.0], vec![0.0, 2.0]],
                }),
            };
            let r = ranges(&[JointRange::FULL; 3], &dims);
            let b = max_bound_capped(
                &form,
                &r,
                1e-6,
                f64::INFINITY,
                &Budget::cells(2_000_000),
                Some(&filter),
                f64::NEG_INFINITY,
            );
            assert!(b.converged && b.upper - b.best <= 1e-6 * (1.0 + 1e-9), "{b:?}");
            for _ in 0..20000 {
                let x: Vec<f64> = r.iter().map(|&(lo, hi)| rng.random_range(lo..=hi)).collect();
                if inside(&x) {
                    assert!(form.value_grad(&x).0 <= b.upper + 1e-9);
                }
            }
        }
    }
}
