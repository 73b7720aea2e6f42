//! The command line (clap).

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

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

/// Parse a finite number (rejects `nan`, `inf`, empty strings).
pub fn finite(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a number"))?;
    if !v.is_finite() {
        return Err(format!("'{s}' is not a finite number"));
    }
    Ok(v)
}

/// `SPEED=VALUE`, both positive finite numbers.
fn speed_value(v: &str) -> std::result::Result<(f64, f64), String> {
    let (a, b) = v
        .split_once('=')
        .ok_or_else(|| format!("{v:?}: expected SPEED=PRESSURE, e.g. 0.9=1.35"))?;
    let n = positive(a.trim()).map_err(|e| format!("speed in {v:?}: {e}"))?;
    let p = positive(b.trim()).map_err(|e| format!("pressure in {v:?}: {e}"))?;
    Ok((n, p))
}

/// Parse a finite, strictly positive number.
pub fn positive(s: &str) -> Result<f64, String> {
    let v = finite(s)?;
    if v <= 0.0 {
        return Err(format!("{v} must be positive"));
    }
    Ok(v)
}

/// Parse a finite, non-negative number.
pub fn non_negative(s: &str) -> Result<f64, String> {
    let v = finite(s)?;
    if v < 0.0 {
        return Err(format!("{v} must not be negative"));
    }
    Ok(v)
}

/// Parse a comma-separated list of finite numbers; an empty entry (`1,,2`, a trailing comma)
/// is an error, not dropped.
pub fn finite_list(s: &str) -> Result<Vec<f64>, String> {
    if s.trim().is_empty() {
        return Err("the list is empty".into());
    }
    s.split(',')
        .map(str::trim)
        .enumerate()
        .map(|(i, p)| {
            if p.is_empty() {
                Err(format!("entry {} of '{s}' is empty", i + 1))
            } else {
                finite(p)
            }
        })
        .collect()
}

