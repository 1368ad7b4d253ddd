//! Errors of the mechanism model: which parameter, its value, and why it cannot be used.

use std::fmt;

/// A mechanism parameter that cannot be used.
#[derive(Debug, Clone, PartialEq)]
pub struct MechError {
    /// The parameter (scene field name where there is one).
    pub what: String,
    /// The value given.
    pub value: f64,
    /// Why, and what is expected.
    pub reason: String,
}

impl fmt::Display for MechError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} = {}: {}", self.what, self.value, self.reason)
    }
}

impl std::error::Error for MechError {}

/// Shorthand for results of this crate.
pub type MechResult<T> = Result<T, MechError>;

pub(crate) fn bad(what: &str, value: f64, reason: &str) -> MechError {
    MechError {
        what: what.into(),
        value,
        reason: reason.into(),
    }
}
