//! The loop's scans: the surge detector, the controller's discrete update, the sampled-data
//! command and its dead time.

use super::config::*;
use super::surge_detector::SurgeDetectorState;
use super::system::*;
use crate::control::Controller;

/// Breakpoint flags: a controller scan, a detector scan.
pub(crate) const SAMPLE: u8 = 1;
pub(crate) const DETECT: u8 = 2;

/// What happens at a scan: the detector reads the flow, the controller updates its discrete
/// states and computes the command, which a dead time delays by whole scans.
pub(crate) struct Scans {
    pub(crate) ts: f64,
    pub(crate) y_prev: f64,
    pub(crate) delay: usize,
    pub(crate) queue: std::collections::VecDeque<f64>,
    pub(crate) detector: Option<SurgeDetectorState>,
}

impl Scans {
    pub(crate) fn new(cfg: &LoopConfig) -> Self {
        let ts = cfg.sample_time;
        Scans {
            ts,
            y_prev: 0.0,
            delay: if ts > 0.0 {
                (cfg.valve.dead_time / ts).round() as usize
            } else {
                0
            },
            queue: std::collections::VecDeque::new(),
            detector: cfg.detector.map(SurgeDetectorState::new),
        }
    }

    /// A sampled-data command from the state at a scan, derivative by backward difference.
    pub(crate) fn command<K: Controller, const N: usize>(
        &self,
        sys: &LoopSystem<'_, K, N>,
        t: f64,
        s: &[f64; N],
    ) -> f64 {
        let free = LoopSystem {
            u_held: None,
            ..*sys
        };
        let ev = free.evaluate(t, s);
        let law = sys
            .controller
            .law(&ev.signals, controller_states(sys.controller, s));
        law.offset + law.slope * (ev.signals.y - self.y_prev) / self.ts
    }

    pub(crate) fn at<K: Controller, const N: usize>(
        &mut self,
        sys: &mut LoopSystem<'_, K, N>,
        t: f64,
        s: &mut [f64; N],
        flags: u8,
        first: bool,
    ) {
        if flags & DETECT != 0
            && let Some(det) = &mut self.detector
        {
            let phi = sys.evaluate(t, s).sample.phi;
            if det.update(t, phi).is_some() {
                sys.surges += 1;
            }
        }
        if flags & SAMPLE != 0 {
            if first {
                self.y_prev = sys.evaluate(t, s).signals.y;
            }
            let signals = sys.evaluate(t, s).signals;
            let k = sys.controller.states();
            sys.controller.on_scan(&signals, &mut s[C0..C0 + k]);
            let mut u = self.command(sys, t, s);
            if self.delay > 0 {
                if first {
                    self.queue.extend(std::iter::repeat_n(u, self.delay));
                }
                self.queue.push_back(u);
                u = self.queue.pop_front().unwrap_or(u);
            }
            sys.u_held = Some(u);
            self.y_prev = sys.evaluate(t, s).signals.y;
        }
    }
}
