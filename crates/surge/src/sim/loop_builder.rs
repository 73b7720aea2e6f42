//! A closed loop put together from its parts and checked once: plant, valve, transmitter,
//! actuator, profiles, detector, faults, solver and controller.

use super::config::{LoopConfig, Solver, StartPreset};
use super::faults::FaultConfig;
use super::shared_plant::SharedPlant;
use super::surge_detector::SurgeDetector;
use super::trajectory::{LoopFinal, LoopResponse};
use crate::control::{
    Actuator, AnyController, Controller, Disturbance, Reference, Sensor, UserActuator, UserSensor,
    Valve,
};
use crate::error::Result;
use std::sync::Arc;

/// Puts a loop together part by part, from the paper's defaults ([`LoopConfig::default`]): the
/// plant first, then whatever differs, then the controller; [`LoopBuilder::build`] checks the
/// whole once (every field, and that the controller's states fit the loop) and returns a
/// [`ClosedLoop`] to run.
///
/// ```
/// use surge::control::{Disturbance, Mras};
/// use surge::model::MooreGreitzer3;
/// use surge::sim::{LoopBuilder, Measurement, MooreGreitzer3Plant, PaperPlant};
/// let plant = MooreGreitzer3Plant::new(MooreGreitzer3::xiao(0.5, 0.6).unwrap(), Measurement::Outflow, 0.01);
/// let run = LoopBuilder::new(plant)
///     .disturbance(Disturbance::Lag { target: 0.35, tau: 1.0 })
///     .t_end(200.0)
///     .controller(Mras::new(5.0).unwrap())
///     .build()
///     .unwrap()
///     .simulate()
///     .unwrap();
/// assert!((run.last.y - 0.55).abs() < 1e-4);
/// // A bad part is named when the loop is built, not when it runs.
/// let err = LoopBuilder::new(PaperPlant).t_end(-1.0).build().unwrap_err();
/// assert!(err.to_string().contains("t_end"));
/// ```
#[derive(Debug, Clone)]
pub struct LoopBuilder<K = AnyController> {
    config: LoopConfig,
    controller: K,
}

impl LoopBuilder<AnyController> {
    /// A loop around `plant` with the paper's other parts and no control (the valve held at its
    /// minimum) until [`LoopBuilder::controller`] says otherwise.
    ///
    /// ```
    /// let b = surge::sim::LoopBuilder::new(surge::sim::PaperPlant);
    /// assert_eq!(b.config().t_end, 30.0);
    /// ```
    pub fn new(plant: impl Into<SharedPlant>) -> Self {
        LoopBuilder {
            config: LoopConfig {
                plant: plant.into(),
                ..LoopConfig::default()
            },
            controller: AnyController::Off,
        }
    }
}

