//! The compression system: compressor characteristic, throttle and the Greitzer dynamics.

mod characteristic;
mod greitzer;
mod moore_greitzer3;
mod shaft;
mod speed_characteristic;
mod speed_family;
mod throttle;

pub use characteristic::{Characteristic, Cubic};
pub use greitzer::Greitzer;
pub use moore_greitzer3::{MooreGreitzer3, WithCloseCoupledValve};
pub use shaft::{CompressorTorque, Drive, Shaft};
pub use speed_characteristic::{FanLaw, SpeedCharacteristic};
pub(crate) use speed_family::scaled_cubic;
pub use speed_family::{FamilyAt, SpeedFamily};
pub use throttle::Throttle;
