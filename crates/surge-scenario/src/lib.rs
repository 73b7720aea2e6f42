//! surge's scenario layer: one TOML file describes a whole closed-loop case; sweep files vary
//! any numeric parameter of a base scenario over a grid or a seeded random sample. The command
//! line (`surge run`, `surge sweep`, `surge study trip`, `surge linearize`) and the Python
//! package both read scenarios, run them and summarise them through this crate, so the two
//! print the same numbers under the same keys.
//!
//! Parsing is strict: unknown keys and wrong types are errors naming the key and its line
//! (from the TOML parser), out-of-range values are errors naming the key and its line.

// `!(x > 0.0)` is deliberate: it is also true for NaN, which must be rejected.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![forbid(unsafe_code)]
#![warn(missing_docs)]

use anyhow::{Context, Result, anyhow, bail};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;
use surge::control::*;
use surge::model::Cubic;
use surge::ode::Dopri5Options;
use surge::sim::*;

pub mod controllers;
pub mod files;
mod industrial;
pub mod linear;
mod machine_map;
pub mod network;
pub mod quantities;
pub use controllers::{ControllerFactory, register_controller, registered_controllers};
pub mod run;
pub mod schema;
pub mod summary;
pub mod sweep;
pub mod trajectory;
pub mod trip;
pub use industrial::{AntisurgeSection, ShaftSection, TorqueKey};
use machine_map::cached_map;
pub use machine_map::{InlineSpeedLine, MachineSection, MapSection};

/// Largest scenario or sweep file accepted.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// A whole case.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name shown in outputs.
    #[serde(default)]
    pub name: Option<String>,
    /// Free text.
    #[serde(default)]
    pub description: Option<String>,
    /// Compressor model (used by the coupled plant).
    #[serde(default)]
    pub model: ModelSection,
    /// Plant form.
    #[serde(default)]
    pub plant: PlantSection,
    /// Rotor-speed profile (coupled plant).
    #[serde(default)]
    pub speed: Option<ProfileSection>,
    /// Upstream-flow disturbance.
    pub disturbance: ProfileSection,
    /// Reference.
    #[serde(default)]
    pub reference: ReferenceSection,
    /// Valve.
    #[serde(default)]
    pub valve: ValveSection,
    /// Controller.
    pub controller: ControllerSection,
    /// Run.
    #[serde(default)]
    pub run: RunSection,
    /// Solver.
    #[serde(default)]
    pub solver: SolverSection,
    /// Injected faults and fail-safe settings.
    #[serde(default)]
    pub faults: FaultConfig,
    /// Outputs.
    #[serde(default)]
    pub output: OutputSection,
    /// A real machine: geometry and gas give `B` and the units of the results.
    #[serde(default)]
    pub machine: Option<MachineSection>,
    /// The dotted keys the scenario sets, read off the parsed value (never off its text): a
    /// key given inline (`valve = { co_min = 0 }`) or by a sweep counts as given.
    #[serde(skip)]
    #[schemars(skip)]
    pub given: std::collections::BTreeSet<String>,
    /// A compressor map in the loop (coupled plant; needs `[machine]`).
    #[serde(default)]
    pub map: Option<MapSection>,
    /// The rotor speed as a state: inertia, torques, drive and trip (coupled plant, duct measurement).
    #[serde(default)]
    pub shaft: Option<ShaftSection>,
    /// Lines on the map for industrial anti-surge control (SLL, SCL, trip line, safety-on).
    #[serde(default)]
    pub antisurge: Option<AntisurgeSection>,
    /// A surge detector and counter (API 670 style) scanning the compressor flow.
    #[serde(default)]
    pub surge_detector: Option<SurgeDetector>,
    /// A flow transmitter between the plant and the controller (a span or zero error).
    #[serde(default)]
    pub sensor: Option<SensorSection>,
    /// The piping as a network of named volumes and links in place of the one plenum (coupled
    /// plant, duct measurement): suction and discharge volumes, check valve, recycle line with
    /// its cooler, hot-gas bypass, blow-off.
    #[serde(default)]
    pub network: Option<network::NetworkSection>,
    /// Expected results, checked after the run: `metric = [lo, hi]`, `metric = true|false` or
    /// `metric = "text"` (e.g. `end_state = "stable"`), for any metric of the run's JSON summary.
    #[serde(default)]
    #[schemars(with = "BTreeMap<String, serde_json::Value>")]
    pub expect: BTreeMap<String, toml::Value>,
}

/// `[model]`.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ModelSection {
    /// `mg2`: the two-state model (the paper's); `mg3`: the 3-state Moore–Greitzer model with
    /// rotating stall (the plant must be `coupled`). `B`, the cubic and every psi are in the paper's
    /// convention, `psi = Δp/(½ rho U²)`, for both models: the 3-state model converts at its boundary.
    pub kind: ModelKindKey,
    /// mg3: duct length `l_c` (> 0, default 8).
    pub l_c: Option<f64>,
    /// mg3: inlet-duct parameter `m` (> 0, default 1.75).
    pub m: Option<f64>,
    /// mg3: rotor-lag parameter `a` (> 0, default 1/3.5).
    pub a: Option<f64>,
    /// mg3: initial stall amplitude `J0` (>= 0, default 0.01).
    pub j0: Option<f64>,
    /// mg3: a close-coupled valve of gain `gamma_v` (pressure drop `phi|phi|/gamma_v²` in the paper's psi).
    pub ccv: Option<f64>,
    /// Shut-off head `psi_c0` of the cubic characteristic (finite; `--model-psi-c0`).
    pub psi_c0: f64,
    /// Semi-height `H` of the cubic (> 0; `--model-h`).
    #[serde(rename = "H")]
    pub h: f64,
    /// Semi-width `W` of the cubic (> 0; its peak is at `phi = 2W`; `--model-w`).
    #[serde(rename = "W")]
    pub w: f64,
    /// Greitzer's `B` (> 0; set by `[machine]` when there is one; `--model-b`).
    #[serde(rename = "B")]
    pub b: f64,
}

impl Default for ModelSection {
    fn default() -> Self {
        ModelSection {
            kind: ModelKindKey::Mg2,
            l_c: None,
            m: None,
            a: None,
            j0: None,
            ccv: None,
            psi_c0: 0.352,
            h: 0.18,
            w: 0.25,
            b: 0.8,
        }
    }
}

/// Compressor models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ModelKindKey {
    /// Two states (phi, psi).
    Mg2,
    /// Three states (phi, psi, J): rotating stall.
    Mg3,
}

/// `[plant]`.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct PlantSection {
    /// `paper`: the paper's loop `y = d + co`; `coupled`: the compressor in the loop (`--plant-kind`).
    pub kind: PlantKindKey,
    /// What the coupled plant's sensor measures: `outflow` (plenum outflow `phi_T + co`) or `duct` (`phi`) (`--plant-measure`).
    pub measure: Measurement,
    /// Process back pressure `psi_out` (>= 0): the outflow passes a check valve,
    /// `phi_T = g sqrt(max(psi − psi_out, 0))` (needs `measure = "duct"`).
    pub back_pressure: f64,
    /// The pressure difference (psi, >= 0) below which the check valve's flow is laminar,
    /// linear in the difference at zero and the square-root law above (0: the square root all
    /// the way down). A regularisation for stiff trips, where the plenum pressure sits just above
    /// the back pressure: 1e-7 changes the metrics in their eighth digit.
    pub check_valve_laminar: f64,
}

