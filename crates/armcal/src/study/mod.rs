//! The paper's simulation study (§V–§VI): Tables II and III, Figures 1 and 2, the minimum
//! number of experiments, and the errata — every value computed; the paper's printed
//! values are kept as data beside the code that checks them.

pub mod errata;
pub mod export;
pub mod figures;
pub mod paper;
pub mod results;
pub mod run;
pub mod tables;

pub use errata::errata;
pub use figures::{fig1, fig2};
pub use paper::{paper_arm, paper_errors, PAPER_DL, PAPER_DQ_DEG, PAPER_LENGTHS, PAPER_SIGMA};
pub use results::*;
pub use run::run;
pub use tables::{minimum_experiments, table2, table2_matrix, table3};
