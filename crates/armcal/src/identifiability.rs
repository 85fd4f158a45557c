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
        if !self.unidentified.is_empty() {
            write!(f, "; not identifiable:")?;
            for c in self.unidentified.iter().take(6) {
                write!(f, " [{c}]")?;
            }
            if self.unidentified.len() > 6 {
                write!(f, " and {} more", self.unidentified.len() - 6)?;
            }
        }
        Ok(())
    }
}
