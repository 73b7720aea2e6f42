//! Protective logic of one's own in the loop (argmin's observers, allowed to act): a fault
//! monitor watches the run at its breakpoints and, if it asks to, at every step's end, and may
//! change the loop's fault state (hold the measurement, go fail-safe, freeze the valve) and record
//! why. The loop's own sensor and stuck-valve monitors are monitors of this kind.

use super::faults::FaultRecord;
use super::loop_sample::LoopSample;
use super::system::FaultState;
use std::sync::Arc;

/// What a fault monitor sees at an instant: every signal, and the transmitter's reading of the
/// measured flow before any fault acts on it (what the controller would read with the
/// measurement live).
///
/// ```
/// use surge::sim::{LoopSample, MonitorPoint};
/// let at = MonitorPoint { sample: LoopSample { t: 2.0, y: 0.5, ..Default::default() }, reading: 0.51, surges: 0 };
/// assert!(at.reading > at.sample.y); // a transmitter reading 2 % high
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MonitorPoint {
    /// The signals (`sample.t` is the time).
    pub sample: LoopSample,
    /// The transmitter's reading of `sample.y` (`sample.y` itself without a transmitter).
    pub reading: f64,
    /// The surges the loop's detector has counted so far (0 without one): what a surge
    /// counter's trip acts on.
    pub surges: u32,
}

/// A monitor of the run that may act on it: a trip, an interlock or a fault detection of your
/// own. It sees the run at time 0, at each of its [`breakpoints`](FaultMonitor::breakpoints)
/// (and the run's other breakpoints), and, where it [watches steps](FaultMonitor::watches_steps),
/// at every accepted step's end; where it changes the fault state the integrator restarts there
/// with the new state. The loop's fault records list what it records, in time order of the
/// calls. Monitors act in the order given, after the loop's own; at a breakpoint after the
/// scans too (the controller's scan and the detector's: a detection at a scan is in
/// [`MonitorPoint::surges`] at that scan).
///
/// Each run starts from a [`fresh`](FaultMonitor::fresh) copy, so one monitor in a case serves
/// every run of a sweep.
///
/// ```
/// use surge::control::Pid;
/// use surge::sim::{FaultCause, FaultMonitor, FaultRecord, FaultState, LoopBuilder, MonitorPoint, PaperPlant};
/// /// Opens the recycle valve fully (fail-safe) once the flow falls below a low-flow limit.
/// #[derive(Debug, Clone)]
/// struct LowFlowTrip { limit: f64 }
/// impl FaultMonitor for LowFlowTrip {
///     fn fresh(&self) -> Box<dyn FaultMonitor> { Box::new(self.clone()) }
///     fn watches_steps(&self) -> bool { true }
///     fn after_step(&mut self, at: &MonitorPoint, state: &mut FaultState, records: &mut Vec<FaultRecord>) -> surge::Result<()> {
///         if at.reading < self.limit && !state.failsafe {
///             state.failsafe = true;
///             records.push(FaultRecord { t: at.sample.t, cause: FaultCause::Monitor("low_flow") });
///         }
///         Ok(())
///     }
/// }
/// // No controller: the valve stays shut while the upstream flow falls to 0.35.
/// let run = LoopBuilder::new(PaperPlant)
///     .monitor(LowFlowTrip { limit: 0.5 })
///     .build()
///     .unwrap()
///     .simulate()
///     .unwrap();
/// let trip = run.faults[0];
/// assert_eq!(trip.cause, FaultCause::Monitor("low_flow"));
/// // Tripped at the first step's end below the limit; from there the valve opens fully.
/// assert!(run.sample_at(trip.t).unwrap().y < 0.5 && run.last.co == surge::control::Valve::default().co_max);
/// ```
pub trait FaultMonitor: Send + Sync + std::fmt::Debug {
    /// A copy in its state at the start of a run.
    fn fresh(&self) -> Box<dyn FaultMonitor>;
    /// Times at which it acts (the integrator stops there); none by default.
    fn breakpoints(&self) -> Vec<f64> {
        Vec::new()
    }
    /// Whether it looks at every accepted step's end ([`FaultMonitor::after_step`]); false by
    /// default (each look costs one evaluation of the loop's signals).
    fn watches_steps(&self) -> bool {
        false
    }
    /// After an accepted step (one cut short at a valve switch included), with the signals at
    /// its end: the fault state from there on. An error stops the run and is returned.
    fn after_step(
        &mut self,
        _at: &MonitorPoint,
        _state: &mut FaultState,
        _records: &mut Vec<FaultRecord>,
    ) -> crate::Result<()> {
        Ok(())
    }
    /// At time 0 and at each breakpoint of the run (after that breakpoint's scans): the fault
    /// state from there on. An error stops the run and is returned.
    fn at_breakpoint(
        &mut self,
        _at: &MonitorPoint,
        _state: &mut FaultState,
        _records: &mut Vec<FaultRecord>,
    ) -> crate::Result<()> {
        Ok(())
    }
}

/// A shared [`FaultMonitor`] in a loop case (compared by identity); each run uses a
/// [`fresh`](FaultMonitor::fresh) copy.
///
/// ```
/// use std::sync::Arc;
/// use surge::sim::{FaultMonitor, UserMonitor};
/// #[derive(Debug, Clone)]
/// struct Watch;
/// impl FaultMonitor for Watch {
///     fn fresh(&self) -> Box<dyn FaultMonitor> { Box::new(Watch) }
/// }
/// let a = UserMonitor(Arc::new(Watch));
/// assert_eq!(a, a.clone());
/// assert_ne!(a, UserMonitor(Arc::new(Watch))); // compared by identity
/// ```
#[derive(Debug, Clone)]
pub struct UserMonitor(pub Arc<dyn FaultMonitor>);

impl PartialEq for UserMonitor {
    fn eq(&self, o: &Self) -> bool {
        Arc::ptr_eq(&self.0, &o.0)
    }
}

impl serde::Serialize for UserMonitor {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(&format!("{:?}", self.0))
    }
}
