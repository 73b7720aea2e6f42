//! The report's figures, drawn from the computed [`Results`].

use super::results::Results;
use crate::plot::{BLUE, Figure, GREEN, GREY, INK, Kind, ORANGE, PURPLE, RED, SKY};
use plotters::prelude::SeriesLabelPosition;
use surge::analysis::*;
use surge::control::*;
use surge::model::Characteristic;
use surge::sim::*;

impl Results {
    /// All figures, in report order.
    pub fn figures(&self) -> Vec<Figure> {
        let mut figs = self.model_figures();
        figs.extend(self.tuning_figures());
        figs.extend(self.gain_sweep_figures());
        figs.extend(self.cycle_figures());
        let mut gf = Figure::new(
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
            gf = gf.add(
                &run.label,
                run.samples.iter().map(|p| (p.t, p.y)).collect(),
                color,
                Kind::Solid,
            );
        }
        figs.push(
            gf.hline(0.55, "reference")
                .legend_at(SeriesLabelPosition::LowerRight),
        );
        let mut cf = Figure::new(
            "coupled_phi",
            "Beyond the paper — the compressor in the loop, D = 0.35: compressor flow φ",
            "time (model units: ω_H t; the paper's loop reads them as s)",
            "compressor flow φ (–)",
        );
        for (run, color) in self.coupled.iter().take(3).zip([RED, BLUE, GREEN]) {
            cf = cf.add(
                &run.label,
                run.samples.iter().map(|p| (p.t, p.phi)).collect(),
                color,
                Kind::Solid,
            );
        }
        figs.push(
            cf.hline(self.surge_point.phi, "surge point")
                .yr(0.0, 0.8)
                .legend_at(SeriesLabelPosition::LowerRight),
        );
        let mut df = Figure::new(
            "coupled_duct",
            "Measuring the duct flow φ instead of the outflow (D = 0.35)",
            "time (model units: ω_H t; the paper's loop reads them as s)",
            "compressor flow φ (–)",
        );
        for (run, color) in self.coupled.iter().skip(1).zip([BLUE, GREEN, RED, ORANGE]) {
            df = df.add(
                &run.label,
                run.samples.iter().map(|p| (p.t, p.phi)).collect(),
                color,
                if run.label.contains("duct") {
                    Kind::Solid
                } else {
                    Kind::Dashed
                },
            );
        }
        let mut sf = Figure::new(
            "sampled_y",
            "Beyond the paper — PD on a sampled-data controller (zero-order hold), D = 0.35",
            "time (s)",
            "measured flow y (–)",
        );
        for ((_, _, run), color) in self
            .sampled
            .iter()
            .filter(|s| s.0 == "PD" && [0.0, 0.1, 0.3, 0.5].contains(&s.1))
            .zip([BLUE, GREEN, ORANGE, RED])
        {
            sf = sf.add(
                &run.label,
                run.samples.iter().map(|p| (p.t, p.y)).collect(),
                color,
                Kind::Solid,
            );
        }
        figs.push(
            sf.hline(self.surge_point.phi, "surge line")
                .xr(0.0, 10.0)
                .legend_at(SeriesLabelPosition::LowerRight),
        );
        let ise = |name: &str| -> Vec<(f64, f64)> {
            self.sampled
                .iter()
                .filter(|s| s.0 == name)
                .map(|s| (s.1 * 1000.0, s.2.metrics.ise))
                .collect()
        };
        figs.push(
            Figure::new(
                "sampled_ise",
                "Loop degradation with the scan time, D = 0.35",
                "scan time T_s (ms)",
                "ISE of r − y",
            )
            .add("PD", ise("PD"), BLUE, Kind::Solid)
            .add("", ise("PD"), BLUE, Kind::Markers)
            .add("MRAS γ = 5", ise("MRAS γ = 5"), RED, Kind::Solid)
            .add("", ise("MRAS γ = 5"), RED, Kind::Markers)
            .legend_at(SeriesLabelPosition::UpperLeft),
        );
        figs.push(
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
            .legend_at(SeriesLabelPosition::LowerRight),
        );
        let mut rf = Figure::new(
            "speed_ramp",
            "Compressor in the loop under a speed ramp 1.0 → 0.8 (5–10 s), D = 0.35",
            "time (model units: ω_H t; the paper's loop reads them as s)",
            "compressor flow φ / recycle flow co (–)",
        );
        for (run, color) in self.speed_ramp.iter().zip([RED, BLUE, GREEN]) {
            rf = rf.add(
                &format!("φ, {}", run.label),
                run.samples.iter().map(|p| (p.t, p.phi)).collect(),
                color,
                Kind::Solid,
            );
        }
        for (run, color) in self.speed_ramp.iter().skip(1).zip([BLUE, GREEN]) {
            rf = rf.add(
                &format!("co, {}", run.label),
                run.samples.iter().map(|p| (p.t, p.co)).collect(),
                color,
                Kind::Dashed,
            );
        }
        figs.push(rf.yr(0.0, 0.8).legend_at(SeriesLabelPosition::LowerRight));
        figs.extend(self.beyond_figures());
        figs.push(
            df.hline(self.surge_point.phi, "surge point")
                .yr(0.0, 0.8)
                .legend_at(SeriesLabelPosition::LowerRight),
        );
        figs.extend(self.industrial_figures());
        figs.extend(self.esd_figures());
        figs.extend(self.linear_figures());
        figs
    }
}

