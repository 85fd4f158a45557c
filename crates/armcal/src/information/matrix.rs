//! The information of a plan for any [`CalibrationModel`]: the whitened rows of one
//! pose, the real information matrix M = Σ_i J̃_iᵀJ̃_i of eqs. (17)–(19), its scaled form
//! and the D, A and E criteria, and the verdict on rank deficiency.
//!
//! J̃_i = L_i⁻¹·J_i is pose i's identification Jacobian whitened by its observation
//! covariance Σ_i = L_i·L_iᵀ ([`ObservationNoise`]); without a noise model J̃_i = J_i
//! and the covariance of the estimate is σ²·M⁻¹ (16). The criteria are taken on the
//! scaled matrix M_s = S·M·S with S = diag(s_j) of the layout, so that they do not
//! depend on units:
//! - D: (1/p)·log det M_s, maximise;
//! - A: (1/p)·tr M_s⁻¹, minimise;
//! - E: λ_min(M_s), maximise.

use std::sync::atomic::{AtomicBool, Ordering};

use nalgebra::{DMatrix, DMatrixViewMut, DVector, SymmetricEigen};

use crate::error::identifiability::{Combination, RankDeficiency};
use crate::error::{DataError, Error};
use crate::information::criterion::Criterion;
use crate::linalg::LsAccumulator;
use crate::model::calibration_model::CalibrationModel;
use crate::model::observation_noise::ObservationNoise;
use crate::model::plan::Plan;

/// One pose's whitened Jacobian rows J̃ (d × p) and whitened residual r̃ (d).
#[derive(Debug, Clone, PartialEq)]
pub struct PoseRows {
    /// J̃ = L⁻¹·∂f/∂π.
    pub jacobian: DMatrix<f64>,
    /// r̃ = L⁻¹·(y − f(q, π)); zeros when no observation is given.
    pub residual: DVector<f64>,
}

/// The rows of pose `q` at parameters `params`: the one residual routine (y − f) and
/// the one whitening step of the generic algorithms. `None` when the observation
/// covariance is not positive definite.
pub fn pose_rows<M: CalibrationModel + ?Sized>(
    model: &M,
    q: &[f64],
    params: &[f64],
    observed: Option<&[f64]>,
    noise: Option<&ObservationNoise>,
) -> Option<PoseRows> {
    let d = model.obs_dim();
    let mut rows = PoseRows {
        jacobian: DMatrix::zeros(d, params.len()),
        residual: DVector::zeros(d),
    };
    let mut f = vec![0.0; d];
    pose_rows_into(model, q, params, observed, noise, &mut rows, &mut f).then_some(rows)
}

/// [`pose_rows`] into reused buffers (`rows` d × p and d, `f` d), for the loops over
/// poses; false when the observation covariance is not positive definite.
pub fn pose_rows_into<M: CalibrationModel + ?Sized>(
    model: &M,
    q: &[f64],
    params: &[f64],
    observed: Option<&[f64]>,
    noise: Option<&ObservationNoise>,
    rows: &mut PoseRows,
    f: &mut [f64],
) -> bool {
    match observed {
        Some(y) => {
            model.predict_with_jacobian(q, params, f, rows.jacobian.as_view_mut());
            model.residual(y, f, rows.residual.as_mut_slice());
        }
        None => {
            model.param_jacobian(q, params, rows.jacobian.as_view_mut());
            rows.residual.fill(0.0);
        }
    }
    match noise {
        Some(nm) => nm.whiten(model, q, params, &mut rows.jacobian, &mut rows.residual),
        None => true,
    }
}

/// The whitened Jacobian J̃ (m·d × p) and residual r̃ (m·d) of a whole plan at π, pose
/// i in rows i·d…, from one [`CalibrationModel::predict_many_with_jacobian`] call (so
/// a model's work that depends on π alone is done once); reused across iterations.
pub(crate) struct WhitenedSystem {
    /// J̃.
    pub jacobian: DMatrix<f64>,
    /// r̃.
    pub residual: DVector<f64>,
    predicted: Vec<f64>,
}

