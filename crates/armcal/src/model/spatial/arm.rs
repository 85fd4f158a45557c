//! The spatial serial arm: a [`Chain`] with placement errors on every frame, observed
//! as marker points (d = 3 per marker) or as the full tool pose (d = 6). It implements
//! [`CalibrationModel`], so the generic estimators, designs, Monte Carlo and inverse
//! kinematics apply with no spatial branch.
//!
//! # The model
//! The readings q map to URDF angles θ = C·q ([`Coupling`]; C = I without one). With
//! every error group (docs/spatial.md "Error groups") the frame of the tool is
//!
//! T(q, π) = E(δ_base)·Π_j [O_j·E(δ_j)·M_j(θ_j + (C·δq)_j)]·T_tip·E(δ_tool),
//!
//! E(δ) of [`placement`]; marker k is observed at x_k = T(q, π)·(p_k + δp_k). A group
//! left out is the identity (δ = 0) and has no parameters: `errors = "placement"` is
//! base + placement + markers (or tool for a pose), `errors = "offsets"` the δq alone.
//! An offset δq_J is a reading's zero error, so it enters through C like the reading.
//! A compliant joint (`compliance`) turns by θ_j + (C·δq)_j + Δθ_j(q), its elastic
//! deflection under gravity, linear in the compliance coefficients (module
//! [`super::compliance`]).
//!
//! # The Jacobians
//! Let A be the frame just before an error frame E(δ) and F = A·E(δ) the frame just after,
//! with origin o_F, and x an observed point. A perturbation of
//! - dp moves x by R_A·e_i;
//! - φ_x turns the chain after F about the axis w = R_F·e_x through o_F;
//! - φ_y turns it about w = R_A·Rz(φ_z)·Ry(φ_y)·e_y; φ_z about w = R_A·e_z;
//!
//! so a rotation parameter's column is w × (x − o_F) for a position and w for the
//! orientation (a world-frame angular velocity). A revolute joint (or its offset)
//! turns about w = R_F·a_j, a prismatic one moves x by R_F·a_j: that is ∂f/∂θ_j, and a
//! reading's column (or its offset's) is ∂f/∂q_i = Σ_j ∂f/∂θ_j·C_ji.
//!
//! # Orientation
//! A pose observation is (t, ρ) with ρ = log R the rotation vector (the log map of
//! SO(3)). Residuals are (t_y − t_f, log(R_y·R_fᵀ)): the world-frame rotation error,
//! consistent with the angular-velocity rows of the Jacobian
//! ([`CalibrationModel::residual`]).

use nalgebra::{DMatrixViewMut, Point3, Rotation3, Vector3};

use crate::model::calibration_model::{
    joint_derivatives_by_differences, poses_of, CalibrationModel, JointKind, Param, ParamKind, ParamLayout,
};
use crate::model::joint::JointRange;
use crate::model::spatial::chain::{log_map, placement, Chain, Frame};
use crate::model::spatial::compliance::{Compliance, Lever, Levers, Payload, MAX_PAYLOAD_KG, MICRO};

/// What the device measures.
#[derive(Debug, Clone, PartialEq)]
pub enum Measure {
    /// The base-frame positions of markers fixed on the tip link (d = 3 per marker).
    Position {
        /// p_k: the markers' nominal positions in the tip frame (length unit).
        markers: Vec<Vector3<f64>>,
    },
    /// The tip frame's pose (d = 6: position, rotation vector).
    Pose,
}

/// Which geometric errors the model carries: a union of the groups of docs/spatial.md
/// "Error groups". The parameter vector holds the groups' blocks in this order: base (6),
/// placement (6 per moving joint), offsets (one per moving joint, in readings),
/// markers (3 per marker), tool (6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ErrorModel {
    /// E(δ_base) before the first joint.
    pub base: bool,
    /// E(δ_J) after every moving joint's origin (six per joint).
    pub placement: bool,
    /// δq_J per moving joint, added to the readings: θ = C·(q + δq).
    pub offsets: bool,
    /// δp_k per marker (position measurements).
    pub markers: bool,
    /// E(δ_tool) after the tip frame (before the markers of a position measurement).
    pub tool: bool,
}

impl ErrorModel {
    /// `errors = "offsets"`: one offset per moving joint.
    pub const OFFSETS: ErrorModel = ErrorModel {
        base: false,
        placement: false,
        offsets: true,
        markers: false,
        tool: false,
    };

    /// `errors = "placement"` (the default): the base, six per joint, and each marker
    /// (a position measurement) or the tool (a pose).
    pub fn placement(measure: &Measure) -> ErrorModel {
        let pose = *measure == Measure::Pose;
        ErrorModel {
            base: true,
            placement: true,
            offsets: false,
            markers: !pose,
            tool: pose,
        }
    }

    /// The groups' names, in the parameter vector's order.
    pub fn groups(&self) -> Vec<&'static str> {
        [
            (self.base, "base"),
            (self.placement, "placement"),
            (self.offsets, "offsets"),
            (self.markers, "markers"),
            (self.tool, "tool"),
        ]
        .into_iter()
        .filter_map(|(on, name)| on.then_some(name))
        .collect()
    }
}

/// Where each group's block starts in the parameter vector ([`ErrorModel`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Blocks {
    /// The base's six.
    pub base: Option<usize>,
    /// The joints' six each.
    pub placement: Option<usize>,
    /// The joints' offsets.
    pub offsets: Option<usize>,
    /// The markers' three each.
    pub markers: Option<usize>,
    /// The tool's six.
    pub tool: Option<usize>,
    /// The compliance coefficients (c_{J,L} or k_J), one per term (`Compliance::terms`).
    pub compliance: Option<usize>,
    /// The parameter count.
    pub len: usize,
}

/// One term of a joint coupling: θ_joint gains factor·q_plus.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CouplingTerm {
    /// The coupled joint (0-based).
    pub joint: usize,
    /// The joint whose reading is added (0-based).
    pub plus: usize,
    /// The factor (1 for FANUC's J2/J3 interaction).
    pub factor: f64,
}

/// Controller readings to URDF joint angles (docs/spatial.md "Joint readings"):
/// θ = C·q with C = I + Σ_t factor_t·e_joint·e_plusᵀ. A plan, a measurement and an
/// offset δq_J hold readings; the URDF's limits apply to θ.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Coupling {
    /// The terms (none: θ = q).
    pub terms: Vec<CouplingTerm>,
    /// The URDF's limits on θ, enforced beside the readings' box (`Chain::ranges`);
    /// unbounded for a continuous joint; empty without terms.
    pub angle_ranges: Vec<JointRange>,
}

impl Coupling {
    /// True when readings are the URDF's angles (no term).
    pub fn is_identity(&self) -> bool {
        self.terms.is_empty()
    }

    /// θ = C·q into `theta`.
    pub fn angles_into(&self, q: &[f64], theta: &mut Vec<f64>) {
        theta.clear();
        theta.extend_from_slice(q);
        for t in &self.terms {
            theta[t.joint] += t.factor * q[t.plus];
        }
    }

    /// θ = C·q.
    pub fn angles(&self, q: &[f64]) -> Vec<f64> {
        let mut theta = Vec::with_capacity(q.len());
        self.angles_into(q, &mut theta);
        theta
    }

    /// Columns ∂f/∂θ_j at `col + j` become ∂f/∂q_i = Σ_j ∂f/∂θ_j·C_ji, in place. Row
    /// by row, the θ columns are read into a buffer first (on the stack for up to 64
    /// joints: the Jacobian loop over poses allocates nothing).
    fn to_readings(&self, out: &mut DMatrixViewMut<'_, f64>, col: usize) {
        if self.terms.is_empty() {
            return;
        }
        let n = self.terms.iter().map(|t| t.joint.max(t.plus) + 1).max().unwrap_or(0);
        let mut stack = [0.0; 64];
        let mut heap = Vec::new();
        let theta: &mut [f64] = if n <= stack.len() {
            &mut stack[..n]
        } else {
            heap.resize(n, 0.0);
            &mut heap
        };
        for r in 0..out.nrows() {
            for (j, t) in theta.iter_mut().enumerate() {
                *t = out[(r, col + j)];
            }
            for t in &self.terms {
                out[(r, col + t.plus)] += t.factor * theta[t.joint];
            }
        }
    }

    /// The first joint j whose θ_j is outside the URDF's limits, with θ_j.
    pub fn violation(&self, q: &[f64]) -> Option<(usize, f64)> {
        if self.terms.is_empty() {
            return None;
        }
        let theta = self.angles(q);
        // A continuous joint's range is unbounded here.
        theta
            .iter()
            .zip(&self.angle_ranges)
            .position(|(&a, r)| !r.contains(a))
            .map(|j| (j, theta[j]))
    }
}

/// A box in the base frame that the measuring device sees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Box3 {
    /// [x_min, x_max].
    pub x: [f64; 2],
    /// [y_min, y_max].
    pub y: [f64; 2],
    /// [z_min, z_max].
    pub z: [f64; 2],
}

impl Box3 {
    /// True when `p` lies in the box.
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        let inside = |v: f64, r: [f64; 2]| v >= r[0] && v <= r[1];
        inside(p.x, self.x) && inside(p.y, self.y) && inside(p.z, self.z)
    }
}

