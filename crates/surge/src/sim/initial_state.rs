//! The loop's state at t = 0: at rest (the plant's equilibrium with the valve at its minimum,
//! the controller's own start) or every state at zero.

use super::config::*;
use super::layout::*;
use super::plant::{Plant, PlantInputs};
use super::plants::{PLANT_STATES, PaperPlant, plant_start};
use super::shared_plant::PlantKind;
use super::system::plant_slots;
use crate::control::{Controller, LoopStart};
use crate::error::{Result, SurgeError};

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
    let at = PlantInputs::at_rest(cfg, d0);
    let kind = cfg.plant.kind();
    let slots = plant_slots(kind);
    let start = |p: &dyn Plant, st: &mut [f64]| {
        if zero {
            p.zero_start(&at, st)
        } else {
            p.rest(&at, st)
        }
    };
    let rest = match kind {
        PlantKind::Paper => start(&PaperPlant, &mut [])?,
        PlantKind::Coupled(p) => plant_start(slots, &mut s, |st| start(p, st))?,
        PlantKind::Other(u) => {
            let k = u.states();
            if k > PLANT_STATES - 2 {
                return Err(SurgeError::invalid(
                    "plant.states",
                    k as f64,
                    format!(
                        "a plant of your own may carry at most {} states",
                        PLANT_STATES - 2
                    ),
                ));
            }
            plant_start(slots, &mut s, |st| start(u, st))?
        }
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
