//! `[network]`: the piping around the compressor as named volumes and links (docs/model.md §16).
//!
//! ```toml
//! [network.volumes.source]
//! pressure = "1.01325 bar"        # a boundary: a fixed pressure
//! [network.volumes.discharge]
//! volume = "1 m3"                  # a gas volume ("m3", "l"; a bare number is V/V_p)
//! process = "adiabatic"            # or "isothermal" (the default)
//! [network.links.compressor]
//! kind = "compressor"
//! from = "source"
//! to = "discharge"
//! ```
//!
//! Volumes, pressures and times take SI with a unit in the value (the scenario's convention);
//! capacities and loss coefficients are in the model's units, as `valve.capacity` is.

use super::at_line;
use crate::errors::keyed;
use anyhow::Result;
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use surge::network::{CheckValve, GasProcess, Link, LinkKind, Network, Node, NodeKind, TripValve};

/// `[network]`.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NetworkSection {
    /// The volumes and boundaries, by name: `[network.volumes.NAME]`.
    pub volumes: BTreeMap<String, VolumeSection>,
    /// The links, by name: `[network.links.NAME]`.
    pub links: BTreeMap<String, LinkSection>,
    /// The link the controller's flow transmitter sits in: the compressor's (default) or a
    /// duct's, e.g. the suction line's flow element.
    pub flow_element: Option<String>,
}

/// `[network.volumes.NAME]`: a gas volume (`volume`) or a boundary at a fixed `pressure`.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct VolumeSection {
    /// Its volume: `"12 m3"` or `"800 l"` with `[machine]`, or `V/V_p` as a bare number.
    pub volume: Option<f64>,
    /// A boundary's fixed pressure: absolute with a unit (`"1.2 bar"`), or `psi` as a bare number.
    pub pressure: Option<f64>,
    /// `isothermal` (`c² = R T`, the default) or `adiabatic` (`c² = gamma R T`, Greitzer's plenum).
    pub process: Option<GasProcess>,
}

/// What a link is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum LinkKindKey {
    /// The compressor (exactly one), with the case's characteristic and shaft.
    Compressor,
    /// The process throttle (at most one; it discharges into a boundary, the process sink).
    Throttle,
    /// The anti-surge (recycle) valve: the case's `[valve]` and controller act on it.
    Recycle,
    /// A check valve (`capacity`, `cracking_pressure`, `closing_time`, `leak`).
    CheckValve,
    /// A hot-gas bypass opened by the shutdown logic after the trip (`capacity`, `delay`,
    /// `stroke_time`).
    Bypass,
    /// A blow-off to a sink opened after the trip (as `bypass`).
    BlowOff,
    /// A duct: inertance (`inertance`, or `length_m` and `area_m2`) and a loss `k phi|phi|`
    /// (`loss`: a cooler's pressure drop).
    Duct,
}

/// `[network.links.NAME]`.
#[derive(Debug, Clone, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LinkSection {
    /// What it is.
    pub kind: LinkKindKey,
    /// The upstream volume (the positive flow's origin).
    pub from: String,
    /// The downstream volume.
    pub to: String,
    /// Flow coefficient, model units: `phi = k x sqrt(Δpsi)` fully open (check valve, bypass,
    /// blow-off).
    pub capacity: Option<f64>,
    /// A check valve's cracking pressure difference (`"50 Pa"`, or psi; default 0).
    pub cracking_pressure: Option<f64>,
    /// A check valve's closing time constant (`"0.5 s"`, or model time; default 0: the ideal
    /// check valve, shut at once, no reverse flow).
    pub closing_time: Option<f64>,
    /// A check valve's opening when shut (a fraction in [0, 1); default 0).
    pub leak: Option<f64>,
    /// A bypass's or blow-off's delay after the trip (default 0).
    pub delay: Option<f64>,
    /// A bypass's or blow-off's full stroke time (default 0: at once).
    pub stroke_time: Option<f64>,
    /// A duct's inertance `(L/A)/(L_c/A_c)` (model units).
    pub inertance: Option<f64>,
    /// A duct's length (m) (with `area_m2`, in place of `inertance`; needs `[machine]`).
    pub length_m: Option<f64>,
    /// A duct's flow area (m²).
    pub area_m2: Option<f64>,
    /// A duct's loss coefficient `k` (model units: `Δpsi = k phi|phi|`; default 0).
    pub loss: Option<f64>,
}

