//! Integrators: Dormand–Prince 5(4) with dense output and event location, the Rosenbrock
//! method RODAS4 for stiff stretches, and fixed-step RK4.
//!
//! The problem ([`OdeSystem`]) is defined apart from the solver. Every solve returns
//! [`Stats`] and a [`StopReason`]; failures are typed ([`crate::SurgeError`]).

mod auto_switch;
mod dopri5;
mod event;
mod rk4;
mod rodas4;
mod stepper;

pub use auto_switch::AutoSwitch;
pub use dopri5::{Dopri5, Dopri5Options};
pub use event::{Direction, Event, EventDetector, EventHit, find_root};
pub use rk4::Rk4;
pub use rodas4::Rodas4;
pub use stepper::{Rk4Stepper, Stepper};

use crate::error::Result;

/// A system of `N` first-order ODEs `y' = f(t, y)`.
///
/// ```
/// use surge::ode::OdeSystem;
/// struct Decay;
/// impl OdeSystem<1> for Decay {
///     fn rhs(&self, _t: f64, y: &[f64; 1], dy: &mut [f64; 1]) { dy[0] = -y[0]; }
/// }
/// let mut dy = [0.0];
/// Decay.rhs(0.0, &[2.0], &mut dy);
/// assert_eq!(dy[0], -2.0);
/// ```
pub trait OdeSystem<const N: usize> {
    /// Write `f(t, y)` into `dy`.
    fn rhs(&self, t: f64, y: &[f64; N], dy: &mut [f64; N]);
    /// Whether no rate depends on state `i` (an output integral, padding): its Jacobian column
    /// is zero, and a stiff solver skips it.
    fn no_rate_depends_on(&self, i: usize) -> bool {
        self.is_padding(i)
    }
    /// Whether state `i` is padding: carried only to fill the width `N`, zero at the start, with
    /// a zero rate, read by no rate. The error norms are RMS over the other states, so a padded
    /// system takes the same steps as the same system without its padding.
    fn is_padding(&self, _i: usize) -> bool {
        false
    }
}

/// `1 / n`, where `n` is the number of `sys`'s states that are not padding (at least one): the
/// factor of an error norm's sum of squares.
pub(crate) fn inv_live_states<S: OdeSystem<N> + ?Sized, const N: usize>(sys: &S) -> f64 {
    let live = (0..N).filter(|&i| !sys.is_padding(i)).count().max(1);
    1.0 / live as f64
}

impl<const N: usize, F: Fn(f64, &[f64; N], &mut [f64; N])> OdeSystem<N> for F {
    fn rhs(&self, t: f64, y: &[f64; N], dy: &mut [f64; N]) {
        self(t, y, dy)
    }
}

/// Counters of one solve.
///
/// ```
/// let s = surge::ode::Stats::default();
/// assert_eq!(s.rhs_evals, 0);
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
pub struct Stats {
    /// Right-hand-side evaluations.
    pub rhs_evals: usize,
    /// Accepted steps.
    pub accepted_steps: usize,
    /// Rejected steps.
    pub rejected_steps: usize,
}

impl std::ops::AddAssign for Stats {
    fn add_assign(&mut self, o: Stats) {
        self.rhs_evals += o.rhs_evals;
        self.accepted_steps += o.accepted_steps;
        self.rejected_steps += o.rejected_steps;
    }
}

/// Why a solve stopped.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum StopReason {
    /// The end time was reached.
    Finished,
    /// A terminal event fired.
    Event {
        /// Index of the event in the list given to the solver.
        index: usize,
        /// Time of the event.
        t: f64,
    },
}

/// One step's interpolant: `y(t0 + θh) = r0 + θ(r1 + (1−θ)(r2 + θ(r3 + (1−θ) r4)))`.
///
/// DOPRI5 fills all five coefficients (its 4th-order dense output); RK4 leaves `r4 = 0`,
/// which makes it the cubic Hermite interpolant.
///
/// ```
/// use surge::ode::DenseSegment;
/// let seg = DenseSegment { t0: 0.0, t1: 1.0, h: 1.0, y0: [0.0], y1: [1.0], r: [[0.0], [1.0], [0.0], [0.0], [0.0]] };
/// assert_eq!(seg.eval(0.5)[0], 0.5);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DenseSegment<const N: usize> {
    /// Start of the step.
    pub t0: f64,
    /// End of the valid interval (`t0 + h`, or earlier when cut at an event).
    pub t1: f64,
    /// Step size of the interpolant.
    pub h: f64,
    /// State at the start.
    pub y0: [f64; N],
    /// State at the end.
    pub y1: [f64; N],
    /// Interpolation coefficients.
    pub r: [[f64; N]; 5],
}

