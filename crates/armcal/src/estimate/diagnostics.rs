//! The statistics behind the warnings of `estimate::warnings`: σ̂ against the measuring
//! device's σ by the χ² distribution, the normal and χ² quantiles, and the numbers of
//! the table of identified errors.
//!
//! Under the model, (d·m − p)·σ̂²/σ² ~ χ²(d·m − p).

use crate::estimate::Identification;

/// The standard normal quantile at 0.995 (two-sided 99%).
const Z_995: f64 = 2.575_829_303_548_901;

/// The χ²(k) quantile at the normal quantile z by the Wilson–Hilferty approximation
/// k·(1 − 2/(9k) + z·√(2/(9k)))³. At the 0.5% and 99.5% points its relative error is
/// about 3% for k = 10 and below 1% for k ≥ 40 (tests compare it with tabulated values).
pub fn chi2_quantile(k: f64, z: f64) -> f64 {
    let a = 2.0 / (9.0 * k);
    (k * (1.0 - a + z * a.sqrt()).powi(3)).max(0.0)
}

/// `v` with `digits` significant digits, plain for 1e-4 ≤ |v| < 1e6 and scientific
/// otherwise, so that messages keep their digits in any length unit.
pub fn significant(v: f64, digits: usize) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    if v == 0.0 {
        return "0".into();
    }
    let e = v.abs().log10().floor() as i32;
    if (-4..6).contains(&e) {
        let decimals = (digits as i32 - 1 - e).max(0) as usize;
        format!("{v:.decimals$}")
    } else {
        format!("{v:.prec$e}", prec = digits.saturating_sub(1))
    }
}

/// `v` to the decimal place of the third significant digit of its standard error
/// `sd`, so that small units keep their digits (−0.0005736 m, not −0.0006); six
/// significant digits without a standard error.
pub fn to_precision(v: f64, sd: f64) -> String {
    if !(sd.is_finite() && sd > 0.0) {
        return significant(v, 6);
    }
    let decimals = (2 - sd.log10().floor() as i32).clamp(0, 15) as usize;
    let s = format!("{v:.decimals$}");
    // −0.000 prints as 0.000.
    if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// σ̂ disagrees with the expected σ beyond the 99% χ² interval.
#[derive(Debug, Clone, PartialEq)]
pub struct SigmaWarning {
    /// The estimate σ̂.
    pub sigma_hat: f64,
    /// The expected σ (robot file or command line).
    pub sigma: f64,
    /// Degrees of freedom 2m − p.
    pub dof: usize,
    /// The 99% interval for σ̂ under the model.
    pub interval: (f64, f64),
}

impl std::fmt::Display for SigmaWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let why = if self.sigma_hat > self.interval.1 {
            "larger: the model misses something (an unmodelled error, outliers) or the device is noisier than its sigma"
        } else {
            "smaller: the sigma is pessimistic, or the data were smoothed"
        };
        write!(
            f,
            "σ̂ = {} is outside the 99% interval [{}, {}] expected for σ = {} with {} degrees of freedom; it is {why}",
            significant(self.sigma_hat, 4),
            significant(self.interval.0, 4),
            significant(self.interval.1, 4),
            significant(self.sigma, 4),
            self.dof
        )
    }
}

/// Checks σ̂ against σ by the χ² distribution at 99% (two-sided).
pub fn sigma_consistency(sigma_hat: f64, sigma: f64, dof: usize) -> Option<SigmaWarning> {
    if dof == 0 || sigma.is_nan() || sigma <= 0.0 || !sigma_hat.is_finite() {
        return None;
    }
    let k = dof as f64;
    let lo = sigma * (chi2_quantile(k, -Z_995) / k).sqrt();
    let hi = sigma * (chi2_quantile(k, Z_995) / k).sqrt();
    (sigma_hat < lo || sigma_hat > hi).then_some(SigmaWarning {
        sigma_hat,
        sigma,
        dof,
        interval: (lo, hi),
    })
}

/// erfc(x), the complementary error function, by the Chebyshev fit of Numerical
/// Recipes (§6.2, `erfcc`): fractional error below 1.2e-7 everywhere.
pub fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98 + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

/// P(χ²(d) > x) for a whole number of degrees of freedom d ≥ 1: the regularised upper
/// incomplete gamma function Q(d/2, x/2), from Q(½, y) = erfc(√y) or Q(1, y) = e^{−y}
/// by Q(a + 1, y) = Q(a, y) + yᵃ·e^{−y}/Γ(a + 1).
pub fn chi2_upper_tail(d: usize, x: f64) -> f64 {
    let y = (x / 2.0).max(0.0);
    // `gamma` is Γ(a + 1) as a steps by 1 (Γ(a + 1) = a·Γ(a), Γ(3/2) = √π/2).
    let (mut a, mut q, mut gamma) = if d.is_multiple_of(2) {
        (1.0, (-y).exp(), 1.0)
    } else {
        (0.5, erfc(y.sqrt()), std::f64::consts::PI.sqrt() / 2.0)
    };
    while 2.0 * a < d as f64 {
        q += y.powf(a) * (-y).exp() / gamma;
        a += 1.0;
        gamma *= a;
    }
    q.clamp(0.0, 1.0)
}

