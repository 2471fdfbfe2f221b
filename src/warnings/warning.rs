//! One warning.

use std::fmt;

/// One warning.
#[derive(Debug, Clone, PartialEq)]
pub struct Warning {
    /// `grid-boundary`, `liftoff`, `constraints`, `schedule-loss`.
    pub kind: &'static str,
    pub text: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "warning [{}]: {}", self.kind, self.text)
    }
}
