//! One step at a time: the interface a driver uses to run any of the integrators (diffsol's
//! `OdeSolverMethod::step` pattern). The loop's driver is written once over it.

use super::{DenseSegment, Dopri5, OdeSystem, Rk4, Rodas4, Stats};
use crate::error::{Result, SurgeError};

/// An integrator that advances one accepted step at a time, never beyond a bound, and can be
/// restarted from a new state after a discontinuity.
///
/// ```
/// use surge::ode::{Dopri5, Dopri5Options, Rk4, Rk4Stepper, Stepper};
/// let f = |_t: f64, y: &[f64; 1], dy: &mut [f64; 1]| dy[0] = -y[0];
/// fn run<St: Stepper<1>>(mut st: St, f: &impl surge::ode::OdeSystem<1>) -> f64 {
///     let mut y = 0.0;
///     while st.t() < 1.0 {
///         y = st.step(f, 1.0).unwrap().y1[0];
///     }
///     y
/// }
/// let exact = (-1.0f64).exp();
/// let a = run(Rk4Stepper::new(Rk4 { h: 1e-3 }, 0.0, [1.0]), &f);
/// let b = run(Dopri5::new(&f, 0.0, [1.0], 1.0, Dopri5Options::tolerances(1e-10, 1e-12)).unwrap(), &f);
/// assert!((a - exact).abs() < 1e-12 && (b - exact).abs() < 1e-9);
/// ```
pub trait Stepper<const N: usize> {
    /// The time reached.
    fn t(&self) -> f64;
    /// Take one accepted step, not beyond `t_bound` (the step's interpolant, kept by the stepper
    /// until the next call).
    fn step<S: OdeSystem<N>>(&mut self, sys: &S, t_bound: f64) -> Result<&DenseSegment<N>>;
    /// Take one accepted step and return where it ended, `(t1, y1)`, leaving its interpolant to
    /// [`Stepper::dense`] (a stepper whose interpolant costs work builds it only when asked).
    fn advance<S: OdeSystem<N>>(&mut self, sys: &S, t_bound: f64) -> Result<(f64, [f64; N])> {
        self.step(sys, t_bound).map(|seg| (seg.t1, seg.y1))
    }
    /// The interpolant of the last step taken.
    fn dense(&mut self) -> &DenseSegment<N>;
    /// Start again from `(t, y)`.
    fn restart<S: OdeSystem<N>>(&mut self, sys: &S, t: f64, y: [f64; N]) -> Result<()>;
    /// Counters so far.
    fn stats(&self) -> Stats;
    /// Go straight to `t_bound` without dense output, where the integrator has such a path
    /// (`None`: it has not; take steps).
    fn jump<S: OdeSystem<N>>(&mut self, _sys: &S, _t_bound: f64) -> Option<Result<[f64; N]>> {
        None
    }
}

impl<const N: usize> Stepper<N> for Dopri5<N> {
    fn t(&self) -> f64 {
        Dopri5::t(self)
    }
    fn step<S: OdeSystem<N>>(&mut self, sys: &S, t_bound: f64) -> Result<&DenseSegment<N>> {
        Dopri5::step(self, sys, t_bound)
    }
    fn advance<S: OdeSystem<N>>(&mut self, sys: &S, t_bound: f64) -> Result<(f64, [f64; N])> {
        Dopri5::advance(self, sys, t_bound)
    }
    fn dense(&mut self) -> &DenseSegment<N> {
        Dopri5::dense(self)
    }
    fn restart<S: OdeSystem<N>>(&mut self, sys: &S, t: f64, y: [f64; N]) -> Result<()> {
        let t_end = self.t_end();
        Dopri5::restart(self, sys, t, y, t_end)
    }
    fn stats(&self) -> Stats {
        Dopri5::stats(self)
    }
}

impl<const N: usize> Stepper<N> for Rodas4<N> {
    fn t(&self) -> f64 {
        Rodas4::t(self)
    }
    fn step<S: OdeSystem<N>>(&mut self, sys: &S, t_bound: f64) -> Result<&DenseSegment<N>> {
        Rodas4::step(self, sys, t_bound)
    }
    fn dense(&mut self) -> &DenseSegment<N> {
        Rodas4::dense(self)
    }
    fn restart<S: OdeSystem<N>>(&mut self, sys: &S, t: f64, y: [f64; N]) -> Result<()> {
        let t_end = self.t_end();
        Rodas4::restart(self, sys, t, y, t_end)
    }
    fn stats(&self) -> Stats {
        Rodas4::stats(self)
    }
}