impl LinkSection {
    /// The keys given, by name (for the "does not apply" check).
    fn given(&self) -> [(&'static str, bool); 10] {
        [
            ("capacity", self.capacity.is_some()),
            ("cracking_pressure", self.cracking_pressure.is_some()),
            ("closing_time", self.closing_time.is_some()),
            ("leak", self.leak.is_some()),
            ("delay", self.delay.is_some()),
            ("stroke_time", self.stroke_time.is_some()),
            ("inertance", self.inertance.is_some()),
            ("length_m", self.length_m.is_some()),
            ("area_m2", self.area_m2.is_some()),
            ("loss", self.loss.is_some()),
        ]
    }
}

impl NetworkSection {
    /// The checked network. `machine` sets the duct's geometry from SI and the gas's gamma.
    pub fn build(&self, src: &str, machine: Option<&surge::machine::Machine>) -> Result<Network> {
        let names: Vec<&String> = self.volumes.keys().collect();
        let mut nodes = vec![];
        for (name, v) in &self.volumes {
            let key = format!("network.volumes.{name}");
            let kind = match (v.volume, v.pressure) {
                (Some(size), None) => NodeKind::Volume {
                    size,
                    process: v.process.unwrap_or_default(),
                },
                (None, Some(psi)) => {
                    if v.process.is_some() {
                        return Err(keyed(
                            src,
                            &format!("{key}.process"),
                            format!(
                                "{key}.process{}: a boundary (a fixed pressure) has no compression",
                                at_line(src, &format!("{key}.process"))
                            ),
                        ));
                    }
                    NodeKind::Boundary { psi }
                }
                (Some(_), Some(_)) => {
                    return Err(keyed(
                        src,
                        &key,
                        format!(
                            "{key}{}: give volume (a gas volume) or pressure (a boundary), not both",
                            at_line(src, &key)
                        ),
                    ));
                }
                (None, None) => {
                    return Err(keyed(
                        src,
                        &key,
                        format!(
                            "{key}{}: give volume (a gas volume) or pressure (a boundary at a fixed pressure)",
                            at_line(src, &key)
                        ),
                    ));
                }
            };
            nodes.push(Node {
                name: name.clone(),
                kind,
            });
        }
        let index = |key: &str, name: &str| -> Result<usize> {
            match names.iter().position(|n| n.as_str() == name) {
                Some(i) => Ok(i),
                None => Err(keyed(
                    src,
                    key,
                    format!(
                        "{key} = \"{name}\"{}: no such volume in network.volumes (known: {})",
                        at_line(src, key),
                        names
                            .iter()
                            .map(|s| s.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )),
            }
        };
        let mut links = vec![];
        for (name, l) in &self.links {
            let key = format!("network.links.{name}");
            let allowed: &[&str] = match l.kind {
                LinkKindKey::Compressor | LinkKindKey::Throttle | LinkKindKey::Recycle => &[],
                LinkKindKey::CheckValve => {
                    &["capacity", "cracking_pressure", "closing_time", "leak"]
                }
                LinkKindKey::Bypass | LinkKindKey::BlowOff => &["capacity", "delay", "stroke_time"],
                LinkKindKey::Duct => &["inertance", "length_m", "area_m2", "loss"],
            };
            for (k, given) in l.given() {
                if given && !allowed.contains(&k) {
                    return Err(keyed(
                        src,
                        &format!("{key}.{k}"),
                        format!(
                            "{key}.{k}{}: does not apply to a {} link{}",
                            at_line(src, &format!("{key}.{k}")),
                            serde_json::to_value(l.kind)
                                .ok()
                                .and_then(|v| v.as_str().map(str::to_owned))
                                .unwrap_or_default(),
                            match l.kind {
                                LinkKindKey::Recycle =>
                                    " (the recycle valve is the case's [valve])".to_string(),
                                LinkKindKey::Throttle =>
                                    " (the throttle passes the upstream flow, [disturbance])".into(),
                                _ => String::new(),
                            }
                        ),
                    ));
                }
            }
            let need = |k: &str, v: Option<f64>| -> Result<f64> {
                match v {
                    Some(v) => Ok(v),
                    None => Err(keyed(
                        src,
                        &key,
                        format!("{key}.{k}: a {k} is needed{}", at_line(src, &key)),
                    )),
                }
            };
            let kind = match l.kind {
                LinkKindKey::Compressor => LinkKind::Compressor,
                LinkKindKey::Throttle => LinkKind::Throttle,
                LinkKindKey::Recycle => LinkKind::Recycle,
                LinkKindKey::CheckValve => LinkKind::CheckValve(CheckValve {
                    capacity: need("capacity", l.capacity)?,
                    cracking: l.cracking_pressure.unwrap_or(0.0),
                    closing_time: l.closing_time.unwrap_or(0.0),
                    leak: l.leak.unwrap_or(0.0),
                }),
                LinkKindKey::Bypass | LinkKindKey::BlowOff => LinkKind::TripValve(TripValve {
                    capacity: need("capacity", l.capacity)?,
                    delay: l.delay.unwrap_or(0.0),
                    stroke: l.stroke_time.unwrap_or(0.0),
                }),
                LinkKindKey::Duct => {
                    let inertance = match (l.inertance, l.length_m, l.area_m2) {
                        (Some(i), None, None) => i,
                        (None, Some(len), Some(area)) => {
                            let Some(m) = machine else {
                                return Err(keyed(
                                    src,
                                    &format!("{key}.length_m"),
                                    format!(
                                        "{key}.length_m{}: a duct's length and area in SI need [machine] (its duct L_c/A_c is the unit); or give inertance",
                                        at_line(src, &format!("{key}.length_m"))
                                    ),
                                ));
                            };
                            if !(area > 0.0) {
                                return Err(keyed(
                                    src,
                                    &format!("{key}.area_m2"),
                                    format!(
                                        "{key}.area_m2 = {area}{}: must be positive",
                                        at_line(src, &format!("{key}.area_m2"))
                                    ),
                                ));
                            }
                            (len / area) / (m.duct_length / m.duct_area)
                        }
                        (None, None, None) => {
                            return Err(keyed(
                                src,
                                &key,
                                format!(
                                    "{key}{}: a duct needs inertance, or length_m and area_m2",
                                    at_line(src, &key)
                                ),
                            ));
                        }
                        _ => {
                            return Err(keyed(
                                src,
                                &key,
                                format!(
                                    "{key}{}: give inertance, or length_m and area_m2 (both), not a mix",
                                    at_line(src, &key)
                                ),
                            ));
                        }
                    };
                    LinkKind::Duct {
                        inertance,
                        loss: l.loss.unwrap_or(0.0),
                    }
                }
            };
            links.push(Link {
                name: name.clone(),
                from: index(&format!("{key}.from"), &l.from)?,
                to: index(&format!("{key}.to"), &l.to)?,
                kind,
            });
        }
        let (gamma, scale) = match machine {
            Some(m) => (m.gas.gamma, m.reference_pressure() / m.p1),
            None => (1.4, 0.0),
        };
        let net =
            Network::new(nodes, links, gamma, scale).map_err(|e| super::locate_error(src, e))?;
        match &self.flow_element {
            Some(name) => net
                .with_flow_element(name)
                .map_err(|e| super::locate_error(src, e)),
            None => Ok(net),
        }
    }
}
