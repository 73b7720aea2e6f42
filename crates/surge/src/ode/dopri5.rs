//! Dormand–Prince 5(4) (Hairer's DOPRI5): PI step-size control, 4th-order dense output.

use super::{
    DenseSegment, Event, EventDetector, Integrator, OdeSystem, Solution, Stats, StopReason,
};
use crate::error::{Result, SurgeError, require_positive};

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Options of the adaptive Dormand–Prince 5(4) solver.
///
/// ```
/// use surge::ode::{Dopri5Options, Integrator};
/// // y' = -y, y(0) = 1: y(1) = e^-1
/// let f = |_t: f64, y: &[f64; 1], dy: &mut [f64; 1]| dy[0] = -y[0];
/// let sol = Dopri5Options::default().integrate(&f, 0.0, [1.0], 1.0, &mut [], &mut |_| {}).unwrap();
/// assert!((sol.y[0] - (-1.0f64).exp()).abs() < 1e-7);
/// assert!(sol.stats.rhs_evals > 0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Dopri5Options {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
    /// Initial step (0 = Hairer's automatic choice).
    pub h0: f64,
    /// Largest step (0 = no limit other than the interval).
    pub h_max: f64,
    /// Step budget.
    pub max_steps: usize,
}

impl Default for Dopri5Options {
    fn default() -> Self {
        Dopri5Options {
            rtol: 1e-8,
            atol: 1e-10,
            h0: 0.0,
            h_max: 0.0,
            max_steps: 10_000_000,
        }
    }
}

impl Dopri5Options {
    /// Options with the given tolerances and the other fields at their defaults.
    pub fn tolerances(rtol: f64, atol: f64) -> Self {
        Dopri5Options {
            rtol,
            atol,
            ..Default::default()
        }
    }

    /// [`validate`](Self::validate), and tolerances a user may ask for: at most 1e-2 each.
    /// Looser ones let the error control accept steps that leave the solution (a flow of 8221
    /// from rtol = atol = 10); a fixed-step experiment sets them loose in code, on purpose.
    pub fn validate_user(&self) -> Result<()> {
        self.validate()?;
        for (name, v) in [("rtol", self.rtol), ("atol", self.atol)] {
            if v > MAX_USER_TOLERANCE {
                return Err(SurgeError::invalid(name, v, "must be at most 1e-2"));
            }
        }
        Ok(())
    }

    /// Check every field; the error names the field.
    pub fn validate(&self) -> Result<()> {
        require_positive("rtol", self.rtol)?;
        require_positive("atol", self.atol)?;
        if !(self.h0.is_finite() && self.h0 >= 0.0) {
            return Err(SurgeError::invalid("h0", self.h0, "must be >= 0"));
        }
        if !(self.h_max.is_finite() && self.h_max >= 0.0) {
            return Err(SurgeError::invalid("h_max", self.h_max, "must be >= 0"));
        }
        if self.rtol < 1e-15 {
            return Err(SurgeError::invalid(
                "rtol",
                self.rtol,
                "must be at least 1e-15",
            ));
        }
        Ok(())
    }
}

/// The loosest tolerance a user's case may ask for ([`Dopri5Options::validate_user`]).
pub const MAX_USER_TOLERANCE: f64 = 1e-2;

/// The DOPRI5 stepper: state, FSAL derivative, step size and controller memory.
///
/// Drive it one accepted step at a time with [`Dopri5::step`]; after a discontinuity
/// (a mode switch of a hybrid system) call [`Dopri5::restart`].
#[derive(Debug, Clone)]
pub struct Dopri5<const N: usize> {
    t: f64,
    y: [f64; N],
    k1: [f64; N],
    h: f64,
    opts: Dopri5Options,
    stats: Stats,
    ln_facold: f64,
    last_rejected: bool,
    segment: DenseSegment<N>,
    /// The last accepted step's `k1, k3, k4, k5, k6, k7`, from which its dense output is built
    /// when asked for ([`Dopri5::dense`]).
    stages: [[f64; N]; 6],
    /// Whether `segment.r` is the last step's.
    dense_built: bool,
    t_end: f64,
    /// Whether to estimate `h |lambda|` at each accepted step ([`Dopri5::stiffness`]).
    watch_stiffness: bool,
    stiffness: f64,
    /// `1 /` the number of live states (the error norm is an RMS over them; padding is skipped).
    inv_live: f64,
}

