//! DOPRI5 while a run is not stiff, RODAS4 while it is (the idea of LSODA's switch, with
//! Hairer's stiffness test): an explicit step is cheap (six evaluations) but held down by
//! stability where an eigenvalue is large; a Rosenbrock step costs `N + 8` evaluations and an LU
//! factorisation and is not.

use super::{DenseSegment, Dopri5, Dopri5Options, OdeSystem, Rodas4, Stats, Stepper};
use crate::error::Result;

/// `h |lambda|` above which an explicit step counts as held down by stability (Hairer's 3.25;
/// DOPRI5's stability region reaches 3.3 along the negative axis).
const STIFF: f64 = 3.25;
/// Stiff steps before switching to RODAS4 (Hairer's 15).
const TO_IMPLICIT: usize = 15;
/// Non-stiff DOPRI5 steps in a row that clear the count of stiff ones (Hairer's 6).
const CLEAR: usize = 6;
/// Consecutive RODAS4 steps short enough for DOPRI5 before switching back.
const TO_EXPLICIT: usize = 15;

/// Which integrator steps now.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Active {
    Explicit,
    Implicit,
}

/// DOPRI5 and RODAS4 with one state: the step goes to DOPRI5 until fifteen steps are
/// stability-bound (without six free ones in a row between them), then to RODAS4 until fifteen steps in a row are short enough for DOPRI5.
/// Both meet the same tolerances, so the switch moves the cost, not the answer (beyond the
/// tolerance).
///
/// ```
/// use surge::ode::{AutoSwitch, Dopri5Options, Stepper};
/// // Stiff after a fast transient: y0' = −y0, y1' = 50 y0 − 1e4 y1.
/// let f = |_t: f64, y: &[f64; 2], dy: &mut [f64; 2]| {
///     dy[0] = -y[0];
///     dy[1] = 50.0 * y[0] - 1e4 * y[1];
/// };
/// let opts = Dopri5Options::tolerances(1e-8, 1e-12);
/// let mut st = AutoSwitch::new(&f, 0.0, [1.0, 1.0], 10.0, opts).unwrap();
/// let mut y = [0.0; 2];
/// while st.t() < 10.0 {
///     y = st.step(&f, 10.0).unwrap().y1;
/// }
/// assert!((y[0] - (-10f64).exp()).abs() < 1e-9);
/// assert!(st.switches() >= 1);
/// assert!(st.stats().accepted_steps < 2_000); // DOPRI5 alone: about 34,000
/// ```
#[derive(Debug, Clone)]
pub struct AutoSwitch<const N: usize> {
    explicit: Dopri5<N>,
    implicit: Rodas4<N>,
    active: Active,
    /// The integrator that took the last step (its interpolant is the last step's).
    last: Active,
    run: usize,
    calm: usize,
    switches: usize,
}

impl<const N: usize> AutoSwitch<N> {
    /// A stepper at `(t0, y0)` heading for `t_end`, starting with DOPRI5.
    pub fn new<S: OdeSystem<N>>(
        sys: &S,
        t0: f64,
        y0: [f64; N],
        t_end: f64,
        opts: Dopri5Options,
    ) -> Result<Self> {
        let mut explicit = Dopri5::new(sys, t0, y0, t_end, opts)?;
        explicit.watch_stiffness();
        Ok(AutoSwitch {
            explicit,
            implicit: Rodas4::new(sys, t0, y0, t_end, opts)?,
            active: Active::Explicit,
            last: Active::Explicit,
            run: 0,
            calm: 0,
            switches: 0,
        })
    }

    /// How many times it switched integrator.
    pub fn switches(&self) -> usize {
        self.switches
    }

    /// Whether RODAS4 takes the next step.
    pub fn is_implicit(&self) -> bool {
        self.active == Active::Implicit
    }
}

impl<const N: usize> Stepper<N> for AutoSwitch<N> {
    fn t(&self) -> f64 {
        match self.active {
            Active::Explicit => self.explicit.t(),
            Active::Implicit => self.implicit.t(),
        }
    }

    fn step<S: OdeSystem<N>>(&mut self, sys: &S, t_bound: f64) -> Result<&DenseSegment<N>> {
        let t_end = self.explicit.t_end();
        self.last = self.active;
        match self.active {
            Active::Explicit => {
                self.explicit.advance(sys, t_bound)?;
                // A step cut short by the bound says nothing about stability.
                let bound = self.explicit.t() >= t_bound;
                // Hairer's counters: a stiff step adds one, six non-stiff ones in a row clear
                // them (at the stability boundary the estimate hovers about the threshold).
                if !bound {
                    if self.explicit.stiffness() > STIFF {
                        self.run += 1;
                        self.calm = 0;
                    } else {
                        self.calm += 1;
                        if self.calm >= CLEAR {
                            self.run = 0;
                        }
                    }
                }
                if self.run >= TO_IMPLICIT {
                    let (t, y) = (self.explicit.t(), *self.explicit.y());
                    self.implicit.restart(sys, t, y, t_end)?;
                    self.implicit.set_step_size(self.explicit.step_size());
                    self.active = Active::Implicit;
                    self.run = 0;
                    self.calm = 0;
                    self.switches += 1;
                }
                Ok(self.explicit.dense())
            }
            Active::Implicit => {
                self.implicit.step(sys, t_bound)?;
                let bound = self.implicit.t() >= t_bound;
                // A step cut short by the bound says nothing about the step the accuracy allows.
                if !bound {
                    if self.implicit.stiffness() < STIFF {
                        self.run += 1;
                    } else {
                        self.run = 0;
                    }
                }
                if self.run >= TO_EXPLICIT {
                    let (t, y) = (self.implicit.t(), *self.implicit.y());
                    self.explicit.restart(sys, t, y, t_end)?;
                    self.explicit.set_step_size(self.implicit.step_size());
                    self.active = Active::Explicit;
                    self.run = 0;
                    self.switches += 1;
                }
                Ok(self.implicit.dense())
            }
        }
    }

    fn dense(&mut self) -> &DenseSegment<N> {
        // The last step's interpolant is that of the integrator that took it (after a switch,
        // not the one that takes the next).
        match self.last {
            Active::Explicit => self.explicit.dense(),
            Active::Implicit => self.implicit.dense(),
        }
    }

    fn restart<S: OdeSystem<N>>(&mut self, sys: &S, t: f64, y: [f64; N]) -> Result<()> {
        let t_end = self.explicit.t_end();
        match self.active {
            Active::Explicit => self.explicit.restart(sys, t, y, t_end),
            Active::Implicit => self.implicit.restart(sys, t, y, t_end),
        }
    }

    fn stats(&self) -> Stats {
        let mut s = self.explicit.stats();
        s += self.implicit.stats();
        s
    }
}
