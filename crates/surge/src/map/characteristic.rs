//! A map as a [`Characteristic`]: each speed line interpolated, extended left of its surge point
//! with a Moore–Greitzer-shaped cubic, and the lines blended across speed by the fan laws.

use super::compressor_map::CompressorMap;
use super::fit::{CubicFit, fit_cubic};
use super::pchip::Pchip;
use super::units::{FlowUnit, PressureQuantity};
use crate::error::{Result, SurgeError};
use crate::machine::Machine;
use crate::model::Characteristic;
use std::sync::Arc;

/// How a map's units become the model's `(phi, psi)`: `phi = flow · flow_factor`,
/// `psi = rise · rise_factor`, with `rise = PR − 1` for a pressure-ratio map, the head otherwise.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Scaling {
    /// `phi` per unit of the map's flow.
    pub flow_factor: f64,
    /// `psi` per unit of the map's pressure rise.
    pub rise_factor: f64,
    /// What the map's pressure column is.
    pub quantity: PressureQuantity,
    /// `"map"` (no machine: `phi` is the map's flow, `psi` is `PR − 1` or the head) or
    /// `"greitzer"` (with a machine: `phi = m/(rho_1 A_c U)`, `psi = Δp/(½ rho_1 U²)`).
    pub units: &'static str,
}

impl Scaling {
    /// No machine: the map's own units.
    pub fn map_units(map: &CompressorMap) -> Scaling {
        Scaling {
            flow_factor: 1.0,
            rise_factor: 1.0,
            quantity: map.pressure,
            units: "map",
        }
    }

    /// Greitzer's non-dimensional units of `machine` (its tip speed at design speed).
    pub fn greitzer(map: &CompressorMap, machine: &Machine) -> Scaling {
        let flow_factor = match map.flow_unit {
            FlowUnit::Dimensionless => 1.0,
            u if u.is_volumetric() => u.to_si() * machine.density() / machine.reference_flow(),
            u => u.to_si() / machine.reference_flow(),
        };
        let rise_factor = match map.pressure {
            PressureQuantity::PressureRatio => machine.p1 / machine.reference_pressure(),
            PressureQuantity::Psi => 1.0,
            q => q.head_to_si() / machine.reference_head(),
        };
        Scaling {
            flow_factor,
            rise_factor,
            quantity: map.pressure,
            units: "greitzer",
        }
    }

    /// Map flow → `phi`.
    pub fn phi(&self, flow: f64) -> f64 {
        flow * self.flow_factor
    }
    /// `phi` → map flow.
    pub fn flow(&self, phi: f64) -> f64 {
        phi / self.flow_factor
    }
    /// Map pressure (PR or head) → `psi`.
    pub fn psi(&self, pressure: f64) -> f64 {
        self.quantity.rise(pressure) * self.rise_factor
    }
    /// `psi` → map pressure.
    pub fn pressure(&self, psi: f64) -> f64 {
        self.quantity.from_rise(psi / self.rise_factor)
    }
}

/// Where a speed line's surge point came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SurgeSource {
    /// The intersection with the map's surge line.
    SurgeLine,
    /// The highest point of the speed line.
    Peak,
    /// The surge line does not meet this speed line (not even extrapolated by one segment):
    /// the line's surge end (beta = 1, its smallest flow) is taken instead.
    LineEnd,
}

impl SurgeSource {
    /// In words, for tables.
    pub fn as_str(self) -> &'static str {
        match self {
            SurgeSource::SurgeLine => "surge line",
            SurgeSource::Peak => "peak",
            SurgeSource::LineEnd => "line end (the surge line misses it)",
        }
    }
}

/// Where an extension's shut-off rise `psi_c(0)` came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ShutOffSource {
    /// Given for this speed line.
    Line,
    /// Given at design speed and scaled by `N²`.
    Design,
    /// The default rule: the least-squares Moore–Greitzer fit's shut-off, inside the bounds.
    Fit,
    /// The default rule: the fit's shut-off lay outside `[SHUT_OFF_BOUNDS]·psi_surge` (or there was
    /// no fit), so the nearer bound.
    Bound,
}

