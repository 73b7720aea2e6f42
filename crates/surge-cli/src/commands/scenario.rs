//! `run`: one scenario file (or `control`'s flags), run and reported.

use crate::cli::RunArgs;
use crate::output::{num, print, print_json, write_atomic};
use crate::plot::{BLUE, Figure, GREEN, GREY, Kind, ORANGE};
use crate::scenario::{Scenario, line_of};
use anyhow::{Context, Result, bail};
use serde_json::json;
use std::fmt::Write;
use std::path::{Path, PathBuf};
use surge::sim::{LoopMetrics, LoopResponse, simulate_loop};

pub(super) fn metrics_value(m: &LoopMetrics, run: &LoopResponse) -> serde_json::Value {
    json!({
        "final_y": m.final_y, "final_k": m.final_k, "k1": m.final_k[0], "k2": m.final_k[1], "k3": m.final_k[2],
        "min_y": m.min_y, "min_y_time": m.min_y_time,
        "min_y_after_line": m.min_y_after_line, "min_y_after_line_time": m.min_y_after_line_time,
        "time_below_surge_line": m.time_below_surge_line, "surge_line": m.surge_line,
        "settling_time": m.settling_time, "overshoot_percent": m.overshoot_percent, "ise": m.ise,
        "max_gain_change": m.max_gain_change, "valve_saturated_fraction": m.valve_saturated_fraction,
        "min_phi": m.min_phi, "min_phi_time": m.min_phi_time, "flow_reversal": m.flow_reversal,
        "surge": m.surge_detected, "surge_events": m.detector_events,
        "sll_excursion": m.min_surge_margin < 0.0, "sll_excursion_count": m.surge_count,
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

/// The anti-surge layer's metrics of a run (where the case has lines on the map), merged into
/// the run's metrics: the detector's surges, margins from the SLL and the SCL, the speed.
pub(super) fn add_antisurge_metrics(
    metrics: &mut serde_json::Value,
    case: &crate::scenario::Case,
    run: &LoopResponse,
) -> Result<Option<surge::sim::AntiSurgeMetrics>> {
    let am = match &case.lines {
        Some(l) => Some(surge::sim::AntiSurgeMetrics::of(run, l, ANTISURGE_POINTS)?),
        None => None,
    };
    add_antisurge_metrics_of(metrics, case, run, am)
}

/// [`add_antisurge_metrics`] with the metrics on the map already read.
pub(super) fn add_antisurge_metrics_of(
    metrics: &mut serde_json::Value,
    case: &crate::scenario::Case,
    run: &LoopResponse,
    am: Option<surge::sim::AntiSurgeMetrics>,
) -> Result<Option<surge::sim::AntiSurgeMetrics>> {
    metrics["detected_surges"] = json!(run.detections.len());
    metrics["first_detection_time"] = json!(run.detections.first().map(|d| d.t));
    metrics["latched"] = json!(run.latched_at.is_some());
    metrics["latched_at"] = json!(run.latched_at);
    let (Some(lines), Some(am)) = (&case.lines, am) else {
        return Ok(None);
    };
    metrics["min_sll_margin"] = json!(am.min_sll_margin);
    metrics["sll_excursion"] = json!(am.min_sll_margin < 0.0);
    metrics["min_sll_margin_time"] = json!(am.min_sll_margin_time);
    metrics["min_dev"] = json!(am.min_dev);
    metrics["min_dev_time"] = json!(am.min_dev_time);
    metrics["min_speed"] = json!(am.min_speed);
    metrics["final_speed"] = json!(am.final_speed);
    metrics["scl_margin_final"] = json!(lines.control_margin(run.detections.len() as u32));
    if let surge::control::AnyController::AntiSurge(_) = &case.controller {
        metrics["recycle_trips"] = json!(surge::control::AntiSurgePi::trips(
            &run.final_controller_state()
        ));
    }
    Ok(Some(am))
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

/// Where a scenario's own output (`output.csv = "..."`) goes: a relative path inside
/// `--out-dir` (or the current directory). An absolute path or one that climbs out with `..` is
/// refused; such a place is given on the command line (`--csv`, `--plot`) instead.
///
/// ```
/// use surge_cli::commands::scenario::out_path;
/// assert!(out_path(&None, "output.csv", "runs/a.csv").is_ok());
/// assert!(out_path(&None, "output.csv", "/etc/a.csv").is_err());
/// assert!(out_path(&Some("out".into()), "output.json", "../a.json").is_err());
/// ```
pub fn out_path(dir: &Option<PathBuf>, key: &str, p: &str) -> Result<PathBuf> {
    let rel = Path::new(p);
    if rel.is_absolute()
        || rel
            .components()
            .any(|c| matches!(c, std::path::Component::ParentDir))
    {
        bail!(
            "{key} = {p:?}: a scenario's outputs stay inside --out-dir (or the current directory); give a path outside it on the command line (--csv, --plot)"
        );
    }
    Ok(match dir {
        Some(d) => d.join(p),
        None => PathBuf::from(p),
    })
}

/// Check every output of a run before anything runs or is written: each can be written (its
/// directory exists, it is not a directory), a plot ends in `.svg`/`.png`, no two outputs are
/// the same file, and none is one of the inputs.
pub fn check_outputs(outputs: &[(&str, &Path)], inputs: &[&Path]) -> Result<()> {
    let mut seen: Vec<(&str, crate::output::OutputTarget)> = Vec::new();
    for (what, p) in outputs {
        let target = crate::output::output_target(p).with_context(|| what.to_string())?;
        if *what == "plot" {
            crate::plot::check_plot_path(p)?;
        }
        crate::output::refuse_input(p, inputs)?;
        if let crate::output::OutputTarget::Regular(_) = &target {
            if let Some((other, _)) = seen.iter().find(|(_, t)| *t == target) {
                bail!(
                    "the {what} and the {other} outputs are the same file {}",
                    p.display()
                );
            }
        }
        seen.push((what, target));
    }
    Ok(())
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
    /// The files the run reads (the scenario file): never written over.
    pub inputs: Vec<PathBuf>,
}

/// The largest trajectory file written without `--force` (rows).
const MAX_ROWS: f64 = 2e7;

/// The trajectory CSV written as the run goes: every `every`-th sample of spacing `dt`, to an
/// [`OutputFile`](crate::output::OutputFile) (a regular file appears only when complete).
///
/// Columns: the loop's signals in model units `t,d,x,co,y,ym,u,k1,k2,k3,phi,psi,n` (`n` the rotor
/// speed, 1 = design); with lines on the map the surge-limit and control-line flows at the
/// current head and the deviation from the control line, `sll_phi,scl_phi,dev`; with a machine
/// the same run in SI, `t_s,d_kg_s,co_kg_s,y_kg_s,phi_kg_s,pr` and `speed_rpm` where the design
/// speed is known.
struct TrajectoryCsv {
    out: crate::output::OutputFile,
    dt: f64,
    every: u64,
    i: u64,
    io_error: Option<std::io::Error>,
    streamed: bool,
    columns: CsvColumns,
    /// The detector's surge times (they shift the control line).
    detections: Vec<f64>,
}

/// The signals of a run's trajectory, by name: the loop's, the lines on the map's and the SI
/// ones (what the CSV's columns and Python's `Run` carry).
#[derive(Clone, Default)]
pub struct CsvColumns {
    /// The lines on the map (the SLL, SCL and DEV columns).
    pub lines: Option<std::sync::Arc<surge::control::SurgeLines>>,
    /// The machine (the SI columns).
    pub machine: Option<surge::machine::Machine>,
    /// Its design speed [rpm] (the `speed_rpm` column).
    pub rpm: Option<f64>,
}

impl CsvColumns {
    /// The columns of a case.
    pub fn of(case: &crate::scenario::Case) -> CsvColumns {
        CsvColumns {
            lines: case.lines.clone(),
            machine: case.machine,
            rpm: case.design_rpm,
        }
    }

    /// The header line (without its newline).
    pub fn header(&self) -> String {
        let mut h = String::from("t,d,x,co,y,ym,u,k1,k2,k3,phi,psi,n");
        if self.lines.is_some() {
            h.push_str(",sll_phi,scl_phi,dev");
        }
        if self.machine.is_some() {
            h.push_str(",t_s,d_kg_s,co_kg_s,y_kg_s,phi_kg_s,pr");
            if self.rpm.is_some() {
                h.push_str(",speed_rpm");
            }
        }
        h
    }

    /// One row's values, in the header's order.
    pub fn row(&self, s: &surge::sim::LoopSample, surges: u32, row: &mut Vec<f64>) {
        row.clear();
        row.extend_from_slice(&[
            s.t, s.d, s.x, s.co, s.y, s.ym, s.u, s.k1, s.k2, s.k3, s.phi, s.psi, s.n,
        ]);
        if let Some(l) = &self.lines {
            row.extend_from_slice(&[
                l.sll_flow(s.psi),
                l.scl_flow(s.psi, surges),
                l.dev(s.phi, s.psi, surges),
            ]);
        }
        if let Some(m) = &self.machine {
            row.extend_from_slice(&[
                m.model_time_to_seconds(s.t),
                m.phi_to_mass_flow(s.d),
                m.phi_to_mass_flow(s.co),
                m.phi_to_mass_flow(s.y),
                m.phi_to_mass_flow(s.phi),
                m.psi_to_pressure_ratio(s.psi),
            ]);
            if let Some(rpm) = self.rpm {
                row.push(rpm * s.n);
            }
        }
    }
}

impl TrajectoryCsv {
    fn create(path: &Path, dt: f64, every: u64, columns: CsvColumns) -> Result<TrajectoryCsv> {
        use std::io::Write as _;
        let mut out = crate::output::OutputFile::create(path)?;
        writeln!(out, "{}", columns.header())?;
        Ok(TrajectoryCsv {
            out,
            dt,
            every,
            i: 0,
            io_error: None,
            streamed: false,
            columns,
            detections: vec![],
        })
    }

    fn commit(self, path: &Path) -> Result<()> {
        if let Some(e) = self.io_error {
            bail!("cannot write {}: {e}", path.display());
        }
        self.out.commit()
    }
}

impl surge::sim::SampleObserver for TrajectoryCsv {
    fn dt(&self) -> f64 {
        self.dt
    }
    fn wants(&self, index: usize) -> bool {
        index as u64 % self.every == 0
    }
    fn first_pass(&mut self, detections: &[surge::sim::DetectedSurge], _latched_at: Option<f64>) {
        self.detections = detections.iter().map(|d| d.t).collect();
    }
    fn sample(&mut self, s: &surge::sim::LoopSample) -> surge::Result<()> {
        use std::io::Write as _;
        // A streamed run hands only the wanted samples (`wants`); a kept run hands them all.
        let keep = self.streamed || self.i % self.every == 0;
        self.i += 1;
        if !keep || self.io_error.is_some() {
            return Ok(());
        }
        let surges = self.detections.iter().filter(|t| **t <= s.t).count() as u32;
        let mut row = Vec::with_capacity(24);
        self.columns.row(s, surges, &mut row);
        if row.iter().any(|v| !v.is_finite()) {
            return Err(surge::SurgeError::NonFiniteState { t: s.t });
        }
        let mut line = String::with_capacity(320);
        for (k, v) in row.iter().enumerate() {
            if k > 0 {
                line.push(',');
            }
            line.push_str(&v.to_string());
        }
        line.push('\n');
        if let Err(e) = self.out.write_all(line.as_bytes()) {
            self.io_error = Some(e);
        }
        Ok(())
    }
}

/// A run and its anti-surge metrics: kept whole where a plot needs its trajectory, streamed
/// (memory independent of its length) otherwise; the CSV written as it goes either way.
pub(super) fn run_case(
    case: &crate::scenario::Case,
    csv: Option<(&Path, f64, u64)>,
    keep: bool,
) -> Result<(LoopResponse, Option<surge::sim::AntiSurgeMetrics>)> {
    use surge::sim::SampleObserver as _;
    let mut writer = csv
        .map(|(p, dt, every)| TrajectoryCsv::create(p, dt, every, CsvColumns::of(case)))
        .transpose()?;
    let t_end = case.config.t_end;
    let mut am = case
        .lines
        .as_deref()
        .map(|l| surge::sim::AntiSurgeSampler::new(l, t_end, ANTISURGE_POINTS));
    let run = if keep {
        let run = simulate_loop(&case.config, &case.controller)?;
        if let Some(w) = &mut writer {
            w.first_pass(&run.detections, run.latched_at);
            let dt = w.dt();
            run.for_each_sample(dt, |s| w.sample(s))?;
        }
        if let Some(a) = &mut am {
            a.first_pass(&run.detections, run.latched_at);
            run.for_each_sample(a.dt(), |s| {
                a.take(s);
                Ok(())
            })?;
        }
        run
    } else {
        let mut observers: Vec<&mut dyn surge::sim::SampleObserver> = Vec::new();
        if let Some(w) = &mut writer {
            w.streamed = true;
            observers.push(w);
        }
        if let Some(a) = &mut am {
            observers.push(a);
        }
        surge::sim::simulate_loop_streamed(&case.config, &case.controller, &mut observers)?
    };
    if let (Some(w), Some((p, _, _))) = (writer, csv) {
        w.commit(p)?;
    }
    let am = am.map(|a| a.finish(&run.last));
    Ok((run, am))
}

/// The grid of the anti-surge metrics (intervals over the run).
const ANTISURGE_POINTS: usize = 4000;

/// The plot of one run: flows against time, in the machine's units where the case has one.
fn run_figure(
    title: &str,
    samples: &[surge::sim::LoopSample],
    line: f64,
    u: crate::units::Shown<'_>,
) -> Figure {
    let series = |f: fn(&surge::sim::LoopSample) -> f64| -> Vec<(f64, f64)> {
        samples.iter().map(|s| (u.t(s.t), u.q(f(s)))).collect()
    };
    Figure::new("run", title, u.time_axis(), u.flow_axis())
        .add("measured flow y", series(|s| s.y), BLUE, Kind::Solid)
        .add("compressor flow φ", series(|s| s.phi), GREEN, Kind::Dashed)
        .add("upstream flow d", series(|s| s.d), GREY, Kind::Solid)
        .add("recycle flow co", series(|s| s.co), ORANGE, Kind::Solid)
        .hline(
            u.q(line),
            if samples.iter().any(|s| (s.n - 1.0).abs() > 1e-9) {
                // The line is the design speed's; the speed moves, and its surge flow with it.
                "surge line at design speed"
            } else {
                "surge line"
            },
        )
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
        inputs: if a.file.as_os_str() == "-" {
            vec![]
        } else {
            vec![a.file.clone()]
        },
    };
    let label = if a.file.as_os_str() == "-" {
        "<stdin>".to_string()
    } else {
        a.file.display().to_string()
    };
    execute_named(&scenario, &src, &dir, &opts, &label)
}

/// A run's outputs, resolved and checked before it runs: the trajectory grid (`output.dt`,
/// `output.every`) and the files (the command line's `--csv`/`--plot` win over the scenario's
/// own, which stay inside `--out-dir`).
pub struct OutputPlan {
    /// Sample spacing of the trajectory and the plot.
    pub dt: f64,
    /// Every N-th trajectory row.
    pub every: u64,
    /// The trajectory CSV.
    pub csv: Option<PathBuf>,
    /// The plot.
    pub plot: Option<PathBuf>,
    /// The JSON summary.
    pub json: Option<PathBuf>,
}

impl OutputPlan {
    /// Resolve and check every output of `scenario` (see [`check_outputs`]), and refuse what
    /// would not fit (a CSV of more than 2e7 rows without `force`, a plot of more than 2e6
    /// points).
    pub fn new(
        scenario: &Scenario,
        src: &str,
        dir: &Path,
        opts: &RunOptions,
        case: &crate::scenario::Case,
    ) -> Result<OutputPlan> {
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
        let own = |key: &str, p: &Option<String>| -> Result<Option<PathBuf>> {
            p.as_ref()
                .map(|p| out_path(&opts.out_dir, key, p))
                .transpose()
        };
        let csv = match &opts.csv {
            Some(p) => Some(p.clone()),
            None => own("output.csv", &scenario.output.csv)?,
        };
        let plot = match &opts.plot {
            Some(p) => Some(p.clone()),
            None => own("output.plot", &scenario.output.plot)?,
        };
        let json = own("output.json", &scenario.output.json)?;
        let mut inputs: Vec<PathBuf> = opts.inputs.clone();
        if let Some(f) = scenario.map.as_ref().and_then(|m| m.file.as_ref()) {
            inputs.push(dir.join(f));
        }
        let input_refs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
        let outputs: Vec<(&str, &Path)> = [
            ("csv", csv.as_deref()),
            ("plot", plot.as_deref()),
            ("json", json.as_deref()),
        ]
        .into_iter()
        .filter_map(|(w, p)| p.map(|p| (w, p)))
        .collect();
        check_outputs(&outputs, &input_refs)?;
        let rows = case.config.t_end / dt / every as f64;
        if csv.is_some() && rows > MAX_ROWS && !opts.force {
            bail!(
                "the CSV trajectory would have {rows:.3e} rows (about {:.0} GB; more than {MAX_ROWS:.0e}): raise output.dt (--output-dt), decimate with output.every (--every), or pass --force",
                rows * 200.0 / 1e9
            );
        }
        if plot.is_some() && case.config.t_end / dt > 2e6 {
            bail!(
                "the plot would draw {:.3e} points: raise output.dt (--output-dt) to at least {}",
                case.config.t_end / dt,
                case.config.t_end / 2e6
            );
        }
        Ok(OutputPlan {
            dt,
            every,
            csv,
            plot,
            json,
        })
    }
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
    // The scenario's own outputs, resolved and checked as `surge run` does (relative to the
    // current directory), then written from the kept run.
    let opts = RunOptions {
        json: false,
        csv: None,
        plot: None,
        out_dir: None,
        force: false,
        inputs: vec![],
    };
    let plan = OutputPlan::new(scenario, src, dir, &opts, &case)?;
    let run = simulate_loop(&case.config, &case.controller)?;
    if let Some(p) = &plan.csv {
        use surge::sim::SampleObserver as _;
        let mut w = TrajectoryCsv::create(p, plan.dt, plan.every, CsvColumns::of(&case))?;
        w.first_pass(&run.detections, run.latched_at);
        run.for_each_sample(plan.dt, |s| w.sample(s))?;
        w.commit(p)?;
    }
    if let Some(p) = &plan.plot {
        let samples = run.sample(plan.dt)?;
        let name = scenario.name.clone().unwrap_or_else(|| "scenario".into());
        let fig = run_figure(
            &format!("{name} ({})", case.controller_name()),
            &samples,
            run.metrics.surge_line,
            crate::units::Shown::of(&case),
        );
        crate::plot::write_figure(&fig, p)?;
    }
    let mut metrics = metrics_value(&run.metrics, &run);
    add_antisurge_metrics(&mut metrics, &case, &run)?;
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
    if let Some(p) = &plan.json {
        write_atomic(
            p,
            (serde_json::to_string_pretty(&summary)? + "\n").as_bytes(),
        )?;
    }
    Ok((case, run, summary))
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
    let plan = OutputPlan::new(scenario, src, dir, opts, &case)?;
    let OutputPlan {
        dt,
        every,
        csv: csv_path,
        plot: plot_path,
        json: json_path,
    } = plan;
    let (run, am) = run_case(
        &case,
        csv_path.as_deref().map(|p| (p, dt, every)),
        plot_path.is_some(),
    )
    .with_context(|| format!("running {label}"))?;
    if let Some(path) = &csv_path {
        eprintln!("wrote {}", path.display());
    }
    let mut metrics = metrics_value(&run.metrics, &run);
    add_antisurge_metrics_of(&mut metrics, &case, &run, am)?;
    let failed = scenario
        .check_expectations(&metrics)
        .with_context(|| context.clone())?;
    if let Some(path) = &plot_path {
        let samples = run.sample(dt)?;
        let name = scenario.name.clone().unwrap_or_else(|| label.to_string());
        let fig = run_figure(
            &format!("{name} ({})", case.controller_name()),
            &samples,
            run.metrics.surge_line,
            crate::units::Shown::of(&case),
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
    if let Some(p) = &json_path {
        let mut text = serde_json::to_string_pretty(&summary)?;
        text.push('\n');
        write_atomic(p, text.as_bytes())?;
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
        "final_phi": r.last[0], "final_psi": surge::model::MooreGreitzer3::psi_to_greitzer(r.last[1]), "final_j": r.last[2],
        "psi_units": "the paper's (Greitzer): Δp/(½ rho U²)", "time_units": "Moore–Greitzer xi (rotor radius / tip speed)",
        "phi_amplitude": r.phi_amplitude, "j_mean": r.j_mean,
        "rotating_stall": matches!(r.state, surge::analysis::EndState::RotatingStall | surge::analysis::EndState::SurgeAndStall),
        "surge_detected": matches!(r.state, surge::analysis::EndState::Surge | surge::analysis::EndState::SurgeAndStall),
    });
    let failed = scenario
        .check_expectations(&metrics)
        .with_context(|| context.to_string())?;
    let summary = json!({"scenario": label, "name": scenario.name, "model": "mg3", "controller": case.controller_name(), "metrics": metrics, "expectations_failed": failed});
    let json_path = scenario
        .output
        .json
        .as_ref()
        .map(|p| out_path(&opts.out_dir, "output.json", p))
        .transpose()?;
    if let Some(p) = &json_path {
        check_outputs(
            &[("json", p)],
            &opts.inputs.iter().map(PathBuf::as_path).collect::<Vec<_>>(),
        )?;
        write_atomic(
            p,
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
    let u = crate::units::Shown::of(case);
    let mut s = String::new();
    writeln!(
        s,
        "{} — {} controller, t = 0..{}",
        scenario.name.as_deref().unwrap_or(label),
        case.controller_name(),
        u.time(cfg.t_end)
    )?;
    // The reference at the end (after its last step), not its initial value.
    let r_end = cfg.reference.value(cfg.t_end);
    writeln!(
        s,
        "final y              {}   (r = {}, error {})",
        u.flow(m.final_y),
        u.flow(r_end),
        u.flow(r_end - m.final_y)
    )?;
    writeln!(
        s,
        "min y                {} at t = {}",
        u.flow(m.min_y),
        u.time(m.min_y_time)
    )?;
    writeln!(
        s,
        "below surge line     {}   (line {})",
        u.time(m.time_below_surge_line),
        u.flow(m.surge_line)
    )?;
    match m.settling_time {
        Some(t) => writeln!(s, "2 % settling time    {}", u.time(t))?,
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
        u.flow(m.min_phi),
        u.time(m.min_phi_time),
        100.0 * m.min_surge_margin
    )?;
    writeln!(
        s,
        "surge                {}   ({}, smallest margin {:.2} % of the surge flow at the current speed; {} detector event(s), {} flow reversal(s){}; {} fall(s) through the surge line{}; oscillation amplitude {} over the last third{})",
        if m.surge_detected { "YES" } else { "no" },
        if m.min_surge_margin < 0.0 {
            "SLL excursion"
        } else {
            "no SLL excursion"
        },
        100.0 * m.min_surge_margin,
        m.detector_events,
        m.flow_reversal_count,
        if m.sustained_surge {
            ", a sustained surge cycle"
        } else {
            ""
        },
        m.surge_count,
        m.first_surge_time
            .map(|t| format!(", first at t = {}", u.time(t)))
            .unwrap_or_default(),
        u.flow(m.phi_oscillation_amplitude),
        m.phi_oscillation_period
            .map(|p| format!(", period {}", u.time(p)))
            .unwrap_or_default()
    )?;
    if case.lines.is_some()
        || matches!(&cfg.plant, surge::sim::Plant::Coupled(p) if p.shaft.is_some() || p.speed.is_some())
    {
        writeln!(s, "rotor speed          final {}", u.speed(run.last.n))?;
    }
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
        writeln!(s, "FAULT at t = {}: {:?}", u.time(f.t), f.cause)?;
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

pub(crate) use super::sweep::SweepFile;
pub use super::sweep::{
    CaseResult, ShardHeader, merge, run_sweep, run_sweep_streaming, shard_header, shard_range,
    sweep, sweep_columns, sweep_csv, sweep_csv_header, sweep_csv_row, sweep_identity,
};
