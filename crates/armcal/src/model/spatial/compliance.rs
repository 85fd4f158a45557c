//! Joint compliance (docs/theory.md §10, docs/spatial.md "Joint compliance"): a
//! compliant revolute joint J turns by its angle plus an elastic deflection under
//! gravity,
//!
//! θ_J = θ_J^geom + Δθ_J,  Δθ_J = k_J·τ_J,
//!
//! with τ_J the static torque that gravity exerts about J's axis. A point mass m at r
//! exerts m·|g|·h, with the horizontal lever
//!
//! h_J(r) = a_J·((r − o_J) × ĝ) = (ĝ × a_J)·(r − o_J),
//!
//! a_J and o_J joint J's axis and origin, ĝ the unit direction of gravity, all in the
//! base frame.
//!
//! The payload is a point mass at a fixed place of the tip (`[payload].com`), whose
//! mass m_p is an input of each pose: the pose's last coordinate (kg), so that a plan
//! may choose it ([`crate::model::calibration_model::CalibrationModel::levels`]).
//!
//! **With the links' masses** (the URDF's `<inertial>`s), the torque is computed:
//! τ_J = |g|·Σ_p m_p·h_J(r_p) over every mass point below J (the links of its subtree,
//! branches included with their joints at zero, and the payload), in N·m, and
//! Δθ_J = 10⁻⁶·k_J·τ_J with k_J in µrad/(N·m).
//!
//! **Without them** (the lumped form), the links' torque is lumped into point masses at
//! the origins r_L of the moving-joint frames below J and at the tip (the payload's
//! centre of mass, so that under one payload the two are one point), and the payload's
//! known torque keeps the stiffness itself:
//!
//! Δθ_J = 10⁻⁶·(Σ_L c_{J,L}·h_J(r_L) + k_J·τ_J^payload),
//!
//! c_{J,L} = 10⁶·k_J·m_L·|g| in µrad per length unit: linear in the coefficients.
//! Under one payload the k_J column is c_{J,tip}'s times a constant, and the identified
//! set leaves k_J out; under two or more, k_J is identified, and with it the sag of any
//! payload. The levers are taken on the nominal chain at the readings' angles
//! θ₀ = C·q: the geometric errors change them by a second-order amount (an error of e
//! on a lever of l changes the deflection by e/l of itself).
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

/// A point mass of the arm: its mass, and where it sits in the frame of the joint
/// whose motion carries it (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassPoint {
    /// The moving joint (0-based) after whose motion the point is fixed.
    pub segment: usize,
    /// Its position in that joint's moved frame (length unit).
    pub at: Vector3<f64>,
    /// Its mass (kg).
    pub mass: f64,
}

/// What weighs on the compliant joints besides the lumped masses: the size of
/// gravity, the units, and the payload (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Weight {
    /// |g| (m/s²).
    pub gravity: f64,
    /// Length units per metre (torques are in N·m).
    pub per_metre: f64,
    /// The payload, a point mass carried by the last moving joint whose mass each pose
    /// gives (module docs).
    pub payload: Payload,
}

impl Default for Weight {
    /// 9.81 m/s², millimetres, no payload.
    fn default() -> Self {
        Weight {
            gravity: 9.81,
            per_metre: 1000.0,
            payload: Payload::new(Vector3::zeros(), 0.0),
        }
    }
}

impl Weight {
    /// The weight of 1 kg in N, per length unit of lever: τ = this·m·h (N·m).
    fn per_kg(&self) -> f64 {
        self.gravity / self.per_metre
    }
}

/// What a compliance coefficient multiplies (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lever {
    /// The lever h_{J,L} of a lumped point mass at frame L's origin (L = n: the tip),
    /// for c_{J,L}.
    Frame(usize),
    /// The torque of the known masses, for k_J: the links' and the payload's with the
    /// links' masses, the payload's alone in the lumped form.
    Torque,
}

/// The payload: a point mass at a fixed place of the tip, its mass an input of each
/// pose (the pose's last coordinate, kg), so that a plan may vary it (docs/theory.md
/// §10, "Payload as a design variable").
#[derive(Debug, Clone, PartialEq)]
pub struct Payload {
    /// Its centre of mass in the last moving joint's moved frame (length unit).
    pub at: Vector3<f64>,
    /// The robot file's payload (kg; 0 without `[payload]`): what compensation and a
    /// file without a `payload` column assume.
    pub mass: f64,
    /// The payloads (kg) a design may give a pose, increasing and distinct: `[mass]`,
    /// unless a plan chooses among several (`plan --payloads`).
    pub levels: Vec<f64>,
}

