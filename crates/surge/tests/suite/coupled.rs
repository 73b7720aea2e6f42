//! Beyond the paper: the compressor in the loop, sampled-data control, speed changes.

use super::faults::FailSafeWhen;
use surge::analysis::surge_point;
use surge::control::*;
use surge::model::{Characteristic, Cubic, Greitzer};
use surge::sim::*;

fn coupled(measure: Measurement) -> LoopConfig {
    LoopConfig {
        plant: SharedPlant::from(CoupledPlant {
            measure,
            ..CoupledPlant::default()
        }),
        t_end: 80.0,
        ..LoopConfig::paper(0.35)
    }
}

fn no_control() -> Pid {
    Pid::pd(0.0, 0.0).unwrap()
}

#[test]
fn coupled_rest_state_is_an_equilibrium() {
    // D = d0: nothing should move.
    let cfg = LoopConfig {
        t_end: 20.0,
        ..coupled(Measurement::Outflow)
    };
    let cfg = LoopConfig {
        disturbance: Disturbance::Lag {
            target: 0.55,
            tau: 1.0,
        },
        ..cfg
    };
    let run = simulate_loop(&cfg, &no_control()).unwrap();
    let s = run.sample(1.0).unwrap();
    for p in &s {
        assert!(
            (p.phi - s[0].phi).abs() < 1e-9 && (p.psi - s[0].psi).abs() < 1e-9,
            "t {}",
            p.t
        );
    }
    // In steady state the outflow equals the compressor flow (phi = phi_T + co).
    assert!((s[0].y - s[0].phi).abs() < 1e-12);
}

#[test]
fn without_control_d_0_35_drives_the_compressor_into_surge() {
    let run = simulate_loop(&coupled(Measurement::Outflow), &no_control()).unwrap();
    let m = run.metrics;
    assert!(m.surge_detected, "{m:?}");
    assert!(m.phi_oscillation_amplitude > 0.2);
    assert!(m.min_phi < 0.2);
    // The surge cycle is the model's limit cycle at the throttle that passes D + 0.05 ... its
    // period is close to the open-loop cycle's (7.1–7.2 for phi_eq near 0.40).
    let p = m.phi_oscillation_period.unwrap();
    assert!(p > 6.8 && p < 7.5, "{p}");
}

#[test]
fn pd_and_mras_measuring_outflow_keep_it_out_of_surge() {
    for ctrl in [
        AnyController::Pid(Pid::pd(10.0, 0.7).unwrap()),
        AnyController::Mras(Mras::new(5.0).unwrap()),
        AnyController::Mras(Mras::new(1.0).unwrap()),
    ] {
        let run = simulate_loop(&coupled(Measurement::Outflow), &ctrl).unwrap();
        let m = run.metrics;
        assert!(!m.surge_detected, "{}: {m:?}", ctrl.name());
        assert!(
            m.min_phi
                > surge_point(&Greitzer::new(Cubic::default(), 0.8, 1.0).unwrap())
                    .unwrap()
                    .phi
        );
        assert!(m.phi_oscillation_amplitude < 1e-3);
    }
}

#[test]
fn measuring_the_duct_flow_fails_to_stop_surge() {
    // The honest result: with phi measured the valve saturates open and phi keeps oscillating.
    for ctrl in [
        AnyController::Pid(Pid::pd(10.0, 0.7).unwrap()),
        AnyController::Mras(Mras::new(5.0).unwrap()),
    ] {
        let run = simulate_loop(&coupled(Measurement::Duct), &ctrl).unwrap();
        assert!(run.metrics.surge_detected, "{}", ctrl.name());
        assert!(run.metrics.phi_oscillation_amplitude > 0.1);
        assert!(run.metrics.valve_saturated_fraction > 0.3);
    }
}

#[test]
fn coupled_event_run_agrees_with_rk4() {
    let cfg = LoopConfig {
        t_end: 20.0,
        ..coupled(Measurement::Outflow)
    };
    let m = Mras::new(2.0).unwrap();
    let a = simulate_loop(&cfg, &m).unwrap();
    let rk = LoopConfig {
        solver: Solver::Rk4 { h: 2e-4 },
        ..cfg.clone()
    };
    let b = simulate_loop(&rk, &m).unwrap();
    let sa = a.sample(0.5).unwrap();
    let sb = b.sample(0.5).unwrap();
    for (x, y) in sa.iter().zip(&sb) {
        assert!(
            (x.phi - y.phi).abs() < 1e-5 && (x.y - y.y).abs() < 1e-5,
            "t {}",
            x.t
        );
    }
}