impl WhitenedSystem {
    /// A system of `rows` = m·d rows and p columns.
    pub fn new(rows: usize, p: usize) -> WhitenedSystem {
        WhitenedSystem {
            jacobian: DMatrix::zeros(rows, p),
            residual: DVector::zeros(rows),
            predicted: vec![0.0; rows],
        }
    }

    /// Fills J̃ and r̃ = L⁻¹(y ⊖ f) at `params` (r̃ = 0 without observations).
    pub fn fill<M: CalibrationModel + ?Sized>(
        &mut self,
        model: &M,
        plan: &Plan,
        params: &[f64],
        observations: Option<&[f64]>,
        noise: Option<&ObservationNoise>,
    ) -> Result<(), DataError> {
        self.fill_poses_with(model, plan, None, 0..plan.m(), params, observations, noise)
    }

    /// [`fill`](Self::fill) with (sin, cos) of every coordinate of `plan` given
    /// ([`pose_trig`](crate::model::calibration_model::pose_trig) of it, made once for
    /// a plan filled again and again): the same system, bit for bit, without the turns'
    /// sines and cosines ([`CalibrationModel::predict_many_with_jacobian_trig`]).
    pub fn fill_with_trig<M: CalibrationModel + ?Sized>(
        &mut self,
        model: &M,
        plan: &Plan,
        trig: &[(f64, f64)],
        params: &[f64],
        observations: Option<&[f64]>,
        noise: Option<&ObservationNoise>,
    ) -> Result<(), DataError> {
        self.fill_poses_with(model, plan, Some(trig), 0..plan.m(), params, observations, noise)
    }

    /// Fills the first k·d rows of J̃ and r̃ with the poses `poses` (k of them) of
    /// `plan` at `params`, `observations` being the whole plan's (m·d values); the
    /// system must have at least k·d rows. Lets a caller stream a large plan through a
    /// system of a fixed size (a chunk of poses at a time).
    pub fn fill_poses<M: CalibrationModel + ?Sized>(
        &mut self,
        model: &M,
        plan: &Plan,
        poses: std::ops::Range<usize>,
        params: &[f64],
        observations: Option<&[f64]>,
        noise: Option<&ObservationNoise>,
    ) -> Result<(), DataError> {
        self.fill_poses_with(model, plan, None, poses, params, observations, noise)
    }

    /// [`fill_poses`](Self::fill_poses), with the plan's trig when given
    /// ([`fill_with_trig`](Self::fill_with_trig)).
    fn fill_poses_with<M: CalibrationModel + ?Sized>(
        &mut self,
        model: &M,
        plan: &Plan,
        trig: Option<&[(f64, f64)]>,
        poses: std::ops::Range<usize>,
        params: &[f64],
        observations: Option<&[f64]>,
        noise: Option<&ObservationNoise>,
    ) -> Result<(), DataError> {
        let (d, n) = (model.obs_dim(), plan.n());
        let k = poses.len();
        let coordinates = poses.start * n..poses.end * n;
        let flat = &plan.as_flat()[coordinates.clone()];
        let mut jacobian = self.jacobian.rows_mut(0, k * d);
        let f = &mut self.predicted[..k * d];
        match trig.and_then(|t| t.get(coordinates)) {
            Some(trig) => model.predict_many_with_jacobian_trig(flat, trig, params, None, f, jacobian.as_view_mut()),
            None => model.predict_many_with_jacobian(flat, params, f, jacobian.as_view_mut()),
        }
        // A noise the same at every pose is a scaling of rows, applied column by column.
        let uniform = noise.and_then(ObservationNoise::row_scales);
        if let Some(scales) = &uniform {
            let w = scales.as_ref().ok_or(DataError::BadCovariance { pose: 1 })?;
            // A pose's d rows at a time (a cycling iterator over the scales compiled to
            // a branch per entry: 12 % of a Monte Carlo trial).
            // An isotropic noise (one σ, the usual device) is one scale for every
            // entry, a loop the compiler vectorises.
            let one = w.first().copied().filter(|s| w.iter().all(|v| v == s));
            for mut column in jacobian.column_iter_mut() {
                let column = column.as_mut_slice();
                match one {
                    Some(s) => column.iter_mut().for_each(|v| *v *= s),
                    None => {
                        for pose in column.chunks_exact_mut(w.len().max(1)) {
                            for (v, s) in pose.iter_mut().zip(w.iter()) {
                                *v *= s;
                            }
                        }
                    }
                }
            }
        }
        for (local, q) in flat.chunks_exact(n.max(1)).enumerate() {
            let i = poses.start + local;
            let rows = local * d..(local + 1) * d;
            let r = &mut self.residual.as_mut_slice()[rows.clone()];
            match observations {
                Some(y) => model.residual(&y[i * d..(i + 1) * d], &self.predicted[rows], r),
                None => r.fill(0.0),
            }
            if !whiten_pose(
                model,
                q,
                params,
                noise,
                uniform.as_ref(),
                jacobian.rows_mut(local * d, d),
                r,
            ) {
                return Err(DataError::BadCovariance { pose: i + 1 });
            }
        }
        Ok(())
    }
}

