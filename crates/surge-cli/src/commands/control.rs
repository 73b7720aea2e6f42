//! `control`, `tune`, `averaging`, `gamma-sweep`.

use super::check_rows;
use crate::cli::*;
use crate::output::{num, print, print_json, write_csv};
use anyhow::{Context, Result};
use rayon::prelude::*;
use serde_json::json;
use std::fmt::Write;
use surge::control::*;
use surge::ode::Dopri5Options;
use surge::sim::*;

/// The loop configuration from the shared flags.
pub fn loop_config(a: &LoopArgs) -> LoopConfig {
    LoopConfig {
        reference: Reference::Constant(a.r),
        disturbance: Disturbance::Lag {
            target: a.disturbance,
            tau: a.tau_d,
        },
        valve: Valve {
            tau: a.tau_v,
            ..Valve::default()
        },
        plant: match a.plant {
            PlantKind::Paper => Plant::Paper,
            PlantKind::Coupled => Plant::Coupled(CoupledPlant {
                measure: match a.measure {
                    MeasureKind::Outflow => Measurement::Outflow,
                    MeasureKind::Duct => Measurement::Duct,
                },
                speed: a.speed_to.map(|to| Disturbance::Ramp {
                    to,
                    t_start: a.speed_start,
                    duration: a.speed_duration,
                }),
                ..CoupledPlant::default()
            }),
        },
        start: match a.start {
            StartKind::Rest => StartPreset::Rest,
            StartKind::Zero => StartPreset::Zero,
        },
        t_end: a.t_end,
        solver: match a.solver {
            SolverKind::Dopri5 => Solver::Dopri5(Dopri5Options::tolerances(a.rtol, a.atol)),
            SolverKind::Rk4 => Solver::Rk4 { h: a.h },
        },
        sample_time: a.sample_time,
        ..LoopConfig::default()
    }
}

/// Write a loop trajectory as CSV: `t,d,x,co,y,ym,u,k1,k2,k3,phi,psi`.
pub fn write_trajectory_csv(path: &std::path::Path, samples: &[LoopSample]) -> Result<()> {
    let rows: Vec<Vec<f64>> = samples
        .iter()
        .map(|s| {
            vec![
                s.t, s.d, s.x, s.co, s.y, s.ym, s.u, s.k1, s.k2, s.k3, s.phi, s.psi,
            ]
        })
        .collect();
    write_csv(
        path,
        &[
            "t", "d", "x", "co", "y", "ym", "u", "k1", "k2", "k3", "phi", "psi",
        ],
        &rows,
    )
}

fn controller(a: &ControlArgs) -> Result<AnyController> {
    Ok(match a.controller {
        ControllerKind::Pd | ControllerKind::Pid => {
            let (kp0, ki0, kd0) = if a.controller == ControllerKind::Pd {
                (10.0, 0.0, 0.7)
            } else {
                (10.0, 24.0, 1.0)
            };
            let ki = a.ki.unwrap_or(ki0);
            if a.controller == ControllerKind::Pd && ki != 0.0 {
                anyhow::bail!(
                    "invalid --ki {ki}: a PD has no integral gain (use --controller pid)"
                );
            }
            let pid = Pid {
                kp: a.kp.unwrap_or(kp0),
                ki,
                kd: a.kd.unwrap_or(kd0),
                anti_windup: match a.anti_windup {
                    AntiWindupKind::None => AntiWindup::None,
                    AntiWindupKind::Clamp => AntiWindup::Clamp,
                    AntiWindupKind::Backcalc => AntiWindup::BackCalculation,
                    AntiWindupKind::BackcalcValve => AntiWindup::BackCalculationValve,
                },
                derivative_filter: a.filter,
            };
            pid.validate()?;
            AnyController::Pid(pid)
        }
        ControllerKind::None => AnyController::Off,
        ControllerKind::Mras => {
            if a.ki.is_some() {
                anyhow::bail!("invalid --ki: the MRAS is an adaptive PD and has no integral gain");
            }
            let kp = a.kp.unwrap_or(10.0);
            let m = Mras {
                gamma: a.gamma,
                k0: [kp, kp, a.kd.unwrap_or(0.7)],
            };
            m.validate()?;
            AnyController::Mras(m)
        }
    })
}

