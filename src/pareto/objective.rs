//! Objectives: which columns are minimised or maximised.

/// Whether an objective is minimised or maximised.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sense {
    Minimize,
    Maximize,
}

impl Sense {
    /// Parses `"minimize"` or `"maximize"` (British spellings accepted).
    pub fn parse(text: &str) -> Option<Sense> {
        match text {
            "minimize" | "minimise" => Some(Sense::Minimize),
            "maximize" | "maximise" => Some(Sense::Maximize),
            _ => None,
        }
    }

    pub fn as_str(self) -> &'static str {
        match self {
            Sense::Minimize => "minimize",
            Sense::Maximize => "maximize",
        }
    }

    /// The value in minimisation form (negated when maximised; `-0.0`
    /// becomes `0.0`, so that equal values have equal bits).
    #[inline]
    pub fn to_min(self, v: f64) -> f64 {
        match self {
            Sense::Minimize => v + 0.0,
            Sense::Maximize => -v + 0.0,
        }
    }
}

/// One objective: a CSV column and its sense.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Objective {
    pub column: String,
    pub sense: Sense,
}
