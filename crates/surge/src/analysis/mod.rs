//! Operating points, linearisation, the surge point, Bendixson's criterion and limit cycles.

mod bendixson;
mod bifurcation;
mod equilibrium;
mod limit_cycle;
mod stability;
mod stability_map;
mod stall_branch;
mod stall_or_surge;
mod surge_point;

pub use bendixson::{bendixson_sign_changes, divergence_test, DivergenceTest};
pub use bifurcation::{
    continue_cycles, hopf_point, periodic_orbit, BranchPoint, ContinuationOptions, HopfPoint,
};
pub use equilibrium::{equilibria, equilibrium, throttle_for, Equilibrium, PHI_RANGE};
pub use limit_cycle::{
    cycle_orbit, find_limit_cycle, LimitCycle, LimitCycleOptions, LimitCycleOutcome,
};
pub use stability::{
    jacobian, linearize, linearize_at_flow, paper_discriminant_eq10, paper_real_part_eq11,
    Classification, Complex, Linearization,
};
pub use stability_map::{stability_map, surge_point_vs_b, StabilityRow, SurgePointVsB};
pub use stall_branch::{
    eigenvalues3, stall_equilibrium, stall_hopf_point, stall_multiplier, unstalled_equilibrium,
    Mg3Equilibrium,
};
pub use stall_or_surge::{classify_end_state, critical_b, EndState, Mg3Outcome};
pub use surge_point::{surge_point, trace_on_equilibrium_line, SurgePoint};
