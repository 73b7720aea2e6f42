//! `sweep`: a base scenario over a grid or a seeded Monte-Carlo sample, in parallel; shards and
//! their merge.

use super::scenario::{metrics_value, out_path};
use crate::cli::SweepArgs;
use crate::output::{num, print, print_json, write_atomic};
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
use surge::sim::simulate_loop;

/// The metric columns of a sweep row (the CSV's columns after the parameters).
pub fn sweep_columns() -> &'static [&'static str] {
    &SWEEP_COLUMNS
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
                        (Some([a, b]), None) if !(a.is_finite() && b.is_finite() && a < b) => {
                            bail!(
                                "random.parameters.{name}.uniform = [{a}, {b}]: give [lo, hi] with lo < hi"
                            )
                        }
                        (None, Some([_, sigma])) if !(sigma.is_finite() && sigma >= 0.0) => bail!(
                            "random.parameters.{name}.normal = [mean, {sigma}]: the standard deviation must be >= 0"
                        ),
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
            let mut m = metrics_value(&run.metrics, &run);
            super::scenario::add_antisurge_metrics(&mut m, &case, &run)?;
            Ok(m)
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
