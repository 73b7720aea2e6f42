//! A compressor map in the 3-state (rotating-stall) model.

use crate::error::Result;
use crate::model::{Cubic, MooreGreitzer3};

impl MooreGreitzer3 {
    /// The 3-state model of a compressor map at speed `n`: the stall terms need the
    /// characteristic's second and third derivatives, which a piecewise-cubic interpolant does not
    /// have, so the map enters through the least-squares Moore–Greitzer cubic of its speed line
    /// nearest to `n`, scaled to `n` by the fan laws (`psi_c0 N²`, `H N²`, `W N`). The map's
    /// `psi` is Greitzer's (`Δp/(½ rho U²)`, as [`Scaling`](super::Scaling) gives it) and `g`
    /// too: both are converted at this boundary ([`MooreGreitzer3::from_greitzer_units`]).
    ///
    /// ```
    /// use surge::map::{sample_cubic_map, MapCharacteristic, MapOptions};
    /// use surge::model::{Cubic, MooreGreitzer3};
    /// let map = sample_cubic_map(&Cubic::default(), &[0.9, 1.0], 8, 2.0, 3.0).unwrap();
    /// let mc = MapCharacteristic::new(map, None, MapOptions::default()).unwrap();
    /// let m = MooreGreitzer3::from_map(&mc, 1.0, 8.0, 0.5, 1.75, 1.0 / 3.5, 0.6).unwrap();
    /// // the paper's H = 0.18 is 0.09 in Moore–Greitzer's psi
    /// assert!((m.cubic.w - 0.25).abs() < 1e-9 && (m.cubic.h - 0.09).abs() < 1e-9);
    /// ```
    #[allow(clippy::too_many_arguments)]
    pub fn from_map(
        map: &super::MapCharacteristic,
        n: f64,
        l_c: f64,
        b: f64,
        m: f64,
        a: f64,
        g: f64,
    ) -> Result<MooreGreitzer3> {
        crate::error::require_positive("speed", n)?;
        let line = map
            .lines()
            .iter()
            .min_by(|x, y| (x.speed - n).abs().total_cmp(&(y.speed - n).abs()))
            .ok_or_else(|| crate::SurgeError::InvalidData {
                name: "map".into(),
                reason: "no speed line".into(),
            })?;
        let fit = line.fit.ok_or_else(|| crate::SurgeError::InvalidData {
            name: format!("speed line {}", line.speed),
            reason: "its points have no Moore–Greitzer cubic fit, which the 3-state model needs"
                .into(),
        })?;
        let r = n / line.speed;
        let c = fit.cubic;
        MooreGreitzer3::from_greitzer_units(
            Cubic::new(c.psi_c0 * r * r, c.h * r * r, c.w * r)?,
            l_c,
            b,
            m,
            a,
            g,
        )
    }
}
