//! A compressor map as read: speed lines of (flow, pressure, efficiency) in the map's own units,
//! and an optional surge line.

use super::units::{FlowUnit, PressureQuantity};
use crate::error::{Result, SurgeError};

/// One speed line, its points sorted by flow.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SpeedLine {
    /// Corrected speed as a fraction of design (1 = design).
    pub speed: f64,
    /// Flows, strictly increasing.
    pub flow: Vec<f64>,
    /// Pressure ratio or head, one per flow.
    pub pressure: Vec<f64>,
    /// Efficiency (fraction), one per flow, where the map has one.
    pub efficiency: Option<Vec<f64>>,
}

/// A vendor map: speed lines and an optional surge line, in the units of the file.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct CompressorMap {
    /// Where it came from (file name or `inline map`), used in error messages.
    pub source: String,
    /// Unit of every flow.
    pub flow_unit: FlowUnit,
    /// What the pressure column is.
    pub pressure: PressureQuantity,
    /// Speed lines, speeds strictly increasing.
    pub lines: Vec<SpeedLine>,
    /// Surge line points `(flow, pressure)`, flows strictly increasing.
    pub surge_line: Option<Vec<(f64, f64)>>,
}

impl CompressorMap {
    /// Check and sort: at least one speed line of at least three points, finite values, positive
    /// flows and speeds, pressure ratios above 1, no duplicate speed or flow, efficiencies in
    /// `(0, 1]`, a surge line with strictly increasing flows. Errors name the speed line.
    ///
    /// ```
    /// use surge::map::{CompressorMap, FlowUnit, PressureQuantity, SpeedLine};
    /// let line = SpeedLine { speed: 1.0, flow: vec![3.0, 1.0, 2.0], pressure: vec![1.2, 1.5, 1.4], efficiency: None };
    /// let m = CompressorMap::new("demo", FlowUnit::KgPerS, PressureQuantity::PressureRatio, vec![line], None).unwrap();
    /// assert_eq!(m.lines[0].flow, vec![1.0, 2.0, 3.0]); // sorted by flow
    /// assert_eq!(m.lines[0].pressure, vec![1.5, 1.4, 1.2]);
    /// ```
    pub fn new(
        source: &str,
        flow_unit: FlowUnit,
        pressure: PressureQuantity,
        mut lines: Vec<SpeedLine>,
        surge_line: Option<Vec<(f64, f64)>>,
    ) -> Result<Self> {
        let err = |table: String, reason: String| SurgeError::InvalidMap {
            source_name: source.to_string(),
            table,
            line: 0,
            value: String::new(),
            reason,
        };
        if lines.is_empty() {
            return Err(err(
                "speed lines".into(),
                "the map has no speed line".into(),
            ));
        }
        for l in &mut lines {
            let table = format!("speed line {}", l.speed);
            if !(l.speed.is_finite() && l.speed > 0.0) {
                return Err(err(table, format!("speed {} must be positive", l.speed)));
            }
            let n = l.flow.len();
            if n < 3 || l.pressure.len() != n || l.efficiency.as_ref().is_some_and(|e| e.len() != n)
            {
                return Err(err(
                    table,
                    format!(
                        "needs at least 3 points with one pressure (and efficiency) each, has {n} flows and {} pressures",
                        l.pressure.len()
                    ),
                ));
            }
            let mut idx: Vec<usize> = (0..n).collect();
            idx.sort_by(|&a, &b| l.flow[a].total_cmp(&l.flow[b]));
            l.flow = idx.iter().map(|&i| l.flow[i]).collect();
            l.pressure = idx.iter().map(|&i| l.pressure[i]).collect();
            if let Some(e) = &mut l.efficiency {
                *e = idx.iter().map(|&i| e[i]).collect();
            }
            for i in 0..n {
                let (q, p) = (l.flow[i], l.pressure[i]);
                if !(q.is_finite() && q > 0.0) {
                    return Err(err(table, format!("flow {q} must be positive and finite")));
                }
                if !p.is_finite() || (pressure == PressureQuantity::PressureRatio && !(p > 1.0)) {
                    return Err(err(
                        table,
                        format!(
                            "pressure {p} at flow {q} must be finite (a pressure ratio above 1)"
                        ),
                    ));
                }
                if let Some(e) = &l.efficiency {
                    if !(e[i] > 0.0 && e[i] <= 1.0) {
                        return Err(err(
                            table,
                            format!("efficiency {} at flow {q} must be in (0, 1]", e[i]),
                        ));
                    }
                }
                if i > 0 && !(q > l.flow[i - 1]) {
                    return Err(err(table, format!("flow {q} appears twice")));
                }
            }
        }
        lines.sort_by(|a, b| a.speed.total_cmp(&b.speed));
        for w in lines.windows(2) {
            if !(w[1].speed > w[0].speed) {
                return Err(err(
                    format!("speed line {}", w[1].speed),
                    "this speed appears twice".into(),
                ));
            }
        }
        if let Some(sl) = &surge_line {
            if sl.len() < 2 {
                return Err(err(
                    "surge line".into(),
                    format!("needs at least 2 points, has {}", sl.len()),
                ));
            }
            for (i, &(q, p)) in sl.iter().enumerate() {
                if !(q.is_finite() && q > 0.0 && p.is_finite()) {
                    return Err(err(
                        "surge line".into(),
                        format!(
                            "point {} ({q}, {p}) is not a positive finite flow and pressure",
                            i + 1
                        ),
                    ));
                }
                if i > 0 && !(q > sl[i - 1].0) {
                    return Err(err(
                        "surge line".into(),
                        format!("flows must increase: {q} after {}", sl[i - 1].0),
                    ));
                }
            }
        }
        Ok(CompressorMap {
            source: source.to_string(),
            flow_unit,
            pressure,
            lines,
            surge_line,
        })
    }

    /// The speed line at exactly `speed`, if the map has one.
    pub fn line(&self, speed: f64) -> Option<&SpeedLine> {
        self.lines
            .iter()
            .find(|l| (l.speed - speed).abs() <= 1e-12 * speed.abs().max(1.0))
    }
}
