//! The plant a case runs: any [`Plant`], shared between the runs of a sweep, and what the loop
//! asks of it (its breakpoints, its shaft and network, what its sensor reads). The crate's own
//! plants are recognised and run without a virtual call.

use super::config::CoupledPlant;
use super::plant::Plant;
use super::plants::PaperPlant;
use crate::model::Shaft;
use std::sync::Arc;

/// The plant of a case: the paper's loop ([`PaperPlant`], the default), the coupled compressor
/// ([`CoupledPlant`]) or a plant of your own ([`Plant`]), shared (cloning it is cheap).
///
/// ```
/// use surge::sim::{CoupledPlant, SharedPlant};
/// let p = SharedPlant::from(CoupledPlant::default());
/// assert_eq!(p.coupled().unwrap().b, 0.8);
/// assert!(SharedPlant::paper().is_paper() && !p.is_paper());
/// ```
#[derive(Clone)]
pub struct SharedPlant(Arc<dyn Plant>, Tag);

/// Which of the crate's loop plants it is, found once when it is shared.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Tag {
    Paper,
    Coupled,
    Other,
}

impl Tag {
    fn of(p: &dyn Plant) -> Tag {
        let any = p.as_any();
        if any.is::<PaperPlant>() {
            Tag::Paper
        } else if any.is::<CoupledPlant>() {
            Tag::Coupled
        } else {
            Tag::Other
        }
    }
}