#[test]
fn sampled_data_converges_to_continuous_and_degrades_with_scan_time() {
    let pd = Pid::pd(10.0, 0.7).unwrap();
    let cont = simulate_loop(&LoopConfig::paper(0.35), &pd)
        .unwrap()
        .metrics;
    let mut ises = Vec::new();
    for ts in [0.001, 0.01, 0.1, 0.3, 0.5] {
        let cfg = LoopConfig {
            sample_time: ts,
            ..LoopConfig::paper(0.35)
        };
        let m = simulate_loop(&cfg, &pd).unwrap().metrics;
        ises.push(m.ise);
        if ts == 0.001 {
            assert!((m.final_y - cont.final_y).abs() < 1e-6);
            assert!(
                (m.ise - cont.ise).abs() < 1e-3 * cont.ise.max(1e-3) + 1e-5,
                "{} vs {}",
                m.ise,
                cont.ise
            );
        }
    }
    assert!(ises.windows(2).all(|w| w[1] >= w[0] * 0.999), "{ises:?}");
    assert!(ises[4] > ises[0]);
}

#[test]
fn sampled_command_is_held_between_scans() {
    let pd = Pid::pd(10.0, 0.7).unwrap();
    let cfg = LoopConfig {
        sample_time: 0.25,
        t_end: 3.0,
        ..LoopConfig::paper(0.35)
    };
    let run = simulate_loop(&cfg, &pd).unwrap();
    let s = run.sample(0.05).unwrap();
    for w in s.windows(2) {
        let same_scan = (w[0].t / 0.25 + 1e-9).floor() == (w[1].t / 0.25 - 1e-9).floor();
        let on_boundary = (w[0].t / 0.25 - (w[0].t / 0.25).round()).abs() < 1e-9;
        if same_scan && !on_boundary {
            assert_eq!(w[0].u, w[1].u, "t {}..{}", w[0].t, w[1].t);
        }
    }
}

#[test]
fn speed_moves_the_surge_point_by_the_fan_laws() {
    let c = Cubic::default();
    let base = surge_point(&Greitzer::new(c, 0.8, 1.0).unwrap())
        .unwrap()
        .phi;
    let mut last = 0.0;
    // Below N = 0.8 the effective B is so small that every equilibrium is stable.
    let slow = Greitzer::new(scaled_characteristic(&c, 0.7), 0.8 * 0.7, 1.0).unwrap();
    assert!(matches!(
        surge_point(&slow),
        Err(surge::SurgeError::NoSurgePoint { .. })
    ));
    for n in [0.8, 0.9, 1.0, 1.1, 1.2] {
        let m = Greitzer::new(scaled_characteristic(&c, n), 0.8 * n, 1.0).unwrap();
        let sp = surge_point(&m).unwrap().phi;
        assert!(sp > last);
        last = sp;
        if n == 1.0 {
            assert_eq!(sp, base);
        }
    }
}

