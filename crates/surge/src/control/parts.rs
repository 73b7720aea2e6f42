//! Disturbance and reference profiles (paper §IV.B, eq. 22).

use crate::error::{Result, SurgeError, require_finite, require_positive};
use std::sync::Arc;

/// A profile in time of your own (a [`Profile::Custom`] or a [`Reference::Custom`]): the
/// upstream flow `d(t)`, the rotor speed `N(t)` or the reference flow `r(t)` as any function of
/// time, with its rate.
///
/// ```
/// use surge::control::TimeProfile;
/// /// The flow swings about 0.45 with amplitude 0.05 and period 2π.
/// #[derive(Debug)]
/// struct Swing;
/// impl TimeProfile for Swing {
///     fn value(&self, _v0: f64, t: f64) -> (f64, f64) {
///         (0.45 + 0.05 * t.sin(), 0.05 * t.cos())
///     }
/// }
/// assert_eq!(Swing.value(0.55, 0.0), (0.45, 0.05));
/// ```
pub trait TimeProfile: Send + Sync + std::fmt::Debug {
    /// The value and its rate at `t`, given the value at the start `v0` (the loop's `d0`, the
    /// plant's `speed0`; NaN for a reference, which has no start value of its own, and whose rate
    /// the loop does not read).
    fn value(&self, v0: f64, t: f64) -> (f64, f64);
    /// Times where the rate jumps: the integrator stops there (none by default).
    fn breakpoints(&self) -> Vec<f64> {
        vec![]
    }
    /// The value it settles at, given `v0` (NaN, unknown, by default).
    fn final_value(&self, _v0: f64) -> f64 {
        f64::NAN
    }
}

/// A shared [`TimeProfile`] (compared by identity; written as its `Debug` form).
#[derive(Debug, Clone)]
pub struct UserProfile(pub Arc<dyn TimeProfile>);

impl PartialEq for UserProfile {
    fn eq(&self, o: &Self) -> bool {
        Arc::ptr_eq(&self.0, &o.0)
    }
}

impl serde::Serialize for UserProfile {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(&format!("{:?}", self.0))
    }
}

/// A profile in time: the upstream flow `d(t)` (the loop's disturbance) and the rotor speed
/// `N(t)` are both one of these.
///
/// ```
/// use surge::control::Disturbance;
/// let d = Disturbance::Lag { target: 0.35, tau: 1.0 };
/// let (v, dv) = d.value(0.55, 1.0);
/// assert!((v - (0.35 + 0.2 * (-1.0f64).exp())).abs() < 1e-15);
/// assert!((dv - (0.35 - v)).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Profile {
    /// First-order lag from the start value `d0` towards `target`: `d' = (target − d)/tau`.
    Lag {
        /// Final value `D`.
        target: f64,
        /// Time constant `tau_d`.
        tau: f64,
    },
    /// Linear ramp from `d0` to `to`, starting at `t_start`, lasting `duration`.
    Ramp {
        /// Final value.
        to: f64,
        /// Start of the ramp.
        t_start: f64,
        /// Duration of the ramp.
        duration: f64,
    },
    /// Linear interpolation in a table of `(t, d)` points (held constant outside it).
    Table {
        /// The points, time strictly increasing.
        points: Vec<(f64, f64)>,
    },
    /// A profile of your own ([`TimeProfile`]; not read from a scenario file). Before a run its
    /// values are checked at its breakpoints and on 1,001 points over the run.
    #[serde(skip_deserializing)]
    Custom(UserProfile),
}

impl Profile {
    /// Check the fields; errors name them.
    pub fn validate(&self) -> Result<()> {
        self.validate_as("disturbance")
    }

    /// Check the fields of this profile used as `section` (`"disturbance"`, `"speed"`); errors
    /// name `section.key`.
    pub fn validate_as(&self, section: &str) -> Result<()> {
        let key = |k: &str| format!("{section}.{k}");
        match self {
            Disturbance::Lag { target, tau } => {
                require_finite(&key("target"), *target)?;
                require_positive(&key("tau"), *tau)?;
            }
            Disturbance::Ramp {
                to,
                t_start,
                duration,
            } => {
                require_finite(&key("target"), *to)?;
                require_finite(&key("t_start"), *t_start)?;
                require_positive(&key("duration"), *duration)?;
            }
            Disturbance::Table { points } => {
                if points.is_empty() {
                    return Err(SurgeError::InvalidData {
                        name: key("points"),
                        reason: "the table is empty".into(),
                    });
                }
                for (i, &(t, d)) in points.iter().enumerate() {
                    require_finite(&format!("{section}.points[{i}].t"), t)?;
                    require_finite(&format!("{section}.points[{i}].d"), d)?;
                    if i > 0 && t <= points[i - 1].0 {
                        return Err(SurgeError::InvalidData {
                            name: key("points"),
                            reason: format!("time is not increasing at row {i} (t = {t})"),
                        });
                    }
                }
            }
            Disturbance::Custom(p) => {
                for (i, t) in p.0.breakpoints().into_iter().enumerate() {
                    require_finite(&format!("{section}.breakpoints[{i}]"), t)?;
                }
            }
        }
        Ok(())
    }