/// The largest payload armcal accepts (kg).
pub const MAX_PAYLOAD_KG: f64 = 1e5;

impl Payload {
    /// The payload at `at` of mass `mass` (kg), the only level.
    pub fn new(at: Vector3<f64>, mass: f64) -> Payload {
        Payload {
            at,
            mass,
            levels: vec![mass],
        }
    }
}

/// Which joints are compliant, the direction of gravity, the payload, and the links'
/// masses when they are known (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Compliance {
    /// The compliant joints (0-based, increasing, revolute).
    pub joints: Vec<usize>,
    /// ĝ, the unit direction of gravity in the base frame.
    pub gravity: Unit<Vector3<f64>>,
    /// |g|, the units and the payload.
    pub weight: Weight,
    /// The links' centres of mass: one coefficient k_J per joint; `None`: the lumped
    /// c_{J,L}, and k_J for the payload alone.
    pub masses: Option<Vec<MassPoint>>,
}

impl Default for Compliance {
    /// No compliant joint; gravity along −z.
    fn default() -> Self {
        Compliance {
            joints: vec![],
            gravity: -Vector3::z_axis(),
            weight: Weight::default(),
            masses: None,
        }
    }
}

impl Compliance {
    /// True when no joint is compliant.
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// The coefficients per compliant joint J of a chain of n moving joints: k_J alone
    /// with the masses, else the n − J − 1 frames below J, the tip and k_J.
    fn per_joint(&self, n: usize, j: usize) -> usize {
        if self.masses.is_some() {
            1
        } else {
            n - j + 1
        }
    }

    /// The number of coefficients of a chain of n moving joints.
    pub fn count(&self, n: usize) -> usize {
        self.joints.iter().map(|&j| self.per_joint(n, j)).sum()
    }

    /// The terms (J, lever) of a chain of n moving joints, coefficient by coefficient:
    /// for each compliant J, the frames L = J + 1, …, n − 1, the tip (L = n) and the
    /// torque of the lumped form; the torque alone with the masses.
    pub fn terms(&self, n: usize) -> Vec<(usize, Lever)> {
        let lumped = self.masses.is_none();
        self.joints
            .iter()
            .flat_map(|&j| {
                let frames = (j + 1..=n).filter(move |_| lumped).map(Lever::Frame);
                frames.chain([Lever::Torque]).map(move |l| (j, l))
            })
            .collect()
    }

    /// The joint each coefficient deflects, in [`terms`](Self::terms)' order, without
    /// allocating.
    pub fn owners(&self, n: usize) -> impl Iterator<Item = usize> + '_ {
        self.joints
            .iter()
            .flat_map(move |&j| std::iter::repeat_n(j, self.per_joint(n, j)))
    }

    /// The typical torque about joint J of the known masses below it (the links', with
    /// them, and the heaviest payload), |g|·Σm·reach (N·m), for the coefficients'
    /// scale; `reach` in the length unit.
    pub fn typical_torque(&self, j: usize, reach: f64) -> f64 {
        let links: f64 = self
            .masses
            .iter()
            .flatten()
            .filter(|p| p.segment >= j)
            .map(|p| p.mass)
            .sum();
        let p = &self.weight.payload;
        let payload = p.levels.iter().fold(p.mass, |a, &b| a.max(b));
        self.weight.per_kg() * (links + payload) * reach
    }
}

/// The levers of every term at θ₀, and, when asked, their derivatives.
#[derive(Debug, Clone, Default)]
pub(crate) struct Levers {
    /// h_t, one per term.
    pub h: Vec<f64>,
    /// ∂h_t/∂θ₀_i, row t (n entries per term), when computed.
    pub rates: Vec<f64>,
    /// The nominal frames they were taken on (a buffer reused pose after pose).
    frames: Vec<Axis>,
}

/// A joint's axis a_j and origin o_j in the base frame, and its frame after its motion.
type Axis = (Vector3<f64>, Vector3<f64>, Frame);

/// The nominal frames' axes and origins at θ₀ per joint into `out`.
fn axes_into(chain: &Chain, theta: &[f64], out: &mut Vec<Axis>) {
    let mut t = Frame::identity();
    out.clear();
    for (j, joint) in chain.joints.iter().enumerate() {
        t *= joint.origin;
        let (a, o) = (t.rotation * joint.axis.into_inner(), t.translation.vector);
        t *= joint.motion(theta[j]);
        out.push((a, o, t));
    }
}