/// The most worker threads a command takes: eight per core (more only queue, and each costs a
/// stack).
pub fn max_threads() -> usize {
    8 * std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Parse `--threads`: 0 (one per core) up to [`max_threads`].
fn threads(s: &str) -> Result<usize, String> {
    let n: usize = s
        .trim()
        .parse()
        .map_err(|_| format!("'{s}' is not a whole number of threads"))?;
    let cap = max_threads();
    if n > cap {
        return Err(format!(
            "{n} threads is more than {cap} (eight per core on this machine)"
        ));
    }
    Ok(n)
}

/// A search range `LO,HI` with `0 < LO < HI`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchRange(pub f64, pub f64);

/// Parse `LO,HI` (positive, increasing).
pub fn search_range(s: &str) -> Result<SearchRange, String> {
    let v = finite_list(s)?;
    match v[..] {
        [lo, hi] if lo > 0.0 && hi > lo => Ok(SearchRange(lo, hi)),
        _ => Err(format!("`{s}`: give LO,HI with 0 < LO < HI")),
    }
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

/// A machine's geometry, speed and gas (all in SI units).
#[derive(Debug, Args, Clone, Default)]
pub struct MachineArgs {
    /// Rotor tip speed U at design speed [m/s] (or give --rpm and --tip-diameter).
    #[arg(long, value_parser = positive, conflicts_with_all = ["rpm", "tip_diameter"])]
    pub tip_speed: Option<f64>,
    /// Design shaft speed [rpm] (with --tip-diameter).
    #[arg(long, value_parser = positive, requires = "tip_diameter")]
    pub rpm: Option<f64>,
    /// Impeller/rotor tip diameter [m] (with --rpm).
    #[arg(long, value_parser = positive, requires = "rpm")]
    pub tip_diameter: Option<f64>,
    /// Speed of sound a [m/s] (default: sqrt(gamma R T1) of the gas).
    #[arg(long, value_parser = positive)]
    pub sound_speed: Option<f64>,
    /// Plenum (discharge volume) V_p [m³].
    #[arg(long, value_parser = positive)]
    pub plenum_volume: Option<f64>,
    /// Duct (compressor) flow area A_c [m²].
    #[arg(long, value_parser = positive)]
    pub duct_area: Option<f64>,
    /// Duct length L_c [m].
    #[arg(long, value_parser = positive)]
    pub duct_length: Option<f64>,
    /// Inlet pressure p1 [Pa] (default 101325).
    #[arg(long, value_parser = positive)]
    pub p1: Option<f64>,
    /// Inlet temperature T1 [K] (default 288.15).
    #[arg(long, value_parser = positive)]
    pub t1: Option<f64>,
    /// Gas: air, nitrogen, methane, co2, hydrogen (default air).
    #[arg(long)]
    pub gas: Option<String>,
}

/// `surge machine`.
#[derive(Debug, Args)]
pub struct MachineCmdArgs {
    /// The machine.
    #[command(flatten)]
    pub machine: MachineArgs,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `surge map`.
#[derive(Debug, Args)]
pub struct MapArgs {
    /// The map: `.map` (GasTurb/GSP format) or long-form CSV.
    pub file: PathBuf,
    /// Only this speed line (fraction of design), and the operating point's speed (default 1).
    #[arg(long, value_parser = positive)]
    pub speed: Option<f64>,
    /// Also fit the Moore–Greitzer cubic (psi_c0, H, W) to each speed line and report residuals.
    #[arg(long)]
    pub fit: bool,
    /// Shut-off pressure (map units: pressure ratio or head) at design speed for the extension
    /// left of the surge point, scaled by N² on the other lines (default: each line's cubic fit,
    /// clamped into 0.3–0.95 of the surge point's rise).
    #[arg(long, value_parser = positive)]
    pub shut_off: Option<f64>,
    /// Shut-off of one speed line, SPEED=PRESSURE in map units (e.g. 0.9=1.35); repeat per line.
    #[arg(long = "shut-off-line", value_name = "N=P", value_parser = speed_value)]
    pub shut_off_line: Vec<(f64, f64)>,
    /// Shape the extension so that the model's onset of instability lies on the map's surge
    /// line (needs a machine for B); default: the extension continues the data's slope.
    #[arg(long)]
    pub onset_on_surge_line: bool,
    /// Operating-point flow (map units) on the speed line: its surge margins; with a machine,
    /// also its stability and surge cycle. It must lie within the speed line's flows (left of
    /// its surge point the extension is used, and said so) unless --extrapolate.
    #[arg(long, value_parser = positive)]
    pub flow: Option<f64>,
    /// Allow --flow beyond the speed line's largest flow (linear extrapolation, flagged).
    #[arg(long)]
    pub extrapolate: bool,
    /// The machine (gives B, the time scale and Greitzer units).
    #[command(flatten)]
    pub machine: MachineArgs,
    /// Draw the map (speed lines, surge line, extension dashed, operating point, cycle): .svg or .png.
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Write a self-contained HTML page for this map and machine into DIR.
    #[arg(long, value_name = "DIR")]
    pub report: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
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

/// Parse `K/N` with `1 <= K <= N`.
pub fn shard(s: &str) -> Result<(usize, usize), String> {
    let (k, n) = s
        .split_once('/')
        .ok_or_else(|| format!("'{s}' is not K/N (e.g. 3/8)"))?;
    let k: usize = k
        .trim()
        .parse()
        .map_err(|_| format!("'{k}' is not a shard number"))?;
    let n: usize = n
        .trim()
        .parse()
        .map_err(|_| format!("'{n}' is not a shard count"))?;
    if n == 0 || k == 0 || k > n {
        return Err(format!("shard {k}/{n}: need 1 <= K <= N"));
    }
    Ok((k, n))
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

/// Model options shared by the compressor commands.
#[derive(Debug, Args, Clone)]
pub struct ModelArgs {
    /// model.B: Greitzer's B parameter [default 0.8; 0.5 with --model mg3].
    #[arg(long = "model-b", alias = "b", value_parser = positive, value_name = "B")]
    pub b: Option<f64>,
    /// model.psi_c0: characteristic shut-off head psi_c0, psi = Δp/(½ rho U²) [default 0.352;
    /// 0.6012 with --model mg3].
    #[arg(long = "model-psi-c0", alias = "psi-c0", value_parser = finite, value_name = "PSI_C0")]
    pub psi_c0: Option<f64>,
    /// model.H: characteristic semi-height H [default 0.18; 0.36 with --model mg3].
    #[arg(long = "model-h", alias = "H", value_parser = positive, value_name = "H")]
    pub h: Option<f64>,
    /// model.W: characteristic semi-width W [default 0.25].
    #[arg(long = "model-w", alias = "W", value_parser = positive, value_name = "W")]
    pub w: Option<f64>,
    /// speed.start: normalised rotor speed N: psi_c(phi; N) = N² psi_c(phi/N) with B = B_0 (fan laws, speed counted once).
    #[arg(long = "speed-start", alias = "speed", default_value = "1", value_parser = positive, value_name = "N")]
    pub speed: f64,
}

impl ModelArgs {
    /// `B` (the paper's 0.8 unless given).
    pub fn b(&self) -> f64 {
        self.b.unwrap_or(0.8)
    }
    /// `psi_c0` (the paper's 0.352 unless given).
    pub fn psi_c0(&self) -> f64 {
        self.psi_c0.unwrap_or(0.352)
    }
    /// `H` (the paper's 0.18 unless given).
    pub fn h(&self) -> f64 {
        self.h.unwrap_or(0.18)
    }
    /// `W` (0.25 unless given).
    pub fn w(&self) -> f64 {
        self.w.unwrap_or(0.25)
    }
    /// The 3-state model's documented set where nothing is given: `B = 0.5` and the stall
    /// literature's cubic in the paper's convention (`psi_c0 = 0.6012`, `H = 0.36`, `W = 0.25`).
    pub fn or_mg3_defaults(&self) -> ModelArgs {
        ModelArgs {
            b: Some(self.b.unwrap_or(0.5)),
            psi_c0: Some(self.psi_c0.unwrap_or(2.0 * 1.67 * 0.18)),
            h: Some(self.h.unwrap_or(0.36)),
            w: Some(self.w()),
            speed: self.speed,
        }
    }
}

/// Throttle: a setting or the equilibrium flow it should produce.
#[derive(Debug, Args, Clone)]
#[group(required = true, multiple = false)]
pub struct ThrottleArgs {
    /// Throttle setting g (> 0).
    #[arg(long, value_parser = positive)]
    pub g: Option<f64>,
    /// Choose g so that the equilibrium flow is PHI.
    #[arg(long, value_name = "PHI", value_parser = positive)]
    pub equilibrium: Option<f64>,
}

/// `surge analyze`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct AnalyzeArgs {
    /// Model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Smallest flow of the map [default: 1/80 of the characteristic's range, 0.01 for the paper].
    #[arg(long, value_parser = positive)]
    pub from: Option<f64>,
    /// Largest flow of the map [default: 79/80 of the characteristic's range, 0.79 for the paper].
    #[arg(long, value_parser = positive)]
    pub to: Option<f64>,
    /// Number of flows in the map.
    #[arg(long, default_value = "79")]
    pub points: usize,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Write the map as CSV.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
}

/// `surge equilibrium`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct EquilibriumArgs {
    /// Equilibrium flow PHI (the throttle is chosen to put it there).
    #[arg(long = "equilibrium", alias = "phi", value_name = "PHI", value_parser = finite, conflicts_with = "g", required_unless_present = "g")]
    pub phi: Option<f64>,
    /// Throttle setting g.
    #[arg(long, value_parser = finite)]
    pub g: Option<f64>,
    /// Model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `surge simulate`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct SimulateArgs {
    /// Throttle.
    #[command(flatten)]
    pub throttle: ThrottleArgs,
    /// Initial flow.
    #[arg(long, value_parser = finite)]
    pub phi0: f64,
    /// Initial pressure rise.
    #[arg(long, value_parser = finite)]
    pub psi0: f64,
    /// End time.
    #[arg(long, default_value = "100", value_parser = positive)]
    pub t_end: f64,
    /// Relative tolerance.
    #[arg(long, default_value = "1e-9", value_parser = positive)]
    pub rtol: f64,
    /// Absolute tolerance.
    #[arg(long, default_value = "1e-11", value_parser = positive)]
    pub atol: f64,
    /// Output spacing of the CSV trajectory.
    #[arg(long, default_value = "0.05", value_parser = positive)]
    pub dt: f64,
    /// Model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Write the trajectory t,phi,psi (and J for mg3) as CSV.
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Allow very large outputs.
    #[arg(long)]
    pub force: bool,
    /// The 3-state model's options (`--model mg3`).
    #[command(flatten)]
    pub stall: StallArgs,
}

/// Which compressor model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum ModelKind {
    /// Two states (phi, psi): Greitzer's model, the paper's.
    #[default]
    Mg2,
    /// Three states (phi, psi, J): Moore–Greitzer with the first rotating-stall mode.
    Mg3,
}

/// The 3-state model's options. With `--model mg3`, `--model-b` is the Moore–Greitzer B of
/// `psi' = (phi − Phi_T)/(4 B² l_c)`.
#[derive(Debug, Args, Clone)]
pub struct StallArgs {
    /// Model: mg2 (the paper's two states) or mg3 (with rotating stall).
    #[arg(long, value_enum, default_value = "mg2")]
    pub model: ModelKind,
    /// mg3: initial stall amplitude J0 (>= 0) [default 0.1].
    #[arg(long, value_parser = non_negative)]
    pub j0: Option<f64>,
    /// mg3: duct length l_c [default 8].
    #[arg(long, value_parser = positive)]
    pub lc: Option<f64>,
    /// mg3: inlet-duct parameter m [default 1.75].
    #[arg(long = "mg-m", value_parser = positive)]
    pub mg_m: Option<f64>,
    /// mg3: rotor-lag parameter a [default 1/3.5].
    #[arg(long = "mg-a", value_parser = positive)]
    pub mg_a: Option<f64>,
    /// mg3: a close-coupled valve of gain gamma_v (pressure drop phi|phi|/gamma_v²).
    #[arg(long, value_parser = positive)]
    pub ccv: Option<f64>,
}

/// `surge bifurcation`.
#[derive(Debug, Args)]
pub struct BifurcationArgs {
    /// mg2: the paper's model (B-form B); mg3: the rotating-stall set (Moore–Greitzer B).
    #[arg(long, value_enum, default_value = "mg2")]
    pub model: ModelKind,
    /// Greitzer's B, the physical B of either model [default 0.8 for mg2, 2 for mg3].
    #[arg(long = "model-b", alias = "b", value_parser = positive)]
    pub b: Option<f64>,
    /// The cubic's shut-off psi_c0 in the paper's units, psi = Δp/(½ rho U²) [default 0.352 for
    /// mg2; 0.6012 for mg3 (1.67 H of the stall literature's H = 0.18, doubled into these units)].
    #[arg(long = "model-psi-c0", value_parser = finite)]
    pub psi_c0: Option<f64>,
    /// The cubic's semi-height H in the paper's units [default 0.18 for mg2, 0.36 for mg3].
    #[arg(long = "model-h", value_parser = positive)]
    pub h: Option<f64>,
    /// The cubic's semi-width W [default 0.25].
    #[arg(long = "model-w", value_parser = positive)]
    pub w: Option<f64>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Draw amplitude vs throttle (.svg or .png).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
}

/// `surge study …`.
#[derive(Debug, Subcommand)]
pub enum StudyCommand {
    /// After the drive trips, does the compressor surge? The slowest valve opening stroke, the
    /// smallest valve capacity and the smallest inertia that keep it out (bisection, brackets
    /// shown with the runs at both ends), the minimum surge margin and when, the path on the map.
    Trip(TripArgs),
}

/// The trip study's criterion for unsafe.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum TripCriterionArg {
    /// A surge event, a flow reversal or an SLL excursion.
    SurgeOrExcursion,
    /// A surge event or a flow reversal.
    SurgeOnly,
}

/// `surge linearize`.
#[derive(Debug, Args)]
pub struct LinearizeArgs {
    /// The scenario (TOML); its rest start is the operating point (`disturbance.start`,
    /// `reference.r`).
    pub file: PathBuf,
    /// Close the loop with the scenario's controller (the reference `r` is then the first
    /// input); default: the open loop, the valve command `u` the first input.
    #[arg(long)]
    pub closed: bool,
    /// `si` (s, kg/s, Pa, rpm, N m; needs `[machine]`) or `model`; default: SI with a machine.
    #[arg(long, value_enum)]
    pub units: Option<UnitsArg>,
    /// The transfer function printed (and plotted), `INPUT:OUTPUT` by name, e.g. `u:phi`
    /// (default: the first input to the first output, `u:y` or `r:y`).
    #[arg(long, value_name = "IN:OUT")]
    pub tf: Option<String>,
    /// A Bode magnitude plot of that transfer function (`.svg` or `.png`).
    #[arg(long, value_name = "FILE")]
    pub bode: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Units of a linear model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum UnitsArg {
    /// SI: s, kg/s, Pa, rpm, N m.
    Si,
    /// The model's units.
    Model,
}

impl From<UnitsArg> for surge_scenario::linear::Units {
    fn from(u: UnitsArg) -> Self {
        match u {
            UnitsArg::Si => Self::Si,
            UnitsArg::Model => Self::Model,
        }
    }
}

/// `surge study trip`.
#[derive(Debug, Args)]
pub struct TripArgs {
    /// The scenario (TOML) with `[shaft]` (`trip_time`) and a valve `capacity`.
    pub file: PathBuf,
    /// Set a scenario key: `--set valve.open_time="1.8 s"` (a dotted key path and a TOML value,
    /// or a bare string; repeatable; applied over the file's keys).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,

    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Plot the operating point's path on the map with the SLL and SCL (`.svg` or `.png`).
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Opening-time range searched `LO,HI`, in model time (default: a tenth to ten times the
    /// scenario's; with `[machine]` the bracket is also given in seconds).
    #[arg(long, value_parser = search_range)]
    pub open_time: Option<SearchRange>,
    /// Capacity range `LO,HI` (default: a tenth to three times the scenario's).
    #[arg(long, value_parser = search_range)]
    pub capacity: Option<SearchRange>,
    /// Inertia range `LO,HI`, non-dimensional (default: a tenth to ten times the scenario's; with
    /// `[machine]` and `shaft.tip_radius` the bracket is also given in kg m²).
    #[arg(long, value_parser = search_range)]
    pub inertia: Option<SearchRange>,
    /// On a network: the recycle line volume's range `LO,HI` as `V/V_p` (default: a tenth to ten
    /// times the scenario's).
    #[arg(long, value_parser = search_range)]
    pub recycle_volume: Option<SearchRange>,
    /// On a network: the check valve's closing-time range `LO,HI` in model time (default: a
    /// hundredth to ten times the scenario's).
    #[arg(long, value_parser = search_range)]
    pub check_valve_closing_time: Option<SearchRange>,
    /// Bisection steps per parameter (1–30).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=30))]
    pub iterations: u32,
    /// What is unsafe: `surge-or-excursion` (a surge event, a flow reversal or an SLL excursion
    /// at the current speed; the conservative default) or `surge-only`.
    #[arg(long, value_enum, default_value = "surge-or-excursion")]
    pub criterion: TripCriterionArg,
}

/// `surge validate`.
#[derive(Debug, Args)]
pub struct ValidateArgs {
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `surge limit-cycle`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct LimitCycleArgs {
    /// Throttle.
    #[command(flatten)]
    pub throttle: ThrottleArgs,
    /// Initial flow (default: the equilibrium flow + 0.01).
    #[arg(long, value_parser = finite)]
    pub phi0: Option<f64>,
    /// Initial pressure rise (default: the equilibrium pressure).
    #[arg(long, value_parser = finite)]
    pub psi0: Option<f64>,
    /// Give up after this time.
    #[arg(long, default_value = "5000", value_parser = positive)]
    pub t_max: f64,
    /// Model.
    #[command(flatten)]
    pub model: ModelArgs,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Controller kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ControllerKind {
    /// Fixed PD (Kp = 10, Kd = 0.7).
    Pd,
    /// Fixed PID (Kp = 10, Ki = 24, Kd = 1).
    Pid,
    /// Adaptive PD, MRAS with the MIT rule.
    Mras,
    /// No control: the valve held at its minimum (u = 0).
    None,
    /// Industrial anti-surge PI on DEV (coupled plant, --run-sample-time > 0; Kp 2, Ki 0.2).
    #[value(name = "antisurge_pi", alias = "antisurge-pi")]
    AntisurgePi,
}

/// Anti-windup choices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum AntiWindupKind {
    /// None (the paper).
    None,
    /// Conditional integration.
    Clamp,
    /// Back-calculation tracking the clamped command (clamp(u) − u).
    Backcalc,
    /// Back-calculation tracking the valve's output (co − x): the saturation after the valve lag.
    BackcalcValve,
}

/// Start presets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum StartKind {
    /// At rest at the design point (docs/model.md §4).
    Rest,
    /// Every state zero.
    Zero,
}

/// Plants.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PlantKind {
    /// The paper's loop, y = d + co.
    Paper,
    /// The compressor in the loop (docs/model.md §7).
    Coupled,
}

/// Measured flow of the coupled plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum MeasureKind {
    /// Plenum outflow phi_T + co.
    Outflow,
    /// Duct flow phi.
    Duct,
}

/// Solvers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SolverKind {
    /// Adaptive Dormand–Prince with located valve switches.
    Dopri5,
    /// Fixed-step RK4.
    Rk4,
    /// Adaptive Rosenbrock (RODAS4) for stiff cases.
    Rodas4,
    /// DOPRI5, switching to RODAS4 while the run is stiff.
    Auto,
}