/// Whitens one pose's residual `r` as [`WhitenedSystem::fill_poses`] does: by the
/// uniform scales 1/σ_k when the noise has them (`uniform`, its
/// [`ObservationNoise::row_scales`]; its J̃ rows are scaled apart, by columns), else by
/// L⁻¹ of Σ(q) together with the pose's J̃ rows `j` (which may have no columns, for a
/// J̃ whitened already). False when the covariance is not positive definite.
fn whiten_pose<M: CalibrationModel + ?Sized>(
    model: &M,
    q: &[f64],
    params: &[f64],
    noise: Option<&ObservationNoise>,
    uniform: Option<&Option<Vec<f64>>>,
    j: DMatrixViewMut<'_, f64>,
    r: &mut [f64],
) -> bool {
    match (uniform, noise) {
        (Some(Some(w)), _) => {
            r.iter_mut().zip(w).for_each(|(v, s)| *v *= s);
            true
        }
        (Some(None), _) => false,
        (None, Some(nm)) => nm.whiten_rows(model, q, params, j, r),
        (None, None) => true,
    }
}

impl WhitenedSystem {
    /// The residuals of new observations at `start`'s parameters: f copied from
    /// `start` (a system [`fill`](Self::fill)ed without observations) and r̃ = L⁻¹(y ⊖ f)
    /// of `observations` computed as `fill` computes it, bit for bit. J̃ is `start`'s,
    /// read from `start` by the caller (a Monte Carlo trial's first step);
    /// `self.jacobian` is left as it was. For a noise whose whitening does not depend on
    /// the pose's readings, the only kind for which a plan's J̃ can be reused with new
    /// observations (no encoder noise).
    pub fn residuals_from<M: CalibrationModel + ?Sized>(
        &mut self,
        start: &WhitenedSystem,
        model: &M,
        plan: &Plan,
        params: &[f64],
        observations: &[f64],
        noise: Option<&ObservationNoise>,
    ) -> Result<(), DataError> {
        let (d, n) = (model.obs_dim(), plan.n());
        self.predicted.copy_from_slice(&start.predicted);
        let uniform = noise.and_then(ObservationNoise::row_scales);
        for (i, q) in plan.as_flat().chunks_exact(n.max(1)).enumerate() {
            let rows = i * d..(i + 1) * d;
            let r = &mut self.residual.as_mut_slice()[rows.clone()];
            model.residual(&observations[rows.clone()], &self.predicted[rows], r);
            // The rows' J̃ is whitened already: the residual alone.
            let none = DMatrixViewMut::from_slice(&mut [], d, 0);
            if !whiten_pose(model, q, params, noise, uniform.as_ref(), none, r) {
                return Err(DataError::BadCovariance { pose: i + 1 });
            }
        }
        Ok(())
    }
}

/// Poses per chunk when a large plan is streamed through a [`WhitenedSystem`]: a few
/// megabytes of rows, however many poses the plan has.
pub(crate) const CHUNK_POSES: usize = 4096;

