//! The paper's loop (§IV): the compressor left out, the measured flow the upstream flow plus
//! the recycle flow, `y = d + co`. No states of its own.

use crate::error::Result;
use crate::model::{Characteristic, Cubic};
use crate::sim::{Measured, Plant, PlantInputs, PlantOutputs, PlantRest};

/// The paper's plant: `y = d + co` (no states; the loop runs it on its lean path).
///
/// ```
/// use surge::sim::{LoopConfig, PaperPlant, Plant, PlantInputs};
/// let cfg = LoopConfig::paper(0.35);
/// let at = PlantInputs::new(&cfg, 1.0, (0.3, 0.1), 0.1);
/// let out = PaperPlant.evaluate(&at, &[], &mut []);
/// assert_eq!((out.measured.y, out.measured.rate, out.measured.per_recycle), (0.4, 0.1, 1.0));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct PaperPlant;

impl Plant for PaperPlant {
    fn evaluate(&self, at: &PlantInputs<'_>, _state: &[f64], _rates: &mut [f64]) -> PlantOutputs {
        let co = at.recycle(0.0);
        let y = at.d() + co;
        PlantOutputs {
            co,
            phi: y,
            psi: 0.0,
            speed: 1.0,
            measured: Measured {
                y,
                rate: at.d_rate(),
                per_recycle: 1.0,
            },
            valve_open: false,
        }
    }

    fn states(&self) -> usize {
        0
    }

    /// The flow at rest, `d0 + co` with the valve at its minimum.
    fn rest(&self, at: &PlantInputs<'_>, _state: &mut [f64]) -> Result<PlantRest> {
        Ok(PlantRest {
            y: at.d() + at.valve().recycle_flow(0.0),
            drive_torque: 0.0,
        })
    }

    /// The same flow as at rest: the paper's loop has no plant state to start at zero.
    fn zero_start(&self, at: &PlantInputs<'_>, state: &mut [f64]) -> Result<PlantRest> {
        self.rest(at, state)
    }

    fn measures_recycle(&self) -> bool {
        true
    }

    /// The paper's cubic's.
    fn flow_range(&self) -> (f64, f64) {
        Cubic::default().flow_range()
    }

    fn constant_speed(&self) -> bool {
        true
    }
}
