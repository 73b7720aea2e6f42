//! `analyze`, `equilibrium`, `simulate`, `limit-cycle`.

use super::{check_rows, model, throttle};
use crate::cli::{AnalyzeArgs, EquilibriumArgs, LimitCycleArgs, SimulateArgs};
use crate::output::{num, print, print_json, write_csv};
use anyhow::Result;
use serde_json::json;
use std::fmt::Write;
use surge::analysis::*;
use surge::model::Characteristic;
use surge::ode::{Dopri5Options, Integrator, sample_uniform};

/// Whether the model flags are the paper's (for "(paper: …)" notes).
fn is_paper_model(m: &crate::cli::ModelArgs) -> bool {
    m.b() == 0.8 && m.psi_c0() == 0.352 && m.h() == 0.18 && m.w() == 0.25 && m.speed == 1.0
}

pub fn analyze(a: AnalyzeArgs) -> Result<()> {
    let m = model(&a.model, 1.0)?;
    let (_, hi) = m.characteristic.flow_range();
    let from = a.from.unwrap_or(hi / 80.0);
    let to = a.to.unwrap_or(hi * 79.0 / 80.0);
    let a = AnalyzeArgs {
        from: Some(from),
        to: Some(to),
        ..a
    };
    let (from, to) = (from, to);
    if a.points < 2 || a.points > 10_000_000 {
        anyhow::bail!(
            "invalid --points {}: must be between 2 and 10000000",
            a.points
        );
    }
    if to <= from {
        anyhow::bail!("invalid --to {to}: must be greater than --from {from}");
    }
    let sp = match surge_point(&m) {
        Ok(sp) => Some(sp),
        Err(surge::SurgeError::NoSurgePoint { .. }) => None,
        Err(e) => return Err(anyhow::Error::from(e).context("surge point")),
    };
    let rows = stability_map(&m, from, to, a.points)?;
    // The discriminant's maximum on the range, refined on a fine grid.
    let fine = stability_map(&m, from, to, 4001)?;
    let (max_at, max) =
        fine.iter()
            .map(|r| (r.phi, r.discriminant))
            .fold(
                (0.0, f64::NEG_INFINITY),
                |acc, x| if x.1 > acc.1 { x } else { acc },
            );
    let negative =
        fine.iter().all(|r| r.discriminant < 0.0) && rows.iter().all(|r| r.discriminant < 0.0);
    let changes = bendixson_sign_changes(&m, from, to, 4001)?;
    if let Some(path) = &a.csv {
        let data: Vec<Vec<f64>> = rows
            .iter()
            .map(|r| {
                vec![
                    r.phi,
                    r.psi,
                    r.g,
                    r.trace,
                    r.determinant,
                    r.discriminant,
                    r.real_part,
                    r.imag_part,
                    if r.classification.is_stable() {
                        1.0
                    } else {
                        0.0
                    },
                ]
            })
            .collect();
        write_csv(
            path,
            &[
                "phi",
                "psi",
                "g",
                "trace",
                "determinant",
                "discriminant",
                "real_part",
                "imag_part",
                "stable",
            ],
            &data,
        )?;
    }
    if a.json {
        return print_json(&json!({
            "model": {"B": a.model.b(), "psi_c0": a.model.psi_c0(), "H": a.model.h(), "W": a.model.w(), "speed": a.model.speed},
            "surge_point": sp,
            "flow_range": [from, to],
            "discriminant": {"max": max, "max_at_phi": max_at, "negative_on_range": negative},
            "bendixson": {"sign_changes": changes},
            "map": rows,
        }));
    }
    let mut s = String::new();
    writeln!(
        s,
        "Greitzer model  B = {}  psi_c = {} + {} (1 + 1.5 (phi/{} - 1) - 0.5 (phi/{} - 1)^3)",
        a.model.b(),
        a.model.psi_c0(),
        a.model.h(),
        a.model.w(),
        a.model.w()
    )?;
    writeln!(s)?;
    match &sp {
        Some(sp) => {
            writeln!(
                s,
                "surge point      phi = {}   psi = {}   g = {}{}",
                num(sp.phi),
                num(sp.psi),
                num(sp.g),
                if is_paper_model(&a.model) {
                    "   (paper: about 0.43)"
                } else {
                    ""
                }
            )?;
            writeln!(
                s,
                "                 left of it the equilibrium is unstable; surge frequency {} rad/time",
                num(sp.frequency)
            )?;
        }
        None => writeln!(
            s,
            "surge point      none on 0 < phi < {}: the eigenvalue real part does not change sign, every equilibrium there is stable",
            num(hi)
        )?,
    }
    writeln!(
        s,
        "discriminant     max {} at phi = {}: {}",
        num(max),
        num(max_at),
        if negative {
            "negative on the whole range, eigenvalues complex"
        } else {
            "NOT negative everywhere"
        }
    )?;
    let ch: Vec<String> = changes.iter().map(|v| num(*v)).collect();
    writeln!(
        s,
        "Bendixson R      changes sign at phi = [{}]",
        ch.join(", ")
    )?;
    writeln!(s)?;
    writeln!(
        s,
        "{:>9} {:>9} {:>9} {:>11} {:>11} {:>11}  point",
        "phi", "psi", "g", "Re(lambda)", "Im(lambda)", "Delta"
    )?;
    let step = (rows.len() / 20).max(1);
    for r in rows.iter().step_by(step) {
        writeln!(
            s,
            "{:>9} {:>9} {:>9} {:>11} {:>11} {:>11}  {}",
            num(r.phi),
            num(r.psi),
            num(r.g),
            num(r.real_part),
            num(r.imag_part),
            num(r.discriminant),
            r.classification
        )?;
    }
    if step > 1 {
        writeln!(
            s,
            "(every {step}th of {} rows; --csv FILE or --json for all)",
            rows.len()
        )?;
    }
    print(&s)
}

