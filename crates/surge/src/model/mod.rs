//! The compression system: compressor characteristic, throttle and the Greitzer dynamics.

mod characteristic;
mod greitzer;
mod throttle;

pub use characteristic::{Characteristic, Cubic};
pub use greitzer::Greitzer;
pub use throttle::Throttle;
