//! The process the controller acts on: the paper's loop, the compressor (Greitzer's plant, with
//! its industrial layer: shaft, back pressure, network) or a plant of your own, and what the loop
//! asks of each (its breakpoints, its shaft and network, what its sensor reads).

use super::config::{CoupledPlant, Measurement};
use super::user_plant::{LoopPlant, UserPlant};
use crate::model::{Characteristic, Cubic, Shaft};
use std::sync::Arc;

/// The process the controller acts on.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
// One per run and read by reference in the right-hand side: its size costs nothing, a box would
// cost an indirection on the hot path.
#[allow(clippy::large_enum_variant)]
pub enum Plant {
    /// The paper's loop: `y = d + co` (the compressor left out, §IV).
    Paper,
    /// The Greitzer compressor with the recycle flow in the plenum balance.
    Coupled(CoupledPlant),
    /// A plant of your own ([`LoopPlant`](super::LoopPlant)); the sensor reads its first state.
    Custom(UserPlant),
}

impl From<CoupledPlant> for Plant {
    fn from(p: CoupledPlant) -> Plant {
        Plant::Coupled(p)
    }
}

impl Plant {
    /// A plant of your own in the loop.
    ///
    /// ```
    /// use surge::sim::{MooreGreitzer3Plant, Measurement, Plant};
    /// let mg3 = surge::model::MooreGreitzer3::xiao(0.5, 0.6).unwrap();
    /// let p = Plant::custom(MooreGreitzer3Plant::new(mg3, Measurement::Outflow, 0.01));
    /// assert!(matches!(p, Plant::Custom(_)));
    /// ```
    pub fn custom(plant: impl LoopPlant + 'static) -> Plant {
        Plant::Custom(UserPlant(Arc::new(plant)))
    }

    /// Whether it is the paper's loop (`y = d + co`, no states of its own).
    ///
    /// ```
    /// assert!(surge::sim::Plant::Paper.is_paper());
    /// ```
    pub fn is_paper(&self) -> bool {
        matches!(self, Plant::Paper)
    }

    /// The compressor, where it is the crate's coupled plant.
    ///
    /// ```
    /// use surge::sim::{CoupledPlant, Plant};
    /// assert_eq!(Plant::from(CoupledPlant::default()).coupled().unwrap().b, 0.8);
    /// assert!(Plant::Paper.coupled().is_none());
    /// ```
    pub fn coupled(&self) -> Option<&CoupledPlant> {
        match self {
            Plant::Coupled(p) => Some(p),
            _ => None,
        }
    }

    /// The compressor, to change (a study's bisection sets its trip or its volumes).
    ///
    /// ```
    /// use surge::sim::{CoupledPlant, Plant};
    /// let mut p = Plant::from(CoupledPlant::default());
    /// p.coupled_mut().unwrap().b = 1.2;
    /// assert_eq!(p.coupled().unwrap().b, 1.2);
    /// ```
    pub fn coupled_mut(&mut self) -> Option<&mut CoupledPlant> {
        match self {
            Plant::Coupled(p) => Some(p),
            _ => None,
        }
    }

    /// A plant of your own, where it is one.
    ///
    /// ```
    /// use surge::sim::{Measurement, MooreGreitzer3Plant, Plant};
    /// let mg3 = surge::model::MooreGreitzer3::xiao(0.5, 0.6).unwrap();
    /// let p = Plant::custom(MooreGreitzer3Plant::new(mg3, Measurement::Outflow, 0.01));
    /// assert_eq!(p.user().unwrap().extra_states(), 1); // the stall amplitude J
    /// assert!(Plant::Paper.user().is_none());
    /// ```
    pub fn user(&self) -> Option<&dyn LoopPlant> {
        match self {
            Plant::Custom(u) => Some(u.0.as_ref()),
            _ => None,
        }
    }

    /// The compressor's shaft, where its speed is a state.
    ///
    /// ```
    /// use surge::sim::{CoupledPlant, Plant};
    /// assert!(Plant::from(CoupledPlant::default()).shaft().is_none());
    /// ```
    pub fn shaft(&self) -> Option<&Shaft> {
        self.coupled().and_then(|p| p.shaft.as_ref())
    }

