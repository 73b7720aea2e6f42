//! Fault injection and fail-safe behaviour: sensor faults and a stuck valve.
//!
//! Like an industrial anti-surge controller, the loop fails safe: when the flow measurement is
//! not finite, or is missing for longer than `hold_time`, the controller commands the recycle
//! valve fully open (maximum recycle, the safe side against surge), freezes its adaptation and
//! integrators, and records the fault. The fail-safe state latches (it needs an operator reset).
//! A stuck valve cannot be helped by the controller; it is detected when command and position
//! disagree by more than `disagreement` for longer than `detect_time`, and recorded.

use crate::error::{Result, require_finite, require_non_negative, require_positive};

/// What goes wrong with the flow sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum SensorFaultKind {
    /// The measurement reads NaN (a broken transmitter).
    NotFinite,
    /// No measurement arrives (the controller holds the last good value up to `hold_time`).
    Missing,
}

/// A sensor fault during `[t_start, t_start + duration)`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct SensorFault {
    /// Kind.
    pub kind: SensorFaultKind,
    /// Start.
    pub t_start: f64,
    /// Duration.
    pub duration: f64,
}

/// Faults to inject and the fail-safe settings.
///
/// ```
/// let f = surge::sim::FaultConfig::default();
/// assert!(f.sensor.is_none() && f.valve_stuck_at.is_none());
/// assert_eq!(f.hold_time, 0.5);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub struct FaultConfig {
    /// A sensor fault.
    pub sensor: Option<SensorFault>,
    /// The valve sticks at its position from this time on.
    pub valve_stuck_at: Option<f64>,
    /// How long a missing measurement is bridged by holding the last value.
    pub hold_time: f64,
    /// How long command and position must disagree before a stuck valve is declared.
    pub detect_time: f64,
    /// The disagreement |u − x| that counts.
    pub disagreement: f64,
    /// The fail-safe valve command (far above the valve's maximum: fully open).
    pub failsafe_command: f64,
}

impl Default for FaultConfig {
    fn default() -> Self {
        FaultConfig {
            sensor: None,
            valve_stuck_at: None,
            hold_time: 0.5,
            detect_time: 1.0,
            disagreement: 0.02,
            failsafe_command: 1.0,
        }
    }
}

impl FaultConfig {
    /// Check the fields.
    pub fn validate(&self) -> Result<()> {
        require_non_negative("faults.hold_time", self.hold_time)?;
        require_positive("faults.detect_time", self.detect_time)?;
        require_positive("faults.disagreement", self.disagreement)?;
        require_finite("faults.failsafe_command", self.failsafe_command)?;
        if let Some(s) = self.sensor {
            require_non_negative("faults.sensor.t_start", s.t_start)?;
            require_positive("faults.sensor.duration", s.duration)?;
        }
        if let Some(t) = self.valve_stuck_at {
            require_non_negative("faults.valve_stuck_at", t)?;
        }
        Ok(())
    }

    /// When the loop goes fail-safe (if ever).
    pub fn failsafe_time(&self) -> Option<(f64, FaultCause)> {
        let s = self.sensor?;
        match s.kind {
            SensorFaultKind::NotFinite => Some((s.t_start, FaultCause::SensorNotFinite)),
            SensorFaultKind::Missing if s.duration > self.hold_time => {
                Some((s.t_start + self.hold_time, FaultCause::SensorMissing))
            }
            SensorFaultKind::Missing => None,
        }
    }

    /// The interval during which the last good measurement is held.
    pub fn hold_interval(&self) -> Option<(f64, f64)> {
        let s = self.sensor?;
        (s.kind == SensorFaultKind::Missing)
            .then(|| (s.t_start, s.t_start + s.duration.min(self.hold_time)))
    }

    /// The measurement the sensor delivers at `t` for the true flow `y` (NaN during a `NotFinite` fault).
    pub fn sensor_reading(&self, t: f64, y: f64) -> f64 {
        match self.sensor {
            Some(s)
                if s.kind == SensorFaultKind::NotFinite
                    && t >= s.t_start
                    && t < s.t_start + s.duration =>
            {
                f64::NAN
            }
            _ => y,
        }
    }

    /// Times at which the loop's fault state can change.
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut v = Vec::new();
        if let Some(s) = self.sensor {
            v.push(s.t_start);
            v.push(s.t_start + s.duration);
            v.push(s.t_start + s.duration.min(self.hold_time));
        }
        if let Some(t) = self.valve_stuck_at {
            v.push(t);
        }
        v
    }
}

/// Why a fault was recorded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultCause {
    /// The measurement was not finite: valve driven fully open, adaptation frozen.
    SensorNotFinite,
    /// The measurement was missing for longer than the hold time: valve driven fully open.
    SensorMissing,
    /// Command and valve position disagreed for longer than the detection time.
    ValveStuck,
    /// A [`FaultMonitor`](super::FaultMonitor) of the case acted; its reason.
    Monitor(&'static str),
}

impl std::fmt::Display for FaultCause {
    /// The name the JSON summary gives it (`sensor_not_finite`, …; a monitor's reason after
    /// `monitor: `).
    ///
    /// ```
    /// use surge::sim::FaultCause;
    /// assert_eq!(FaultCause::SensorMissing.to_string(), "sensor_missing");
    /// assert_eq!(FaultCause::Monitor("low_flow").to_string(), "monitor: low_flow");
    /// ```
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FaultCause::SensorNotFinite => f.write_str("sensor_not_finite"),
            FaultCause::SensorMissing => f.write_str("sensor_missing"),
            FaultCause::ValveStuck => f.write_str("valve_stuck"),
            FaultCause::Monitor(why) => write!(f, "monitor: {why}"),
        }
    }
}

/// A recorded fault.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct FaultRecord {
    /// When it was declared.
    pub t: f64,
    /// Why.
    pub cause: FaultCause,
}
