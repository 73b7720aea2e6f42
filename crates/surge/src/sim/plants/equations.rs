//! What a plant with states of its own gives the loop at one instant: its rates, the flows and
//! pressures the loop reports, and the flow its transmitter sits in. The loop's side (the
//! transmitter, the command, the valve) follows in `industrial_plant.rs`, one path for every
//! such plant.

use crate::control::ValveMode;
use crate::error::Result;
use crate::network::NETWORK_STATES;
use crate::sim::LoopConfig;

/// What the loop hands a plant at `(t, s)`: the upstream flow, the valve, the run's constants.
#[derive(Clone, Copy)]
pub(crate) struct PlantInputs<'a> {
    pub t: f64,
    /// The upstream flow and its rate.
    pub d: (f64, f64),
    /// The valve's position and its mode.
    pub x: f64,
    pub mode: ValveMode,
    /// The case (its valve and actuator give the recycle flow at a pressure).
    pub cfg: &'a LoopConfig,
    /// The drive's torque at the rest point (shaft runs; computed once per run).
    pub td0: f64,
}

impl PlantInputs<'_> {
    /// The recycle flow at the pressure difference `dp` over the valve.
    #[inline(always)]
    pub fn recycle(&self, dp: f64) -> f64 {
        self.cfg.recycle_flow(self.mode, self.x, dp)
    }
}

/// A plant at one instant: its flow, pressure, speed and rates, and what its transmitter reads.
pub(crate) struct PlantPoint {
    /// The recycle flow.
    pub co: f64,
    /// The compressor's flow and pressure rise (a user plant's first two states).
    pub phi: f64,
    pub psi: f64,
    /// The rotor speed (1 = design).
    pub n: f64,
    /// `[phi', psi', N', (N_0 − N)]`.
    pub rates: [f64; 4],
    /// The shutdown logic holds the valve open.
    pub open_valve: bool,
    /// The rates of the plant's own further states (a network's, a user plant's extra states).
    pub net: [f64; NETWORK_STATES],
    /// The flow the transmitter sits in and its rate with the recycle flow held.
    pub measured: (f64, f64),
    /// The measured flow's direct dependence on the recycle flow, `∂y/∂co` (a plant that
    /// measures its outflow; the paper's valve, checked when the loop is built).
    pub per_recycle: f64,
}

/// A plant at rest at t = 0 (its states written into the loop's state).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct PlantRest {
    /// The flow its transmitter reads.
    pub y: f64,
    /// The drive's torque that holds the speed (0 without a shaft).
    pub drive_torque: f64,
}

/// Which of the plant's slots in the loop's state a plant uses beyond `phi, psi` (the others are
/// padding: no rate, outside the error norm).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub(crate) struct PlantSlots {
    /// The shaft's two (speed, governor integral).
    pub shaft: bool,
    /// How many of the further slots (a network's, a user plant's extra states).
    pub own: usize,
}

/// A plant's equations on the loop's state of width `N` (compiled for each plant type: the
/// loop dispatches statically).
pub(crate) trait PlantEquations {
    /// The plant at `(at.t, s)`.
    fn point<const N: usize>(&self, at: &PlantInputs<'_>, s: &[f64; N]) -> PlantPoint;
    /// Its states at t = 0 written into `s`: at rest for the upstream flow `d0` with the valve
    /// at `x = 0`, or at zero (`zero`, where the plant allows it).
    fn rest<const N: usize>(
        &self,
        cfg: &LoopConfig,
        d0: f64,
        zero: bool,
        s: &mut [f64; N],
    ) -> Result<PlantRest>;
    /// The slots it uses.
    fn slots(&self) -> PlantSlots;
}
