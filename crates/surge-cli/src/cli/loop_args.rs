//! The anti-surge loop's commands: `control`, `tune`, `averaging`, `gamma-sweep`, and the
//! loop options they share.

use super::*;
use clap::{Args, ValueEnum};
use std::path::PathBuf;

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
    /// A plant of your own, registered by name (`plant.name`; programs built on surge-scenario
    /// register theirs, the stock `surge` has none).
    Custom,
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
