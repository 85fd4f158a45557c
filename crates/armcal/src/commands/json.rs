//! Small conversions shared by the JSON documents: radians to degrees, and a document
//! to its JSON value (non-finite numbers become `null`: JSON has no NaN or ∞).

use serde_json::Value;

/// Degrees of a radian slice.
pub(crate) fn deg(v: &[f64]) -> Vec<f64> {
    v.iter().map(|r| r.to_degrees()).collect()
}

/// A document as a JSON value. The documents are plain data (numbers, strings,
/// vectors, options and nested documents; maps with string keys), for which
/// serialisation cannot fail; non-finite numbers become `null`, as JSON has no NaN or ∞.
pub(crate) fn to_value<T: serde::Serialize>(doc: &T) -> Value {
    serde_json::to_value(doc).unwrap_or(Value::Null)
}

/// Predicted standard deviations of the parameters: Δl_k (length), Δθ_k and Δq_k (deg),
/// and the base (length) when identified.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StdDocument {
    /// σ(Δl_k).
    pub dl_std: Vec<f64>,
    /// σ(Δθ_k) (deg).
    pub dtheta_std: Vec<f64>,
    /// σ(Δq_k) (deg).
    pub dq_std: Vec<f64>,
    /// σ(x₀), σ(y₀), when identified.
    pub base_std: Option<[f64; 2]>,
}

impl StdDocument {
    /// The standard deviations of a covariance (16).
    pub fn of(c: &crate::information::Covariance) -> StdDocument {
        StdDocument {
            dl_std: c.dl_std(),
            dtheta_std: deg(&c.dtheta_std()),
            dq_std: deg(&c.dq_std()),
            base_std: c.base_std(),
        }
    }
}
