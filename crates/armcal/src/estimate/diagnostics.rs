//! Diagnostics of an identification: is σ̂ consistent with the measuring device's σ,
//! which poses are outliers, which parameters are poorly identified.
//!
//! Under the model, (2m − p)·σ̂²/σ² ~ χ²(2m − p), and each pose's residual vector has
//! |r_i|² ≈ σ²·χ²(2) (leverage neglected), so P(|r_i| > c·σ) = e^{−c²/2}.

use crate::estimate::Identification;
use crate::model::arm::Arm;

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

/// The outlier threshold c for m poses: a pose is flagged when |r_i| > c·σ, with
/// c = √(2·ln(100·m)) so that a clean data set flags any pose with probability ≈ 1%.
pub fn outlier_threshold(m: usize) -> f64 {
    (2.0 * (100.0 * m.max(1) as f64).ln()).sqrt()
}

/// Poses whose residual exceeds the outlier threshold: (0-based pose, |r_i|, |r_i|/σ).
pub fn outliers(res: &Identification, sigma: f64) -> Vec<(usize, f64, f64)> {
    let c = outlier_threshold(res.m);
    res.residuals
        .iter()
        .enumerate()
        .map(|(i, r)| (i, r[0].hypot(r[1])))
        .filter(|&(_, d)| d > c * sigma)
        .map(|(i, d)| (i, d, d / sigma))
        .collect()
}

/// A parameter whose standard error is much larger than an optimal plan of the same
/// size would give (σ/√m for Δl_k, σ/(√m·l_k) for Δθ_k, formula (25)).
#[derive(Debug, Clone, PartialEq)]
pub struct PoorParameter {
    /// Name, e.g. "Δθ3".
    pub name: String,
    /// Standard error, in the output unit: degrees for Δθ, the length unit for Δl.
    pub std: f64,
    /// The unit of `std`: "°" or "" (the length unit).
    pub unit: &'static str,
    /// Ratio to the optimal plan's.
    pub ratio: f64,
}

/// Parameters with standard errors more than `factor` times the optimal plan's.
pub fn poorly_identified(arm: &Arm, res: &Identification, factor: f64) -> Vec<PoorParameter> {
    let (Some(cov), Some(s)) = (&res.covariance, res.sigma_hat) else {
        return Vec::new();
    };
    let base = s / (res.m as f64).sqrt();
    let mut out = Vec::new();
    for (k, (&sd, &l)) in cov.dtheta_std().iter().zip(arm.lengths()).enumerate() {
        let ratio = sd / (base / l);
        if ratio > factor {
            out.push(PoorParameter {
                name: format!("Δθ{}", k + 1),
                std: sd.to_degrees(),
                unit: "°",
                ratio,
            });
        }
    }
    for (k, &sd) in cov.dl_std().iter().enumerate() {
        let ratio = sd / base;
        if ratio > factor {
            out.push(PoorParameter {
                name: format!("Δl{}", k + 1),
                std: sd,
                unit: "",
                ratio,
            });
        }
    }
    out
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
/// Under `arm`'s joint map the angles are the URDF readings' (`model::joint_map`).
pub fn parameter_rows(arm: &crate::model::arm::Arm, r: &Identification) -> Vec<ParameterRow> {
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
