//! `run` (one scenario file) and `sweep` (a grid or Monte-Carlo sample over a base scenario).

use crate::cli::{RunArgs, SweepArgs};
use crate::output::{num, print, print_json, write_atomic};
use crate::plot::{BLUE, Figure, GREEN, GREY, Kind, ORANGE};
use crate::scenario::{Scenario, line_of, read_text, with_parameter};
use anyhow::{Context, Result, anyhow, bail};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::Deserialize;
use serde_json::json;
use std::collections::BTreeMap;
use std::fmt::Write;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use surge::sim::{LoopMetrics, LoopResponse, simulate_loop};

fn metrics_value(m: &LoopMetrics, run: &LoopResponse) -> serde_json::Value {
    json!({
        "final_y": m.final_y, "final_k": m.final_k, "k1": m.final_k[0], "k2": m.final_k[1], "k3": m.final_k[2],
        "min_y": m.min_y, "min_y_time": m.min_y_time,
        "min_y_after_line": m.min_y_after_line, "min_y_after_line_time": m.min_y_after_line_time,
        "time_below_surge_line": m.time_below_surge_line, "surge_line": m.surge_line,
        "settling_time": m.settling_time, "overshoot_percent": m.overshoot_percent, "ise": m.ise,
        "max_gain_change": m.max_gain_change, "valve_saturated_fraction": m.valve_saturated_fraction,
        "min_phi": m.min_phi, "min_phi_time": m.min_phi_time, "flow_reversal": m.flow_reversal,
        "surge_detected": m.surge_detected, "sustained_surge": m.sustained_surge,
        "surge_count": m.surge_count, "flow_reversal_count": m.flow_reversal_count,
        "first_surge_time": m.first_surge_time,
        "min_surge_margin": m.min_surge_margin, "min_surge_margin_api": m.min_surge_margin_api,
        "phi_oscillation_amplitude": m.phi_oscillation_amplitude, "phi_oscillation_period": m.phi_oscillation_period,
        "final_co": run.last.co, "final_u": run.last.u,
        "rhs_evals": run.stats.rhs_evals, "valve_switches": run.switches.len(),
        "faults": run.faults, "fault_count": run.faults.len(),
    })
}

/// The metrics of a run on a real machine in seconds and kg/s (model time is `omega_H t`).
fn physical_metrics(m: &surge::machine::Machine, r: &LoopMetrics, t_end: f64) -> serde_json::Value {
    let s = |xi: f64| m.model_time_to_seconds(xi);
    let kg = |phi: f64| m.phi_to_mass_flow(phi);
    json!({
        "t_end_s": s(t_end), "final_y_kg_s": kg(r.final_y), "min_y_kg_s": kg(r.min_y),
        "min_y_time_s": s(r.min_y_time), "min_phi_kg_s": kg(r.min_phi),
        "time_below_surge_line_s": s(r.time_below_surge_line), "surge_line_kg_s": kg(r.surge_line),
        "phi_oscillation_amplitude_kg_s": kg(r.phi_oscillation_amplitude),
        "phi_oscillation_period_s": r.phi_oscillation_period.map(s),
        "first_surge_time_s": r.first_surge_time.map(s),
    })
}

fn out_path(dir: &Option<PathBuf>, p: &str) -> PathBuf {
    match dir {
        Some(d) => d.join(p),
        None => PathBuf::from(p),
    }
}

/// How a case is run and reported (what `run` and `control` share).
pub struct RunOptions {
    /// Print JSON instead of the table.
    pub json: bool,
    /// Trajectory CSV (overrides `output.csv`).
    pub csv: Option<PathBuf>,
    /// Plot (overrides `output.plot`).
    pub plot: Option<PathBuf>,
    /// Directory for the scenario's own output files.
    pub out_dir: Option<PathBuf>,
    /// Allow very large outputs.
    pub force: bool,
}

/// The largest trajectory file written without `--force` (rows).
const MAX_ROWS: f64 = 2e7;