pub fn equilibrium(a: EquilibriumArgs) -> Result<()> {
    let c = super::characteristic(&a.model)?;
    let eq = match (a.phi, a.g) {
        (Some(phi), _) => throttle_for(&c, phi)?,
        (None, Some(g)) => surge::analysis::equilibrium(&c, g)?,
        (None, None) => anyhow::bail!("give --phi PHI or --g G"),
    };
    let m = model(&a.model, eq.g)?;
    let lin = linearize(&m, eq)?;
    let sp = surge_point(&m).ok();
    if a.json {
        return print_json(&json!({
            "phi": eq.phi, "psi": eq.psi, "g": eq.g,
            "eigenvalues": lin.eigenvalues,
            "trace": lin.trace, "determinant": lin.determinant, "discriminant": lin.discriminant,
            "classification": lin.classification.as_str(),
            "jacobian": lin.jacobian,
            "paper_eq11_real_part": lin.trace,
            "surge_point_phi": sp.map(|s| s.phi),
        }));
    }
    let mut s = String::new();
    writeln!(
        s,
        "equilibrium     phi = {}   psi = {}   g = {}",
        num(eq.phi),
        num(eq.psi),
        num(eq.g)
    )?;
    writeln!(
        s,
        "Jacobian        [[{}, {}], [{}, {}]]",
        num(lin.jacobian[0][0]),
        num(lin.jacobian[0][1]),
        num(lin.jacobian[1][0]),
        num(lin.jacobian[1][1])
    )?;
    for (i, l) in lin.eigenvalues.iter().enumerate() {
        writeln!(
            s,
            "eigenvalue {}    {} {} {}i",
            i + 1,
            num(l.re),
            if l.im < 0.0 { "-" } else { "+" },
            num(l.im.abs())
        )?;
    }
    writeln!(
        s,
        "trace           {}   (paper eq. 11 prints this as the real part; the real part is trace/2)",
        num(lin.trace)
    )?;
    writeln!(s, "determinant     {}", num(lin.determinant))?;
    writeln!(s, "discriminant    {}", num(lin.discriminant))?;
    writeln!(s, "classification  {}", lin.classification)?;
    if let Some(sp) = sp {
        writeln!(
            s,
            "surge point     phi = {} ({} of it)",
            num(sp.phi),
            if eq.phi < sp.phi {
                "left: surge side"
            } else {
                "right: stable side"
            }
        )?;
    }
    print(&s)
}

