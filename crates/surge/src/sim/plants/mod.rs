//! The crate's own plants, each a [`Plant`](super::Plant) as a user's is: the paper's loop
//! (`paper.rs`), Greitzer's compressor with its industrial layer (`greitzer.rs`) and the 3-state
//! Moore–Greitzer model (`moore_greitzer3.rs`); and how the loop places a plant's states in its
//! own (`slots.rs`).

mod greitzer;
mod moore_greitzer3;
mod paper;
mod slots;

pub use greitzer::check_valve_flow;
pub use moore_greitzer3::MooreGreitzer3Plant;
pub use paper::PaperPlant;
pub(crate) use slots::{PLANT_STATES, PlantSlots, plant_start};
