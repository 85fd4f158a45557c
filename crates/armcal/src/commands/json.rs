//! Small conversions shared by the JSON documents: radians to degrees, and non-finite
//! numbers to `null` (JSON has no NaN or ∞).

use serde_json::Value;

/// Degrees of a radian slice.
pub(crate) fn deg(v: &[f64]) -> Vec<f64> {
    v.iter().map(|r| r.to_degrees()).collect()
}

/// A JSON number, or `null` when not finite.
pub(crate) fn num(v: f64) -> Value {
    if v.is_finite() {
        serde_json::json!(v)
    } else {
        Value::Null
    }
}
