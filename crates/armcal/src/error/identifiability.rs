//! Whether a plan identifies every parameter, and if not, which combinations of
//! normalised parameters (l_k·Δθ_k, Δl_k, x₀, y₀) it cannot see: the verdict of the
//! rank of ΣJᵀJ (docs/theory.md §3). A leaf of the library: it imports nothing.

use std::fmt;

/// A linear combination of parameters that the measurements cannot see.
#[derive(Debug, Clone, PartialEq)]
pub struct Combination {
    /// (parameter label, coefficient), coefficients of a unit vector.
    pub terms: Vec<(String, f64)>,
}

impl fmt::Display for Combination {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, (name, c)) in self.terms.iter().enumerate() {
            let sign = if *c < 0.0 {
                "−"
            } else if i > 0 {
                "+"
            } else {
                ""
            };
            if i > 0 {
                write!(f, " ")?;
            }
            write!(f, "{sign}{:.3}·{name}", c.abs())?;
        }
        Ok(())
    }
}

/// "; not identifiable: [c₁] [c₂] …" for the first six combinations, and how many more.
fn write_unidentified(f: &mut fmt::Formatter<'_>, combos: &[Combination]) -> fmt::Result {
    if combos.is_empty() {
        return Ok(());
    }
    write!(f, "; not identifiable:")?;
    for c in combos.iter().take(6) {
        write!(f, " [{c}]")?;
    }
    if combos.len() > 6 {
        write!(f, " and {} more", combos.len() - 6)?;
    }
    Ok(())
}

/// Whether a plan identifies every parameter, and if not, what it cannot identify.
#[derive(Debug, Clone, PartialEq)]
pub struct Identifiability {
    /// Links.
    pub n: usize,
    /// Poses.
    pub m: usize,
    /// Base offset identified.
    pub base: bool,
    /// Number of real parameters p.
    pub params: usize,
    /// Rank of ΣJᵀJ.
    pub rank: usize,
    /// The least number of poses that can identify every parameter.
    pub min_poses: usize,
    /// A basis of the unidentifiable directions (normalised parameters).
    pub unidentified: Vec<Combination>,
}

impl Identifiability {
    /// True when the rank is full.
    pub fn identifiable(&self) -> bool {
        self.rank == self.params
    }
}

impl fmt::Display for Identifiability {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let what = if self.base {
            format!("{}-link arm with a base offset", self.n)
        } else {
            format!("{}-link arm", self.n)
        };
        if self.identifiable() {
            return write!(f, "the plan identifies all {} parameters of the {what}", self.params);
        }
        if self.m < self.min_poses {
            write!(
                f,
                "{} pose{} identify at most {} of the {} parameters of a {what}; at least {} poses are needed",
                self.m,
                if self.m == 1 { "" } else { "s" },
                (2 * self.m).min(self.params),
                self.params,
                self.min_poses
            )?;
        } else {
            write!(
                f,
                "the plan's {} poses identify only {} of the {} parameters of the {what}: its poses do not differ enough (identical or aligned link orientations)",
                self.m, self.rank, self.params
            )?;
        }
        write_unidentified(f, &self.unidentified)
    }
}

/// The verdict on the poses of a generic model whose whitened Jacobian stack has rank
/// below p: which combinations of scaled parameters s_j·π_j it cannot see.
#[derive(Debug, Clone, PartialEq)]
pub struct RankDeficiency {
    /// Poses.
    pub m: usize,
    /// Scalar observations (m·d).
    pub observations: usize,
    /// Parameters p.
    pub params: usize,
    /// Numerical rank.
    pub rank: usize,
    /// A basis of the unidentifiable directions, named by the model's layout.
    pub unidentified: Vec<Combination>,
}

impl fmt::Display for RankDeficiency {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.observations < self.params {
            write!(
                f,
                "{} poses give {} observations, fewer than the {} parameters",
                self.m, self.observations, self.params
            )?;
        } else {
            write!(
                f,
                "the {} poses identify only {} of the {} parameters",
                self.m, self.rank, self.params
            )?;
        }
        write_unidentified(f, &self.unidentified)
    }
}