/// Stream the trajectory to `path` (atomically: a temporary file, then rename), every `every`-th
/// sample of spacing `dt`.
fn stream_trajectory_csv(
    path: &Path,
    run: &LoopResponse,
    case: &crate::scenario::Case,
    dt: f64,
    every: u64,
) -> Result<()> {
    use std::io::Write as _;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if !dir.is_dir() {
        bail!("output directory {} does not exist", dir.display());
    }
    let name = path
        .file_name()
        .with_context(|| format!("{} has no file name", path.display()))?;
    let tmp = dir.join(format!(
        ".{}.tmp-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| -> Result<()> {
        let f = std::fs::File::create(&tmp)
            .with_context(|| format!("cannot create {}", tmp.display()))?;
        let mut w = std::io::BufWriter::with_capacity(1 << 16, f);
        writeln!(w, "t,d,x,co,y,ym,u,k1,k2,k3,phi,psi")?;
        let mut i: u64 = 0;
        let mut io_err: Option<std::io::Error> = None;
        run.for_each_sample(&case.config, &case.controller, dt, |s| {
            let keep = i % every == 0;
            i += 1;
            if !keep || io_err.is_some() {
                return Ok(());
            }
            let row = [
                s.t, s.d, s.x, s.co, s.y, s.ym, s.u, s.k1, s.k2, s.k3, s.phi, s.psi,
            ];
            if let Some(v) = row.iter().find(|v| !v.is_finite()) {
                return Err(surge::SurgeError::NonFiniteState { t: s.t + 0.0 * v });
            }
            let line = row
                .iter()
                .map(|v| v.to_string())
                .collect::<Vec<_>>()
                .join(",");
            if let Err(e) = writeln!(w, "{line}") {
                io_err = Some(e);
            }
            Ok(())
        })?;
        if let Some(e) = io_err {
            return Err(anyhow!("cannot write {}: {e}", path.display()));
        }
        w.flush()?;
        w.get_ref().sync_all()?;
        std::fs::rename(&tmp, path).with_context(|| format!("cannot write {}", path.display()))?;
        Ok(())
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// The plot of one run: flows against time, with units.
fn run_figure(title: &str, samples: &[surge::sim::LoopSample], line: f64, machine: bool) -> Figure {
    let t_label = if machine {
        "time (model units: ω_H t)"
    } else {
        "time (s)"
    };
    Figure::new("run", title, t_label, "flow (non-dimensional, –)")
        .add(
            "measured flow y",
            samples.iter().map(|s| (s.t, s.y)).collect(),
            BLUE,
            Kind::Solid,
        )
        .add(
            "compressor flow φ",
            samples.iter().map(|s| (s.t, s.phi)).collect(),
            GREEN,
            Kind::Dashed,
        )
        .add(
            "upstream flow d",
            samples.iter().map(|s| (s.t, s.d)).collect(),
            GREY,
            Kind::Solid,
        )
        .add(
            "recycle flow co",
            samples.iter().map(|s| (s.t, s.co)).collect(),
            ORANGE,
            Kind::Solid,
        )
        .hline(line, "surge line")
}

pub fn run(a: RunArgs) -> Result<()> {
    let (scenario, src) = if a.file.as_os_str() == "-" {
        let src = crate::scenario::read_stdin()?;
        (Scenario::parse(&src).context("scenario <stdin>")?, src)
    } else {
        Scenario::read(&a.file)?
    };
    let dir = if a.file.as_os_str() == "-" {
        PathBuf::from(".")
    } else {
        a.file.parent().map(Path::to_path_buf).unwrap_or_default()
    };
    let mut scenario = scenario;
    if a.every.is_some() {
        scenario.output.every = a.every;
    }
    let opts = RunOptions {
        json: a.json,
        csv: a.csv.clone(),
        plot: a.plot.clone(),
        out_dir: a.out_dir.clone(),
        force: a.force,
    };
    let label = if a.file.as_os_str() == "-" {
        "<stdin>".to_string()
    } else {
        a.file.display().to_string()
    };
    execute_named(&scenario, &src, &dir, &opts, &label)
}

/// Run a scenario and return its case, the run and the JSON summary that `surge run --json`
/// prints (for library users: the Python package calls this).
pub fn run_scenario(
    scenario: &Scenario,
    src: &str,
    dir: &Path,
) -> Result<(crate::scenario::Case, LoopResponse, serde_json::Value)> {
    let case = scenario.to_case_in(src, dir)?;
    if case.stall.is_some() {
        bail!(
            "model.kind = \"mg3\": the 3-state loop is run by `surge run`, not through this entry point yet"
        );
    }
    let run = simulate_loop(&case.config, &case.controller)?;
    let metrics = metrics_value(&run.metrics, &run);
    let failed = scenario.check_expectations(&metrics)?;
    let mut summary = json!({
        "name": scenario.name, "controller": case.controller_name(),
        "metrics": metrics, "surge_events": run.surge_events, "expectations_failed": failed,
        "stats": run.stats, "warnings": case.warnings,
    });
    if let Some(m) = &case.machine {
        summary["machine"] = super::machine::machine_json(m);
        summary["physical"] = physical_metrics(m, &run.metrics, case.config.t_end);
    }
    Ok((case, run, summary))
}

/// The metric columns of a sweep row (the CSV's columns after the parameters).
pub fn sweep_columns() -> &'static [&'static str] {
    &SWEEP_COLUMNS
}

/// Run one case and report it: the same for `run` and `control`.
pub fn execute(scenario: &Scenario, src: &str, dir: &Path, opts: &RunOptions) -> Result<()> {
    execute_named(scenario, src, dir, opts, "surge control")
}

fn execute_named(
    scenario: &Scenario,
    src: &str,
    dir: &Path,
    opts: &RunOptions,
    label: &str,
) -> Result<()> {
    let context = if label.starts_with("surge ") {
        label.to_string()
    } else {
        format!("scenario {label}")
    };
    let case = scenario
        .to_case_in(src, dir)
        .with_context(|| context.clone())?;
    for w in &case.warnings {
        eprintln!("surge: warning: {w}");
    }
    if let Some(lp) = &case.stall {
        return execute_stall(scenario, &case, lp, opts, label, &context);
    }
    let dt = scenario.output.dt.unwrap_or(0.01);
    if !(dt > 0.0 && dt.is_finite()) {
        bail!(
            "invalid output.dt = {dt}{}: must be positive",
            line_of(src, "output.dt")
                .map(|l| format!(" (line {l})"))
                .unwrap_or_default()
        );
    }
    let every = scenario.output.every.unwrap_or(1);
    if every == 0 {
        bail!(
            "invalid output.every = 0{}: must be at least 1",
            line_of(src, "output.every")
                .map(|l| format!(" (line {l})"))
                .unwrap_or_default()
        );
    }
    let csv_path = opts.csv.clone().or_else(|| {
        scenario
            .output
            .csv
            .as_ref()
            .map(|p| out_path(&opts.out_dir, p))
    });
    let plot_path = opts.plot.clone().or_else(|| {
        scenario
            .output
            .plot
            .as_ref()
            .map(|p| out_path(&opts.out_dir, p))
    });
    // Refuse, before running, what would not fit.
    let rows = case.config.t_end / dt / every as f64;
    if csv_path.is_some() && rows > MAX_ROWS && !opts.force {
        bail!(
            "the CSV trajectory would have {rows:.3e} rows (about {:.0} GB; more than {MAX_ROWS:.0e}): raise output.dt (--output-dt), decimate with output.every (--every), or pass --force",
            rows * 200.0 / 1e9
        );
    }
    if plot_path.is_some() && case.config.t_end / dt > 2e6 {
        bail!(
            "the plot would draw {:.3e} points: raise output.dt (--output-dt) to at least {}",
            case.config.t_end / dt,
            case.config.t_end / 2e6
        );
    }
    let run = simulate_loop(&case.config, &case.controller)
        .with_context(|| format!("running {label}"))?;
    let metrics = metrics_value(&run.metrics, &run);
    let failed = scenario
        .check_expectations(&metrics)
        .with_context(|| context.clone())?;
    if let Some(path) = &csv_path {
        stream_trajectory_csv(path, &run, &case, dt, every)?;
        eprintln!("wrote {}", path.display());
    }
    if let Some(path) = &plot_path {
        let samples = run.sample(&case.config, &case.controller, dt)?;
        let name = scenario.name.clone().unwrap_or_else(|| label.to_string());
        let fig = run_figure(
            &format!("{name} ({})", case.controller_name()),
            &samples,
            run.metrics.surge_line,
            case.machine.is_some(),
        );
        crate::plot::write_figure(&fig, path)?;
        eprintln!("wrote {}", path.display());
    }
    let mut summary = json!({
        "scenario": label, "name": scenario.name, "controller": case.controller_name(),
        "metrics": metrics, "surge_events": run.surge_events, "expectations_failed": failed,
        "stats": run.stats,
    });
    if let Some(m) = &case.machine {
        summary["machine"] = super::machine::machine_json(m);
        summary["physical"] = physical_metrics(m, &run.metrics, case.config.t_end);
    }
    if let Some(p) = &scenario.output.json {
        let mut text = serde_json::to_string_pretty(&summary)?;
        text.push('\n');
        write_atomic(&out_path(&opts.out_dir, p), text.as_bytes())?;
    }
    if opts.json {
        print_json(&summary)?;
    } else {
        print(&summary_text(scenario, &case, &run, &failed, label)?)?;
    }
    if !failed.is_empty() {
        return Err(crate::output::CheckFailed(format!(
            "{} expectation(s) of {label} not met: {}",
            failed.len(),
            failed.join("; ")
        ))
        .into());
    }
    Ok(())
}

/// A `model.kind = "mg3"` case: the loop around the 3-state model.
fn execute_stall(
    scenario: &Scenario,
    case: &crate::scenario::Case,
    lp: &surge::sim::StallLoop,
    opts: &RunOptions,
    label: &str,
    context: &str,
) -> Result<()> {
    if opts.csv.is_some()
        || opts.plot.is_some()
        || scenario.output.csv.is_some()
        || scenario.output.plot.is_some()
        || scenario.output.every.is_some()
        || scenario.output.dt.is_some()
    {
        bail!(
            "{context}: trajectories and plots of the 3-state loop are not written yet (remove output.csv/plot/dt/every, --csv, --plot)"
        );
    }
    let r = surge::sim::run_stall_loop(lp, &case.controller)
        .with_context(|| format!("running {label}"))?;
    let metrics = json!({
        "end_state": r.state, "final_y": r.final_y, "final_co": r.final_co,
        "final_phi": r.last[0], "final_psi": r.last[1], "final_j": r.last[2],
        "phi_amplitude": r.phi_amplitude, "j_mean": r.j_mean,
        "rotating_stall": matches!(r.state, surge::analysis::EndState::RotatingStall | surge::analysis::EndState::SurgeAndStall),
        "surge_detected": matches!(r.state, surge::analysis::EndState::Surge | surge::analysis::EndState::SurgeAndStall),
    });
    let failed = scenario
        .check_expectations(&metrics)
        .with_context(|| context.to_string())?;
    let summary = json!({"scenario": label, "name": scenario.name, "model": "mg3", "controller": case.controller_name(), "metrics": metrics, "expectations_failed": failed});
    if let Some(p) = &scenario.output.json {
        write_atomic(
            &out_path(&opts.out_dir, p),
            (serde_json::to_string_pretty(&summary)? + "\n").as_bytes(),
        )?;
    }
    if opts.json {
        print_json(&summary)?;
    } else {
        let mut s = String::new();
        writeln!(
            s,
            "{} — 3-state model, {} controller, t = 0..{}",
            scenario.name.as_deref().unwrap_or(label),
            case.controller_name(),
            num(lp.t_end)
        )?;
        writeln!(
            s,
            "end state            {}   (last third: flow amplitude {}, mean J {})",
            r.state.as_str(),
            num(r.phi_amplitude),
            num(r.j_mean)
        )?;
        writeln!(
            s,
            "final                y = {}   (phi, psi, J) = ({}, {}, {})   recycle flow {}",
            num(r.final_y),
            num(r.last[0]),
            num(r.last[1]),
            num(r.last[2]),
            num(r.final_co)
        )?;
        if !scenario.expect.is_empty() {
            if failed.is_empty() {
                writeln!(s, "expectations: all {} met", scenario.expect.len())?;
            } else {
                for f in &failed {
                    writeln!(s, "expectation FAILED: {f}")?;
                }
            }
        }
        print(&s)?;
    }
    if !failed.is_empty() {
        return Err(crate::output::CheckFailed(format!(
            "{} expectation(s) of {label} not met: {}",
            failed.len(),
            failed.join("; ")
        ))
        .into());
    }
    Ok(())
}

fn summary_text(
    scenario: &Scenario,
    case: &crate::scenario::Case,
    run: &LoopResponse,
    failed: &[String],
    label: &str,
) -> Result<String> {
    let m = &run.metrics;
    let cfg = &case.config;
    let mut s = String::new();
    writeln!(
        s,
        "{} — {} controller, t = 0..{}",
        scenario.name.as_deref().unwrap_or(label),
        case.controller_name(),
        num(cfg.t_end)
    )?;
    writeln!(
        s,
        "final y              {}   (r = {}, error {})",
        num(m.final_y),
        num(scenario.reference.r),
        num(scenario.reference.r - m.final_y)
    )?;
    writeln!(
        s,
        "min y                {} at t = {}",
        num(m.min_y),
        num(m.min_y_time)
    )?;
    writeln!(
        s,
        "below surge line     {} s   (line {})",
        num(m.time_below_surge_line),
        num(m.surge_line)
    )?;
    match m.settling_time {
        Some(t) => writeln!(s, "2 % settling time    {}", num(t))?,
        None => writeln!(s, "2 % settling time    not settled by the end")?,
    }
    writeln!(
        s,
        "overshoot            {} %   ISE of r - y {}",
        num(m.overshoot_percent),
        num(m.ise)
    )?;
    writeln!(
        s,
        "gains at the end     k = ({}, {}, {})   largest change {}",
        num(m.final_k[0]),
        num(m.final_k[1]),
        num(m.final_k[2]),
        num(m.max_gain_change)
    )?;
    writeln!(
        s,
        "valve saturated      {} % of the time, {} switches located",
        num(100.0 * m.valve_saturated_fraction),
        run.switches.len()
    )?;
    writeln!(
        s,
        "compressor flow      min {} at t = {}   surge margin (φ-φs)/φs {:.2} %",
        num(m.min_phi),
        num(m.min_phi_time),
        100.0 * m.min_surge_margin
    )?;
    writeln!(
        s,
        "surge                {}   ({} fall(s) through the surge line{}, {} flow reversal(s); oscillation amplitude {} over the last third{})",
        if m.surge_detected { "DETECTED" } else { "no" },
        m.surge_count,
        m.first_surge_time
            .map(|t| format!(", first at t = {}", num(t)))
            .unwrap_or_default(),
        m.flow_reversal_count,
        num(m.phi_oscillation_amplitude),
        m.phi_oscillation_period
            .map(|p| format!(", period {}", num(p)))
            .unwrap_or_default()
    )?;
    if let Some(mach) = &case.machine {
        writeln!(
            s,
            "machine              B = {}, 1 time unit = {} s, φ = 1 is {} kg/s: final y {} kg/s, min φ {} kg/s",
            num(mach.b()),
            num(mach.time_scale()),
            num(mach.reference_flow()),
            num(mach.phi_to_mass_flow(m.final_y)),
            num(mach.phi_to_mass_flow(m.min_phi))
        )?;
    }
    for f in &run.faults {
        writeln!(s, "FAULT at t = {}: {:?}", num(f.t), f.cause)?;
    }
    writeln!(
        s,
        "solver               {} RHS evaluations, {} steps ({} rejected)",
        run.stats.rhs_evals, run.stats.accepted_steps, run.stats.rejected_steps
    )?;
    if !scenario.expect.is_empty() {
        if failed.is_empty() {
            writeln!(s, "expectations: all {} met", scenario.expect.len())?;
        } else {
            for f in failed {
                writeln!(s, "expectation FAILED: {f}")?;
            }
        }
    }
    Ok(s)
}

impl crate::scenario::Case {
    /// The controller's name (`pd`, `pid`, `mras`, `none`).
    pub fn controller_name(&self) -> &'static str {
        use surge::control::Controller;
        self.controller.name()
    }
}

/// A grid axis: a list of values, or an evenly spaced range.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(untagged)]
pub(crate) enum GridSpec {
    /// The values, e.g. `[0.3, 0.35, 0.4]`.
    List(Vec<f64>),
    /// `{ from = 0.3, to = 0.6, points = 7 }`.
    Range(RangeSpec),
}

/// An evenly spaced range, ends included.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub(crate) struct RangeSpec {
    /// First value.
    from: f64,
    /// Last value.
    to: f64,
    /// Number of values (at least 2).
    points: usize,
}