impl ShutOffSource {
    /// True for the default rule (nothing given).
    pub fn is_default(self) -> bool {
        matches!(self, ShutOffSource::Fit | ShutOffSource::Bound)
    }
}

/// The default shut-off rule's bounds, as fractions of the surge point's rise `psi_surge`: the
/// least-squares Moore–Greitzer fit's `psi_c0`, clamped into `[0.3, 0.95]·psi_surge` (positive,
/// and below the surge head; where the line has no fit, `0.3·psi_surge`).
pub const SHUT_OFF_BOUNDS: [f64; 2] = [0.3, 0.95];

/// Options for turning a map into a characteristic.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MapOptions {
    /// Shut-off pressure rise `psi_c(0)` at design speed, in `psi` units (scaled by `N²` on the
    /// other lines). Default: the rule of [`SHUT_OFF_BOUNDS`] on each line.
    pub shut_off: Option<f64>,
    /// Shut-off per speed line, `(speed, pressure)` with the pressure in the map's own unit (a
    /// pressure ratio `PR_0 > 1` for a pressure-ratio map); wins over `shut_off` on its line.
    pub shut_off_lines: Vec<(f64, f64)>,
    /// `Some(B)`: shape the extension so that the Greitzer model with this `B` (design-speed
    /// units) loses stability at the map's surge line, not left of it: the extension meets the
    /// surge point with the slope `1.02 phi_s/(2 B² psi_s)` (a kink where the data's slope is
    /// lower). `None`: the extension continues the data's slope (C¹).
    pub onset_on_surge_line: Option<f64>,
}

/// One speed line as a curve `psi(phi)`.
#[derive(Debug, Clone, PartialEq)]
pub struct LineCurve {
    /// Speed (fraction of design).
    pub speed: f64,
    curve: Pchip,
    /// Surge point `(phi, psi)`.
    pub surge: (f64, f64),
    /// Slope of the data at the surge point (the extension continues it).
    pub surge_slope: f64,
    /// Where the surge point came from.
    pub surge_source: SurgeSource,
    /// Extension `c0 + c2 u² + c3 u³`, `u = phi − extension_start`, left of the surge point.
    pub extension: [f64; 3],
    /// Where the extension's rise starts (0 normally). Where the onset is put on the surge line
    /// and the slope it needs cannot be reached from `phi = 0`, the rise is compressed into the
    /// last `2 (psi_s − c0)/slope` of flow before the surge point (a quadratic), with a flat
    /// shut-off plateau `c0` from there to zero flow and `c0 + c2 phi²` in reverse flow.
    pub extension_start: f64,
    /// Where the extension's shut-off `c0` came from.
    pub shut_off_source: ShutOffSource,
    /// The extension's slope at the surge point (equals `surge_slope` unless the extension was
    /// shaped to put the onset on the surge line).
    pub extension_slope: f64,
    /// A vertical choke segment, `(phi, psi_knee, psi_lowest)`: the data's top and bottom at its
    /// largest flow. The model replaces it by a steep finite slope: the curve falls from the knee
    /// to the lowest point over 0.1 % more flow ([`CHOKE_WIDTH`]), and on with that slope.
    pub choke: Option<(f64, f64, f64)>,
    /// The least-squares cubic fit of the line's points (`None` when the points have no
    /// Moore–Greitzer peak).
    pub fit: Option<CubicFit>,
    last: (f64, f64, f64),
}

impl LineCurve {
    /// `(psi, dpsi/dphi)` at `phi`.
    #[inline]
    pub fn eval(&self, phi: f64) -> (f64, f64) {
        if phi < self.surge.0 {
            let [c0, c2, c3] = self.extension;
            let u = phi - self.extension_start;
            if self.extension_start == 0.0 || u >= 0.0 {
                (c0 + u * u * (c2 + c3 * u), u * (2.0 * c2 + 3.0 * c3 * u))
            } else if phi >= 0.0 {
                (c0, 0.0)
            } else {
                (c0 + c2 * phi * phi, 2.0 * c2 * phi)
            }
        } else if phi > self.last.0 {
            (self.last.1 + self.last.2 * (phi - self.last.0), self.last.2)
        } else {
            self.curve.eval_with_slope(phi)
        }
    }