fn metrics_json(run: &LoopResponse, cfg: &LoopConfig, ctrl: &AnyController) -> serde_json::Value {
    let m = &run.metrics;
    json!({
        "controller": ctrl.name(),
        "disturbance": cfg.disturbance,
        "start": cfg.start,
        "final": {"t": run.last.t, "y": m.final_y, "k": m.final_k, "u": run.last.u, "co": run.last.co},
        "min_y": m.min_y, "min_y_time": m.min_y_time,
        "surge_line": m.surge_line,
        "time_below_surge_line": m.time_below_surge_line,
        "settling_time": m.settling_time,
        "overshoot_percent": m.overshoot_percent,
        "ise": m.ise,
        "max_gain_change": m.max_gain_change,
        "valve_saturated_fraction": m.valve_saturated_fraction,
        "min_phi": m.min_phi,
        "flow_reversal": m.flow_reversal,
        "surge_detected": m.surge_detected,
        "phi_oscillation_amplitude": m.phi_oscillation_amplitude,
        "phi_oscillation_period": m.phi_oscillation_period,
        "sample_time": cfg.sample_time,
        "valve_switches": run.switches,
        "faults": run.faults,
        "stats": run.stats,
    })
}

pub fn control(a: ControlArgs) -> Result<()> {
    let cfg = loop_config(&a.loop_args);
    if a.loop_args.speed_to.is_some() && a.loop_args.plant != PlantKind::Coupled {
        anyhow::bail!("--speed-to needs --plant coupled (the paper's loop has no compressor)");
    }
    let ctrl = controller(&a)?;
    if a.csv.is_some() {
        check_rows(cfg.t_end / a.dt, a.force, "the CSV trajectory")?;
    }
    let run = simulate_loop(&cfg, &ctrl)?;
    if let Some(path) = &a.csv {
        write_trajectory_csv(path, &run.sample(&cfg, &ctrl, a.dt)?)?;
    }
    if a.json {
        return print_json(&metrics_json(&run, &cfg, &ctrl));
    }
    let m = &run.metrics;
    let mut s = String::new();
    writeln!(
        s,
        "{} controller, D = {}, r = {}, start {:?}, t = 0..{}",
        ctrl.name(),
        a.loop_args.disturbance,
        a.loop_args.r,
        cfg.start,
        cfg.t_end
    )?;
    writeln!(
        s,
        "final y              {}   (r = {}, error {})",
        num(m.final_y),
        a.loop_args.r,
        num(a.loop_args.r - m.final_y)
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
        Some(t) => writeln!(s, "2 % settling time    {} s", num(t))?,
        None => writeln!(s, "2 % settling time    not settled by the end")?,
    }
    writeln!(s, "overshoot            {} %", num(m.overshoot_percent))?;
    writeln!(s, "ISE of r - y         {}", num(m.ise))?;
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
    if let Plant::Coupled(_) = cfg.plant {
        writeln!(
            s,
            "min compressor flow  {}   flow reversal: {}",
            num(m.min_phi),
            if m.flow_reversal { "yes" } else { "no" }
        )?;
        writeln!(
            s,
            "surge                {}   (phi oscillation amplitude {} over the last third{})",
            if m.surge_detected { "DETECTED" } else { "no" },
            num(m.phi_oscillation_amplitude),
            m.phi_oscillation_period
                .map(|p| format!(", period {}", num(p)))
                .unwrap_or_default()
        )?;
    }
    writeln!(
        s,
        "solver               {} RHS evaluations, {} steps ({} rejected)",
        run.stats.rhs_evals, run.stats.accepted_steps, run.stats.rejected_steps
    )?;
    print(&s)
}

fn read_step_csv(path: &std::path::Path) -> Result<Vec<(f64, f64)>> {
    let meta = std::fs::metadata(path)
        .with_context(|| format!("cannot read --step-csv {}", path.display()))?;
    if meta.is_dir() {
        anyhow::bail!("--step-csv {} is a directory", path.display());
    }
    let bytes = std::fs::read(path)
        .with_context(|| format!("cannot read --step-csv {}", path.display()))?;
    parse_step_csv(&bytes).with_context(|| format!("--step-csv {}", path.display()))
}