impl Default for PlantSection {
    fn default() -> Self {
        PlantSection {
            kind: PlantKindKey::Paper,
            measure: Measurement::Outflow,
            back_pressure: 0.0,
            check_valve_laminar: 0.0,
        }
    }
}

/// Plant kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PlantKindKey {
    /// The paper's loop.
    Paper,
    /// The coupled plant.
    Coupled,
}

/// A profile (disturbance or speed).
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ProfileSection {
    /// `lag` (first-order lag to `target`), `ramp` (linear to `target`), `table` (`points`, linear between) or `constant` (at `start`). A key the kind does not use is an error.
    pub kind: ProfileKind,
    /// Value at t = 0 (disturbance default: `r` for the rest start, 0 for the zero start; speed: 1).
    #[serde(default)]
    pub start: Option<f64>,
    /// Lag and ramp: final value; for the disturbance within the compressor's flow range, `[0, 0.8]` for the paper (`--disturbance-target`; `to` is its deprecated old name).
    #[serde(default, alias = "to")]
    pub target: Option<f64>,
    /// Lag: time constant (> 0, default 1) (`--disturbance-tau`).
    #[serde(default)]
    pub tau: Option<f64>,
    /// Ramp: start time [default 0].
    #[serde(default)]
    pub t_start: Option<f64>,
    /// Ramp: duration (> 0).
    #[serde(default)]
    pub duration: Option<f64>,
    /// Table: `[[t, value], ...]`.
    #[serde(default)]
    pub points: Option<Vec<[f64; 2]>>,
}

/// Profile kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ProfileKind {
    /// First-order lag.
    Lag,
    /// Linear ramp.
    Ramp,
    /// Table with linear interpolation.
    Table,
    /// Constant at `start`.
    Constant,
}

/// `[reference]`.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ReferenceSection {
    /// Reference flow `r` (`--reference-r`).
    pub r: f64,
    /// Reference steps `[[t, r], ...]`, times increasing.
    pub steps: Vec<[f64; 2]>,
    /// MRAS reference model `wn²` of `wn²/(s² + 2ζwn s + wn²)` (> 0).
    pub wn2: f64,
    /// MRAS reference model `2ζwn` (> 0).
    pub two_zeta_wn: f64,
}

impl Default for ReferenceSection {
    fn default() -> Self {
        ReferenceSection {
            r: 0.55,
            steps: vec![],
            wn2: 25.0,
            two_zeta_wn: 8.5,
        }
    }
}

/// `[sensor]`: the controller reads `gain · y + offset` for the true flow `y` (runs record the
/// true flow).
#[derive(Debug, Clone, Copy, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SensorSection {
    /// Span factor (> 0; 1.03 reads 3 % high).
    pub gain: f64,
    /// Zero offset (a flow).
    pub offset: f64,
}

impl Default for SensorSection {
    fn default() -> Self {
        SensorSection {
            gain: 1.0,
            offset: 0.0,
        }
    }
}

/// `[valve]`.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct ValveSection {
    /// Valve time constant `tau_v` of `x' = (u − x)/tau_v` (> 0; `--valve-tau`).
    pub tau: f64,
    /// Smallest recycle flow, the valve's closed end (`co = clamp(x, co_min, co_max)`; default
    /// 0.05, or 0 with `capacity`).
    pub co_min: Option<f64>,
    /// Largest recycle flow (> `co_min`; default 0.25, or 1 with `capacity`).
    pub co_max: Option<f64>,
    /// Full-stroke opening time (> 0): a rate limit the lag cannot exceed (coupled plant, duct).
    pub open_time: Option<f64>,
    /// Full-stroke closing time (> 0).
    pub close_time: Option<f64>,
    /// Inherent characteristic: `linear` (default) or `equal_percentage` (`R^(z−1)`).
    pub characteristic: ValveCharacteristic,
    /// Rangeability `R` of the equal-percentage characteristic (> 1, default 30).
    pub rangeability: Option<f64>,
    /// Flow capacity `C`: `co = C f(z) sqrt(psi)`; then `co_min`/`co_max` are the opening range (default 0 and 1).
    pub capacity: Option<f64>,
    /// Dead time (>= 0; whole scans of `run.sample_time`).
    pub dead_time: f64,
}

impl Default for ValveSection {
    fn default() -> Self {
        ValveSection {
            tau: 2.0,
            co_min: None,
            co_max: None,
            open_time: None,
            close_time: None,
            characteristic: ValveCharacteristic::Linear,
            rangeability: None,
            capacity: None,
            dead_time: 0.0,
        }
    }
}

/// `[controller]`.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ControllerSection {
    /// `pd` (Kp 10, Kd 0.7), `pid` (Kp 10, Ki 24, Kd 1), `mras` (adaptive PD, MIT rule) or `none` (valve at its minimum) (`--controller-kind`).
    pub kind: ControllerKey,
    /// Proportional gain (pd/pid; default by kind); for `mras` the initial `k1 = k2` (default 10) (`--controller-kp`).
    #[serde(default)]
    pub kp: Option<f64>,
    /// Integral gain (pid only, >= 0) (`--controller-ki`).
    #[serde(default)]
    pub ki: Option<f64>,
    /// Derivative gain (>= 0); for `mras` the initial `k3` (default 0.7) (`--controller-kd`).
    #[serde(default)]
    pub kd: Option<f64>,
    /// PID anti-windup: `none` (the paper), `clamp` (conditional integration), `back_calculation` (tracks clamp(u) − u), `back_calculation_valve` (tracks the valve output co − x) (`--controller-anti-windup`).
    #[serde(default)]
    pub anti_windup: Option<AntiWindup>,
    /// Derivative filter `N` of `Kd s/(1 + s Td/N)` (pd/pid, > 0) (`--controller-filter`).
    #[serde(default)]
    pub filter: Option<f64>,
    /// MRAS adaptation gain `gamma` (mras only, >= 0, default 1) (`--controller-gamma`).
    #[serde(default)]
    pub gamma: Option<f64>,
    /// MRAS initial gains `[k1, k2, k3]` (mras only; default `[kp, kp, kd]`).
    #[serde(default)]
    pub k0: Option<[f64; 3]>,
    /// antisurge_pi: how far below closed the command is clamped, in fractions of the valve range (>= 0, default 0.01).
    #[serde(default)]
    pub closed_bias: Option<f64>,
    /// antisurge_pi: open-loop step of a recycle trip, fraction of the valve range (default 0.3).
    #[serde(default)]
    pub trip_step: Option<f64>,
    /// antisurge_pi: trip when `DEV` falls faster than this per time unit (> 0; default: no rate trip).
    #[serde(default)]
    pub trip_rate: Option<f64>,
    /// antisurge_pi: time constant of the trip step's decay (> 0, default 10).
    #[serde(default)]
    pub trip_decay: Option<f64>,
    /// custom: the name a controller of your own is registered under
    /// (`surge_scenario::register_controller`).
    #[serde(default)]
    pub name: Option<String>,
    /// custom: its parameters, numbers by name (what its factory reads).
    #[serde(default)]
    pub params: Option<BTreeMap<String, f64>>,
}