/// The plant a loop runs, recognised once per run: the crate's two loop plants by type (their
/// equations inlined into the loop), any other through its trait object.
#[derive(Clone, Copy)]
pub(crate) enum PlantKind<'a> {
    Paper,
    Coupled(&'a CoupledPlant),
    Other(&'a dyn Plant),
}

impl SharedPlant {
    /// A plant in a case.
    ///
    /// ```
    /// use surge::sim::{Measurement, MooreGreitzer3Plant, SharedPlant};
    /// let mg3 = surge::model::MooreGreitzer3::xiao(0.5, 0.6).unwrap();
    /// let p = SharedPlant::new(MooreGreitzer3Plant::new(mg3, Measurement::Outflow, 0.01));
    /// assert_eq!(p.get().states(), 3); // phi, psi and the stall amplitude J
    /// ```
    pub fn new(plant: impl Plant + 'static) -> SharedPlant {
        SharedPlant::from_arc(Arc::new(plant))
    }

    /// A plant already shared.
    pub fn from_arc(plant: Arc<dyn Plant>) -> SharedPlant {
        let tag = Tag::of(plant.as_ref());
        SharedPlant(plant, tag)
    }

    /// The paper's loop (`y = d + co`, no states of its own).
    pub fn paper() -> SharedPlant {
        SharedPlant::new(PaperPlant)
    }

    /// The plant.
    pub fn get(&self) -> &dyn Plant {
        self.0.as_ref()
    }

    /// The plant as a `T`, where it is one.
    ///
    /// ```
    /// use surge::sim::{CoupledPlant, PaperPlant, SharedPlant};
    /// assert!(SharedPlant::paper().downcast_ref::<PaperPlant>().is_some());
    /// assert!(SharedPlant::paper().downcast_ref::<CoupledPlant>().is_none());
    /// ```
    pub fn downcast_ref<T: Plant + 'static>(&self) -> Option<&T> {
        self.0.as_any().downcast_ref::<T>()
    }

    /// Whether both are the same plant: the same paper's loop, equal coupled plants, or the same
    /// shared plant of your own.
    pub fn same(&self, o: &SharedPlant) -> bool {
        match (self.kind(), o.kind()) {
            (PlantKind::Paper, PlantKind::Paper) => true,
            (PlantKind::Coupled(a), PlantKind::Coupled(b)) => a == b,
            _ => Arc::ptr_eq(&self.0, &o.0),
        }
    }

    #[inline]
    pub(crate) fn kind(&self) -> PlantKind<'_> {
        match self.1 {
            Tag::Paper => PlantKind::Paper,
            Tag::Coupled => match self.0.as_any().downcast_ref::<CoupledPlant>() {
                Some(c) => PlantKind::Coupled(c),
                None => PlantKind::Other(self.0.as_ref()),
            },
            Tag::Other => PlantKind::Other(self.0.as_ref()),
        }
    }

    /// Whether it is the paper's loop (`y = d + co`, no states of its own).
    ///
    /// ```
    /// assert!(surge::sim::SharedPlant::paper().is_paper());
    /// ```
    pub fn is_paper(&self) -> bool {
        self.1 == Tag::Paper
    }

    /// The compressor, where it is the crate's coupled plant.
    ///
    /// ```
    /// use surge::sim::{CoupledPlant, SharedPlant};
    /// assert_eq!(SharedPlant::from(CoupledPlant::default()).coupled().unwrap().b, 0.8);
    /// assert!(SharedPlant::paper().coupled().is_none());
    /// ```
    pub fn coupled(&self) -> Option<&CoupledPlant> {
        match self.1 {
            Tag::Coupled => self.downcast_ref::<CoupledPlant>(),
            _ => None,
        }
    }

    /// The compressor, to change (a study's bisection sets its trip or its volumes); a plant
    /// shared with another case is copied first.
    ///
    /// ```
    /// use surge::sim::{CoupledPlant, SharedPlant};
    /// let mut p = SharedPlant::from(CoupledPlant::default());
    /// let before = p.clone();
    /// p.coupled_mut().unwrap().b = 1.2;
    /// assert_eq!((p.coupled().unwrap().b, before.coupled().unwrap().b), (1.2, 0.8));
    /// ```
    pub fn coupled_mut(&mut self) -> Option<&mut CoupledPlant> {
        let copy = self.coupled()?.clone();
        if Arc::get_mut(&mut self.0).is_none() {
            self.0 = Arc::new(copy);
        }
        Arc::get_mut(&mut self.0)?
            .as_any_mut()
            .downcast_mut::<CoupledPlant>()
    }

    /// A plant other than the crate's two loop plants (the paper's and the coupled compressor),
    /// where it is one: a plant of your own, the 3-state model.
    ///
    /// ```
    /// use surge::sim::{Measurement, MooreGreitzer3Plant, SharedPlant};
    /// let mg3 = surge::model::MooreGreitzer3::xiao(0.5, 0.6).unwrap();
    /// let p = SharedPlant::new(MooreGreitzer3Plant::new(mg3, Measurement::Outflow, 0.01));
    /// assert_eq!(p.user().unwrap().state_name(2), "J");
    /// assert!(SharedPlant::paper().user().is_none());
    /// ```
    pub fn user(&self) -> Option<&dyn Plant> {
        match self.kind() {
            PlantKind::Other(p) => Some(p),
            _ => None,
        }
    }

    /// The compressor's shaft, where its speed is a state.
    ///
    /// ```
    /// use surge::sim::{CoupledPlant, SharedPlant};
    /// assert!(SharedPlant::from(CoupledPlant::default()).shaft().is_none());
    /// ```
    pub fn shaft(&self) -> Option<&Shaft> {
        self.coupled().and_then(|p| p.shaft.as_ref())
    }

    /// The compressor's piping network, where it has one.
    ///
    /// ```
    /// assert!(surge::sim::SharedPlant::paper().network().is_none());
    /// ```
    pub fn network(&self) -> Option<&crate::network::Network> {
        self.coupled().and_then(|p| p.network.as_ref())
    }

    /// The times at which the plant changes course ([`Plant::breakpoints`]): the coupled
    /// compressor's speed profile's kinks, its trip and the trip's opening of the recycle valve,
    /// its network's delayed links.
    ///
    /// ```
    /// use surge::control::Profile;
    /// use surge::sim::{CoupledPlant, SharedPlant};
    /// let p = SharedPlant::from(CoupledPlant {
    ///     speed: Some(Profile::Ramp { to: 0.8, t_start: 5.0, duration: 5.0 }),
    ///     ..CoupledPlant::default()
    /// });
    /// assert_eq!(p.breakpoints(), [5.0, 10.0]);
    /// assert!(SharedPlant::paper().breakpoints().is_empty());
    /// ```
    pub fn breakpoints(&self) -> Vec<f64> {
        self.0.breakpoints()
    }

    /// Whether its sensor reads a state (the duct flow, a plant that does not pass its recycle
    /// flow to the measurement): then there is no algebraic loop between the command and the
    /// measurement's rate.
    ///
    /// ```
    /// use surge::sim::{CoupledPlant, Measurement, SharedPlant};
    /// let duct = SharedPlant::from(CoupledPlant { measure: Measurement::Duct, ..CoupledPlant::default() });
    /// assert!(duct.measures_state() && !SharedPlant::paper().measures_state());
    /// ```
    pub fn measures_state(&self) -> bool {
        !self.0.measures_recycle()
    }

    /// Whether it carries states beyond `phi, psi` and the shaft's (a network's, or a plant's
    /// further states): the loop runs at the width with their slots.
    pub(crate) fn has_plant_slots(&self) -> bool {
        match self.kind() {
            PlantKind::Coupled(p) => p.network.is_some(),
            PlantKind::Other(u) => u.states() > 2,
            PlantKind::Paper => false,
        }
    }

    /// The largest upstream flow it passes at the start: the top of its flow range (0.8 for the
    /// paper's cubic).
    ///
    /// ```
    /// assert_eq!(surge::sim::SharedPlant::paper().flow_top(), 0.8);
    /// ```
    pub fn flow_top(&self) -> f64 {
        self.0.flow_range().1
    }

    /// Whether its speed stays at its start value through a run ([`Plant::constant_speed`]).
    ///
    /// ```
    /// use surge::sim::{CoupledPlant, SharedPlant};
    /// assert!(SharedPlant::paper().constant_speed() && SharedPlant::from(CoupledPlant::default()).constant_speed());
    /// ```
    pub fn constant_speed(&self) -> bool {
        self.0.constant_speed()
    }
}

impl Default for SharedPlant {
    fn default() -> Self {
        SharedPlant::paper()
    }
}

impl<P: Plant + 'static> From<P> for SharedPlant {
    fn from(p: P) -> SharedPlant {
        SharedPlant::new(p)
    }
}

impl PartialEq for SharedPlant {
    fn eq(&self, o: &Self) -> bool {
        self.same(o)
    }
}

impl std::fmt::Debug for SharedPlant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.0.fmt(f)
    }
}

impl serde::Serialize for SharedPlant {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self.kind() {
            PlantKind::Paper => s.serialize_str("paper"),
            PlantKind::Coupled(p) => p.serialize(s),
            PlantKind::Other(u) => s.serialize_str(&format!("{u:?}")),
        }
    }
}