#[inline]
fn axpy<const N: usize>(y: &[f64; N], h: f64, terms: &[(f64, &[f64; N])]) -> [f64; N] {
    let mut out = *y;
    for (c, k) in terms {
        let hc = h * c;
        for i in 0..N {
            out[i] += hc * k[i];
        }
    }
    out
}

impl<const N: usize> Dopri5<N> {
    /// A stepper at `(t0, y0)` heading for `t_end`; evaluates `f(t0, y0)` (and picks the first step).
    pub fn new<S: OdeSystem<N>>(
        sys: &S,
        t0: f64,
        y0: [f64; N],
        t_end: f64,
        opts: Dopri5Options,
    ) -> Result<Self> {
        opts.validate()?;
        if !t0.is_finite() || !t_end.is_finite() || t_end <= t0 {
            return Err(SurgeError::invalid(
                "t_end",
                t_end,
                "must be finite and after t0",
            ));
        }
        if y0.iter().any(|v| !v.is_finite()) {
            return Err(SurgeError::NonFiniteState { t: t0 });
        }
        let mut s = Dopri5 {
            t: t0,
            y: y0,
            k1: [0.0; N],
            h: 0.0,
            opts,
            stats: Stats::default(),
            ln_facold: -9.210340371976182,
            last_rejected: false,
            segment: DenseSegment {
                t0,
                t1: t0,
                h: 0.0,
                y0,
                y1: y0,
                r: [[0.0; N]; 5],
            },
            stages: [[0.0; N]; 6],
            dense_built: true,
            t_end,
            watch_stiffness: false,
            stiffness: 0.0,
            inv_live: 1.0 / N as f64,
        };
        s.restart(sys, t0, y0, t_end)?;
        Ok(s)
    }