/// The distribution of one Monte-Carlo parameter: exactly one of `uniform` or `normal`.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub(crate) struct Dist {
    /// `[lo, hi]`.
    #[serde(default)]
    uniform: Option<[f64; 2]>,
    /// `[mean, standard deviation]`.
    #[serde(default)]
    normal: Option<[f64; 2]>,
}

/// A seeded Monte-Carlo sample of the base scenario's parameters.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub(crate) struct RandomSpec {
    /// Seed (the same seed gives the same cases on any machine and thread count).
    seed: u64,
    /// Number of cases.
    samples: usize,
    /// Parameter (dotted scenario key, e.g. `"controller.gamma"`) → distribution.
    parameters: BTreeMap<String, Dist>,
}

/// `[output]` of a sweep file.
#[derive(Debug, Clone, Default, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub(crate) struct SweepOutput {
    /// One CSV row per case.
    #[serde(default)]
    csv: Option<String>,
    /// All rows as JSON.
    #[serde(default)]
    json: Option<String>,
}

/// A sweep file: a base scenario varied over a grid (every combination) or a random sample.
#[derive(Debug, Clone, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub(crate) struct SweepFile {
    /// The base scenario file, relative to the sweep file.
    base: String,
    /// Parameter (dotted scenario key, e.g. `"disturbance.target"`) → values.
    #[serde(default)]
    grid: BTreeMap<String, GridSpec>,
    /// A seeded Monte-Carlo sample instead of (or besides) the grid.
    #[serde(default)]
    random: Option<RandomSpec>,
    /// Outputs.
    #[serde(default)]
    output: SweepOutput,
}

