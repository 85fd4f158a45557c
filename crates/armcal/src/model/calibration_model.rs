//! The calibration model: what every generic algorithm of the library needs to know
//! about a robot, and nothing else.
//!
//! A model maps joint coordinates q (one per joint) and a parameter vector π (the
//! geometric errors, π = 0 the nominal robot) to an observation y = f(q, π) ∈ ℝ^d: the
//! end-effector's (x, y) for a planar arm (d = 2), a point (d = 3) or a pose (d = 6) for
//! a spatial one. The identification Jacobian ∂f/∂π is the J_i of eqs. (7)–(8) and the
//! joint Jacobian ∂f/∂q carries encoder noise into the observation. Written once against
//! this trait: the iterative, weighted and robust estimators, the real information
//! matrix and its D, A and E criteria, coordinate exchange, Monte Carlo and inverse
//! kinematics. The planar [`PlanarArm`](crate::model::planar::arm::PlanarArm) implements it (in
//! `planar.rs`) beside its own fast paths.

use nalgebra::{DMatrix, DMatrixViewMut};

use crate::model::joint::JointRange;

/// Poses per call of the whole Jacobian in the default
/// [`CalibrationModel::predict_many_with_jacobian_columns`]: the full Jacobian of these
/// poses stays in the second-level cache (tens of kilobytes for a few markers), and a
/// model's work on the parameters is shared by enough poses not to show (measured on
/// the UR5: 16 poses made a Monte Carlo trial of m = 60 7 % slower than one call, 64
/// as fast).
pub const CHUNK_POSES_OF_COLUMNS: usize = 64;

/// (sin x, cos x) of every coordinate x of `poses` (m poses back to back), for
/// [`CalibrationModel::predict_many_with_jacobian_trig`].
pub fn pose_trig(poses: &[f64]) -> Vec<(f64, f64)> {
    poses.iter().map(|x| x.sin_cos()).collect()
}

/// The poses of `poses`, n coordinates each and back to back, as the many-pose
/// methods of [`CalibrationModel`] take them: a non-empty slice shorter than one pose
/// is one pose without its optional coordinates (a payload the model fills in, as its
/// single-pose methods accept).
pub fn poses_of(poses: &[f64], n: usize) -> impl Iterator<Item = &[f64]> {
    let short = (!poses.is_empty() && poses.len() < n).then_some(poses);
    short.into_iter().chain(poses.chunks_exact(n.max(1)))
}

/// How a joint moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JointKind {
    /// It turns; its coordinate is an angle (rad), and a range of 2π is a full turn.
    #[default]
    Revolute,
    /// It slides; its coordinate is a length.
    Prismatic,
}

/// What a parameter measures, for units and scaling.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamKind {
    /// A length (the model's length unit).
    Length,
    /// An angle (rad).
    Angle,
    /// A dimensionless factor (a gear ratio or scale error).
    Ratio,
    /// A lumped compliance coefficient c_{J,L}: µrad of joint deflection per length
    /// unit of gravity lever (`model::spatial::compliance`).
    Compliance,
    /// A joint's compliance k_J: µrad of deflection per N·m of gravity torque
    /// (`model::spatial::compliance`: of the links' and the payload's torque with the
    /// links' masses, of the payload's alone in the lumped form).
    TorqueCompliance,
}

impl ParamKind {
    /// The unit, as outputs print it.
    pub fn unit(self) -> &'static str {
        match self {
            ParamKind::Length => "length",
            ParamKind::Angle => "rad",
            ParamKind::Ratio => "1",
            ParamKind::Compliance => "µrad/length",
            ParamKind::TorqueCompliance => "µrad/(N·m)",
        }
    }
}

/// One parameter of a model: its name, what it measures, and its scale.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    /// The name outputs use, e.g. "Δl2" or "Δθ1".
    pub name: String,
    /// What it measures.
    pub kind: ParamKind,
    /// The length that turns one unit of the parameter into a displacement of the
    /// observation: 1 for a length, the lever arm for an angle, the joint travel for a
    /// ratio. Scaled parameters s_j·π_j are commensurate, so the criteria and the
    /// step tolerance do not depend on units (the normalisation l_k·Δθ_k of §V).
    pub scale: f64,
}

