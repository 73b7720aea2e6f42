//! The crate's own plants behind [`LoopPlant`](super::LoopPlant): what a user's plant is, the
//! crate's models are too.

mod moore_greitzer3;

pub use moore_greitzer3::MooreGreitzer3Plant;
