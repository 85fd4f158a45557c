//! What in the data points to a wrong convention rather than to geometric errors, each
//! with the number that points to it: the base frame, a joint coupling of the
//! controller, the marker order (docs/theory.md §7, "Diagnosis").
//!
//! All three compare the uncalibrated model's positions p_i with the measured ones y_i
//! after the best rigid registration (R, t) = argmin Σ‖R·p_i + t − y_i‖² (Kabsch:
//! H = Σ (p_i − p̄)(y_i − ȳ)ᵀ = U·S·Vᵀ, R = V·diag(1, 1, det(V·Uᵀ))·Uᵀ, t = ȳ − R·p̄),
//! so that data in another frame than the base do not hide the other two:
//! - **base frame**: the registered RMS is far below the raw one;
//! - **coupling**: a candidate θ_J = q_J ± q_P (P before J, both revolute) brings the
//!   registered RMS far below that of the readings as the robot file maps them;
//! - **marker order**: a permutation of the measured markers (up to four) does.
//!
//! "Far below" is [`FAR_BELOW`] of the baseline. At most [`SAMPLE_POSES`] evenly spaced
//! poses are used, so the search costs a bounded number of forward passes.

use nalgebra::{Matrix3, Vector3};

use crate::model::calibration_model::{CalibrationModel, JointKind};
use crate::model::plan::Measurements;
use crate::model::robot::Robot;
use crate::model::spatial::arm::{CouplingTerm, Measure, SpatialArm};

/// A finding counts when its RMS is below this fraction of the baseline's.
pub const FAR_BELOW: f64 = 0.25;

/// Poses the search uses at most.
pub const SAMPLE_POSES: usize = 2000;

/// The best rigid registration of predicted onto measured points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Registration {
    /// The RMS distance after registration (length unit).
    pub rms: f64,
    /// ‖t‖ of the registration (length unit).
    pub translation: f64,
    /// The rotation angle of R (degrees).
    pub angle_deg: f64,
}

/// The conventions the data point to (module docs).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Conventions {
    /// RMS of the raw nominal residual over the sampled points.
    pub raw_rms: f64,
    /// The registration of the nominal model, when it is far better than the raw
    /// residual: the data are in another frame.
    pub base_frame: Option<Registration>,
    /// A coupling (joint, plus, factor; 0-based joints) and its registered RMS against
    /// the registered RMS without it, when it is far better.
    pub coupling: Option<(CouplingTerm, f64, f64)>,
    /// A marker order (the measured marker each model marker is, 0-based) and its
    /// registered RMS against the order as read, when it is far better.
    pub marker_order: Option<(Vec<usize>, f64, f64)>,
}

/// The Kabsch registration of `p` onto `y` (module docs).
pub fn register(p: &[Vector3<f64>], y: &[Vector3<f64>]) -> Registration {
    let n = p.len().max(1) as f64;
    let pc = p.iter().sum::<Vector3<f64>>() / n;
    let yc = y.iter().sum::<Vector3<f64>>() / n;
    let mut h = Matrix3::zeros();
    for (a, b) in p.iter().zip(y) {
        h += (a - pc) * (b - yc).transpose();
    }
    let svd = h.svd(true, true);
    let (Some(u), Some(vt)) = (svd.u, svd.v_t) else {
        return Registration {
            rms: f64::INFINITY,
            translation: 0.0,
            angle_deg: 0.0,
        };
    };
    let v = vt.transpose();
    let mut d = Matrix3::identity();
    d[(2, 2)] = (v * u.transpose()).determinant().signum();
    let r = v * d * u.transpose();
    let t = yc - r * pc;
    let ss: f64 = p.iter().zip(y).map(|(a, b)| (r * a + t - b).norm_squared()).sum();
    let cos = ((r.trace() - 1.0) / 2.0).clamp(-1.0, 1.0);
    Registration {
        rms: (ss / n).sqrt(),
        translation: t.norm(),
        angle_deg: cos.acos().to_degrees(),
    }
}

/// The sampled poses' indices: at most [`SAMPLE_POSES`], evenly spaced.
fn sample(m: usize) -> Vec<usize> {
    let k = m.min(SAMPLE_POSES);
    (0..k).map(|i| i * m / k.max(1)).collect()
}

/// The nominal points of `arm` at the sampled poses, and the measured ones (in the
/// model's marker order `order`).
fn points(
    arm: &SpatialArm,
    data: &Measurements,
    poses: &[usize],
    order: &[usize],
) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
    let d = arm.obs_dim();
    let k = match arm.measure {
        Measure::Position { .. } => arm.markers(),
        Measure::Pose => 1,
    };
    let zero = vec![0.0; arm.param_count()];
    let mut f = vec![0.0; d];
    let (mut p, mut y) = (Vec::with_capacity(poses.len() * k), Vec::with_capacity(poses.len() * k));
    for &i in poses {
        arm.predict(data.plan.pose(i), &zero, &mut f);
        let obs = data.observation(i);
        for (a, &b) in order.iter().enumerate().take(k) {
            p.push(Vector3::new(f[3 * a], f[3 * a + 1], f[3 * a + 2]));
            y.push(Vector3::new(obs[3 * b], obs[3 * b + 1], obs[3 * b + 2]));
        }
    }
    (p, y)
}

