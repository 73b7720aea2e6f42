//! Fault injection: each fault and the loop's fail-safe outcome.

use surge::control::*;
use surge::sim::*;

fn with_faults(faults: FaultConfig) -> LoopConfig {
    LoopConfig {
        faults,
        ..LoopConfig::paper(0.35)
    }
}

fn sensor(kind: SensorFaultKind, t_start: f64, duration: f64) -> FaultConfig {
    FaultConfig {
        sensor: Some(SensorFault {
            kind,
            t_start,
            duration,
        }),
        ..FaultConfig::default()
    }
}

#[test]
fn non_finite_measurement_opens_the_valve_and_freezes_adaptation() {
    let cfg = with_faults(sensor(SensorFaultKind::NotFinite, 5.0, 1.0));
    let m = Mras::new(5.0).unwrap();
    let run = simulate_loop(&cfg, &m).unwrap();
    assert_eq!(run.faults.len(), 1);
    assert_eq!(run.faults[0].cause, FaultCause::SensorNotFinite);
    assert!((run.faults[0].t - 5.0).abs() < 1e-12);
    let s = run.sample(0.5).unwrap();
    let at5 = s.iter().find(|p| (p.t - 5.0).abs() < 1e-9).unwrap();
    for p in s.iter().filter(|p| p.t > 5.0) {
        assert_eq!(
            (p.k1, p.k2, p.k3),
            (at5.k1, at5.k2, at5.k3),
            "adaptation frozen"
        );
        assert_eq!(p.u, cfg.faults.failsafe_command);
        assert!(p.y.is_finite() && p.co.is_finite());
    }
    // The valve opens fully: the recycle flow ends at its maximum.
    assert_eq!(run.last.co, 0.25);
    assert!(run.metrics.final_y > 0.59);
}

#[test]
fn a_short_dropout_is_bridged_by_holding_the_last_value() {
    let cfg = with_faults(sensor(SensorFaultKind::Missing, 0.3, 0.3));
    let m = Mras::new(5.0).unwrap();
    let run = simulate_loop(&cfg, &m).unwrap();
    assert!(run.faults.is_empty(), "{:?}", run.faults);
    assert!((run.metrics.final_y - 0.55).abs() < 1e-3);
    // While held, the controller sees a constant: the command changes only through its states.
    let clean = simulate_loop(&LoopConfig::paper(0.35), &m).unwrap();
    assert!(
        run.metrics.min_y < clean.metrics.min_y,
        "holding a stale value costs some flow"
    );
}

#[test]
fn a_long_dropout_goes_fail_safe_after_the_hold_time() {
    let cfg = with_faults(sensor(SensorFaultKind::Missing, 0.3, 2.0));
    let pid = Pid::pid(10.0, 24.0, 1.0).unwrap();
    let run = simulate_loop(&cfg, &pid).unwrap();
    assert_eq!(run.faults.len(), 1);
    assert_eq!(run.faults[0].cause, FaultCause::SensorMissing);
    assert!((run.faults[0].t - 0.8).abs() < 1e-12);
    assert_eq!(run.last.co, 0.25);
}

#[test]
fn a_stuck_valve_is_detected_when_command_and_position_disagree() {
    let cfg = with_faults(FaultConfig {
        valve_stuck_at: Some(0.2),
        ..FaultConfig::default()
    });
    let m = Mras::new(5.0).unwrap();
    let run = simulate_loop(&cfg, &m).unwrap();
    let stuck: Vec<_> = run
        .faults
        .iter()
        .filter(|f| f.cause == FaultCause::ValveStuck)
        .collect();
    assert_eq!(stuck.len(), 1);
    // The valve never moved: x stays at its start, y follows d + 0.05 below the surge line.
    let s = run.sample(1.0).unwrap();
    assert!(
        s.iter()
            .filter(|p| p.t >= 0.2)
            .all(|p| (p.x - s[0].x).abs() < 0.02)
    );
    assert!(run.metrics.time_below_surge_line > 20.0);
    assert!(stuck[0].t > 1.2 && stuck[0].t < 3.0, "{}", stuck[0].t);
}