/// The loop options shared by `control` and `gamma-sweep`. Each flag is the scenario file's key
/// path (`--valve-tau` is `valve.tau`) with the same default; the old short names still work and
/// print a deprecation line.
#[derive(Debug, Args, Clone)]
pub struct LoopArgs {
    /// disturbance.target: final value D of the upstream flow (a first-order lag from its start).
    #[arg(long = "disturbance-target", alias = "disturbance", value_parser = finite, value_name = "D")]
    pub disturbance: f64,
    /// disturbance.tau: time constant of the lag [default 1].
    #[arg(long = "disturbance-tau", alias = "tau-d", value_parser = positive, value_name = "TAU")]
    pub tau_d: Option<f64>,
    /// disturbance.start: the upstream flow at t = 0 [default: r at rest, 0 for the zero start].
    #[arg(long = "disturbance-start", value_parser = finite, value_name = "D0")]
    pub d0: Option<f64>,
    /// reference.r: reference flow [default 0.55].
    #[arg(long = "reference-r", alias = "r", value_parser = finite, value_name = "R")]
    pub r: Option<f64>,
    /// valve.tau: valve time constant [default 2].
    #[arg(long = "valve-tau", alias = "tau-v", value_parser = positive, value_name = "TAU")]
    pub tau_v: Option<f64>,
    /// run.start: start preset [default rest].
    #[arg(long = "run-start", alias = "start", value_enum)]
    pub start: Option<StartKind>,
    /// run.t_end: end time [default 30].
    #[arg(long = "run-t-end", alias = "t-end", value_parser = positive, value_name = "T")]
    pub t_end: Option<f64>,
    /// run.sample_time: controller scan time with a zero-order hold on u (0: continuous) [default 0].
    #[arg(long = "run-sample-time", alias = "sample-time", value_parser = non_negative, value_name = "TS")]
    pub sample_time: Option<f64>,
    /// plant.kind [default paper].
    #[arg(long = "plant-kind", alias = "plant", value_enum)]
    pub plant: Option<PlantKind>,
    /// plant.measure: what the coupled plant's sensor measures [default outflow].
    #[arg(long = "plant-measure", alias = "measure", value_enum)]
    pub measure: Option<MeasureKind>,
    /// model.B (coupled plant) [default 0.8].
    #[arg(long = "model-b", value_parser = positive, value_name = "B")]
    pub b: Option<f64>,
    /// solver.method [default dopri5].
    #[arg(long = "solver-method", alias = "solver", value_enum)]
    pub solver: Option<SolverKind>,
    /// solver.h: RK4 step [default 0.001].
    #[arg(long = "solver-h", alias = "h", value_parser = positive, value_name = "H")]
    pub h: Option<f64>,
    /// solver.rtol: relative tolerance (DOPRI5) [default 1e-9].
    #[arg(long = "solver-rtol", alias = "rtol", value_parser = positive)]
    pub rtol: Option<f64>,
    /// solver.atol: absolute tolerance (DOPRI5) [default 1e-11].
    #[arg(long = "solver-atol", alias = "atol", value_parser = positive)]
    pub atol: Option<f64>,
    /// speed.target: coupled plant, ramp the rotor speed from 1 to this value...
    #[arg(long = "speed-target", alias = "speed-to", value_parser = positive, value_name = "N")]
    pub speed_to: Option<f64>,
    /// speed.t_start: ...starting at this time [default 5]...
    #[arg(long = "speed-t-start", alias = "speed-start", value_parser = non_negative, requires = "speed_to")]
    pub speed_start: Option<f64>,
    /// speed.duration: ...over this duration [default 5].
    #[arg(long = "speed-duration", value_parser = positive, requires = "speed_to")]
    pub speed_duration: Option<f64>,
    /// sensor.gain: the flow transmitter's span factor; the controller reads gain · y + offset [default 1].
    #[arg(long = "sensor-gain", value_parser = positive, value_name = "GAIN")]
    pub sensor_gain: Option<f64>,
    /// sensor.offset: the flow transmitter's zero offset [default 0].
    #[arg(long = "sensor-offset", value_parser = finite, value_name = "OFFSET")]
    pub sensor_offset: Option<f64>,
}