#[test]
fn speed_ramp_down_in_the_coupled_loop() {
    // N from 1.0 to 0.8 in 5 s, D = 0.35. Lower speed lowers B (B ∝ N) and the surge point:
    // without control the surge dies out once the speed is down; both loops keep the
    // compressor out of surge throughout, the MRAS holding y = r at the cost of recycle flow.
    let ramp = Disturbance::Ramp {
        to: 0.8,
        t_start: 5.0,
        duration: 5.0,
    };
    let cfg = LoopConfig {
        plant: SharedPlant::from(CoupledPlant {
            speed: Some(ramp),
            ..CoupledPlant::default()
        }),
        t_end: 60.0,
        ..LoopConfig::paper(0.35)
    };
    let open = simulate_loop(&cfg, &no_control()).unwrap();
    // It surged before the speed came down (surge events), and the cycle died out after.
    assert!(!open.metrics.sustained_surge);
    assert!(open.metrics.surge_detected && open.metrics.surge_count > 0);
    assert!(open.metrics.min_phi < 0.3);
    assert_eq!(
        open.surge_events.len(),
        open.metrics.surge_count + open.metrics.flow_reversal_count
    );
    let pd = simulate_loop(&cfg, &Pid::pd(10.0, 0.7).unwrap()).unwrap();
    let mras = simulate_loop(&cfg, &Mras::new(5.0).unwrap()).unwrap();
    for r in [&pd, &mras] {
        assert!(
            !r.metrics.surge_detected && r.metrics.min_phi > 0.45,
            "{:?}",
            r.metrics
        );
    }
    assert!((mras.metrics.final_y - 0.55).abs() < 1e-3);
    assert!(pd.metrics.final_y < 0.535);
    // The cost: more recycle flow than at constant speed.
    let constant = LoopConfig {
        plant: SharedPlant::from(CoupledPlant::default()),
        ..cfg.clone()
    };
    let mras_const = simulate_loop(&constant, &Mras::new(5.0).unwrap()).unwrap();
    assert!(
        mras.last.co > mras_const.last.co + 0.05,
        "{} vs {}",
        mras.last.co,
        mras_const.last.co
    );
}

#[test]
fn transient_surge_and_flow_reversal_are_events() {
    // Measuring the duct flow with a slow valve (tau_v = 8) and D = 0.2: the flow falls through
    // the surge line while the valve opens. Each fall is an event, located on the dense output.
    let cfg = LoopConfig {
        disturbance: Disturbance::Lag {
            target: 0.2,
            tau: 1.0,
        },
        valve: Valve {
            tau: 8.0,
            ..Valve::default()
        },
        t_end: 30.0,
        ..coupled(Measurement::Duct)
    };
    let pd = Pid::pd(10.0, 0.7).unwrap();
    let run = simulate_loop(&cfg, &pd).unwrap();
    let m = run.metrics;
    assert!(m.surge_detected && m.surge_count >= 1, "{m:?}");
    let line = m.surge_line;
    let first = run.surge_events[0];
    assert_eq!(first.kind, SurgeEventKind::Surge);
    assert_eq!(m.first_surge_time, Some(first.t));
    // At the event phi is on the line, just before above it, just after below.
    let at = |t: f64| run.sample_at(t).unwrap().phi;
    assert!((at(first.t) - line).abs() < 1e-7, "{}", at(first.t) - line);
    assert!(at(first.t - 1e-3) > line && at(first.t + 1e-3) < line);
    // The margin at the smallest flow, both conventions.
    assert!((m.min_surge_margin - (m.min_phi - line) / line).abs() < 1e-15);
    assert!((m.min_surge_margin_api.unwrap() - (m.min_phi - line) / m.min_phi).abs() < 1e-15);
    assert!(m.min_surge_margin < 0.0);
    // Without control the cycle is deep: the flow reverses, once per cycle.
    let open = simulate_loop(&cfg, &no_control()).unwrap();
    let om = open.metrics;
    assert!(om.flow_reversal && om.flow_reversal_count >= 2, "{om:?}");
    assert!(om.min_surge_margin_api.is_none());
    assert!(open.surge_events.windows(2).all(|w| w[0].t <= w[1].t));
    let reversals = open
        .surge_events
        .iter()
        .filter(|e| e.kind == SurgeEventKind::FlowReversal);
    for e in reversals {
        assert!(at_phi(&open, e.t).abs() < 1e-7);
    }
}

fn at_phi(run: &LoopResponse, t: f64) -> f64 {
    run.sample_at(t).unwrap().phi
}

#[test]
fn no_control_is_named_none() {
    use surge::control::Controller;
    assert_eq!(AnyController::Off.name(), "none");
    // And it is the zero-gain PD, to the bit.
    let cfg = coupled(Measurement::Outflow);
    let a = simulate_loop(&cfg, &AnyController::Off).unwrap().last;
    let b = simulate_loop(&cfg, &no_control()).unwrap().last;
    // (Neither carries a reference model: ym is NaN in both, so compared as printed.)
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
}

