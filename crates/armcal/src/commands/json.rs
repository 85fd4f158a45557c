//! Small conversions shared by the JSON documents: radians to degrees, and a document
//! to its JSON value (non-finite numbers become `null`: JSON has no NaN or ∞).

use serde_json::Value;

/// Degrees of a radian slice.
pub(crate) fn deg(v: &[f64]) -> Vec<f64> {
    v.iter().map(|r| r.to_degrees()).collect()
}

/// A document as a JSON value (what every outcome's `to_json` returns, for a caller
/// that has built the document already). The documents are plain data (numbers, strings,
/// vectors, options and nested documents; maps with string keys), for which
/// serialisation cannot fail; non-finite numbers become `null`, as JSON has no NaN or ∞.
pub fn to_value<T: serde::Serialize>(doc: &T) -> Value {
    serde_json::to_value(doc).unwrap_or(Value::Null)
}
