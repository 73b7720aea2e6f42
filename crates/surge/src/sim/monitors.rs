//! Fault monitors attached to the loop (argmin's observers): each watches the run through its
//! hooks and may change the loop's fault state; the driver only calls them.

use super::faults::{FaultCause, FaultConfig, FaultRecord};
use super::system::{Evaluated, FaultState, LoopSystem};
use crate::control::{Controller, Valve};

/// A monitor's hooks. Both default to doing nothing.
pub(crate) trait FaultMonitor<K, const N: usize> {
    /// After each accepted step, with the signals at its end.
    fn after_step(&mut self, _t: f64, _ev: &Evaluated, _records: &mut Vec<FaultRecord>) {}
    /// At a breakpoint: update the fault state that holds from `t` on.
    fn at_breakpoint(
        &mut self,
        _sys: &LoopSystem<'_, K, N>,
        _t: f64,
        _s: &[f64; N],
        _state: &mut FaultState,
        _records: &mut Vec<FaultRecord>,
    ) {
    }
}

fn eps(t: f64) -> f64 {
    1e-12 * t.abs().max(1.0)
}

/// The sensor: a non-finite reading or a dropout longer than the hold time sends the loop
/// fail-safe; a shorter dropout is bridged by holding the last good value.
pub(crate) struct SensorMonitor<'a> {
    pub faults: &'a FaultConfig,
}

impl<K: Controller, const N: usize> FaultMonitor<K, N> for SensorMonitor<'_> {
    fn at_breakpoint(
        &mut self,
        sys: &LoopSystem<'_, K, N>,
        t: f64,
        s: &[f64; N],
        st: &mut FaultState,
        records: &mut Vec<FaultRecord>,
    ) {
        let f = self.faults;
        if let Some((t_fail, cause)) = f.failsafe_time() {
            let reading = f.sensor_reading(t, sys.evaluate(t, s).sample.y);
            let detected = match cause {
                FaultCause::SensorNotFinite => !reading.is_finite(),
                _ => t + eps(t) >= t_fail,
            };
            if detected && !st.failsafe {
                st.failsafe = true;
                st.hold = None;
                records.push(FaultRecord { t, cause });
            }
        }
        match f.hold_interval() {
            Some((a, b)) if t + eps(t) >= a && t + eps(t) < b && !st.failsafe => {
                if st.hold.is_none() {
                    st.hold = Some(
                        LoopSystem {
                            faults: FaultState::default(),
                            ..*sys
                        }
                        .evaluate(t, s)
                        .signals
                        .y,
                    );
                }
            }
            _ => st.hold = None,
        }
    }
}

/// The valve: stuck from `valve_stuck_at` on; declared stuck once command and position have
/// disagreed for `detect_time`. The disagreement's onset is interpolated between the step ends
/// either side of it, and the fault recorded at onset + `detect_time` (so the record's time does
/// not move with the steps' ends).
pub(crate) struct StuckValveMonitor<'a> {
    pub faults: &'a FaultConfig,
    pub valve: &'a Valve,
    pub disagree_since: Option<f64>,
    pub declared: bool,
    /// The last step end's time and `|target − position| − disagreement`.
    pub last: Option<(f64, f64)>,
}

impl<K: Controller, const N: usize> FaultMonitor<K, N> for StuckValveMonitor<'_> {
    fn after_step(&mut self, t: f64, ev: &Evaluated, records: &mut Vec<FaultRecord>) {
        let Some(t_stuck) = self.faults.valve_stuck_at else {
            return;
        };
        if self.declared {
            return;
        }
        let (lo, hi) = (self.valve.co_min, self.valve.co_max);
        let target = ev.sample.u.clamp(lo, hi);
        let position = ev.sample.x.clamp(lo, hi);
        let excess = (target - position).abs() - self.faults.disagreement;
        let last = self.last.replace((t, excess));
        if excess > 0.0 && t >= t_stuck {
            let since = *self.disagree_since.get_or_insert_with(|| match last {
                // The onset between the last step end and this one (not before the sticking).
                Some((ta, ea)) if ea <= 0.0 && t > ta => {
                    (ta + (t - ta) * (-ea) / (excess - ea)).max(t_stuck)
                }
                _ => t,
            });
            let declared_at = since + self.faults.detect_time;
            if t >= declared_at {
                records.push(FaultRecord {
                    t: declared_at,
                    cause: FaultCause::ValveStuck,
                });
                self.declared = true;
            }
        } else {
            self.disagree_since = None;
        }
    }

    fn at_breakpoint(
        &mut self,
        _sys: &LoopSystem<'_, K, N>,
        t: f64,
        _s: &[f64; N],
        st: &mut FaultState,
        _records: &mut Vec<FaultRecord>,
    ) {
        if let Some(t_stuck) = self.faults.valve_stuck_at {
            st.stuck = t + eps(t) >= t_stuck;
        }
    }
}
