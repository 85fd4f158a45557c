//! The factored solution operator of a fixed plan, shared by every Monte Carlo trial:
//! P = R⁻¹Qᴴ of the complex design E = QR (docs/theory.md §2). The exact estimate is
//! z = P·u; the iterative one (Steps 1–5) takes Gauss–Newton steps T⁻¹·(P·residual) at
//! O(m·p) each. A planar fast path.

use nalgebra::DMatrix;
use num_complex::Complex64;

use crate::error::{Error, Result};
use crate::estimate::IterativeOptions;
use crate::information::{design_matrix, Information};
use crate::model::plan::Plan;
use crate::model::planar::arm::PlanarArm;

/// The factored solution operator of a fixed plan, shared by every trial.
#[derive(Debug, Clone)]
pub struct PlanSolver {
    n: usize,
    m: usize,
    pc: usize,
    base: bool,
    lengths: Vec<f64>,
    /// E, m×p row-major.
    e: Vec<Complex64>,
    /// P = R⁻¹Qᴴ, p×m row-major.
    pinv: Vec<Complex64>,
    reach: f64,
}

/// One trial's estimate: Δl, Δθ (rad) and the base, and whether the estimator
/// converged.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialEstimate {
    /// Δl_k.
    pub dl: Vec<f64>,
    /// Δθ_k (rad).
    pub dtheta: Vec<f64>,
    /// (x₀, y₀) when identified.
    pub base: Option<[f64; 2]>,
    /// Iterations (0 for exact).
    pub iterations: usize,
    /// False when the iterative estimator hit its limit.
    pub converged: bool,
}

impl PlanSolver {
    /// Factors the plan's complex design matrix once (Householder QR).
    pub fn new(arm: &PlanarArm, plan: &Plan) -> Result<PlanSolver> {
        plan.check(arm)?;
        let info = Information::new(arm, plan);
        let id = info.identifiability();
        if !id.identifiable() {
            return Err(Error::NotIdentifiable(Box::new(id)));
        }
        let e = design_matrix(arm, plan);
        let (m, pc) = e.shape();
        let qr = e.clone().qr();
        let q = qr.q();
        let r = qr.r();
        let pinv: DMatrix<Complex64> = r
            .solve_upper_triangular(&q.adjoint())
            .ok_or_else(|| Error::NotIdentifiable(Box::new(info.identifiability())))?;
        let mut e_rm = Vec::with_capacity(m * pc);
        for i in 0..m {
            for j in 0..pc {
                e_rm.push(e[(i, j)]);
            }
        }
        let mut p_rm = Vec::with_capacity(m * pc);
        for j in 0..pc {
            for i in 0..m {
                p_rm.push(pinv[(j, i)]);
            }
        }
        Ok(PlanSolver {
            n: arm.n(),
            m,
            pc,
            base: arm.base_offset(),
            lengths: arm.lengths().to_vec(),
            e: e_rm,
            pinv: p_rm,
            reach: arm.reach(),
        })
    }

    /// Number of poses.
    pub fn m(&self) -> usize {
        self.m
    }

    fn apply_pinv(&self, u: &[Complex64], w: &mut [Complex64]) {
        for (j, wj) in w.iter_mut().enumerate() {
            let row = &self.pinv[j * self.m..(j + 1) * self.m];
            let mut acc = Complex64::new(0.0, 0.0);
            for (a, b) in row.iter().zip(u) {
                acc += a * b;
            }
            *wj = acc;
        }
    }

    /// A scratch workspace for the solvers (one per thread).
    pub fn workspace(&self) -> Workspace {
        let c0 = Complex64::new(0.0, 0.0);
        Workspace {
            z: vec![c0; self.pc],
            rot: vec![c0; self.n],
            r: vec![0.0; self.n],
            res: vec![c0; self.m],
            w: vec![c0; self.pc],
            est: TrialEstimate {
                dl: vec![0.0; self.n],
                dtheta: vec![0.0; self.n],
                base: None,
                iterations: 0,
                converged: true,
            },
        }
    }

