//! The paper's arms, errors and noise, and its printed figures kept as data beside the
//! code that checks them (Table III, §VI).

use crate::model::planar::arm::{PlanarArm, PlanarArmSpec};

use crate::model::planar::geometric_errors::GeometricErrors;

/// The paper's link lengths (mm), §V and §VI.
pub const PAPER_LENGTHS: [f64; 4] = [260.0, 180.0, 120.0, 100.0];
/// The paper's length deviations Δl (mm), §VI.
pub const PAPER_DL: [f64; 4] = [1.5, -0.6, -0.4, 0.7];
/// The paper's joint offsets Δq (degrees), §VI.
pub const PAPER_DQ_DEG: [f64; 4] = [0.5, -0.5, 0.7, -0.3];
/// The paper's measurement sigma (mm), §VI.
pub const PAPER_SIGMA: f64 = 0.1;

/// One printed row of Table III: (n, m, ΔL column (mm), Δq column (deg)), as printed.
pub(crate) struct PrintedRow {
    pub(crate) n: usize,
    pub(crate) m: usize,
    pub(crate) dl: &'static [f64],
    pub(crate) dq: &'static [f64],
}

/// Table III of the paper, "Estimation of identification accuracy of geometrical
/// parameters", transcribed as printed (the Δq column holds Δθ figures, docs/theory.md §1).
pub(crate) const TABLE3_PRINTED: [PrintedRow; 6] = [
    // Table III, row "2-links manipulator", column "3 experimental points".
    PrintedRow {
        n: 2,
        m: 3,
        dl: &[0.058, 0.058],
        dq: &[0.013, 0.018],
    },
    // Table III, row "2-links manipulator", column "20 experimental points".
    PrintedRow {
        n: 2,
        m: 20,
        dl: &[0.058, 0.058],
        dq: &[0.005, 0.007],
    },
    // Table III, row "3-links manipulator", column "3 experimental points".
    PrintedRow {
        n: 3,
        m: 3,
        dl: &[0.058, 0.058, 0.058],
        dq: &[0.013, 0.018, 0.027],
    },
    // Table III, row "3-links manipulator", column "20 experimental points".
    PrintedRow {
        n: 3,
        m: 20,
        dl: &[0.022, 0.022, 0.022],
        dq: &[0.005, 0.007, 0.011],
    },
    // Table III, row "4-links manipulator", column "3 experimental points".
    PrintedRow {
        n: 4,
        m: 3,
        dl: &[0.058, 0.058, 0.058, 0.058],
        dq: &[0.013, 0.018, 0.027, 0.033],
    },
    // Table III, row "4-links manipulator", column "20 experimental points".
    PrintedRow {
        n: 4,
        m: 20,
        dl: &[0.022, 0.022, 0.022, 0.022],
        dq: &[0.005, 0.007, 0.011, 0.013],
    },
];

/// §VI: "to satisfy an accuracy of 0.001 mm for linear parameters it is required to carry
/// out 100 experiments, which will provide accuracy for angular parameters 0.002°,
/// 0.003°, 0.005° and 0.006°".
pub(crate) const SEC6_TARGET_MM: f64 = 0.001;
pub(crate) const SEC6_PRINTED_EXPERIMENTS: usize = 100;
pub(crate) const SEC6_PRINTED_ANGLES_DEG: [f64; 4] = [0.002, 0.003, 0.005, 0.006];
/// §VI: "the identification error reduces from 0.022 mm to 0.005 mm while the experiment
/// number increases from 4 to 20".
pub(crate) const SEC6_PRINTED_REDUCTION_MM: (f64, f64) = (0.022, 0.005);
pub(crate) const SEC6_PRINTED_REDUCTION_M: (usize, usize) = (4, 20);

/// The paper's arm with n links.
pub fn paper_arm(n: usize) -> PlanarArm {
    PlanarArm::new(PlanarArmSpec {
        name: Some(format!("paper-{n}link")),
        lengths: PAPER_LENGTHS[..n].to_vec(),
        sigma: Some(PAPER_SIGMA),
        ..PlanarArmSpec::default()
    })
    .expect("the paper's lengths are valid")
}

/// The paper's errors for n links.
pub fn paper_errors(n: usize) -> GeometricErrors {
    GeometricErrors {
        dl: PAPER_DL[..n].to_vec(),
        dq: PAPER_DQ_DEG[..n].iter().map(|d| d.to_radians()).collect(),
        base: None,
    }
}