/// Every permutation of 0..k (k ≤ 4), the identity first.
fn permutations(k: usize) -> Vec<Vec<usize>> {
    let mut out = vec![(0..k).collect::<Vec<_>>()];
    if !(2..=4).contains(&k) {
        return out;
    }
    fn rec(prefix: &mut Vec<usize>, k: usize, out: &mut Vec<Vec<usize>>) {
        if prefix.len() == k {
            if prefix.iter().enumerate().any(|(i, &v)| i != v) {
                out.push(prefix.clone());
            }
            return;
        }
        for v in 0..k {
            if !prefix.contains(&v) {
                prefix.push(v);
                rec(prefix, k, out);
                prefix.pop();
            }
        }
    }
    rec(&mut Vec::new(), k, &mut out);
    out
}

/// The conventions of `data` under a spatial `robot` (module docs); `None` for a planar
/// arm (its readings map is its own) or without data.
pub fn conventions(robot: &Robot, data: &Measurements) -> Option<Conventions> {
    let arm = robot.spatial()?;
    if data.m() == 0 {
        return None;
    }
    let poses = sample(data.m());
    let k = match arm.measure {
        Measure::Position { .. } => arm.markers(),
        Measure::Pose => 1,
    };
    let identity: Vec<usize> = (0..k).collect();
    let (p, y) = points(arm, data, &poses, &identity);
    let raw_rms = (p.iter().zip(&y).map(|(a, b)| (a - b).norm_squared()).sum::<f64>() / p.len().max(1) as f64).sqrt();
    let base = register(&p, &y);
    let mut out = Conventions {
        raw_rms,
        ..Conventions::default()
    };
    if base.rms < FAR_BELOW * raw_rms {
        out.base_frame = Some(base);
    }
    // A coupling the robot file does not give.
    let n = arm.n();
    let mut best: Option<(CouplingTerm, f64)> = None;
    for joint in 1..n {
        for plus in 0..joint {
            let revolute = |j: usize| arm.chain.joints[j].kind == JointKind::Revolute;
            if !(revolute(joint) && revolute(plus)) || arm.coupling.terms.iter().any(|t| t.joint == joint) {
                continue;
            }
            for factor in [1.0, -1.0] {
                let term = CouplingTerm { joint, plus, factor };
                let mut candidate = arm.clone();
                candidate.coupling.terms.push(term);
                let (pc, yc) = points(&candidate, data, &poses, &identity);
                let r = register(&pc, &yc).rms;
                if best.is_none_or(|(_, b)| r < b) {
                    best = Some((term, r));
                }
            }
        }
    }
    if let Some((term, r)) = best.filter(|(_, r)| *r < FAR_BELOW * base.rms) {
        out.coupling = Some((term, r, base.rms));
    }
    // Another marker order.
    if let Some((order, r)) = permutations(k)
        .into_iter()
        .skip(1)
        .map(|order| {
            let (pm, ym) = points(arm, data, &poses, &order);
            let r = register(&pm, &ym).rms;
            (order, r)
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .filter(|(_, r)| *r < FAR_BELOW * base.rms)
    {
        out.marker_order = Some((order, r, base.rms));
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Rotation3;

    /// Kabsch recovers a known rigid motion exactly: the registered RMS is at rounding
    /// level and the angle and translation are those applied.
    #[test]
    fn registration_recovers_a_rigid_motion() {
        let r = Rotation3::from_euler_angles(0.3, -0.2, 1.1);
        let t = Vector3::new(100.0, -50.0, 20.0);
        let p: Vec<Vector3<f64>> = (0..20)
            .map(|i| {
                let x = i as f64;
                Vector3::new(x.sin() * 300.0, (1.3 * x).cos() * 200.0, x * 10.0)
            })
            .collect();
        let y: Vec<Vector3<f64>> = p.iter().map(|a| r * a + t).collect();
        let reg = register(&p, &y);
        assert!(reg.rms < 1e-9, "{reg:?}");
        assert!((reg.translation - t.norm()).abs() < 1e-9);
        assert!((reg.angle_deg - r.angle().to_degrees()).abs() < 1e-9);
    }

    #[test]
    fn permutations_start_with_the_identity() {
        let p = permutations(3);
        assert_eq!(p.len(), 6);
        assert_eq!(p[0], vec![0, 1, 2]);
        assert_eq!(permutations(5).len(), 1);
    }
}
