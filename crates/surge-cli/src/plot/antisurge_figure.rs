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
    let psi_max = paths
        .iter()
        .flat_map(|p| p.1.iter().map(|q| q.psi))
        .chain(lines.sll.iter().map(|p| p.0))
        .fold(0.0f64, f64::max)
        * 1.05;
    let grid: Vec<f64> = (1..=200).map(|i| psi_max * i as f64 / 200.0).collect();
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