#[test]
fn fail_safe_keeps_the_coupled_compressor_out_of_surge() {
    // The sensor breaks at t = 1 while the upstream flow falls to 0.35: without a fail-safe the
    // loop would be blind; the valve opening fully keeps the compressor out of surge.
    let cfg = LoopConfig {
        plant: SharedPlant::from(CoupledPlant::default()),
        t_end: 60.0,
        faults: sensor(SensorFaultKind::NotFinite, 1.0, 100.0),
        ..LoopConfig::paper(0.35)
    };
    let run = simulate_loop(&cfg, &Mras::new(5.0).unwrap()).unwrap();
    assert_eq!(run.faults[0].cause, FaultCause::SensorNotFinite);
    assert!(!run.metrics.surge_detected, "{:?}", run.metrics);
    assert!(run.metrics.min_phi > 0.45);
}

#[test]
fn faults_also_work_with_rk4() {
    let cfg = LoopConfig {
        solver: Solver::Rk4 { h: 1e-3 },
        ..with_faults(sensor(SensorFaultKind::NotFinite, 5.0, 1.0))
    };
    let run = simulate_loop(&cfg, &Mras::new(5.0).unwrap()).unwrap();
    assert_eq!(run.faults.len(), 1);
    assert!((run.faults[0].t - 5.0).abs() < 1e-9);
    assert!((run.last.co - 0.25).abs() < 1e-9);
}

#[test]
fn bad_fault_settings_are_named() {
    let cfg = with_faults(FaultConfig {
        hold_time: -1.0,
        ..FaultConfig::default()
    });
    assert!(
        simulate_loop(&cfg, &Mras::new(1.0).unwrap())
            .unwrap_err()
            .to_string()
            .contains("faults.hold_time")
    );
    let cfg = with_faults(sensor(SensorFaultKind::Missing, 1.0, f64::NAN));
    assert!(
        simulate_loop(&cfg, &Mras::new(1.0).unwrap())
            .unwrap_err()
            .to_string()
            .contains("faults.sensor.duration")
    );
}

/// A controller whose "adaptation" grows without bound, k' = k, and that calls it diverged
/// beyond 1e6; with `nan`, a state that turns NaN after t = 1.
#[derive(Clone)]
struct Runaway {
    nan: bool,
}
impl Controller for Runaway {
    fn name(&self) -> &'static str {
        "runaway"
    }
    fn states(&self) -> usize {
        1
    }
    fn initial_state(&self, _: &LoopStart, c: &mut [f64]) {
        c[0] = 1.0;
    }
    fn law(&self, _: &Signals, _: &[f64]) -> AffineLaw {
        AffineLaw {
            offset: 0.0,
            slope: 0.0,
        }
    }
    fn derivatives(&self, s: &Signals, _: f64, _: f64, c: &[f64], dc: &mut [f64]) {
        dc[0] = if self.nan && s.t > 1.0 {
            f64::NAN
        } else {
            c[0]
        };
    }
    fn state_names(&self) -> Vec<String> {
        vec!["k".into()]
    }
    fn diverged(&self, c: &[f64]) -> Option<usize> {
        (!self.nan && c[0].abs() > 1e6).then_some(0)
    }
}

