//! `[controller]`: a scenario's controller section turned into a controller, its keys checked
//! against its kind.

use crate::errors::{at_line, key_error, keyed, line_of, locate_error};
use crate::*;
use anyhow::{Result, anyhow, bail};

impl Scenario {
    /// `[controller]`: its keys checked against its kind, its defaults, its checks.
    pub(crate) fn controller_of(
        &self,
        src: &str,
        config: &LoopConfig,
        lines: Option<std::sync::Arc<SurgeLines>>,
    ) -> Result<AnyController> {
        let c = &self.controller;
        // The reference model is the MRAS's: another kind would ignore it.
        if c.kind != ControllerKey::Mras {
            let default = crate::sections::ReferenceSection::default();
            for (key, value, was) in [
                ("reference.wn2", self.reference.wn2, default.wn2),
                (
                    "reference.two_zeta_wn",
                    self.reference.two_zeta_wn,
                    default.two_zeta_wn,
                ),
            ] {
                if value != was || line_of(src, key).is_some() {
                    return Err(keyed(
                        src,
                        key,
                        format!(
                            "{key}{} belongs to kind = \"mras\" (the MRAS carries the reference model; kind = \"{}\" has none)",
                            at_line(src, key),
                            serde_json::to_value(c.kind)
                                .ok()
                                .and_then(|v| v.as_str().map(String::from))
                                .unwrap_or_default()
                        ),
                    ));
                }
            }
        }
        if c.kind != ControllerKey::Custom {
            c.reject_keys(
                src,
                &[
                    "kp",
                    "ki",
                    "kd",
                    "anti_windup",
                    "filter",
                    "gamma",
                    "k0",
                    "closed_bias",
                    "trip_step",
                    "trip_rate",
                    "trip_decay",
                ],
                " belongs to kind = \"custom\" (a controller of your own)",
            )?;
        }
        if !matches!(c.kind, ControllerKey::AntisurgePi | ControllerKey::Custom) {
            c.reject_keys(
                src,
                &["kp", "ki", "kd", "anti_windup", "filter", "gamma", "k0"],
                " belongs to kind = \"antisurge_pi\"",
            )?;
        }
        Ok(match c.kind {
            ControllerKey::Custom => {
                c.reject_keys(
                    src,
                    &["name", "params"],
                    ": kind = \"custom\" takes name and params (its own parameters)",
                )?;
                let Some(name) = &c.name else {
                    return Err(keyed(
                        src,
                        "controller.kind",
                        format!(
                            "controller.kind = \"custom\"{} needs controller.name (the name it is registered under)",
                            at_line(src, "controller.kind")
                        ),
                    ));
                };
                let params = c.params.clone().unwrap_or_default();
                let k = controllers::build(name, &params).map_err(|e| {
                    anyhow!(
                        "controller.name = \"{name}\"{}: {e}",
                        at_line(src, "controller.name")
                    )
                })?;
                AnyController::User(surge::control::UserController(k))
            }
            ControllerKey::AntisurgePi => {
                c.reject_keys(
                    src,
                    &["kp", "ki", "closed_bias", "trip_step", "trip_rate", "trip_decay"],
                    ": kind = \"antisurge_pi\" is a PI on DEV (kp, ki, closed_bias, trip_step, trip_rate, trip_decay)",
                )?;
                let Some(lines) = lines.clone() else {
                    return Err(keyed(
                        src,
                        "controller.kind",
                        format!(
                            "controller.kind = \"antisurge_pi\"{} needs plant.kind = \"coupled\" (it works on the compressor's map)",
                            at_line(src, "controller.kind")
                        ),
                    ));
                };
                if !(config.sample_time > 0.0) {
                    return Err(keyed(
                        src,
                        "controller.kind",
                        format!(
                            "controller.kind = \"antisurge_pi\"{} is a scanned controller: set run.sample_time (e.g. 0.1)",
                            at_line(src, "controller.kind")
                        ),
                    ));
                }
                let k = AntiSurgePi {
                    lines,
                    kp: c.kp.unwrap_or(2.0),
                    ki: c.ki.unwrap_or(0.2),
                    closed_bias: c.closed_bias.unwrap_or(0.01),
                    trip_step: c.trip_step.unwrap_or(0.3),
                    trip_rate: c.trip_rate,
                    trip_decay: c.trip_decay.unwrap_or(10.0),
                };
                k.validate().map_err(|e| locate_error(src, e))?;
                AnyController::AntiSurge(k)
            }
            ControllerKey::None => {
                c.reject_keys(
                    src,
                    &[],
                    ": kind = \"none\" has no gains (the valve is held at its minimum)",
                )?;
                AnyController::Off
            }
            ControllerKey::Pd | ControllerKey::Pid => {
                let (kp0, ki0, kd0) = match c.kind {
                    ControllerKey::Pd => {
                        let p = Pid::paper_pd();
                        (p.kp, p.ki, p.kd)
                    }
                    _ => {
                        let p = Pid::paper_pid();
                        (p.kp, p.ki, p.kd)
                    }
                };
                if c.gamma.is_some() || c.k0.is_some() {
                    bail!(
                        "controller.gamma and controller.k0 belong to kind = \"mras\"{}",
                        line_of(src, "controller.kind")
                            .map(|l| format!(" (line {l})"))
                            .unwrap_or_default()
                    );
                }
                let ki = c.ki.unwrap_or(ki0);
                if c.kind == ControllerKey::Pd && ki != 0.0 {
                    return Err(key_error(
                        src,
                        "controller.ki",
                        ki,
                        "a PD has no integral gain (use kind = \"pid\")",
                    ));
                }
                let pid = Pid {
                    kp: c.kp.unwrap_or(kp0),
                    ki,
                    kd: c.kd.unwrap_or(kd0),
                    anti_windup: c.anti_windup.unwrap_or(AntiWindup::None),
                    derivative_filter: c.filter,
                };
                pid.validate().map_err(|e| locate_error(src, e))?;
                AnyController::Pid(pid)
            }
            ControllerKey::Mras => {
                if c.ki.is_some() || c.anti_windup.is_some() || c.filter.is_some() {
                    bail!(
                        "controller.ki, anti_windup and filter belong to the fixed PD/PID, not kind = \"mras\""
                    );
                }
                let kp = c.kp.unwrap_or(10.0);
                let k0 = c.k0.unwrap_or([kp, kp, c.kd.unwrap_or(0.7)]);
                let m = Mras {
                    gamma: c.gamma.unwrap_or(1.0),
                    k0,
                    reference: ReferenceModel {
                        wn2: self.reference.wn2,
                        two_zeta_wn: self.reference.two_zeta_wn,
                    },
                };
                m.validate().map_err(|e| locate_error(src, e))?;
                AnyController::Mras(m)
            }
        })
    }
}
