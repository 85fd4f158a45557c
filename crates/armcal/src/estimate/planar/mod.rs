//! The planar arm's fast estimators: the exact complex linear least squares of model
//! (1) (`exact`, docs/theory.md §2) and its generalised form under a `[noise]` table
//! (`gls`).

pub mod exact;
pub mod gls;