    /// The data points `(phi, psi)` of the line.
    pub fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.curve
            .x()
            .iter()
            .copied()
            .zip(self.curve.y().iter().copied())
    }

    /// The largest flow with data.
    pub fn max_flow(&self) -> f64 {
        self.last.0
    }
}

/// The flow (relative to the knee's) over which a vertical choke segment falls in the model.
pub const CHOKE_WIDTH: f64 = 1e-3;

/// A compressor map as a family of characteristics `psi_c(phi; N)`.
///
/// Along a speed line: PCHIP through the points (C¹, no overshoot). Left of the surge point (the
/// surge line's intersection, else the line's peak): the cubic `c0 + c2 phi² + c3 phi³` with zero
/// slope at shut-off (the Moore–Greitzer shape), through the shut-off rise `c0` at `phi = 0`, and
/// joining the data with the same value and the same (measured) slope at the surge point; it
/// continues into reverse flow. Right of the last point: the end slope, linearly. Across speeds,
/// lines are blended in fan-law coordinates, `psi_c(phi; N) = N² Σ w_i psi_i(phi N_i/N)/N_i²`
/// with linear weights in `N` between the two neighbouring lines (continuous in `N`, exact for a
/// map that obeys the fan laws); outside the speed range the nearest line is scaled by the fan laws.
#[derive(Debug, Clone)]
pub struct MapCharacteristic {
    /// The map as read.
    pub map: Arc<CompressorMap>,
    /// Its units → `(phi, psi)`.
    pub scaling: Scaling,
    lines: Vec<Arc<LineCurve>>,
}

