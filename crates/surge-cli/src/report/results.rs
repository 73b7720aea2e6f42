//! Every number and curve the report shows, computed from the library.

use super::loop_runs;
use anyhow::Result;
use rayon::prelude::*;
use surge::analysis::*;
use surge::control::*;
use surge::model::{Characteristic, Cubic, Greitzer};
use surge::ode::{DenseSegment, Dopri5Options, Integrator, sample_uniform};
use surge::sim::*;

/// The adaptation gain the report's MRAS figures use.
pub const REPORT_GAMMA: f64 = 5.0;

/// A closed-loop run, sampled.
pub struct Run {
    /// Legend label.
    pub label: String,
    /// Samples at 0.02 s.
    pub samples: Vec<LoopSample>,
    /// Metrics.
    pub metrics: LoopMetrics,
}

/// A run of the compressor in the loop: what its sensor measures and whether a controller
/// acts (the first is the uncontrolled compressor).
pub struct CoupledRun {
    /// What the sensor measures.
    pub measure: Measurement,
    /// Whether a controller acts (false: the valve held at its minimum).
    pub controlled: bool,
    /// The run.
    pub run: Run,
}

/// The controllers of the sampled-data runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ScanController {
    /// The paper's PD.
    Pd,
    /// The MRAS at γ = 5.
    Mras5,
}

impl ScanController {
    /// Its name in the report's tables and legends.
    pub fn name(self) -> &'static str {
        match self {
            ScanController::Pd => "PD",
            ScanController::Mras5 => "MRAS γ = 5",
        }
    }
}

/// A sampled-data run: its controller, its scan time and the run.
pub struct ScannedRun {
    /// The controller.
    pub controller: ScanController,
    /// The scan time (s; 0: continuous).
    pub scan: f64,
    /// The run.
    pub run: Run,
}

/// One MRAS case.
pub struct MrasCase {
    /// Disturbance.
    pub d: f64,
    /// Adaptation gain.
    pub gamma: f64,
    /// Start preset.
    pub start: StartPreset,
    /// The run.
    pub run: Run,
}

/// The linear PD loop of §IV.C.
pub struct PdLinear {
    /// 10–90 % rise time.
    pub rise: f64,
    /// 2 % settling time.
    pub settle: f64,
    /// 5 % settling time.
    pub settle5: f64,
    /// Steady-state error for a unit step.
    pub ess: f64,
    /// Samples `(t, y)`.
    pub samples: Vec<(f64, f64)>,
}