    /// Start again from `(t, y)` (after a state jump or a switch of the right-hand side):
    /// re-evaluates the derivative; keeps the last step size unless it was never set.
    pub fn restart<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        t: f64,
        y: [f64; N],
        t_end: f64,
    ) -> Result<()> {
        self.t_end = t_end;
        self.t = t;
        self.y = y;
        self.inv_live = super::inv_live_states(sys);
        sys.rhs(t, &y, &mut self.k1);
        self.stats.rhs_evals += 1;
        if self.k1.iter().any(|v| !v.is_finite()) {
            return Err(SurgeError::NonFiniteState { t });
        }
        self.last_rejected = false;
        self.ln_facold = -9.210340371976182;
        if self.opts.h0 > 0.0 {
            self.h = self.opts.h0;
        } else if self.h <= 0.0 {
            self.h = self.initial_step(sys, t_end);
        }
        let span = t_end - t;
        if span > 0.0 && self.h > span {
            self.h = span;
        }
        Ok(())
    }

    /// Hairer's starting-step heuristic.
    fn initial_step<S: OdeSystem<N>>(&mut self, sys: &S, t_end: f64) -> f64 {
        let (rtol, atol) = (self.opts.rtol, self.opts.atol);
        let mut dnf = 0.0;
        let mut dny = 0.0;
        for i in 0..N {
            let sk = atol + rtol * self.y[i].abs();
            dnf += (self.k1[i] / sk).powi(2);
            dny += (self.y[i] / sk).powi(2);
        }
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else {
            (dny / dnf).sqrt() * 0.01
        };
        let span = t_end - self.t;
        h = h.min(span);
        if self.opts.h_max > 0.0 {
            h = h.min(self.opts.h_max);
        }
        let y1 = axpy(&self.y, h, &[(1.0, &self.k1)]);
        let mut f1 = [0.0; N];
        sys.rhs(self.t + h, &y1, &mut f1);
        self.stats.rhs_evals += 1;
        let mut der2 = 0.0;
        for i in 0..N {
            let sk = atol + rtol * self.y[i].abs();
            der2 += ((f1[i] - self.k1[i]) / sk).powi(2);
        }
        let der2 = der2.sqrt() / h;
        let der12 = der2.max(dnf.sqrt());
        let h1 = if der12 <= 1e-15 {
            (h * 1e-3).max(1e-6)
        } else {
            (0.01 / der12).powf(0.2)
        };
        let mut h = (100.0 * h).min(h1).min(span);
        if self.opts.h_max > 0.0 {
            h = h.min(self.opts.h_max);
        }
        if !(h.is_finite() && h > 0.0) {
            h = span.min(1e-6);
        }
        h
    }

    /// Current time.
    pub fn t(&self) -> f64 {
        self.t
    }
    /// Current state.
    pub fn y(&self) -> &[f64; N] {
        &self.y
    }
    /// Derivative at the current state (FSAL).
    pub fn dy(&self) -> &[f64; N] {
        &self.k1
    }
    /// Counters so far.
    pub fn stats(&self) -> Stats {
        self.stats
    }
    /// The interpolant of the last accepted step (its dense output built now if
    /// [`Dopri5::advance`] left it for later).
    pub fn dense(&mut self) -> &DenseSegment<N> {
        if !self.dense_built {
            let seg = &mut self.segment;
            let [k1, k3, k4, k5, k6, k7] = &self.stages;
            let (y, y_new, h) = (&seg.y0, &seg.y1, seg.h);
            let r = &mut seg.r;
            for i in 0..N {
                let ydiff = y_new[i] - y[i];
                let bspl = h * k1[i] - ydiff;
                r[0][i] = y[i];
                r[1][i] = ydiff;
                r[2][i] = bspl;
                r[3][i] = ydiff - h * k7[i] - bspl;
                r[4][i] = h
                    * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
            }
            self.dense_built = true;
        }
        &self.segment
    }
    /// The end time it heads for (the bound of its first-step guess).
    pub fn t_end(&self) -> f64 {
        self.t_end
    }

    /// Estimate `h |lambda|`, the last step times the stiffest eigenvalue's size, at each
    /// accepted step from then on (Hairer's test: `h |f(y1) − f(ỹ)| / |y1 − ỹ|` with `ỹ` the
    /// sixth stage's point; DOPRI5's stability region reaches about 3.3 along the negative axis).
    pub fn watch_stiffness(&mut self) {
        self.watch_stiffness = true;
    }

    /// The last accepted step's `h |lambda|` estimate (0 unless [`Dopri5::watch_stiffness`]).
    pub fn stiffness(&self) -> f64 {
        self.stiffness
    }

    /// Set the step size to try next (a driver switching integrators hands its step on).
    pub fn set_step_size(&mut self, h: f64) {
        if h.is_finite() && h > 0.0 {
            self.h = h;
        }
    }

    /// The step size the controller proposes next.
    pub fn step_size(&self) -> f64 {
        self.h
    }

    /// Take one accepted step, not beyond `t_bound`. Returns the step's interpolant.
    pub fn step<S: OdeSystem<N>>(&mut self, sys: &S, t_bound: f64) -> Result<&DenseSegment<N>> {
        self.advance(sys, t_bound)?;
        Ok(self.dense())
    }

    /// Take one accepted step, not beyond `t_bound`, and return where it ended; its interpolant
    /// is built only if [`Dopri5::dense`] asks for it (a run that keeps only its end, or whose
    /// events did not cross, never does).
    ///
    /// ```
    /// use surge::ode::{Dopri5, Dopri5Options};
    /// let f = |_t: f64, y: &[f64; 1], dy: &mut [f64; 1]| dy[0] = -y[0];
    /// let opts = Dopri5Options::tolerances(1e-8, 1e-10);
    /// let (mut a, mut b) = (Dopri5::new(&f, 0.0, [1.0], 1.0, opts).unwrap(), Dopri5::new(&f, 0.0, [1.0], 1.0, opts).unwrap());
    /// let (t1, y1) = a.advance(&f, 1.0).unwrap();
    /// let eager = *b.step(&f, 1.0).unwrap();
    /// assert_eq!((t1, y1), (eager.t1, eager.y1));
    /// assert_eq!(*a.dense(), eager); // the same interpolant, built when asked for
    /// ```
    pub fn advance<S: OdeSystem<N>>(&mut self, sys: &S, t_bound: f64) -> Result<(f64, [f64; N])> {
        const SAFE: f64 = 0.9;
        const BETA: f64 = 0.04;
        const EXPO1: f64 = 0.2 - BETA * 0.75;
        const FACC1: f64 = 1.0 / 0.2;
        const FACC2: f64 = 1.0 / 10.0;
        // ln(SAFE) and ln(1e-4), Hairer's floor for facold.
        const SAFE_LN: f64 = -0.10536051565782628;
        const LN_FACOLD_MIN: f64 = -9.210340371976182;
        let (rtol, atol) = (self.opts.rtol, self.opts.atol);
        let t = self.t;
        let y = self.y;
        let k1 = self.k1;
        let mut nonfinite = false;
        loop {
            if self.stats.accepted_steps + self.stats.rejected_steps >= self.opts.max_steps {
                return Err(SurgeError::TooManySteps {
                    t,
                    steps: self.stats.accepted_steps + self.stats.rejected_steps,
                });
            }
            let mut h = self.h;
            if self.opts.h_max > 0.0 {
                h = h.min(self.opts.h_max);
            }
            let mut last = false;
            if t + 1.01 * h >= t_bound {
                h = t_bound - t;
                last = true;
            }
            if h.abs() <= 16.0 * f64::EPSILON * t.abs().max(1.0) {
                if nonfinite {
                    return Err(SurgeError::NonFiniteState { t });
                }
                return Err(SurgeError::StepSizeUnderflow { t, h });
            }
            let mut k2 = [0.0; N];
            // k3..k7 go straight where the dense output reads them (`stages`; k1 joins them
            // when the step is accepted).
            let [_, k3, k4, k5, k6, k7] = &mut self.stages;
            // Stage sums written so that the newest stage enters last, with one multiply-add:
            // the older terms are summed while the right-hand side of the newest one runs.
            let mut ys = [0.0; N];
            for i in 0..N {
                ys[i] = y[i] + (h * A21) * k1[i];
            }
            sys.rhs(t + C2 * h, &ys, &mut k2);
            for i in 0..N {
                ys[i] = (y[i] + (h * A31) * k1[i]) + (h * A32) * k2[i];
            }
            sys.rhs(t + C3 * h, &ys, k3);
            for i in 0..N {
                ys[i] = (y[i] + h * (A41 * k1[i] + A42 * k2[i])) + (h * A43) * k3[i];
            }
            sys.rhs(t + C4 * h, &ys, k4);
            for i in 0..N {
                ys[i] = (y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i])) + (h * A54) * k4[i];
            }
            sys.rhs(t + C5 * h, &ys, k5);
            for i in 0..N {
                ys[i] = (y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i]))
                    + (h * A65) * k5[i];
            }
            let t_new = if last { t_bound } else { t + h };
            sys.rhs(t_new, &ys, k6);
            let mut y_new = [0.0; N];
            for i in 0..N {
                y_new[i] = (y[i] + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i]))
                    + (h * A76) * k6[i];
            }
            sys.rhs(t_new, &y_new, k7);
            self.stats.rhs_evals += 6;
            // Error norm squared (RMS over the live components: padding adds 0 to the sum and
            // nothing to the count), with k7 entering last.
            let mut err2 = 0.0;
            for i in 0..N {
                let w = h / (atol + rtol * y[i].abs().max(y_new[i].abs()));
                let e =
                    (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i]) + E7 * k7[i];
                err2 += (e * w) * (e * w);
            }
            let err2 = err2 * self.inv_live;
            if !err2.is_finite() {
                nonfinite = true;
                self.stats.rejected_steps += 1;
                self.h = h * 0.2;
                self.last_rejected = true;
                continue;
            }
            // Hairer's controller, err^0.17 / facold^0.04, in ln/exp form: one ln and one exp
            // per step instead of two powf, a sqrt and two divisions (same controller).
            let ln_err = 0.5 * err2.max(1e-300).ln();
            if err2 <= 1.0 {
                let ratio = (SAFE_LN + BETA * self.ln_facold - EXPO1 * ln_err)
                    .exp()
                    .clamp(1.0 / FACC1, 1.0 / FACC2);
                let mut h_new = h * ratio;
                self.ln_facold = ln_err.max(LN_FACOLD_MIN);
                if self.last_rejected {
                    h_new = h_new.min(h);
                }
                self.last_rejected = false;
                self.stats.accepted_steps += 1;
                if self.watch_stiffness {
                    let (mut num, mut den) = (0.0, 0.0);
                    for i in 0..N {
                        num += (k7[i] - k6[i]) * (k7[i] - k6[i]);
                        den += (y_new[i] - ys[i]) * (y_new[i] - ys[i]);
                    }
                    self.stiffness = if den > 0.0 {
                        h * (num / den).sqrt()
                    } else {
                        0.0
                    };
                }
                // What the dense output needs, kept for `dense`.
                self.k1 = *k7;
                self.stages[0] = k1;
                self.dense_built = false;
                let seg = &mut self.segment;
                seg.t0 = t;
                seg.t1 = t_new;
                seg.h = h;
                seg.y0 = y;
                seg.y1 = y_new;
                self.t = t_new;
                self.y = y_new;
                self.h = h_new;
                return Ok((t_new, y_new));
            }
            let fac11 = (EXPO1 * ln_err).exp();
            self.stats.rejected_steps += 1;
            self.last_rejected = true;
            self.h = h / FACC1.min(fac11 / SAFE);
        }
    }
}

