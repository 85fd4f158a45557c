//! Joint compliance in its lumped form (docs/theory.md §10, docs/spatial.md "Joint
//! compliance"): a compliant revolute joint J turns by its angle plus an elastic
//! deflection under gravity,
//!
//! θ_J = θ_J^geom + Δθ_J,  Δθ_J = k_J·τ_J,
//!
//! with τ_J the static torque that gravity exerts about J's axis. Without the links'
//! masses, the torque is lumped into point masses at the origins of the moving-joint
//! frames below J and at the tip: a mass m_L at frame L's origin r_L exerts
//! τ_{J,L} = m_L·|g|·h_{J,L}, with the horizontal lever
//!
//! h_{J,L}(θ) = a_J·((r_L − o_J) × ĝ) = (ĝ × a_J)·(r_L − o_J),
//!
//! a_J and o_J joint J's axis and origin, ĝ the unit direction of gravity, all in the
//! base frame. So Δθ_J = 10⁻⁶·Σ_L c_{J,L}·h_{J,L}, with c_{J,L} = 10⁶·k_J·m_L·|g| in
//! µrad per length unit: linear in the coefficients. The levers are taken on the
//! nominal chain at the readings' angles θ₀ = C·q: the geometric errors change them
//! by a second-order amount (an error of e on a lever of l changes the deflection by
//! e/l of itself).
//!
//! Their derivatives in θ₀ (for ∂f/∂q): a revolute joint i turns everything below it
//! about (a_i, o_i), so for i < J both a_J and r_L − o_J turn,
//! ∂h/∂θ_i = (ĝ × (a_i × a_J))·(r_L − o_J) + (ĝ × a_J)·(a_i × (r_L − o_J)); for
//! J ≤ i < L only r_L moves, ∂h/∂θ_i = (ĝ × a_J)·(a_i × (r_L − o_i)) (a prismatic i:
//! (ĝ × a_J)·a_i); joints at or below L do not move r_L.

use nalgebra::{Unit, Vector3};

use crate::model::calibration_model::JointKind;
use crate::model::spatial::chain::{Chain, Frame};

/// µrad per rad: the coefficients' unit.
pub const MICRO: f64 = 1e-6;

/// Which joints are compliant, and the direction of gravity (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Compliance {
    /// The compliant joints (0-based, increasing, revolute).
    pub joints: Vec<usize>,
    /// ĝ, the unit direction of gravity in the base frame.
    pub gravity: Unit<Vector3<f64>>,
}

impl Default for Compliance {
    /// No compliant joint; gravity along −z.
    fn default() -> Self {
        Compliance {
            joints: vec![],
            gravity: -Vector3::z_axis(),
        }
    }
}

impl Compliance {
    /// True when no joint is compliant.
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// The number of terms of a chain of n moving joints: Σ_J (n − J).
    pub fn count(&self, n: usize) -> usize {
        self.joints.iter().map(|&j| n - j).sum()
    }

    /// The terms (J, L) of a chain of n moving joints, coefficient by coefficient: for
    /// each compliant J, the frames L = J + 1, …, n − 1 and the tip (L = n).
    pub fn terms(&self, n: usize) -> Vec<(usize, usize)> {
        self.joints
            .iter()
            .flat_map(|&j| (j + 1..=n).map(move |l| (j, l)))
            .collect()
    }
}

/// The levers of every term at θ₀, and, when asked, their derivatives.
#[derive(Debug, Clone, Default)]
pub(crate) struct Levers {
    /// h_t, one per term.
    pub h: Vec<f64>,
    /// ∂h_t/∂θ₀_i, row t (n entries per term), when computed.
    pub rates: Vec<f64>,
}

/// A joint's axis a_j and origin o_j in the base frame.
type Axis = (Vector3<f64>, Vector3<f64>);

/// The nominal frames' axes and origins at θ₀: (a_j, o_j) per joint and the tip's origin.
fn axes(chain: &Chain, theta: &[f64]) -> (Vec<Axis>, Vector3<f64>) {
    let mut t = Frame::identity();
    let mut out = Vec::with_capacity(chain.joints.len());
    for (j, joint) in chain.joints.iter().enumerate() {
        t *= joint.origin;
        out.push((t.rotation * joint.axis.into_inner(), t.translation.vector));
        t *= joint.motion(theta[j]);
    }
    t *= chain.tip;
    (out, t.translation.vector)
}

impl Compliance {
    /// The levers h_{J,L}(θ₀) of [`terms`](Self::terms) (module docs), with their
    /// derivatives when `rates`.
    pub(crate) fn levers_into(&self, chain: &Chain, theta: &[f64], rates: bool, out: &mut Levers) {
        let n = chain.joints.len();
        let (frames, tip) = axes(chain, theta);
        let point = |l: usize| if l == n { tip } else { frames[l].1 };
        let g = self.gravity.into_inner();
        out.h.clear();
        out.rates.clear();
        for (j, l) in self.joints.iter().flat_map(|&j| (j + 1..=n).map(move |l| (j, l))) {
            let (aj, oj) = frames[j];
            let lever = g.cross(&aj);
            let r = point(l);
            out.h.push(lever.dot(&(r - oj)));
            if !rates {
                continue;
            }
            for (i, joint) in chain.joints.iter().enumerate() {
                let (ai, oi) = frames[i];
                let revolute = joint.kind == JointKind::Revolute;
                let rate = if i >= l {
                    0.0
                } else if i < j {
                    if revolute {
                        g.cross(&ai.cross(&aj)).dot(&(r - oj)) + lever.dot(&ai.cross(&(r - oj)))
                    } else {
                        0.0
                    }
                } else if revolute {
                    lever.dot(&ai.cross(&(r - oi)))
                } else {
                    lever.dot(&ai)
                };
                out.rates.push(rate);
            }
        }
    }

    /// The deflections Δθ (one per joint, zero where not compliant) of the coefficients
    /// `c` (one per term) at the levers `h`.
    pub(crate) fn deflections_into(&self, n: usize, c: &[f64], h: &[f64], out: &mut Vec<f64>) {
        out.clear();
        out.resize(n, 0.0);
        let owners = self.joints.iter().flat_map(|&j| (j + 1..=n).map(move |_| j));
        for (t, j) in owners.enumerate() {
            out[j] += MICRO * c[t] * h[t];
        }
    }
}