#[test]
fn the_papers_controllers_keep_the_3_state_compressor_out_of_stall_and_surge() {
    use surge::analysis::EndState;
    use surge::model::MooreGreitzer3;
    for (b, open_state) in [(0.5, EndState::RotatingStall), (2.0, EndState::Surge)] {
        let lp = StallLoop::new(MooreGreitzer3::xiao(b, 0.6).unwrap(), 0.35, 600.0).unwrap();
        let open = run_stall_loop(&lp, &AnyController::Off).unwrap();
        assert_eq!(open.state, open_state, "B = {b}");
        // Without control the valve stays at its minimum and the compressor stalls or surges.
        let mras = run_stall_loop(&lp, &Mras::new(5.0).unwrap()).unwrap();
        assert_eq!(mras.state, EndState::Stable, "B = {b}");
        assert!(
            (mras.final_y - 0.55).abs() < 1e-6 && mras.last[2] < 1e-12,
            "{mras:?}"
        );
        let pd = run_stall_loop(&lp, &Pid::pd(10.0, 0.7).unwrap()).unwrap();
        assert_eq!(pd.state, EndState::Stable);
        // A close-coupled valve instead of recycle control (Gravdahl & Egeland): stable where
        // the equivalent characteristic falls at the operating point.
        let mv = lp.model.with_close_coupled_valve(0.6).unwrap();
        let ccv = run_stall_loop(
            &StallLoop {
                model: mv,
                ..lp.clone()
            },
            &AnyController::Off,
        )
        .unwrap();
        assert_eq!(ccv.state, EndState::Stable, "B = {b}");
        use surge::model::Characteristic;
        assert!(mv.equivalent().slope(ccv.last[0]) < 0.0);
        // With J = 0 the loop is the two-state coupled plant in its Moore–Greitzer form: the
        // stall state stays exactly 0 when it starts there.
        let lp0 = StallLoop {
            j0: 0.0,
            ..lp.clone()
        };
        assert_eq!(
            run_stall_loop(&lp0, &AnyController::Off).unwrap().last[2],
            0.0
        );
    }
}

#[test]
fn the_located_minima_and_margins_agree_with_a_fine_grid_of_the_dense_output() {
    // Second method: the run's dense output read on 200,000 points. The metrics locate each
    // minimum between the samples either side of it, so they are never above the grid's and
    // agree with it to the grid's resolution (before, y, phi and the margins were the lowest
    // of four samples per step: the duct-measured MRAS's margin was 1.5e-5 high).
    let cfg = coupled(Measurement::Duct);
    let run = simulate_loop(&cfg, &Mras::new(5.0).unwrap()).unwrap();
    let m = &run.metrics;
    let (n, t_end) = (200_000, run.last.t);
    let (mut y, mut phi, mut after) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    let (mut peak, mut wmin, mut wmax) = (f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    let mut reached = false;
    for i in 0..=n {
        let t = t_end * i as f64 / n as f64;
        let s = run.sample_at(t).unwrap();
        y = y.min(s.y);
        phi = phi.min(s.phi);
        reached |= s.y >= m.surge_line;
        if reached {
            after = after.min(s.y);
        }
        if t >= m.min_y_time {
            peak = peak.max(s.y);
        }
        if t >= t_end - t_end / 3.0 {
            wmin = wmin.min(s.phi);
            wmax = wmax.max(s.phi);
        }
    }
    // The peak after the lowest y (the overshoot's) and the oscillation's amplitude over the
    // last third, likewise located.
    let overshoot = (peak - m.final_y) / m.final_y * 100.0;
    assert!(
        m.overshoot_percent >= overshoot - 1e-10 && m.overshoot_percent - overshoot < 1e-6,
        "{} against {overshoot}",
        m.overshoot_percent
    );
    let amplitude = 0.5 * (wmax - wmin);
    assert!(
        (m.phi_oscillation_amplitude - amplitude).abs() < 1e-8,
        "{} against {amplitude}",
        m.phi_oscillation_amplitude
    );
    let line = m.surge_line;
    let close = |located: f64, grid: f64| located <= grid + 1e-12 && grid - located < 1e-8;
    assert!(close(m.min_y, y), "{} against {y}", m.min_y);
    assert!(close(m.min_phi, phi), "{} against {phi}", m.min_phi);
    assert!(
        close(m.min_y_after_line.unwrap(), after),
        "{:?} against {after}",
        m.min_y_after_line
    );
    assert!(close(m.min_surge_margin, (phi - line) / line));
    assert!(close(m.min_surge_margin_api.unwrap(), (phi - line) / phi));
    // Each time is where its value is attained.
    let at = run.sample_at(m.min_phi_time).unwrap();
    assert!((at.phi - m.min_phi).abs() < 1e-12, "{}", at.phi - m.min_phi);
}

/// The coupled plant's rest with the valve at co_max = 0.25 and the throttle that passes 0.35:
/// phi − 0.25 − g sqrt(psi_c(phi)) = 0, g = 0.35 / sqrt(psi_c(0.35)), by bisection.
fn open_valve_rest() -> f64 {
    let c = Cubic::default();
    let g = 0.35 / c.psi_c(0.35).sqrt();
    let f = |phi: f64| phi - 0.25 - g * c.psi_c(phi).sqrt();
    let (mut a, mut b) = (0.45, 0.8);
    assert!(f(a) < 0.0 && f(b) > 0.0);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if f(m) < 0.0 { a = m } else { b = m }
    }
    0.5 * (a + b)
}