/// SplitMix64: a tiny, well-mixed generator; one stream per (seed, case, parameter).
fn splitmix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = x;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn unit(seed: u64, case: u64, param: u64, k: u64) -> f64 {
    let r = splitmix(splitmix(splitmix(seed ^ 0xA5A5) ^ case) ^ (param << 8 | k));
    ((r >> 11) as f64 + 0.5) / (1u64 << 53) as f64
}

/// The cases: one list of `(parameter, value)` per case.
fn cases(src: &str, s: &SweepFile, force: bool) -> Result<(Vec<String>, Vec<Vec<f64>>)> {
    let limit = |n: f64| -> Result<()> {
        if n > 1e8 {
            bail!("the sweep has {n:.3e} cases; more than 1e8 is refused");
        }
        if n > 1e7 && !force {
            bail!("the sweep has {n:.3e} cases (more than 1e7); pass --force to run it");
        }
        Ok(())
    };
    match (&s.random, s.grid.is_empty()) {
        (Some(_), false) => bail!("a sweep has either [grid] or [random], not both"),
        (None, true) => bail!("the sweep has no [grid] and no [random] section: nothing to vary"),
        (None, false) => {
            let names: Vec<String> = s.grid.keys().cloned().collect();
            let mut axes = Vec::new();
            for (name, spec) in &s.grid {
                let values = match spec {
                    GridSpec::List(v) => v.clone(),
                    GridSpec::Range(r) => {
                        if r.points < 2 || r.points > 10_000_000 {
                            bail!(
                                "grid.{name}.points = {}{}: must be between 2 and 1e7",
                                r.points,
                                line_of(src, &format!("grid.{name}"))
                                    .map(|l| format!(" (line {l})"))
                                    .unwrap_or_default()
                            );
                        }
                        (0..r.points)
                            .map(|i| r.from + (r.to - r.from) * i as f64 / (r.points - 1) as f64)
                            .collect()
                    }
                };
                if values.is_empty() {
                    bail!("grid.{name} is empty");
                }
                if let Some(v) = values.iter().find(|v| !v.is_finite()) {
                    bail!("grid.{name} has a non-finite value {v}");
                }
                axes.push(values);
            }
            limit(axes.iter().map(|a| a.len() as f64).product())?;
            let mut out: Vec<Vec<f64>> = vec![vec![]];
            for axis in &axes {
                out = out
                    .into_iter()
                    .flat_map(|c| {
                        axis.iter().map(move |v| {
                            let mut c = c.clone();
                            c.push(*v);
                            c
                        })
                    })
                    .collect();
            }
            Ok((names, out))
        }
        (Some(r), true) => {
            if r.samples == 0 {
                bail!("random.samples must be at least 1");
            }
            limit(r.samples as f64)?;
            let names: Vec<String> = r.parameters.keys().cloned().collect();
            let mut out = Vec::with_capacity(r.samples.min(10_000_000));
            for i in 0..r.samples as u64 {
                let mut row = Vec::with_capacity(names.len());
                for (j, (name, d)) in r.parameters.iter().enumerate() {
                    let v = match (d.uniform, d.normal) {
                        (Some([a, b]), None) => a + (b - a) * unit(r.seed, i, j as u64, 0),
                        (None, Some([mu, sigma])) => {
                            let (u1, u2) =
                                (unit(r.seed, i, j as u64, 0), unit(r.seed, i, j as u64, 1));
                            mu + sigma
                                * (-2.0 * u1.ln()).sqrt()
                                * (2.0 * std::f64::consts::PI * u2).cos()
                        }
                        _ => bail!(
                            "random.parameters.{name}: give exactly one of uniform = [lo, hi] or normal = [mean, sd]"
                        ),
                    };
                    row.push(v);
                }
                out.push(row);
            }
            Ok((names, out))
        }
    }
}

