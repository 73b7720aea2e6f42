//! The report's figures, drawn from the computed [`Results`]: one function per figure, named as
//! the figure is, in files by the report's sections.

mod coupled;
mod esd;
mod machine;
mod stability;
mod sweeps;
mod tuning;

use super::results::Results;
use crate::plot::Figure;
use surge::sim::StartPreset;

impl Results {
    /// All figures, in report order.
    pub fn figures(&self) -> Vec<Figure> {
        let mut figs = vec![
            self.limit_cycle_map(),
            self.fig1_discriminant(),
            self.fig2_real_part(),
            self.fig5_bendixson(),
            self.fig3_flow(),
            self.fig4_pressure(),
            self.fig6_phase(),
            self.fig7_transient(),
            self.fig7_transient_phase(),
            self.fig8_zn(),
            self.pd_linear(),
        ];
        for d in [0.35, 0.45, 0.6] {
            figs.extend(self.mras_flows(d));
            figs.extend(self.mras_gains(d));
        }
        figs.extend(self.mras_start_presets());
        figs.push(self.fig15_pid(StartPreset::Rest));
        figs.push(self.fig15_pid(StartPreset::Zero));
        figs.extend([
            self.averaging(),
            self.surge_point_vs_b(),
            self.lc_amplitude_vs_throttle(),
            self.lc_period_vs_throttle(),
            self.gamma_sweep(),
            self.gamma_sweep_y(),
            self.coupled_phi(),
            self.sampled_y(),
            self.sampled_ise(),
            self.surge_point_vs_speed(),
            self.speed_ramp(),
            self.bifurcation(),
            self.bifurcation_mg3(),
            self.paper_cubic_as_map(),
            self.coupled_duct(),
            self.industrial_pi_vs_mras(),
            self.industrial_trip(),
            self.esd_compressor_flow(),
            self.esd_check_valve(),
        ]);
        figs.extend(self.linear_bode());
        figs
    }
}
