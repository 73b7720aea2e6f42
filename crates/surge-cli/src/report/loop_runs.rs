//! The report's closed-loop runs, one function per group of runs.

use super::results::{
    CoupledRun, MrasCase, PdLinear, REPORT_GAMMA, Run, ScanController, ScannedRun, sampled,
};
use anyhow::Result;
use rayon::prelude::*;
use surge::control::*;
use surge::sim::*;

/// The fixed PD on the linear valve: a unit step in `r`, no saturation.
pub(super) fn pd_linear() -> Result<PdLinear> {
    let lin_cfg = LoopConfig {
        reference: Reference::Constant(1.0),
        disturbance: Disturbance::Lag {
            target: 0.0,
            tau: 1.0,
        },
        d0: Some(0.0),
        valve: Valve {
            tau: 2.0,
            co_min: -1e6,
            co_max: 1e6,
            ..Valve::default()
        },
        start: StartPreset::Zero,
        t_end: 4.0,
        ..LoopConfig::default()
    };
    let pd = AnyController::Pid(Pid::paper_pd());
    let lin = simulate_loop(&lin_cfg, &pd)?;
    let step = StepResponse::of(&lin, 1e-4)?;
    let pd_linear = PdLinear {
        rise: step.rise_time,
        settle: step.settling_time_2.unwrap_or(f64::NAN),
        settle5: step.settling_time_5,
        ess: step.steady_state_error,
        samples: lin.sample(0.01)?.iter().map(|s| (s.t, s.y)).collect(),
    };
    Ok(pd_linear)
}

/// The MRAS runs of Figs. 10–14 (at the report's γ and at γ = 1, both start presets).
pub(super) fn mras_cases() -> Result<Vec<MrasCase>> {
    let report_gamma = REPORT_GAMMA;
    let mras_specs: Vec<(f64, f64, StartPreset)> = vec![
        (0.35, report_gamma, StartPreset::Rest),
        (0.45, report_gamma, StartPreset::Rest),
        (0.6, report_gamma, StartPreset::Rest),
        (0.35, 1.0, StartPreset::Rest),
        (0.45, 1.0, StartPreset::Rest),
        (0.35, report_gamma, StartPreset::Zero),
        (0.6, report_gamma, StartPreset::Zero),
    ];
    let mras = mras_specs
        .par_iter()
        .map(|&(d, gamma, start)| -> Result<MrasCase> {
            let cfg = LoopConfig {
                start,
                ..LoopConfig::paper(d)
            };
            let run = sampled(
                &cfg,
                &AnyController::Mras(Mras::new(gamma)?),
                &format!("MRAS γ = {gamma}, D = {d}, {start:?} start"),
            )?;
            Ok(MrasCase {
                d,
                gamma,
                start,
                run,
            })
        })
        .collect::<Result<Vec<_>>>()?;

    Ok(mras)
}

