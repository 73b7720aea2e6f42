//! The compressor map as engineers draw it: speed lines, surge line, extension, operating point
//! and surge cycle, in the map's own units.

use super::{BLUE, Figure, GREEN, GREY, INK, Kind, ORANGE, PURPLE, RED, SKY, SURGE};
use crate::map_study::MapStudy;
use anyhow::{Result, bail};
use std::path::Path;

const LINE_COLOURS: [plotters::style::RGBColor; 6] = [BLUE, GREEN, PURPLE, SKY, ORANGE, GREY];

/// The map figure of a study.
pub fn map_figure(st: &MapStudy, name: &str) -> Figure {
    let m = &st.map;
    let sc = m.scaling;
    let unit = m.map.flow_unit.as_str();
    let y_label = match m.map.pressure {
        surge::map::PressureQuantity::PressureRatio => "pressure ratio p2/p1 (–)".to_string(),
        q => q.column().replace('[', " (").replace(']', ")"),
    };
    let mut fig = Figure::new(
        name,
        &format!("Compressor map: {}", short(&m.map.source)),
        &format!("flow ({unit})"),
        &y_label,
    );
    let shown: Vec<_> = m
        .lines()
        .iter()
        .filter(|l| st.speeds.contains(&l.speed))
        .collect();
    let y_span = {
        let ys = shown
            .iter()
            .flat_map(|l| l.points().map(|p| sc.pressure(p.1)));
        let (a, b) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
            (a.min(y), b.max(y))
        });
        if b > a { b - a } else { 1.0 }
    };
    for (k, l) in shown.iter().enumerate() {
        let c = LINE_COLOURS[k % LINE_COLOURS.len()];
        let (q0, q1) = (l.surge.0, l.max_flow());
        let data: Vec<(f64, f64)> = (0..=80)
            .map(|i| {
                let phi = q0 + (q1 - q0) * i as f64 / 80.0;
                (sc.flow(phi), sc.pressure(l.eval(phi).0))
            })
            .collect();
        // The extension from shut-off (zero flow) to the surge point, dashed.
        let ext: Vec<(f64, f64)> = (0..=40)
            .map(|i| {
                let phi = q0 * i as f64 / 40.0;
                (sc.flow(phi), sc.pressure(l.eval(phi).0))
            })
            .collect();
        let pts: Vec<(f64, f64)> = l
            .points()
            .map(|(p, q)| (sc.flow(p), sc.pressure(q)))
            .collect();
        // The name sits just above the line, past its middle (the lines fall to the right).
        let end = (data[52].0, data[52].1 + 0.045 * y_span);
        let label = if k == 0 {
            "speed lines (N = speed/design)"
        } else {
            ""
        };
        fig = fig
            .note(end.0, end.1, &format!(" N = {}", speed_label(l.speed)))
            .add(label, data, c, Kind::Solid)
            .add("", pts, c, Kind::Markers)
            .add(
                if k == 0 {
                    if shown.iter().all(|l| l.shut_off_source.is_default()) {
                        "extension to shut-off (default rule)"
                    } else if shown.iter().all(|l| !l.shut_off_source.is_default()) {
                        "extension to shut-off (given)"
                    } else {
                        "extension to shut-off (given or default rule)"
                    }
                } else {
                    ""
                },
                ext,
                c,
                Kind::Dashed,
            );
    }
    let mut surge: Vec<(f64, f64)> = m
        .lines()
        .iter()
        .map(|l| (sc.flow(l.surge.0), sc.pressure(l.surge.1)))
        .collect();
    if let Some(sl) = &m.map.surge_line {
        surge = sl.clone();
    }
    let label = if m.map.surge_line.is_some() {
        "surge line (map)"
    } else {
        "surge line (peaks of the speed lines)"
    };
    fig = fig.add(label, surge, SURGE, Kind::Solid);
    if let Some(op) = &st.op {
        if let Some(c) = &op.cycle {
            fig = fig.add(
                &format!("surge cycle ({:.3} s)", c.period_s),
                c.orbit.clone(),
                INK,
                Kind::Solid,
            );
        }
        fig = fig.add(
            "operating point",
            vec![(op.flow, op.pressure)],
            RED,
            Kind::Markers,
        );
    } else if let Some(q) = st.json["operating_point"]["flow"].as_f64() {
        let key = surge_scenario::summary::pressure_key(m.map.pressure);
        if let Some(p) = st.json["operating_point"][key].as_f64() {
            fig = fig.add("operating point", vec![(q, p)], RED, Kind::Markers);
        }
    }
    // Room on the right for the speed-line names.
    let xs = fig
        .series
        .iter()
        .flat_map(|s| s.points.iter().map(|p| p.0))
        .filter(|x| x.is_finite());
    let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    if x1 > x0 {
        fig = fig.xr(x0 - 0.02 * (x1 - x0), x1 + 0.12 * (x1 - x0));
    }
    fig
}

fn short(source: &str) -> String {
    Path::new(source)
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| source.to_string())
}

pub fn write_figure(fig: &Figure, path: &Path) -> Result<()> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .as_deref()
    {
        Some("svg") => crate::output::write_atomic(path, fig.svg()?.as_bytes()),
        Some("png") => {
            // plotters writes a path: render beside the target, then write the bytes where
            // the target is (a regular file atomically, a special file in place).
            let dir = match crate::output::output_target(path)? {
                crate::output::OutputTarget::Regular(p) => p
                    .parent()
                    .filter(|d| !d.as_os_str().is_empty())
                    .map(Path::to_path_buf)
                    .unwrap_or_else(|| ".".into()),
                crate::output::OutputTarget::Special(_) => std::env::temp_dir(),
            };
            let tmp = dir.join(format!(".plot-{}.png", std::process::id()));
            crate::output::register_temp(&tmp);
            let bytes = fig.png(&tmp).and_then(|()| Ok(std::fs::read(&tmp)?));
            let _ = std::fs::remove_file(&tmp);
            crate::output::unregister_temp(&tmp);
            crate::output::write_atomic(path, &bytes?)
        }
        _ => bail!(
            "--plot {}: give a file ending in .svg or .png",
            path.display()
        ),
    }
}

/// A speed line's label: four decimals, trailing zeros dropped (a map's single-precision
/// `0.99999994` reads `1`).
///
/// ```
/// assert_eq!(surge_cli::plot::speed_label(0.99999994), "1");
/// assert_eq!(surge_cli::plot::speed_label(0.85), "0.85");
/// ```
pub fn speed_label(n: f64) -> String {
    let s = format!("{n:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    s.to_string()
}