impl Results {
    /// The ESD section's two figures: the compressor's flow after the trip in the four networks,
    /// and the flow through the check valve, ideal against slow.
    fn esd_figures(&self) -> Vec<Figure> {
        let colours = [PURPLE, GREEN, BLUE, ORANGE, GREY];
        let mut flow = Figure::new(
            "esd_compressor_flow",
            "ESD on a network — the compressor's flow after the trip",
            "time (s)",
            "mass flow (kg/s)",
        );
        let mut check = Figure::new(
            "esd_check_valve",
            "ESD on a network — the flow through the check valve",
            "time (s)",
            "mass flow (kg/s)",
        );
        for (r, c) in self.esd.iter().zip(colours) {
            if r.file == super::results::ESD_IDEAL {
                check = check.add(
                    "the same with an ideal check valve",
                    r.check.clone(),
                    GREEN,
                    Kind::Solid,
                );
                continue;
            }
            let label = r.file.trim_end_matches(".toml");
            flow = flow.add(label, r.compressor.clone(), c, Kind::Solid);
            if r.file == "esd_check_valve_slow.toml" {
                check = check.add(
                    "check valve closing in 1.5 s",
                    r.check.clone(),
                    c,
                    Kind::Solid,
                );
            }
        }
        if let Some(r) = self.esd.first() {
            flow = flow.vline(r.trip_s, "trip");
            check = check.vline(r.trip_s, "trip");
        }
        vec![flow.hline(0.0, "zero flow"), check.hline(0.0, "zero flow")]
    }
}

impl Results {
    /// Section 13: the bifurcation diagrams, the stall loop and the paper's cubic as a map.
    fn beyond_figures(&self) -> Vec<Figure> {
        let mut figs = Vec::new();
        {
            let b = &self.bifurcation;
            figs.push(crate::plot::bifurcation_figure(
                "bifurcation",
                "Beyond the paper — surge cycles born at the Hopf point, continued (B = 0.8)",
                &b.branch,
                &b.hopf,
                &b.direct,
                b.g_range,
            ));
            let b = &self.bifurcation_mg3;
            figs.push(crate::plot::bifurcation_figure(
                "bifurcation_mg3",
                "3-state model (rotating stall), B = 2: surge cycles in the J = 0 plane",
                &b.branch,
                &b.hopf,
                &b.direct,
                b.g_range,
            ));
        }
        {
            let st = crate::map_study::MapStudy {
                speeds: self.paper_map.lines().iter().map(|l| l.speed).collect(),
                map: self.paper_map.clone(),
                machine: None,
                op: None,
                onsets: Vec::new(),
                json: serde_json::Value::Null,
            };
            let mut f = crate::plot::map_figure(&st, "paper_cubic_as_map");
            f.title =
                "The paper's cubic drawn as a map (fan laws), with the surge cycle at N = 1".into();
            f.x_label = "flow coefficient φ (–)".into();
            f.y_label = "pressure rise ψ (–)".into();
            f = f
                .add(
                    "surge cycle (φ_eq = 0.40, N = 1)",
                    self.cycle_orbit.iter().map(|p| (p[0], p[1])).collect(),
                    INK,
                    Kind::Solid,
                )
                .add(
                    "operating point",
                    vec![(self.eq04.phi, self.eq04.psi)],
                    RED,
                    Kind::Markers,
                );
            figs.push(f);
        }
        figs
    }