/// M = Σ_i J̃_iᵀJ̃_i over the plan's poses at `params` (the real information matrix of
/// (17)–(19), whitened under a noise model). `None` when some pose's covariance is not
/// positive definite.
pub fn information_matrix<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    params: &[f64],
    noise: Option<&ObservationNoise>,
) -> Option<DMatrix<f64>> {
    let p = params.len();
    let mut info = DMatrix::zeros(p, p);
    for q in plan.poses() {
        let rows = pose_rows(model, q, params, None, noise)?;
        info.gemm_tr(1.0, &rows.jacobian, &rows.jacobian, 1.0);
    }
    Some(info)
}

/// M_s = S·M·S with S = diag of the layout's scales.
pub fn scaled(info: &DMatrix<f64>, scales: &[f64]) -> DMatrix<f64> {
    DMatrix::from_fn(info.nrows(), info.ncols(), |i, j| scales[i] * info[(i, j)] * scales[j])
}

/// The value of a D, A or E criterion on a scaled information matrix (module docs):
/// larger is better for D and E, smaller for A. `None` for the G and test criteria,
/// which need candidate poses, and for A on a singular matrix.
pub fn criterion_value(criterion: Criterion, scaled_info: &DMatrix<f64>) -> Option<f64> {
    let p = scaled_info.nrows() as f64;
    match criterion {
        Criterion::D => Some(match scaled_info.clone().cholesky() {
            Some(c) => c.l_dirty().diagonal().iter().map(|v| 2.0 * v.ln()).sum::<f64>() / p,
            None => f64::NEG_INFINITY,
        }),
        Criterion::A => scaled_info.clone().cholesky().map(|c| c.inverse().trace() / p),
        Criterion::E => Some(SymmetricEigen::new(scaled_info.clone()).eigenvalues.min()),
        Criterion::G | Criterion::Test => None,
    }
}

/// The QR factor of a plan's stacked whitened Jacobian W = [J̃_1; …; J̃_m] = Q·R at
/// some parameters, accumulated a pose at a time (memory O(p²) whatever m): R (p × p)
/// has W's singular values and right singular vectors, RᵀR = M is the information
/// matrix, and every quantity of a plan that depends on W alone — the rank verdict,
/// the information, the observability indices, the condition number — is read from
/// it, so a command passes over the plan's poses once.
#[derive(Debug, Clone, PartialEq)]
pub struct PlanFactor {
    /// R, upper triangular, p × p.
    pub r: DMatrix<f64>,
    /// The rows stacked, m·d.
    pub rows: usize,
    /// The plan's poses m.
    pub m: usize,
    /// True when some pose's observation covariance is not positive definite (its
    /// rows are left out).
    pub singular_noise: bool,
}

/// [`PlanFactor`] of `plan` at `params`, stopped with [`Error::Cancelled`] when
/// `cancel` is set (checked every 4096 poses).
pub fn plan_factor<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    params: &[f64],
    noise: Option<&ObservationNoise>,
    cancel: &AtomicBool,
) -> Result<PlanFactor, Error> {
    let d = model.obs_dim();
    let p = params.len();
    let rows = d * plan.m();
    let mut acc = LsAccumulator::<f64>::with_rows_hint(p, rows);
    let mut singular_noise = false;
    let mut buffer = PoseRows {
        jacobian: DMatrix::zeros(d, p),
        residual: DVector::zeros(d),
    };
    let mut f = vec![0.0; d];
    let zeros = DVector::zeros(d);
    for (i, q) in plan.poses().enumerate() {
        if i % CHUNK_POSES == 0 && cancel.load(Ordering::Relaxed) {
            return Err(Error::Cancelled);
        }
        if !pose_rows_into(model, q, params, None, noise, &mut buffer, &mut f) {
            singular_noise = true;
            continue;
        }
        acc.push_rows(buffer.jacobian.as_view(), zeros.as_view());
    }
    Ok(PlanFactor {
        r: acc.finish().r,
        rows,
        m: plan.m(),
        singular_noise,
    })
}

