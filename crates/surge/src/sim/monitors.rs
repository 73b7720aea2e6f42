//! The loop's own fault monitors ([`FaultMonitor`]s like a user's): the sensor's (hold a
//! missing measurement, go fail-safe on a bad one) and the stuck valve's; the driver only calls
//! them.

use super::fault_monitor::{FaultMonitor, MonitorPoint};
use super::faults::{FaultCause, FaultConfig, FaultRecord};
use super::system::FaultState;

fn eps(t: f64) -> f64 {
    1e-12 * t.abs().max(1.0)
}

/// The sensor: a non-finite reading or a dropout longer than the hold time sends the loop
/// fail-safe; a shorter dropout is bridged by holding the last good value.
#[derive(Debug, Clone)]
pub(crate) struct SensorMonitor {
    pub faults: FaultConfig,
}

impl FaultMonitor for SensorMonitor {
    fn fresh(&self) -> Box<dyn FaultMonitor> {
        Box::new(self.clone())
    }

    fn at_breakpoint(
        &mut self,
        at: &MonitorPoint,
        st: &mut FaultState,
        records: &mut Vec<FaultRecord>,
    ) -> crate::Result<()> {
        let f = &self.faults;
        let t = at.sample.t;
        if let Some((t_fail, cause)) = f.failsafe_time() {
            let reading = f.sensor_reading(t, at.sample.y);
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
                    st.hold = Some(at.reading);
                }
            }
            _ => st.hold = None,
        }
        Ok(())
    }
}

/// The valve: stuck from `valve_stuck_at` on; declared stuck once command and position have
/// disagreed for `detect_time`. The disagreement's onset is interpolated between the step ends
/// either side of it, and the fault recorded at onset + `detect_time` (so the record's time does
/// not move with the steps' ends).
#[derive(Debug, Clone)]
pub(crate) struct StuckValveMonitor {
    pub faults: FaultConfig,
    /// The valve's range `(co_min, co_max)`.
    pub range: (f64, f64),
    pub disagree_since: Option<f64>,
    pub declared: bool,
    /// The last step end's time and `|target − position| − disagreement`.
    pub last: Option<(f64, f64)>,
}

impl FaultMonitor for StuckValveMonitor {
    fn fresh(&self) -> Box<dyn FaultMonitor> {
        Box::new(self.clone())
    }

    fn watches_steps(&self) -> bool {
        self.faults.valve_stuck_at.is_some()
    }

    fn after_step(
        &mut self,
        at: &MonitorPoint,
        _st: &mut FaultState,
        records: &mut Vec<FaultRecord>,
    ) -> crate::Result<()> {
        let Some(t_stuck) = self.faults.valve_stuck_at else {
            return Ok(());
        };
        if self.declared {
            return Ok(());
        }
        let t = at.sample.t;
        let (lo, hi) = self.range;
        let target = at.sample.u.clamp(lo, hi);
        let position = at.sample.x.clamp(lo, hi);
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
        Ok(())
    }

    fn at_breakpoint(
        &mut self,
        at: &MonitorPoint,
        st: &mut FaultState,
        _records: &mut Vec<FaultRecord>,
    ) -> crate::Result<()> {
        if let Some(t_stuck) = self.faults.valve_stuck_at {
            let t = at.sample.t;
            st.stuck = t + eps(t) >= t_stuck;
        }
        Ok(())
    }
}
