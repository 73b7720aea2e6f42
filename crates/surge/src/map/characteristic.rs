//! A map as a [`Characteristic`]: each speed line interpolated, extended left of its surge point
//! with a Moore–Greitzer-shaped cubic, and the lines blended across speed by the fan laws.

use super::compressor_map::CompressorMap;
use super::fit::{CubicFit, fit_cubic};
use super::pchip::Pchip;
use super::units::{FlowUnit, PressureQuantity};
use crate::error::{Result, SurgeError};
use crate::machine::Machine;
use crate::model::Characteristic;
use crate::ode::find_root;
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
}

/// Options for turning a map into a characteristic.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MapOptions {
    /// Shut-off pressure rise `psi_c(0)` at design speed, in `psi` units (scaled by `N²` on the
    /// other lines). Default: each line's least-squares Moore–Greitzer cubic fit.
    pub shut_off: Option<f64>,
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
    /// Extension `c0 + c2 phi² + c3 phi³` left of the surge point.
    pub extension: [f64; 3],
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
            (
                c0 + phi * phi * (c2 + c3 * phi),
                phi * (2.0 * c2 + 3.0 * c3 * phi),
            )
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
    /// let line = SpeedLine { speed: 1.0, flow, pressure, efficiency: None };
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
            let phi: Vec<f64> = l.flow.iter().map(|&q| scaling.phi(q)).collect();
            let psi: Vec<f64> = l.pressure.iter().map(|&p| scaling.psi(p)).collect();
            let err = |reason: String| SurgeError::InvalidMap {
                source_name: map.source.clone(),
                table: format!("speed line {}", l.speed),
                line: 0,
                value: String::new(),
                reason,
            };
            let curve = Pchip::new(phi.clone(), psi.clone()).map_err(|e| err(e.to_string()))?;
            let fit = fit_cubic(&phi, &psi).ok();
            let (surge_phi, source) = match &surge_line {
                Some(sl) => (intersect(&curve, sl).ok_or_else(|| {
                    err(format!(
                        "the surge line (flows {} to {}) does not cross this speed line (flows {} to {})",
                        scaling.flow(sl[0].0),
                        scaling.flow(sl[sl.len() - 1].0),
                        l.flow[0],
                        l.flow[l.flow.len() - 1]
                    ))
                })?, SurgeSource::SurgeLine),
                None => {
                    let k = (0..psi.len()).fold(0, |k, i| if psi[i] > psi[k] { i } else { k });
                    if k == psi.len() - 1 {
                        return Err(err("the pressure rises up to the last point: no peak to take as the surge point; give a surge line".into()));
                    }
                    (phi[k], SurgeSource::Peak)
                }
            };
            let (psi_s, slope_s) = curve.eval_with_slope(surge_phi);
            let c0 = match (options.shut_off, &fit) {
                (Some(s), _) => s * l.speed * l.speed,
                (None, Some(f)) => f.cubic.psi_c0,
                (None, None) => {
                    return Err(err("its points have no Moore–Greitzer peak, so no shut-off rise can be fitted; give shut_off".into()))
                }
            };
            let delta = psi_s - c0;
            if !(delta > 0.0) {
                return Err(err(format!(
                    "the shut-off rise {c0} is not below the surge point's {psi_s}: the extension would not rise towards surge"
                )));
            }
            let xs = surge_phi;
            let c3 = (slope_s * xs - 2.0 * delta) / (xs * xs * xs);
            let c2 = (3.0 * delta - slope_s * xs) / (xs * xs);
            let n = phi.len();
            let (_, end_slope) = curve.eval_with_slope(phi[n - 1]);
            lines.push(Arc::new(LineCurve {
                speed: l.speed,
                last: (phi[n - 1], psi[n - 1], end_slope),
                curve,
                surge: (surge_phi, psi_s),
                surge_slope: slope_s,
                surge_source: source,
                extension: [c0, c2, c3],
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

/// The first crossing of a curve with a polyline (both `psi(phi)`), on their common flows.
fn intersect(curve: &Pchip, sl: &[(f64, f64)]) -> Option<f64> {
    let x = curve.x();
    let lo = x[0].max(sl[0].0);
    let hi = x[x.len() - 1].min(sl[sl.len() - 1].0);
    let poly = |phi: f64| {
        let k = sl.partition_point(|p| p.0 <= phi).clamp(1, sl.len() - 1);
        let (a, b) = (sl[k - 1], sl[k]);
        a.1 + (b.1 - a.1) * (phi - a.0) / (b.0 - a.0)
    };
    let f = |phi: f64| curve.eval(phi) - poly(phi);
    let tol = 1e-9 * hi.abs().max(1e-300);
    if !(hi >= lo - tol) {
        return None;
    }
    if hi <= lo + tol {
        return (f(lo).abs() <= 1e-9 * curve.eval(lo).abs().max(1.0)).then_some(lo);
    }
    const N: usize = 400;
    let mut a = lo;
    let mut fa = f(a);
    if fa == 0.0 {
        return Some(a);
    }
    for i in 1..=N {
        let b = lo + (hi - lo) * i as f64 / N as f64;
        let fb = f(b);
        if fb == 0.0 {
            return Some(b);
        }
        if fa * fb < 0.0 {
            return Some(find_root(&f, a, fa, b, fb, 1e-15 * hi.abs().max(1e-300)));
        }
        a = b;
        fa = fb;
    }
    None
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
