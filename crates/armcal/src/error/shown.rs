//! Numbers in messages.

/// A number as messages show it: plainly, or in scientific notation when it is very
/// large or very small (1e300 would otherwise print three hundred digits).
pub fn shown(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && a.is_finite() && !(1e-4..1e9).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}