/// The parameter vector's layout: names, kinds and scales, in the model's order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ParamLayout {
    /// The parameters, in order.
    pub params: Vec<Param>,
}

impl ParamLayout {
    /// Number of parameters p.
    pub fn len(&self) -> usize {
        self.params.len()
    }
    /// True when the model has no parameter.
    pub fn is_empty(&self) -> bool {
        self.params.is_empty()
    }
    /// The names, in order.
    pub fn names(&self) -> Vec<String> {
        self.params.iter().map(|p| p.name.clone()).collect()
    }
    /// The scales s_j, in order.
    pub fn scales(&self) -> Vec<f64> {
        self.params.iter().map(|p| p.scale).collect()
    }
}

/// ∂J/∂q_j by central differences of the identification Jacobian,
/// (J(q + h·e_j) − J(q − h·e_j))/(2h) with h = ε^{1/3}·max(1, |q_j|): error O(h²) from
/// truncation and O(ε/h) from rounding, both about ε^{2/3} ≈ 4·10⁻¹¹ relative to J
/// ([`CalibrationModel::param_jacobian_with_joint_derivatives`]; `out` is n·d × p). A
/// coordinate with levels (a payload) is an input chosen from its levels, never moved:
/// its rows are zero.
pub fn joint_derivatives_by_differences<M: CalibrationModel + ?Sized>(
    model: &M,
    q: &[f64],
    params: &[f64],
    mut out: DMatrixViewMut<'_, f64>,
) {
    let (d, p) = (model.obs_dim(), params.len());
    let (mut plus, mut minus) = (DMatrix::zeros(d, p), DMatrix::zeros(d, p));
    let mut shifted = q.to_vec();
    for j in 0..q.len().min(out.nrows() / d.max(1)) {
        let mut rows = out.rows_mut(j * d, d);
        if model.levels(j).is_some() {
            rows.fill(0.0);
            continue;
        }
        let h = f64::EPSILON.cbrt() * q[j].abs().max(1.0);
        shifted[j] = q[j] + h;
        model.param_jacobian(&shifted, params, plus.as_view_mut());
        shifted[j] = q[j] - h;
        model.param_jacobian(&shifted, params, minus.as_view_mut());
        shifted[j] = q[j];
        rows.copy_from(&((&plus - &minus) / (2.0 * h)));
    }
}

/// A robot as the generic algorithms see it (module documentation).
///
/// Every method is pure: no I/O, no interior state. `params` always has
/// [`CalibrationModel::layout`]`().len()` entries and `q` has one entry per joint.
pub trait CalibrationModel: Sync {
    /// The joints' ranges (rad for revolute joints, length units for prismatic ones).
    fn joints(&self) -> &[JointRange];

    /// The size d of one observation.
    fn obs_dim(&self) -> usize;

    /// The parameter layout.
    fn layout(&self) -> ParamLayout;

    /// A characteristic length of the robot (the planar arm's reach Σl_k), which scales
    /// the tolerances of the generic algorithms (faer's habit: tolerances scaled to
    /// the problem).
    fn length_scale(&self) -> f64;

    /// The observation f(q, π) into `out` (d entries).
    fn predict(&self, q: &[f64], params: &[f64], out: &mut [f64]);