/// Parse `t,y` CSV bytes (header optional).
pub fn parse_step_csv(bytes: &[u8]) -> Result<Vec<(f64, f64)>> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| anyhow::anyhow!("not UTF-8 text (byte {})", e.valid_up_to()))?;
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut pts = Vec::new();
    for (i, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| anyhow::anyhow!("row {}: {e}", i + 1))?;
        if rec.iter().all(|f| f.is_empty()) {
            continue;
        }
        if rec.len() < 2 {
            anyhow::bail!("row {}: expected 2 columns t,y, found {}", i + 1, rec.len());
        }
        let (t, y) = (rec[0].parse::<f64>(), rec[1].parse::<f64>());
        match (t, y) {
            (Ok(t), Ok(y)) => pts.push((t, y)),
            _ if i == 0 => continue, // header
            _ => anyhow::bail!("row {}: '{}','{}' are not numbers", i + 1, &rec[0], &rec[1]),
        }
    }
    Ok(pts)
}

pub fn tune(a: TuneArgs) -> Result<()> {
    let (source, curve) = if let Some(tf) = &a.tf {
        let mut g = TransferFunction::parse(tf).map_err(|e| anyhow::anyhow!("--tf: {e}"))?;
        g.delay = a.delay;
        (
            format!("transfer function {tf} delay {}", a.delay),
            Some(reaction_curve(&g)?),
        )
    } else if let Some(path) = &a.step_csv {
        let pts = read_step_csv(path)?;
        (
            format!("step response {}", path.display()),
            Some(
                reaction_curve_from_samples(&pts)
                    .with_context(|| format!("--step-csv {}", path.display()))?,
            ),
        )
    } else if a.l.is_some() && a.t.is_some() {
        ("L and T given".to_string(), None)
    } else {
        anyhow::bail!("give --tf NUM/DEN, --step-csv FILE, or --l L --t T");
    };
    let (l, t, k) = match &curve {
        Some(c) => (c.l, c.t, c.k),
        None => (a.l.unwrap_or(0.0), a.t.unwrap_or(0.0), a.k),
    };
    let zn = ziegler_nichols(l, t, k);
    if curve.is_none() {
        // Direct L, T: a degenerate or invalid input is a usage error.
        zn.clone()
            .map_err(|e| anyhow::anyhow!("--l {l} --t {t}: {e}"))?;
    }
    let note = zn.as_ref().err().map(|e| e.to_string());
    if a.json {
        return print_json(&json!({
            "source": source, "reaction_curve": curve, "L": l, "T": t, "K": k,
            "gains": zn.as_ref().ok(), "note": note,
            "paper": {"T": 1.79, "L": 0.213, "Kp": 10, "Kd": 1},
        }));
    }
    let mut s = String::new();
    writeln!(s, "Ziegler–Nichols reaction curve ({source})")?;
    if let Some(c) = &curve {
        writeln!(
            s,
            "steepest slope {} at t = {} (y = {}), gain K = {}",
            num(c.slope),
            num(c.t_inflection),
            num(c.y_inflection),
            num(c.k)
        )?;
    }
    writeln!(s, "L = {}   T = {}", num(l), num(t))?;
    match &zn {
        Ok(z) => {
            writeln!(
                s,
                "{:>5} {:>10} {:>10} {:>10} {:>10} {:>10}",
                "", "Kp", "Ti", "Td", "Ki", "Kd"
            )?;
            for (name, g) in [("P", z.p), ("PI", z.pi), ("PID", z.pid)] {
                let ti = g.ti.map(num).unwrap_or_else(|| "inf".into());
                writeln!(
                    s,
                    "{:>5} {:>10} {:>10} {:>10} {:>10} {:>10}",
                    name,
                    num(g.kp),
                    ti,
                    num(g.td),
                    num(g.ki),
                    num(g.kd)
                )?;
            }
        }
        Err(e) => {
            writeln!(s, "Table 1 does not apply: {e}")?;
            writeln!(s, "(the paper reports T = 1.79, L = 0.213 -> Kp = 10, Kd = 1 for its valve; 1/(2s+1) itself gives L = 0, T = 2)")?;
        }
    }
    print(&s)
}

