//! Writing a map back out: long-form CSV and the GasTurb `.map` format (values in Rust's
//! shortest round-trip form, so reading the text back gives the same numbers exactly).

use super::compressor_map::CompressorMap;
use super::units::{FlowUnit, PressureQuantity};
use crate::error::{Result, SurgeError};
use std::fmt::Write;

/// A Moore–Greitzer cubic sampled as a non-dimensional map (flow `-`, pressure `psi`): on each
/// speed line `N` by the fan laws (`N² psi_c(phi/N)`), `points` flows from `from·W·N` to
/// `to·W·N` (the peak is at `2 W N`). For tests and benchmarks of map characteristics.
///
/// ```
/// let m = surge::map::sample_cubic_map(&surge::model::Cubic::default(), &[0.9, 1.0], 8, 2.0, 3.0).unwrap();
/// assert_eq!(m.lines.len(), 2);
/// assert!((m.lines[1].pressure[0] - 0.712).abs() < 1e-12);
/// ```
pub fn sample_cubic_map(
    c: &crate::model::Cubic,
    speeds: &[f64],
    points: usize,
    from: f64,
    to: f64,
) -> Result<CompressorMap> {
    use crate::model::Characteristic;
    let lines = speeds
        .iter()
        .map(|&n| {
            let flow: Vec<f64> = (0..points)
                .map(|i| n * c.w * (from + (to - from) * i as f64 / (points.max(2) - 1) as f64))
                .collect();
            let pressure = flow.iter().map(|&q| n * n * c.psi_c(q / n)).collect();
            super::SpeedLine {
                speed: n,
                flow,
                pressure,
                efficiency: None,
                beta: None,
            }
        })
        .collect();
    CompressorMap::new(
        "sampled cubic",
        FlowUnit::Dimensionless,
        PressureQuantity::Psi,
        lines,
        None,
    )
}

/// The map as long-form CSV (surge-line points as rows whose speed is `surge`).
///
/// ```
/// use surge::map::{read_csv_map, write_csv_map};
/// let text = "speed,flow[kg/s],pressure_ratio\n1,1,1.5\n1,2,1.45\n1,3,1.3\n";
/// let m = read_csv_map(text, "a.csv").unwrap();
/// assert_eq!(read_csv_map(&write_csv_map(&m), "b.csv").unwrap().lines, m.lines);
/// ```
pub fn write_csv_map(map: &CompressorMap) -> String {
    let mut s = String::new();
    let eff = map.lines.iter().all(|l| l.efficiency.is_some());
    let _ = write!(
        s,
        "speed,flow[{}],{}",
        map.flow_unit.as_str(),
        map.pressure.column()
    );
    s.push_str(if eff { ",efficiency\n" } else { "\n" });
    for l in &map.lines {
        for i in 0..l.flow.len() {
            let _ = write!(s, "{},{},{}", l.speed, l.flow[i], l.pressure[i]);
            match (&l.efficiency, eff) {
                (Some(e), true) => {
                    let _ = writeln!(s, ",{}", e[i]);
                }
                _ => s.push('\n'),
            }
        }
    }
    if let Some(sl) = &map.surge_line {
        for &(q, p) in sl {
            let _ = write!(s, "surge,{q},{p}");
            s.push_str(if eff { ",\n" } else { "\n" });
        }
    }
    s
}

/// The map in the GasTurb `.map` format (needs a pressure-ratio map in kg/s with the same number
/// of points on every speed line; beta runs from 0 to 1 over the points; rows wrap every 5 values).
pub fn write_gasturb_map(map: &CompressorMap, title: &str) -> Result<String> {
    let bad = |reason: &str| SurgeError::InvalidData {
        name: "map".into(),
        reason: reason.into(),
    };
    if map.pressure != PressureQuantity::PressureRatio
        || !matches!(map.flow_unit, FlowUnit::KgPerS | FlowUnit::Dimensionless)
    {
        return Err(bad(
            "the .map format holds mass flow in kg/s and pressure ratio",
        ));
    }
    let cols = map.lines[0].flow.len();
    if map.lines.iter().any(|l| l.flow.len() != cols) {
        return Err(bad(
            "the .map format needs the same number of points on every speed line",
        ));
    }
    if cols > 998 || map.lines.len() > 9999 {
        return Err(bad("too many points for the R.C cell"));
    }
    let mut s = format!("99 {title}\n");
    let rc = format!("{}.{:03}", map.lines.len() + 1, cols + 1);
    let table = |s: &mut String, name: &str, value: &dyn Fn(usize, usize) -> f64| {
        let _ = writeln!(s, "{name}");
        let betas: Vec<String> = (0..cols)
            .map(|j| format!("{}", j as f64 / (cols - 1) as f64))
            .collect();
        wrap(s, &rc, &betas);
        for (r, l) in map.lines.iter().enumerate() {
            let vals: Vec<String> = (0..cols).map(|j| format!("{}", value(r, j))).collect();
            wrap(s, &format!("{}", l.speed), &vals);
        }
        s.push('\n');
    };
    table(&mut s, "Mass Flow", &|r, j| map.lines[r].flow[j]);
    if map.lines.iter().all(|l| l.efficiency.is_some()) {
        table(&mut s, "Efficiency", &|r, j| {
            map.lines[r].efficiency.as_ref().map_or(0.0, |e| e[j])
        });
    }
    table(&mut s, "Pressure Ratio", &|r, j| map.lines[r].pressure[j]);
    if let Some(sl) = &map.surge_line {
        let _ = writeln!(s, "Surge Line");
        let flows: Vec<String> = sl.iter().map(|p| format!("{}", p.0)).collect();
        let prs: Vec<String> = sl.iter().map(|p| format!("{}", p.1)).collect();
        wrap(&mut s, &format!("2.{:03}", sl.len() + 1), &flows);
        wrap(&mut s, "1.0", &prs);
    }
    Ok(s)
}

fn wrap(s: &mut String, first: &str, vals: &[String]) {
    let _ = write!(s, "{first:>10}");
    for (i, v) in vals.iter().enumerate() {
        if i > 0 && i % 5 == 0 {
            s.push_str("\n          ");
        }
        let _ = write!(s, " {v}");
    }
    s.push('\n');
}