#[test]
fn diverging_gains_are_a_typed_error() {
    // Any controller behind the trait is watched: where it calls a state diverged (here beyond
    // 1e6, at t = ln 1e6) the run stops with the time and the state's signal name.
    let cfg = LoopConfig {
        t_end: 30.0,
        ..LoopConfig::paper(0.35)
    };
    let runaway = Runaway { nan: false };
    let err = simulate_loop(&cfg, &runaway).unwrap_err();
    match err {
        surge::SurgeError::ControllerDiverged { t, signal, value } => {
            assert_eq!(signal, "controller.k");
            assert!(
                value.abs() > 1e6 && (t - 1e6f64.ln()).abs() < 0.5,
                "t = {t}, k1 = {value}"
            );
        }
        other => panic!("{other:?}"),
    }
    let rk = LoopConfig {
        solver: Solver::Rk4 { h: 1e-3 },
        ..cfg
    };
    assert!(matches!(
        simulate_loop(&rk, &runaway),
        Err(surge::SurgeError::ControllerDiverged { .. })
    ));
    // A state that is not finite stops any run (RK4 takes the NaN step; the run stops at the
    // first step after t = 1).
    match simulate_loop(&rk, &Runaway { nan: true }).unwrap_err() {
        surge::SurgeError::NonFiniteState { t } => assert!(t > 1.0 && t < 1.0 + 2e-3, "t = {t}"),
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_limit_cycle_search_that_runs_out_of_time_says_so() {
    use surge::analysis::{LimitCycleOptions, find_limit_cycle, throttle_for};
    use surge::model::{Cubic, Greitzer};
    let eq = throttle_for(&Cubic::default(), 0.434).unwrap();
    let m = Greitzer::new(Cubic::default(), 0.8, eq.g).unwrap();
    let err = find_limit_cycle(
        &m,
        [0.44, eq.psi],
        &LimitCycleOptions {
            t_max: 50.0,
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(
        matches!(err, surge::SurgeError::LimitCycleNotConverged { crossings, .. } if crossings > 2),
        "{err:?}"
    );
}

/// A trip of one's own, for the tests: fail-safe (valve fully open) the first time `when` holds,
/// recorded as `why`, looking at every step's end (`at_steps`) or at the breakpoints only. It
/// fires once (`fired`), so a run that reused another's monitor instead of a fresh one would not
/// trip again.
#[derive(Debug, Clone)]
pub(crate) struct FailSafeWhen {
    pub when: fn(&MonitorPoint) -> bool,
    pub why: &'static str,
    pub at_steps: bool,
    pub fired: bool,
}

impl FailSafeWhen {
    pub fn new(why: &'static str, at_steps: bool, when: fn(&MonitorPoint) -> bool) -> Self {
        FailSafeWhen {
            when,
            why,
            at_steps,
            fired: false,
        }
    }

    fn look(&mut self, at: &MonitorPoint, st: &mut FaultState, rec: &mut Vec<FaultRecord>) {
        if !self.fired && (self.when)(at) && !st.failsafe {
            self.fired = true;
            st.failsafe = true;
            rec.push(FaultRecord {
                t: at.sample.t,
                cause: FaultCause::Monitor(self.why),
            });
        }
    }
}

impl FaultMonitor for FailSafeWhen {
    fn fresh(&self) -> Box<dyn FaultMonitor> {
        Box::new(self.clone())
    }
    fn watches_steps(&self) -> bool {
        self.at_steps
    }
    fn after_step(
        &mut self,
        at: &MonitorPoint,
        st: &mut FaultState,
        rec: &mut Vec<FaultRecord>,
    ) -> surge::Result<()> {
        if self.at_steps {
            self.look(at, st, rec);
        }
        Ok(())
    }
    fn at_breakpoint(
        &mut self,
        at: &MonitorPoint,
        st: &mut FaultState,
        rec: &mut Vec<FaultRecord>,
    ) -> surge::Result<()> {
        if !self.at_steps {
            self.look(at, st, rec);
        }
        Ok(())
    }
}

/// Fail-safe at the first step's end whose reading is below 0.5.
fn low_flow_trip() -> FailSafeWhen {
    FailSafeWhen::new("low_flow", true, |p| p.reading < 0.5)
}

#[test]
fn a_monitor_of_ones_own_trips_at_the_first_step_past_its_limit_and_the_valve_opens_as_its_lag_says()
 {
    // No controller: the valve rests at its minimum while the upstream flow lags to 0.35, so
    // y = d + 0.05 crosses 0.5 at t = ln 2.
    let plain = LoopBuilder::new(PaperPlant).build().unwrap();
    let free = plain.simulate().unwrap();
    let tripped = LoopBuilder::new(PaperPlant)
        .monitor(low_flow_trip())
        .build()
        .unwrap()
        .simulate()
        .unwrap();
    assert_eq!(tripped.faults.len(), 1, "{:?}", tripped.faults);
    let trip = tripped.faults[0];
    assert_eq!(trip.cause, FaultCause::Monitor("low_flow"));
    // The first step end of the free run below the limit is where it tripped; every step up to
    // it is the free run's, bit for bit.
    let first = free
        .segments
        .iter()
        .position(|s| free.sample_at(s.t1()).unwrap().y < 0.5)
        .unwrap();
    assert_eq!(trip.t, free.segments[first].t1());
    assert!(trip.t > 2f64.ln() && free.segments[first].t0() < 2f64.ln());
    for (a, b) in free.segments[..=first]
        .iter()
        .zip(&tripped.segments[..=first])
    {
        assert_eq!((a.t1(), a.faults), (b.t1(), b.faults));
        // (Debug prints each number exactly; the uncontrolled loop's ym is NaN.)
        assert_eq!(
            format!("{:?}", free.sample_at(a.t1()).unwrap()),
            format!("{:?}", tripped.sample_at(b.t1()).unwrap())
        );
    }
    // From the trip on the valve is commanded fully open: x' = (1 − x)/tau_v reaches co_max at
    // t_trip + tau_v ln((1 − x_trip)/(1 − co_max)).
    let v = Valve::default();
    let x0 = tripped.sample_at(trip.t).unwrap().x;
    let t_open = trip.t + v.tau * ((1.0 - x0) / (1.0 - v.co_max)).ln();
    let high = tripped
        .switches
        .iter()
        .find(|s| s.to == ValveMode::High)
        .unwrap();
    assert!((high.t - t_open).abs() < 1e-7, "{} vs {t_open}", high.t);
    assert_eq!(tripped.last.co, v.co_max);
    assert!(free.faults.is_empty() && free.last.co == v.co_min);
}

#[test]
fn each_run_starts_from_a_fresh_monitor_and_a_final_only_run_sees_every_step() {
    let lp = LoopBuilder::new(PaperPlant)
        .controller(Pid::paper_pd())
        .solver(Solver::Rk4 { h: 0.01 })
        .with(|c| {
            c.disturbance = Disturbance::Lag {
                target: 0.2,
                tau: 1.0,
            }
        })
        .monitor(FailSafeWhen::new("low_flow", true, |p| p.reading < 0.52))
        .build()
        .unwrap();
    let a = lp.simulate().unwrap();
    let b = lp.simulate().unwrap();
    assert_eq!(a.faults.len(), 1);
    assert_eq!(a.faults, b.faults, "the second run's monitor starts afresh");
    // (Debug prints each number exactly; a PD has no adapted gains, so its final k is NaN.)
    assert_eq!(format!("{:?}", a.metrics), format!("{:?}", b.metrics));
    // The final-only run (RK4 jumps between breakpoints otherwise) trips at the same step.
    let end = lp.simulate_final().unwrap();
    assert_eq!(format!("{:?}", end.sample), format!("{:?}", a.last));
}

/// The stuck valve of the loop's own faults, written as a monitor: from its breakpoint on the
/// valve is frozen.
#[derive(Debug, Clone)]
struct StickAt(f64);

impl FaultMonitor for StickAt {
    fn fresh(&self) -> Box<dyn FaultMonitor> {
        Box::new(self.clone())
    }
    fn breakpoints(&self) -> Vec<f64> {
        vec![self.0]
    }
    fn at_breakpoint(
        &mut self,
        at: &MonitorPoint,
        st: &mut FaultState,
        _: &mut Vec<FaultRecord>,
    ) -> surge::Result<()> {
        st.stuck = at.sample.t >= self.0;
        Ok(())
    }
}

#[test]
fn a_stuck_valve_written_as_a_monitor_is_the_built_in_stuck_valve_bit_for_bit() {
    let m = Mras::new(5.0).unwrap();
    let built_in = simulate_loop(
        &with_faults(FaultConfig {
            valve_stuck_at: Some(3.0),
            ..FaultConfig::default()
        }),
        &m,
    )
    .unwrap();
    let own = LoopBuilder::new(PaperPlant)
        .with(|c| *c = LoopConfig::paper(0.35))
        .monitor(StickAt(3.0))
        .controller(m)
        .build()
        .unwrap()
        .simulate()
        .unwrap();
    assert_eq!(own.metrics, built_in.metrics);
    assert_eq!(own.last, built_in.last);
    assert_eq!(own.segments.len(), built_in.segments.len());
    // The built-in monitor also declares the fault; the user's only acts.
    assert!(own.faults.is_empty());
    assert_eq!(built_in.faults[0].cause, FaultCause::ValveStuck);
}

#[test]
fn a_monitor_breakpoint_that_is_not_a_time_is_refused_naming_it() {
    let err = LoopBuilder::new(PaperPlant)
        .monitor(StickAt(f64::NAN))
        .build()
        .unwrap_err();
    assert!(err.to_string().contains("monitors[0].breakpoints"), "{err}");
}

/// Toggles the valve's freeze at every step's end: a restart at every step, the last included.
#[derive(Debug, Clone)]
struct Toggle;

impl FaultMonitor for Toggle {
    fn fresh(&self) -> Box<dyn FaultMonitor> {
        Box::new(Toggle)
    }
    fn watches_steps(&self) -> bool {
        true
    }
    fn after_step(
        &mut self,
        _: &MonitorPoint,
        st: &mut FaultState,
        _: &mut Vec<FaultRecord>,
    ) -> surge::Result<()> {
        st.stuck = !st.stuck;
        Ok(())
    }
}

#[test]
fn a_monitor_acting_at_every_step_end_restarts_every_solver_up_to_the_end() {
    let tol = surge::ode::Dopri5Options::tolerances(1e-8, 1e-10);
    for solver in [
        Solver::Dopri5(tol),
        Solver::Rodas4(tol),
        Solver::Auto(tol),
        Solver::Rk4 { h: 0.01 },
    ] {
        let lp = LoopBuilder::new(PaperPlant)
            .solver(solver)
            .t_end(5.0)
            .monitor(Toggle)
            .controller(Pid::paper_pd())
            .build()
            .unwrap();
        let run = lp.simulate().unwrap();
        assert_eq!(run.last.t, 5.0, "{solver:?}");
        // Every other step ran with the valve frozen (a step cut at a valve switch is not
        // looked at: the one after it is).
        let frozen = run.segments.iter().filter(|s| s.faults.stuck).count();
        let n = run.segments.len();
        assert!(
            4 * frozen > n && 4 * frozen < 3 * n,
            "{solver:?}: {frozen} of {n}"
        );
        assert_eq!(lp.simulate_final().unwrap().sample.t, 5.0);
    }
}

/// Ends the run with an error once the flow falls below a limit.
#[derive(Debug, Clone)]
struct AbortBelow(f64);

impl FaultMonitor for AbortBelow {
    fn fresh(&self) -> Box<dyn FaultMonitor> {
        Box::new(self.clone())
    }
    fn watches_steps(&self) -> bool {
        true
    }
    fn after_step(
        &mut self,
        at: &MonitorPoint,
        _: &mut FaultState,
        _: &mut Vec<FaultRecord>,
    ) -> surge::Result<()> {
        if at.sample.y < self.0 {
            return Err(surge::SurgeError::invalid(
                "monitor.abort_below",
                at.sample.t,
                "the flow fell below the limit",
            ));
        }
        Ok(())
    }
}

#[test]
fn a_monitors_error_stops_the_run_and_is_returned() {
    let lp = LoopBuilder::new(PaperPlant)
        .monitor(AbortBelow(0.5))
        .build()
        .unwrap();
    let err = lp.simulate().unwrap_err().to_string();
    assert!(
        err.contains("monitor.abort_below") && err.contains("fell below"),
        "{err}"
    );
    assert!(lp.simulate_final().is_err());
    // Above its limit it never fires.
    let fine = LoopBuilder::new(PaperPlant)
        .monitor(AbortBelow(0.1))
        .build()
        .unwrap();
    assert!(fine.simulate().is_ok());
}