    /// Section 14: the PI and the MRAS on the same disturbance on the map, and the trips.
    fn industrial_figures(&self) -> Vec<Figure> {
        let mut figs = Vec::new();
        // Industrial anti-surge control: the PI and the MRAS on the same disturbance, the trips.
        let ind = |file: &str| self.industrial.iter().find(|r| r.file == file);
        let mut paths = vec![];
        for (file, label, color) in [
            ("antisurge_pi_d035.toml", "anti-surge PI on DEV", BLUE),
            (
                "antisurge_pi_mras_d035.toml",
                "the paper's MRAS (r = 0.55)",
                ORANGE,
            ),
            ("safety_on.toml", "slow PI with safety-on", GREEN),
        ] {
            if let Some(r) = ind(file) {
                paths.push((label, &r.map.path[..], color));
            }
        }
        figs.push(crate::plot::map_paths_figure(
            "industrial_pi_vs_mras",
            "Industrial anti-surge control — the paper's disturbance on the map",
            &self.industrial_lines,
            &paths,
        ));
        let mut trips = vec![];
        for (file, label, color) in [
            ("trip_no_recycle.toml", "trip, recycle left shut", PURPLE),
            ("trip_slow_valve.toml", "trip, valve opens in 300", ORANGE),
            ("trip_fast_valve.toml", "trip, valve opens in 20", GREEN),
        ] {
            if let Some(r) = ind(file) {
                trips.push((label, &r.map.path[..], color));
            }
        }
        figs.push(crate::plot::map_paths_figure(
            "industrial_trip",
            "Industrial anti-surge control — a drive trip with and without a fast valve",
            &self.industrial_lines,
            &trips,
        ));
        figs
    }

    /// Section 15: the open loop's Bode magnitude on the machine.
    fn linear_figures(&self) -> Vec<Figure> {
        let mut figs = Vec::new();
        let lin = &self.linear.model;
        if let (Ok(i), Ok(o)) = (lin.input("d"), lin.output("phi")) {
            if let Ok(f) = crate::plot::bode_figure(
                lin,
                (i, o),
                "Open loop on the machine: throttle → compressor flow (Bode magnitude)",
                Some(self.linear.machine.helmholtz_hz()),
            ) {
                figs.push(Figure {
                    name: "linear_bode".into(),
                    ..f
                });
            }
        }
        figs
    }
}