impl ControllerSection {
    /// Every optional key, and whether the file gives it (in the order errors name them).
    fn given(&self) -> [(&'static str, bool); 13] {
        [
            ("kp", self.kp.is_some()),
            ("ki", self.ki.is_some()),
            ("kd", self.kd.is_some()),
            ("anti_windup", self.anti_windup.is_some()),
            ("filter", self.filter.is_some()),
            ("gamma", self.gamma.is_some()),
            ("k0", self.k0.is_some()),
            ("closed_bias", self.closed_bias.is_some()),
            ("trip_step", self.trip_step.is_some()),
            ("trip_rate", self.trip_rate.is_some()),
            ("trip_decay", self.trip_decay.is_some()),
            ("name", self.name.is_some()),
            ("params", self.params.is_some()),
        ]
    }

    /// An error naming the first given key outside `allowed` (and its line), `why` after it.
    fn reject_keys(&self, src: &str, allowed: &[&str], why: &str) -> Result<()> {
        match self
            .given()
            .iter()
            .find(|(k, g)| *g && !allowed.contains(k))
        {
            Some((k, _)) => bail!(
                "controller.{k}{}{why}",
                at_line(src, &format!("controller.{k}"))
            ),
            None => Ok(()),
        }
    }
}

/// Controller kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKey {
    /// Fixed PD.
    Pd,
    /// Fixed PID.
    Pid,
    /// Adaptive PD.
    Mras,
    /// Valve held at its minimum.
    None,
    /// A controller of your own, registered by name (`controller.name`, `controller.params`).
    Custom,
    /// Industrial anti-surge PI on the deviation from the surge control line (coupled plant,
    /// `run.sample_time > 0`; lines from `[antisurge]`). Kp 2, Ki 0.2 by default.
    AntisurgePi,
}

/// `[run]`.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct RunSection {
    /// Start preset: `rest` (at rest at the design point) or `zero` (every state 0) (`--run-start`).
    pub start: StartPreset,
    /// End time (> 0, at most 1e7) (`--run-t-end`).
    pub t_end: f64,
    /// Controller scan time with a zero-order hold on `u` (0: continuous) (`--run-sample-time`).
    pub sample_time: f64,
    /// Surge line for the metrics (default: the model's surge point; the characteristic's peak where there is none).
    pub surge_line: Option<f64>,
}

impl Default for RunSection {
    fn default() -> Self {
        RunSection {
            start: StartPreset::Rest,
            t_end: 30.0,
            sample_time: 0.0,
            surge_line: None,
        }
    }
}

/// `[solver]`.
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SolverSection {
    /// `dopri5` (adaptive, valve switches located as events), `rk4` (fixed step), `rodas4`
    /// (Rosenbrock, for stiff runs) or `auto` (DOPRI5, switching to RODAS4 while the run is
    /// stiff) (`--solver-method`).
    pub method: SolverKey,
    /// Relative tolerance of the adaptive methods (> 0) (`--solver-rtol`).
    pub rtol: f64,
    /// Absolute tolerance of the adaptive methods (> 0) (`--solver-atol`).
    pub atol: f64,
    /// RK4 step (> 0) (`--solver-h`).
    pub h: f64,
    /// Step budget of one integration (a run also stops, with a named error, past 2e6 stored steps).
    pub max_steps: usize,
}

impl Default for SolverSection {
    fn default() -> Self {
        SolverSection {
            method: SolverKey::Dopri5,
            rtol: 1e-9,
            atol: 1e-11,
            h: 1e-3,
            max_steps: 10_000_000,
        }
    }
}

/// Solver kinds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SolverKey {
    /// Adaptive DOPRI5 with events.
    Dopri5,
    /// Fixed-step RK4.
    Rk4,
    /// Adaptive RODAS4 (Rosenbrock, for stiff cases: a check valve near zero pressure
    /// difference), with the same tolerances.
    Rodas4,
    /// DOPRI5 while the run is not stiff, RODAS4 while it is (switching on Hairer's test).
    Auto,
}

/// `[output]`.
#[derive(Debug, Clone, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct OutputSection {
    /// Write the JSON summary here.
    #[serde(default)]
    pub json: Option<String>,
    /// Stream the trajectory `t,d,x,co,y,ym,u,k1,k2,k3,phi,psi,n` here (`--csv`), plus `sll_phi,scl_phi,dev` with lines on the map and the SI columns `t_s,d_kg_s,co_kg_s,y_kg_s,phi_kg_s,pr,speed_rpm` with a machine.
    #[serde(default)]
    pub csv: Option<String>,
    /// Spacing of the trajectory and plot samples (> 0, default 0.01) (`--output-dt`).
    #[serde(default)]
    pub dt: Option<f64>,
    /// Plot the run: flows against time (`.svg` or `.png`) (`--plot`).
    #[serde(default)]
    pub plot: Option<String>,
    /// Write every N-th trajectory row (decimation, at least 1, default 1) (`--every`).
    #[serde(default)]
    pub every: Option<u64>,
}

/// Every dotted key of a parsed scenario, sections and leaves (`valve`, `valve.co_min`, ...).
pub fn given_keys(value: &toml::Value) -> std::collections::BTreeSet<String> {
    match value.as_table() {
        Some(t) => table_keys(t),
        None => Default::default(),
    }
}

fn table_keys(table: &toml::Table) -> std::collections::BTreeSet<String> {
    fn walk(prefix: &str, t: &toml::Table, out: &mut std::collections::BTreeSet<String>) {
        for (k, v) in t {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            if let toml::Value::Table(inner) = v {
                walk(&key, inner, out);
            }
            out.insert(key);
        }
    }
    let mut out = std::collections::BTreeSet::new();
    walk("", table, &mut out);
    out
}

/// The 1-based line where `key` (dotted: `section.key`) is set in `src`, if found.
pub fn line_of(src: &str, dotted: &str) -> Option<usize> {
    let (section, key) = match dotted.rsplit_once('.') {
        Some((s, k)) => (s, k),
        None => ("", dotted),
    };
    let mut current = String::new();
    for (i, line) in src.lines().enumerate() {
        let t = line.trim();
        if t.starts_with('[') {
            current = t.trim_matches(|c| c == '[' || c == ']').trim().to_string();
            continue;
        }
        if current == section {
            if let Some((k, _)) = t.split_once('=') {
                if k.trim().trim_matches('"') == key {
                    return Some(i + 1);
                }
            }
        }
    }
    None
}

/// A scenario error that names its key: the dotted key path, its line in the file (where the
/// file has it), and the message (which says both). It travels inside the `anyhow::Error`s the
/// scenario layer returns: `err.downcast_ref::<KeyError>()` (or a cause in `err.chain()`).
///
/// ```
/// let text = "[disturbance]\nkind = \"lag\"\ntarget = 0.35\ntau = 1.0\n[controller]\nkind = \"pd\"\n[valve]\ntau = -1.0\n";
/// let s = surge_scenario::Scenario::parse(text).unwrap();
/// let Err(err) = s.to_case(text) else { panic!("valve.tau = -1 was taken") };
/// let k = err.chain().find_map(|c| c.downcast_ref::<surge_scenario::KeyError>()).unwrap();
/// assert_eq!((k.key.as_str(), k.line), ("valve.tau", Some(8)));
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KeyError {
    /// The dotted key (`valve.tau`).
    pub key: String,
    /// Its line in the scenario's text, where it has one.
    pub line: Option<usize>,
    /// The whole message.
    pub message: String,
}

impl std::fmt::Display for KeyError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for KeyError {}

fn key_error(src: &str, key: &str, value: f64, reason: &str) -> anyhow::Error {
    let line = line_of(src, key);
    let message = match line {
        Some(line) => format!("invalid {key} = {value} (line {line}): {reason}"),
        None => format!("invalid {key} = {value}: {reason}"),
    };
    anyhow::Error::new(KeyError {
        key: key.to_string(),
        line,
        message,
    })
}