/// A spatial serial arm and how it is observed (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct SpatialArm {
    /// The kinematic chain, in the length unit; its ranges are the readings' box.
    pub chain: Chain,
    /// What is measured.
    pub measure: Measure,
    /// Which errors are modelled.
    pub errors: ErrorModel,
    /// The box the device sees, if any: every marker (or the tip) must lie in it.
    pub region: Option<Box3>,
    /// Readings to URDF angles (none: the readings are the angles).
    pub coupling: Coupling,
    /// The compliant joints (none: a rigid arm).
    pub compliance: Compliance,
}

impl SpatialArm {
    /// Checks a plan against the arm: n joints per pose, finite, within the readings'
    /// ranges and, under a coupling, the URDF's limits on θ, at least one pose.
    pub fn check_plan(&self, plan: &crate::model::plan::Plan) -> Result<(), crate::error::DataError> {
        use crate::error::DataError;
        if plan.m() == 0 {
            return Err(DataError::Empty);
        }
        let shown = |j: usize, x: f64| {
            if self.joint_kind(j) == JointKind::Revolute {
                x.to_degrees()
            } else {
                x
            }
        };
        for (i, q) in plan.poses().enumerate() {
            if q.len() != self.dof() {
                return Err(DataError::PoseWidth {
                    pose: i + 1,
                    expected: self.dof(),
                    found: q.len(),
                });
            }
            if let Some(&m) = q.get(self.n()) {
                if !(0.0..=MAX_PAYLOAD_KG).contains(&m) {
                    return Err(DataError::BadPayload {
                        pose: i + 1,
                        coordinate: self.n() + 1,
                        value: m,
                    });
                }
            }
            for (j, (&v, r)) in q.iter().zip(&self.chain.ranges).take(self.n()).enumerate() {
                if !r.contains(v) {
                    return Err(DataError::OutsideLimits {
                        pose: i + 1,
                        joint: j + 1,
                        value_deg: shown(j, v),
                        min_deg: shown(j, r.min),
                        max_deg: shown(j, r.max),
                    });
                }
            }
            if let Some((j, theta)) = self.coupling.violation(q) {
                let r = self.coupling.angle_ranges[j];
                return Err(DataError::CoupledOutsideLimits {
                    pose: i + 1,
                    joint: j + 1,
                    value_deg: shown(j, theta),
                    min_deg: shown(j, r.min),
                    max_deg: shown(j, r.max),
                });
            }
        }
        Ok(())
    }

    /// The full parameter vector from (name, value) pairs in output units (degrees for
    /// angles); absent names are zero.
    pub fn params_from_names(&self, values: &[(String, f64)]) -> Result<Vec<f64>, crate::error::DataError> {
        let layout = self.layout();
        let mut params = vec![0.0; layout.len()];
        for (name, v) in values {
            let Some(j) = layout.params.iter().position(|p| &p.name == name) else {
                return Err(crate::error::DataError::unknown_parameter(name, &layout.names()));
            };
            params[j] = if layout.params[j].kind == ParamKind::Angle {
                v.to_radians()
            } else {
                *v
            };
        }
        Ok(params)
    }
}

impl SpatialArm {
    /// The payload, when some joint is compliant: then every pose has one more
    /// coordinate than the arm has joints, its payload in kg (docs/theory.md §10).
    pub fn payload(&self) -> Option<&Payload> {
        (!self.compliance.is_empty()).then_some(&self.compliance.weight.payload)
    }

    /// The arm whose designs choose each pose's payload among `levels` (kg; sorted and
    /// made distinct here): `plan --payloads`. The payload coordinate's range becomes
    /// [min, max] of the levels.
    pub fn with_payload_levels(&self, levels: &[f64]) -> Result<SpatialArm, crate::error::ArmError> {
        use crate::error::ArmError;
        if self.payload().is_none() {
            return Err(ArmError::PayloadWithoutCompliance);
        }
        let mut sorted = levels.to_vec();
        if sorted.is_empty() || sorted.iter().any(|m| !(0.0..=MAX_PAYLOAD_KG).contains(m)) {
            return Err(ArmError::BadPayloads {
                found: sorted.iter().copied().find(|m| !(0.0..=MAX_PAYLOAD_KG).contains(m)),
            });
        }
        sorted.sort_by(f64::total_cmp);
        sorted.dedup();
        let mut arm = self.clone();
        arm.set_payload_levels(sorted);
        Ok(arm)
    }

    /// Sets the payload's levels (sorted, distinct, in range) and its coordinate's
    /// range in `chain.ranges[n]`; nothing for a rigid arm.
    pub(crate) fn set_payload_levels(&mut self, levels: Vec<f64>) {
        let n = self.n();
        if self.compliance.is_empty() {
            return;
        }
        let payload = &mut self.compliance.weight.payload;
        let range = JointRange {
            min: levels.first().copied().unwrap_or(payload.mass),
            max: levels.last().copied().unwrap_or(payload.mass),
        };
        payload.levels = levels;
        self.chain.ranges.truncate(n);
        self.chain.ranges.push(range);
    }
}

/// The frames around one error site: A before E(δ), F after it.
#[derive(Clone, Copy)]
struct Site {
    before: Frame,
    after: Frame,
}

/// One error site's frame E(δ) and the local axis Rz(φ_z)·Ry(φ_y)·e_y of its φ_y
/// column (module docs).
#[derive(Clone, Copy)]
struct ErrorFrame {
    frame: Frame,
    /// δ = 0: E(δ) is the identity, and a walk skips its product.
    identity: bool,
    y_axis: Vector3<f64>,
}

impl ErrorFrame {
    fn of(d: &[f64]) -> ErrorFrame {
        let y_axis = if d[4] == 0.0 && d[5] == 0.0 {
            Vector3::y()
        } else {
            (Rotation3::from_axis_angle(&Vector3::z_axis(), d[5])
                * Rotation3::from_axis_angle(&Vector3::y_axis(), d[4]))
            .matrix()
            .column(1)
            .into_owned()
        };
        ErrorFrame {
            frame: placement(d),
            identity: d.iter().all(|v| *v == 0.0),
            y_axis,
        }
    }
}

/// What an evaluation needs of π alone, computed once per parameter vector: the error
/// frames of the base, the joints and the tool, and the offsets in URDF angles C·δq.
struct ErrorFrames {
    base: Option<ErrorFrame>,
    joints: Vec<ErrorFrame>,
    tool: Option<ErrorFrame>,
    offsets: Vec<f64>,
    /// The compliance coefficients, c_{J,L} or k_J (empty for a rigid arm).
    compliance: Vec<f64>,
    /// The markers in the tip frame with their errors, p_k + δp_k (none for a pose).
    markers: Vec<Point3<f64>>,
}

/// The frames of one evaluation of the chain.
struct Walk {
    /// The base, then one per joint (F_j is the frame the joint's axis lives in).
    sites: Vec<Site>,
    /// The tool site (tool errors).
    tool: Option<Site>,
    /// T(q, π).
    end: Frame,
    /// θ = C·q.
    theta: Vec<f64>,
    /// The levers h_{J,L}(θ) of the compliance's terms (empty for a rigid arm).
    levers: Levers,
    /// Δθ per joint (empty for a rigid arm).
    deflection: Vec<f64>,
    /// The previous pose's θ, while the next one's frames are made.
    previous: Vec<f64>,
}

impl SpatialArm {
    /// Number of moving joints n.
    pub fn n(&self) -> usize {
        self.chain.joints.len()
    }

    /// Number of markers (0 for a pose measurement).
    pub fn markers(&self) -> usize {
        match &self.measure {
            Measure::Position { markers } => markers.len(),
            Measure::Pose => 0,
        }
    }

    /// Where each error group's block starts ([`ErrorModel`]).
    pub fn error_blocks(&self) -> Blocks {
        let mut at = 0;
        let mut block = |on: bool, size: usize| {
            on.then(|| {
                at += size;
                at - size
            })
        };
        let e = self.errors;
        let base = block(e.base, 6);
        let placement = block(e.placement, 6 * self.n());
        let offsets = block(e.offsets, self.n());
        let markers = block(e.markers, 3 * self.markers());
        let tool = block(e.tool, 6);
        let terms = self.compliance.count(self.n());
        let compliance = block(terms > 0, terms);
        Blocks {
            base,
            placement,
            offsets,
            markers,
            tool,
            compliance,
            len: at,
        }
    }

    /// The arm seen at marker k alone (a position measurement; the arm itself
    /// otherwise), and π in its terms: every group's block as it is, of the markers'
    /// only marker k's δp_k.
    pub fn one_marker(&self, k: usize, params: &[f64]) -> (SpatialArm, Vec<f64>) {
        let Measure::Position { markers } = &self.measure else {
            return (self.clone(), params.to_vec());
        };
        let mut view = self.clone();
        view.measure = Measure::Position {
            markers: vec![markers[k]],
        };
        let (from, to) = (self.error_blocks(), view.error_blocks());
        let mut out = vec![0.0; to.len];
        let n = self.n();
        let copy = |out: &mut Vec<f64>, a: Option<usize>, b: Option<usize>, len: usize| {
            if let (Some(a), Some(b)) = (a, b) {
                out[b..b + len].copy_from_slice(&params[a..a + len]);
            }
        };
        copy(&mut out, from.base, to.base, 6);
        copy(&mut out, from.placement, to.placement, 6 * n);
        copy(&mut out, from.offsets, to.offsets, n);
        copy(&mut out, from.markers.map(|m| m + 3 * k), to.markers, 3);
        copy(&mut out, from.tool, to.tool, 6);
        copy(&mut out, from.compliance, to.compliance, self.compliance.count(n));
        (view, out)
    }