impl<K: Controller + Clone + 'static> LoopBuilder<K> {
    /// The case so far.
    ///
    /// ```
    /// let b = surge::sim::LoopBuilder::new(surge::sim::PaperPlant).t_end(5.0);
    /// assert_eq!(b.config().t_end, 5.0);
    /// ```
    pub fn config(&self) -> &LoopConfig {
        &self.config
    }

    /// The controller.
    ///
    /// ```
    /// use surge::control::{Controller, Pid};
    /// let b = surge::sim::LoopBuilder::new(surge::sim::PaperPlant).controller(Pid::paper_pd());
    /// assert_eq!(b.build().unwrap().controller().name(), "pd");
    /// ```
    pub fn controller<C: Controller + Clone + 'static>(self, controller: C) -> LoopBuilder<C> {
        LoopBuilder {
            config: self.config,
            controller,
        }
    }

    /// The reference `r`.
    ///
    /// ```
    /// use surge::control::Reference;
    /// let b = surge::sim::LoopBuilder::new(surge::sim::PaperPlant).reference(Reference::Constant(0.6));
    /// assert_eq!(b.config().reference.value(0.0), 0.6);
    /// ```
    pub fn reference(mut self, reference: Reference) -> Self {
        self.config.reference = reference;
        self
    }

    /// The upstream flow `d(t)`.
    ///
    /// ```
    /// use surge::control::Disturbance;
    /// let b = surge::sim::LoopBuilder::new(surge::sim::PaperPlant)
    ///     .disturbance(Disturbance::Lag { target: 0.4, tau: 2.0 });
    /// assert_eq!(b.config().disturbance, Disturbance::Lag { target: 0.4, tau: 2.0 });
    /// ```
    pub fn disturbance(mut self, disturbance: Disturbance) -> Self {
        self.config.disturbance = disturbance;
        self
    }

    /// The recycle valve.
    ///
    /// ```
    /// let v = surge::control::Valve { tau: 0.2, ..Default::default() };
    /// let b = surge::sim::LoopBuilder::new(surge::sim::PaperPlant).valve(v);
    /// assert_eq!(b.config().valve.tau, 0.2);
    /// ```
    pub fn valve(mut self, valve: Valve) -> Self {
        self.config.valve = valve;
        self
    }

    /// A flow transmitter of your own between the plant and the controller.
    ///
    /// ```
    /// use surge::control::Transmitter;
    /// let b = surge::sim::LoopBuilder::new(surge::sim::PaperPlant)
    ///     .sensor(Transmitter::new(1.02, 0.0).unwrap());
    /// assert!(b.config().sensor.is_some());
    /// ```
    pub fn sensor(mut self, sensor: impl Sensor + 'static) -> Self {
        self.config.sensor = Some(UserSensor(Arc::new(sensor)));
        self
    }

    /// A valve actuator of your own (a plant whose sensor reads a state).
    ///
    /// ```
    /// use surge::control::Actuator;
    /// #[derive(Debug)]
    /// struct Lag;
    /// impl Actuator for Lag {
    ///     fn rate(&self, _t: f64, x: f64, u: f64) -> f64 { (u - x) / 0.1 }
    ///     fn flow(&self, x: f64, _psi: f64) -> f64 { x }
    /// }
    /// let b = surge::sim::LoopBuilder::new(surge::sim::PaperPlant).actuator(Lag);
    /// // The paper's plant measures d + co, not a state: refused when built.
    /// assert!(b.build().unwrap_err().to_string().contains("actuator"));
    /// ```
    pub fn actuator(mut self, actuator: impl Actuator + 'static) -> Self {
        self.config.actuator = Some(UserActuator(Arc::new(actuator)));
        self
    }

    /// A surge detector and counter.
    ///
    /// ```
    /// let b = surge::sim::LoopBuilder::new(surge::sim::PaperPlant)
    ///     .detector(surge::sim::SurgeDetector::default());
    /// assert!(b.config().detector.is_some());
    /// ```
    pub fn detector(mut self, detector: SurgeDetector) -> Self {
        self.config.detector = Some(detector);
        self
    }

    /// A fault monitor of your own (a trip, an interlock), after any given before
    /// ([`FaultMonitor`](super::FaultMonitor)).
    ///
    /// ```
    /// use surge::sim::{FaultMonitor, LoopBuilder, PaperPlant};
    /// #[derive(Debug, Clone)]
    /// struct Watch;
    /// impl FaultMonitor for Watch {
    ///     fn fresh(&self) -> Box<dyn FaultMonitor> { Box::new(Watch) }
    /// }
    /// let b = LoopBuilder::new(PaperPlant).monitor(Watch).monitor(Watch);
    /// assert_eq!(b.config().monitors.len(), 2);
    /// ```
    pub fn monitor(mut self, monitor: impl super::FaultMonitor + 'static) -> Self {
        self.config
            .monitors
            .push(super::UserMonitor(Arc::new(monitor)));
        self
    }

    /// Injected faults and the fail-safe settings.
    ///
    /// ```
    /// let f = surge::sim::FaultConfig { valve_stuck_at: Some(3.0), ..Default::default() };
    /// let b = surge::sim::LoopBuilder::new(surge::sim::PaperPlant).faults(f);
    /// assert_eq!(b.config().faults.valve_stuck_at, Some(3.0));
    /// ```
    pub fn faults(mut self, faults: FaultConfig) -> Self {
        self.config.faults = faults;
        self
    }

    /// The integrator.
    ///
    /// ```
    /// use surge::sim::{LoopBuilder, PaperPlant, Solver};
    /// let b = LoopBuilder::new(PaperPlant).solver(Solver::Rk4 { h: 0.01 });
    /// assert_eq!(b.config().solver, Solver::Rk4 { h: 0.01 });
    /// ```
    pub fn solver(mut self, solver: Solver) -> Self {
        self.config.solver = solver;
        self
    }

    /// The end time.
    ///
    /// ```
    /// let b = surge::sim::LoopBuilder::new(surge::sim::PaperPlant).t_end(12.0);
    /// assert_eq!(b.config().t_end, 12.0);
    /// ```
    pub fn t_end(mut self, t_end: f64) -> Self {
        self.config.t_end = t_end;
        self
    }

    /// The controller's scan time (a zero-order hold on `u`; 0: continuous).
    ///
    /// ```
    /// let b = surge::sim::LoopBuilder::new(surge::sim::PaperPlant).sample_time(0.05);
    /// assert_eq!(b.config().sample_time, 0.05);
    /// ```
    pub fn sample_time(mut self, sample_time: f64) -> Self {
        self.config.sample_time = sample_time;
        self
    }

    /// The start preset.
    ///
    /// ```
    /// use surge::sim::{LoopBuilder, PaperPlant, StartPreset};
    /// let b = LoopBuilder::new(PaperPlant).start(StartPreset::Zero);
    /// assert_eq!(b.config().start, StartPreset::Zero);
    /// ```
    pub fn start(mut self, start: StartPreset) -> Self {
        self.config.start = start;
        self
    }

    /// The surge line the metrics measure against.
    ///
    /// ```
    /// let b = surge::sim::LoopBuilder::new(surge::sim::PaperPlant).surge_line(0.45);
    /// assert_eq!(b.config().surge_line, 0.45);
    /// ```
    pub fn surge_line(mut self, surge_line: f64) -> Self {
        self.config.surge_line = surge_line;
        self
    }

    /// Any other field of the case, set on the case itself.
    ///
    /// ```
    /// let b = surge::sim::LoopBuilder::new(surge::sim::PaperPlant).with(|c| c.d0 = Some(0.5));
    /// assert_eq!(b.config().d0, Some(0.5));
    /// ```
    pub fn with(mut self, set: impl FnOnce(&mut LoopConfig)) -> Self {
        set(&mut self.config);
        self
    }

    /// Check the whole loop once: every field ([`LoopConfig::validate`]) and that the
    /// controller's states fit the loop around this plant; errors name the field.
    ///
    /// ```
    /// use surge::control::Mras;
    /// let lp = surge::sim::LoopBuilder::new(surge::sim::PaperPlant)
    ///     .controller(Mras::new(1.0).unwrap())
    ///     .build()
    ///     .unwrap();
    /// assert_eq!(lp.config().t_end, 30.0);
    /// ```
    pub fn build(self) -> Result<ClosedLoop<K>> {
        self.config.validate()?;
        super::layout::loop_width(
            self.controller.states(),
            self.config.plant.shaft().is_some(),
            self.config.plant.has_plant_slots(),
            false,
        )?;
        Ok(ClosedLoop {
            config: self.config,
            controller: self.controller,
        })
    }
}