/// Library parameter names → scenario keys (for errors the library raises).
fn scenario_key(library_name: &str) -> &str {
    match library_name {
        "tau_v" => "valve.tau",
        "co_min" => "valve.co_min",
        "co_max" => "valve.co_max",
        "gamma" => "controller.gamma",
        "kp" => "controller.kp",
        "ki" => "controller.ki",
        "kd" => "controller.kd",
        "k1" | "k2" | "k3" => "controller.k0",
        "derivative_filter" => "controller.filter",
        "t_end" => "run.t_end",
        "sample_time" => "run.sample_time",
        "surge_line" => "run.surge_line",
        "rtol" => "solver.rtol",
        "atol" => "solver.atol",
        "h" => "solver.h",
        "B" => "model.B",
        "psi_c0" => "model.psi_c0",
        "H" => "model.H",
        "W" => "model.W",
        "speed0" => "speed.start",
        "r" => "reference.r",
        "d0" => "disturbance.start",
        "reference_model.wn2" => "reference.wn2",
        "reference_model.two_zeta_wn" => "reference.two_zeta_wn",
        "disturbance.target" => "disturbance.target",
        "disturbance.tau" => "disturbance.tau",
        "disturbance.to" => "disturbance.to",
        "disturbance.t_start" => "disturbance.t_start",
        "disturbance.duration" => "disturbance.duration",
        "speed.target" => "speed.target",
        "speed.tau" => "speed.tau",
        "speed.to" => "speed.to",
        "speed.t_start" => "speed.t_start",
        "speed.duration" => "speed.duration",
        other => other,
    }
}

/// Turn a library error into one that names the scenario key and its line.
pub fn locate_error(src: &str, e: surge::SurgeError) -> anyhow::Error {
    match e {
        surge::SurgeError::InvalidParameter {
            name,
            value,
            reason,
        } => key_error(src, scenario_key(&name), value, &reason),
        other => anyhow!(other),
    }
}

fn need(src: &str, section: &str, key: &str, v: Option<f64>, kind: &str) -> Result<f64> {
    v.ok_or_else(|| match line_of(src, &format!("{section}.kind")) {
        Some(l) => {
            anyhow!("missing {section}.{key}: a {kind} profile needs it (kind set on line {l})")
        }
        None => anyhow!("missing {section}.{key}: a {kind} profile needs it"),
    })
}

fn profile(src: &str, section: &str, p: &ProfileSection) -> Result<Disturbance> {
    // Every key given must belong to the kind: nothing is silently ignored.
    let (kind, allowed): (&str, &[&str]) = match p.kind {
        ProfileKind::Lag => ("lag", &["start", "target", "tau"]),
        ProfileKind::Ramp => ("ramp", &["start", "target", "t_start", "duration"]),
        ProfileKind::Table => ("table", &["points"]),
        ProfileKind::Constant => ("constant", &["start"]),
    };
    for (key, given) in [
        ("start", p.start.is_some()),
        ("target", p.target.is_some()),
        ("tau", p.tau.is_some()),
        ("t_start", p.t_start.is_some()),
        ("duration", p.duration.is_some()),
        ("points", p.points.is_some()),
    ] {
        if given && !allowed.contains(&key) {
            let shown = if key == "target" && line_of(src, &format!("{section}.to")).is_some() {
                "to"
            } else {
                key
            };
            bail!(
                "{section}.{shown}{}: a {kind} profile does not use it (it takes {})",
                at_line(src, &format!("{section}.{shown}")),
                allowed.join(", ")
            );
        }
    }
    Ok(match p.kind {
        ProfileKind::Lag => Disturbance::Lag {
            target: need(src, section, "target", p.target, "lag")?,
            tau: p.tau.unwrap_or(1.0),
        },
        ProfileKind::Ramp => Disturbance::Ramp {
            to: need(src, section, "target", p.target, "ramp")?,
            t_start: p.t_start.unwrap_or(0.0),
            duration: need(src, section, "duration", p.duration, "ramp")?,
        },
        ProfileKind::Table => {
            let pts = p.points.clone().ok_or_else(|| {
                anyhow!("missing {section}.points: a table profile needs [[t, value], ...]")
            })?;
            Disturbance::Table {
                points: pts.iter().map(|p| (p[0], p[1])).collect(),
            }
        }
        ProfileKind::Constant => {
            let v = need(src, section, "start", p.start, "constant")?;
            Disturbance::Table {
                points: vec![(0.0, v)],
            }
        }
    })
}

/// The surge point of a model, remembered per `(psi_c0, H, W, B)`: sweeps that do not vary the
/// model compute it once instead of once per case.
fn model_surge_line(c: Cubic, b: f64) -> surge::Result<f64> {
    use std::sync::Mutex;
    type Key = [u64; 4];
    static CACHE: Mutex<Vec<(Key, f64)>> = Mutex::new(Vec::new());
    let key = [
        c.psi_c0.to_bits(),
        c.h.to_bits(),
        c.w.to_bits(),
        b.to_bits(),
    ];
    if let Ok(cache) = CACHE.lock() {
        if let Some(&(_, v)) = cache.iter().find(|(k, _)| *k == key) {
            return Ok(v);
        }
    }
    let model = surge::model::Greitzer::new(c, b, 1.0)?;
    // Where every equilibrium is stable there is no dynamic surge point: the static surge line,
    // the characteristic's peak, is the conservative line for the metrics.
    let v = match surge::analysis::surge_point(&model) {
        Ok(s) => s.phi,
        Err(surge::SurgeError::NoSurgePoint { .. }) => c.peak_flow(),
        Err(e) => return Err(e),
    };
    if let Ok(mut cache) = CACHE.lock() {
        if cache.len() < 4096 {
            cache.push((key, v));
        }
    }
    Ok(v)
}

/// A scenario turned into library values.
pub struct Case {
    /// The loop.
    pub config: LoopConfig,
    /// The controller.
    pub controller: AnyController,
    /// The machine, where the scenario has one (for results in physical units).
    pub machine: Option<surge::machine::Machine>,
    /// Deprecated keys that were read (one line each, for stderr).
    pub warnings: Vec<String>,
    /// `model.kind = "mg3"`: the loop around the 3-state model.
    pub stall: Option<surge::sim::StallLoop>,
    /// The lines on the map (where the scenario has `[antisurge]`, a shaft, a detector or the
    /// anti-surge controller).
    pub lines: Option<std::sync::Arc<SurgeLines>>,
    /// The machine's design speed (rpm), where `[machine]` gives it.
    pub design_rpm: Option<f64>,
}

/// A TOML error on one line: its message, the table it is in, and its line in `src`.
pub fn toml_error(e: &toml::de::Error, src: &str) -> anyhow::Error {
    let msg = e.message().trim();
    let full = e.to_string();
    let table = full
        .lines()
        .find_map(|l| l.strip_prefix("in `").and_then(|r| r.strip_suffix('`')))
        .map(str::to_string);
    let line = e
        .span()
        .filter(|s| s.start <= src.len())
        .map(|s| src[..s.start].matches('\n').count() + 1);
    // The key at the error's line, dotted with the table it is in (`disturbance.target`).
    let key = line.and_then(|l| {
        let lines: Vec<&str> = src.lines().collect();
        let text = lines.get(l - 1)?;
        let (k, _) = text.split_once('=')?;
        let k = k.trim();
        let header = lines[..l - 1]
            .iter()
            .rev()
            .map(|t| t.trim())
            .find(|t| t.starts_with('['))
            .map(|t| t.trim_matches(|c| c == '[' || c == ']').trim().to_string());
        Some(match header {
            Some(h) if !h.is_empty() => format!("{h}.{k}"),
            _ => k.to_string(),
        })
    });
    let line = line
        .or_else(|| table.as_deref().and_then(|t| line_of(src, t)))
        .or_else(|| {
            let header = format!("[{}]", table.as_deref()?);
            src.lines().position(|l| l.trim() == header).map(|i| i + 1)
        });
    let message = format!(
        "{}{msg}{}{}",
        key.as_ref().map(|k| format!("{k}: ")).unwrap_or_default(),
        table
            .as_ref()
            .map(|t| format!(" in `{t}`"))
            .unwrap_or_default(),
        line.map(|l| format!(" (line {l})")).unwrap_or_default()
    );
    match key.or(table) {
        Some(key) => anyhow::Error::new(KeyError { key, line, message }),
        None => anyhow!("{message}"),
    }
}

