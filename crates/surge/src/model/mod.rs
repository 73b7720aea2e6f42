//! The compression system: compressor characteristic, throttle and the Greitzer dynamics.

mod characteristic;
mod greitzer;
mod speed_family;
mod throttle;

pub use characteristic::{Characteristic, Cubic};
pub use greitzer::Greitzer;
pub(crate) use speed_family::scaled_cubic;
pub use speed_family::SpeedFamily;
pub use throttle::Throttle;
