//! Sections 7–8: the Ziegler–Nichols reaction curve, the fixed PD, the MRAS's runs and the PID
//! against it.

use super::super::results::Results;
use crate::plot::{BLUE, Figure, GREEN, GREY, Kind, ORANGE, PURPLE, RED, SKY};
use plotters::prelude::SeriesLabelPosition;
use surge::sim::StartPreset;

/// The disturbance `d` as the figures' file tag (`0.35` → `"35"`).
fn tag(d: f64) -> String {
    format!("{}", (d * 100.0).round() as i64)
}

impl Results {
    pub(super) fn fig8_zn(&self) -> Figure {
        let rc = &self.zn_curve;
        Figure::new(
            "fig8_zn",
            "Fig. 8 — valve step response 1/(2s+1) and the reaction-curve tangents",
            "time (s)",
            "valve output x (–)",
        )
        .add(
            "step response of 1/(2s+1)",
            self.zn_step.iter().map(|s| (s.0, s.1)).collect(),
            BLUE,
            Kind::Solid,
        )
        .add(
            &format!("steepest tangent (t = 0): L = {:.3}, T = {:.3}", rc.l, rc.t),
            vec![(rc.l, 0.0), (rc.l + rc.t, rc.k)],
            RED,
            Kind::Dashed,
        )
        .add(
            "paper's tangent: L = 0.213, T = 1.79",
            vec![(0.213, 0.0), (0.213 + 1.79, 1.0)],
            ORANGE,
            Kind::Dashed,
        )
        .hline(1.0, "steady state")
        .xr(0.0, 10.0)
        .legend_at(SeriesLabelPosition::LowerRight)
    }

    pub(super) fn pd_linear(&self) -> Figure {
        Figure::new(
            "pd_linear",
            "Fixed PD Kp = 10, Kd = 0.7 on the linear valve: y = 10/(2.7 s + 11) r",
            "time (s)",
            "y for a unit step in r (–)",
        )
        .add(
            "simulated loop",
            self.pd_linear.samples.clone(),
            BLUE,
            Kind::Solid,
        )
        .hline(10.0 / 11.0, "final value 10/11")
    }

    /// Figs. 10, 12 and 14 (flows): the MRAS's flows for the disturbance `d`.
    pub(super) fn mras_flows(&self, d: f64) -> Option<Figure> {
        let case = self.mras_case(d, self.report_gamma, StartPreset::Rest)?;
        let s = &case.run.samples;
        let tag = tag(d);
        let fig_no = match tag.as_str() {
            "35" => "10",
            "45" => "12",
            _ => "14 (flows)",
        };
        Some(
            Figure::new(
                &format!("mras_d0{tag}"),
                &format!(
                    "Fig. {fig_no} — MRAS (γ = {}), disturbance D = {d}",
                    self.report_gamma
                ),
                "time (s)",
                "flow (–)",
            )
            .add(
                "measured flow y",
                s.iter().map(|p| (p.t, p.y)).collect(),
                BLUE,
                Kind::Solid,
            )
            .add(
                "reference model y_m",
                s.iter().map(|p| (p.t, p.ym)).collect(),
                GREEN,
                Kind::Dashed,
            )
            .add(
                "upstream flow d",
                s.iter().map(|p| (p.t, p.d)).collect(),
                GREY,
                Kind::Solid,
            )
            .add(
                "recycle flow co",
                s.iter().map(|p| (p.t, p.co)).collect(),
                ORANGE,
                Kind::Solid,
            )
            .hline(0.55, "reference r = 0.55")
            .hline(self.surge_point.phi, "surge line 0.43498")
            .legend_at(SeriesLabelPosition::MiddleRight),
        )
    }

