//! The criterion a calibration plan is optimised for: D, A, E, G or the test-pose
//! criterion (docs/theory.md §3–§5). Every design names one; the planar arm's complex
//! forms are in `information::planar::criteria`, the generic ones on the scaled
//! information in `information::matrix`.

/// The criterion a plan is optimised for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Criterion {
    /// D-optimality: maximise det G.
    #[default]
    D,
    /// A-optimality: minimise tr G⁻¹.
    A,
    /// E-optimality: maximise λ_min(G).
    E,
    /// G-optimality: minimise the largest predicted end-effector variance.
    G,
    /// The test-pose criterion (docs/theory.md §5): minimise the largest
    /// ρ₀² = σ²·tr(J₀·(ΣJᵀJ)⁻¹·J₀ᵀ) over the user's test poses, keeping G of full rank.
    Test,
}

impl Criterion {
    /// The name used on the command line and in JSON.
    pub fn name(self) -> &'static str {
        match self {
            Criterion::D => "d",
            Criterion::A => "a",
            Criterion::E => "e",
            Criterion::G => "g",
            Criterion::Test => "test",
        }
    }
}