impl Results {
    /// Sections 1–6: the model and its map, stability, the limit cycle, the loop's runs.
    fn model_figures(&self) -> Vec<Figure> {
        let mut figs = Vec::new();
        let c = self.model.characteristic;
        let sp = self.surge_point.phi;
        let char_pts: Vec<(f64, f64)> = (0..=170)
            .map(|i| {
                let p = -0.05 + 0.005 * i as f64;
                (p, c.psi_c(p))
            })
            .collect();
        let throttle_line = |g: f64| -> Vec<(f64, f64)> {
            (0..=100)
                .map(|i| {
                    let psi = 0.16 + 0.79 * i as f64 / 100.0;
                    (g * psi.sqrt(), psi)
                })
                .collect()
        };
        let col = |f: &dyn Fn(&StabilityRow) -> f64| -> Vec<(f64, f64)> {
            self.map.iter().map(|r| (r.phi, f(r))).collect()
        };

        figs.push(
            Figure::new(
                "limit_cycle_map",
                "Surge limit cycle on the compressor map (throttle with φ_eq = 0.40)",
                "flow coefficient φ (–)",
                "pressure rise ψ (–)",
            )
            .add(
                "characteristic ψ_c(φ), eq. 1",
                char_pts.clone(),
                INK,
                Kind::Solid,
            )
            .add(
                &format!("throttle line, g = {:.4}", self.eq04.g),
                throttle_line(self.eq04.g),
                GREY,
                Kind::Dashed,
            )
            .add(
                "limit cycle",
                self.cycle_orbit.iter().map(|p| (p[0], p[1])).collect(),
                RED,
                Kind::Solid,
            )
            .add(
                "unstable equilibrium",
                vec![(self.eq04.phi, self.eq04.psi)],
                BLUE,
                Kind::Markers,
            )
            .add(
                &format!("surge point φ = {:.5}", sp),
                vec![(sp, self.surge_point.psi)],
                GREEN,
                Kind::Markers,
            )
            .xr(-0.05, 0.8)
            .yr(0.15, 0.95),
        );
        figs.push(
            Figure::new(
                "fig1_discriminant",
                "Fig. 1 — discriminant Δ of the characteristic equation",
                "equilibrium flow φ (–)",
                "Δ (1/time²)",
            )
            .add(
                "Δ = trace² − 4 det (ours)",
                col(&|r| r.discriminant),
                BLUE,
                Kind::Solid,
            )
            .add(
                "paper eq. 10 (0.39 for 0.390625)",
                self.map
                    .iter()
                    .map(|r| (r.phi, paper_discriminant_eq10(r.phi)))
                    .collect(),
                RED,
                Kind::Dashed,
            )
            .hline(0.0, "Δ = 0"),
        );
        figs.push(
            Figure::new(
                "fig2_real_part",
                "Fig. 2 — real part of the eigenvalues along the equilibrium line",
                "equilibrium flow φ (–)",
                "Re λ (1/time)",
            )
            .add(
                "Re λ = trace/2 (ours)",
                col(&|r| r.real_part),
                BLUE,
                Kind::Solid,
            )
            .add(
                "paper eq. 11 (= trace)",
                self.map
                    .iter()
                    .map(|r| (r.phi, paper_real_part_eq11(r.phi)))
                    .collect(),
                RED,
                Kind::Dashed,
            )
            .hline(0.0, "stability boundary")
            .vline(sp, &format!("surge point φ = {sp:.5}")),
        );
        figs.push(
            Figure::new(
                "fig5_bendixson",
                "Fig. 5 — Bendixson's R = ∂f₁/∂φ + ∂f₂/∂ψ on the equilibrium line (eq. 12)",
                "equilibrium flow φ (–)",
                "R (1/time)",
            )
            .add("R (eq. 12)", col(&|r| r.trace), PURPLE, Kind::Solid)
            .hline(0.0, "R = 0")
            .vline(sp, &format!("sign change φ = {sp:.5}")),
        );
        figs.push(
            Figure::new(
                "fig3_flow",
                "Fig. 3 — flow grows into surge from [0.41, 0.6746] (φ_eq = 0.40)",
                "time ξ = ω_H t (Helmholtz units)",
                "flow φ (–)",
            )
            .add(
                "φ(t)",
                self.unstable_traj.iter().map(|(t, y)| (*t, y[0])).collect(),
                BLUE,
                Kind::Solid,
            )
            .hline(self.eq04.phi, "equilibrium φ = 0.40"),
        );
        figs.push(
            Figure::new(
                "fig4_pressure",
                "Fig. 4 — pressure grows into surge from [0.41, 0.6746]",
                "time ξ = ω_H t (Helmholtz units)",
                "pressure rise ψ (–)",
            )
            .add(
                "ψ(t)",
                self.unstable_traj.iter().map(|(t, y)| (*t, y[1])).collect(),
                RED,
                Kind::Solid,
            )
            .hline(self.eq04.psi, "equilibrium ψ = 0.67456"),
        );
        figs.push(
            Figure::new("fig6_phase", "Fig. 6 — phase plane: the spiral leaves the unstable focus and settles on the limit cycle", "flow coefficient φ (–)", "pressure rise ψ (–)")
                .add("characteristic", char_pts.clone(), INK, Kind::Solid)
                .add("trajectory from [0.41, 0.6746]", self.unstable_traj.iter().map(|(_, y)| (y[0], y[1])).collect(), SKY, Kind::Solid)
                .add("limit cycle", self.cycle_orbit.iter().map(|p| (p[0], p[1])).collect(), RED, Kind::Solid)
                .add("equilibrium", vec![(self.eq04.phi, self.eq04.psi)], BLUE, Kind::Markers)
                .xr(0.0, 0.75)
                .yr(0.15, 0.95),
        );
        figs.push(
            Figure::new(
                "fig7_transient",
                "Fig. 7 (§IV.A) — from [0.63, 0.62] the state settles at [0.51, 0.7116]",
                "time ξ = ω_H t (Helmholtz units)",
                "φ, ψ (–)",
            )
            .add(
                "flow φ",
                self.stable_traj.iter().map(|(t, y)| (*t, y[0])).collect(),
                BLUE,
                Kind::Solid,
            )
            .add(
                "pressure ψ",
                self.stable_traj.iter().map(|(t, y)| (*t, y[1])).collect(),
                RED,
                Kind::Solid,
            )
            .hline(self.eq051.phi, "φ_eq = 0.51")
            .hline(self.eq051.psi, "ψ_eq = 0.71156"),
        );
        figs.push(
            Figure::new(
                "fig7_transient_phase",
                "Transient in the phase plane: a stable focus at [0.51, 0.7116]",
                "flow coefficient φ (–)",
                "pressure rise ψ (–)",
            )
            .add(
                "characteristic",
                char_pts.iter().filter(|p| p.0 > 0.35).cloned().collect(),
                INK,
                Kind::Solid,
            )
            .add(
                &format!("throttle line, g = {:.4}", self.eq051.g),
                throttle_line(self.eq051.g)
                    .into_iter()
                    .filter(|p| p.1 > 0.55)
                    .collect(),
                GREY,
                Kind::Dashed,
            )
            .add(
                "trajectory from [0.63, 0.62]",
                self.stable_traj.iter().map(|(_, y)| (y[0], y[1])).collect(),
                BLUE,
                Kind::Solid,
            )
            .add(
                "equilibrium",
                vec![(self.eq051.phi, self.eq051.psi)],
                RED,
                Kind::Markers,
            )
            .xr(0.42, 0.68)
            .yr(0.58, 0.82),
        );
        figs
    }

