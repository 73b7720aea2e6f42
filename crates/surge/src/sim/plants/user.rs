//! A plant of your own ([`LoopPlant`](crate::sim::LoopPlant)) on the loop's state: its first
//! state is measured, its second is the valve's pressure, its extra states (if any) sit in the
//! slots a network's would.

use super::equations::{PlantEquations, PlantInputs, PlantPoint, PlantRest, PlantSlots};
use crate::error::{Result, SurgeError};
use crate::network::NETWORK_STATES;
use crate::sim::layout::Layout;
use crate::sim::{LoopConfig, UserPlant};

impl PlantEquations for UserPlant {
    #[inline(never)]
    fn point<const N: usize>(&self, at: &PlantInputs<'_>, s: &[f64; N]) -> PlantPoint {
        let u = self.0.as_ref();
        let (t, (d, dd)) = (at.t, at.d);
        let k = if Layout::<N>::NETWORK {
            u.extra_states().min(NETWORK_STATES)
        } else {
            0
        };
        let mut state = [0.0; 2 + NETWORK_STATES];
        state[0] = s[Layout::<N>::PHI];
        state[1] = s[Layout::<N>::PSI];
        if k > 0 {
            state[2..2 + k].copy_from_slice(&s[Layout::<N>::NET0..Layout::<N>::NET0 + k]);
        }
        let co = at.recycle(state[1]);
        let mut rates = [0.0; 2 + NETWORK_STATES];
        u.rates_all(t, &state[..2 + k], d, co, &mut rates[..2 + k]);
        let mut net = [0.0; NETWORK_STATES];
        net[..k].copy_from_slice(&rates[2..2 + k]);
        let m = u.measured(t, &state[..2 + k], &rates[..2 + k], (d, dd), co);
        PlantPoint {
            co,
            phi: state[0],
            psi: state[1],
            n: u.speed(&state[..2 + k]).unwrap_or(1.0),
            rates: [rates[0], rates[1], 0.0, 0.0],
            open_valve: false,
            net,
            measured: (m.y, m.rate),
            per_recycle: m.per_recycle,
        }
    }

    fn rest<const N: usize>(
        &self,
        cfg: &LoopConfig,
        d0: f64,
        zero: bool,
        s: &mut [f64; N],
    ) -> Result<PlantRest> {
        let u = self.0.as_ref();

        let rest = if zero {
            [0.0; 2]
        } else {
            u.rest(d0, &cfg.valve)?
        };
        s[Layout::<N>::PHI] = rest[0];
        s[Layout::<N>::PSI] = rest[1];
        let k = u.extra_states();
        if k > crate::network::NETWORK_STATES {
            return Err(SurgeError::invalid(
                "plant.extra_states",
                k as f64,
                format!(
                    "a plant of your own may carry at most {} states beyond its first two",
                    crate::network::NETWORK_STATES
                ),
            ));
        }
        if k > 0 && Layout::<N>::NETWORK && !zero {
            let net = Layout::<N>::NET0;
            u.extra_rest(d0, rest, &mut s[net..net + k])?;
        }
        Ok(PlantRest {
            y: rest[0],
            drive_torque: 0.0,
        })
    }

    fn slots(&self) -> PlantSlots {
        PlantSlots {
            shaft: false,
            own: self.0.extra_states(),
        }
    }
}