    /// The parameters of [`CalibrationModel::layout`] group by group, their names made
    /// only when `named` (else empty, which allocates nothing).
    fn parameters(&self, named: bool) -> ParamLayout {
        let name = |make: &dyn Fn() -> String| if named { make() } else { String::new() };
        let scale = self.length_scale();
        let b = self.error_blocks();
        let mut params = Vec::with_capacity(b.len);
        let six = |site: &str, params: &mut Vec<Param>| {
            for (axis, kind) in [
                ("px", ParamKind::Length),
                ("py", ParamKind::Length),
                ("pz", ParamKind::Length),
                ("phix", ParamKind::Angle),
                ("phiy", ParamKind::Angle),
                ("phiz", ParamKind::Angle),
            ] {
                params.push(Param {
                    name: name(&|| format!("d_{axis}_{site}")),
                    kind,
                    scale: if kind == ParamKind::Length { 1.0 } else { scale },
                });
            }
        };
        if b.base.is_some() {
            six("base", &mut params);
        }
        if b.placement.is_some() {
            for j in &self.chain.joints {
                six(&j.name, &mut params);
            }
        }
        if b.offsets.is_some() {
            for j in &self.chain.joints {
                let (kind, s) = match j.kind {
                    JointKind::Revolute => (ParamKind::Angle, scale),
                    JointKind::Prismatic => (ParamKind::Length, 1.0),
                };
                params.push(Param {
                    name: name(&|| format!("d_q_{}", j.name)),
                    kind,
                    scale: s,
                });
            }
        }
        if b.markers.is_some() {
            for k in 1..=self.markers() {
                for axis in ["px", "py", "pz"] {
                    params.push(Param {
                        name: name(&|| format!("d_{axis}_marker{k}")),
                        kind: ParamKind::Length,
                        scale: 1.0,
                    });
                }
            }
        }
        if b.tool.is_some() {
            six("tool", &mut params);
        }
        if b.compliance.is_some() {
            for (j, l) in self.compliance.terms(self.n()) {
                let joint = &self.chain.joints[j].name;
                params.push(match l {
                    // Δθ = 10⁻⁶·k·τ: k moves a point by about 10⁻⁶·k·τ_typ·s.
                    Lever::Torque => Param {
                        name: name(&|| format!("k_{joint}")),
                        kind: ParamKind::TorqueCompliance,
                        scale: (MICRO * self.compliance.typical_torque(j, scale) * scale).max(f64::MIN_POSITIVE),
                    },
                    // Δθ = 10⁻⁶·c·h with h up to the reach: c moves a point by about 10⁻⁶·c·s².
                    Lever::Frame(l) => {
                        let frame = self.chain.joints.get(l).map_or("tip", |f| f.name.as_str());
                        Param {
                            name: name(&|| format!("c_{joint}_{frame}")),
                            kind: ParamKind::Compliance,
                            scale: MICRO * scale * scale,
                        }
                    }
                });
            }
        }
        ParamLayout { params }
    }

    /// The parameter names of docs/spatial.md ("Files", errors), group by group:
    /// `d_px_base` … `d_phiz_base`, `d_px_J` … `d_phiz_J` per joint J, `d_q_J`,
    /// `d_px_marker{k}` …, `d_px_tool` ….
    pub fn param_names(&self) -> Vec<String> {
        self.layout().names()
    }

    /// The error frames of π.
    fn error_frames(&self, params: &[f64]) -> ErrorFrames {
        let b = self.error_blocks();
        let site = |o: usize| ErrorFrame::of(&params[o..o + 6]);
        let offsets = match b.offsets {
            Some(o) => self.coupling.angles(&params[o..o + self.n()]),
            None => vec![],
        };
        ErrorFrames {
            base: b.base.map(site),
            joints: b
                .placement
                .map_or_else(Vec::new, |o| (0..self.n()).map(|j| site(o + 6 * j)).collect()),
            tool: b.tool.map(site),
            offsets,
            compliance: b.compliance.map_or_else(Vec::new, |o| params[o..b.len].to_vec()),
            markers: match &self.measure {
                Measure::Position { markers } => markers
                    .iter()
                    .enumerate()
                    .map(|(k, &p)| {
                        let p = match b.markers.map(|o| o + 3 * k) {
                            Some(o) => p + Vector3::new(params[o], params[o + 1], params[o + 2]),
                            None => p,
                        };
                        Point3::from(p)
                    })
                    .collect(),
                Measure::Pose => vec![],
            },
        }
    }

    fn walk(&self, q: &[f64], params: &[f64]) -> Walk {
        self.walk_with(q, &self.error_frames(params))
    }

    /// The frames of the chain at q, with the error frames of π precomputed.
    fn walk_with(&self, q: &[f64], errors: &ErrorFrames) -> Walk {
        let mut walk = self.empty_walk();
        self.walk_into(q, None, errors, &mut walk);
        walk
    }

    /// A walk with no pose in it yet, for [`walk_into`](Self::walk_into).
    fn empty_walk(&self) -> Walk {
        Walk {
            sites: Vec::with_capacity(self.n() + 1),
            tool: None,
            end: Frame::identity(),
            theta: Vec::with_capacity(self.n()),
            levers: Levers::default(),
            deflection: Vec::new(),
            previous: Vec::with_capacity(self.n()),
        }
    }

    /// [`walk_with`](Self::walk_with) into a reused walk (the loop over a plan's poses).
    ///
    /// A walk that holds the previous pose of a rigid arm keeps that pose's sites
    /// before the first joint whose angle θ_j changed: the frames up to joint j's own
    /// site depend on θ_0 … θ_{j−1} alone, so they are the same numbers (the
    /// candidates of one coordinate of an exchange share all of them before it).
    /// `trig`, when given, holds (sin q_i, cos q_i) of the pose's coordinates: a joint
    /// that turns by its coordinate alone (θ_j = q_j, no offset or deflection) reads
    /// them ([`ChainJoint::after_turned`]).
    fn walk_into(&self, q: &[f64], trig: Option<&[(f64, f64)]>, errors: &ErrorFrames, walk: &mut Walk) {
        let n = self.n();
        let held = self.compliance.is_empty() && n > 0 && walk.sites.len() == n + 1 && walk.theta.len() == n;
        std::mem::swap(&mut walk.theta, &mut walk.previous);
        self.coupling.angles_into(&q[..n.min(q.len())], &mut walk.theta);
        if !self.compliance.is_empty() {
            self.compliance
                .levers_into(&self.chain, &walk.theta, self.payload_of(q), false, &mut walk.levers);
            self.compliance
                .deflections_into(self.n(), &errors.compliance, &walk.levers.h, &mut walk.deflection);
        }
        let (theta, deflection) = (&walk.theta, &walk.deflection);
        let angle = |j: usize| {
            theta[j] + errors.offsets.get(j).copied().unwrap_or(0.0) + deflection.get(j).copied().unwrap_or(0.0)
        };
        // (sin, cos) of joint j's angle a when the pose's trig holds them: a = q_j
        // (a non-zero a equal to q_j is q_j bit for bit).
        let turned = |j: usize, a: f64| {
            trig.and_then(|t| t.get(j))
                .copied()
                .filter(|_| a != 0.0 && q.get(j) == Some(&a))
        };
        let sites = &mut walk.sites;
        let (first, mut t) = if held {
            // θ_0 … θ_{k−1} unchanged: the sites of joints 0 … k are kept, and the walk
            // goes on from joint k's motion.
            let k = theta
                .iter()
                .zip(&walk.previous)
                .take_while(|(a, b)| a == b)
                .count()
                .min(n - 1);
            sites.truncate(k + 2);
            let a = angle(k);
            (
                k + 1,
                self.chain.joints[k].after_turned(&sites[k + 1].after, a, turned(k, a)),
            )
        } else {
            sites.clear();
            let base = Frame::identity();
            match &errors.base {
                Some(e) => {
                    sites.push(Site {
                        before: base,
                        after: e.frame,
                    });
                    (0, e.frame)
                }
                None => {
                    sites.push(Site {
                        before: base,
                        after: base,
                    });
                    (0, base)
                }
            }
        };
        for (j, joint) in self.chain.joints.iter().enumerate().skip(first) {
            let before = t * joint.origin;
            let after = match errors.joints.get(j) {
                Some(e) if !e.identity => before * e.frame,
                _ => before,
            };
            sites.push(Site { before, after });
            let a = angle(j);
            t = joint.after_turned(&after, a, turned(j, a));
        }
        t *= self.chain.tip;
        walk.tool = errors.tool.as_ref().map(|e| Site {
            before: t,
            after: t * e.frame,
        });
        if let Some(tool) = &walk.tool {
            t = tool.after;
        }
        walk.end = t;
    }