    /// The lag's value and rate at `t` from `d0`, given `1/tau`.
    #[inline(always)]
    pub(crate) fn lag_at(target: f64, inv_tau: f64, d0: f64, t: f64) -> (f64, f64) {
        let e = (-t * inv_tau).exp();
        let d = target + (d0 - target) * e;
        (d, (target - d) * inv_tau)
    }

    /// `(d(t), d'(t))` given the start value `d0`.
    #[inline(always)]
    pub fn value(&self, d0: f64, t: f64) -> (f64, f64) {
        match self {
            Disturbance::Lag { target, tau } => Self::lag_at(*target, 1.0 / tau, d0, t),
            Disturbance::Ramp {
                to,
                t_start,
                duration,
            } => {
                if t < *t_start {
                    (d0, 0.0)
                } else if t < t_start + duration {
                    let slope = (to - d0) / duration;
                    (d0 + slope * (t - t_start), slope)
                } else {
                    (*to, 0.0)
                }
            }
            Disturbance::Table { points } => {
                let n = points.len();
                if t <= points[0].0 {
                    return (points[0].1, 0.0);
                }
                if t >= points[n - 1].0 {
                    return (points[n - 1].1, 0.0);
                }
                let i = points.partition_point(|p| p.0 <= t) - 1;
                let (t0, d0) = points[i];
                let (t1, d1) = points[i + 1];
                let slope = (d1 - d0) / (t1 - t0);
                (d0 + slope * (t - t0), slope)
            }
            Disturbance::Custom(p) => p.0.value(d0, t),
        }
    }

    /// The final value (for the `rest` preset's defaults and for reports).
    pub fn final_value(&self, d0: f64) -> f64 {
        match self {
            Disturbance::Lag { target, .. } => *target,
            Disturbance::Ramp { to, .. } => *to,
            Disturbance::Table { points } => points.last().map(|p| p.1).unwrap_or(d0),
            Disturbance::Custom(p) => p.0.final_value(d0),
        }
    }

    /// Times where `d'` jumps (the integrator stops there).
    pub fn breakpoints(&self) -> Vec<f64> {
        match self {
            Disturbance::Lag { .. } => vec![],
            Disturbance::Ramp {
                t_start, duration, ..
            } => vec![*t_start, t_start + duration],
            Disturbance::Table { points } => points.iter().map(|p| p.0).collect(),
            Disturbance::Custom(p) => p.0.breakpoints(),
        }
    }
}

/// The reference flow `r(t)`: a constant, or steps at given times.
///
/// ```
/// use surge::control::Reference;
/// let r = Reference::Steps { initial: 0.55, steps: vec![(5.0, 0.6)] };
/// assert_eq!(r.value(4.0), 0.55);
/// assert_eq!(r.value(5.0), 0.6);
/// ```
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(untagged)]
pub enum Reference {
    /// Constant.
    Constant(f64),
    /// Piecewise constant.
    Steps {
        /// Value before the first step.
        initial: f64,
        /// `(time, new value)` pairs, time increasing.
        steps: Vec<(f64, f64)>,
    },
    /// A reference of your own ([`TimeProfile`]; not read from a scenario file). Before a run
    /// its values are checked finite at its breakpoints and on 1,001 points over the run.
    #[serde(skip_deserializing)]
    Custom(UserProfile),
}

impl Reference {
    /// The value at `t`.
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        match self {
            Reference::Constant(r) => *r,
            // The last step at or before `t` (steps are in time order: a binary search).
            Reference::Steps { initial, steps } => {
                match steps.partition_point(|&(ts, _)| ts <= t) {
                    0 => *initial,
                    k => steps[k - 1].1,
                }
            }
            Reference::Custom(p) => p.0.value(f64::NAN, t).0,
        }
    }

    /// Check the values.
    pub fn validate(&self) -> Result<()> {
        match self {
            Reference::Constant(r) => require_finite("r", *r).map(|_| ()),
            Reference::Steps { initial, steps } => {
                require_finite("r", *initial)?;
                for (i, &(t, v)) in steps.iter().enumerate() {
                    require_finite(&format!("r.steps[{i}].t"), t)?;
                    require_finite(&format!("r.steps[{i}].r"), v)?;
                    if i > 0 && t <= steps[i - 1].0 {
                        return Err(SurgeError::InvalidData {
                            name: "r.steps".into(),
                            reason: format!("time is not increasing at step {i}"),
                        });
                    }
                }
                Ok(())
            }
            Reference::Custom(p) => {
                for (i, t) in p.0.breakpoints().into_iter().enumerate() {
                    require_finite(&format!("r.breakpoints[{i}]"), t)?;
                }
                Ok(())
            }
        }
    }

    /// Step times.
    pub fn breakpoints(&self) -> Vec<f64> {
        match self {
            Reference::Constant(_) => vec![],
            Reference::Steps { steps, .. } => steps.iter().map(|s| s.0).collect(),
            Reference::Custom(p) => p.0.breakpoints(),
        }
    }
}

/// The disturbance profile (the name the paper's loop uses for its [`Profile`]).
pub type Disturbance = Profile;
