//! Why a design cannot be built.

/// Why a design cannot be built: which part is not physical, and why.
#[derive(Debug, Clone, PartialEq)]
pub enum DesignError {
    /// A `vehicle.*` parameter.
    Vehicle(String),
    /// An `actuator.*` parameter.
    Actuator(String),
    /// A `road.*` parameter.
    Road(String),
    /// The harmonic road's `road.mode` does not apply to the model.
    Mode(String),
    /// A per-axle actuator (`[actuator.front]` or `[actuator.rear]` merged
    /// with `[actuator]`, half-4dof and full-7dof) is not physical.
    AxleActuator { axle: &'static str, reason: String },
    /// The road's warp is not stationary on a multi-wheel model: infinite
    /// variances (the message names the cause and the remedies).
    Warp(String),
    /// The wheelbase delay is too long for the automatic Padé order.
    Delay(String),
    /// No parameter at this dotted path in this design.
    UnknownParameter(String),
}

impl std::fmt::Display for DesignError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DesignError::Vehicle(m)
            | DesignError::Actuator(m)
            | DesignError::Road(m)
            | DesignError::Mode(m)
            | DesignError::Warp(m)
            | DesignError::Delay(m) => f.write_str(m),
            DesignError::AxleActuator { axle, reason } => {
                write!(f, "[actuator.{axle}] (with [actuator]): {reason}")
            }
            DesignError::UnknownParameter(p) => write!(f, "no parameter {p} in this design"),
        }
    }
}

impl DesignError {
    /// The message, moved out where the error holds it (an invalid grid
    /// point's row reason without a second allocation).
    pub fn into_message(self) -> String {
        match self {
            DesignError::Vehicle(m)
            | DesignError::Actuator(m)
            | DesignError::Road(m)
            | DesignError::Mode(m)
            | DesignError::Warp(m)
            | DesignError::Delay(m) => m,
            other => other.to_string(),
        }
    }
}

impl std::error::Error for DesignError {}