fn at_line(src: &str, key: &str) -> String {
    line_of(src, key)
        .map(|l| format!(" (line {l})"))
        .unwrap_or_default()
}

impl Scenario {
    /// Parse TOML text; errors name the key and the line.
    pub fn parse(src: &str) -> Result<Scenario> {
        if src.trim().is_empty() {
            bail!("the scenario is empty: it needs at least [disturbance] and [controller]");
        }
        // Values given in SI (`"1.8 s"`) are converted first; a file without any is read
        // straight from its text, so that type errors keep their line.
        if let Ok(table) = src.parse::<toml::Table>() {
            let mut value = toml::Value::Table(table);
            if !quantities::convert_si(&mut value, src)?.is_empty() {
                let given = given_keys(&value);
                let mut s: Scenario = value
                    .try_into()
                    .map_err(|e: toml::de::Error| toml_error(&e, src))?;
                s.given = given;
                return Ok(s);
            }
        }
        let mut s: Scenario = toml::from_str(src).map_err(|e| toml_error(&e, src))?;
        if let Ok(table) = src.parse::<toml::Table>() {
            s.given = table_keys(&table);
        }
        Ok(s)
    }

    /// Build from a parsed TOML value (a sweep's case): the same checks as [`Scenario::parse`].
    pub fn from_value(mut v: toml::Value) -> Result<Scenario> {
        quantities::convert_si(&mut v, "")?;
        let given = given_keys(&v);
        let mut s: Scenario = v
            .try_into()
            .map_err(|e: toml::de::Error| toml_error(&e, ""))?;
        s.given = given;
        Ok(s)
    }

    /// Whether the scenario sets the dotted key `key` (e.g. `"model.B"`).
    pub fn has(&self, key: &str) -> bool {
        self.given.contains(key)
    }

    /// Read a file (size-limited, UTF-8).
    pub fn read(path: &Path) -> Result<(Scenario, String)> {
        let src = read_text(path)?;
        let s = Scenario::parse(&src).with_context(|| format!("scenario {}", path.display()))?;
        Ok((s, src))
    }

    /// Validate and convert. `src` is the file text (for line numbers).
    pub fn to_case(&self, src: &str) -> Result<Case> {
        self.to_case_in(src, Path::new("."))
    }

