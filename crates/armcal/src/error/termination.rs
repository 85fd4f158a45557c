//! How an iterative estimator ended, after the levenberg-marquardt crate's report:
//! why it stopped, the iterations, the last step and the RSS. A leaf of the library.

/// Why the iterative estimator stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Termination {
    /// The step fell below the tolerance.
    Converged,
    /// The iteration limit was reached first.
    MaxIterations,
    /// The iterate or the residual became non-finite.
    Diverged,
}

/// How the iterative estimator ended (after the levenberg-marquardt crate's report).
#[derive(Debug, Clone, PartialEq)]
pub struct TerminationReport {
    /// Why it stopped.
    pub termination: Termination,
    /// Iterations run (linear solves).
    pub iterations: usize,
    /// The last step's size in length units.
    pub final_step: f64,
    /// The residual sum of squares at the returned estimate.
    pub rss: f64,
}

impl TerminationReport {
    /// True when the iteration converged.
    pub fn was_successful(&self) -> bool {
        self.termination == Termination::Converged
    }
}

impl std::fmt::Display for TerminationReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let why = match self.termination {
            Termination::Converged => "converged",
            Termination::MaxIterations => "reached the iteration limit",
            Termination::Diverged => "diverged (non-finite values)",
        };
        write!(
            f,
            "{why} after {} iterations; last step {:.3e}, RSS {:.6e}",
            self.iterations, self.final_step, self.rss
        )
    }
}
