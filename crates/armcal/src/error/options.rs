//! Options given to an algorithm are invalid.

/// Options given to an algorithm are invalid (see the `validate()` methods).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OptionsError {
    /// A numeric option is out of its range.
    #[error("option `{name}` = {} is out of range: {requirement}", crate::error::shown::shown(*value))]
    OutOfRange {
        /// The option's name.
        name: &'static str,
        /// The value found.
        value: f64,
        /// What the value must satisfy.
        requirement: &'static str,
    },
    /// Options that do not go together.
    #[error("{0}")]
    Conflict(&'static str),
}

impl OptionsError {
    /// Checks a count that must be at least 1 (iterations, starts, sweeps).
    pub fn at_least_one(name: &'static str, value: usize) -> Result<(), OptionsError> {
        if value == 0 {
            return Err(OptionsError::OutOfRange {
                name,
                value: 0.0,
                requirement: "at least 1",
            });
        }
        Ok(())
    }

    /// Checks a relative tolerance: in [ε, 1), the argmin convention of defaults from
    /// machine epsilon.
    pub fn relative_tolerance(name: &'static str, value: f64) -> Result<(), OptionsError> {
        if !(f64::EPSILON..1.0).contains(&value) {
            return Err(OptionsError::OutOfRange {
                name,
                value,
                requirement: "in [machine epsilon, 1)",
            });
        }
        Ok(())
    }
}