/// The PID of Fig. 15 with each anti-windup, from both start presets.
pub(super) fn pid_runs() -> Result<Vec<(AntiWindup, StartPreset, Run)>> {
    let pid_specs: Vec<(AntiWindup, StartPreset)> = [StartPreset::Rest, StartPreset::Zero]
        .iter()
        .flat_map(|&s| {
            [
                AntiWindup::None,
                AntiWindup::Clamp,
                AntiWindup::BackCalculation,
                AntiWindup::BackCalculationValve,
            ]
            .map(|a| (a, s))
        })
        .collect();
    let pid = pid_specs
        .par_iter()
        .map(|&(aw, start)| -> Result<(AntiWindup, StartPreset, Run)> {
            let cfg = LoopConfig {
                start,
                ..LoopConfig::paper(0.35)
            };
            let c = AnyController::Pid(Pid {
                anti_windup: aw,
                ..Pid::paper_pid()
            });
            Ok((
                aw,
                start,
                sampled(&cfg, &c, &format!("PID, anti-windup {}", aw.as_str()))?,
            ))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(pid)
}

/// The MRAS's metrics over the adaptation gain, D = 0.35.
pub(super) fn gamma_sweep() -> Result<Vec<(f64, LoopMetrics)>> {
    let gammas = [0.0, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0];
    let gamma_sweep = gammas
        .par_iter()
        .map(|&g| -> Result<(f64, LoopMetrics)> {
            Ok((
                g,
                simulate_loop(&LoopConfig::paper(0.35), &Mras::new(g)?)?.metrics,
            ))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(gamma_sweep)
}

/// The MRAS over a few adaptation gains, D = 0.35, sampled for plotting.
pub(super) fn gamma_runs() -> Result<Vec<Run>> {
    let gamma_runs = [0.0, 0.5, 1.0, 2.0, 5.0, 10.0]
        .par_iter()
        .map(|&g| {
            sampled(
                &LoopConfig::paper(0.35),
                &AnyController::Mras(Mras::new(g)?),
                &format!("γ = {g}"),
            )
        })
        .collect::<Result<Vec<_>>>()?;

    Ok(gamma_runs)
}

/// The compressor put back into the loop, measuring the outflow or the duct flow, D = 0.35.
pub(super) fn coupled_runs() -> Result<Vec<CoupledRun>> {
    let coupled_specs: Vec<(&str, AnyController, Measurement)> = vec![
        (
            "valve at minimum (no control)",
            AnyController::Off,
            Measurement::Outflow,
        ),
        (
            "PD, measuring outflow φ_T + co",
            AnyController::Pid(Pid::paper_pd()),
            Measurement::Outflow,
        ),
        (
            "MRAS γ = 5, measuring outflow",
            AnyController::Mras(Mras::new(5.0)?),
            Measurement::Outflow,
        ),
        (
            "PD, measuring duct flow φ",
            AnyController::Pid(Pid::paper_pd()),
            Measurement::Duct,
        ),
        (
            "MRAS γ = 5, measuring duct flow φ",
            AnyController::Mras(Mras::new(5.0)?),
            Measurement::Duct,
        ),
    ];
    let coupled = coupled_specs
        .par_iter()
        .map(|(label, ctrl, measure)| {
            let cfg = LoopConfig {
                plant: SharedPlant::from(CoupledPlant {
                    measure: *measure,
                    ..CoupledPlant::default()
                }),
                t_end: 80.0,
                ..LoopConfig::paper(0.35)
            };
            Ok(CoupledRun {
                measure: *measure,
                controlled: !matches!(ctrl, AnyController::Off),
                run: sampled(&cfg, ctrl, label)?,
            })
        })
        .collect::<Result<Vec<_>>>()?;

    Ok(coupled)
}

/// The PD and the MRAS on sampled-data controllers over the scan time, D = 0.35.
pub(super) fn sampled_runs() -> Result<Vec<ScannedRun>> {
    let scans = [0.0, 0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.5];
    let sampled_specs: Vec<(ScanController, f64)> = [ScanController::Pd, ScanController::Mras5]
        .iter()
        .flat_map(|&c| scans.iter().map(move |&t| (c, t)))
        .collect();
    let sampled_runs = sampled_specs
        .par_iter()
        .map(|&(controller, scan)| -> Result<ScannedRun> {
            let cfg = LoopConfig {
                sample_time: scan,
                ..LoopConfig::paper(0.35)
            };
            let ctrl = match controller {
                ScanController::Pd => AnyController::Pid(Pid::paper_pd()),
                ScanController::Mras5 => AnyController::Mras(Mras::new(5.0)?),
            };
            let label = format!(
                "{}, T_s = {} ms",
                controller.name(),
                (scan * 1000.0).round()
            );
            Ok(ScannedRun {
                controller,
                scan,
                run: sampled(&cfg, &ctrl, &label)?,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(sampled_runs)
}

/// The coupled loop under a speed ramp 1.0 → 0.8 (5–10 s), D = 0.35.
pub(super) fn speed_ramp_runs() -> Result<Vec<Run>> {
    let ramp = Disturbance::Ramp {
        to: 0.8,
        t_start: 5.0,
        duration: 5.0,
    };
    let ramp_specs: Vec<(&str, AnyController)> = vec![
        ("valve at minimum (no control)", AnyController::Off),
        ("PD", AnyController::Pid(Pid::paper_pd())),
        ("MRAS γ = 5", AnyController::Mras(Mras::new(5.0)?)),
    ];
    let speed_ramp = ramp_specs
        .par_iter()
        .map(|(label, ctrl)| {
            let cfg = LoopConfig {
                plant: SharedPlant::from(CoupledPlant {
                    speed: Some(ramp.clone()),
                    ..CoupledPlant::default()
                }),
                t_end: 60.0,
                ..LoopConfig::paper(0.35)
            };
            sampled(&cfg, ctrl, label)
        })
        .collect::<Result<Vec<_>>>()?;

    // Beyond two states: independent of the rest, in parallel.
    Ok(speed_ramp)
}
