//! A characteristic that depends on the rotor speed, `psi_c(phi; N)`: the part a user replaces
//! when their compressor's speed lines do not follow the fan laws.

use super::Characteristic;

/// The compressor's pressure rise as a function of flow and normalised speed `N` (1 = design),
/// in design-speed units (speed enters once: through this family, never through `B`).
///
/// ```
/// use surge::model::{Characteristic, Cubic, FanLaw, SpeedCharacteristic};
/// /// Speed lines whose head falls as N^1.8 at the same flow (not the fan laws).
/// struct Steep(Cubic);
/// impl SpeedCharacteristic for Steep {
///     fn eval(&self, phi: f64, n: f64) -> (f64, f64) {
///         let k = n.powf(1.8);
///         (k * self.0.psi_c(phi), k * self.0.slope(phi))
///     }
///     fn flow_range(&self, _n: f64) -> (f64, f64) {
///         self.0.flow_range()
///     }
/// }
/// let s = Steep(Cubic::default());
/// assert_eq!(s.eval(0.4, 1.0).0, Cubic::default().psi_c(0.4));
/// // d psi_c/dN by the default central difference: 1.8 psi_c at N = 1.
/// let d = s.speed_derivative(0.4, 1.0);
/// assert!((d - 1.8 * Cubic::default().psi_c(0.4)).abs() < 1e-6);
/// // Any characteristic by the fan laws: N² psi_c(phi/N).
/// let f = FanLaw(Cubic::default());
/// assert!((f.eval(0.4, 0.8).0 - 0.64 * Cubic::default().psi_c(0.5)).abs() < 1e-15);
/// ```
pub trait SpeedCharacteristic: Send + Sync {
    /// `(psi_c, d psi_c / d phi)` at flow `phi` and speed `n`.
    fn eval(&self, phi: f64, n: f64) -> (f64, f64);
    /// The flows on which equilibria and the surge point are searched at speed `n`.
    fn flow_range(&self, n: f64) -> (f64, f64);
    /// `d psi_c / dN` at fixed flow (default: a central difference of step `1e-6`).
    fn speed_derivative(&self, phi: f64, n: f64) -> f64 {
        let h = 1e-6;
        (self.eval(phi, n + h).0 - self.eval(phi, n - h).0) / (2.0 * h)
    }
    /// The largest flow a rest point is searched up to at speed `n` (default: twice the flow
    /// range's top).
    fn rest_search_limit(&self, n: f64) -> f64 {
        2.0 * self.flow_range(n).1
    }
}

impl std::fmt::Debug for dyn SpeedCharacteristic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (lo, hi) = self.flow_range(1.0);
        write!(
            f,
            "SpeedCharacteristic {{ flow_range at design speed: ({lo}, {hi}) }}"
        )
    }
}

/// Any characteristic at design speed, scaled by the fan laws: `psi_c(phi; N) = N² psi_c(phi/N)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FanLaw<C>(pub C);

impl<C: Characteristic> SpeedCharacteristic for FanLaw<C> {
    #[inline]
    fn eval(&self, phi: f64, n: f64) -> (f64, f64) {
        (n * n * self.0.psi_c(phi / n), n * self.0.slope(phi / n))
    }
    fn flow_range(&self, n: f64) -> (f64, f64) {
        let (lo, hi) = self.0.flow_range();
        (lo * n, hi * n)
    }
    #[inline]
    fn speed_derivative(&self, phi: f64, n: f64) -> f64 {
        2.0 * n * self.0.psi_c(phi / n) - phi * self.0.slope(phi / n)
    }
}
