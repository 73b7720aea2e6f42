//! Sections 1–6: the model and its map, stability along the equilibrium line, the unstable and
//! the stable transient.

use super::super::results::Results;
use crate::plot::{BLUE, Figure, GREEN, GREY, INK, Kind, PURPLE, RED, SKY};
use surge::analysis::*;
use surge::model::Characteristic;

impl Results {
    /// The paper's characteristic from φ = −0.05 to 0.8.
    fn characteristic_points(&self) -> Vec<(f64, f64)> {
        let c = self.model.characteristic;
        (0..=170)
            .map(|i| {
                let p = -0.05 + 0.005 * i as f64;
                (p, c.psi_c(p))
            })
            .collect()
    }

    /// A column of the stability map against the equilibrium flow.
    fn stability_column(&self, f: &dyn Fn(&StabilityRow) -> f64) -> Vec<(f64, f64)> {
        self.map.iter().map(|r| (r.phi, f(r))).collect()
    }

    /// The limit cycle as `(φ, ψ)`.
    pub(super) fn cycle_points(&self) -> Vec<(f64, f64)> {
        self.cycle_orbit.iter().map(|p| (p[0], p[1])).collect()
    }

    pub(super) fn limit_cycle_map(&self) -> Figure {
        let sp = self.surge_point.phi;
        Figure::new(
            "limit_cycle_map",
            "Surge limit cycle on the compressor map (throttle with φ_eq = 0.40)",
            "flow coefficient φ (–)",
            "pressure rise ψ (–)",
        )
        .add(
            "characteristic ψ_c(φ), eq. 1",
            self.characteristic_points(),
            INK,
            Kind::Solid,
        )
        .add(
            &format!("throttle line, g = {:.4}", self.eq04.g),
            throttle_line(self.eq04.g),
            GREY,
            Kind::Dashed,
        )
        .add("limit cycle", self.cycle_points(), RED, Kind::Solid)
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
        .yr(0.15, 0.95)
    }

    pub(super) fn fig1_discriminant(&self) -> Figure {
        Figure::new(
            "fig1_discriminant",
            "Fig. 1 — discriminant Δ of the characteristic equation",
            "equilibrium flow φ (–)",
            "Δ (1/time²)",
        )
        .add(
            "Δ = trace² − 4 det (ours)",
            self.stability_column(&|r| r.discriminant),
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
        .hline(0.0, "Δ = 0")
    }

    pub(super) fn fig2_real_part(&self) -> Figure {
        let sp = self.surge_point.phi;
        Figure::new(
            "fig2_real_part",
            "Fig. 2 — real part of the eigenvalues along the equilibrium line",
            "equilibrium flow φ (–)",
            "Re λ (1/time)",
        )
        .add(
            "Re λ = trace/2 (ours)",
            self.stability_column(&|r| r.real_part),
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
        .vline(sp, &format!("surge point φ = {sp:.5}"))
    }

    pub(super) fn fig5_bendixson(&self) -> Figure {
        let sp = self.surge_point.phi;
        Figure::new(
            "fig5_bendixson",
            "Fig. 5 — Bendixson's R = ∂f₁/∂φ + ∂f₂/∂ψ on the equilibrium line (eq. 12)",
            "equilibrium flow φ (–)",
            "R (1/time)",
        )
        .add(
            "R (eq. 12)",
            self.stability_column(&|r| r.trace),
            PURPLE,
            Kind::Solid,
        )
        .hline(0.0, "R = 0")
        .vline(sp, &format!("sign change φ = {sp:.5}"))
    }

    pub(super) fn fig3_flow(&self) -> Figure {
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
        .hline(self.eq04.phi, "equilibrium φ = 0.40")
    }

    pub(super) fn fig4_pressure(&self) -> Figure {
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
        .hline(self.eq04.psi, "equilibrium ψ = 0.67456")
    }

    pub(super) fn fig6_phase(&self) -> Figure {
        Figure::new(
            "fig6_phase",
            "Fig. 6 — phase plane: the spiral leaves the unstable focus and settles on the limit cycle",
            "flow coefficient φ (–)",
            "pressure rise ψ (–)",
        )
        .add(
            "characteristic",
            self.characteristic_points(),
            INK,
            Kind::Solid,
        )
        .add(
            "trajectory from [0.41, 0.6746]",
            self.unstable_traj
                .iter()
                .map(|(_, y)| (y[0], y[1]))
                .collect(),
            SKY,
            Kind::Solid,
        )
        .add("limit cycle", self.cycle_points(), RED, Kind::Solid)
        .add(
            "equilibrium",
            vec![(self.eq04.phi, self.eq04.psi)],
            BLUE,
            Kind::Markers,
        )
        .xr(0.0, 0.75)
        .yr(0.15, 0.95)
    }

    pub(super) fn fig7_transient(&self) -> Figure {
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
        .hline(self.eq051.psi, "ψ_eq = 0.71156")
    }

    pub(super) fn fig7_transient_phase(&self) -> Figure {
        Figure::new(
            "fig7_transient_phase",
            "Transient in the phase plane: a stable focus at [0.51, 0.7116]",
            "flow coefficient φ (–)",
            "pressure rise ψ (–)",
        )
        .add(
            "characteristic",
            self.characteristic_points()
                .into_iter()
                .filter(|p| p.0 > 0.35)
                .collect(),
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
        .yr(0.58, 0.82)
    }
}

/// The throttle line `φ = g sqrt(ψ)` from ψ = 0.16 to 0.95.
fn throttle_line(g: f64) -> Vec<(f64, f64)> {
    (0..=100)
        .map(|i| {
            let psi = 0.16 + 0.79 * i as f64 / 100.0;
            (g * psi.sqrt(), psi)
        })
        .collect()
}
