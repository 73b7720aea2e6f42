//! The command line (clap): the commands and their arguments, one file per group of commands.

mod loop_args;
mod machine;
mod model;
mod parse;
mod scenario;

pub use loop_args::*;
pub use machine::*;
pub use model::*;
pub use parse::*;
pub use scenario::*;

use clap::{Parser, Subcommand};

/// Flags renamed to their scenario key paths: `(command, old, new)`. The old names still work;
/// each use prints one deprecation line.
const RENAMED: &[(&str, &str, &str)] = &[
    ("loop", "--disturbance", "--disturbance-target"),
    ("loop", "--tau-d", "--disturbance-tau"),
    ("loop", "--r", "--reference-r"),
    ("loop", "--tau-v", "--valve-tau"),
    ("loop", "--start", "--run-start"),
    ("loop", "--t-end", "--run-t-end"),
    ("loop", "--sample-time", "--run-sample-time"),
    ("loop", "--plant", "--plant-kind"),
    ("loop", "--measure", "--plant-measure"),
    ("loop", "--solver", "--solver-method"),
    ("loop", "--h", "--solver-h"),
    ("loop", "--rtol", "--solver-rtol"),
    ("loop", "--atol", "--solver-atol"),
    ("loop", "--speed-to", "--speed-target"),
    ("loop", "--speed-start", "--speed-t-start"),
    ("control", "--controller", "--controller-kind"),
    ("control", "--gamma", "--controller-gamma"),
    ("control", "--kp", "--controller-kp"),
    ("control", "--ki", "--controller-ki"),
    ("control", "--kd", "--controller-kd"),
    ("control", "--anti-windup", "--controller-anti-windup"),
    ("control", "--filter", "--controller-filter"),
    ("control", "--dt", "--output-dt"),
    ("model", "--b", "--model-b"),
    ("model", "--psi-c0", "--model-psi-c0"),
    ("model", "--H", "--model-h"),
    ("model", "--W", "--model-w"),
    ("model", "--speed", "--speed-start"),
    ("equilibrium", "--phi", "--equilibrium"),
];

/// One line per deprecated flag name used in `args` (the whole command line, program first).
///
/// ```
/// let args: Vec<String> = ["surge", "control", "--tau-v", "3", "--valve-tau", "2"].map(String::from).into();
/// let d = surge_cli::cli::deprecations(&args);
/// assert_eq!(d, vec!["--tau-v is deprecated: use --valve-tau (the scenario key valve.tau)".to_string()]);
/// ```
pub fn deprecations(args: &[String]) -> Vec<String> {
    let Some(cmd) = args.get(1).map(String::as_str) else {
        return vec![];
    };
    let groups: &[&str] = match cmd {
        "control" => &["loop", "control"],
        "gamma-sweep" => &["loop"],
        "analyze" | "simulate" | "limit-cycle" => &["model"],
        "equilibrium" => &["model", "equilibrium"],
        _ => &[],
    };
    let mut out: Vec<String> = Vec::new();
    for a in &args[2..] {
        if a == "--" {
            break;
        }
        let name = a.split('=').next().unwrap_or(a);
        if let Some((_, old, new)) = RENAMED
            .iter()
            .find(|(g, old, _)| groups.contains(g) && *old == name)
        {
            let key = new
                .trim_start_matches("--")
                .replacen('-', ".", 1)
                .replace('-', "_");
            let key = key
                .replace("model.b", "model.B")
                .replace("model.h", "model.H")
                .replace("model.w", "model.W");
            let line = if *old == "--phi" {
                format!("{old} is deprecated: use {new}")
            } else {
                format!("{old} is deprecated: use {new} (the scenario key {key})")
            };
            if !out.contains(&line) {
                out.push(line);
            }
        }
    }
    out
}

/// surge — Moore–Greitzer compressor surge analysis and anti-surge control.
///
/// Find where a compression system surges (equilibria, eigenvalues, the surge point),
/// see the surge limit cycle, and design, tune and compare anti-surge controllers
/// (PD/PID, Ziegler–Nichols, adaptive MRAS). Every command prints a short table;
/// `--json` prints the same numbers for scripts.
#[derive(Debug, Parser)]
#[command(name = "surge", version, propagate_version = true)]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Stability map: surge point, discriminant, Bendixson sign changes over a range of flows.
    Analyze(AnalyzeArgs),
    /// One operating point: equilibrium, Jacobian eigenvalues and classification.
    Equilibrium(EquilibriumArgs),
    /// Integrate the compressor model from an initial state.
    Simulate(SimulateArgs),
    /// Find the surge limit cycle (or convergence to the equilibrium).
    LimitCycle(LimitCycleArgs),
    /// Run the anti-surge control loop with a PD, PID or adaptive (MRAS) controller.
    Control(ControlArgs),
    /// Ziegler–Nichols reaction-curve tuning from a transfer function, a CSV step response, or L and T.
    Tune(TuneArgs),
    /// Averaging analysis of the MIT-rule adaptation (paper eqs. 32–36).
    Averaging(AveragingArgs),
    /// Run the MRAS loop for several adaptation gains and compare.
    GammaSweep(GammaSweepArgs),
    /// Recompute every figure and claim of the paper into an HTML report.
    Reproduce(ReproduceArgs),
    /// Run one scenario file (TOML): model, plant, disturbance, controller, outputs.
    Run(RunArgs),
    /// Run a base scenario over a grid or a Monte-Carlo sample of its parameters, in parallel.
    Sweep(SweepArgs),
    /// Time the benchmark workloads W1–W8 (see BENCHMARKS.md).
    Bench(BenchArgs),
    /// A machine's geometry and gas → Greitzer's B, the Helmholtz frequency, the unit scales.
    Machine(MachineCmdArgs),
    /// Read a compressor map (CSV or GasTurb .map): speed lines, surge line, cubic fits; with a
    /// machine and --flow, the operating point's margins and its surge cycle in seconds and kg/s.
    Map(MapArgs),
    /// Print the JSON Schema of scenario files (or sweep files), or the key reference as Markdown.
    Schema(SchemaArgs),
    /// Hopf points and the branch of surge cycles along the throttle (continuation), with
    /// Floquet multipliers; for mg3 also the stall equilibria and the cycles' stall multipliers.
    Bifurcation(BifurcationArgs),
    /// Cases from the literature, recomputed, each with its tolerance, verdict and the kind of
    /// its reference (published, analytic, self-check).
    Validate(ValidateArgs),
    /// The scenario's loop linearised at its operating point: A, B, C, D with named states,
    /// inputs and outputs, poles, gains, a transfer function for `surge tune`, a Bode plot.
    Linearize(LinearizeArgs),
    /// Engineering studies on a scenario: `surge study trip FILE` (emergency shutdown).
    #[command(subcommand)]
    Study(StudyCommand),
    /// Write the man page (roff) or a shell completion script to stdout.
    Manual(ManualArgs),
}