    /// The compressor's piping network, where it has one.
    ///
    /// ```
    /// assert!(surge::sim::Plant::Paper.network().is_none());
    /// ```
    pub fn network(&self) -> Option<&crate::network::Network> {
        self.coupled().and_then(|p| p.network.as_ref())
    }

    /// The times at which the plant changes course: its speed profile's kinks, the trip and the
    /// trip's opening of the recycle valve, the network's delayed links; a plant of your own's
    /// [`LoopPlant::breakpoints`].
    ///
    /// ```
    /// use surge::control::Profile;
    /// use surge::sim::{CoupledPlant, Plant};
    /// let p = Plant::from(CoupledPlant {
    ///     speed: Some(Profile::Ramp { to: 0.8, t_start: 5.0, duration: 5.0 }),
    ///     ..CoupledPlant::default()
    /// });
    /// assert_eq!(p.breakpoints(), [5.0, 10.0]);
    /// assert!(Plant::Paper.breakpoints().is_empty());
    /// ```
    pub fn breakpoints(&self) -> Vec<f64> {
        if let Some(u) = self.user() {
            return u.breakpoints();
        }
        let Some(p) = self.coupled() else {
            return vec![];
        };
        let speed = p
            .speed
            .as_ref()
            .map(|s| s.breakpoints())
            .unwrap_or_default();
        let trip = p
            .shaft
            .as_ref()
            .map(|s| [s.drive.trip_time, s.drive.recycle_open_time()])
            .into_iter()
            .flatten()
            .flatten();
        let network = p.network.as_ref().map_or(vec![], |n| {
            n.breakpoints(p.shaft.as_ref().and_then(|s| s.drive.trip_time))
        });
        speed.into_iter().chain(trip).chain(network).collect()
    }

    /// Whether its sensor reads a state (the duct flow, a plant of your own that does not pass
    /// its recycle flow to the measurement): then there is no algebraic loop between the command
    /// and the measurement's rate.
    ///
    /// ```
    /// use surge::sim::{CoupledPlant, Measurement, Plant};
    /// let duct = Plant::from(CoupledPlant { measure: Measurement::Duct, ..CoupledPlant::default() });
    /// assert!(duct.measures_state() && !Plant::Paper.measures_state());
    /// ```
    pub fn measures_state(&self) -> bool {
        match self {
            Plant::Coupled(p) => p.measure == Measurement::Duct,
            Plant::Custom(u) => !u.0.measures_recycle(),
            Plant::Paper => false,
        }
    }

    /// Whether it carries states of its own beyond `phi, psi` (a network's, or a user plant's
    /// extra states): the loop runs at the width with their slots.
    pub(crate) fn has_plant_slots(&self) -> bool {
        match self {
            Plant::Coupled(p) => p.network.is_some(),
            Plant::Custom(u) => u.0.extra_states() > 0,
            Plant::Paper => false,
        }
    }

    /// The largest upstream flow it passes at the start: the top of its characteristic's flow
    /// range (0.8 for the paper's cubic).
    ///
    /// ```
    /// assert_eq!(surge::sim::Plant::Paper.flow_top(), 0.8);
    /// ```
    pub fn flow_top(&self) -> f64 {
        match self {
            Plant::Paper => Cubic::default().flow_range().1,
            Plant::Custom(u) => u.0.flow_range().1,
            Plant::Coupled(p) => match &p.characteristic {
                crate::map::SpeedFamily::Cubic(c) => {
                    crate::model::scaled_cubic(c, p.speed0).flow_range().1
                }
                crate::map::SpeedFamily::Map(m) => m.at_speed(p.speed0).flow_range().1,
                crate::map::SpeedFamily::Custom(c) => c.flow_range(p.speed0).1,
            },
        }
    }

    /// Whether its speed stays at its start value through a run (no shaft, no speed profile;
    /// a plant of your own may change its speed, so not).
    ///
    /// ```
    /// use surge::sim::{CoupledPlant, Plant};
    /// assert!(Plant::Paper.constant_speed() && Plant::from(CoupledPlant::default()).constant_speed());
    /// ```
    pub fn constant_speed(&self) -> bool {
        match self {
            Plant::Paper => true,
            Plant::Coupled(p) => p.shaft.is_none() && p.speed.is_none(),
            Plant::Custom(_) => false,
        }
    }
}