/// Fixed-step RK4 one step at a time, with Hermite dense output. Steps are counted from the last
/// restart, `t_0 + k h`, and the last one before a bound is shortened to land on it (the same
/// sequence as [`Rk4`]'s `integrate`).
#[derive(Debug, Clone)]
pub struct Rk4Stepper<const N: usize> {
    rk: Rk4,
    t0: f64,
    n: usize,
    plan: Option<(f64, usize)>,
    t: f64,
    y: [f64; N],
    k1: Option<[f64; N]>,
    stats: Stats,
    segment: DenseSegment<N>,
}

impl<const N: usize> Rk4Stepper<N> {
    /// A stepper at `(t0, y0)`.
    pub fn new(rk: Rk4, t0: f64, y0: [f64; N]) -> Self {
        Rk4Stepper {
            rk,
            t0,
            n: 0,
            plan: None,
            t: t0,
            y: y0,
            k1: None,
            stats: Stats::default(),
            segment: DenseSegment {
                t0,
                t1: t0,
                h: 0.0,
                y0,
                y1: y0,
                r: [y0, [0.0; N], [0.0; N], [0.0; N], [0.0; N]],
            },
        }
    }
}

impl<const N: usize> Stepper<N> for Rk4Stepper<N> {
    fn t(&self) -> f64 {
        self.t
    }

    fn step<S: OdeSystem<N>>(&mut self, sys: &S, t_bound: f64) -> Result<&DenseSegment<N>> {
        let n_steps = match self.plan {
            Some((end, n)) if end == t_bound => n,
            _ => {
                let n = self.rk.step_count(self.t0, t_bound)?;
                self.plan = Some((t_bound, n));
                n
            }
        };
        let k1 = match self.k1 {
            Some(k) => k,
            None => {
                let mut k = [0.0; N];
                sys.rhs(self.t, &self.y, &mut k);
                self.stats.rhs_evals += 1;
                k
            }
        };
        let t = self.t;
        let y = self.y;
        let t_next = if self.n + 1 >= n_steps {
            t_bound
        } else {
            self.t0 + (self.n + 1) as f64 * self.rk.h
        };
        let h = t_next - t;
        let y_new = Rk4::step(sys, t, &y, &k1, h);
        let mut k_new = [0.0; N];
        sys.rhs(t_next, &y_new, &mut k_new);
        self.stats.rhs_evals += 4;
        self.stats.accepted_steps += 1;
        if y_new.iter().chain(k_new.iter()).any(|v| !v.is_finite()) {
            return Err(SurgeError::NonFiniteState { t: t_next });
        }
        self.segment = super::rk4::hermite_segment(t, t_next, &y, &y_new, &k1, &k_new);
        self.n += 1;
        self.t = t_next;
        self.y = y_new;
        self.k1 = Some(k_new);
        Ok(&self.segment)
    }

    fn dense(&mut self) -> &DenseSegment<N> {
        &self.segment
    }

    fn restart<S: OdeSystem<N>>(&mut self, _sys: &S, t: f64, y: [f64; N]) -> Result<()> {
        // The derivative is evaluated at the next step, so a restart that is only jumped over
        // costs nothing.
        self.t0 = t;
        self.t = t;
        self.y = y;
        self.n = 0;
        self.plan = None;
        self.k1 = None;
        Ok(())
    }

    fn stats(&self) -> Stats {
        self.stats
    }

    fn jump<S: OdeSystem<N>>(&mut self, sys: &S, t_bound: f64) -> Option<Result<[f64; N]>> {
        Some(
            self.rk
                .integrate_final(sys, self.t, self.y, t_bound)
                .map(|(y, st)| {
                    self.stats += st;
                    self.t0 = t_bound;
                    self.t = t_bound;
                    self.y = y;
                    self.n = 0;
                    self.plan = None;
                    self.k1 = None;
                    y
                }),
        )
    }
}
