//! The one error type of the library: every failure names what failed and where.

use thiserror::Error;

/// Everything that can go wrong in `surge`, with the fields that say where.
///
/// ```
/// use surge::SurgeError;
/// let e = SurgeError::invalid("g", -1.0, "must be positive");
/// assert_eq!(e.to_string(), "invalid g = -1: must be positive");
/// ```
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SurgeError {
    /// A parameter is non-finite or outside its valid range.
    #[error("invalid {name} = {}: {reason}", shown(*value))]
    InvalidParameter {
        /// The name of the parameter (as the user knows it).
        name: String,
        /// The offending value.
        value: f64,
        /// Why it is not accepted.
        reason: String,
    },
    /// The throttle line does not cross the characteristic in the search range.
    #[error(
        "no equilibrium for throttle g = {g} on {phi_lo} < phi < {phi_hi} (the throttle line does not cross the characteristic there)"
    )]
    NoEquilibrium {
        /// Throttle setting.
        g: f64,
        /// Lower end of the search range.
        phi_lo: f64,
        /// Upper end of the search range.
        phi_hi: f64,
    },
    /// More than one equilibrium where exactly one was required.
    #[error("{count} equilibria for throttle g = {g} on {phi_lo} < phi < {phi_hi}; expected one")]
    MultipleEquilibria {
        /// Throttle setting.
        g: f64,
        /// How many were found.
        count: usize,
        /// Lower end of the search range.
        phi_lo: f64,
        /// Upper end of the search range.
        phi_hi: f64,
    },
    /// The step size fell below what floating point can resolve.
    #[error("step size underflow at t = {t}: h = {h:e}")]
    StepSizeUnderflow {
        /// Time at which the solver gave up.
        t: f64,
        /// The step size it had reached.
        h: f64,
    },
    /// The solver used up its step budget.
    #[error(
        "too many steps: {steps} steps taken by t = {t} (raise max_steps or loosen tolerances)"
    )]
    TooManySteps {
        /// Time reached.
        t: f64,
        /// Number of steps taken.
        steps: usize,
    },
    /// The state or its derivative became NaN or infinite.
    #[error("state became non-finite at t = {t}")]
    NonFiniteState {
        /// Time at which it happened.
        t: f64,
    },
    /// The trace never changes sign along the equilibrium line: no surge point.
    #[error(
        "no surge point on {phi_lo} < phi < {phi_hi}: the eigenvalue real part does not change sign there"
    )]
    NoSurgePoint {
        /// Lower end of the search range.
        phi_lo: f64,
        /// Upper end of the search range.
        phi_hi: f64,
    },
    /// A limit-cycle search ran out of time before the return map converged.
    #[error(
        "limit cycle not converged by t = {t}: {crossings} section crossings, last return-map change {residual:e}"
    )]
    LimitCycleNotConverged {
        /// Time reached.
        t: f64,
        /// Section crossings seen.
        crossings: usize,
        /// Last change of the return point.
        residual: f64,
    },
    /// The algebraic loop between the command and the measurement's rate, `u (1 − b/tau_v) = …`,
    /// became singular (`b` the control law's factor of `y'`: `−k3` for the MRAS, `−Kd` for a PD).
    #[error(
        "algebraic loop singular at t = {t}: denominator 1 - b/tau_v = {denominator:e} (b = {slope})"
    )]
    SingularAlgebraicLoop {
        /// Time.
        t: f64,
        /// The denominator that reached zero.
        denominator: f64,
        /// The law's factor of `y'` there, `b = (1 − denominator) tau_v`.
        slope: f64,
    },
    /// A controller's state (an adapted gain) grew without bound or became NaN.
    #[error("the controller diverged at t = {t}: {signal} = {value}")]
    ControllerDiverged {
        /// Time.
        t: f64,
        /// The state, by its signal name (`controller.k1` for the MRAS's first gain).
        signal: String,
        /// Its value.
        value: f64,
    },
    /// Ziegler–Nichols cannot be applied to this response.
    #[error("Ziegler–Nichols reaction curve degenerate: {reason}")]
    DegenerateTuning {
        /// Why.
        reason: String,
    },
    /// A compressor map (file or inline table) cannot be used: where, and why.
    #[error("{source_name}: {location}{table}: {reason}{value}",
        location = if *line > 0 { format!("line {line}, ") } else { String::new() },
        value = if value.is_empty() { String::new() } else { format!(" (read '{value}')") })]
    InvalidMap {
        /// The file (or `inline map`).
        source_name: String,
        /// The table or section (`Mass Flow`, `speed line 0.9`, `header`, ...).
        table: String,
        /// The 1-based line, 0 where no single line is to blame.
        line: usize,
        /// The offending text, empty where none.
        value: String,
        /// Why it is not accepted.
        reason: String,
    },
    /// Data given to an algorithm is unusable (too short, not monotone, ...).
    #[error("invalid data {name}: {reason}")]
    InvalidData {
        /// Which data.
        name: String,
        /// Why.
        reason: String,
    },
}

impl SurgeError {
    /// Shorthand for [`SurgeError::InvalidParameter`].
    pub fn invalid(name: impl Into<String>, value: f64, reason: impl Into<String>) -> Self {
        SurgeError::InvalidParameter {
            name: name.into(),
            value,
            reason: reason.into(),
        }
    }
}

/// The library's result type.
pub type Result<T> = std::result::Result<T, SurgeError>;

/// Check that `value` is finite.
pub fn require_finite(name: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(SurgeError::invalid(name, value, "must be a finite number"))
    }
}

/// Check that `value` is finite and strictly positive.
pub fn require_positive(name: &str, value: f64) -> Result<f64> {
    require_finite(name, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(SurgeError::invalid(name, value, "must be positive"))
    }
}

/// Check that `value` is finite and within `[lo, hi]` (the range the model resolves: results
/// beyond it overflow).
pub fn require_within(name: &str, value: f64, lo: f64, hi: f64) -> Result<f64> {
    require_finite(name, value)?;
    if (lo..=hi).contains(&value) {
        Ok(value)
    } else {
        Err(SurgeError::invalid(
            name,
            value,
            format!("must be within [{}, {}]", shown(lo), shown(hi)),
        ))
    }
}

/// Check that `value` is finite and not negative.
pub fn require_non_negative(name: &str, value: f64) -> Result<f64> {
    require_finite(name, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(SurgeError::invalid(name, value, "must not be negative"))
    }
}

/// A number as messages show it: as written where that is short, else in exponent form (1e308
/// rather than 309 digits).
///
/// ```
/// assert_eq!(surge::error::shown(0.25), "0.25");
/// assert_eq!(surge::error::shown(1e308), "1e308");
/// assert_eq!(surge::error::shown(-3e-12), "-3e-12");
/// ```
pub fn shown(v: f64) -> String {
    let a = v.abs();
    if a != 0.0 && a.is_finite() && !(1e-6..1e16).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}
