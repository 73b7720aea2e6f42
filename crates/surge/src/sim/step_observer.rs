//! Watching a run as it goes: an observer of your own is told every accepted step and the
//! signals at its end, in the one pass that integrates the loop (argmin's `Observe`).

use super::loop_sample::LoopSample;
use super::trajectory::{LoopResponse, LoopSegment};
use crate::error::Result;

/// Watches a kept run step by step while it is integrated
/// ([`simulate_loop_observed`](super::simulate_loop_observed)): each accepted step (its
/// interpolant over `[t0, t1]`, the valve mode and discrete state it ran in) and every signal at
/// its end, in time order; then the whole response. An error from either stops the run and is
/// returned.
///
/// ```
/// use surge::control::Mras;
/// use surge::sim::{simulate_loop, simulate_loop_observed, LoopConfig, LoopSample, LoopSegment, StepObserver};
/// /// The valve's travel, sum of |Δx| over the steps.
/// #[derive(Default)]
/// struct Travel { last: Option<f64>, travel: f64, steps: usize }
/// impl StepObserver for Travel {
///     fn step(&mut self, _seg: &LoopSegment, end: &LoopSample) -> surge::Result<()> {
///         if let Some(x) = self.last { self.travel += (end.x - x).abs(); }
///         self.last = Some(end.x);
///         self.steps += 1;
///         Ok(())
///     }
/// }
/// let cfg = LoopConfig::paper(0.35);
/// let k = Mras::new(1.0).unwrap();
/// let mut travel = Travel::default();
/// let run = simulate_loop_observed(&cfg, &k, &mut [&mut travel]).unwrap();
/// // One pass: every stored step was seen, and the run is the one simulate_loop returns.
/// assert_eq!(travel.steps, run.segments.len());
/// assert_eq!(run.metrics, simulate_loop(&cfg, &k).unwrap().metrics);
/// assert!(travel.travel > 0.0);
/// ```
pub trait StepObserver {
    /// An accepted step and the signals at its end.
    fn step(&mut self, segment: &LoopSegment, end: &LoopSample) -> Result<()>;
    /// The run is done: its whole response (metrics, events, every step).
    fn done(&mut self, _run: &LoopResponse) -> Result<()> {
        Ok(())
    }
}
