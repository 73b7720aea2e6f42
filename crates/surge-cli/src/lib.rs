//! The `surge` command line as a library: the commands, plots and the report over the scenario
//! layer (`surge-scenario`) (the binary `surge` is a thin `main` over it; fuzz targets and tests call it directly).

// `!(x > 0.0)` is deliberate: it is also true for NaN, which must be rejected.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![forbid(unsafe_code)]
// The clap definitions' doc comments are the --help text, where `[m]`, `[Pa]` are units, not links.
#![allow(rustdoc::broken_intra_doc_links)]

pub mod bundled_map;
pub mod cli;
pub mod commands;
pub mod fuzzing;
pub mod map_study;
pub mod output;
pub mod plot;
pub mod report;
pub use surge_scenario as scenario;
pub use surge_scenario::files;
pub mod units;
