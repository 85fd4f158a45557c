//! Optimal calibration plans. For every model: the coordinate exchange with rank-k
//! log-det updates (`exchange`), the continuous refinement of all poses at once
//! (`refine`) and designs over a finite pool with their Kiefer–Wolfowitz certificate
//! (`pool`); the options and results they share (`options`). For the planar arm of
//! model (1) its fast paths (`planar/`, docs/theory.md §4): closed forms with
//! efficiency 1, the complex exchange, the branch-and-bound certificate, the designer
//! that chooses between them, and the least m for a target accuracy.

pub mod exchange;
pub mod options;
pub mod planar;
pub mod pool;
pub mod refine;

pub use options::*;
pub use planar::certificate::*;
pub use planar::closed_form::*;
pub use planar::designer::*;
pub use planar::exchange::*;
pub use planar::target::*;

pub use crate::error::infeasibility::Infeasibility;