/// Outcome of one sweep case.
pub struct CaseResult {
    /// The case's index in the whole sweep (a shard keeps the global index).
    pub index: usize,
    /// Parameter values.
    pub params: Vec<f64>,
    /// Metrics, or the error.
    pub outcome: std::result::Result<serde_json::Value, String>,
}

/// Run every case on `threads` threads (0: all). Results are in case order, independent of the
/// thread count; `first` is the global index of `cases[0]` (a shard's offset).
pub fn run_sweep(
    base: &toml::Value,
    base_dir: &Path,
    names: &[String],
    cases: &[Vec<f64>],
    first: usize,
    threads: usize,
    progress: &ProgressBar,
) -> Result<Vec<CaseResult>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let one = |(k, params): (usize, &Vec<f64>)| -> CaseResult {
        let outcome = (|| -> Result<serde_json::Value> {
            let mut v = base.clone();
            for (n, x) in names.iter().zip(params) {
                v = with_parameter(&v, n, *x)?;
            }
            let s: Scenario = v
                .try_into()
                .map_err(|e: toml::de::Error| anyhow!("{}", e.to_string().trim_end()))?;
            let case = s.to_case_in("", base_dir)?;
            let run = simulate_loop(&case.config, &case.controller)?;
            Ok(metrics_value(&run.metrics, &run))
        })()
        .map_err(|e| format!("{e:#}"));
        progress.inc(1);
        CaseResult {
            index: first + k,
            params: params.clone(),
            outcome,
        }
    };
    Ok(pool.install(|| {
        cases
            .par_iter()
            .enumerate()
            .with_min_len(8)
            .map(one)
            .collect()
    }))
}