impl MapCharacteristic {
    /// Build the characteristic family. Errors name the speed line (a surge line that does not
    /// cross it, a line without a usable shut-off rise).
    ///
    /// ```
    /// use surge::map::{CompressorMap, FlowUnit, MapCharacteristic, MapOptions, PressureQuantity, Scaling, SpeedLine};
    /// use surge::model::{Characteristic, Cubic};
    /// let c = Cubic::default();
    /// let flow: Vec<f64> = (0..7).map(|i| 0.5 + 0.05 * i as f64).collect();
    /// let pressure = flow.iter().map(|&q| 1.0 + c.psi_c(q)).collect();
    /// let line = SpeedLine { speed: 1.0, flow, pressure, efficiency: None, beta: None };
    /// let map = CompressorMap::new("cubic", FlowUnit::Dimensionless, PressureQuantity::PressureRatio, vec![line], None).unwrap();
    /// let mc = MapCharacteristic::new(map, None, MapOptions::default()).unwrap();
    /// let at1 = mc.at_speed(1.0);
    /// // left of the peak the extension is the cubic itself
    /// assert!((at1.psi_c(0.3) - c.psi_c(0.3)).abs() < 1e-9);
    /// ```
    pub fn new(map: CompressorMap, machine: Option<&Machine>, options: MapOptions) -> Result<Self> {
        let scaling = match machine {
            Some(m) => Scaling::greitzer(&map, m),
            None => Scaling::map_units(&map),
        };
        let surge_line: Option<Vec<(f64, f64)>> = map.surge_line.as_ref().map(|sl| {
            sl.iter()
                .map(|&(q, p)| (scaling.phi(q), scaling.psi(p)))
                .collect()
        });
        let mut lines = Vec::with_capacity(map.lines.len());
        for l in &map.lines {
            let err = |reason: String| SurgeError::InvalidMap {
                source_name: map.source.clone(),
                table: format!("speed line {}", l.speed),
                line: 0,
                value: String::new(),
                reason,
            };
            let mut phi: Vec<f64> = l.flow.iter().map(|&q| scaling.phi(q)).collect();
            let mut psi: Vec<f64> = l.pressure.iter().map(|&p| scaling.psi(p)).collect();
            // The data polyline (surge end to choke end), for the surge-line intersection.
            let polyline: Vec<(f64, f64)> = phi.iter().copied().zip(psi.iter().copied()).collect();
            // A vertical choke segment: keep its knee, and reach its lowest point over
            // CHOKE_WIDTH more flow (a steep finite slope the integrators can follow).
            let n = phi.len();
            let first_max = phi.iter().position(|&x| x == phi[n - 1]).unwrap_or(n - 1);
            let choke = if first_max < n - 1 {
                let (x, top, low) = (phi[n - 1], psi[first_max], psi[n - 1]);
                phi.truncate(first_max + 1);
                psi.truncate(first_max + 1);
                if low < top {
                    phi.push(x * (1.0 + CHOKE_WIDTH));
                    psi.push(low);
                }
                Some((x, top, low))
            } else {
                None
            };
            let curve = Pchip::new(phi.clone(), psi.clone()).map_err(|e| err(e.to_string()))?;
            let (surge_phi, source) = match &surge_line {
                Some(sl) => match intersect_polylines(&polyline, sl) {
                    Some(x) => (x, SurgeSource::SurgeLine),
                    None => (phi[0], SurgeSource::LineEnd),
                },
                None => {
                    let k = (0..psi.len()).fold(0, |k, i| if psi[i] > psi[k] { i } else { k });
                    if k == psi.len() - 1 {
                        return Err(err("the pressure rises up to the last point: no peak to take as the surge point; give a surge line".into()));
                    }
                    (phi[k], SurgeSource::Peak)
                }
            };
            // The fit of the data right of the surge point (what the dynamics uses there).
            let keep: Vec<usize> = (0..phi.len())
                .filter(|&i| phi[i] >= surge_phi * (1.0 - 1e-9))
                .collect();
            let fit = if keep.len() >= 3 {
                fit_cubic(
                    &keep.iter().map(|&i| phi[i]).collect::<Vec<_>>(),
                    &keep.iter().map(|&i| psi[i]).collect::<Vec<_>>(),
                )
                .ok()
            } else {
                fit_cubic(&phi, &psi).ok()
            };
            let (psi_s, slope_s) = curve.eval_with_slope(surge_phi);
            if !(psi_s > 0.0) {
                return Err(err(format!(
                    "the surge point's pressure rise {} (at flow {}) is not positive: no compression to extend from",
                    scaling.pressure(psi_s),
                    scaling.flow(surge_phi)
                )));
            }
            let given_line = options
                .shut_off_lines
                .iter()
                .find(|(n, _)| (n - l.speed).abs() <= 1e-6 * l.speed);
            let (c0, shut_off_source) = match (given_line, options.shut_off, &fit) {
                (Some(&(_, p)), _, _) => (scaling.psi(p), ShutOffSource::Line),
                (None, Some(s), _) => (s * l.speed * l.speed, ShutOffSource::Design),
                (None, None, f) => {
                    let [lo, hi] = SHUT_OFF_BOUNDS;
                    match f.map(|f| f.cubic.psi_c0) {
                        Some(c) if c >= lo * psi_s && c <= hi * psi_s => (c, ShutOffSource::Fit),
                        Some(c) if c > hi * psi_s => (hi * psi_s, ShutOffSource::Bound),
                        _ => (lo * psi_s, ShutOffSource::Bound),
                    }
                }
            };
            let what = match shut_off_source {
                ShutOffSource::Line => "the given shut-off (shut_off_lines)",
                ShutOffSource::Design => "the given shut-off (shut_off, scaled by N²)",
                _ => "the default shut-off",
            };
            if !(c0 > 0.0) {
                return Err(err(format!(
                    "{what} {} is not above zero rise: the extension left of surge must keep a positive shut-off head",
                    scaling.pressure(c0)
                )));
            }
            let delta = psi_s - c0;
            if !(delta > 0.0) {
                return Err(err(format!(
                    "{what} {} is not below the surge point's {}: the extension would not rise towards surge",
                    scaling.pressure(c0),
                    scaling.pressure(psi_s)
                )));
            }
            let ext_slope = match options.onset_on_surge_line {
                Some(b) => slope_s.max(1.02 * surge_phi / (2.0 * b * b * psi_s)),
                None => slope_s,
            };
            // The rise spans [start, surge_phi]: all of it, unless the slope needs a shorter span.
            let start = if ext_slope * surge_phi > 3.0 * delta {
                surge_phi - 2.0 * delta / ext_slope
            } else {
                0.0
            };
            let xs = surge_phi - start;
            let c3 = (ext_slope * xs - 2.0 * delta) / (xs * xs * xs);
            let c2 = (3.0 * delta - ext_slope * xs) / (xs * xs);
            let m = phi.len();
            let (_, end_slope) = curve.eval_with_slope(phi[m - 1]);
            lines.push(Arc::new(LineCurve {
                speed: l.speed,
                last: (phi[m - 1], psi[m - 1], end_slope),
                curve,
                surge: (surge_phi, psi_s),
                surge_slope: slope_s,
                surge_source: source,
                extension: [c0, c2, c3],
                extension_start: start,
                shut_off_source,
                extension_slope: ext_slope,
                choke,
                fit,
            }));
        }
        Ok(MapCharacteristic {
            map: Arc::new(map),
            scaling,
            lines,
        })
    }

