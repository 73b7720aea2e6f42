//! Classic fixed-step fourth-order Runge–Kutta.

use super::{
    DenseSegment, Event, EventDetector, Integrator, OdeSystem, Solution, Stats, StopReason,
};
use crate::error::{Result, SurgeError, require_positive};

/// Fixed-step RK4 with step `h` (the last step is shortened to land on the end time).
///
/// ```
/// use surge::ode::{Integrator, Rk4};
/// let f = |_t: f64, y: &[f64; 1], dy: &mut [f64; 1]| dy[0] = -y[0];
/// let sol = Rk4 { h: 1e-3 }.integrate(&f, 0.0, [1.0], 1.0, &mut [], &mut |_| {}).unwrap();
/// assert!((sol.y[0] - (-1.0f64).exp()).abs() < 1e-12);
/// assert_eq!(sol.stats.accepted_steps, 1000);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rk4 {
    /// Step size.
    pub h: f64,
}

impl Rk4 {
    /// One RK4 step of size `h` from `(t, y)`, given `k1 = f(t, y)`; returns the new state.
    #[inline(always)]
    pub fn step<S: OdeSystem<N>, const N: usize>(
        sys: &S,
        t: f64,
        y: &[f64; N],
        k1: &[f64; N],
        h: f64,
    ) -> [f64; N] {
        let mut k2 = [0.0; N];
        let mut k3 = [0.0; N];
        let mut k4 = [0.0; N];
        let mut tmp = [0.0; N];
        for i in 0..N {
            tmp[i] = y[i] + 0.5 * h * k1[i];
        }
        sys.rhs(t + 0.5 * h, &tmp, &mut k2);
        for i in 0..N {
            tmp[i] = y[i] + 0.5 * h * k2[i];
        }
        sys.rhs(t + 0.5 * h, &tmp, &mut k3);
        for i in 0..N {
            tmp[i] = y[i] + h * k3[i];
        }
        sys.rhs(t + h, &tmp, &mut k4);
        let mut out = [0.0; N];
        for i in 0..N {
            out[i] = y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        out
    }
}

impl Rk4 {
    /// The number of steps from `t0` to `t_end` (the last one shortened), with the checks.
    pub(crate) fn step_count(&self, t0: f64, t_end: f64) -> Result<usize> {
        require_positive("h", self.h)?;
        if !t0.is_finite() || !t_end.is_finite() || t_end <= t0 {
            return Err(SurgeError::invalid(
                "t_end",
                t_end,
                "must be finite and after t0",
            ));
        }
        let n_steps = ((t_end - t0) / self.h - 1e-9).ceil().max(1.0);
        if n_steps > 1e9 {
            return Err(SurgeError::invalid(
                "h",
                self.h,
                "gives more than 1e9 steps",
            ));
        }
        Ok(n_steps as usize)
    }

    /// Integrate to `t_end` keeping only the final state (no dense output, no events): the lean
    /// path for runs that need only where they end.
    ///
    /// ```
    /// use surge::ode::Rk4;
    /// let f = |_t: f64, y: &[f64; 1], dy: &mut [f64; 1]| dy[0] = -y[0];
    /// let (y, stats) = Rk4 { h: 1e-3 }.integrate_final(&f, 0.0, [1.0], 1.0).unwrap();
    /// assert!((y[0] - (-1.0f64).exp()).abs() < 1e-12);
    /// assert_eq!(stats.rhs_evals, 4000);
    /// ```
    pub fn integrate_final<S: OdeSystem<N>, const N: usize>(
        &self,
        sys: &S,
        t0: f64,
        y0: [f64; N],
        t_end: f64,
    ) -> Result<([f64; N], Stats)> {
        let n_steps = self.step_count(t0, t_end)?;
        let mut y = y0;
        let mut k1 = [0.0; N];
        let mut t = t0;
        for n in 0..n_steps {
            let t_next = if n + 1 == n_steps {
                t_end
            } else {
                t0 + (n + 1) as f64 * self.h
            };
            sys.rhs(t, &y, &mut k1);
            y = Self::step(sys, t, &y, &k1, t_next - t);
            t = t_next;
        }
        if y.iter().any(|v| !v.is_finite()) {
            return Err(SurgeError::NonFiniteState { t });
        }
        Ok((
            y,
            Stats {
                rhs_evals: 4 * n_steps,
                accepted_steps: n_steps,
                rejected_steps: 0,
            },
        ))
    }
}

impl Integrator for Rk4 {
    fn integrate<S: OdeSystem<N>, const N: usize>(
        &self,
        sys: &S,
        t0: f64,
        y0: [f64; N],
        t_end: f64,
        events: &mut [Event<'_, N>],
        observer: &mut dyn FnMut(&DenseSegment<N>),
    ) -> Result<Solution<N>> {
        let n_steps = self.step_count(t0, t_end)?;
        let mut stats = Stats::default();
        let mut detector = EventDetector::new(events, t0, &y0);
        let mut hits = Vec::new();
        let mut y = y0;
        let mut k1 = [0.0; N];
        sys.rhs(t0, &y, &mut k1);
        stats.rhs_evals += 1;
        let mut t = t0;
        for n in 0..n_steps {
            let t_next = if n + 1 == n_steps {
                t_end
            } else {
                t0 + (n + 1) as f64 * self.h
            };
            let h = t_next - t;
            let y_new = Self::step(sys, t, &y, &k1, h);
            let mut k_new = [0.0; N];
            sys.rhs(t_next, &y_new, &mut k_new);
            stats.rhs_evals += 4;
            stats.accepted_steps += 1;
            if y_new.iter().chain(k_new.iter()).any(|v| !v.is_finite()) {
                return Err(SurgeError::NonFiniteState { t: t_next });
            }
            let seg = hermite_segment(t, t_next, &y, &y_new, &k1, &k_new);
            if let Some(stop) = detector.process(events, &seg, &mut hits) {
                observer(&seg.truncated(stop.t));
                return Ok(Solution {
                    t: stop.t,
                    y: stop.y,
                    stats,
                    stop: StopReason::Event {
                        index: stop.index,
                        t: stop.t,
                    },
                    events: hits,
                });
            }
            observer(&seg);
            y = y_new;
            k1 = k_new;
            t = t_next;
        }
        Ok(Solution {
            t,
            y,
            stats,
            stop: StopReason::Finished,
            events: hits,
        })
    }
}

/// A step's cubic Hermite interpolant from its end states and derivatives (RK4's dense output).
#[inline]
pub(crate) fn hermite_segment<const N: usize>(
    t: f64,
    t_next: f64,
    y: &[f64; N],
    y_new: &[f64; N],
    k1: &[f64; N],
    k_new: &[f64; N],
) -> DenseSegment<N> {
    let h = t_next - t;
    let mut r = [[0.0; N]; 5];
    for i in 0..N {
        let ydiff = y_new[i] - y[i];
        let bspl = h * k1[i] - ydiff;
        r[0][i] = y[i];
        r[1][i] = ydiff;
        r[2][i] = bspl;
        r[3][i] = ydiff - h * k_new[i] - bspl;
    }
    DenseSegment {
        t0: t,
        t1: t_next,
        h,
        y0: *y,
        y1: *y_new,
        r,
    }
}