pub fn averaging(a: AveragingArgs) -> Result<()> {
    let r = averaging_analysis(a.k1, a.k2, a.gamma, a.r)?;
    if a.json {
        return print_json(&json!({
            "k1": r.k1, "k2": r.k2, "gamma": r.gamma, "r": r.r,
            "dynamics": r.dynamics, "jacobian": r.jacobian,
            "eigenvalues": r.eigenvalues, "paper_eq36": r.paper_eq36,
            "on_equilibrium_line": r.on_equilibrium_line,
        }));
    }
    let mut s = String::new();
    writeln!(
        s,
        "averaged MIT-rule dynamics at k1 = {}, k2 = {} (gamma = {}, r = {})",
        a.k1, a.k2, a.gamma, a.r
    )?;
    writeln!(
        s,
        "k1' = {}   k2' = {}   k3' = 0",
        num(r.dynamics[0]),
        num(r.dynamics[1])
    )?;
    writeln!(s, "eigenvalues      0, 0, {}", num(r.eigenvalues[2]))?;
    writeln!(
        s,
        "  = -gamma r^2 ((1+k2)^2 - k1(1+k2) + 2 k1^2)/(1+k2)^3 (docs/model.md §6)"
    )?;
    match r.paper_eq36 {
        Some(p) => writeln!(
            s,
            "paper eq. (36)   {}   (erratum: does not match its own matrix, eq. 35)",
            num(p)
        )?,
        None => writeln!(s, "paper eq. (36)   undefined at k1 = 0")?,
    }
    writeln!(
        s,
        "on the equilibrium line k1 = 1 + k2: {}",
        if r.on_equilibrium_line { "yes" } else { "no" }
    )?;
    print(&s)
}

pub fn gamma_sweep(a: GammaSweepArgs) -> Result<()> {
    let gammas = finite_list(&a.gammas)
        .map_err(|e| anyhow::anyhow!("invalid --gammas '{}': {e}", a.gammas))?;
    if let Some(g) = gammas.iter().find(|g| **g < 0.0) {
        anyhow::bail!("invalid --gammas: {g} must not be negative");
    }
    let cfg = loop_config(&a.loop_args);
    let runs: Vec<(f64, LoopMetrics)> = gammas
        .par_iter()
        .map(|&g| {
            let m = Mras::new(g)?;
            simulate_loop(&cfg, &m).map(|r| (g, r.metrics))
        })
        .collect::<std::result::Result<_, _>>()?;
    let r = a.loop_args.r;
    if a.json {
        let rows: Vec<_> = runs
            .iter()
            .map(|(g, m)| json!({"gamma": g, "final_y": m.final_y, "final_error": (r - m.final_y).abs(), "settling_time": m.settling_time, "ise": m.ise, "max_gain_change": m.max_gain_change, "final_k": m.final_k, "min_y": m.min_y}))
            .collect();
        return print_json(&json!({"disturbance": a.loop_args.disturbance, "rows": rows}));
    }
    let mut s = String::new();
    writeln!(
        s,
        "MRAS, D = {}, r = {}, t = 0..{}",
        a.loop_args.disturbance, r, cfg.t_end
    )?;
    writeln!(
        s,
        "{:>8} {:>10} {:>11} {:>10} {:>10} {:>10}",
        "gamma", "final y", "|r - y|", "settle s", "ISE", "max dk"
    )?;
    for (g, m) in &runs {
        let st = m.settling_time.map(num).unwrap_or_else(|| "-".into());
        writeln!(
            s,
            "{:>8} {:>10} {:>11} {:>10} {:>10} {:>10}",
            num(*g),
            num(m.final_y),
            num((r - m.final_y).abs()),
            st,
            num(m.ise),
            num(m.max_gain_change)
        )?;
    }
    print(&s)
}