    /// Sections 7–8: the Ziegler–Nichols reaction curve and the fixed PD.
    fn tuning_figures(&self) -> Vec<Figure> {
        let mut figs = Vec::new();
        let rc = &self.zn_curve;
        let paper_tangent = vec![(0.213, 0.0), (0.213 + 1.79, 1.0)];
        figs.push(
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
                paper_tangent,
                ORANGE,
                Kind::Dashed,
            )
            .hline(1.0, "steady state")
            .xr(0.0, 10.0)
            .legend_at(SeriesLabelPosition::LowerRight),
        );
        figs.push(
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
            .hline(10.0 / 11.0, "final value 10/11"),
        );
        for d in [0.35, 0.45, 0.6] {
            if let Some(case) = self.mras_case(d, self.report_gamma, StartPreset::Rest) {
                let s = &case.run.samples;
                let tag = format!("{}", (d * 100.0).round() as i64);
                let fig_no = match tag.as_str() {
                    "35" => "10",
                    "45" => "12",
                    _ => "14 (flows)",
                };
                figs.push(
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
                );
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
                // With D = 0.6 the valve never leaves its minimum: the MIT-rule gate stays shut
                // and the three changes are all exactly zero (drawn on top of each other).
                let f = if unchanged {
                    f.yr(-0.05, 0.05)
                        .note(1.0, 0.036, "all three changes are exactly 0:")
                        .note(
                            1.0,
                            0.029,
                            "the valve stays at co = 0.05, the MIT-rule gate is shut",
                        )
                } else {
                    f.hline(0.0, "no change")
                };
                figs.push(f);
            }
        }
        if let (Some(rest), Some(zero)) = (
            self.mras_case(0.35, self.report_gamma, StartPreset::Rest),
            self.mras_case(0.35, self.report_gamma, StartPreset::Zero),
        ) {
            figs.push(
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
            );
        }
        for start in [StartPreset::Rest, StartPreset::Zero] {
            let mut f = Figure::new(
                if start == StartPreset::Rest {
                    "fig15_pid"
                } else {
                    "fig15_pid_zero"
                },
                &format!(
                    "Fig. 15 — PID Kp = 10, Ki = 24, Kd = 1 vs MRAS, D = 0.35, {start:?} start"
                ),
                "time (s)",
                "measured flow y (–)",
            );
            for ((aw, st, run), color) in self
                .pid
                .iter()
                .filter(|p| p.1 == start)
                .zip([PURPLE, ORANGE, SKY, GREEN])
            {
                let _ = (aw, st);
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
            figs.push(
                f.hline(self.surge_point.phi, "surge line 0.43498")
                    .hline(0.55, "reference")
                    .legend_at(SeriesLabelPosition::LowerRight),
            );
        }
        figs
    }

