//! # surge
//!
//! The Moore–Greitzer (Greitzer B-parameter) compression-system model, its stability analysis
//! and its surge limit cycle, and anti-surge recycle-valve control loops (PD/PID, MRAS with
//! the MIT rule), after Hosseindokht, *Stability analysis for nonlinear compressor system and
//! active adaptive controller against surge with antisurge valve*.
//!
//! Data flows one way: [`model`] → [`ode`] (simulate) → [`analysis`] / [`control`] metrics.
//!
//! The closed loop ([`sim::simulate_loop`]) is assembled from parts a user may replace with their
//! own: a [`model::Characteristic`], a plant ([`sim::Plant`]: the crate's own are plants like any other), a flow transmitter
//! ([`control::Sensor`]), the valve's actuator ([`control::Actuator`]), a [`control::Controller`]
//! with as many states as it needs, the disturbance, speed and reference profiles
//! ([`control::TimeProfile`] in a [`control::Profile::Custom`] or a
//! [`control::Reference::Custom`]), and fault monitors that may act on the run (trips and
//! interlocks of one's own, [`sim::FaultMonitor`]); [`sim::StepObserver`]s watch it.
//!
//! ```
//! use surge::analysis::surge_point;
//! use surge::model::{Cubic, Greitzer};
//! let model = Greitzer::new(Cubic::default(), 0.8, 1.0).unwrap();
//! let sp = surge_point(&model).unwrap();
//! assert!((sp.phi - 0.43498).abs() < 1e-5); // the paper says "about 0.43"
//! ```
#![forbid(unsafe_code)]
#![warn(missing_docs)]
// `!(x > 0.0)` is deliberate: it is also true for NaN, which must be rejected.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
// Index loops over fixed-size state arrays read as the equations they implement.
#![allow(clippy::needless_range_loop)]

pub mod analysis;
pub mod control;
pub mod error;
pub mod machine;
pub mod map;
pub mod model;
pub mod network;
pub mod ode;
pub mod sim;
pub mod validation;

pub use error::{Result, SurgeError};