impl<const N: usize> DenseSegment<N> {
    /// The interpolated state at `t` (meant for `t0 <= t <= t0 + h`).
    #[inline]
    pub fn eval(&self, t: f64) -> [f64; N] {
        let theta = (t - self.t0) / self.h;
        let theta1 = 1.0 - theta;
        let mut y = [0.0; N];
        for (i, yi) in y.iter_mut().enumerate() {
            *yi = self.r[0][i]
                + theta
                    * (self.r[1][i]
                        + theta1 * (self.r[2][i] + theta * (self.r[3][i] + theta1 * self.r[4][i])));
        }
        y
    }

    /// The segment cut short at `t` (`t0 < t <= t1`), for stopping at an event.
    pub fn truncated(&self, t: f64) -> DenseSegment<N> {
        // Keep the polynomial (and its h), move only the end of the valid interval.
        DenseSegment {
            t1: t,
            y1: self.eval(t),
            ..*self
        }
    }
}

/// The result of integrating from `t0` to the end (or to a terminal event).
#[derive(Debug, Clone, PartialEq)]
pub struct Solution<const N: usize> {
    /// Final time.
    pub t: f64,
    /// Final state.
    pub y: [f64; N],
    /// Counters.
    pub stats: Stats,
    /// Why it stopped.
    pub stop: StopReason,
    /// Every event located on the way (terminal or not), in time order.
    pub events: Vec<EventHit<N>>,
}

/// Anything that can integrate an [`OdeSystem`] over an interval: DOPRI5 options or RK4.
///
/// The `observer` sees each accepted step as a [`DenseSegment`] (cut at a terminal event).
pub trait Integrator {
    /// Integrate `sys` from `(t0, y0)` to `t_end`, stopping early at a terminal event.
    fn integrate<S: OdeSystem<N>, const N: usize>(
        &self,
        sys: &S,
        t0: f64,
        y0: [f64; N],
        t_end: f64,
        events: &mut [Event<'_, N>],
        observer: &mut dyn FnMut(&DenseSegment<N>),
    ) -> Result<Solution<N>>;
}

/// Sample a list of segments on a uniform grid `t0, t0+dt, …` (inclusive of the last segment's end).
///
/// ```
/// use surge::ode::{Dopri5Options, Integrator, sample_uniform};
/// let mut segs = Vec::new();
/// let f = |_t: f64, y: &[f64; 1], dy: &mut [f64; 1]| dy[0] = -y[0];
/// Dopri5Options::default().integrate(&f, 0.0, [1.0], 1.0, &mut [], &mut |s| segs.push(*s)).unwrap();
/// let pts = sample_uniform(&segs, 0.25);
/// assert_eq!(pts.len(), 5);
/// assert!((pts[4].1[0] - (-1.0f64).exp()).abs() < 1e-6);
/// ```
pub fn sample_uniform<const N: usize>(
    segments: &[DenseSegment<N>],
    dt: f64,
) -> Vec<(f64, [f64; N])> {
    let mut out = Vec::new();
    let (Some(first), Some(last)) = (segments.first(), segments.last()) else {
        return out;
    };
    let t0 = first.t0;
    let t_end = last.t1;
    let n = ((t_end - t0) / dt + 1e-9).floor() as usize;
    let mut seg = 0;
    for i in 0..=n {
        let t = (t0 + i as f64 * dt).min(t_end);
        while seg + 1 < segments.len() && segments[seg].t1 < t {
            seg += 1;
        }
        out.push((t, segments[seg].eval(t)));
    }
    if let Some(&(tl, _)) = out.last() {
        if t_end - tl > 1e-9 * dt {
            out.push((t_end, last.y1));
        }
    }
    out
}