    /// Section 9: the MRAS over its gains.
    fn gain_sweep_figures(&self) -> Vec<Figure> {
        let mut figs = Vec::new();
        let k1s: Vec<f64> = (1..=60).map(|i| 0.5 * i as f64).collect();
        figs.push(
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
            .hline(0.0, "zero"),
        );
        figs.push(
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
            .hline(0.5, "peak of the characteristic φ = 2W"),
        );
        figs
    }

    /// Section 12: the limit cycle along the throttle.
    fn cycle_figures(&self) -> Vec<Figure> {
        let mut figs = Vec::new();
        let sp = self.surge_point.phi;
        let lcs: Vec<(f64, LimitCycle)> = self
            .lc_vs_throttle
            .iter()
            .filter_map(|(p, c)| c.map(|c| (*p, c)))
            .collect();
        figs.push(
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
            .vline(sp, "surge point")
            .hline(0.0, "flow reversal below"),
        );
        figs.push(
            Figure::new(
                "lc_period_vs_throttle",
                "Beyond the paper — limit-cycle period vs throttle",
                "equilibrium flow of the throttle φ_eq (–)",
                "period (Helmholtz units)",
            )
            .add(
                "period",
                lcs.iter().map(|(p, c)| (*p, c.period)).collect(),
                BLUE,
                Kind::Solid,
            )
            .add(
                "2π/ω at the surge point",
                vec![(sp, 2.0 * std::f64::consts::PI / self.surge_point.frequency)],
                RED,
                Kind::Markers,
            )
            .vline(sp, "surge point"),
        );
        figs.push(
            Figure::new(
                "gamma_sweep",
                "Beyond the paper — adaptation gain γ vs convergence, D = 0.35",
                "adaptation gain γ",
                "log10 |r − y(30 s)|",
            )
            .add(
                "final tracking error",
                self.gamma_sweep
                    .iter()
                    .map(|(g, m)| (*g, (0.55 - m.final_y).abs().max(1e-16).log10()))
                    .collect(),
                BLUE,
                Kind::Solid,
            )
            .add(
                "",
                self.gamma_sweep
                    .iter()
                    .map(|(g, m)| (*g, (0.55 - m.final_y).abs().max(1e-16).log10()))
                    .collect(),
                BLUE,
                Kind::Markers,
            ),
        );
        figs
    }
}
