//! Lines on the compressor map for industrial anti-surge control (docs/model.md §11): the surge
//! limit line (SLL), the surge control line (SCL) at a margin from it, the recycle-trip line, the
//! safety-on shift, and the deviation `DEV` of an operating point from the SCL.

use crate::error::{Result, SurgeError, require_non_negative};
use crate::map::SpeedFamily;
use crate::model::{Characteristic, Greitzer};

/// How a flow margin is counted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
#[cfg_attr(feature = "schema", derive(schemars::JsonSchema))]
pub enum MarginConvention {
    /// `(Q − Q_surge)/Q_surge`: the line at `Q_surge (1 + m)`.
    #[default]
    OfSurgeFlow,
    /// `(Q − Q_surge)/Q` (API 617 style): the line at `Q_surge/(1 − m)`.
    OfOperatingFlow,
}

impl MarginConvention {
    /// The flow at margin `m` from the surge flow `q_s`.
    #[inline]
    pub fn flow_at(self, q_s: f64, m: f64) -> f64 {
        match self {
            MarginConvention::OfSurgeFlow => q_s * (1.0 + m),
            MarginConvention::OfOperatingFlow => q_s / (1.0 - m),
        }
    }

    /// The margin of flow `q` from the surge flow `q_s`.
    #[inline]
    pub fn margin(self, q: f64, q_s: f64) -> f64 {
        match self {
            MarginConvention::OfSurgeFlow => (q - q_s) / q_s,
            MarginConvention::OfOperatingFlow => (q - q_s) / q,
        }
    }
}

/// The SLL as surge points `(psi, phi)` over speed, the SCL and trip line at margins from it,
/// and the safety-on shift.
///
/// ```
/// use surge::control::{MarginConvention, SurgeLines};
/// use surge::map::SpeedFamily;
/// let lines = SurgeLines::from_family(&SpeedFamily::default(), 0.8, 0.10).unwrap();
/// // At design speed the SLL passes the model's surge point (0.43498, psi_c there).
/// let (phi_s, psi_s) = lines.surge_point_near(1.0);
/// assert!((phi_s - 0.43498).abs() < 1e-4);
/// assert!((lines.sll_flow(psi_s) - phi_s).abs() < 1e-9);
/// assert!((lines.scl_flow(psi_s, 0) - 1.1 * phi_s).abs() < 1e-9);
/// // DEV is zero on the SCL, positive to its right.
/// assert!(lines.dev(1.1 * phi_s, psi_s, 0).abs() < 1e-12);
/// assert!(lines.dev(0.6, psi_s, 0) > 0.0);
/// ```
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SurgeLines {
    /// The surge limit line: surge points `(psi, phi)` with `psi` increasing (one per speed).
    pub sll: Vec<(f64, f64)>,
    /// The speeds of those points.
    pub speeds: Vec<f64>,
    /// SCL margin from the SLL (default 0.10).
    pub margin: f64,
    /// How the margins are counted.
    pub convention: MarginConvention,
    /// Recycle-trip line margin (between the SLL and the SCL); `None`: no trip line.
    pub trip_margin: Option<f64>,
    /// Safety-on: the SCL's margin grows by this much per detected surge…
    pub safety_on_shift: f64,
    /// …up to this much in all.
    pub safety_on_max: f64,
}

impl SurgeLines {
    /// The SLL of a characteristic family: at each speed of a grid (0.3 to 1.2 of design) where
    /// the model has a surge point (where the equilibrium's trace changes sign, for Greitzer's
    /// `B N`), that point (the peaks of the speed lines where fewer than two speeds have one); a
    /// map's own surge points (its surge line, else each line's peak).
    pub fn from_family(family: &SpeedFamily, b: f64, margin: f64) -> Result<SurgeLines> {
        let speeds: Vec<f64> = match family {
            SpeedFamily::Map(m) => m.lines().iter().map(|l| l.speed).collect(),
            SpeedFamily::Cubic(_) | SpeedFamily::Custom(_) => {
                (0..=18).map(|i| 0.3 + 0.05 * i as f64).collect()
            }
        };
        let mut pts = Vec::with_capacity(speeds.len());
        let mut used = Vec::with_capacity(speeds.len());
        for &n in &speeds {
            let p = match family {
                SpeedFamily::Map(m) => Some(m.surge_point_at(n)),
                SpeedFamily::Cubic(_) | SpeedFamily::Custom(_) => {
                    let cn = family.at(n);
                    Greitzer::new(cn, b, 1.0)
                        .and_then(|g| crate::analysis::surge_point(&g))
                        .ok()
                        .map(|sp| (sp.phi, cn.psi_c(sp.phi)))
                }
            };
            if let Some(p) = p {
                pts.push((p.1, p.0));
                used.push(n);
            }
        }
        // Where B N is too small for a surge point at most speeds, the peaks of the speed lines.
        if pts.len() < 2 && !matches!(family, SpeedFamily::Map(_)) {
            pts.clear();
            used.clear();
            for &n in &speeds {
                let cn = family.at(n);
                // The peak on a fine grid of the flow range.
                let (lo, hi) = cn.flow_range();
                let peak = (0..=2000)
                    .map(|i| lo + (hi - lo) * i as f64 / 2000.0)
                    .max_by(|a, b| cn.psi_c(*a).total_cmp(&cn.psi_c(*b)))
                    .unwrap_or(hi);
                pts.push((cn.psi_c(peak), peak));
                used.push(n);
            }
        }
        let speeds = used;
        let mut order: Vec<usize> = (0..pts.len()).collect();
        order.sort_by(|&a, &b| pts[a].0.total_cmp(&pts[b].0));
        let lines = SurgeLines {
            sll: order.iter().map(|&i| pts[i]).collect(),
            speeds: order.iter().map(|&i| speeds[i]).collect(),
            margin,
            convention: MarginConvention::OfSurgeFlow,
            trip_margin: None,
            safety_on_shift: 0.0,
            safety_on_max: 0.0,
        };
        lines.validate()?;
        Ok(lines)
    }