/// The χ²(d) upper quantile: the x with P(χ²(d) > x) = p, 0 < p < 1, by bisection on
/// [`chi2_upper_tail`] (to 1e-12 relative).
pub fn chi2_upper_quantile(d: usize, p: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 10.0 * d as f64 + 100.0);
    while chi2_upper_tail(d, hi) > p {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if chi2_upper_tail(d, mid) > p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// The standard normal quantile Φ⁻¹(p), 0 < p < 1, by Acklam's rational
/// approximation (relative error below 1.2e-9 over (0, 1)).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969683028665376e1,
        2.209460984245205e2,
        -2.759285104469687e2,
        1.383_577_518_672_69e2,
        -3.066479806614716e1,
        2.506628277459239,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e1,
        1.615858368580409e2,
        -1.556989798598866e2,
        6.680131188771972e1,
        -1.328068155288572e1,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-3,
        -3.223964580411365e-1,
        -2.400758277161838,
        -2.549732539343734,
        4.374664141464968,
        2.938163982698783,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-3,
        3.224671290700398e-1,
        2.445134137142996,
        3.754408661907416,
    ];
    let tail = |q: f64| {
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    };
    if !(p > 0.0 && p < 1.0) {
        return if p <= 0.0 { f64::NEG_INFINITY } else { f64::INFINITY };
    }
    if p < 0.02425 {
        tail((-2.0 * p.ln()).sqrt())
    } else if p > 1.0 - 0.02425 {
        -tail((-2.0 * (1.0 - p).ln()).sqrt())
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// One row of the table of identified errors, the one table of the CLI and the report.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterRow {
    /// The parameter with its unit, e.g. "Δl2 (length)" or "Δq1 (deg)".
    pub label: String,
    /// The estimate, in the label's unit.
    pub estimate: f64,
    /// Its standard error, when the identification has a covariance.
    pub std: Option<f64>,
}

impl ParameterRow {
    /// The estimate to the precision its standard error supports, the standard error to
    /// 3 significant digits, and the 95 % interval estimate ± 1.96·std; `missing` for
    /// the last two without a covariance.
    pub fn cells(&self, missing: &str) -> [String; 3] {
        let v = self.estimate;
        match self.std {
            Some(s) => [
                to_precision(v, s),
                significant(s, 3),
                format!("[{}, {}]", to_precision(v - 1.96 * s, s), to_precision(v + 1.96 * s, s)),
            ],
            None => [significant(v, 6), missing.into(), missing.into()],
        }
    }
}

/// The identified errors as table rows: Δl_k (length), Δθ_k and Δq_k (deg), then the
/// base (x₀, y₀) when identified, each with its standard error from the covariance (16).
/// Under `arm`'s joint map the angles are the URDF readings' (`model::planar::joint_map`).
pub fn parameter_rows(arm: &crate::model::planar::arm::PlanarArm, r: &Identification) -> Vec<ParameterRow> {
    let cov = r.covariance.as_ref();

    let row = |label: String, estimate: f64, std: Option<f64>| ParameterRow { label, estimate, std };
    let mut rows = Vec::with_capacity(3 * r.n + 2);
    for k in 0..r.n {
        rows.push(row(
            format!("Δl{} (length)", k + 1),
            r.errors.dl[k],
            cov.map(|c| c.dl_std()[k]),
        ));
    }
    for k in 0..r.n {
        rows.push(row(
            format!("Δθ{} (deg)", k + 1),
            arm.orientation_sign() * r.dtheta[k].to_degrees(),
            cov.map(|c| c.dtheta_std()[k].to_degrees()),
        ));
    }
    for k in 0..r.n {
        rows.push(row(
            format!("Δq{} (deg)", k + 1),
            arm.offset_sign(k) * r.errors.dq[k].to_degrees(),
            cov.map(|c| c.dq_std()[k].to_degrees()),
        ));
    }
    if let Some(b) = r.errors.base {
        let bs = cov.and_then(|c| c.base_std());
        rows.push(row("x0 (length)".into(), b[0], bs.map(|v| v[0])));
        rows.push(row("y0 (length)".into(), b[1], bs.map(|v| v[1])));
    }
    rows
}