/// A loop that [`LoopBuilder::build`] checked: its case and its controller, ready to run.
///
/// ```
/// use surge::control::Pid;
/// let lp = surge::sim::LoopBuilder::new(surge::sim::PaperPlant)
///     .controller(Pid::paper_pd())
///     .build()
///     .unwrap();
/// let end = lp.simulate_final().unwrap();
/// assert!((end.sample.y - 0.55).abs() < 0.05);
/// ```
#[derive(Debug, Clone)]
pub struct ClosedLoop<K = AnyController> {
    config: LoopConfig,
    controller: K,
}

impl<K: Controller + Clone + 'static> ClosedLoop<K> {
    /// The case.
    ///
    /// ```
    /// let lp = surge::sim::LoopBuilder::new(surge::sim::PaperPlant).build().unwrap();
    /// assert!(lp.config().plant.is_paper());
    /// ```
    pub fn config(&self) -> &LoopConfig {
        &self.config
    }

    /// The controller.
    ///
    /// ```
    /// use surge::control::Controller;
    /// let lp = surge::sim::LoopBuilder::new(surge::sim::PaperPlant).build().unwrap();
    /// assert_eq!(lp.controller().name(), "none");
    /// ```
    pub fn controller(&self) -> &K {
        &self.controller
    }

    /// Run it, keeping every step ([`simulate_loop`](super::simulate_loop)).
    ///
    /// ```
    /// use surge::control::Mras;
    /// let run = surge::sim::LoopBuilder::new(surge::sim::PaperPlant)
    ///     .controller(Mras::new(1.0).unwrap())
    ///     .build()
    ///     .unwrap()
    ///     .simulate()
    ///     .unwrap();
    /// assert!((run.metrics.final_y - 0.55).abs() < 0.01);
    /// ```
    pub fn simulate(&self) -> Result<LoopResponse> {
        super::simulate_loop(&self.config, &self.controller)
    }

    /// Run it to its end only ([`simulate_loop_final`](super::simulate_loop_final)).
    ///
    /// ```
    /// let lp = surge::sim::LoopBuilder::new(surge::sim::PaperPlant).build().unwrap();
    /// let end = lp.simulate_final().unwrap();
    /// assert_eq!(end.sample.co, surge::control::Valve::default().co_min);
    /// ```
    pub fn simulate_final(&self) -> Result<LoopFinal> {
        super::simulate_loop_final(&self.config, &self.controller)
    }
}
