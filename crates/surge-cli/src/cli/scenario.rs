//! The commands around scenario files: `run`, `sweep`, `bench`, `reproduce`, `schema`, `manual`.

use super::*;
use clap::{Args, Subcommand};
use std::path::PathBuf;

/// `surge schema`.
#[derive(Debug, Args)]
pub struct SchemaArgs {
    /// The schema of sweep files instead of scenario files.
    #[arg(long)]
    pub sweep: bool,
    /// The key reference of both, as Markdown (what docs/scenarios.md holds).
    #[arg(long, conflicts_with = "sweep")]
    pub markdown: bool,
}

/// `surge manual`.
#[derive(Debug, Args)]
pub struct ManualArgs {
    /// A completion script for this shell instead of the man page.
    #[arg(long, value_enum)]
    pub completions: Option<clap_complete::Shell>,
}

/// `surge bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Print one JSON object keyed by workload.
    #[arg(long)]
    pub json: bool,
    /// Comma-separated workloads (W1,W2,W2b,W3,W4,W5,W6,W7,W8); default all.
    #[arg(long)]
    pub only: Option<String>,
    /// Timed repeats per workload (after one warm-up).
    #[arg(long, default_value = "20")]
    pub repeat: usize,
}

/// `surge run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scenario file (`-`: read it from stdin).
    pub file: PathBuf,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
    /// Write the trajectory here (overrides output.csv).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Directory for the scenario's own output files (default: the current directory).
    #[arg(long, value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
    /// Plot the run here (.svg or .png; overrides output.plot).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Write every N-th trajectory row (overrides output.every).
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub every: Option<u64>,
    /// Allow very large outputs.
    #[arg(long)]
    pub force: bool,
    /// Set a scenario key: `--set valve.open_time="1.8 s"` (a dotted key path and a TOML value,
    /// or a bare string; repeatable; applied over the file's keys).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// `surge sweep`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct SweepArgs {
    /// `merge`: join shards' CSV files.
    #[command(subcommand)]
    pub command: Option<SweepCommand>,
    /// The sweep file.
    pub file: Option<PathBuf>,
    /// Print all rows as JSON.
    #[arg(long)]
    pub json: bool,
    /// Write one CSV row per case here (overrides output.csv).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Directory for the sweep's own output files.
    #[arg(long, value_name = "DIR")]
    pub out_dir: Option<PathBuf>,
    /// Worker threads (0: one per core; at most eight per core).
    #[arg(long, default_value = "0", value_parser = threads)]
    pub threads: usize,
    /// Run only shard K of N (1-based; a contiguous block of cases, the same on every machine),
    /// e.g. `--shard 3/8`; join the shards' CSV files with `surge sweep merge`.
    #[arg(long, value_name = "K/N", value_parser = shard)]
    pub shard: Option<(usize, usize)>,
    /// Allow more than 1e7 cases.
    #[arg(long)]
    pub force: bool,
    /// Set a key of the base scenario: `--set valve.tau=0.5` (a dotted key path and a TOML
    /// value, or a bare string; repeatable; applied before the sweep's own parameters).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// `surge sweep` subcommands.
#[derive(Debug, Subcommand)]
pub enum SweepCommand {
    /// Merge shards' CSV files into the file one run writes: `surge sweep merge OUT.csv PARTS...`.
    Merge(MergeArgs),
}

/// `surge sweep merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The merged CSV file.
    pub out: PathBuf,
    /// The shards' CSV files (any order).
    #[arg(required = true)]
    pub parts: Vec<PathBuf>,
    /// Check that the shards hold exactly this many cases (a missing last shard is caught).
    #[arg(long)]
    pub cases: Option<usize>,
}

/// `surge reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Output directory (replaced atomically).
    #[arg(long, default_value = "report")]
    pub out: PathBuf,
    /// Print the claims as JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}
