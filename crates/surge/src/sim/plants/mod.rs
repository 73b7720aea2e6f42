//! The crate's own plants: the coupled compressor's industrial path (`greitzer.rs`), a plant of
//! your own (`user.rs`) and the 3-state Moore–Greitzer model behind [`LoopPlant`](super::LoopPlant)
//! (what a user's plant is, the crate's models are too), each giving the loop its equations
//! (`equations.rs`).

mod equations;
mod greitzer;
mod moore_greitzer3;
mod user;

pub(crate) use equations::{PlantEquations, PlantInputs, PlantPoint, PlantRest, PlantSlots};
pub use greitzer::check_valve_flow;
pub use moore_greitzer3::MooreGreitzer3Plant;