const SWEEP_COLUMNS: [&str; 21] = [
    "final_y",
    "min_y",
    "min_y_time",
    "time_below_surge_line",
    "settling_time",
    "overshoot_percent",
    "ise",
    "max_gain_change",
    "valve_saturated_fraction",
    "min_phi",
    "surge_detected",
    "surge_count",
    "flow_reversal_count",
    "first_surge_time",
    "min_surge_margin",
    "min_surge_margin_api",
    "phi_oscillation_amplitude",
    "k1",
    "k2",
    "k3",
    "final_co",
];

/// The sweep as CSV text (empty fields for missing values, never NaN).
pub fn sweep_csv(names: &[String], results: &[CaseResult]) -> String {
    let mut out = String::from("case");
    for n in names {
        out.push(',');
        out.push_str(n);
    }
    for c in SWEEP_COLUMNS {
        out.push(',');
        out.push_str(c);
    }
    out.push_str(",error\n");
    for r in results {
        out.push_str(&r.index.to_string());
        for p in &r.params {
            out.push_str(&format!(",{p}"));
        }
        match &r.outcome {
            Ok(m) => {
                for c in SWEEP_COLUMNS {
                    let v = &m[c];
                    out.push(',');
                    match v {
                        serde_json::Value::Bool(b) => out.push_str(if *b { "1" } else { "0" }),
                        serde_json::Value::Number(n) => out.push_str(&n.to_string()),
                        _ => {}
                    }
                }
                out.push_str(",\n");
            }
            Err(e) => {
                for _ in SWEEP_COLUMNS {
                    out.push(',');
                }
                out.push_str(&format!(",\"{}\"\n", e.replace('"', "'")));
            }
        }
    }
    out
}