    /// Whether the observed points of the nominal arm (π = 0) at readings q lie in
    /// `region`: the frames of [`walk_with`](Self::walk_with) at π = 0, T = O_1·M_1(θ_1)·…
    /// ·O_n·M_n(θ_n)·T_tip with θ = C·q, without its buffers or its error frames
    /// (identities at π = 0, as the deflections of a compliant arm are zero). The
    /// numbers are the walk's up to the sign of a zero, which no comparison sees (a
    /// test checks the end frame against the walk's). The region test of every pose of
    /// an exchange under a field of view.
    fn nominal_points_in(&self, q: &[f64], region: &Box3) -> bool {
        let t = self.nominal_end(q);
        match &self.measure {
            Measure::Position { markers } => markers.iter().all(|p| region.contains(&(t * Point3::from(*p)).coords)),
            Measure::Pose => region.contains(&t.translation.vector),
        }
    }

    /// T(q, 0), as [`nominal_points_in`](Self::nominal_points_in) makes it.
    fn nominal_end(&self, q: &[f64]) -> Frame {
        let mut t = Frame::identity();
        for (j, joint) in self.chain.joints.iter().enumerate() {
            // θ_j = q_j + Σ factor·q_plus over the terms of joint j, in the terms' order
            // (`Coupling::angles_into`), and + 0.0 as the walk adds the zero offset.
            let theta = self
                .coupling
                .terms
                .iter()
                .filter(|t| t.joint == j)
                .fold(q[j], |a, t| a + t.factor * q[t.plus]);
            t = joint.after(&(t * joint.origin), theta + 0.0);
        }
        t * self.chain.tip
    }

    /// The payload (kg) of pose q: its last coordinate, when the arm has one.
    fn payload_of(&self, q: &[f64]) -> f64 {
        match self.payload() {
            Some(p) => q.get(self.n()).copied().unwrap_or(p.mass),
            None => 0.0,
        }
    }

    /// The end frame T(q, π) (module docs).
    pub fn end_frame(&self, q: &[f64], params: &[f64]) -> Frame {
        self.walk(q, params).end
    }

    /// The observed points: marker k at x_k = T·(p_k + δp_k) in the base frame, or
    /// the tip's origin for a pose.
    fn points(&self, end: &Frame, errors: &ErrorFrames) -> Vec<Vector3<f64>> {
        let mut points = Vec::with_capacity(self.markers().max(1));
        self.points_into(end, errors, &mut points);
        points
    }

    /// [`points`](Self::points) into a reused buffer.
    fn points_into(&self, end: &Frame, errors: &ErrorFrames, points: &mut Vec<Vector3<f64>>) {
        points.clear();
        match &self.measure {
            Measure::Position { .. } => points.extend(errors.markers.iter().map(|p| (end * p).coords)),
            Measure::Pose => points.push(end.translation.vector),
        }
    }

    /// The observation of the end frame from its observed points
    /// ([`points_into`](Self::points_into)): the markers' positions, or the pose.
    fn observe(&self, end: &Frame, points: &[Vector3<f64>], out: &mut [f64]) {
        match &self.measure {
            Measure::Position { .. } => {
                for (k, x) in points.iter().enumerate() {
                    out[3 * k..3 * k + 3].copy_from_slice(x.as_slice());
                }
            }
            Measure::Pose => {
                out[..3].copy_from_slice(end.translation.vector.as_slice());
                out[3..6].copy_from_slice(log_map(&end.rotation).as_slice());
            }
        }
    }

    /// ∂f/∂π from the frames of one walk (module docs), group by group: the columns
    /// `columns` asks for, each written whole (every row, zeros included), so `out`
    /// needs no clearing.
    fn jacobian_of(
        &self,
        walk: &Walk,
        errors: &ErrorFrames,
        points: &[Vector3<f64>],
        theta_columns: &mut Option<nalgebra::DMatrix<f64>>,
        columns: Columns<'_>,
        out: &mut DMatrixViewMut<'_, f64>,
    ) {
        let b = self.error_blocks();
        if let (Some(col), Some(e)) = (b.base, &errors.base) {
            self.site_columns(&walk.sites[0], &e.y_axis, points, columns, out, col);
        }
        if let Some(col) = b.placement {
            for (j, e) in errors.joints.iter().enumerate() {
                self.site_columns(&walk.sites[j + 1], &e.y_axis, points, columns, out, col + 6 * j);
            }
        }
        if let Some(col) = b.offsets {
            if self.coupling.is_identity() {
                for j in 0..self.n() {
                    if let Some(c) = columns.at(col + j) {
                        self.joint_column(j, &walk.sites[j + 1], points, out, c);
                    }
                }
            } else {
                // A reading's column mixes the θ columns: all of them into the scratch
                // matrix, mixed there, then the columns asked for copied out.
                let (d, n) = (out.nrows(), self.n());
                let mut theta = theta_columns
                    .get_or_insert_with(|| nalgebra::DMatrix::zeros(d, n))
                    .as_view_mut();
                for j in 0..n {
                    self.joint_column(j, &walk.sites[j + 1], points, &mut theta, j);
                }
                self.coupling.to_readings(&mut theta, 0);
                for j in 0..n {
                    if let Some(c) = columns.at(col + j) {
                        out.column_mut(c).copy_from(&theta.column(j));
                    }
                }
            }
        }
        if let (Some(col), Measure::Position { markers }) = (b.markers, &self.measure) {
            let r = walk.end.rotation.matrix();
            for k in 0..markers.len() {
                for i in 0..3 {
                    if let Some(c) = columns.at(col + 3 * k + i) {
                        let mut column = out.column_mut(c);
                        column.fill(0.0);
                        for row in 0..3 {
                            column[3 * k + row] = r[(row, i)];
                        }
                    }
                }
            }
        }
        if let (Some(col), Some(tool), Some(e)) = (b.tool, &walk.tool, &errors.tool) {
            self.site_columns(tool, &e.y_axis, points, columns, out, col);
        }
        if let Some(col) = b.compliance {
            // ∂f/∂c_{J,L} = ∂f/∂θ_J · 10⁻⁶·h_{J,L}.
            for (t, j) in self.compliance.owners(self.n()).enumerate() {
                if let Some(c) = columns.at(col + t) {
                    self.joint_column(j, &walk.sites[j + 1], points, out, c);
                    out.column_mut(c).scale_mut(MICRO * walk.levers.h[t]);
                }
            }
        }
    }

    /// Writes the columns of one placement error site (module docs) whose layout
    /// indices start at `col`, those of them `columns` asks for; `y_axis` is the
    /// site's Rz(φ_z)·Ry(φ_y)·e_y.
    fn site_columns(
        &self,
        site: &Site,
        y_axis: &Vector3<f64>,
        points: &[Vector3<f64>],
        columns: Columns<'_>,
        out: &mut DMatrixViewMut<'_, f64>,
        col: usize,
    ) {
        let ra = site.before.rotation.matrix();
        let pose = self.measure == Measure::Pose;
        for i in 0..3 {
            let Some(c) = columns.at(col + i) else { continue };
            let mut column = out.column_mut(c);
            let column = column.as_mut_slice();
            let a = [ra[(0, i)], ra[(1, i)], ra[(2, i)]];
            for k in 0..points.len() {
                column[3 * k..3 * k + 3].copy_from_slice(&a);
            }
            if pose {
                column[3..6].fill(0.0);
            }
        }
        let o = site.after.translation.vector;
        for i in 0..3 {
            let Some(c) = columns.at(col + 3 + i) else { continue };
            let w = match i {
                0 => site.after.rotation.matrix().column(0).into_owned(),
                1 => ra * y_axis,
                _ => ra.column(2).into_owned(),
            };
            write_turn(out.column_mut(c).as_mut_slice(), &w, &o, points, pose);
        }
    }

    /// Writes the column ∂f/∂θ_j of joint j's motion (its angle or its offset) into
    /// column `col` of `out`, every row.
    fn joint_column(
        &self,
        j: usize,
        site: &Site,
        points: &[Vector3<f64>],
        out: &mut DMatrixViewMut<'_, f64>,
        col: usize,
    ) {
        let joint = &self.chain.joints[j];
        let w = site.after.rotation * joint.axis.into_inner();
        let o = site.after.translation.vector;
        let pose = self.measure == Measure::Pose;
        let mut column = out.column_mut(col);
        let column = column.as_mut_slice();
        match joint.kind {
            JointKind::Revolute => write_turn(column, &w, &o, points, pose),
            JointKind::Prismatic => {
                for k in 0..points.len() {
                    column[3 * k..3 * k + 3].copy_from_slice(w.as_slice());
                }
                if pose {
                    column[3..6].fill(0.0);
                }
            }
        }
    }

