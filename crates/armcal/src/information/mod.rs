//! The information layer: what a plan tells about the parameters. For every model the
//! whitened information matrix, its criteria and rank verdict (`matrix`), the
//! identified set (`identifiable_set`) and the observability indices
//! (`observability`); for the planar arm the complex information G = EᴴE with its
//! covariance (16), the paper's criteria and D*, the weighted information under a
//! `[noise]` table and the accuracy (24)–(25) (`planar/`).

pub mod criterion;
pub mod identifiable_set;
pub mod matrix;
pub mod observability;
pub mod planar;

pub use criterion::Criterion;
pub use planar::information::*;