    /// Check the fields; errors name them.
    pub fn validate(&self) -> Result<()> {
        if self.sll.len() < 2 || self.sll.iter().any(|p| !(p.0 > 0.0 && p.1 > 0.0)) {
            return Err(SurgeError::InvalidData {
                name: "surge limit line".into(),
                reason: "needs at least two surge points with positive flow and pressure".into(),
            });
        }
        let hi = match self.convention {
            MarginConvention::OfSurgeFlow => f64::INFINITY,
            MarginConvention::OfOperatingFlow => 1.0,
        };
        for (name, v) in [
            ("antisurge.margin", self.margin),
            ("antisurge.safety_on_shift", self.safety_on_shift),
            ("antisurge.safety_on_max", self.safety_on_max),
        ] {
            require_non_negative(name, v)?;
            if v >= hi {
                return Err(SurgeError::invalid(
                    name,
                    v,
                    "must be below 1 in the of_operating_flow convention",
                ));
            }
        }
        if self.margin + self.safety_on_max >= hi {
            return Err(SurgeError::invalid(
                "antisurge.safety_on_max",
                self.safety_on_max,
                "margin + safety_on_max must be below 1 in the of_operating_flow convention",
            ));
        }
        if let Some(t) = self.trip_margin {
            require_non_negative("antisurge.trip_margin", t)?;
            if t >= self.margin {
                return Err(SurgeError::invalid(
                    "antisurge.trip_margin",
                    t,
                    "the recycle-trip line lies between the SLL and the SCL: below antisurge.margin",
                ));
            }
        }
        Ok(())
    }

    /// The surge point of the speed nearest `n`, as `(phi, psi)`.
    pub fn surge_point_near(&self, n: f64) -> (f64, f64) {
        let i = (0..self.speeds.len())
            .min_by(|&a, &b| {
                (self.speeds[a] - n)
                    .abs()
                    .total_cmp(&(self.speeds[b] - n).abs())
            })
            .unwrap_or(0);
        (self.sll[i].1, self.sll[i].0)
    }

    /// The SLL's flow at pressure `psi`: linear between the surge points, the fan law
    /// `phi ∝ sqrt(psi)` beyond them (and `phi → 0` as `psi → 0`).
    pub fn sll_flow(&self, psi: f64) -> f64 {
        let p = &self.sll;
        let psi = psi.max(1e-9);
        let (first, last) = (p[0], p[p.len() - 1]);
        if psi <= first.0 {
            return first.1 * (psi / first.0).sqrt();
        }
        if psi >= last.0 {
            return last.1 * (psi / last.0).sqrt();
        }
        let k = p.partition_point(|q| q.0 <= psi).clamp(1, p.len() - 1);
        let (a, b) = (p[k - 1], p[k]);
        a.1 + (b.1 - a.1) * (psi - a.0) / (b.0 - a.0)
    }

    /// The SCL's margin after `surges` detected surges (safety-on).
    #[inline]
    pub fn control_margin(&self, surges: u32) -> f64 {
        self.margin + (surges as f64 * self.safety_on_shift).min(self.safety_on_max)
    }

    /// The SCL's flow at pressure `psi` after `surges` detected surges.
    #[inline]
    pub fn scl_flow(&self, psi: f64, surges: u32) -> f64 {
        self.convention
            .flow_at(self.sll_flow(psi), self.control_margin(surges))
    }

    /// The recycle-trip line's flow at `psi`, if there is one.
    #[inline]
    pub fn trip_flow(&self, psi: f64) -> Option<f64> {
        self.trip_margin
            .map(|m| self.convention.flow_at(self.sll_flow(psi), m))
    }

    /// `DEV = (phi − Q_SCL(psi))/Q_SCL(psi)`: positive when safe, zero on the SCL.
    #[inline]
    pub fn dev(&self, phi: f64, psi: f64, surges: u32) -> f64 {
        let q = self.scl_flow(psi, surges);
        (phi - q) / q
    }

    /// The surge margin of `(phi, psi)` from the SLL in this convention (negative: past it).
    #[inline]
    pub fn surge_margin(&self, phi: f64, psi: f64) -> f64 {
        self.convention.margin(phi, self.sll_flow(psi))
    }
}