    /// Figs. 11, 13 and 14 (gains): the MRAS's gain changes for the disturbance `d`.
    pub(super) fn mras_gains(&self, d: f64) -> Option<Figure> {
        let case = self.mras_case(d, self.report_gamma, StartPreset::Rest)?;
        let s = &case.run.samples;
        let tag = tag(d);
        let fig_no = match tag.as_str() {
            "35" => "11",
            "45" => "13",
            _ => "14 (gains)",
        };
        let unchanged = s
            .iter()
            .all(|p| p.k1 == 10.0 && p.k2 == 10.0 && p.k3 == 0.7);
        let f = Figure::new(
            &format!("gains_d0{tag}"),
            &format!(
                "Fig. {fig_no} — gain changes k_i(t) − k_i(0), D = {d}, γ = {}",
                self.report_gamma
            ),
            "time (s)",
            "gain change (–)",
        )
        .add(
            "k1 − 10",
            s.iter().map(|p| (p.t, p.k1 - 10.0)).collect(),
            BLUE,
            Kind::Solid,
        )
        .add(
            "k2 − 10",
            s.iter().map(|p| (p.t, p.k2 - 10.0)).collect(),
            RED,
            Kind::Solid,
        )
        .add(
            "k3 − 0.7",
            s.iter().map(|p| (p.t, p.k3 - 0.7)).collect(),
            GREEN,
            Kind::Dashed,
        );
        // With D = 0.6 the valve never leaves its minimum: the MIT-rule gate stays shut and the
        // three changes are all exactly zero (drawn on top of each other).
        Some(if unchanged {
            f.yr(-0.05, 0.05)
                .note(1.0, 0.036, "all three changes are exactly 0:")
                .note(
                    1.0,
                    0.029,
                    "the valve stays at co = 0.05, the MIT-rule gate is shut",
                )
        } else {
            f.hline(0.0, "no change")
        })
    }

    pub(super) fn mras_start_presets(&self) -> Option<Figure> {
        let rest = self.mras_case(0.35, self.report_gamma, StartPreset::Rest)?;
        let zero = self.mras_case(0.35, self.report_gamma, StartPreset::Zero)?;
        Some(
            Figure::new(
                "mras_start_presets",
                "MRAS, D = 0.35: the two start presets",
                "time (s)",
                "measured flow y (–)",
            )
            .add(
                "rest start (docs/model.md §4)",
                rest.run.samples.iter().map(|p| (p.t, p.y)).collect(),
                BLUE,
                Kind::Solid,
            )
            .add(
                "zero start",
                zero.run.samples.iter().map(|p| (p.t, p.y)).collect(),
                RED,
                Kind::Dashed,
            )
            .hline(self.surge_point.phi, "surge line"),
        )
    }

    /// Fig. 15 (and its zero start): the PIDs against the MRAS.
    pub(super) fn fig15_pid(&self, start: StartPreset) -> Figure {
        let mut f = Figure::new(
            if start == StartPreset::Rest {
                "fig15_pid"
            } else {
                "fig15_pid_zero"
            },
            &format!("Fig. 15 — PID Kp = 10, Ki = 24, Kd = 1 vs MRAS, D = 0.35, {start:?} start"),
            "time (s)",
            "measured flow y (–)",
        );
        for ((_, _, run), color) in self
            .pid
            .iter()
            .filter(|p| p.1 == start)
            .zip([PURPLE, ORANGE, SKY, GREEN])
        {
            f = f.add(
                &run.label,
                run.samples.iter().map(|p| (p.t, p.y)).collect(),
                color,
                Kind::Solid,
            );
        }
        if let Some(m) = self.mras_case(0.35, self.report_gamma, start) {
            f = f.add(
                &format!("MRAS γ = {}", self.report_gamma),
                m.run.samples.iter().map(|p| (p.t, p.y)).collect(),
                BLUE,
                Kind::Dashed,
            );
        }
        f.hline(self.surge_point.phi, "surge line 0.43498")
            .hline(0.55, "reference")
            .legend_at(SeriesLabelPosition::LowerRight)
    }
}