    /// The speed lines as curves.
    pub fn lines(&self) -> &[Arc<LineCurve>] {
        &self.lines
    }

    /// Neighbouring lines and weights at speed `n`: `(i, j, t)` with `psi = (1−t) line_i + t line_j`.
    fn bracket(&self, n: f64) -> (usize, usize, f64) {
        let k = self.lines.len();
        if n <= self.lines[0].speed {
            return (0, 0, 0.0);
        }
        if n >= self.lines[k - 1].speed {
            return (k - 1, k - 1, 0.0);
        }
        let j = self.lines.partition_point(|l| l.speed <= n);
        let (a, b) = (self.lines[j - 1].speed, self.lines[j].speed);
        (j - 1, j, (n - a) / (b - a))
    }

    /// The characteristic at speed `n` (fraction of design).
    pub fn at_speed(&self, n: f64) -> MapLine {
        let (i, j, t) = self.bracket(n);
        let part = |k: usize, w: f64| {
            let s = self.lines[k].speed;
            (self.lines[k].clone(), s / n, w * (n / s) * (n / s))
        };
        let a = part(i, 1.0 - t);
        let b = if t > 0.0 { Some(part(j, t)) } else { None };
        let hi = [Some(&a), b.as_ref()]
            .into_iter()
            .flatten()
            .map(|(l, f, _)| l.max_flow() / f)
            .fold(0.0, f64::max);
        MapLine { speed: n, a, b, hi }
    }

    /// `(psi_c, d psi_c / d phi)` at flow `phi` and speed `n` (what [`MapLine`] evaluates,
    /// without building one).
    #[inline]
    pub fn eval(&self, phi: f64, n: f64) -> (f64, f64) {
        let (i, j, t) = self.bracket(n);
        let part = |k: usize, w: f64| {
            let l = &self.lines[k];
            let f = l.speed / n;
            let w = w * (n / l.speed) * (n / l.speed);
            let (p, s) = l.eval(phi * f);
            (w * p, w * f * s)
        };
        let (mut psi, mut slope) = part(i, 1.0 - t);
        if t > 0.0 {
            let (p, s) = part(j, t);
            psi += p;
            slope += s;
        }
        (psi, slope)
    }

    /// The surge point `(phi, psi)` at speed `n`, blended like the characteristic.
    pub fn surge_point_at(&self, n: f64) -> (f64, f64) {
        let (i, j, t) = self.bracket(n);
        let reduced = |k: usize| {
            let l = &self.lines[k];
            (l.surge.0 / l.speed, l.surge.1 / (l.speed * l.speed))
        };
        let (pa, sa) = reduced(i);
        let (pb, sb) = reduced(j);
        (
            n * ((1.0 - t) * pa + t * pb),
            n * n * ((1.0 - t) * sa + t * sb),
        )
    }
}

