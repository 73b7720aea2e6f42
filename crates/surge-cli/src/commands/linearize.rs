//! `surge linearize FILE`: the scenario's loop as a linear state-space model.

use crate::cli::{LinearizeArgs, UnitsArg};
use crate::output::{num, print, print_json};
use crate::plot::{BLUE, Figure, Kind};
use crate::scenario::Scenario;
use anyhow::{Context, Result, anyhow, bail};
use serde_json::json;
use std::fmt::Write;
use surge::sim::{LoopClosure, StateSpace, linearize_loop, linearize_stall_model};

/// The linear model of a scenario (what the command prints; the Python package's `linearize`).
pub fn linear_model(
    scenario: &Scenario,
    src: &str,
    dir: &std::path::Path,
    closed: bool,
    units: Option<UnitsArg>,
) -> Result<StateSpace> {
    let case = scenario.to_case_in(src, dir)?;
    let closure = if closed {
        LoopClosure::Closed
    } else {
        LoopClosure::Open
    };
    let ss = match &case.stall {
        Some(lp) => {
            if closed {
                bail!(
                    "model.kind = \"mg3\": the 3-state model is linearised alone (the compressor and its throttle, open); remove --closed"
                );
            }
            linearize_stall_model(&lp.model, lp.r)?
        }
        None => linearize_loop(&case.config, &case.controller, closure)?,
    };
    // The model's units unless SI is asked for, or the scenario has a machine and no unit is
    // named (the 3-state model's own units are not converted yet).
    let machine = match (units, &case.machine, case.stall.is_some()) {
        (Some(UnitsArg::Si), None, _) => {
            bail!("--units si: the scenario has no [machine], so its model units have no SI scale")
        }
        (Some(UnitsArg::Si), Some(_), true) => {
            bail!("--units si: the 3-state model's units are not converted to SI yet")
        }
        (Some(UnitsArg::Model), ..) | (_, None, _) | (None, _, true) => None,
        (_, Some(m), false) => Some(m),
    };
    Ok(match machine {
        Some(m) => {
            let r_tip = scenario
                .shaft
                .as_ref()
                .and_then(|s| s.tip_radius)
                .or(scenario
                    .machine
                    .as_ref()
                    .and_then(|m| m.tip_diameter.map(|d| d / 2.0)));
            ss.in_si(m, case.design_rpm, r_tip)
        }
        None => ss,
    })
}

/// `IN:OUT` → indices (default: the first of each).
fn pair(ss: &StateSpace, tf: Option<&str>) -> Result<(usize, usize)> {
    let Some(t) = tf else { return Ok((0, 0)) };
    let (i, o) = t
        .split_once(':')
        .ok_or_else(|| anyhow!("--tf {t:?}: give INPUT:OUTPUT, e.g. u:phi"))?;
    let i = ss.input(i).map_err(|e| anyhow!("--tf {t:?}: {e}"))?;
    let o = ss.output(o).map_err(|e| anyhow!("--tf {t:?}: {e}"))?;
    Ok((i, o))
}

/// Coefficients to the linearisation's accuracy (nine significant digits; the central
/// differences are good to about 1e-9), comma-separated as `surge tune --tf` reads them.
fn poly(p: &[f64]) -> String {
    p.iter()
        .map(|c| {
            let r: f64 = format!("{c:.8e}").parse().unwrap_or(*c);
            format!("{r}")
        })
        .collect::<Vec<_>>()
        .join(",")
}

/// The JSON of a linear model, with its poles and one transfer function.
pub fn linear_json(ss: &StateSpace, (i, o): (usize, usize)) -> serde_json::Value {
    let g = ss.transfer_function(i, o);
    let mut v = serde_json::to_value(ss).unwrap_or_default();
    v["poles"] = json!(ss.poles().iter().map(|p| [p.re, p.im]).collect::<Vec<_>>());
    v["transfer_function"] = json!({
        "input": ss.inputs[i], "output": ss.outputs[o], "num": g.num, "den": g.den,
        "tf": format!("{}/{}", poly(&g.num), poly(&g.den)),
        "dc_gain": ss.dc_gain(i, o),
    });
    v
}

/// The Bode magnitude of `G(i w)` from input `i` to output `o`, over four decades around the
/// model's poles; frequency in Hz with SI, else in rad per model time unit.
pub fn bode_figure(
    ss: &StateSpace,
    (i, o): (usize, usize),
    title: &str,
    helmholtz_hz: Option<f64>,
) -> Result<Figure> {
    let si = ss.units.time == "s";
    let poles = ss.poles();
    let mags: Vec<f64> = poles
        .iter()
        .map(|p| p.norm())
        .filter(|m| *m > 0.0)
        .collect();
    let lo = mags.iter().copied().fold(f64::INFINITY, f64::min).min(1e9);
    let hi = mags.iter().copied().fold(0.0, f64::max).max(lo);
    let (w0, w1) = (lo / 30.0, hi * 30.0);
    let scale = if si {
        1.0 / (2.0 * std::f64::consts::PI)
    } else {
        1.0
    };
    let mut pts = vec![];
    let n = 600;
    for k in 0..=n {
        let w = w0 * (w1 / w0).powf(k as f64 / n as f64);
        let g = ss.frequency_response(i, o, w)?;
        pts.push(((w * scale).log10(), 20.0 * g.norm().max(1e-300).log10()));
    }
    let x_label = if si {
        "frequency, log10 of Hz"
    } else {
        "frequency, log10 of rad per model time unit"
    };
    let y_unit = format!(
        "|G| (dB of {} per {})",
        ss.units.outputs[o], ss.units.inputs[i]
    );
    let mut fig = Figure::new("bode", title, x_label, &y_unit).add(
        &format!("{} → {}", ss.inputs[i], ss.outputs[o]),
        pts,
        BLUE,
        Kind::Solid,
    );
    if let (true, Some(f)) = (si, helmholtz_hz) {
        fig = fig.vline(f.log10(), &format!("Helmholtz {} Hz", num(f)));
    }
    // Each complex pair's natural frequency, marked.
    for p in poles.iter().filter(|p| p.im > 0.0) {
        let f = p.norm() * scale;
        if si && helmholtz_hz.is_some_and(|h| (f - h).abs() < 1e-3 * h) {
            continue; // the Helmholtz line marks it
        }
        fig = fig.vline(
            f.log10(),
            &format!(
                "pole pair at {} {}",
                num(f),
                if si { "Hz" } else { "rad/unit" }
            ),
        );
    }
    Ok(fig)
}