    /// The identification Jacobian ∂f/∂π (d × p) at (q, π) into `out`; eqs. (7)–(8) for
    /// the planar arm.
    fn param_jacobian(&self, q: &[f64], params: &[f64], out: DMatrixViewMut<'_, f64>);

    /// f(q, π) into `f` and ∂f/∂π into `jacobian` at once: by default the two calls; a
    /// model whose evaluation shares work between them (one forward pass through a
    /// chain) overrides it.
    fn predict_with_jacobian(&self, q: &[f64], params: &[f64], f: &mut [f64], jacobian: DMatrixViewMut<'_, f64>) {
        self.predict(q, params, f);
        self.param_jacobian(q, params, jacobian);
    }

    /// f and ∂f/∂π at many poses for one parameter vector: `poses` holds m poses of n
    /// angles, back to back; pose i's d observations go to `f[i·d..(i+1)·d]` and its
    /// d Jacobian rows to rows i·d… of `jacobian` (m·d × p). By default
    /// [`predict_with_jacobian`](Self::predict_with_jacobian) pose by pose; a model
    /// with work that depends on π alone (the spatial arm's error frames E(δ), their
    /// sines and cosines) overrides it to do that work once.
    fn predict_many_with_jacobian(
        &self,
        poses: &[f64],
        params: &[f64],
        f: &mut [f64],
        mut jacobian: DMatrixViewMut<'_, f64>,
    ) {
        let (n, d) = (self.dof(), self.obs_dim());
        for (i, q) in poses_of(poses, n).enumerate() {
            self.predict_with_jacobian(q, params, &mut f[i * d..(i + 1) * d], jacobian.rows_mut(i * d, d));
        }
    }

    /// f at many poses for one parameter vector: `poses` holds m poses of n angles,
    /// back to back, and pose i's d observations go to `f[i·d..(i+1)·d]`. By default
    /// [`predict`](Self::predict) pose by pose; a model with work that depends on π
    /// alone overrides it to do that work once (as for
    /// [`predict_many_with_jacobian`](Self::predict_many_with_jacobian)).
    fn predict_many(&self, poses: &[f64], params: &[f64], f: &mut [f64]) {
        let (n, d) = (self.dof(), self.obs_dim());
        for (i, q) in poses_of(poses, n).enumerate() {
            self.predict(q, params, &mut f[i * d..(i + 1) * d]);
        }
    }

    /// f and the columns `columns` of ∂f/∂π at many poses: J·P with P the selection
    /// of the layout's columns `columns` (indices below p, increasing), the Jacobian of
    /// the model restricted to those parameters ([`Subset`](crate::model::subset::Subset)).
    /// `jacobian` is m·d × `columns.len()`, its column c holding ∂f/∂π_{columns\[c\]}.
    /// By default the whole Jacobian of [`CHUNK_POSES_OF_COLUMNS`] poses at a time,
    /// of which the columns are copied; a model that can write only the columns asked
    /// for (the spatial arm) overrides it.
    fn predict_many_with_jacobian_columns(
        &self,
        poses: &[f64],
        params: &[f64],
        columns: &[usize],
        f: &mut [f64],
        mut jacobian: DMatrixViewMut<'_, f64>,
    ) {
        let (n, d) = (self.dof().max(1), self.obs_dim());
        if poses.len() < n {
            // One pose without its optional coordinates (a payload the model fills in).
            let mut full = DMatrix::zeros(d, self.param_count());
            self.predict_with_jacobian(poses, params, f, full.as_view_mut());
            for (c, &k) in columns.iter().enumerate() {
                jacobian.column_mut(c).copy_from(&full.column(k));
            }
            return;
        }
        let chunk = CHUNK_POSES_OF_COLUMNS.min(poses.len() / n).max(1);
        let mut full = DMatrix::zeros(chunk * d, self.param_count());
        for (i, group) in poses.chunks(chunk * n).enumerate() {
            let rows = group.len() / n * d;
            let at = i * chunk * d;
            let mut view = full.rows_mut(0, rows);
            self.predict_many_with_jacobian(group, params, &mut f[at..at + rows], view.as_view_mut());
            for (c, &k) in columns.iter().enumerate() {
                jacobian
                    .view_mut((at, c), (rows, 1))
                    .copy_from(&view.view((0, k), (rows, 1)));
            }
        }
    }

    /// [`predict_many_with_jacobian_columns`](Self::predict_many_with_jacobian_columns)
    /// (every column, as [`predict_many_with_jacobian`](Self::predict_many_with_jacobian),
    /// when `columns` is `None`) for poses whose coordinates' sines and cosines are
    /// known: `trig[k] = (sin poses[k], cos poses[k])`, computed once for a plan that
    /// is evaluated again and again (the trials of a Monte Carlo, [`pose_trig`]). A
    /// model whose joints turn by a coordinate reads them there instead of computing
    /// them again, with the same result bit for bit; by default they are ignored.
    fn predict_many_with_jacobian_trig(
        &self,
        poses: &[f64],
        trig: &[(f64, f64)],
        params: &[f64],
        columns: Option<&[usize]>,
        f: &mut [f64],
        jacobian: DMatrixViewMut<'_, f64>,
    ) {
        let _ = trig;
        match columns {
            None => self.predict_many_with_jacobian(poses, params, f, jacobian),
            Some(columns) => self.predict_many_with_jacobian_columns(poses, params, columns, f, jacobian),
        }
    }

    /// The joint Jacobian ∂f/∂q (d × n) at (q, π) into `out`.
    fn joint_jacobian(&self, q: &[f64], params: &[f64], out: DMatrixViewMut<'_, f64>);

    /// The identification Jacobian J (d × p) into `jacobian` and its derivatives along
    /// the joint coordinates, ∂J/∂q_j = ∂²f/∂π∂q_j (d × p each) at (q, π), stacked into
    /// `derivatives` (n·d × p, rows j·d… for coordinate j): what the refinement's
    /// gradient of a design criterion needs (`design::refine`), from one walk of the
    /// chain. By default [`param_jacobian`](Self::param_jacobian) and central
    /// differences of it ([`joint_derivatives_by_differences`]); a model with the
    /// derivatives in closed form overrides it.
    fn param_jacobian_with_joint_derivatives(
        &self,
        q: &[f64],
        params: &[f64],
        jacobian: DMatrixViewMut<'_, f64>,
        derivatives: DMatrixViewMut<'_, f64>,
    ) {
        self.param_jacobian(q, params, jacobian);
        joint_derivatives_by_differences(self, q, params, derivatives)
    }

    /// The residual y ⊖ f of an observation `observed` against a prediction
    /// `predicted` into `out` (d entries): y − f for coordinates in a vector space,
    /// the default. A model whose observation holds a rotation returns its log-map
    /// error there, so that the residual is consistent with
    /// [`CalibrationModel::param_jacobian`]: f(π + δ) ⊖ f(π) = J·δ + O(‖δ‖²).
    fn residual(&self, observed: &[f64], predicted: &[f64], out: &mut [f64]) {
        for ((o, y), f) in out.iter_mut().zip(observed).zip(predicted) {
            *o = y - f;
        }
    }

    /// The observation f ⊕ δ displaced by a small error `delta` into `out`: f + δ by
    /// default, the inverse of [`CalibrationModel::residual`]:
    /// (f ⊕ δ) ⊖ f = δ. Virtual experiments add their noise with it.
    fn displace(&self, predicted: &[f64], delta: &[f64], out: &mut [f64]) {
        for ((o, f), e) in out.iter_mut().zip(predicted).zip(delta) {
            *o = f + e;
        }
    }

    /// How joint `j` (0-based) moves: revolute unless the model says otherwise.
    fn joint_kind(&self, j: usize) -> JointKind {
        let _ = j;
        JointKind::Revolute
    }

    /// The values coordinate `j` (0-based) may take when it is not a joint reading but
    /// an input the operator sets from a few choices (the payload of a pose, in kg:
    /// docs/theory.md §10): designs draw it from these values and never move it
    /// continuously, it has no encoder noise, and [`joint_jacobian`](Self::joint_jacobian)'s
    /// column for it is zero. `None` (the default) for a joint.
    fn levels(&self, j: usize) -> Option<&[f64]> {
        let _ = j;
        None
    }

    /// Whether the pose may be measured: inside the joint ranges by default; a model
    /// with a field of view narrows it.
    fn pose_allowed(&self, q: &[f64]) -> bool {
        q.len() == self.joints().len() && q.iter().zip(self.joints()).all(|(&a, r)| r.contains(a))
    }

    /// Number of joints n.
    fn dof(&self) -> usize {
        self.joints().len()
    }

    /// Number of parameters p.
    fn param_count(&self) -> usize {
        self.layout().len()
    }

    /// The layout's scales s_j alone (a model may skip building the names).
    fn scales(&self) -> Vec<f64> {
        self.layout().scales()
    }
}