    /// Validate and convert; a `[map]` file is found relative to `base_dir`.
    pub fn to_case_in(&self, src: &str, base_dir: &Path) -> Result<Case> {
        let machine = match &self.machine {
            Some(ms) => Some(ms.build(src)?),
            None => None,
        };
        if machine.is_some() && self.has("model.B") {
            bail!(
                "model.B{}: B is set by [machine] (B = (U/2a) sqrt(V_p/(A_c L_c)))",
                at_line(src, "model.B")
            );
        }
        let map = match (&self.map, &machine) {
            (None, _) => None,
            (Some(_), None) => bail!(
                "[map]{} needs [machine]: B and the units of the loop come from the machine",
                at_line(src, "map")
            ),
            (Some(ms), Some(mach)) => {
                if self.plant.kind != PlantKindKey::Coupled {
                    bail!(
                        "[map]{} needs plant.kind = \"coupled\" (the paper's loop has no compressor)",
                        at_line(src, "map")
                    );
                }
                for k in ["model.psi_c0", "model.H", "model.W"] {
                    if self.has(k) {
                        bail!(
                            "{k}{}: the characteristic comes from [map]; remove the cubic's parameters",
                            at_line(src, k)
                        );
                    }
                }
                Some(cached_map(ms, mach, src, base_dir)?)
            }
        };
        let mut model_section = self.model.clone();
        if let Some(mach) = &machine {
            model_section.b = mach.b();
        }
        let m = &model_section;
        for (key, v) in [
            ("model.psi_c0", m.psi_c0),
            ("model.H", m.h),
            ("model.W", m.w),
            ("model.B", m.b),
        ] {
            if !v.is_finite() {
                return Err(key_error(src, key, v, "must be a finite number"));
            }
        }
        for (key, v) in [
            ("model.H", m.h),
            ("model.W", m.w),
            ("model.B", m.b),
            ("valve.tau", self.valve.tau),
            ("run.t_end", self.run.t_end),
        ] {
            if !(v > 0.0) {
                return Err(key_error(src, key, v, "must be positive"));
            }
        }
        if self.run.t_end > 1e7 {
            return Err(key_error(
                src,
                "run.t_end",
                self.run.t_end,
                "must be at most 1e7",
            ));
        }
        let characteristic = Cubic::new(m.psi_c0, m.h, m.w).map_err(|e| locate_error(src, e))?;
        let disturbance = profile(src, "disturbance", &self.disturbance)?;
        let speed = match &self.speed {
            Some(p) => {
                if self.plant.kind != PlantKindKey::Coupled {
                    bail!(
                        "[speed] needs plant.kind = \"coupled\" (the paper's loop has no compressor){}",
                        line_of(src, "plant.kind")
                            .map(|l| format!(" (line {l})"))
                            .unwrap_or_default()
                    );
                }
                Some((p.start.unwrap_or(1.0), profile(src, "speed", p)?))
            }
            None => None,
        };
        let speed0 = speed.as_ref().map(|s| s.0).unwrap_or(1.0);
        let coupled = self.plant.kind == PlantKindKey::Coupled;
        let shaft = match &self.shaft {
            Some(sh) if coupled => Some(sh.build(src, machine.as_ref())?),
            Some(_) => bail!(
                "[shaft]{} needs plant.kind = \"coupled\" (the paper's loop has no compressor)",
                at_line(src, "shaft")
            ),
            None => None,
        };
        if !coupled && self.plant.check_valve_laminar != 0.0 {
            return Err(key_error(
                src,
                "plant.check_valve_laminar",
                self.plant.check_valve_laminar,
                "the paper's loop has no check valve: use plant.kind = \"coupled\"",
            ));
        }
        let network = match &self.network {
            Some(_) if !coupled => bail!(
                "[network]{} needs plant.kind = \"coupled\" (the paper's loop has no compressor)",
                at_line(src, "network")
            ),
            Some(n) => Some(n.build(src, machine.as_ref())?),
            None => None,
        };
        if !coupled && self.plant.back_pressure != 0.0 {
            return Err(key_error(
                src,
                "plant.back_pressure",
                self.plant.back_pressure,
                "the paper's loop has no compressor: use plant.kind = \"coupled\"",
            ));
        }
        let plant = match self.plant.kind {
            PlantKindKey::Paper => Plant::Paper,
            PlantKindKey::Coupled => Plant::Coupled(CoupledPlant {
                characteristic: match &map {
                    Some(mc) => surge::model::SpeedFamily::Map(mc.clone()),
                    None => surge::model::SpeedFamily::Cubic(characteristic),
                },
                b: m.b,
                measure: self.plant.measure,
                speed0: speed.as_ref().map(|s| s.0).unwrap_or(1.0),
                speed: speed.map(|s| s.1),
                shaft,
                back_pressure: self.plant.back_pressure,
                check_valve_laminar: self.plant.check_valve_laminar,
                network,
            }),
        };
        let reference = if self.reference.steps.is_empty() {
            Reference::Constant(self.reference.r)
        } else {
            Reference::Steps {
                initial: self.reference.r,
                steps: self.reference.steps.iter().map(|s| (s[0], s[1])).collect(),
            }
        };
        let solver = match self.solver.method {
            SolverKey::Dopri5 => Solver::Dopri5(Dopri5Options {
                rtol: self.solver.rtol,
                atol: self.solver.atol,
                max_steps: self.solver.max_steps,
                ..Default::default()
            }),
            SolverKey::Rk4 => Solver::Rk4 { h: self.solver.h },
            SolverKey::Auto => Solver::Auto(Dopri5Options {
                rtol: self.solver.rtol,
                atol: self.solver.atol,
                max_steps: self.solver.max_steps,
                ..Default::default()
            }),
            SolverKey::Rodas4 => Solver::Rodas4(Dopri5Options {
                rtol: self.solver.rtol,
                atol: self.solver.atol,
                max_steps: self.solver.max_steps,
                ..Default::default()
            }),
        };
        let surge_line = match self.run.surge_line {
            Some(v) => v,
            None => match &map {
                Some(mc) => {
                    let n0 = speed0;
                    surge::model::Greitzer::new(mc.at_speed(n0), m.b, 1.0)
                        .and_then(|g| surge::analysis::surge_point(&g))
                        .map(|sp| sp.phi)
                        .map_err(|e| anyhow!("the map's surge point at speed {n0}: {e}"))?
                }
                None => model_surge_line(characteristic, m.b).map_err(|e| locate_error(src, e))?,
            },
        };
        let config = LoopConfig {
            reference,
            disturbance,
            d0: self.disturbance.start,
            valve: Valve {
                tau: self.valve.tau,
                co_min: self.valve_limit(self.valve.co_min, 0.05, 0.0),
                co_max: self.valve_limit(self.valve.co_max, 0.25, 1.0),
                open_time: self.valve.open_time,
                close_time: self.valve.close_time,
                characteristic: self.valve.characteristic,
                rangeability: self.valve.rangeability.unwrap_or(30.0),
                capacity: self.valve.capacity,
                dead_time: self.valve.dead_time,
            },
            reference_model: ReferenceModel {
                wn2: self.reference.wn2,
                two_zeta_wn: self.reference.two_zeta_wn,
            },
            plant,
            start: self.run.start,
            surge_line,
            t_end: self.run.t_end,
            solver,
            sample_time: self.run.sample_time,
            faults: self.faults,
            detector: self.surge_detector,
            sensor: match self.sensor {
                Some(sn) => Some(surge::control::UserSensor(std::sync::Arc::new(
                    surge::control::Transmitter::new(sn.gain, sn.offset)
                        .map_err(|e| locate_error(src, e))?,
                ))),
                None => None,
            },
            actuator: None,
        };
        if self.valve.rangeability.is_some()
            && self.valve.characteristic != ValveCharacteristic::EqualPercentage
        {
            bail!(
                "valve.rangeability{} belongs to characteristic = \"equal_percentage\"",
                at_line(src, "valve.rangeability")
            );
        }
        config.validate().map_err(|e| locate_error(src, e))?;
        let c = &self.controller;
        let lines = self.lines(src, &config)?;
        if c.kind != ControllerKey::Custom {
            c.reject_keys(
                src,
                &[
                    "kp",
                    "ki",
                    "kd",
                    "anti_windup",
                    "filter",
                    "gamma",
                    "k0",
                    "closed_bias",
                    "trip_step",
                    "trip_rate",
                    "trip_decay",
                ],
                " belongs to kind = \"custom\" (a controller of your own)",
            )?;
        }
        if !matches!(c.kind, ControllerKey::AntisurgePi | ControllerKey::Custom) {
            c.reject_keys(
                src,
                &["kp", "ki", "kd", "anti_windup", "filter", "gamma", "k0"],
                " belongs to kind = \"antisurge_pi\"",
            )?;
        }
        let controller = match c.kind {
            ControllerKey::Custom => {
                c.reject_keys(
                    src,
                    &["name", "params"],
                    ": kind = \"custom\" takes name and params (its own parameters)",
                )?;
                let Some(name) = &c.name else {
                    bail!(
                        "controller.kind = \"custom\"{} needs controller.name (the name it is registered under)",
                        at_line(src, "controller.kind")
                    );
                };
                let params = c.params.clone().unwrap_or_default();
                let k = controllers::build(name, &params).map_err(|e| {
                    anyhow!(
                        "controller.name = \"{name}\"{}: {e}",
                        at_line(src, "controller.name")
                    )
                })?;
                AnyController::User(surge::control::UserController(k))
            }
            ControllerKey::AntisurgePi => {
                c.reject_keys(
                    src,
                    &["kp", "ki", "closed_bias", "trip_step", "trip_rate", "trip_decay"],
                    ": kind = \"antisurge_pi\" is a PI on DEV (kp, ki, closed_bias, trip_step, trip_rate, trip_decay)",
                )?;
                let Some(lines) = lines.clone() else {
                    bail!(
                        "controller.kind = \"antisurge_pi\"{} needs plant.kind = \"coupled\" (it works on the compressor's map)",
                        at_line(src, "controller.kind")
                    );
                };
                if !(config.sample_time > 0.0) {
                    bail!(
                        "controller.kind = \"antisurge_pi\"{} is a scanned controller: set run.sample_time (e.g. 0.1)",
                        at_line(src, "controller.kind")
                    );
                }
                let k = AntiSurgePi {
                    lines,
                    kp: c.kp.unwrap_or(2.0),
                    ki: c.ki.unwrap_or(0.2),
                    closed_bias: c.closed_bias.unwrap_or(0.01),
                    trip_step: c.trip_step.unwrap_or(0.3),
                    trip_rate: c.trip_rate,
                    trip_decay: c.trip_decay.unwrap_or(10.0),
                };
                k.validate().map_err(|e| locate_error(src, e))?;
                AnyController::AntiSurge(k)
            }
            ControllerKey::None => {
                c.reject_keys(
                    src,
                    &[],
                    ": kind = \"none\" has no gains (the valve is held at its minimum)",
                )?;
                AnyController::Off
            }
            ControllerKey::Pd | ControllerKey::Pid => {
                let (kp0, ki0, kd0) = match c.kind {
                    ControllerKey::Pd => {
                        let p = Pid::paper_pd();
                        (p.kp, p.ki, p.kd)
                    }
                    _ => {
                        let p = Pid::paper_pid();
                        (p.kp, p.ki, p.kd)
                    }
                };
                if c.gamma.is_some() || c.k0.is_some() {
                    bail!(
                        "controller.gamma and controller.k0 belong to kind = \"mras\"{}",
                        line_of(src, "controller.kind")
                            .map(|l| format!(" (line {l})"))
                            .unwrap_or_default()
                    );
                }
                let ki = c.ki.unwrap_or(ki0);
                if c.kind == ControllerKey::Pd && ki != 0.0 {
                    return Err(key_error(
                        src,
                        "controller.ki",
                        ki,
                        "a PD has no integral gain (use kind = \"pid\")",
                    ));
                }
                let pid = Pid {
                    kp: c.kp.unwrap_or(kp0),
                    ki,
                    kd: c.kd.unwrap_or(kd0),
                    anti_windup: c.anti_windup.unwrap_or(AntiWindup::None),
                    derivative_filter: c.filter,
                };
                pid.validate().map_err(|e| locate_error(src, e))?;
                AnyController::Pid(pid)
            }
            ControllerKey::Mras => {
                if c.ki.is_some() || c.anti_windup.is_some() || c.filter.is_some() {
                    bail!(
                        "controller.ki, anti_windup and filter belong to the fixed PD/PID, not kind = \"mras\""
                    );
                }
                let kp = c.kp.unwrap_or(10.0);
                let k0 = c.k0.unwrap_or([kp, kp, c.kd.unwrap_or(0.7)]);
                let m = Mras {
                    gamma: c.gamma.unwrap_or(1.0),
                    k0,
                };
                m.validate().map_err(|e| locate_error(src, e))?;
                AnyController::Mras(m)
            }
        };
        let stall = self.stall_loop(src, &config, &controller)?;
        let mut warnings = Vec::new();
        for section in ["disturbance", "speed"] {
            if let Some(l) = line_of(src, &format!("{section}.to")) {
                warnings.push(format!(
                    "{section}.to (line {l}) is deprecated: call it {section}.target"
                ));
            }
        }
        Ok(Case {
            config,
            controller,
            machine,
            warnings,
            stall,
            lines,
            design_rpm: self.machine.as_ref().and_then(|m| m.rpm),
        })
    }

