//! How a run's numbers are shown: in the machine's units (s, kg/s, pressure ratio, rpm) where
//! the case has a machine, else in model units labelled as such. A time in model units is never
//! labelled "s".

use crate::output::num;
use surge::machine::Machine;

/// The units of one case's results.
#[derive(Clone, Copy)]
pub struct Shown<'a> {
    /// The machine, where the case has one.
    pub machine: Option<&'a Machine>,
    /// Its design speed \[rpm\], where known.
    pub rpm: Option<f64>,
}

impl<'a> Shown<'a> {
    /// The units of a scenario's case.
    pub fn of(case: &'a crate::scenario::Case) -> Shown<'a> {
        Shown {
            machine: case.machine.as_ref(),
            rpm: case.design_rpm,
        }
    }

    /// A time: `"20.4 s"` with a machine, `"1288.8 (model time)"` without.
    ///
    /// ```
    /// use surge_cli::units::Shown;
    /// let m = surge::machine::Machine::builder(300.0, 2.0, 0.1, 5.0).sound_speed(340.0).build().unwrap();
    /// let s = Shown { machine: Some(&m), rpm: None };
    /// let xi = m.seconds_to_model_time(2.0);
    /// assert_eq!(s.time(xi), "2.00000 s");
    /// assert_eq!(Shown { machine: None, rpm: None }.time(3.0), "3.00000 (model time)");
    /// ```
    pub fn time(&self, xi: f64) -> String {
        match self.machine {
            Some(m) => format!("{} s", num(m.model_time_to_seconds(xi))),
            None => format!("{} (model time)", num(xi)),
        }
    }

    /// A flow: `"12.3 kg/s (φ 0.43)"` with a machine, `"0.43"` without.
    pub fn flow(&self, phi: f64) -> String {
        match self.machine {
            Some(m) => format!("{} kg/s (φ {})", num(m.phi_to_mass_flow(phi)), num(phi)),
            None => num(phi),
        }
    }

    /// A rotor speed given as a fraction of design: rpm where known, else percent.
    pub fn speed(&self, n: f64) -> String {
        match self.rpm {
            Some(rpm) => format!("{} rpm ({} % of design)", num(rpm * n), num(100.0 * n)),
            None => format!("{} % of design", num(100.0 * n)),
        }
    }

    /// The time axis of a plot.
    pub fn time_axis(&self) -> &'static str {
        if self.machine.is_some() {
            "time (s)"
        } else {
            "time (model units)"
        }
    }

    /// A time on the plot's axis.
    pub fn t(&self, xi: f64) -> f64 {
        self.machine.map_or(xi, |m| m.model_time_to_seconds(xi))
    }

    /// A flow on the plot's axis.
    pub fn q(&self, phi: f64) -> f64 {
        self.machine.map_or(phi, |m| m.phi_to_mass_flow(phi))
    }

    /// The flow axis of a plot.
    pub fn flow_axis(&self) -> &'static str {
        if self.machine.is_some() {
            "mass flow (kg/s)"
        } else {
            "flow (non-dimensional, –)"
        }
    }
}
