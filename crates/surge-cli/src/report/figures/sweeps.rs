//! Sections 9 and 12: the MRAS over its gains, the surge point over B and speed, the limit cycle
//! along the throttle.

use super::super::results::Results;
use crate::plot::{BLUE, Figure, GREEN, GREY, Kind, ORANGE, PURPLE, RED, SKY};
use plotters::prelude::SeriesLabelPosition;
use surge::analysis::LimitCycle;
use surge::control::averaging_analysis;

impl Results {
    pub(super) fn averaging(&self) -> Figure {
        let k1s: Vec<f64> = (1..=60).map(|i| 0.5 * i as f64).collect();
        Figure::new(
            "averaging",
            "Averaging (eq. 36): non-zero eigenvalue at k2 = 10, γ = 1, r = 0.55",
            "k1 (–)",
            "eigenvalue (1/s)",
        )
        .add(
            "from the matrix of eq. 35 (ours)",
            k1s.iter()
                .filter_map(|&k| {
                    averaging_analysis(k, 10.0, 1.0, 0.55)
                        .ok()
                        .map(|a| (k, a.eigenvalues[2]))
                })
                .collect(),
            BLUE,
            Kind::Solid,
        )
        .add(
            "paper's eq. 36 as printed",
            k1s.iter()
                .filter_map(|&k| {
                    averaging_analysis(k, 10.0, 1.0, 0.55)
                        .ok()
                        .and_then(|a| a.paper_eq36.map(|p| (k, p)))
                })
                .collect(),
            RED,
            Kind::Dashed,
        )
        .vline(11.0, "equilibrium line k1 = 1 + k2")
        .hline(0.0, "zero")
    }

    pub(super) fn surge_point_vs_b(&self) -> Figure {
        Figure::new(
            "surge_point_vs_b",
            "Beyond the paper — surge point vs Greitzer's B",
            "B (–)",
            "surge-point flow φ (–)",
        )
        .add(
            "surge point",
            self.surge_vs_b
                .iter()
                .filter_map(|r| r.phi.map(|p| (r.b, p)))
                .collect(),
            BLUE,
            Kind::Solid,
        )
        .add(
            "paper's B = 0.8",
            vec![(0.8, self.surge_point.phi)],
            RED,
            Kind::Markers,
        )
        .hline(0.5, "peak of the characteristic φ = 2W")
    }

    /// The throttles along which a limit cycle was found, with it.
    fn limit_cycles(&self) -> Vec<(f64, LimitCycle)> {
        self.lc_vs_throttle
            .iter()
            .filter_map(|(p, c)| c.map(|c| (*p, c)))
            .collect()
    }

    pub(super) fn lc_amplitude_vs_throttle(&self) -> Figure {
        let lcs = self.limit_cycles();
        Figure::new(
            "lc_amplitude_vs_throttle",
            "Beyond the paper — limit-cycle amplitude vs throttle",
            "equilibrium flow of the throttle φ_eq (–)",
            "amplitude (–)",
        )
        .add(
            "flow amplitude",
            lcs.iter().map(|(p, c)| (*p, c.phi_amplitude)).collect(),
            BLUE,
            Kind::Solid,
        )
        .add(
            "pressure amplitude",
            lcs.iter().map(|(p, c)| (*p, c.psi_amplitude)).collect(),
            RED,
            Kind::Solid,
        )
        .add(
            "minimum flow on the cycle",
            lcs.iter().map(|(p, c)| (*p, c.phi_min)).collect(),
            PURPLE,
            Kind::Dashed,
        )
        .vline(self.surge_point.phi, "surge point")
        .hline(0.0, "flow reversal below")
    }

    pub(super) fn lc_period_vs_throttle(&self) -> Figure {
        let sp = self.surge_point.phi;
        Figure::new(
            "lc_period_vs_throttle",
            "Beyond the paper — limit-cycle period vs throttle",
            "equilibrium flow of the throttle φ_eq (–)",
            "period (Helmholtz units)",
        )
        .add(
            "period",
            self.limit_cycles()
                .iter()
                .map(|(p, c)| (*p, c.period))
                .collect(),
            BLUE,
            Kind::Solid,
        )
        .add(
            "2π/ω at the surge point",
            vec![(sp, 2.0 * std::f64::consts::PI / self.surge_point.frequency)],
            RED,
            Kind::Markers,
        )
        .vline(sp, "surge point")
    }

    pub(super) fn gamma_sweep(&self) -> Figure {
        let error: Vec<(f64, f64)> = self
            .gamma_sweep
            .iter()
            .map(|(g, m)| (*g, (0.55 - m.final_y).abs().max(1e-16).log10()))
            .collect();
        Figure::new(
            "gamma_sweep",
            "Beyond the paper — adaptation gain γ vs convergence, D = 0.35",
            "adaptation gain γ",
            "log10 |r − y(30 s)|",
        )
        .add("final tracking error", error.clone(), BLUE, Kind::Solid)
        .add("", error, BLUE, Kind::Markers)
    }

    pub(super) fn gamma_sweep_y(&self) -> Figure {
        let mut f = Figure::new(
            "gamma_sweep_y",
            "Measured flow for several adaptation gains, D = 0.35",
            "time (s)",
            "measured flow y (–)",
        );
        for (run, color) in self
            .gamma_runs
            .iter()
            .zip([GREY, SKY, BLUE, GREEN, ORANGE, RED])
        {
            f = f.add(
                &run.label,
                run.samples.iter().map(|p| (p.t, p.y)).collect(),
                color,
                Kind::Solid,
            );
        }
        f.hline(0.55, "reference")
            .legend_at(SeriesLabelPosition::LowerRight)
    }

    pub(super) fn surge_point_vs_speed(&self) -> Figure {
        Figure::new(
            "surge_point_vs_speed",
            "Beyond the paper — surge point vs rotor speed (fan laws, B ∝ N)",
            "normalised speed N (–)",
            "surge-point flow φ (–)",
        )
        .add(
            "surge point",
            self.surge_vs_speed
                .iter()
                .filter_map(|(n, p)| p.map(|p| (*n, p)))
                .collect(),
            BLUE,
            Kind::Solid,
        )
        .add(
            "peak of the characteristic 0.5 N",
            self.surge_vs_speed
                .iter()
                .map(|(n, _)| (*n, 0.5 * n))
                .collect(),
            GREY,
            Kind::Dashed,
        )
        .legend_at(SeriesLabelPosition::LowerRight)
    }
}
