//! Surge margins of an operating point, in the conventions engineers use.

use super::characteristic::MapCharacteristic;

/// The surge margins of one operating point (each named by its convention).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SurgeMargins {
    /// Speed of the operating point.
    pub speed: f64,
    /// Surge flow at that speed (map units).
    pub surge_flow: f64,
    /// Surge pressure (PR or head) at that speed (map units).
    pub surge_pressure: f64,
    /// `(Q_op − Q_surge)/Q_op` at constant speed (API 617 style).
    pub flow_margin_of_operating: f64,
    /// `(Q_op − Q_surge)/Q_surge` at constant speed.
    pub flow_margin_of_surge: f64,
    /// `(PR_surge − PR_op)/PR_op` at constant flow, `PR_surge` from the map's surge line, else the
    /// line through the per-speed surge points (`None` when the flow is outside it).
    pub pressure_margin: Option<f64>,
}

/// Margins of the operating point `(flow, pressure)` (map units) at `speed`.
///
/// ```
/// use surge::map::{read_csv_map, surge_margins, MapCharacteristic, MapOptions};
/// let text = "speed,flow[kg/s],pressure_ratio\n1,10,1.5\n1,12,1.45\n1,14,1.3\n1,16,1.1\n";
/// let mc = MapCharacteristic::new(read_csv_map(text, "m.csv").unwrap(), None, MapOptions::default()).unwrap();
/// let m = surge_margins(&mc, 1.0, 12.5, 1.42);
/// assert!((m.flow_margin_of_operating - (12.5 - 10.0) / 12.5).abs() < 1e-12);
/// assert!((m.flow_margin_of_surge - 0.25).abs() < 1e-12);
/// ```
pub fn surge_margins(
    map: &MapCharacteristic,
    speed: f64,
    flow: f64,
    pressure: f64,
) -> SurgeMargins {
    let s = &map.scaling;
    let (phi_s, psi_s) = map.surge_point_at(speed);
    let (qs, ps) = (s.flow(phi_s), s.pressure(psi_s));
    // The surge line through the per-speed surge points, as (flow, pressure), flows increasing.
    let pts: Vec<(f64, f64)> = match &map.map.surge_line {
        Some(sl) => sl.clone(),
        None => {
            let mut p: Vec<(f64, f64)> = map
                .lines()
                .iter()
                .map(|l| (s.flow(l.surge.0), s.pressure(l.surge.1)))
                .collect();
            p.sort_by(|a, b| a.0.total_cmp(&b.0));
            p
        }
    };
    let pr_surge = if pts.len() >= 2 && flow >= pts[0].0 && flow <= pts[pts.len() - 1].0 {
        let k = pts.partition_point(|p| p.0 <= flow).clamp(1, pts.len() - 1);
        let (a, b) = (pts[k - 1], pts[k]);
        Some(a.1 + (b.1 - a.1) * (flow - a.0) / (b.0 - a.0))
    } else {
        None
    };
    SurgeMargins {
        speed,
        surge_flow: qs,
        surge_pressure: ps,
        flow_margin_of_operating: (flow - qs) / flow,
        flow_margin_of_surge: (flow - qs) / qs,
        pressure_margin: pr_surge.map(|p| (p - pressure) / pressure),
    }
}