/// `surge linearize FILE`.
pub fn linearize(a: LinearizeArgs) -> Result<()> {
    let (scenario, src) = Scenario::read(&a.file)?;
    let label = a.file.display().to_string();
    let dir = a.file.parent().unwrap_or(std::path::Path::new("."));
    if let Some(p) = &a.bode {
        crate::plot::check_plot_path(p)?;
        crate::commands::scenario::check_outputs(&[("bode", p)], &[a.file.as_path()])?;
    }
    let ss = linear_model(&scenario, &src, dir, a.closed, a.units)
        .with_context(|| format!("linearising {label}"))?;
    let tf = pair(&ss, a.tf.as_deref())?;
    if let Some(p) = &a.bode {
        let helmholtz = scenario
            .machine
            .as_ref()
            .map(|m| m.build(&src))
            .transpose()?
            .map(|m| m.helmholtz_hz());
        let fig = bode_figure(
            &ss,
            tf,
            &format!(
                "{} loop, {} → {}: Bode magnitude",
                if a.closed { "Closed" } else { "Open" },
                ss.inputs[tf.0],
                ss.outputs[tf.1]
            ),
            helmholtz,
        )?;
        crate::plot::write_figure(&fig, p)?;
        eprintln!("wrote {}", p.display());
    }
    if a.json {
        return print_json(&linear_json(&ss, tf));
    }
    print(&linear_text(&ss, tf, &label, a.closed)?)
}

fn linear_text(
    ss: &StateSpace,
    (i, o): (usize, usize),
    label: &str,
    closed: bool,
) -> Result<String> {
    let mut s = String::new();
    let op = &ss.operating_point;
    writeln!(
        s,
        "{} loop of {label}, linearised at its operating point (time in {})",
        if closed { "closed" } else { "open" },
        ss.units.time
    )?;
    let list = |names: &[String], units: &[String], values: &[f64]| {
        names
            .iter()
            .zip(units)
            .zip(values)
            .map(|((n, u), v)| format!("{n} = {} [{u}]", num(*v)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    writeln!(
        s,
        "states     {}",
        list(&ss.states, &ss.units.states, &op.states)
    )?;
    writeln!(
        s,
        "inputs     {}",
        list(&ss.inputs, &ss.units.inputs, &op.inputs)
    )?;
    writeln!(
        s,
        "outputs    {}",
        list(&ss.outputs, &ss.units.outputs, &op.outputs)
    )?;
    writeln!(s, "equilibrium: largest rate left {:.1e}", op.residual)?;
    if op.valve_on_stop {
        writeln!(
            s,
            "note       the valve rests on a stop there: the model is that of the valve just off it"
        )?;
    }
    let si = ss.units.time == "s";
    let poles: Vec<String> = ss
        .poles()
        .iter()
        .filter(|p| p.im >= 0.0)
        .map(|p| {
            if p.im == 0.0 {
                num(p.re)
            } else {
                let wn = p.norm();
                format!(
                    "{} ± {}i (natural {} {}, damping {})",
                    num(p.re),
                    num(p.im),
                    num(if si {
                        wn / (2.0 * std::f64::consts::PI)
                    } else {
                        wn
                    }),
                    if si { "Hz" } else { "rad/unit" },
                    num(-p.re / wn)
                )
            }
        })
        .collect();
    writeln!(s, "poles      {}", poles.join("; "))?;
    for (name, m) in [("A", &ss.a), ("B", &ss.b), ("C", &ss.c), ("D", &ss.d)] {
        writeln!(s, "{name}")?;
        for r in 0..m.nrows() {
            let row: Vec<String> = (0..m.ncols())
                .map(|c| format!("{:>13}", num(m[(r, c)])))
                .collect();
            writeln!(s, "  {}", row.join(" "))?;
        }
    }
    let g = ss.transfer_function(i, o);
    writeln!(
        s,
        "{} → {}    steady-state gain {}; transfer function (for surge tune --tf): {}/{}",
        ss.inputs[i],
        ss.outputs[o],
        ss.dc_gain(i, o)
            .map(num)
            .unwrap_or_else(|| "none (a pole at 0)".into()),
        poly(&g.num),
        poly(&g.den)
    )?;
    Ok(s)
}
