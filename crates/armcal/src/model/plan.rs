//! Calibration plans (the m poses Q_i of the paper, §II) and measurements (Q_i, P_i).

use crate::error::DataError;
use crate::model::planar::arm::PlanarArm;
use crate::model::planar::geometric_errors::GeometricErrors;

/// A calibration plan: m poses of n joint angles (rad), stored row by row.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    n: usize,
    q: Vec<f64>,
}

impl Plan {
    /// A plan from rows of n joint angles each (rad).
    pub fn from_rows<R: AsRef<[f64]>>(n: usize, rows: &[R]) -> Result<Plan, DataError> {
        let mut q = Vec::with_capacity(n * rows.len());
        for (i, r) in rows.iter().enumerate() {
            let r = r.as_ref();
            if r.len() != n {
                return Err(DataError::PoseWidth {
                    pose: i + 1,
                    expected: n,
                    found: r.len(),
                });
            }
            q.extend_from_slice(r);
        }
        Ok(Plan { n, q })
    }

    /// A plan from a flat row-major buffer of m·n angles (rad).
    pub fn from_flat(n: usize, q: Vec<f64>) -> Result<Plan, DataError> {
        if n == 0 || !q.len().is_multiple_of(n) {
            return Err(DataError::PoseWidth {
                pose: q.len() / n.max(1) + 1,
                expected: n,
                found: q.len() % n.max(1),
            });
        }
        Ok(Plan { n, q })
    }

    /// Number of joints n.
    pub fn n(&self) -> usize {
        self.n
    }
    /// Number of poses m.
    pub fn m(&self) -> usize {
        self.q.len() / self.n
    }
    /// The joint angles of pose i (0-based).
    pub fn pose(&self, i: usize) -> &[f64] {
        &self.q[i * self.n..(i + 1) * self.n]
    }
    /// Iterator over poses.
    pub fn poses(&self) -> impl ExactSizeIterator<Item = &[f64]> + '_ {
        self.q.chunks_exact(self.n)
    }
    /// The plan in the readings of `arm`'s URDF joints, q = s·(θ − c)
    /// ([`crate::model::planar::joint_map`]); unchanged for an arm without a joint map. What
    /// every file, document and array that users see holds.
    pub fn to_file(&self, arm: &PlanarArm) -> Plan {
        Plan {
            n: self.n,
            q: self.poses().flat_map(|t| arm.readings_of_angles(t)).collect(),
        }
    }

    /// The plan of URDF joint readings `self` in model (1)'s angles θ = s·q + c, the
    /// inverse of [`Plan::to_file`].
    pub fn from_file(self, arm: &PlanarArm) -> Plan {
        if arm.joint_map().is_none() {
            return self;
        }
        Plan {
            n: self.n,
            q: self.poses().flat_map(|q| arm.angles_of_readings(q.to_vec())).collect(),
        }
    }

    /// The flat row-major buffer.
    pub fn as_flat(&self) -> &[f64] {
        &self.q
    }

    /// Checks the plan against the arm: n angles per pose, finite, within the limits,
    /// and at least one pose.
    pub fn check(&self, arm: &PlanarArm) -> Result<(), DataError> {
        if self.m() == 0 {
            return Err(DataError::Empty);
        }
        for (i, p) in self.poses().enumerate() {
            arm.check_pose(i + 1, p)?;
        }
        Ok(())
    }

    /// Checks a plan that is to be measured: [`Plan::check`], and every pose's nominal
    /// end-effector inside the arm's region (the field of view), when it has one.
    pub fn check_measurable(&self, arm: &PlanarArm) -> Result<(), DataError> {
        self.check(arm)?;
        if let Some(region) = arm.region() {
            for (i, q) in self.poses().enumerate() {
                let point = crate::model::planar::kinematics::position(arm, q, None);
                if !region.contains(point) {
                    return Err(DataError::OutsideRegion {
                        pose: i + 1,
                        point,
                        x: region.x,
                        y: region.y,
                    });
                }
            }
        }
        Ok(())
    }

    /// The largest |q_j| over the plan for joints j ≥ 2 (rad); 0 for n = 1.
    pub fn max_relative_angle(&self) -> f64 {
        self.poses()
            .flat_map(|p| p.iter().skip(1).map(|a| a.abs()))
            .fold(0.0, f64::max)
    }
}

/// Measurements: the plan's poses (commanded or encoder joint angles) and what the
/// device observed at each, d values per pose (the end-effector's (x, y) for a planar
/// arm, P_i of eq. (3); marker points or a pose for a spatial one).
#[derive(Debug, Clone, PartialEq)]
pub struct Measurements {
    /// The poses at which the arm was measured.
    pub plan: Plan,
    /// m·d observations, pose by pose.
    pub observations: Vec<f64>,
}

impl Measurements {
    /// The residual vectors P_i − f(Q_i) of eq. (3) of a planar arm: the measured
    /// positions minus model (1) of `arm` with `errors` (the nominal arm with `None`).
    pub fn residuals(&self, arm: &PlanarArm, errors: Option<&GeometricErrors>) -> Vec<[f64; 2]> {
        self.plan
            .poses()
            .zip(self.xy())
            .map(|(q, xy)| {
                let f = crate::model::planar::kinematics::position(arm, q, errors);
                [xy[0] - f[0], xy[1] - f[1]]
            })
            .collect()
    }

    /// Pairs a plan with its measured planar positions.
    pub fn new(plan: Plan, xy: Vec<[f64; 2]>) -> Result<Measurements, DataError> {
        if plan.m() != xy.len() {
            return Err(DataError::PoseWidth {
                pose: xy.len().min(plan.m()) + 1,
                expected: plan.m(),
                found: xy.len(),
            });
        }
        Measurements::from_observations(plan, xy.into_iter().flatten().collect())
    }

    /// Pairs a plan with its observations, m·d values pose by pose, every one finite.
    pub fn from_observations(plan: Plan, observations: Vec<f64>) -> Result<Measurements, DataError> {
        let m = plan.m();
        if m == 0 {
            return Err(DataError::Empty);
        }
        if !observations.len().is_multiple_of(m) || observations.is_empty() {
            return Err(DataError::Length {
                field: "observations",
                expected: m * (observations.len() / m).max(1),
                found: observations.len(),
            });
        }
        let d = observations.len() / m;
        if let Some(k) = observations.iter().position(|v| !v.is_finite()) {
            let field = if d == 2 {
                ["x", "y"][k % 2].to_string()
            } else {
                format!("observation {}", k % d + 1)
            };
            return Err(DataError::NotFinite {
                pose: k / d + 1,
                field,
                value: observations[k],
            });
        }
        Ok(Measurements { plan, observations })
    }

    /// Number of poses m.
    pub fn m(&self) -> usize {
        self.plan.m()
    }

    /// The size d of one observation.
    pub fn dim(&self) -> usize {
        self.observations.len() / self.m().max(1)
    }

    /// Pose i's observation (0-based).
    pub fn observation(&self, i: usize) -> &[f64] {
        let d = self.dim();
        &self.observations[i * d..(i + 1) * d]
    }

    /// The measured positions P_i = (x_i, y_i) of a planar arm (d = 2).
    pub fn xy(&self) -> &[[f64; 2]] {
        debug_assert_eq!(self.dim(), 2);
        self.observations.as_chunks::<2>().0
    }

    /// The measured positions of a planar arm, to change in place (d = 2).
    pub fn xy_mut(&mut self) -> &mut [[f64; 2]] {
        debug_assert_eq!(self.dim(), 2);
        self.observations.as_chunks_mut::<2>().0
    }
}
