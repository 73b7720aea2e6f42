//! Watching a run as it goes: the run's own metrics and an observer of your own are each told
//! every accepted step, in the one pass that integrates the loop (argmin's `Observe`).

use super::loop_sample::LoopSample;
use super::trajectory::{LoopResponse, LoopSegment};
use crate::error::Result;

/// How a step's signals are read at a time on it.
pub(crate) type Eval<'a> = &'a dyn Fn(&LoopSegment, f64) -> LoopSample;

/// An accepted step as an observer sees it: the step, the signals at its end, and every signal
/// anywhere on it and on the few steps before it ([`StepView::at`]), to locate a crossing or an
/// extremum by root finding on the dense output as the run's own metrics do.
pub struct StepView<'a> {
    /// The steps at hand, oldest first, ending with this one.
    pub(crate) window: &'a [LoopSegment],
    pub(crate) eval: Eval<'a>,
    /// The signals at the step's end, evaluated when first asked for.
    pub(crate) end: std::cell::OnceCell<LoopSample>,
}

impl<'a> StepView<'a> {
    /// The step that ends `window`, read through `eval`.
    pub(crate) fn new(window: &'a [LoopSegment], eval: Eval<'a>) -> Self {
        StepView {
            window,
            eval,
            end: std::cell::OnceCell::new(),
        }
    }

    /// The step (its interval, the valve mode and discrete state it ran in).
    pub fn segment(&self) -> &LoopSegment {
        self.window.last().expect("a view holds its step")
    }

    /// Every signal at the step's end.
    pub fn end(&self) -> &LoopSample {
        self.end.get_or_init(|| {
            let s = self.segment();
            (self.eval)(s, s.t1())
        })
    }

    /// The earliest time [`StepView::at`] reads: the start of the oldest step at hand (up to
    /// three before this one; zero-length steps at events count).
    pub fn from(&self) -> f64 {
        self.window[0].t0()
    }

    /// Every signal at `t`, on this step or one of the steps at hand before it (`t` is clamped
    /// to `[from(), segment().t1()]`).
    pub fn at(&self, t: f64) -> LoopSample {
        let t = t.clamp(self.from(), self.segment().t1());
        let i = self
            .window
            .partition_point(|s| s.t1() < t)
            .min(self.window.len() - 1);
        (self.eval)(&self.window[i], t)
    }
}

/// Watches a kept run step by step while it is integrated
/// ([`simulate_loop_observed`](super::simulate_loop_observed)): each accepted step in time
/// order ([`StepView`]: the step, the signals at its end and anywhere on it), then the whole
/// response. The run's own metrics are taken in the same pass. An error from either method
/// stops the run and is returned.
///
/// ```
/// use surge::control::Mras;
/// use surge::sim::{simulate_loop, simulate_loop_observed, LoopConfig, StepObserver, StepView};
/// /// The valve's travel, sum of |Δx| over the steps, and the first time y reaches 0.54
/// /// (located on the dense output).
/// #[derive(Default)]
/// struct Travel { last: Option<f64>, travel: f64, steps: usize, reached: Option<f64> }
/// impl StepObserver for Travel {
///     fn step(&mut self, step: &StepView) -> surge::Result<()> {
///         let end = step.end();
///         if let Some(x) = self.last { self.travel += (end.x - x).abs(); }
///         self.last = Some(end.x);
///         self.steps += 1;
///         let t0 = step.segment().t0();
///         if self.reached.is_none() && step.at(t0).y < 0.54 && end.y >= 0.54 {
///             // Bisection on the step's interpolant.
///             let (mut a, mut b) = (t0, end.t);
///             for _ in 0..60 {
///                 let m = 0.5 * (a + b);
///                 if step.at(m).y < 0.54 { a = m } else { b = m }
///             }
///             self.reached = Some(b);
///         }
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
/// let t = travel.reached.unwrap();
/// assert!((run.sample_at(t).unwrap().y - 0.54).abs() < 1e-12);
/// ```
pub trait StepObserver {
    /// An accepted step: the step, the signals at its end and anywhere on it.
    fn step(&mut self, step: &StepView<'_>) -> Result<()>;
    /// The run is done: its whole response (metrics, events, every step).
    fn done(&mut self, _run: &LoopResponse) -> Result<()> {
        Ok(())
    }
}