/// The cases of shard `k` of `n` (1-based): a contiguous block, the same on every machine.
///
/// ```
/// let (a, b) = surge_cli::commands::scenario::shard_range(10, 2, 3);
/// assert_eq!((a, b), (3, 6));
/// ```
pub fn shard_range(total: usize, k: usize, n: usize) -> (usize, usize) {
    (total * (k - 1) / n, total * k / n)
}

/// `surge sweep merge OUT.csv PARTS...`: the shards' CSV files joined, rows in case order, into
/// the file a single run writes (byte for byte).
pub fn merge(out: &Path, parts: &[PathBuf], cases: Option<usize>) -> Result<()> {
    if parts.is_empty() {
        bail!(
            "sweep merge: give the shards' CSV files after {}",
            out.display()
        );
    }
    let mut header: Option<String> = None;
    let mut rows: Vec<(usize, String)> = Vec::new();
    for p in parts {
        let text = read_text(p).with_context(|| format!("sweep merge: shard {}", p.display()))?;
        let mut lines = text.lines();
        let h = lines
            .next()
            .with_context(|| format!("sweep merge: {} is empty", p.display()))?;
        if !h.starts_with("case,") {
            bail!(
                "sweep merge: {} is not a sweep CSV (its header does not start with 'case,')",
                p.display()
            );
        }
        match &header {
            None => header = Some(h.to_string()),
            Some(first) if first != h => bail!(
                "sweep merge: {} has other columns than {} (a shard of another sweep?)",
                p.display(),
                parts[0].display()
            ),
            _ => {}
        }
        for (i, l) in lines.enumerate() {
            let idx: usize = l
                .split(',')
                .next()
                .and_then(|c| c.parse().ok())
                .with_context(|| {
                    format!(
                        "sweep merge: {} line {}: no case number",
                        p.display(),
                        i + 2
                    )
                })?;
            rows.push((idx, l.to_string()));
        }
    }
    rows.sort_by_key(|r| r.0);
    for (i, r) in rows.iter().enumerate() {
        if r.0 != i {
            bail!(
                "sweep merge: case {} is {} (a shard missing or given twice)",
                i,
                if r.0 > i { "missing" } else { "there twice" }
            );
        }
    }
    if let Some(n) = cases {
        if rows.len() != n {
            bail!(
                "sweep merge: {} cases in the shards, {n} expected (a shard missing?)",
                rows.len()
            );
        }
    }
    let mut text = header.unwrap_or_default();
    text.push('\n');
    for (_, r) in &rows {
        text.push_str(r);
        text.push('\n');
    }
    write_atomic(out, text.as_bytes())?;
    eprintln!(
        "wrote {} ({} cases from {} shards)",
        out.display(),
        rows.len(),
        parts.len()
    );
    Ok(())
}

