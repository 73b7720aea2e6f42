//! What a run did on a network: each volume's pressure range, each link's flow range, and the
//! reverse flow through the check valves, read off the run on a grid.

use super::LinkKind;
use crate::error::{Result, SurgeError};
use crate::sim::LoopResponse;

/// A range over a run, with the times of its ends (each the first time the end was reached, to
/// `1e-9 + 1e-7 |v|`: a value that returns to an earlier extreme keeps the earlier time).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Extremes {
    /// Smallest value.
    pub min: f64,
    /// When.
    pub min_time: f64,
    /// Largest value.
    pub max: f64,
    /// When.
    pub max_time: f64,
}

impl Extremes {
    fn new() -> Extremes {
        Extremes {
            min: f64::INFINITY,
            min_time: 0.0,
            max: f64::NEG_INFINITY,
            max_time: 0.0,
        }
    }
    /// A sample; a later extreme equal to an earlier one (to `1e-9 + 1e-7 |v|`) keeps the
    /// earlier time.
    fn push(&mut self, t: f64, v: f64) {
        let tie = crate::sim::extremum::tie;
        if v < self.min - tie(self.min) {
            self.min = v;
            self.min_time = t;
        }
        if v > self.max + tie(self.max) {
            self.max = v;
            self.max_time = t;
        }
    }
}

/// A network run's metrics (model units; names as in the network).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NetworkMetrics {
    /// Each node's pressure range, by name (boundaries included).
    pub pressures: Vec<(String, Extremes)>,
    /// Each link's flow range, by name (negative: against the link's direction).
    pub flows: Vec<(String, Extremes)>,
    /// The largest reverse flow through any check valve (0 when none passed backwards).
    pub max_check_valve_reverse_flow: f64,
    /// The largest reverse flow through the compressor (0 when it stayed forward).
    pub max_compressor_reverse_flow: f64,
}

impl NetworkMetrics {
    /// Read a run on `points` evenly spaced instants (and its end); `None` without a network.
    ///
    /// ```no_run
    /// # fn run() -> surge::sim::LoopResponse { unimplemented!() }
    /// let r = run();
    /// if let Some(m) = surge::network::NetworkMetrics::of(&r, 2000).unwrap() {
    ///     println!("{} reverse through the check valve", m.max_check_valve_reverse_flow);
    /// }
    /// ```
    pub fn of(run: &LoopResponse, points: usize) -> Result<Option<NetworkMetrics>> {
        let Some(p) = run.config.plant.coupled() else {
            return Ok(None);
        };
        let Some(net) = &p.network else {
            return Ok(None);
        };
        if points < 2 {
            return Err(SurgeError::invalid("points", points as f64, "must be >= 2"));
        }
        let t_end = run.last.t;
        let mut pressures = vec![Extremes::new(); net.nodes().len()];
        let mut flows = vec![Extremes::new(); net.links().len()];
        for k in 0..=points {
            let t = t_end * k as f64 / points as f64;
            let Some(at) = run.network_at(t)? else {
                return Ok(None);
            };
            for (i, e) in pressures.iter_mut().enumerate() {
                e.push(t, at.pressure[i]);
            }
            for (j, e) in flows.iter_mut().enumerate() {
                e.push(t, at.flow[j]);
            }
        }
        let reverse = |pick: &dyn Fn(&LinkKind) -> bool| {
            net.links()
                .iter()
                .zip(&flows)
                .filter(|(l, _)| pick(&l.kind))
                .map(|(_, e)| (-e.min).max(0.0))
                .fold(0.0, f64::max)
        };
        Ok(Some(NetworkMetrics {
            max_check_valve_reverse_flow: reverse(&|k| matches!(k, LinkKind::CheckValve(_))),
            max_compressor_reverse_flow: reverse(&|k| *k == LinkKind::Compressor),
            pressures: net
                .nodes()
                .iter()
                .map(|n| n.name.clone())
                .zip(pressures)
                .collect(),
            flows: net
                .links()
                .iter()
                .map(|l| l.name.clone())
                .zip(flows)
                .collect(),
        }))
    }
}