#[test]
fn a_surge_counter_of_ones_own_opens_the_valve_after_the_detectors_second_surge() {
    let detected = LoopConfig {
        detector: Some(SurgeDetector::default()),
        ..coupled(Measurement::Outflow)
    };
    let free = simulate_loop(&detected, &no_control()).unwrap();
    assert!(free.detections.len() >= 3, "{:?}", free.detections);
    let cfg = LoopConfig {
        // A surge counter's trip: the detector counts at its scans, which are breakpoints, so
        // the monitor looks there.
        monitors: vec![UserMonitor(std::sync::Arc::new(FailSafeWhen::new(
            "surge_count",
            false,
            |p| p.surges >= 2,
        )))],
        ..detected
    };
    let run = simulate_loop(&cfg, &no_control()).unwrap();
    assert_eq!(run.faults.len(), 1, "{:?}", run.faults);
    // The second detection is the free run's (nothing differs before the trip), and the trip
    // is at that scan: the case's monitors act after the breakpoint's scans.
    assert_eq!(run.detections[..2], free.detections[..2]);
    assert_eq!(run.faults[0].t, free.detections[1].t);
    // From there the valve is commanded fully open: the first step after the scan already runs
    // fail-safe.
    let after = run
        .segments
        .iter()
        .find(|s| s.t0() >= run.faults[0].t)
        .unwrap();
    assert!(after.faults.failsafe);
    assert!((run.last.phi - open_valve_rest()).abs() < 1e-6);
}

#[test]
fn a_monitor_that_opens_the_recycle_valve_in_surge_brings_the_compressor_to_its_open_valve_rest_point()
 {
    let cfg = LoopConfig {
        // Fail-safe once the compressor flow falls below 0.3.
        monitors: vec![UserMonitor(std::sync::Arc::new(FailSafeWhen::new(
            "low_phi",
            true,
            |p| p.sample.phi < 0.3,
        )))],
        ..coupled(Measurement::Outflow)
    };
    let free = simulate_loop(&coupled(Measurement::Outflow), &no_control()).unwrap();
    let run = simulate_loop(&cfg, &no_control()).unwrap();
    assert!(free.metrics.surge_detected);
    assert_eq!(run.faults.len(), 1, "{:?}", run.faults);
    let trip = run.faults[0];
    assert_eq!(trip.cause, FaultCause::Monitor("low_phi"));
    assert!(run.sample_at(trip.t).unwrap().phi < 0.3);
    // With the valve at co_max the plenum balance rests where phi = phi_T + co_max on the
    // characteristic: phi − 0.25 − g sqrt(psi_c(phi)) = 0, g the throttle that passes 0.35
    // (g = 0.35 / sqrt(psi_c(0.35))), solved here by bisection.
    let c = Cubic::default();
    let phi_rest = open_valve_rest();
    assert!(
        (run.last.phi - phi_rest).abs() < 1e-6,
        "{} vs {phi_rest}",
        run.last.phi
    );
    assert!((run.last.psi - c.psi_c(phi_rest)).abs() < 1e-6);
    assert_eq!(run.last.co, 0.25);
}
