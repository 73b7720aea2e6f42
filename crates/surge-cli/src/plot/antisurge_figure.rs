//! The operating point's paths on the map with the surge limit and control lines.

use super::{Figure, GREY, Kind, SURGE};
use plotters::style::RGBColor;
use surge::control::SurgeLines;
use surge::sim::PathPoint;

/// Paths `(label, points, colour)` on the (flow, pressure) plane with the SLL, the SCL and (if
/// any) the recycle-trip line.
pub fn map_paths_figure(
    name: &str,
    title: &str,
    lines: &SurgeLines,
    paths: &[(&str, &[PathPoint], RGBColor)],
) -> Figure {
    // Frame the paths (the lines run on beyond them, up to the frame's top).
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in paths.iter().flat_map(|p| p.1.iter()) {
        (x0, x1, y0, y1) = (x0.min(p.phi), x1.max(p.phi), y0.min(p.psi), y1.max(p.psi));
    }
    let framed = x1 > x0 && y1 > y0;
    let (dx, dy) = (0.08 * (x1 - x0), 0.08 * (y1 - y0));
    let psi_max = if framed {
        y1 + dy
    } else {
        lines.sll.iter().map(|p| p.0).fold(0.0f64, f64::max) * 1.05
    };
    let psi_min = if framed { (y0 - dy).max(0.0) } else { 0.0 };
    let grid: Vec<f64> = (1..=200)
        .map(|i| psi_min + (psi_max - psi_min) * i as f64 / 200.0)
        .collect();
    let curve = |f: &dyn Fn(f64) -> f64| grid.iter().map(|&p| (f(p), p)).collect::<Vec<_>>();
    let mut fig = Figure::new(name, title, "compressor flow φ", "plenum pressure rise ψ")
        .add(
            "surge limit line (SLL)",
            curve(&|p| lines.sll_flow(p)),
            SURGE,
            Kind::Solid,
        )
        .add(
            &format!("surge control line (SCL, {:.0} %)", 100.0 * lines.margin),
            curve(&|p| lines.scl_flow(p, 0)),
            GREY,
            Kind::Dashed,
        );
    if lines.trip_margin.is_some() {
        fig = fig.add(
            "recycle-trip line",
            curve(&|p| lines.trip_flow(p).unwrap_or(f64::NAN)),
            SURGE,
            Kind::Dashed,
        );
    }
    if framed {
        fig = fig.xr(x0 - dx, x1 + dx).yr(y0 - dy, y1 + dy);
    }
    for (label, pts, color) in paths {
        fig = fig.add(
            label,
            pts.iter().map(|p| (p.phi, p.psi)).collect(),
            *color,
            Kind::Solid,
        );
    }
    fig
}