    /// ∂J/∂θ_l into `out` (d × p) from one walk, its whole Jacobian `jac` and its
    /// columns ∂f/∂θ (`theta`, d × n, used with the offsets' group): the
    /// columns are made of vectors tied to one site of the chain, reached after J_s
    /// joints (the base 0, joint j's site and its θ_j column j, the tool and the
    /// markers n). A turn of an earlier joint (l < J_s) turns the whole column,
    /// ∂c = w_l × c block by block (w_l, o_l joint l's axis and origin in the base
    /// frame); a turn of a later one moves the observed points alone,
    /// ∂x = w_l × (x − o_l), so a turn column w × (x − o) gains w × ∂x and a
    /// translation column nothing. A slide of joint l (∂x = w_l) translates what comes
    /// after it: nothing for an earlier joint, w × w_l for a later one.
    fn theta_derivative(
        &self,
        l: usize,
        walk: &Walk,
        errors: &ErrorFrames,
        points: &[Vector3<f64>],
        jac: &nalgebra::DMatrix<f64>,
        theta: &nalgebra::DMatrix<f64>,
        out: &mut nalgebra::DMatrix<f64>,
    ) {
        let b = self.error_blocks();
        let d = jac.nrows();
        let joint = &self.chain.joints[l];
        let wl = walk.sites[l + 1].after.rotation * joint.axis.into_inner();
        let ol = walk.sites[l + 1].after.translation.vector;
        let turns = joint.kind == JointKind::Revolute;
        out.fill(0.0);
        let put = |out: &mut nalgebra::DMatrix<f64>, row: usize, col: usize, v: &Vector3<f64>| {
            for i in 0..3 {
                out[(row + i, col)] = v[i];
            }
        };
        // ∂c = w_l × c, block by block (a slide turns nothing).
        let turned = |src: &nalgebra::DMatrix<f64>, from: usize, out: &mut nalgebra::DMatrix<f64>, to: usize| {
            if turns {
                for k in 0..d / 3 {
                    let v = Vector3::new(src[(3 * k, from)], src[(3 * k + 1, from)], src[(3 * k + 2, from)]);
                    put(out, 3 * k, to, &wl.cross(&v));
                }
            }
        };
        // ∂c = w × ∂x at each observed point.
        let moved = |w: &Vector3<f64>, out: &mut nalgebra::DMatrix<f64>, to: usize| {
            for (k, x) in points.iter().enumerate() {
                let dx = if turns { wl.cross(&(x - ol)) } else { wl };
                put(out, 3 * k, to, &w.cross(&dx));
            }
        };
        let site = |s: &Site, y_axis: &Vector3<f64>, at: usize, col: usize, out: &mut nalgebra::DMatrix<f64>| {
            if l < at {
                for i in 0..6 {
                    turned(jac, col + i, out, col + i);
                }
            } else {
                let ra = s.before.rotation.matrix();
                for i in 0..3 {
                    let w = match i {
                        0 => s.after.rotation.matrix().column(0).into_owned(),
                        1 => ra * y_axis,
                        _ => ra.column(2).into_owned(),
                    };
                    moved(&w, out, col + 3 + i);
                }
            }
        };
        if let (Some(col), Some(e)) = (b.base, &errors.base) {
            site(&walk.sites[0], &e.y_axis, 0, col, out);
        }
        if let Some(col) = b.placement {
            for (j, e) in errors.joints.iter().enumerate() {
                site(&walk.sites[j + 1], &e.y_axis, j, col + 6 * j, out);
            }
        }
        if let Some(col) = b.offsets {
            // The θ columns and their derivatives, then mixed into the readings'
            // columns as the Jacobian's are (C is constant).
            let n = self.n();
            let mut dtheta = nalgebra::DMatrix::zeros(d, n);
            for j in 0..n {
                if l < j {
                    turned(theta, j, &mut dtheta, j);
                } else if self.chain.joints[j].kind == JointKind::Revolute {
                    let wj = walk.sites[j + 1].after.rotation * self.chain.joints[j].axis.into_inner();
                    moved(&wj, &mut dtheta, j);
                }
            }
            self.coupling.to_readings(&mut dtheta.as_view_mut(), 0);
            out.columns_mut(col, n).copy_from(&dtheta);
        }
        if let (Some(col), Measure::Position { markers }) = (b.markers, &self.measure) {
            for c in col..col + 3 * markers.len() {
                turned(jac, c, out, c);
            }
        }
        if let (Some(col), Some(_)) = (b.tool, &walk.tool) {
            for c in col..col + 6 {
                turned(jac, c, out, c);
            }
        }
    }

    /// f and the columns of ∂f/∂π that `columns` asks for at every pose of `poses`
    /// (pose i's d observations and rows at i·d), the error frames of π computed once;
    /// without `jacobian`, f alone.
    ///
    /// `trig`, when given, holds (sin, cos) of every coordinate of the poses, back to
    /// back as they are ([`pose_trig`](crate::model::calibration_model::pose_trig)).
    fn evaluate_poses<'q>(
        &self,
        poses: impl IntoIterator<Item = &'q [f64]>,
        trig: Option<&[(f64, f64)]>,
        params: &[f64],
        columns: Columns<'_>,
        f: &mut [f64],
        mut jacobian: Option<&mut DMatrixViewMut<'_, f64>>,
    ) {
        let d = self.obs_dim();
        let errors = self.error_frames(params);
        let mut walk: Option<Walk> = None;
        let mut scratch = Scratch::default();
        let mut at = 0;
        for (i, q) in poses.into_iter().enumerate() {
            let pose_trig = trig.and_then(|t| t.get(at..at + q.len()));
            at += q.len();
            let walk = match &mut walk {
                Some(w) => {
                    self.walk_into(q, pose_trig, &errors, w);
                    w
                }
                None => {
                    let w = walk.insert(self.empty_walk());
                    self.walk_into(q, pose_trig, &errors, w);
                    w
                }
            };
            self.points_into(&walk.end, &errors, &mut scratch.points);
            self.observe(&walk.end, &scratch.points, &mut f[i * d..(i + 1) * d]);
            if let Some(jacobian) = jacobian.as_deref_mut() {
                let mut rows = jacobian.rows_mut(i * d, d);
                self.jacobian_of(walk, &errors, &scratch.points, &mut scratch.theta, columns, &mut rows);
            }
        }
    }
}

/// The column of a turn about the axis w through o: w × (x − o) for each observed
/// point x, and w itself in a pose's orientation rows.
#[inline]
fn write_turn(column: &mut [f64], w: &Vector3<f64>, o: &Vector3<f64>, points: &[Vector3<f64>], pose: bool) {
    for (k, x) in points.iter().enumerate() {
        column[3 * k..3 * k + 3].copy_from_slice(w.cross(&(x - o)).as_slice());
    }
    if pose {
        column[3..6].copy_from_slice(w.as_slice());
    }
}

/// Where the columns of ∂f/∂π go: every column of the layout in its place, or those
/// of a subset ([`CalibrationModel::predict_many_with_jacobian_columns`]): the layout's
/// column k to `map[k]`, or nowhere.
#[derive(Clone, Copy)]
enum Columns<'a> {
    All,
    Chosen(&'a [Option<usize>]),
}

impl Columns<'_> {
    /// The output column of the layout's column k, if it is asked for.
    #[inline]
    fn at(self, k: usize) -> Option<usize> {
        match self {
            Columns::All => Some(k),
            Columns::Chosen(map) => map[k],
        }
    }
}

/// Buffers reused from pose to pose: the observed points, and the θ columns of a
/// coupled arm's offsets (d × n, made on first use).
#[derive(Default)]
struct Scratch {
    points: Vec<Vector3<f64>>,
    theta: Option<nalgebra::DMatrix<f64>>,
}

impl CalibrationModel for SpatialArm {
    fn joints(&self) -> &[JointRange] {
        &self.chain.ranges
    }

    fn obs_dim(&self) -> usize {
        match &self.measure {
            Measure::Position { markers } => 3 * markers.len(),
            Measure::Pose => 6,
        }
    }

    fn layout(&self) -> ParamLayout {
        self.parameters(true)
    }

    /// The layout's scales alone, without making its names (a Monte Carlo trial asks
    /// for them: 45 formatted names a trial were 3 % of its time).
    fn scales(&self) -> Vec<f64> {
        self.parameters(false).scales()
    }

    /// The chain's link length plus the farthest marker, at least 1.
    fn length_scale(&self) -> f64 {
        let marker = match &self.measure {
            Measure::Position { markers } => markers.iter().map(|p| p.norm()).fold(0.0, f64::max),
            Measure::Pose => 0.0,
        };
        (self.chain.link_length() + marker).max(1.0)
    }

    fn param_count(&self) -> usize {
        self.error_blocks().len
    }

    fn predict(&self, q: &[f64], params: &[f64], out: &mut [f64]) {
        self.evaluate_poses([q], None, params, Columns::All, out, None);
    }

    fn predict_many(&self, poses: &[f64], params: &[f64], f: &mut [f64]) {
        self.evaluate_poses(poses_of(poses, self.dof()), None, params, Columns::All, f, None);
    }

    fn predict_with_jacobian(&self, q: &[f64], params: &[f64], f: &mut [f64], mut jacobian: DMatrixViewMut<'_, f64>) {
        self.evaluate_poses([q], None, params, Columns::All, f, Some(&mut jacobian));
    }