/// `surge control`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct ControlArgs {
    /// controller.kind.
    #[arg(long = "controller-kind", alias = "controller", value_enum)]
    pub controller: ControllerKind,
    /// Loop.
    #[command(flatten)]
    pub loop_args: LoopArgs,
    /// controller.gamma: adaptation gain (MRAS only) [default 1].
    #[arg(long = "controller-gamma", alias = "gamma", value_parser = non_negative)]
    pub gamma: Option<f64>,
    /// controller.kp: proportional gain (PD/PID); for the MRAS, the initial k1 = k2.
    #[arg(long = "controller-kp", alias = "kp", value_parser = finite)]
    pub kp: Option<f64>,
    /// controller.ki: integral gain (PID).
    #[arg(long = "controller-ki", alias = "ki", value_parser = non_negative)]
    pub ki: Option<f64>,
    /// controller.kd: derivative gain (PD/PID); for the MRAS, the initial k3.
    #[arg(long = "controller-kd", alias = "kd", value_parser = non_negative)]
    pub kd: Option<f64>,
    /// controller.anti_windup (PID) [default none].
    #[arg(long = "controller-anti-windup", alias = "anti-windup", value_enum)]
    pub anti_windup: Option<AntiWindupKind>,
    /// controller.filter: derivative filter N (PD/PID): D = Kd s / (1 + s Td/N).
    #[arg(long = "controller-filter", alias = "filter", value_parser = positive)]
    pub filter: Option<f64>,
    /// output.dt: spacing of the CSV trajectory [default 0.01].
    #[arg(long = "output-dt", alias = "dt", value_parser = positive)]
    pub dt: Option<f64>,
    /// output.every: write every N-th row of the trajectory (decimation) [default 1].
    #[arg(long = "every", value_parser = clap::value_parser!(u64).range(1..))]
    pub every: Option<u64>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// output.csv: write the trajectory t,d,x,co,y,ym,u,k1,k2,k3,phi,psi,n as CSV (streamed; with lines on the map also sll_phi,scl_phi,dev, with a machine also the SI columns t_s,d_kg_s,co_kg_s,y_kg_s,phi_kg_s,pr,speed_rpm).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// output.plot: plot the run (.svg or .png).
    #[arg(long, value_name = "FILE")]
    pub plot: Option<PathBuf>,
    /// Allow very large outputs.
    #[arg(long)]
    pub force: bool,
    /// Set any scenario key: `--set valve.open_time=40` (a dotted key path and a TOML value, or a
    /// bare string; repeatable; applied over the flags).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
}

