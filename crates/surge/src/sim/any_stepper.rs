//! The loop's integrator chosen at run time, driven through one [`Stepper`].

use crate::error::Result;
use crate::ode::{AutoSwitch, DenseSegment, Dopri5, OdeSystem, Rk4Stepper, Rodas4, Stats, Stepper};

/// The loop's integrator: RK4, DOPRI5, RODAS4 or the switch between the last two, each driven through [`Stepper`].
pub(crate) enum AnyStepper<const N: usize> {
    Rk4(Rk4Stepper<N>),
    Dopri5(Dopri5<N>),
    Rodas4(Rodas4<N>),
    Auto(Box<AutoSwitch<N>>),
}

impl<const N: usize> Stepper<N> for AnyStepper<N> {
    fn t(&self) -> f64 {
        match self {
            AnyStepper::Rk4(s) => s.t(),
            AnyStepper::Dopri5(s) => Stepper::t(s),
            AnyStepper::Rodas4(s) => Stepper::t(s),
            AnyStepper::Auto(s) => Stepper::t(s.as_ref()),
        }
    }
    #[inline]
    fn step<S: OdeSystem<N>>(&mut self, sys: &S, t_bound: f64) -> Result<&DenseSegment<N>> {
        match self {
            AnyStepper::Rk4(s) => s.step(sys, t_bound),
            AnyStepper::Dopri5(s) => Stepper::step(s, sys, t_bound),
            AnyStepper::Rodas4(s) => Stepper::step(s, sys, t_bound),
            AnyStepper::Auto(s) => Stepper::step(s.as_mut(), sys, t_bound),
        }
    }
    #[inline]
    fn advance<S: OdeSystem<N>>(&mut self, sys: &S, t_bound: f64) -> Result<(f64, [f64; N])> {
        match self {
            AnyStepper::Rk4(s) => s.advance(sys, t_bound),
            AnyStepper::Dopri5(s) => Stepper::advance(s, sys, t_bound),
            AnyStepper::Rodas4(s) => Stepper::advance(s, sys, t_bound),
            AnyStepper::Auto(s) => Stepper::advance(s.as_mut(), sys, t_bound),
        }
    }
    fn dense(&mut self) -> &DenseSegment<N> {
        match self {
            AnyStepper::Rk4(s) => s.dense(),
            AnyStepper::Dopri5(s) => Stepper::dense(s),
            AnyStepper::Rodas4(s) => Stepper::dense(s),
            AnyStepper::Auto(s) => Stepper::dense(s.as_mut()),
        }
    }
    fn restart<S: OdeSystem<N>>(&mut self, sys: &S, t: f64, y: [f64; N]) -> Result<()> {
        match self {
            AnyStepper::Rk4(s) => s.restart(sys, t, y),
            AnyStepper::Dopri5(s) => Stepper::restart(s, sys, t, y),
            AnyStepper::Rodas4(s) => Stepper::restart(s, sys, t, y),
            AnyStepper::Auto(s) => Stepper::restart(s.as_mut(), sys, t, y),
        }
    }
    fn stats(&self) -> Stats {
        match self {
            AnyStepper::Rk4(s) => s.stats(),
            AnyStepper::Dopri5(s) => Stepper::stats(s),
            AnyStepper::Rodas4(s) => Stepper::stats(s),
            AnyStepper::Auto(s) => Stepper::stats(s.as_ref()),
        }
    }
    fn jump<S: OdeSystem<N>>(&mut self, sys: &S, t_bound: f64) -> Option<Result<[f64; N]>> {
        match self {
            AnyStepper::Rk4(s) => s.jump(sys, t_bound),
            AnyStepper::Dopri5(_) | AnyStepper::Rodas4(_) | AnyStepper::Auto(_) => None,
        }
    }
}