    fn predict_many_with_jacobian(
        &self,
        poses: &[f64],
        params: &[f64],
        f: &mut [f64],
        mut jacobian: DMatrixViewMut<'_, f64>,
    ) {
        let poses = poses_of(poses, self.dof());
        self.evaluate_poses(poses, None, params, Columns::All, f, Some(&mut jacobian));
    }

    /// Only the columns asked for are computed: a subset's identified set skips the
    /// rest (the UR5 of `examples/ur5.toml` keeps 27 of its 45 columns).
    fn predict_many_with_jacobian_columns(
        &self,
        poses: &[f64],
        params: &[f64],
        columns: &[usize],
        f: &mut [f64],
        mut jacobian: DMatrixViewMut<'_, f64>,
    ) {
        let mut map = vec![None; self.param_count()];
        for (c, &k) in columns.iter().enumerate() {
            map[k] = Some(c);
        }
        let poses = poses_of(poses, self.dof());
        self.evaluate_poses(poses, None, params, Columns::Chosen(&map), f, Some(&mut jacobian));
    }

    /// The turns of the joints whose angle is the pose's coordinate read from `trig`
    /// (`walk_into`); the columns as in
    /// [`predict_many_with_jacobian_columns`](CalibrationModel::predict_many_with_jacobian_columns).
    fn predict_many_with_jacobian_trig(
        &self,
        poses: &[f64],
        trig: &[(f64, f64)],
        params: &[f64],
        columns: Option<&[usize]>,
        f: &mut [f64],
        mut jacobian: DMatrixViewMut<'_, f64>,
    ) {
        let map = columns.map(|columns| {
            let mut map = vec![None; self.param_count()];
            for (c, &k) in columns.iter().enumerate() {
                map[k] = Some(c);
            }
            map
        });
        let columns = map.as_deref().map_or(Columns::All, Columns::Chosen);
        let trig = (trig.len() == poses.len()).then_some(trig);
        self.evaluate_poses(
            poses_of(poses, self.dof()),
            trig,
            params,
            columns,
            f,
            Some(&mut jacobian),
        );
    }

    fn param_jacobian(&self, q: &[f64], params: &[f64], mut out: DMatrixViewMut<'_, f64>) {
        let mut f = vec![0.0; self.obs_dim()];
        self.evaluate_poses([q], None, params, Columns::All, &mut f, Some(&mut out));
    }

    /// ∂f/∂q of the readings: the columns ∂f/∂θ times (I + D)·C, with
    /// D_{J,i} = ∂Δθ_J/∂θ₀_i of a compliant joint J (`compliance` module docs). The
    /// payload's column is zero: it is an input, not a reading ([`CalibrationModel::levels`]).
    fn joint_jacobian(&self, q: &[f64], params: &[f64], mut out: DMatrixViewMut<'_, f64>) {
        let errors = self.error_frames(params);
        let walk = self.walk_with(q, &errors);
        let points = self.points(&walk.end, &errors);
        out.fill(0.0);
        for j in 0..self.n() {
            self.joint_column(j, &walk.sites[j + 1], &points, &mut out, j);
        }
        if !self.compliance.is_empty() {
            let n = self.n();
            let mut levers = Levers::default();
            self.compliance
                .levers_into(&self.chain, &walk.theta, self.payload_of(q), true, &mut levers);
            let at_theta = out.clone_owned();
            for (t, j) in self.compliance.owners(n).enumerate() {
                let c = MICRO * errors.compliance[t];
                for i in 0..n {
                    let rate = c * levers.rates[t * n + i];
                    if rate != 0.0 {
                        out.column_mut(i).axpy(rate, &at_theta.column(j), 1.0);
                    }
                }
            }
        }
        self.coupling.to_readings(&mut out, 0);
    }

    /// In closed form for a rigid arm, per joint angle θ_l: a column tied to a site
    /// after joint l turns with it, ∂c = w_l × c; one before it sees only the observed
    /// points move, by w_l × (x − o_l) (docs/spatial.md, "The model"); then ∂/∂q = Cᵀ·∂/∂θ
    /// for the readings θ = C·q. By differences under compliance, whose levers move
    /// with every angle. A payload coordinate moves nothing of a rigid arm: its rows
    /// are zero.
    fn param_jacobian_with_joint_derivatives(
        &self,
        q: &[f64],
        params: &[f64],
        mut jacobian: DMatrixViewMut<'_, f64>,
        mut out: DMatrixViewMut<'_, f64>,
    ) {
        if !self.compliance.is_empty() {
            self.param_jacobian(q, params, jacobian);
            return joint_derivatives_by_differences(self, q, params, out);
        }
        let (d, n) = (self.obs_dim(), self.n());
        let errors = self.error_frames(params);
        let walk = self.walk_with(q, &errors);
        let points = self.points(&walk.end, &errors);
        let mut jac = nalgebra::DMatrix::zeros(d, out.ncols());
        self.jacobian_of(&walk, &errors, &points, &mut None, Columns::All, &mut jac.as_view_mut());
        jacobian.copy_from(&jac);
        let mut theta = nalgebra::DMatrix::zeros(d, n);
        if self.error_blocks().offsets.is_some() {
            for j in 0..n {
                self.joint_column(j, &walk.sites[j + 1], &points, &mut theta.as_view_mut(), j);
            }
        }
        let mut by_theta = nalgebra::DMatrix::zeros(d, out.ncols());
        out.fill(0.0);
        for l in 0..n {
            self.theta_derivative(l, &walk, &errors, &points, &jac, &theta, &mut by_theta);
            // θ_l = q_l + Σ_t factor_t·q_plus (t.joint = l).
            let mut rows = out.rows_mut(l * d, d);
            rows += &by_theta;
            for t in self.coupling.terms.iter().filter(|t| t.joint == l) {
                let mut rows = out.rows_mut(t.plus * d, d);
                rows += &by_theta * t.factor;
            }
        }
    }

    fn residual(&self, observed: &[f64], predicted: &[f64], out: &mut [f64]) {
        match self.measure {
            Measure::Position { .. } => {
                for ((o, y), f) in out.iter_mut().zip(observed).zip(predicted) {
                    *o = y - f;
                }
            }
            Measure::Pose => {
                for c in 0..3 {
                    out[c] = observed[c] - predicted[c];
                }
                let ry = Rotation3::from_scaled_axis(Vector3::new(observed[3], observed[4], observed[5]));
                let rf = Rotation3::from_scaled_axis(Vector3::new(predicted[3], predicted[4], predicted[5]));
                out[3..6].copy_from_slice(log_map(&(ry * rf.inverse())).as_slice());
            }
        }
    }

    fn displace(&self, predicted: &[f64], delta: &[f64], out: &mut [f64]) {
        match self.measure {
            Measure::Position { .. } => {
                for ((o, f), e) in out.iter_mut().zip(predicted).zip(delta) {
                    *o = f + e;
                }
            }
            Measure::Pose => {
                for c in 0..3 {
                    out[c] = predicted[c] + delta[c];
                }
                let rf = Rotation3::from_scaled_axis(Vector3::new(predicted[3], predicted[4], predicted[5]));
                let e = Rotation3::from_scaled_axis(Vector3::new(delta[3], delta[4], delta[5]));
                out[3..6].copy_from_slice(log_map(&(e * rf)).as_slice());
            }
        }
    }

    /// A joint's kind; the payload coordinate is a plain value (kg), like a slide.
    fn joint_kind(&self, j: usize) -> JointKind {
        self.chain
            .joints
            .get(j)
            .map_or(JointKind::Prismatic, |joint| joint.kind)
    }

    /// The payload's levels for its coordinate (n, 0-based).
    fn levels(&self, j: usize) -> Option<&[f64]> {
        self.payload().filter(|_| j == self.n()).map(|p| p.levels.as_slice())
    }

