//! Operating points, linearisation, the surge point, Bendixson's criterion and limit cycles.

mod bendixson;
mod equilibrium;
mod limit_cycle;
mod stability;
mod stability_map;
mod surge_point;

pub use bendixson::{bendixson_sign_changes, divergence_test, DivergenceTest};
pub use equilibrium::{equilibria, equilibrium, throttle_for, Equilibrium, PHI_RANGE};
pub use limit_cycle::{
    cycle_orbit, find_limit_cycle, LimitCycle, LimitCycleOptions, LimitCycleOutcome,
};
pub use stability::{
    jacobian, linearize, linearize_at_flow, paper_discriminant_eq10, paper_real_part_eq11,
    Classification, Complex, Linearization,
};
pub use stability_map::{stability_map, surge_point_vs_b, StabilityRow, SurgePointVsB};
pub use surge_point::{surge_point, trace_on_equilibrium_line, SurgePoint};