impl PlanFactor {
    /// M = RᵀR (`None` when some pose's covariance is not positive definite).
    pub fn information(&self) -> Option<DMatrix<f64>> {
        (!self.singular_noise).then(|| self.r.tr_mul(&self.r))
    }

    /// The singular values of W·D⁻¹, D = diag ‖w_j‖ (columns scaled to unit length),
    /// largest first: W·D⁻¹ = Q·(R·D⁻¹) and ‖w_j‖ = ‖r_j‖ (Householder QR is backward
    /// stable column by column, so the scaling after the factorisation loses nothing).
    pub fn unit_column_singular_values(&self) -> Vec<f64> {
        let mut r = self.r.clone();
        for j in 0..r.ncols() {
            let n = r.column(j).norm();
            if n > 0.0 {
                r.column_mut(j).unscale_mut(n);
            }
        }
        let mut sv: Vec<f64> = r.singular_values().iter().copied().collect();
        sv.sort_by(|a, b| b.total_cmp(a));
        sv
    }

    /// The squared condition number (σ_max/σ_min)² of W·D⁻¹ (unit columns,
    /// [`PlanFactor::unit_column_singular_values`]), the condition of the equilibrated
    /// information matrix; ∞ when singular.
    pub fn condition_number(&self) -> f64 {
        squared_condition(&self.unit_column_singular_values())
    }

    /// Whether the squared unit-column condition `condition` of this factor
    /// ([`PlanFactor::condition_number`]) proves the verdict of
    /// [`deficiency`](Self::deficiency) to be "full rank" without computing it:
    /// W·S = (W·D⁻¹)·(D·S) with D·S diagonal, so κ(W·S) ≤ κ(W·D⁻¹)·max_j(d_j·s_j)/min_j(d_j·s_j)
    /// (d_j = ‖r_j‖, s_j the layout's scales), and a κ(W·S) below a tenth of
    /// 1/(max(m·d, p)·ε) puts σ_min ten times above the verdict's tolerance, far beyond
    /// the SVD's rounding.
    pub fn full_rank_by(&self, condition: f64, scales: &[f64]) -> bool {
        let p = self.r.ncols();
        if !condition.is_finite() || scales.len() < p {
            return false;
        }
        let ds: Vec<f64> = (0..p).map(|j| self.r.column(j).norm() * scales[j]).collect();
        let (lo, hi) = ds
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        let positive = lo > 0.0 && hi.is_finite();
        if !positive {
            return false;
        }
        let bound = condition.sqrt() * hi / lo;
        bound < 0.1 / ((self.rows.max(p) as f64) * f64::EPSILON)
    }

    /// The rank verdict of [`rank_deficiency`] read from the factor.
    pub fn deficiency<M: CalibrationModel + ?Sized>(&self, model: &M) -> Option<RankDeficiency> {
        let layout = model.layout();
        let scales = layout.scales();
        let p = self.r.ncols();
        let mut r = self.r.clone();
        for (j, s) in scales.iter().enumerate().take(p) {
            r.column_mut(j).scale_mut(*s);
        }
        deficiency_of(r, self.rows, self.m, &layout.names())
    }
}

/// (σ_max/σ_min)² of singular values sorted largest first; ∞ when the last is 0 (or
/// there are none).
pub fn squared_condition(sv: &[f64]) -> f64 {
    let (smax, smin) = (sv.first().copied().unwrap_or(0.0), sv.last().copied().unwrap_or(0.0));
    if smin > 0.0 {
        (smax / smin).powi(2)
    } else {
        f64::INFINITY
    }
}

/// The numerical rank of the stacked, whitened and scaled Jacobian [J̃_1·S; …; J̃_m·S]
/// at `params`: singular values above max(m·d, p)·ε·σ_max (numpy's `matrix_rank`,
/// faer's habit of a tolerance scaled to the problem size), and the unidentifiable
/// directions (right singular vectors of the rest) as combinations of the layout's
/// names. `None` when every parameter is identified. Streamed ([`plan_factor`]).
pub fn rank_deficiency<M: CalibrationModel + ?Sized>(
    model: &M,
    plan: &Plan,
    params: &[f64],
    noise: Option<&ObservationNoise>,
) -> Option<RankDeficiency> {
    plan_factor(model, plan, params, noise, &AtomicBool::new(false))
        .ok()?
        .deficiency(model)
}