    /// A valve limit: the value given, else `flow` (recycle flow) or, with a capacity, `opening`
    /// (the opening's end).
    fn valve_limit(&self, v: Option<f64>, flow: f64, opening: f64) -> f64 {
        v.unwrap_or(if self.valve.capacity.is_some() {
            opening
        } else {
            flow
        })
    }

    /// The lines on the map, where the scenario uses them.
    fn lines(&self, src: &str, config: &LoopConfig) -> Result<Option<std::sync::Arc<SurgeLines>>> {
        let wanted = self.antisurge.is_some()
            || self.shaft.is_some()
            || self.surge_detector.is_some()
            || self.controller.kind == ControllerKey::AntisurgePi;
        match &config.plant {
            Plant::Coupled(p) if wanted => Ok(Some(
                self.antisurge
                    .clone()
                    .unwrap_or_default()
                    .build(src, &p.characteristic, p.b)?,
            )),
            Plant::Paper if self.antisurge.is_some() => bail!(
                "[antisurge]{} needs plant.kind = \"coupled\" (the lines are on the compressor's map)",
                at_line(src, "antisurge")
            ),
            _ => Ok(None),
        }
    }

    /// The 3-state loop of `model.kind = "mg3"` (checked: what it does not support is an error).
    fn stall_loop(
        &self,
        src: &str,
        config: &LoopConfig,
        _controller: &AnyController,
    ) -> Result<Option<surge::sim::StallLoop>> {
        let m = &self.model;
        if m.kind == ModelKindKey::Mg2 {
            for (k, given) in [
                ("l_c", m.l_c.is_some()),
                ("m", m.m.is_some()),
                ("a", m.a.is_some()),
                ("j0", m.j0.is_some()),
                ("ccv", m.ccv.is_some()),
            ] {
                if given {
                    bail!(
                        "model.{k}{}: belongs to the 3-state model (model.kind = \"mg3\")",
                        at_line(src, &format!("model.{k}"))
                    );
                }
            }
            return Ok(None);
        }
        let refuse = |what: &str, key: &str| -> Result<()> {
            bail!(
                "{key}{}: the 3-state loop does not support {what}",
                at_line(src, key)
            )
        };
        if self.plant.kind != PlantKindKey::Coupled {
            refuse(
                "the paper's loop (it needs the compressor: plant.kind = \"coupled\")",
                "plant.kind",
            )?;
        }
        if self.map.is_some() && self.machine.is_none() {
            refuse(
                "[map] without [machine] (B and the units come from the machine)",
                "map",
            )?;
        }
        if self.speed.is_some() {
            refuse("a speed profile", "speed")?;
        }
        if self.sensor.is_some() {
            refuse("a transmitter ([sensor])", "sensor")?;
        }
        if !matches!(self.disturbance.kind, ProfileKind::Lag) || self.disturbance.start.is_some() {
            refuse("other disturbances than a lag from r", "disturbance.kind")?;
        }
        if !self.reference.steps.is_empty()
            || self.run.start != StartPreset::Rest
            || self.run.sample_time != 0.0
            || self.faults != FaultConfig::default()
        {
            refuse(
                "reference steps, the zero start, sampled-data control or faults",
                "model.kind",
            )?;
        }
        let (Disturbance::Lag { target, tau }, Reference::Constant(r)) =
            (&config.disturbance, &config.reference)
        else {
            bail!("model.kind = \"mg3\" needs a lag disturbance and a constant reference");
        };
        let (l_c, mm, aa) = (
            m.l_c.unwrap_or(8.0),
            m.m.unwrap_or(1.75),
            m.a.unwrap_or(1.0 / 3.5),
        );
        let mg = match &config.plant {
            // A map enters through its speed line's least-squares cubic (in Greitzer units), B
            // from the machine.
            Plant::Coupled(CoupledPlant {
                characteristic: surge::model::SpeedFamily::Map(mc),
                b,
                speed0,
                ..
            }) => surge::model::MooreGreitzer3::from_map(mc, *speed0, l_c, *b, mm, aa, 1.0)
                .map_err(|e| locate_error(src, e))?,
            // The cubic and B in the paper's convention; the model converts at its boundary.
            _ => surge::model::MooreGreitzer3::from_greitzer_units(
                Cubic::new(m.psi_c0, m.h, m.w).map_err(|e| locate_error(src, e))?,
                l_c,
                m.b,
                mm,
                aa,
                1.0,
            )
            .map_err(|e| locate_error(src, e))?,
        };
        // model.ccv is γ_v of the drop φ|φ|/γ_v² in the paper's psi: √2 times MG's γ_v smaller.
        let mg = match m.ccv {
            Some(g) => mg
                .with_close_coupled_valve(g * std::f64::consts::SQRT_2)
                .map_err(|e| locate_error(src, e))?,
            None => mg,
        };
        let j0 = m.j0.unwrap_or(0.01);
        if !(j0 >= 0.0 && j0.is_finite()) {
            return Err(key_error(src, "model.j0", j0, "must be >= 0"));
        }
        Ok(Some(surge::sim::StallLoop {
            model: mg,
            disturbance: *target,
            tau_d: *tau,
            r: *r,
            valve: config.valve,
            reference_model: config.reference_model,
            measure: self.plant.measure,
            j0,
            t_end: config.t_end,
        }))
    }

    /// Check `[expect]` against the metrics; returns one line per failed expectation.
    pub fn check_expectations(&self, metrics: &serde_json::Value) -> Result<Vec<String>> {
        let mut failed = Vec::new();
        for (key, want) in &self.expect {
            let got = metrics.get(key).ok_or_else(|| {
                anyhow!(
                    "expect.{key}: no such metric (have: {})",
                    metrics
                        .as_object()
                        .map(|o| o.keys().cloned().collect::<Vec<_>>().join(", "))
                        .unwrap_or_default()
                )
            })?;
            match want {
                toml::Value::Boolean(b) => {
                    if got.as_bool() != Some(*b) {
                        failed.push(format!("{key} = {got}, expected {b}"));
                    }
                }
                toml::Value::Array(a) if a.len() == 2 => {
                    let num =
                        |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
                    let (Some(lo), Some(hi)) = (num(&a[0]), num(&a[1])) else {
                        bail!("expect.{key}: give [lo, hi] numbers")
                    };
                    match got.as_f64() {
                        Some(v) if v >= lo && v <= hi => {}
                        _ => failed.push(format!("{key} = {got}, expected in [{lo}, {hi}]")),
                    }
                }
                toml::Value::String(want) => {
                    if got.as_str() != Some(want.as_str()) {
                        failed.push(format!("{key} = {got}, expected \"{want}\""));
                    }
                }
                _ => bail!("expect.{key}: give [lo, hi], true/false or a \"text\""),
            }
        }
        Ok(failed)
    }
}