pub fn simulate(mut a: SimulateArgs) -> Result<()> {
    if a.stall.model == crate::cli::ModelKind::Mg3 {
        a.model = a.model.or_mg3_defaults();
        let g = throttle(&a.model, &a.throttle)?;
        return super::beyond::simulate_mg3(&a, g);
    }
    let g = throttle(&a.model, &a.throttle)?;
    super::beyond::check_mg2(&a)?;
    let m = model(&a.model, g)?;
    let eq = surge::analysis::equilibrium(&m.characteristic, g).ok();
    if a.csv.is_some() {
        check_rows(a.t_end / a.dt, a.force, "the CSV trajectory")?;
    }
    let opts = Dopri5Options::tolerances(a.rtol, a.atol);
    opts.validate_user()
        .map_err(|e| anyhow::anyhow!("--{}", e.to_string().trim_start_matches("invalid ")))?;
    let mut segs = Vec::new();
    let keep = a.csv.is_some();
    let (mut phi_min, mut phi_max, mut psi_min, mut psi_max) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    let sol = opts.integrate(&m, 0.0, [a.phi0, a.psi0], a.t_end, &mut [], &mut |seg| {
        phi_min = phi_min.min(seg.y1[0]);
        phi_max = phi_max.max(seg.y1[0]);
        psi_min = psi_min.min(seg.y1[1]);
        psi_max = psi_max.max(seg.y1[1]);
        if keep {
            segs.push(*seg);
        }
    })?;
    if let Some(path) = &a.csv {
        let rows: Vec<Vec<f64>> = sample_uniform(&segs, a.dt)
            .into_iter()
            .map(|(t, y)| vec![t, y[0], y[1]])
            .collect();
        write_csv(path, &["t", "phi", "psi"], &rows)?;
    }
    if a.json {
        return print_json(&json!({
            "g": g,
            "initial": {"phi": a.phi0, "psi": a.psi0},
            "final": {"t": sol.t, "phi": sol.y[0], "psi": sol.y[1]},
            "equilibrium": eq,
            "range": {"phi_min": phi_min.min(a.phi0), "phi_max": phi_max.max(a.phi0), "psi_min": psi_min.min(a.psi0), "psi_max": psi_max.max(a.psi0)},
            "stats": sol.stats,
        }));
    }
    let mut s = String::new();
    writeln!(
        s,
        "throttle g = {}   from [phi, psi] = [{}, {}]",
        num(g),
        num(a.phi0),
        num(a.psi0)
    )?;
    writeln!(
        s,
        "final      t = {}   phi = {}   psi = {}",
        num(sol.t),
        num(sol.y[0]),
        num(sol.y[1])
    )?;
    if let Some(eq) = eq {
        writeln!(
            s,
            "equilibrium      phi = {}   psi = {}   (distance {})",
            num(eq.phi),
            num(eq.psi),
            num((sol.y[0] - eq.phi).hypot(sol.y[1] - eq.psi))
        )?;
    }
    writeln!(
        s,
        "range      phi in [{}, {}]   psi in [{}, {}]",
        num(phi_min.min(a.phi0)),
        num(phi_max.max(a.phi0)),
        num(psi_min.min(a.psi0)),
        num(psi_max.max(a.psi0))
    )?;
    writeln!(
        s,
        "solver     DOPRI5 rtol {:e} atol {:e}: {} RHS evaluations, {} steps ({} rejected)",
        a.rtol, a.atol, sol.stats.rhs_evals, sol.stats.accepted_steps, sol.stats.rejected_steps
    )?;
    print(&s)
}

pub fn limit_cycle(a: LimitCycleArgs) -> Result<()> {
    let g = throttle(&a.model, &a.throttle)?;
    let m = model(&a.model, g)?;
    let eq = surge::analysis::equilibrium(&m.characteristic, g)?;
    let y0 = [
        a.phi0.unwrap_or(eq.phi + 0.01),
        a.psi0.unwrap_or(m.characteristic.psi_c(eq.phi)),
    ];
    let opts = LimitCycleOptions {
        t_max: a.t_max,
        ..Default::default()
    };
    let out = find_limit_cycle(&m, y0, &opts)?;
    let lin = linearize(&m, eq)?;
    if a.json {
        let v = match out {
            LimitCycleOutcome::LimitCycle { cycle, stats, .. } => json!({
                "converged": true, "outcome": "limit_cycle", "g": g,
                "equilibrium": eq, "equilibrium_classification": lin.classification.as_str(),
                "period": cycle.period, "phi_min": cycle.phi_min, "phi_max": cycle.phi_max,
                "psi_min": cycle.psi_min, "psi_max": cycle.psi_max,
                "phi_amplitude": cycle.phi_amplitude, "psi_amplitude": cycle.psi_amplitude,
                "flow_reversal": cycle.flow_reversal, "crossings": cycle.crossings,
                "t_converged": cycle.t_converged, "residual": cycle.residual, "stats": stats,
            }),
            LimitCycleOutcome::Equilibrium {
                equilibrium,
                t,
                stats,
            } => json!({
                "converged": false, "outcome": "equilibrium", "g": g,
                "equilibrium": equilibrium, "equilibrium_classification": lin.classification.as_str(),
                "t_reached": t, "period": null, "phi_min": null, "phi_max": null, "psi_min": null, "psi_max": null,
                "flow_reversal": false, "stats": stats,
            }),
        };
        return print_json(&v);
    }
    let mut s = String::new();
    writeln!(
        s,
        "throttle g = {}   equilibrium [{}, {}]: {}",
        num(g),
        num(eq.phi),
        num(eq.psi),
        lin.classification
    )?;
    match out {
        LimitCycleOutcome::LimitCycle { cycle: c, .. } => {
            writeln!(
                s,
                "limit cycle      converged at t = {} ({} section crossings, return-map change {:.1e})",
                num(c.t_converged),
                c.crossings,
                c.residual
            )?;
            writeln!(s, "period           {}", num(c.period))?;
            writeln!(
                s,
                "phi              [{}, {}]   amplitude {}",
                num(c.phi_min),
                num(c.phi_max),
                num(c.phi_amplitude)
            )?;
            writeln!(
                s,
                "psi              [{}, {}]   amplitude {}",
                num(c.psi_min),
                num(c.psi_max),
                num(c.psi_amplitude)
            )?;
            writeln!(
                s,
                "flow reversal    {}",
                if c.flow_reversal {
                    "yes (deep surge: phi < 0)"
                } else {
                    "no (mild surge)"
                }
            )?;
        }
        LimitCycleOutcome::Equilibrium { t, .. } => {
            writeln!(
                s,
                "no limit cycle   the trajectory converges to the equilibrium (within 1e-7 by t = {})",
                num(t)
            )?;
        }
    }
    print(&s)
}
