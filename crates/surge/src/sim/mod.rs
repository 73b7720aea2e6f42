//! Closed-loop simulation of the anti-surge loop (hybrid: the valve's saturation switches are
//! located as events) and the metrics of a run.

mod closed_loop;
mod faults;
mod metrics;
mod stall_loop;

pub use closed_loop::FaultState;
pub use closed_loop::{
    paper_surge_line, scaled_characteristic, simulate_loop, simulate_loop_final, CoupledPlant,
    LoopConfig, LoopFinal, LoopResponse, LoopSample, LoopSegment, Measurement, Plant, Solver,
    StartPreset, SwitchEvent, LOOP_STATES,
};
pub use faults::{FaultCause, FaultConfig, FaultRecord, SensorFault, SensorFaultKind};
pub use metrics::{LoopMetrics, SurgeEvent, SurgeEventKind};
pub use stall_loop::{run_stall_loop, StallLoop, StallLoopResult, STALL_LOOP_STATES};