/// Read a UTF-8 text file of at most [`MAX_FILE_BYTES`], with errors naming it. The cap holds for
/// anything that reads like a file (`/dev/zero`, a pipe): at most one byte more than the limit is
/// read.
pub fn read_text(path: &Path) -> Result<String> {
    read_text_capped(path, MAX_FILE_BYTES, "scenario and sweep files")
}

/// Read a regular file of at most `cap` bytes as UTF-8 text; `what` names the limit in the
/// error. A FIFO, a device or a socket is refused (it could block or never end): give `-` for
/// stdin where a command reads it.
pub fn read_text_capped(path: &Path, cap: u64, what: &str) -> Result<String> {
    let meta =
        std::fs::metadata(path).with_context(|| format!("cannot read {}", path.display()))?;
    if meta.is_dir() {
        bail!("{} is a directory, not a file", path.display());
    }
    if !meta.is_file() {
        bail!(
            "{} is not a regular file (a FIFO, a device or a socket): inputs are read from regular files",
            path.display()
        );
    }
    let f = std::fs::File::open(path).with_context(|| format!("cannot read {}", path.display()))?;
    capped_text_of(f, &path.display().to_string(), cap, what)
}

/// Read a scenario from stdin (`surge run -`), capped like a file.
pub fn read_stdin() -> Result<String> {
    capped_text(std::io::stdin().lock(), "<stdin>")
}

fn capped_text(r: impl std::io::Read, name: &str) -> Result<String> {
    capped_text_of(r, name, MAX_FILE_BYTES, "scenario and sweep files")
}

fn capped_text_of(r: impl std::io::Read, name: &str, cap: u64, what: &str) -> Result<String> {
    use std::io::Read;
    let mut bytes = Vec::new();
    r.take(cap + 1)
        .read_to_end(&mut bytes)
        .with_context(|| format!("cannot read {name}"))?;
    if bytes.len() as u64 > cap {
        bail!("{name} is larger than {cap} bytes, the limit for {what}");
    }
    String::from_utf8(bytes).map_err(|e| {
        anyhow!(
            "{name} is not UTF-8 text (invalid byte at offset {})",
            e.utf8_error().valid_up_to()
        )
    })
}

/// `src` with the lines of the keys `sets` sets turned into comments.
pub fn without_set_keys(src: &str, sets: &[String]) -> String {
    let lines: Vec<usize> = sets
        .iter()
        .filter_map(|s| s.split_once('='))
        .filter_map(|(k, _)| line_of(src, k.trim()))
        .collect();
    if lines.is_empty() {
        return src.to_string();
    }
    src.lines()
        .enumerate()
        .map(|(i, l)| {
            if lines.contains(&(i + 1)) {
                "# (set on the command line)".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Set scenario keys from `KEY=VALUE` settings (the command line's `--set`): the key is a dotted
/// path (`valve.open_time`), the value a TOML value (`2.5`, `true`, `"1.8 s"`, `[0.1, 0.2]`) or,
/// where it is not one, a string (`1.8 s`). Tables on the way are made; what the key names is
/// then checked as any key of the file is.
///
/// ```
/// let mut v: toml::Value = toml::from_str("[valve]\ntau = 2.0\n").unwrap();
/// surge_scenario::apply_settings(&mut v, &["valve.tau=0.5".into(), "run.t_end=2 s".into()]).unwrap();
/// assert_eq!(v["valve"]["tau"].as_float(), Some(0.5));
/// assert_eq!(v["run"]["t_end"].as_str(), Some("2 s"));
/// assert!(surge_scenario::apply_settings(&mut v, &["valve.tau".into()]).is_err());
/// ```
pub fn apply_settings(value: &mut toml::Value, sets: &[String]) -> Result<()> {
    for set in sets {
        let Some((key, text)) = set.split_once('=') else {
            bail!(
                "--set {set}: expected KEY=VALUE, a scenario key's path and its value (e.g. --set valve.tau=2)"
            );
        };
        let key = key.trim();
        if key.is_empty() || key.split('.').any(|p| p.trim().is_empty()) {
            bail!("--set {set}: the key is not a dotted path (e.g. valve.open_time)");
        }
        let text = text.trim();
        let v = match format!("v = {text}").parse::<toml::Table>() {
            Ok(mut t) => t.remove("v").unwrap_or(toml::Value::String(text.into())),
            Err(_) => toml::Value::String(text.into()),
        };
        let parts: Vec<&str> = key.split('.').map(str::trim).collect();
        let mut cur = &mut *value;
        for (i, p) in parts.iter().enumerate() {
            let table = cur.as_table_mut().ok_or_else(|| {
                anyhow!(
                    "--set {set}: {} is a value, not a table",
                    parts[..i].join(".")
                )
            })?;
            if i + 1 == parts.len() {
                table.insert(p.to_string(), v);
                break;
            }
            cur = table
                .entry(p.to_string())
                .or_insert_with(|| toml::Value::Table(Default::default()));
        }
    }
    Ok(())
}

impl Scenario {
    /// Read a file (as [`Scenario::read`]) with `--set KEY=VALUE` settings applied; the text
    /// returned is the file's (its lines locate errors in the keys it holds), with the lines of
    /// the keys set blanked, so that an error in a set value names no line of the file.
    pub fn read_with(path: &Path, sets: &[String]) -> Result<(Scenario, String)> {
        let src = read_text(path)?;
        let scenario = Scenario::parse_with(&src, sets)
            .with_context(|| format!("scenario {}", path.display()))?;
        Ok((scenario, without_set_keys(&src, sets)))
    }

    /// Parse text (as [`Scenario::parse`]) with `--set KEY=VALUE` settings applied.
    pub fn parse_with(src: &str, sets: &[String]) -> Result<Scenario> {
        if sets.is_empty() {
            return Scenario::parse(src);
        }
        // The file as it is must be TOML; its errors keep their lines.
        Scenario::parse(src)?;
        let mut value = toml::Value::Table(src.parse::<toml::Table>()?);
        apply_settings(&mut value, sets)?;
        Scenario::from_value(value)
    }
}

/// Set a dotted numeric parameter in a scenario (for sweeps): round trip through TOML values, so
/// any numeric key of the schema can be varied and a misspelt one is an error.
pub fn with_parameter(base: &toml::Value, path: &str, value: f64) -> Result<toml::Value> {
    let mut v = base.clone();
    let mut cur = &mut v;
    let parts: Vec<&str> = path.split('.').collect();
    for (i, p) in parts.iter().enumerate() {
        let table = cur
            .as_table_mut()
            .ok_or_else(|| anyhow!("sweep parameter {path}: {p} is not a table"))?;
        if i + 1 == parts.len() {
            table.insert(p.to_string(), toml::Value::Float(value));
            return Ok(v);
        }
        cur = table
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(Default::default()));
    }
    Err(anyhow!("empty sweep parameter"))
}