/// Where a speed line's data polyline (surge end first) meets the surge line (both
/// `(phi, psi)`), as the flow of the crossing. A surge-line end a rounding error off the speed
/// line (1e-4 relative) still meets it: the surge line is extended by one segment's length at
/// each end. Of several crossings the one of largest flow counts (the conservative one).
fn intersect_polylines(line: &[(f64, f64)], sl: &[(f64, f64)]) -> Option<f64> {
    let k = sl.len();
    let ext = |a: (f64, f64), b: (f64, f64)| (b.0 + (b.0 - a.0), b.1 + (b.1 - a.1));
    let mut s: Vec<(f64, f64)> = Vec::with_capacity(k + 2);
    s.push(ext(sl[1], sl[0]));
    s.extend_from_slice(sl);
    s.push(ext(sl[k - 2], sl[k - 1]));
    let scale_x = line.iter().chain(sl).fold(0.0f64, |m, p| m.max(p.0.abs()));
    let scale_y = line.iter().chain(sl).fold(0.0f64, |m, p| m.max(p.1.abs()));
    let tol = 1e-4;
    let mut best: Option<f64> = None;
    for w in line.windows(2) {
        for v in s.windows(2) {
            if let Some(x) = segment_crossing(w[0], w[1], v[0], v[1], scale_x, scale_y, tol) {
                best = Some(best.map_or(x, |b: f64| b.max(x)));
            }
        }
    }
    best
}

/// The crossing of segments `p0–p1` and `q0–q1` (coordinates scaled by `sx`, `sy`), its flow;
/// parameters may overshoot by `tol` (rounding of the file's numbers).
fn segment_crossing(
    p0: (f64, f64),
    p1: (f64, f64),
    q0: (f64, f64),
    q1: (f64, f64),
    sx: f64,
    sy: f64,
    tol: f64,
) -> Option<f64> {
    let (ax, ay) = ((p1.0 - p0.0) / sx, (p1.1 - p0.1) / sy);
    let (bx, by) = ((q1.0 - q0.0) / sx, (q1.1 - q0.1) / sy);
    let (cx, cy) = ((q0.0 - p0.0) / sx, (q0.1 - p0.1) / sy);
    let den = ax * by - ay * bx;
    if den.abs() < 1e-300 {
        return None;
    }
    let t = (cx * by - cy * bx) / den;
    let u = (cx * ay - cy * ax) / den;
    let inside = |v: f64| (-tol..=1.0 + tol).contains(&v);
    (inside(t) && inside(u)).then(|| p0.0 + t.clamp(0.0, 1.0) * (p1.0 - p0.0))
}

/// The characteristic of a map at one speed (what every analysis and the loop take).
#[derive(Debug, Clone)]
pub struct MapLine {
    /// Speed (fraction of design).
    pub speed: f64,
    a: (Arc<LineCurve>, f64, f64),
    b: Option<(Arc<LineCurve>, f64, f64)>,
    hi: f64,
}

impl MapLine {
    #[inline]
    fn both(&self, phi: f64) -> (f64, f64) {
        let (l, f, w) = &self.a;
        let (p, s) = l.eval(phi * f);
        let (mut psi, mut slope) = (w * p, w * f * s);
        if let Some((l, f, w)) = &self.b {
            let (p, s) = l.eval(phi * f);
            psi += w * p;
            slope += w * f * s;
        }
        (psi, slope)
    }
}

impl MapLine {
    /// `psi_c(phi)` (the same as [`Characteristic::psi_c`], for callers without the trait).
    pub fn psi_c_checked(&self, phi: f64) -> f64 {
        self.both(phi).0
    }
}

impl Characteristic for MapLine {
    #[inline]
    fn psi_c(&self, phi: f64) -> f64 {
        self.both(phi).0
    }
    #[inline]
    fn slope(&self, phi: f64) -> f64 {
        self.both(phi).1
    }
    /// `0 < phi <` the largest flow with data at this speed.
    fn flow_range(&self) -> (f64, f64) {
        (0.0, self.hi)
    }
}
