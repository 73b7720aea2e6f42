//! Section 10: the compressor put back into the loop, sampled-data control and a speed ramp.

use super::super::results::{CoupledRun, Results, ScanController, ScannedRun};
use crate::plot::{BLUE, Figure, GREEN, Kind, ORANGE, RED};
use plotters::prelude::SeriesLabelPosition;
use surge::sim::Measurement;

/// The coupled runs' time axis.
const MODEL_TIME: &str = "time (model units: ω_H t; the paper's loop reads them as s)";

impl Results {
    pub(super) fn coupled_phi(&self) -> Figure {
        let mut f = Figure::new(
            "coupled_phi",
            "Beyond the paper — the compressor in the loop, D = 0.35: compressor flow φ",
            MODEL_TIME,
            "compressor flow φ (–)",
        );
        let outflow = self
            .coupled
            .iter()
            .filter(|c| c.measure == Measurement::Outflow);
        for (CoupledRun { run, .. }, color) in outflow.zip([RED, BLUE, GREEN]) {
            f = f.add(
                &run.label,
                run.samples.iter().map(|p| (p.t, p.phi)).collect(),
                color,
                Kind::Solid,
            );
        }
        f.hline(self.surge_point.phi, "surge point")
            .yr(0.0, 0.8)
            .legend_at(SeriesLabelPosition::LowerRight)
    }

    pub(super) fn coupled_duct(&self) -> Figure {
        let mut f = Figure::new(
            "coupled_duct",
            "Measuring the duct flow φ instead of the outflow (D = 0.35)",
            MODEL_TIME,
            "compressor flow φ (–)",
        );
        let controlled = self.coupled.iter().filter(|c| c.controlled);
        for (CoupledRun { run, measure, .. }, color) in controlled.zip([BLUE, GREEN, RED, ORANGE]) {
            f = f.add(
                &run.label,
                run.samples.iter().map(|p| (p.t, p.phi)).collect(),
                color,
                if *measure == Measurement::Duct {
                    Kind::Solid
                } else {
                    Kind::Dashed
                },
            );
        }
        f.hline(self.surge_point.phi, "surge point")
            .yr(0.0, 0.8)
            .legend_at(SeriesLabelPosition::LowerRight)
    }

    pub(super) fn sampled_y(&self) -> Figure {
        let mut f = Figure::new(
            "sampled_y",
            "Beyond the paper — PD on a sampled-data controller (zero-order hold), D = 0.35",
            "time (s)",
            "measured flow y (–)",
        );
        for (ScannedRun { run, .. }, color) in self
            .sampled
            .iter()
            .filter(|s| {
                s.controller == ScanController::Pd && [0.0, 0.1, 0.3, 0.5].contains(&s.scan)
            })
            .zip([BLUE, GREEN, ORANGE, RED])
        {
            f = f.add(
                &run.label,
                run.samples.iter().map(|p| (p.t, p.y)).collect(),
                color,
                Kind::Solid,
            );
        }
        f.hline(self.surge_point.phi, "surge line")
            .xr(0.0, 10.0)
            .legend_at(SeriesLabelPosition::LowerRight)
    }

    pub(super) fn sampled_ise(&self) -> Figure {
        let ise = |c: ScanController| -> Vec<(f64, f64)> {
            self.sampled
                .iter()
                .filter(|s| s.controller == c)
                .map(|s| (s.scan * 1000.0, s.run.metrics.ise))
                .collect()
        };
        let (pd, mras) = (ScanController::Pd, ScanController::Mras5);
        Figure::new(
            "sampled_ise",
            "Loop degradation with the scan time, D = 0.35",
            "scan time T_s (ms)",
            "ISE of r − y",
        )
        .add(pd.name(), ise(pd), BLUE, Kind::Solid)
        .add("", ise(pd), BLUE, Kind::Markers)
        .add(mras.name(), ise(mras), RED, Kind::Solid)
        .add("", ise(mras), RED, Kind::Markers)
        .legend_at(SeriesLabelPosition::UpperLeft)
    }

    pub(super) fn speed_ramp(&self) -> Figure {
        let mut f = Figure::new(
            "speed_ramp",
            "Compressor in the loop under a speed ramp 1.0 → 0.8 (5–10 s), D = 0.35",
            MODEL_TIME,
            "compressor flow φ / recycle flow co (–)",
        );
        for (run, color) in self.speed_ramp.iter().zip([RED, BLUE, GREEN]) {
            f = f.add(
                &format!("φ, {}", run.label),
                run.samples.iter().map(|p| (p.t, p.phi)).collect(),
                color,
                Kind::Solid,
            );
        }
        for (run, color) in self.speed_ramp.iter().skip(1).zip([BLUE, GREEN]) {
            f = f.add(
                &format!("co, {}", run.label),
                run.samples.iter().map(|p| (p.t, p.co)).collect(),
                color,
                Kind::Dashed,
            );
        }
        f.yr(0.0, 0.8).legend_at(SeriesLabelPosition::LowerRight)
    }
}