/// The verdict of a scaled factor R·S of `rows` stacked rows over `m` poses.
fn deficiency_of(r: DMatrix<f64>, rows: usize, m: usize, names: &[String]) -> Option<RankDeficiency> {
    let p = r.ncols();
    // The singular values alone first (the verdict of a full-rank plan, the usual
    // case, needs no vectors); the bidiagonal iteration computes the same values with
    // or without the vectors.
    let below = |sv: &DVector<f64>| -> Vec<usize> {
        let tol = (rows.max(p) as f64) * f64::EPSILON * sv.max();
        (0..p).filter(|&i| sv[i].is_nan() || sv[i] <= tol).collect()
    };
    if below(&r.singular_values_unordered()).is_empty() {
        return None;
    }
    let svd = r.svd(false, true);
    let v_t = svd.v_t.as_ref()?;
    let null = below(&svd.singular_values);
    if null.is_empty() {
        return None;
    }
    let unidentified = null
        .iter()
        .map(|&i| {
            let v = v_t.row(i);
            let big = v.amax();
            let mut terms: Vec<(String, f64)> = (0..p)
                .filter(|&j| v[j].abs() > 1e-6 * big.max(f64::MIN_POSITIVE))
                .map(|j| (names[j].clone(), v[j]))
                .collect();
            // A sign convention: the largest coefficient positive.
            if let Some(&(_, c)) = terms.iter().max_by(|a, b| a.1.abs().total_cmp(&b.1.abs())) {
                if c < 0.0 {
                    terms.iter_mut().for_each(|t| t.1 = -t.1);
                }
            }
            Combination { terms }
        })
        .collect();
    Some(RankDeficiency {
        m,
        observations: rows,
        params: p,
        rank: p - null.len(),
        unidentified,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The bound of [`PlanFactor::full_rank_by`] never contradicts the SVD's verdict:
    /// over random factors with columns scaled across eight decades and a column
    /// made nearly (or exactly) dependent on another, whenever the bound says "full
    /// rank" the verdict finds no null direction; and both kinds of case occur.
    #[test]
    fn the_full_rank_bound_never_contradicts_the_verdict() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let (p, rows) = (6, 30);
        let names: Vec<String> = (0..p).map(|j| format!("x{j}")).collect();
        let (mut proved, mut deficient) = (0, 0);
        for case in 0..400 {
            let mut a = DMatrix::from_fn(rows, p, |_, _| rng.random_range(-1.0f64..1.0));
            let gap = if case % 4 == 0 {
                0.0
            } else {
                10f64.powf(-rng.random_range(0.0..16.0))
            };
            let noise = DMatrix::from_fn(rows, 1, |_, _| rng.random_range(-1.0f64..1.0));
            let dependent = a.column(4) + noise.column(0) * gap;
            a.set_column(5, &dependent);
            for j in 0..p {
                let s = 10f64.powf(rng.random_range(-4.0..4.0));
                a.column_mut(j).scale_mut(s);
            }
            let factor = PlanFactor {
                r: a.qr().r(),
                rows,
                m: rows / 3,
                singular_noise: false,
            };
            let scales: Vec<f64> = (0..p).map(|_| 10f64.powf(rng.random_range(-3.0..3.0))).collect();
            let condition = factor.condition_number();
            let mut r = factor.r.clone();
            for (j, s) in scales.iter().enumerate() {
                r.column_mut(j).scale_mut(*s);
            }
            let verdict = deficiency_of(r, rows, factor.m, &names);
            if factor.full_rank_by(condition, &scales) {
                proved += 1;
                assert!(verdict.is_none(), "case {case}: the bound said full rank");
            }
            deficient += usize::from(verdict.is_some());
        }
        assert!(proved > 100 && deficient > 50, "{proved} proved, {deficient} deficient");
    }
}