/// Everything.
pub struct Results {
    /// The paper's model (throttle irrelevant).
    pub model: Greitzer,
    /// Surge point.
    pub surge_point: SurgePoint,
    /// `psi_c(0.4)`.
    pub psi_c_04: f64,
    /// Throttles tested for uniqueness, and how many had exactly one equilibrium.
    pub uniqueness: (usize, usize),
    /// Stability map.
    pub map: Vec<StabilityRow>,
    /// Largest discriminant `(phi, value)`.
    pub disc_max: (f64, f64),
    /// Bendixson sign changes.
    pub bendixson_changes: Vec<f64>,
    /// Distance from the equilibrium at successive section crossings (growth of the oscillation).
    pub growth: Vec<f64>,
    /// The unstable equilibrium phi = 0.4.
    pub eq04: Equilibrium,
    /// Trajectory from [0.41, 0.6746].
    pub unstable_traj: Vec<(f64, [f64; 2])>,
    /// The converged cycle.
    pub cycle: LimitCycle,
    /// One period of it.
    pub cycle_orbit: Vec<[f64; 2]>,
    /// The stable equilibrium phi = 0.51.
    pub eq051: Equilibrium,
    /// Trajectory from [0.63, 0.62].
    pub stable_traj: Vec<(f64, [f64; 2])>,
    /// Its final state.
    pub stable_final: [f64; 2],
    /// Reaction curve of 1/(2s+1).
    pub zn_curve: ReactionCurve,
    /// Its step response.
    pub zn_step: Vec<(f64, f64, f64)>,
    /// Table 1 on the paper's L, T.
    pub zn_paper: ZieglerNichols,
    /// Linear PD loop.
    pub pd_linear: PdLinear,
    /// MRAS cases.
    pub mras: Vec<MrasCase>,
    /// The γ the report uses for the paper's MRAS figures.
    pub report_gamma: f64,
    /// PID runs: (anti-windup, start, run).
    pub pid: Vec<(AntiWindup, StartPreset, Run)>,
    /// Averaging at a few points.
    pub averaging: Vec<AveragingAnalysis>,
    /// γ sweep at D = 0.35.
    pub gamma_sweep: Vec<(f64, LoopMetrics)>,
    /// Runs of the sweep for plotting.
    pub gamma_runs: Vec<Run>,
    /// Surge point vs B.
    pub surge_vs_b: Vec<SurgePointVsB>,
    /// Limit cycle vs throttle (phi_eq, cycle).
    pub lc_vs_throttle: Vec<(f64, Option<LimitCycle>)>,
    /// Coupled-plant runs.
    pub coupled: Vec<CoupledRun>,
    /// Sampled-data runs.
    pub sampled: Vec<ScannedRun>,
    /// Surge point vs rotor speed: (N, phi).
    pub surge_vs_speed: Vec<(f64, Option<f64>)>,
    /// Coupled loop under a speed ramp 1.0 → 0.8.
    pub speed_ramp: Vec<Run>,
    /// The paper's cubic sampled on three speed lines (fan laws) and read back as a map.
    pub paper_map: surge::map::MapCharacteristic,
    /// The bifurcation diagram of the paper's model.
    pub bifurcation: surge::analysis::BifurcationDiagram,
    /// The 3-state model's diagram (B = 2) with stall multipliers.
    pub bifurcation_mg3: surge::analysis::BifurcationDiagram,
    /// Published cases, recomputed.
    pub validation: Vec<surge::validation::ValidationCase>,
    /// The 3-state model in the loop: (B, controller, result).
    pub stall_loop: Vec<(f64, &'static str, StallLoopResult)>,
    /// Industrial anti-surge control: the shipped example scenarios, run.
    pub industrial: Vec<IndustrialRun>,
    /// The lines on the map those runs share.
    pub industrial_lines: std::sync::Arc<SurgeLines>,
    /// The four shipped ESD networks, run.
    pub esd: Vec<EsdRun>,
    /// The linear model of the compressor in the loop on a machine, at the characteristic's peak.
    pub linear: LinearCase,
}

/// The paper's controllers and a close-coupled valve on the 3-state model, D = 0.35.
fn stall_loop_runs() -> Result<Vec<(f64, &'static str, StallLoopResult)>> {
    use surge::model::MooreGreitzer3;
    let mut specs: Vec<(f64, &'static str)> = Vec::new();
    for b in [0.5, 2.0] {
        for name in ["none", "PD", "MRAS γ = 5", "close-coupled valve γ_v = 0.6"] {
            specs.push((b, name));
        }
    }
    specs
        .par_iter()
        .map(
            |&(b, name)| -> Result<(f64, &'static str, StallLoopResult)> {
                let m = MooreGreitzer3::xiao(b, 0.6)?;
                let (m, c) = match name {
                    "none" => (m, AnyController::Off),
                    "PD" => (m, AnyController::Pid(Pid::paper_pd())),
                    "MRAS γ = 5" => (m, AnyController::Mras(Mras::new(5.0)?)),
                    _ => (m.with_close_coupled_valve(0.6)?, AnyController::Off),
                };
                Ok((
                    b,
                    name,
                    run_stall_loop(&StallLoop::new(m, 0.35, 600.0)?, &c)?,
                ))
            },
        )
        .collect()
}

/// The paper's cubic on the speed lines N = 0.8, 0.9, 1 by the fan laws, sampled right of each
/// peak (where a vendor's data would be) and read back as a map.
pub fn paper_cubic_map() -> Result<surge::map::MapCharacteristic> {
    use surge::map::*;
    let map = sample_cubic_map(&Cubic::default(), &[0.8, 0.9, 1.0], 10, 2.0, 3.08)?;
    Ok(MapCharacteristic::new(map, None, MapOptions::default())?)
}

pub(super) fn sampled(cfg: &LoopConfig, c: &AnyController, label: &str) -> Result<Run> {
    let r = simulate_loop(cfg, c)?;
    Ok(Run {
        label: label.to_string(),
        samples: r.sample(0.02)?,
        metrics: r.metrics,
    })
}

fn trajectory(m: &Greitzer, y0: [f64; 2], t_end: f64) -> Result<Vec<(f64, [f64; 2])>> {
    let mut segs: Vec<DenseSegment<2>> = Vec::new();
    Dopri5Options::tolerances(1e-10, 1e-12)
        .integrate(m, 0.0, y0, t_end, &mut [], &mut |s| segs.push(*s))?;
    Ok(sample_uniform(&segs, 0.05))
}

impl Results {
    /// Compute everything (in parallel where independent).
    pub fn compute() -> Result<Results> {
        let (industrial, industrial_lines) = industrial_runs()?;
        let c = Cubic::default();
        let model = Greitzer::new(c, 0.8, 1.0)?;
        let surge_point = surge_point(&model)?;
        let g_max = 0.8 / c.psi_c(0.8).sqrt();
        let tested = 400;
        let unique = (1..=tested)
            .filter(|i| {
                equilibria(&c, g_max * *i as f64 / (tested + 1) as f64, PHI_RANGE)
                    .map(|e| e.len() == 1)
                    .unwrap_or(false)
            })
            .count();
        let map = stability_map(&model, 0.002, 0.798, 399)?;
        let fine = stability_map(&model, 0.0005, 0.7995, 16000)?;
        let disc_max =
            fine.iter()
                .map(|r| (r.phi, r.discriminant))
                .fold(
                    (0.0, f64::NEG_INFINITY),
                    |a, x| if x.1 > a.1 { x } else { a },
                );
        let bendixson_changes = bendixson_sign_changes(&model, 0.002, 0.798, 4000)?;

        let eq04 = throttle_for(&c, 0.4)?;
        let m04 = model.with_throttle(eq04.g)?;
        let y0 = [0.41, 0.6746];
        let unstable_traj = trajectory(&m04, y0, 150.0)?;
        // Growth: distance from the equilibrium at successive upward crossings of phi = 0.4.
        let growth = section_returns(&unstable_traj, eq04.phi, eq04.psi);
        let LimitCycleOutcome::LimitCycle { cycle, .. } =
            find_limit_cycle(&m04, y0, &LimitCycleOptions::default())?
        else {
            anyhow::bail!("no limit cycle at phi_eq = 0.4: the library's result changed");
        };
        let orbit = trajectory(&m04, cycle.section_point, cycle.period)?;
        let cycle_orbit = orbit.into_iter().map(|p| p.1).collect();

        let eq051 = throttle_for(&c, 0.51)?;
        let m051 = model.with_throttle(eq051.g)?;
        let stable_traj = trajectory(&m051, [0.63, 0.62], 60.0)?;
        let long = Dopri5Options::tolerances(1e-10, 1e-12).integrate(
            &m051,
            0.0,
            [0.63, 0.62],
            300.0,
            &mut [],
            &mut |_| {},
        )?;
        let stable_final = long.y;

        let valve = TransferFunction::parse("1/2,1")?;
        let zn_curve = reaction_curve(&valve)?;
        let zn_step = step_response_tf(&valve, 10.0, 501)?;
        let zn_paper = ziegler_nichols(0.213, 1.79, 1.0)?;

        // Linear PD loop: unit step in r, no saturation.
        let pd_linear = loop_runs::pd_linear()?;
        let report_gamma = REPORT_GAMMA;
        let mras = loop_runs::mras_cases()?;
        let pid = loop_runs::pid_runs()?;

        let averaging = [
            (10.0, 10.0),
            (11.0, 10.0),
            (5.0, 2.0),
            (20.0, 10.0),
            (2.0, 0.5),
        ]
        .iter()
        .map(|&(k1, k2)| averaging_analysis(k1, k2, 1.0, 0.55))
        .collect::<surge::Result<Vec<_>>>()?;

        let gamma_sweep = loop_runs::gamma_sweep()?;
        let gamma_runs = loop_runs::gamma_runs()?;

        let bs: Vec<f64> = (0..=54).map(|i| 0.3 + 0.05 * i as f64).collect();
        let surge_vs_b = surge_point_vs_b(&c, &bs)?;

        let mut phis: Vec<f64> = (0..=22).map(|i| 0.20 + 0.01 * i as f64).collect();
        phis.extend([0.425, 0.43, 0.432, 0.434]);
        let lc_vs_throttle = phis
            .par_iter()
            .map(|&phi| -> Result<(f64, Option<LimitCycle>)> {
                let eq = throttle_for(&c, phi)?;
                let m = model.with_throttle(eq.g)?;
                let opts = LimitCycleOptions {
                    t_max: 20_000.0,
                    tol: 1e-7,
                    ..Default::default()
                };
                Ok(match find_limit_cycle(&m, [phi + 0.01, eq.psi], &opts) {
                    Ok(LimitCycleOutcome::LimitCycle { cycle, .. }) => (phi, Some(cycle)),
                    _ => (phi, None),
                })
            })
            .collect::<Result<Vec<_>>>()?;

        let coupled = loop_runs::coupled_runs()?;
        let sampled_runs = loop_runs::sampled_runs()?;
        let speeds: Vec<f64> = (0..=16).map(|i| 0.8 + 0.025 * i as f64).collect();
        let surge_vs_speed =
            surge_point_vs_speed(&surge::map::SpeedFamily::Cubic(c), 0.8, &speeds)?;
        let speed_ramp = loop_runs::speed_ramp_runs()?;

        let ((validation, stall_loop), (bifurcation, bifurcation_mg3)) = rayon::join(
            || rayon::join(surge::validation::published_cases, stall_loop_runs),
            || {
                rayon::join(
                    || {
                        surge::analysis::bifurcation_diagram(
                            surge::analysis::DiagramModel::Greitzer,
                            None,
                            None,
                        )
                    },
                    || {
                        surge::analysis::bifurcation_diagram(
                            surge::analysis::DiagramModel::MooreGreitzer3,
                            None,
                            None,
                        )
                    },
                )
            },
        );
        let (validation, bifurcation, bifurcation_mg3) =
            (validation?, bifurcation?, bifurcation_mg3?);
        let stall_loop = stall_loop?;
        Ok(Results {
            sampled: sampled_runs,
            surge_vs_speed,
            speed_ramp,
            model,
            surge_point,
            psi_c_04: c.psi_c(0.4),
            uniqueness: (tested, unique),
            map,
            disc_max,
            bendixson_changes,
            growth,
            eq04,
            unstable_traj,
            cycle,
            cycle_orbit,
            eq051,
            stable_traj,
            stable_final,
            zn_curve,
            zn_step,
            zn_paper,
            pd_linear,
            mras,
            report_gamma,
            pid,
            averaging,
            gamma_sweep,
            gamma_runs,
            surge_vs_b,
            lc_vs_throttle,
            coupled,
            paper_map: paper_cubic_map()?,
            bifurcation,
            bifurcation_mg3,
            validation,
            stall_loop,
            industrial,
            industrial_lines,
            esd: esd_runs()?,
            linear: LinearCase::compute()?,
        })
    }

    /// A MRAS case.
    pub fn mras_case(&self, d: f64, gamma: f64, start: StartPreset) -> Option<&MrasCase> {
        self.mras
            .iter()
            .find(|m| m.d == d && m.gamma == gamma && m.start == start)
    }
}

/// One shipped industrial scenario, run: its loop metrics and its path on the map.
pub struct IndustrialRun {
    /// The scenario's file name.
    pub file: &'static str,
    /// Its name.
    pub name: String,
    /// The controller.
    pub controller: &'static str,
    /// Loop metrics.
    pub metrics: LoopMetrics,
    /// Metrics on the map.
    pub map: surge::sim::AntiSurgeMetrics,
}

/// The scenarios of the report's industrial section (the files in `examples/scenarios`).
const INDUSTRIAL: [(&str, &str); 6] = [
    (
        "antisurge_pi_d035.toml",
        include_str!("../../../../examples/scenarios/antisurge_pi_d035.toml"),
    ),
    (
        "antisurge_pi_mras_d035.toml",
        include_str!("../../../../examples/scenarios/antisurge_pi_mras_d035.toml"),
    ),
    (
        "safety_on.toml",
        include_str!("../../../../examples/scenarios/safety_on.toml"),
    ),
    (
        "trip_no_recycle.toml",
        include_str!("../../../../examples/scenarios/trip_no_recycle.toml"),
    ),
    (
        "trip_fast_valve.toml",
        include_str!("../../../../examples/scenarios/trip_fast_valve.toml"),
    ),
    (
        "trip_slow_valve.toml",
        include_str!("../../../../examples/scenarios/trip_slow_valve.toml"),
    ),
];

fn industrial_runs() -> Result<(Vec<IndustrialRun>, std::sync::Arc<SurgeLines>)> {
    let runs = INDUSTRIAL
        .par_iter()
        .map(|&(file, src)| -> Result<(IndustrialRun, _)> {
            let scenario = crate::scenario::Scenario::parse(src)?;
            let case = scenario.to_case(src)?;
            let lines = case
                .lines
                .clone()
                .ok_or_else(|| anyhow::anyhow!("{file}: no lines on the map"))?;
            let run = simulate_loop(&case.config, &case.controller)?;
            let map = surge::sim::AntiSurgeMetrics::of(&run, &lines, 2000)?;
            Ok((
                IndustrialRun {
                    file,
                    name: scenario.name.clone().unwrap_or_default(),
                    controller: case.controller_name(),
                    metrics: run.metrics,
                    map,
                },
                lines,
            ))
        })
        .collect::<Result<Vec<_>>>()?;
    let lines = runs[0].1.clone();
    Ok((runs.into_iter().map(|r| r.0).collect(), lines))
}

/// One shipped ESD network, run (on the vendor map bigfanc).
pub struct EsdRun {
    /// The scenario's file name.
    pub file: &'static str,
    /// What opens at the trip.
    pub opens: &'static str,
    /// The run's metrics (the JSON summary's, network metrics included).
    pub metrics: serde_json::Value,
    /// The compressor's flow against time, `(s, kg/s)`.
    pub compressor: Vec<(f64, f64)>,
    /// The flow through the check valve against time, `(s, kg/s)`.
    pub check: Vec<(f64, f64)>,
    /// The drive's trip time [s].
    pub trip_s: f64,
    /// The detector's first surge [s].
    pub first_detection_s: Option<f64>,
}

/// The report's ESD section: the four network scenarios of `examples/scenarios`.
const ESD: [(&str, &str, &str); 4] = [
    (
        "esd_no_recycle.toml",
        "nothing",
        include_str!("../../../../examples/scenarios/esd_no_recycle.toml"),
    ),
    (
        "esd_recycle_cooler.toml",
        "the recycle valve, through the cooler",
        include_str!("../../../../examples/scenarios/esd_recycle_cooler.toml"),
    ),
    (
        "esd_hot_bypass.toml",
        "a hot-gas bypass to the suction",
        include_str!("../../../../examples/scenarios/esd_hot_bypass.toml"),
    ),
    (
        "esd_check_valve_slow.toml",
        "the recycle valve; the check valve shuts in 1.5 s",
        include_str!("../../../../examples/scenarios/esd_check_valve_slow.toml"),
    ),
];

/// The name of the slow check valve's case run with the ideal check valve.
pub const ESD_IDEAL: &str = "esd_check_valve_slow.toml, ideal check valve";

fn esd_runs() -> Result<Vec<EsdRun>> {
    // The scenarios read ../maps/bigfanc.map: the map, built in, is written beside them.
    let map = crate::bundled_map::BundledMap::new("report-esd")?;
    // The slow check valve's case once more with the ideal check valve (for the figure; its
    // [expect] is the slow valve's, so it is left out).
    let slow = ESD[3].2;
    let ideal = slow.replace("closing_time = \"1.5 s\"\n", "");
    let ideal = ideal[..ideal.find("[expect]").unwrap_or(ideal.len())].to_string();
    let mut cases: Vec<(&'static str, &'static str, String)> =
        ESD.iter().map(|&(f, o, s)| (f, o, s.to_string())).collect();
    cases.push((ESD_IDEAL, "the recycle valve; an ideal check valve", ideal));
    cases
        .par_iter()
        .map(|(file, opens, src)| -> Result<EsdRun> {
            let (file, opens, src) = (*file, *opens, src.as_str());
            let scenario = crate::scenario::Scenario::parse(src)?;
            let (case, run, summary) =
                surge_scenario::run::run_scenario(&scenario, src, &map.scenarios())?;
            let m = case
                .machine
                .ok_or_else(|| anyhow::anyhow!("{file}: no machine"))?;
            let check = case.config.plant.network().and_then(|n| n.link("check"));
            let (mut compressor, mut through) = (vec![], vec![]);
            let dt = run.last.t / 1000.0;
            for k in 0..=1000 {
                let t = k as f64 * dt;
                let s = run.sample_at(t)?;
                let ts = m.model_time_to_seconds(t);
                compressor.push((ts, m.phi_to_mass_flow(s.phi)));
                if let (Some(j), Some(at)) = (check, run.network_at(t)?) {
                    through.push((ts, m.phi_to_mass_flow(at.flow[j])));
                }
            }
            let trip = case
                .config
                .plant
                .shaft()
                .and_then(|s| s.drive.trip_time)
                .unwrap_or(0.0);
            Ok(EsdRun {
                file,
                opens,
                metrics: summary["metrics"].clone(),
                compressor,
                check: through,
                trip_s: m.model_time_to_seconds(trip),
                first_detection_s: run.detections.first().map(|d| m.model_time_to_seconds(d.t)),
            })
        })
        .collect::<Result<Vec<_>>>()
}

/// The open loop on a machine, linearised: the flow's response to the throttle.
pub struct LinearCase {
    /// The machine (U = 350 m/s, V = 4 m³, A = 0.05 m², L = 3 m).
    pub machine: surge::machine::Machine,
    /// The model in SI.
    pub model: surge::sim::StateSpace,
}

impl LinearCase {
    fn compute() -> Result<LinearCase> {
        use surge::control::{Pid, Reference, Valve};
        use surge::sim::{CoupledPlant, LoopClosure, LoopConfig, SharedPlant, linearize_loop};
        let machine = surge::machine::Machine::builder(350.0, 4.0, 0.05, 3.0).build()?;
        // At the cubic's peak, where the plant's natural frequency is omega_H exactly.
        let phi = 2.0 * Cubic::default().w;
        let cfg = LoopConfig {
            plant: SharedPlant::from(CoupledPlant {
                b: machine.b(),
                ..CoupledPlant::default()
            }),
            valve: Valve {
                co_min: 0.0,
                ..Valve::default()
            },
            d0: Some(phi),
            reference: Reference::Constant(phi),
            disturbance: surge::control::Disturbance::Lag {
                target: phi,
                tau: 1.0,
            },
            ..LoopConfig::default()
        };
        let model = linearize_loop(&cfg, &Pid::pd(0.0, 0.0)?, LoopClosure::Open)?
            .in_si(&machine, None, None);
        Ok(LinearCase { machine, model })
    }
}