/// ∂h/∂θ_i of the lever h = (ĝ × a_J)·(r − o_J) of a point r that joints i < `limit`
/// move (module docs).
fn lever_rate(
    g: &Vector3<f64>,
    frames: &[Axis],
    kind: JointKind,
    i: usize,
    j: usize,
    limit: usize,
    r: &Vector3<f64>,
) -> f64 {
    let (aj, oj, _) = &frames[j];
    let (ai, oi, _) = &frames[i];
    let lever = g.cross(aj);
    let revolute = kind == JointKind::Revolute;
    if i >= limit {
        0.0
    } else if i < j {
        if revolute {
            g.cross(&ai.cross(aj)).dot(&(r - oj)) + lever.dot(&ai.cross(&(r - oj)))
        } else {
            0.0
        }
    } else if revolute {
        lever.dot(&ai.cross(&(r - oi)))
    } else {
        lever.dot(ai)
    }
}

impl Compliance {
    /// The levers h_{J,L}(θ₀) of [`terms`](Self::terms) (module docs), or with the
    /// masses the torques τ_J(θ₀) (N·m) under a payload of `payload` kg, with their
    /// derivatives in θ₀ when `rates`.
    pub(crate) fn levers_into(&self, chain: &Chain, theta: &[f64], payload: f64, rates: bool, out: &mut Levers) {
        let n = chain.joints.len();
        let Levers {
            h,
            rates: slopes,
            frames,
        } = out;
        axes_into(chain, theta, frames);
        let frames = &frames[..];
        // The tip's lumped mass sits where the payload's does (the tip frame's origin
        // without `[payload]`), so that under one payload k_J and c_J_tip are one.
        let tip = match frames.last() {
            Some((_, _, t)) => (t * nalgebra::Point3::from(self.weight.payload.at)).coords,
            None => Vector3::zeros(),
        };
        let g = self.gravity.into_inner();
        h.clear();
        slopes.clear();
        let weight = self.weight.per_kg();
        let carried = (payload > 0.0 && n > 0).then(|| MassPoint {
            segment: n - 1,
            at: self.weight.payload.at,
            mass: payload,
        });
        let links = self.masses.as_deref().unwrap_or(&[]);
        for (j, term) in self.joints.iter().flat_map(|&j| {
            let frames = (j + 1..=n).filter(|_| self.masses.is_none()).map(Lever::Frame);
            frames.chain([Lever::Torque]).map(move |l| (j, l))
        }) {
            let (aj, oj, _) = &frames[j];
            let lever = g.cross(aj);
            match term {
                Lever::Frame(l) => {
                    let r = if l == n { tip } else { frames[l].1 };
                    h.push(lever.dot(&(r - oj)));
                    if rates {
                        for (i, joint) in chain.joints.iter().enumerate() {
                            slopes.push(lever_rate(&g, frames, joint.kind, i, j, l, &r));
                        }
                    }
                }
                Lever::Torque => {
                    let first = slopes.len();
                    if rates {
                        slopes.resize(first + n, 0.0);
                    }
                    let mut tau = 0.0;
                    for p in links.iter().filter(|p| p.segment >= j).chain(carried.as_ref()) {
                        let r = (frames[p.segment].2 * nalgebra::Point3::from(p.at)).coords;
                        let w = weight * p.mass;
                        tau += w * lever.dot(&(r - oj));
                        if rates {
                            for (i, joint) in chain.joints.iter().enumerate() {
                                slopes[first + i] += w * lever_rate(&g, frames, joint.kind, i, j, p.segment + 1, &r);
                            }
                        }
                    }
                    h.push(tau);
                }
            }
        }
    }