/// `surge tune`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct TuneArgs {
    /// Transfer function "NUM/DEN", coefficients highest power first: "1/2,1" is 1/(2s+1).
    #[arg(long, conflicts_with_all = ["step_csv", "l", "t"])]
    pub tf: Option<String>,
    /// Dead time added to --tf.
    #[arg(long, default_value = "0", value_parser = non_negative, requires = "tf")]
    pub delay: f64,
    /// CSV file with columns t,y of a unit step response (step at the first row).
    #[arg(long, value_name = "FILE", conflicts_with_all = ["l", "t"])]
    pub step_csv: Option<PathBuf>,
    /// Apparent dead time L (apply Table 1 directly).
    #[arg(long, value_parser = finite, requires = "t")]
    pub l: Option<f64>,
    /// Apparent time constant T (apply Table 1 directly).
    #[arg(long, value_parser = finite, requires = "l")]
    pub t: Option<f64>,
    /// Process gain K (Table 1 assumes 1).
    #[arg(long, default_value = "1", value_parser = finite)]
    pub k: f64,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `surge averaging`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct AveragingArgs {
    /// k1.
    #[arg(long, value_parser = finite)]
    pub k1: f64,
    /// k2.
    #[arg(long, value_parser = finite)]
    pub k2: f64,
    /// Adaptation gain.
    #[arg(long, default_value = "1", value_parser = non_negative)]
    pub gamma: f64,
    /// Reference.
    #[arg(long, default_value = "0.55", value_parser = finite)]
    pub r: f64,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `surge gamma-sweep`.
#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct GammaSweepArgs {
    /// Loop.
    #[command(flatten)]
    pub loop_args: LoopArgs,
    /// Comma-separated adaptation gains.
    #[arg(long, default_value = "0,0.1,0.5,1,2,5,10")]
    pub gammas: String,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}
