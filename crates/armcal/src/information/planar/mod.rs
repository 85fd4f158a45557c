//! The planar arm's information (docs/theory.md §2–§5): the complex information matrix
//! G = EᴴE, identifiability and the covariance (16) (`information`), the criteria of G
//! and the paper's D* (`criteria`), the weighted information under a `[noise]` table
//! (`weighted`) and the predicted accuracy (24)–(25) (`accuracy`).

pub mod accuracy;
pub mod criteria;
pub mod information;
pub mod weighted;