pub fn sweep(a: SweepArgs) -> Result<()> {
    if let Some(crate::cli::SweepCommand::Merge(m)) = &a.command {
        return merge(&m.out, &m.parts, m.cases);
    }
    let Some(file) = a.file.clone() else {
        bail!("give the sweep file: surge sweep FILE (or surge sweep merge OUT.csv PARTS...)");
    };
    let a = SweepArgs {
        file: Some(file),
        ..a
    };
    let file = a.file.clone().unwrap_or_default();
    let src = read_text(&file)?;
    if src.trim().is_empty() {
        bail!(
            "sweep {} is empty: it needs base = \"scenario.toml\" and a [grid] or [random] section",
            file.display()
        );
    }
    let spec: SweepFile = toml::from_str(&src)
        .map_err(|e| anyhow!("sweep {}: {}", file.display(), e.to_string().trim_end()))?;
    let dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
    let base_path = dir.join(&spec.base);
    let base_src = read_text(&base_path).with_context(|| {
        format!(
            "sweep {}: base (line {})",
            file.display(),
            line_of(&src, "base").unwrap_or(1)
        )
    })?;
    // The base must be a valid scenario by itself.
    let base_scenario = Scenario::parse(&base_src)
        .with_context(|| format!("base scenario {}", base_path.display()))?;
    let base_dir = base_path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    base_scenario
        .to_case_in(&base_src, &base_dir)
        .with_context(|| format!("base scenario {}", base_path.display()))?;
    let base: toml::Value = toml::from_str(&base_src)
        .map_err(|e| anyhow!("base scenario {}: {e}", base_path.display()))?;
    let (names, cases) =
        cases(&src, &spec, a.force).with_context(|| format!("sweep {}", file.display()))?;
    if base_scenario.model.kind == crate::scenario::ModelKindKey::Mg3 {
        bail!(
            "sweep {}: sweeps over 3-state (model.kind = \"mg3\") scenarios are not supported yet",
            file.display()
        );
    }
    // A parameter the machine or the map sets would be overwritten: refuse it.
    for n in &names {
        let by_machine = base_scenario.machine.is_some() && n == "model.B";
        let by_map = base_scenario.map.is_some()
            && ["model.psi_c0", "model.H", "model.W"].contains(&n.as_str());
        if by_machine || by_map {
            bail!(
                "sweep {}: parameter {n} is set by the base's [{}]; vary the machine or the map instead",
                file.display(),
                if by_machine { "machine" } else { "map" }
            );
        }
    }
    // Fail early on a parameter that is not in the schema.
    if let Some(first) = cases.first() {
        let mut v = base.clone();
        for (n, x) in names.iter().zip(first) {
            v = with_parameter(&v, n, *x)?;
        }
        let _: Scenario = v.try_into().map_err(|e: toml::de::Error| {
            anyhow!(
                "sweep {}: parameter not in the scenario schema: {}",
                file.display(),
                e.to_string().trim_end()
            )
        })?;
    }
    let progress = if std::io::stderr().is_terminal() {
        let pb = ProgressBar::new(cases.len() as u64);
        pb.set_style(
            ProgressStyle::with_template(
                "{bar:40} {pos}/{len} cases  {elapsed_precise} (eta {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        pb
    } else {
        ProgressBar::hidden()
    };
    let total = cases.len();
    let (lo, hi) = match a.shard {
        Some((k, n)) => shard_range(total, k, n),
        None => (0, total),
    };
    let cases = &cases[lo..hi];
    let start = std::time::Instant::now();
    let results = run_sweep(&base, &base_dir, &names, cases, lo, a.threads, &progress)?;
    progress.finish_and_clear();
    let elapsed = start.elapsed().as_secs_f64();
    let failed = results.iter().filter(|r| r.outcome.is_err()).count();
    let csv_path = a
        .csv
        .clone()
        .or_else(|| spec.output.csv.as_ref().map(|p| out_path(&a.out_dir, p)));
    if let Some(p) = &csv_path {
        write_atomic(p, sweep_csv(&names, &results).as_bytes())?;
    }
    let rows: Vec<serde_json::Value> = results
        .iter()
        .map(|r| {
            let params: serde_json::Map<String, serde_json::Value> = names
                .iter()
                .zip(&r.params)
                .map(|(n, v)| (n.clone(), json!(v)))
                .collect();
            match &r.outcome {
                Ok(m) => json!({"parameters": params, "metrics": m}),
                Err(e) => json!({"parameters": params, "error": e}),
            }
        })
        .collect();
    let summary = json!({"sweep": file.display().to_string(), "cases": results.len(), "failed": failed, "seconds": elapsed, "parameters": names, "rows": rows});
    if let Some(p) = &spec.output.json {
        write_atomic(
            &out_path(&a.out_dir, p),
            (serde_json::to_string_pretty(&summary)? + "\n").as_bytes(),
        )?;
    }
    if a.json {
        return print_json(&summary);
    }
    let mut s = String::new();
    writeln!(
        s,
        "{} cases over {} in {:.3} s ({} failed)",
        results.len(),
        names.join(", "),
        elapsed,
        failed
    )?;
    let show = results.len().min(12);
    writeln!(
        s,
        "{}  {:>10} {:>10} {:>10} {:>8}",
        names
            .iter()
            .map(|n| format!("{n:>18}"))
            .collect::<Vec<_>>()
            .join(" "),
        "final y",
        "min y",
        "ISE",
        "surge"
    )?;
    for r in results.iter().take(show) {
        let p: Vec<String> = r
            .params
            .iter()
            .map(|v| format!("{:>18}", num(*v)))
            .collect();
        match &r.outcome {
            Ok(m) => writeln!(
                s,
                "{}  {:>10} {:>10} {:>10} {:>8}",
                p.join(" "),
                num(m["final_y"].as_f64().unwrap_or(0.0)),
                num(m["min_y"].as_f64().unwrap_or(0.0)),
                num(m["ise"].as_f64().unwrap_or(0.0)),
                if m["surge_detected"].as_bool().unwrap_or(false) {
                    "yes"
                } else {
                    "no"
                }
            )?,
            Err(e) => writeln!(s, "{}  error: {e}", p.join(" "))?,
        }
    }
    if results.len() > show {
        writeln!(
            s,
            "... ({} more; --csv FILE or --json for all)",
            results.len() - show
        )?;
    }
    if let Some(p) = csv_path {
        writeln!(s, "wrote {}", p.display())?;
    }
    print(&s)
}