    /// Within the readings' ranges, within the URDF's limits under a coupling, a
    /// payload from 0 to 10⁵ kg, and every observed point inside the region.
    fn pose_allowed(&self, q: &[f64]) -> bool {
        let n = self.n();
        if q.len() != self.dof() || !q[..n].iter().zip(&self.chain.ranges).all(|(&a, r)| r.contains(a)) {
            return false;
        }
        if q.get(n).is_some_and(|m| !(0.0..=MAX_PAYLOAD_KG).contains(m)) {
            return false;
        }
        if self.coupling.violation(q).is_some() {
            return false;
        }
        let Some(region) = &self.region else {
            return true;
        };
        self.nominal_points_in(q, region)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::jacobian_check::check_jacobians;
    use crate::model::spatial::chain::ChainJoint;
    use nalgebra::Unit;
    use proptest::prelude::*;

    fn random_chain(seed: &[f64], prismatic: usize) -> Chain {
        let n = seed.len() / 7;
        let joints = (0..n)
            .map(|j| {
                let s = &seed[7 * j..7 * j + 7];
                let axis = Unit::new_normalize(Vector3::new(s[0], s[1], s[2] + 0.1));
                ChainJoint {
                    name: format!("j{}", j + 1),
                    kind: if j == prismatic {
                        JointKind::Prismatic
                    } else {
                        JointKind::Revolute
                    },
                    origin: placement(&[s[3] * 300.0, s[4] * 300.0, s[5] * 300.0, s[6], s[0] * 0.5, s[1]]),
                    axis,
                }
            })
            .collect();
        Chain {
            base_link: "base".into(),
            tip_link: "tip".into(),
            joints,
            ranges: vec![JointRange::FULL; n],
            tip: placement(&[10.0, 20.0, 50.0, 0.1, 0.2, 0.3]),
        }
    }

    /// Every error model (the two string forms, every group, the industrial recipe),
    /// for both measurements, with and without a coupling of joint 3 to joint 2.
    fn arms(seed: &[f64]) -> Vec<SpatialArm> {
        let chain = random_chain(seed, 1);
        let position = Measure::Position {
            markers: vec![Vector3::new(30.0, 0.0, 10.0), Vector3::new(-20.0, 40.0, 5.0)],
        };
        let all = ErrorModel {
            base: true,
            placement: true,
            offsets: true,
            markers: true,
            tool: true,
        };
        let recipe = ErrorModel {
            base: true,
            offsets: true,
            markers: true,
            ..ErrorModel::OFFSETS
        };
        let couplings = [
            Coupling::default(),
            Coupling {
                terms: vec![
                    CouplingTerm {
                        joint: 2,
                        plus: 1,
                        factor: 1.0,
                    },
                    CouplingTerm {
                        joint: 3,
                        plus: 1,
                        factor: -0.5,
                    },
                ],
                angle_ranges: vec![JointRange::FULL; 4],
            },
        ];
        let mut out = vec![];
        for measure in [position, Measure::Pose] {
            let pose = measure == Measure::Pose;
            for errors in [
                ErrorModel::placement(&measure),
                ErrorModel::OFFSETS,
                ErrorModel { markers: !pose, ..all },
                ErrorModel {
                    markers: !pose,
                    tool: pose,
                    ..recipe
                },
            ] {
                for coupling in &couplings {
                    let rigid = SpatialArm {
                        chain: chain.clone(),
                        measure: measure.clone(),
                        errors,
                        region: None,
                        coupling: coupling.clone(),
                        compliance: Compliance::default(),
                    };
                    if errors != ErrorModel::OFFSETS {
                        // Joints 1 and 3 compliant (joint 2 slides), gravity askew: the
                        // lumped form, and the torques of masses in every segment.
                        let gravity = Unit::new_normalize(Vector3::new(seed[0], seed[1], -1.0));
                        let points = (0..4)
                            .map(|s| crate::model::spatial::compliance::MassPoint {
                                segment: s,
                                at: Vector3::new(seed[s] * 200.0, seed[s + 4] * 200.0, 50.0),
                                mass: 3.0 + 2.0 * s as f64,
                            })
                            .collect();
                        for masses in [None, Some(points)] {
                            let mut arm = SpatialArm {
                                compliance: Compliance {
                                    joints: vec![0, 2],
                                    gravity,
                                    weight: crate::model::spatial::compliance::Weight {
                                        payload: Payload::new(Vector3::new(5.0, -5.0, 30.0), 2.0),
                                        ..Default::default()
                                    },
                                    masses,
                                },
                                ..rigid.clone()
                            };
                            arm.set_payload_levels(vec![0.0, 10.0]);
                            out.push(arm);
                        }
                    }
                    out.push(rigid);
                }
            }
        }
        out
    }

    /// A random pose of `arm` (a compliant arm's ends with its payload, kg) and random
    /// errors of every kind at their scale, from proptest's draws.
    fn pose_and_errors(arm: &SpatialArm, seed: &[f64], q: &[f64], raw: &[f64]) -> (Vec<f64>, Vec<f64>) {
        let mut q = q.to_vec();
        if arm.payload().is_some() {
            q.push(5.0 * (seed[0] + 1.0));
        }
        let layout = arm.layout();
        let params = (0..arm.param_count())
            .map(|j| {
                raw[j % raw.len()]
                    * match layout.params[j].kind {
                        ParamKind::Length => 2.0,
                        // Up to 0.1 rad of deflection at a lever of 500.
                        ParamKind::Compliance => 200.0,
                        // Up to about 0.1 rad under some 100 N·m.
                        ParamKind::TorqueCompliance => 1000.0,
                        _ => 0.02,
                    }
            })
            .collect();
        (q, params)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        /// Both Jacobians against central differences, over random chains (one prismatic
        /// joint), poses and parameters, for both measurements and both error models.
        #[test]
        fn jacobians_match_finite_differences(
            seed in prop::collection::vec(-1.0f64..1.0, 28),
            q in prop::collection::vec(-3.0f64..3.0, 4),
            raw in prop::collection::vec(-1.0f64..1.0, 40),
        ) {
            for arm in arms(&seed) {
                let (q, params) = pose_and_errors(&arm, &seed, &q, &raw);
                let check = check_jacobians(&arm, &q, &params);
                prop_assert!(check.param < 1e-6, "param {:?} {:?}", check, arm.measure);
                prop_assert!(check.joint < 1e-6, "joint {:?} {:?}", check, arm.measure);
            }
        }

        /// ∂J/∂q_j in closed form matches central differences of J over every error
        /// model, both measurements, a coupling and a prismatic joint, at random poses
        /// and errors (a compliant arm's are the differences themselves).
        #[test]
        fn jacobian_derivatives_along_the_joints_match_differences(
            seed in prop::collection::vec(-1.0f64..1.0, 28),
            q in prop::collection::vec(-3.0f64..3.0, 4),
            raw in prop::collection::vec(-1.0f64..1.0, 40),
        ) {
            for arm in arms(&seed) {
                let (q, params) = pose_and_errors(&arm, &seed, &q, &raw);
                let gap = crate::model::jacobian_check::check_joint_derivatives(&arm, &q, &params);
                prop_assert!(gap < 1e-6, "{gap:e} {:?} {:?}", arm.measure, arm.errors);
            }
        }

        /// Poses that share their first angles, as the candidates of one coordinate of
        /// an exchange do (each coordinate moved in turn, then a pose repeated and one
        /// moved at its first joint), evaluated together, are each evaluated alone, bit
        /// for bit: the kept frames are the frames a fresh walk makes.
        #[test]
        fn poses_sharing_their_first_angles_are_each_evaluated_alone(
            seed in prop::collection::vec(-1.0f64..1.0, 28),
            q in prop::collection::vec(-3.0f64..3.0, 4),
            moves in prop::collection::vec(-0.5f64..0.5, 3),
            raw in prop::collection::vec(-1.0f64..1.0, 40),
        ) {
            for arm in arms(&seed) {
                let n = arm.dof();
                let base: Vec<f64> = (0..n).map(|j| if j < 4 { q[j] } else { 2.0 }).collect();
                let mut poses = base.clone();
                for j in 0..n {
                    for m in &moves {
                        let mut pose = base.clone();
                        pose[j] += m;
                        poses.extend(pose);
                    }
                }
                poses.extend(base.clone());
                poses.extend(base.clone());
                let mut first = base.clone();
                first[0] -= 0.3;
                poses.extend(first);
                let m = poses.len() / n;
                let (p, d) = (arm.param_count(), arm.obs_dim());
                let params: Vec<f64> = (0..p).map(|j| 0.01 * raw[j % raw.len()]).collect();
                let mut f = vec![f64::NAN; m * d];
                let mut whole = nalgebra::DMatrix::from_element(m * d, p, f64::NAN);
                arm.predict_many_with_jacobian(&poses, &params, &mut f, whole.as_view_mut());
                let mut one = vec![f64::NAN; d];
                let mut single = nalgebra::DMatrix::from_element(d, p, f64::NAN);
                for (i, pose) in poses.chunks_exact(n).enumerate() {
                    arm.predict_with_jacobian(pose, &params, &mut one, single.as_view_mut());
                    prop_assert_eq!(&one[..], &f[i * d..(i + 1) * d], "pose {}", i);
                    prop_assert_eq!(&single, &whole.rows(i * d, d).into_owned(), "pose {}", i);
                }
            }
        }

        /// The Jacobian of chosen columns is those columns of the whole Jacobian, bit
        /// for bit, and every entry of both is written (the buffers start as NaN): over
        /// every error model, both measurements, a coupling, three poses at once, and
        /// f equal to [`CalibrationModel::predict_many`]'s and to the single pose's.
        #[test]
        fn chosen_columns_are_the_columns_of_the_whole_jacobian(
            seed in prop::collection::vec(-1.0f64..1.0, 28),
            q in prop::collection::vec(-3.0f64..3.0, 12),
            raw in prop::collection::vec(-1.0f64..1.0, 40),
            pick in prop::collection::vec(any::<bool>(), 64),
        ) {
            for arm in arms(&seed) {
                let n = arm.dof();
                let mut poses = Vec::with_capacity(3 * n);
                for i in 0..3 {
                    poses.extend((0..n).map(|j| if j < 4 { q[4 * i + j] } else { 2.0 + i as f64 }));
                }
                let p = arm.param_count();
                let d = arm.obs_dim();
                let params: Vec<f64> = (0..p).map(|j| 0.01 * raw[j % raw.len()]).collect();
                let columns: Vec<usize> = (0..p).filter(|&k| pick[k % pick.len()]).collect();
                let (mut f, mut g, mut h) = (vec![f64::NAN; 3 * d], vec![f64::NAN; 3 * d], vec![f64::NAN; 3 * d]);
                let mut whole = nalgebra::DMatrix::from_element(3 * d, p, f64::NAN);
                let mut chosen = nalgebra::DMatrix::from_element(3 * d, columns.len(), f64::NAN);
                arm.predict_many_with_jacobian(&poses, &params, &mut f, whole.as_view_mut());
                arm.predict_many_with_jacobian_columns(&poses, &params, &columns, &mut g, chosen.as_view_mut());
                arm.predict_many(&poses, &params, &mut h);
                prop_assert!(whole.iter().all(|v| v.is_finite()), "{:?}", arm.errors);
                prop_assert_eq!(&f, &g);
                prop_assert_eq!(&f, &h);
                for (c, &k) in columns.iter().enumerate() {
                    prop_assert_eq!(chosen.column(c), whole.column(k));
                }
                let mut one = vec![0.0; d];
                let mut single = nalgebra::DMatrix::from_element(d, p, f64::NAN);
                arm.predict_with_jacobian(&poses[n..2 * n], &params, &mut one, single.as_view_mut());
                prop_assert_eq!(&one[..], &f[d..2 * d]);
                prop_assert_eq!(single, whole.rows(d, d).into_owned());
                // A pose without its payload (the arm's own then) is one pose too.
                if arm.payload().is_some() {
                    let short = &poses[..n - 1];
                    let mut g = vec![f64::NAN; d];
                    let mut whole_short = nalgebra::DMatrix::from_element(d, p, f64::NAN);
                    let mut chosen_short = nalgebra::DMatrix::from_element(d, columns.len(), f64::NAN);
                    arm.predict_with_jacobian(short, &params, &mut one, whole_short.as_view_mut());
                    arm.predict_many_with_jacobian_columns(short, &params, &columns, &mut g, chosen_short.as_view_mut());
                    prop_assert!(one.iter().all(|v| v.is_finite()));
                    prop_assert_eq!(&one, &g);
                    let mut h = vec![f64::NAN; d];
                    arm.predict_many(short, &params, &mut h);
                    prop_assert_eq!(&one, &h);
                    for (c, &k) in columns.iter().enumerate() {
                        prop_assert_eq!(chosen_short.column(c), whole_short.column(k));
                    }
                }
            }
        }

        /// The nominal end frame of the region test (`nominal_end`) is the walk's at
        /// π = 0, entry for entry (as numbers: a zero's sign aside), over every error
        /// model, both measurements, a coupling and a compliance (whose deflections
        /// vanish at π = 0).
        #[test]
        fn the_region_test_sees_the_walk_at_zero_errors(
            seed in prop::collection::vec(-1.0f64..1.0, 28),
            q in prop::collection::vec(-3.0f64..3.0, 4),
            raw in prop::collection::vec(-1.0f64..1.0, 40),
        ) {
            for arm in arms(&seed) {
                let (q, _) = pose_and_errors(&arm, &seed, &q, &raw);
                let walked = arm.walk(&q, &vec![0.0; arm.param_count()]).end;
                let lean = arm.nominal_end(&q);
                prop_assert!(walked.to_homogeneous() == lean.to_homogeneous(), "{walked} vs {lean}");
            }
        }

        /// Known sines and cosines of the poses' coordinates
        /// ([`CalibrationModel::predict_many_with_jacobian_trig`]) give f and J bit for
        /// bit, every column or chosen ones: on chains that turn about ±x, ±y and ±z (the
        /// joints that read them), with a coordinate at 0, for every error model (offsets
        /// move an angle off its coordinate, where they are not read), a coupling, a
        /// compliance, both measurements, and π = 0 as well as random.
        #[test]
        fn known_sines_and_cosines_change_nothing(
            seed in prop::collection::vec(-1.0f64..1.0, 28),
            q in prop::collection::vec(-3.0f64..3.0, 12),
            raw in prop::collection::vec(-1.0f64..1.0, 40),
            axes in prop::collection::vec(0usize..6, 4),
            pick in prop::collection::vec(any::<bool>(), 64),
            zero in 0usize..12,
        ) {
            for mut arm in arms(&seed) {
                for (joint, &k) in arm.chain.joints.iter_mut().zip(&axes) {
                    let mut a = Vector3::zeros();
                    a[k % 3] = if k < 3 { 1.0 } else { -1.0 };
                    joint.axis = Unit::new_unchecked(a);
                }
                let n = arm.dof();
                let mut poses = Vec::with_capacity(3 * n);
                for i in 0..3 {
                    poses.extend((0..n).map(|j| if j < 4 { q[4 * i + j] } else { 2.0 + i as f64 }));
                }
                poses[zero % (3 * n)] = 0.0;
                let trig = crate::model::calibration_model::pose_trig(&poses);
                let (p, d) = (arm.param_count(), arm.obs_dim());
                let columns: Vec<usize> = (0..p).filter(|&k| pick[k % pick.len()]).collect();
                let random: Vec<f64> = (0..p).map(|j| 0.01 * raw[j % raw.len()]).collect();
                for params in [vec![0.0; p], random] {
                    for chosen in [None, Some(&columns[..])] {
                        let width = chosen.map_or(p, <[usize]>::len);
                        let (mut f, mut g) = (vec![f64::NAN; 3 * d], vec![f64::NAN; 3 * d]);
                        let mut plain = nalgebra::DMatrix::from_element(3 * d, width, f64::NAN);
                        let mut known = plain.clone();
                        match chosen {
                            None => arm.predict_many_with_jacobian(&poses, &params, &mut f, plain.as_view_mut()),
                            Some(c) => arm.predict_many_with_jacobian_columns(&poses, &params, c, &mut f, plain.as_view_mut()),
                        }
                        arm.predict_many_with_jacobian_trig(&poses, &trig, &params, chosen, &mut g, known.as_view_mut());
                        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                        prop_assert_eq!(bits(&f), bits(&g));
                        prop_assert_eq!(bits(plain.as_slice()), bits(known.as_slice()), "{:?}", arm.errors);
                    }
                }
            }
        }

        /// An offset is a reading's zero error, coupling or not: f(q, δq) = f(q + δq, 0).
        #[test]
        fn offsets_are_errors_of_the_readings(
            seed in prop::collection::vec(-1.0f64..1.0, 28),
            q in prop::collection::vec(-3.0f64..3.0, 4),
            dq in prop::collection::vec(-0.1f64..0.1, 4),
        ) {
            for arm in arms(&seed).into_iter().filter(|a| a.errors == ErrorModel::OFFSETS) {
                let d = arm.obs_dim();
                let (mut a, mut b) = (vec![0.0; d], vec![0.0; d]);
                arm.predict(&q, &dq, &mut a);
                let shifted: Vec<f64> = q.iter().zip(&dq).map(|(x, e)| x + e).collect();
                arm.predict(&shifted, &[0.0; 4], &mut b);
                for c in 0..d {
                    prop_assert!((a[c] - b[c]).abs() < 1e-9 * (1.0 + b[c].abs()));
                }
            }
        }

        /// The residual is the inverse of the displacement: (f ⊕ δ) ⊖ f = δ.
        #[test]
        fn residual_inverts_displace(
            seed in prop::collection::vec(-1.0f64..1.0, 28),
            q in prop::collection::vec(-3.0f64..3.0, 4),
            delta in prop::collection::vec(-0.3f64..0.3, 6),
        ) {
            let arms = arms(&seed);
            let arm = arms.iter().find(|a| a.measure == Measure::Pose).expect("a pose arm");
            let mut f = [0.0; 6];
            arm.predict(&q, &vec![0.0; arm.param_count()], &mut f);
            let (mut y, mut r) = ([0.0; 6], [0.0; 6]);
            arm.displace(&f, &delta, &mut y);
            arm.residual(&y, &f, &mut r);
            for c in 0..6 {
                prop_assert!((r[c] - delta[c]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn zero_errors_give_the_nominal_chain() {
        let seed: Vec<f64> = (0..28).map(|i| ((i * 37 % 17) as f64 / 8.5) - 1.0).collect();
        let q = [0.3, -0.2, 1.1, 2.0];
        for arm in arms(&seed) {
            let end = arm.end_frame(&q, &vec![0.0; arm.param_count()]);
            let nominal = arm.chain.forward(&arm.coupling.angles(&q));
            assert!((end.to_homogeneous() - nominal.to_homogeneous()).amax() < 1e-12);
        }
    }

    /// The scales made without the names are the layout's, for every error model,
    /// measurement and coupling, and every name is made only for the layout.
    #[test]
    fn the_scales_without_names_are_the_layouts() {
        let seed: Vec<f64> = (0..28).map(|i| ((i * 53 % 19) as f64 / 9.5) - 1.0).collect();
        for arm in arms(&seed) {
            let layout = arm.layout();
            assert_eq!(arm.scales(), layout.scales());
            assert!(layout.names().iter().all(|n| !n.is_empty()));
            assert!(arm.parameters(false).names().iter().all(String::is_empty));
        }
    }
}
