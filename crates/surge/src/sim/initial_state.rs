//! The loop's state at t = 0: at rest (the plant's equilibrium with the valve at its minimum,
//! the controller's own start) or every state at zero.

use super::config::*;
use super::layout::*;
use super::plants::{PlantEquations, PlantRest};
use crate::control::{Controller, LoopStart};
use crate::error::Result;

/// The initial loop state for a preset, and the steady drive torque (0 without a shaft).
pub(crate) fn initial_state<K: Controller, const N: usize>(
    cfg: &LoopConfig,
    controller: &K,
    d0: f64,
) -> Result<([f64; N], f64)> {
    let mut s = [0.0; N];
    let zero = cfg.start == StartPreset::Zero;
    let r0 = cfg.reference.value(0.0);
    s[X] = 0.0;
    let co0 = cfg.valve.recycle_flow(0.0);
    let rest = match &cfg.plant {
        Plant::Paper => PlantRest {
            y: d0 + co0,
            drive_torque: 0.0,
        },
        Plant::Custom(u) => u.rest(cfg, d0, zero, &mut s)?,
        Plant::Coupled(p) => p.rest(cfg, d0, zero, &mut s)?,
    };
    let (y0, td0) = (rest.y, rest.drive_torque);
    let start = LoopStart {
        r: r0,
        y: y0,
        zero,
        limits: (cfg.valve.co_min, cfg.valve.co_max),
    };
    let k = controller.states();
    controller.initial_state(&start, &mut s[C0..C0 + k]);
    Ok((s, td0))
}