    /// The exact estimator on positions `u` (x + iy per pose).
    pub fn solve_exact(&self, u: &[Complex64]) -> TrialEstimate {
        let mut ws = self.workspace();
        self.solve_exact_in(u, &mut ws);
        ws.est
    }

    /// The exact estimator into a workspace: z = P·u.
    pub fn solve_exact_in(&self, u: &[Complex64], ws: &mut Workspace) {
        self.apply_pinv(u, &mut ws.z);
        let n = self.n;
        for k in 0..n {
            ws.est.dl[k] = ws.z[k].norm() - self.lengths[k];
            ws.est.dtheta[k] = ws.z[k].arg();
        }
        ws.est.base = self.base.then(|| [ws.z[n].re, ws.z[n].im]);
        ws.est.iterations = 0;
        ws.est.converged = true;
    }

    /// The paper's Gauss–Newton iteration (Steps 1–5) on positions `u`, from ΔΠ = 0.
    pub fn solve_iterative(&self, u: &[Complex64], opts: &IterativeOptions) -> TrialEstimate {
        let mut ws = self.workspace();
        self.solve_iterative_in(u, opts, &mut ws);
        ws.est
    }

    /// The Gauss–Newton iteration into a workspace. Each iteration evaluates model (1)
    /// as u_i = Σ_k E_ik·z_k with the plan's nominal phasors E and the current
    /// z_k = r_k·e^{iφ_k} (n new sin/cos), forms the residuals, solves the linearised
    /// problem with the factored operator P, and maps the step through T⁻¹.
    pub fn solve_iterative_in(&self, u: &[Complex64], opts: &IterativeOptions, ws: &mut Workspace) {
        let n = self.n;
        let pc = self.pc;
        for k in 0..n {
            ws.r[k] = self.lengths[k];
            ws.est.dtheta[k] = 0.0;
            ws.rot[k] = Complex64::new(1.0, 0.0);
            ws.z[k] = Complex64::new(self.lengths[k], 0.0);
        }
        if self.base {
            ws.z[n] = Complex64::new(0.0, 0.0);
        }
        let tol = opts.step_tolerance * self.reach;
        let mut converged = false;
        let mut it = 0;
        while it < opts.max_iterations {
            it += 1;
            // Step 2: model positions; Step 3: residuals and the linear solve (11).
            for (i, ri) in ws.res.iter_mut().enumerate() {
                let row = &self.e[i * pc..(i + 1) * pc];
                let mut acc = u[i];
                for (a, b) in row.iter().zip(&ws.z) {
                    acc -= a * b;
                }
                *ri = acc;
            }
            self.apply_pinv(&ws.res, &mut ws.w);
            // Step 4: correct the model: (δl, δθ) = T⁻¹·w.
            let mut step: f64 = 0.0;
            for k in 0..n {
                let v = ws.w[k] * ws.rot[k].conj();
                let dr = v.re;
                let dphi = v.im / ws.r[k];
                step = step.max(dr.abs()).max((dphi * ws.r[k]).abs());
                ws.r[k] += dr;
                ws.est.dtheta[k] += dphi;
                let (s, c) = ws.est.dtheta[k].sin_cos();
                ws.rot[k] = Complex64::new(c, s);
                ws.z[k] = ws.rot[k] * ws.r[k];
            }
            if self.base {
                step = step.max(ws.w[n].norm());
                let d = ws.w[n];
                ws.z[n] += d;
            }
            // Step 5.
            if !step.is_finite() {
                break;
            }
            if step <= tol {
                converged = true;
                break;
            }
        }
        for k in 0..n {
            ws.est.dl[k] = ws.r[k] - self.lengths[k];
        }
        ws.est.base = self.base.then(|| [ws.z[n].re, ws.z[n].im]);
        ws.est.iterations = it;
        ws.est.converged = converged;
    }
}

/// Scratch space of the fixed-plan solvers, reused across trials.
#[derive(Debug, Clone)]
pub struct Workspace {
    z: Vec<Complex64>,
    rot: Vec<Complex64>,
    r: Vec<f64>,
    res: Vec<Complex64>,
    w: Vec<Complex64>,
    /// The last estimate.
    pub est: TrialEstimate,
}