    /// The deflections Δθ (one per joint, zero where not compliant) of the coefficients
    /// `c` (one per term) at the levers `h`.
    pub(crate) fn deflections_into(&self, n: usize, c: &[f64], h: &[f64], out: &mut Vec<f64>) {
        out.clear();
        out.resize(n, 0.0);
        for (t, j) in self.owners(n).enumerate() {
            out[j] += MICRO * c[t] * h[t];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::joint::JointRange;
    use crate::model::spatial::chain::{placement, ChainJoint};
    use rand::{Rng, SeedableRng};

    /// A random 6R chain (mm) with a mass point or two per segment.
    fn random_arm(seed: u64) -> (Chain, Compliance) {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let mut u = |a: f64| rng.random_range(-a..a);
        let joints: Vec<ChainJoint> = (0..6)
            .map(|j| ChainJoint {
                name: format!("j{}", j + 1),
                kind: JointKind::Revolute,
                origin: placement(&[u(300.0), u(300.0), u(300.0), u(1.5), u(1.5), u(1.5)]),
                axis: Unit::new_normalize(Vector3::new(u(1.0), u(1.0), 1.0)),
            })
            .collect();
        let chain = Chain {
            base_link: "base".into(),
            tip_link: "tip".into(),
            joints,
            ranges: vec![JointRange::FULL; 6],
            tip: placement(&[u(100.0), u(100.0), 80.0, 0.0, 0.0, 0.0]),
        };
        let points = (0..9)
            .map(|k| MassPoint {
                segment: k % 6,
                at: Vector3::new(u(200.0), u(200.0), u(200.0)),
                mass: 1.0 + u(1.0).abs() * 20.0,
            })
            .collect();
        let compliance = Compliance {
            joints: vec![1, 2, 4],
            gravity: Unit::new_normalize(Vector3::new(u(0.3), u(0.3), -1.0)),
            weight: Weight {
                payload: Payload::new(Vector3::new(u(50.0), u(50.0), 40.0), 7.5),
                ..Weight::default()
            },
            masses: Some(points),
        };
        (chain, compliance)
    }

    /// The potential energy V(θ) = −|g|·Σ_p m_p·ĝ·r_p(θ) (J, positions in m) of the
    /// links' masses and the payload (the payload's alone in the lumped form).
    fn potential(chain: &Chain, c: &Compliance, theta: &[f64]) -> f64 {
        let (m, w) = (c.masses.as_deref().unwrap_or(&[]), &c.weight);
        let mut frames = vec![];
        axes_into(chain, theta, &mut frames);
        let payload = MassPoint {
            segment: 5,
            at: w.payload.at,
            mass: w.payload.mass,
        };
        -w.gravity
            * m.iter()
                .chain([&payload])
                .map(|p| {
                    let r = (frames[p.segment].2 * nalgebra::Point3::from(p.at)).coords;
                    p.mass * c.gravity.dot(&r) / w.per_metre
                })
                .sum::<f64>()
    }

    /// The gravity torque about each compliant joint is −∂V/∂θ_J (central differences
    /// of the potential energy, step 10⁻⁵ rad: error O(h²·V) ≈ 10⁻⁸ N·m), and the
    /// torques' rates are their own central differences, on random 6R chains: with the
    /// links' masses, and in the lumped form (the payload's torque alone).
    #[test]
    fn torques_are_the_gradient_of_the_potential_energy() {
        for (seed, lumped) in (0..8).flat_map(|s| [(s, false), (s, true)]) {
            let (chain, mut c) = random_arm(seed);
            if lumped {
                c.masses = None;
            }
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(100 + seed);
            let theta: Vec<f64> = (0..6).map(|_| rng.random_range(-3.0..3.0)).collect();
            let mut levers = Levers::default();
            c.levers_into(&chain, &theta, 7.5, true, &mut levers);
            let h = 1e-5;
            let shifted = |i: usize, d: f64| {
                let mut t = theta.clone();
                t[i] += d;
                t
            };
            let size = levers.h.iter().fold(1.0f64, |a, t| a.max(t.abs()));
            // The torque terms, one per compliant joint (after its frames when lumped).
            let torques: Vec<usize> = c
                .terms(6)
                .iter()
                .enumerate()
                .filter(|(_, (_, l))| *l == Lever::Torque)
                .map(|(t, _)| t)
                .collect();
            for (&t, &j) in torques.iter().zip(&c.joints) {
                let fd = -(potential(&chain, &c, &shifted(j, h)) - potential(&chain, &c, &shifted(j, -h))) / (2.0 * h);
                assert!(
                    (levers.h[t] - fd).abs() < 1e-7 * size,
                    "seed {seed} joint {j}: {} vs {fd}",
                    levers.h[t]
                );
                for i in 0..6 {
                    let mut up = Levers::default();
                    let mut down = Levers::default();
                    c.levers_into(&chain, &shifted(i, h), 7.5, false, &mut up);
                    c.levers_into(&chain, &shifted(i, -h), 7.5, false, &mut down);
                    let fd = (up.h[t] - down.h[t]) / (2.0 * h);
                    let rate = levers.rates[t * 6 + i];
                    assert!(
                        (rate - fd).abs() < 1e-6 * size,
                        "seed {seed} ∂τ{j}/∂θ{i}: {rate} vs {fd}"
                    );
                }
            }
        }
    }
}