impl Integrator for Dopri5Options {
    fn integrate<S: OdeSystem<N>, const N: usize>(
        &self,
        sys: &S,
        t0: f64,
        y0: [f64; N],
        t_end: f64,
        events: &mut [Event<'_, N>],
        observer: &mut dyn FnMut(&DenseSegment<N>),
    ) -> Result<Solution<N>> {
        let mut stepper = Dopri5::new(sys, t0, y0, t_end, *self)?;
        let mut detector = EventDetector::new(events, t0, &y0);
        let mut hits = Vec::new();
        let no_events = events.is_empty();
        while stepper.t() < t_end {
            let seg = stepper.step(sys, t_end)?;
            if no_events {
                observer(seg);
                continue;
            }
            let seg = *seg;
            if let Some(stop) = detector.process(events, &seg, &mut hits) {
                let cut = seg.truncated(stop.t);
                observer(&cut);
                return Ok(Solution {
                    t: stop.t,
                    y: stop.y,
                    stats: stepper.stats(),
                    stop: StopReason::Event {
                        index: stop.index,
                        t: stop.t,
                    },
                    events: hits,
                });
            }
            observer(&seg);
        }
        Ok(Solution {
            t: stepper.t(),
            y: *stepper.y(),
            stats: stepper.stats(),
            stop: StopReason::Finished,
            events: hits,
        })
    }
}
