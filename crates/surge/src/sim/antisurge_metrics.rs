//! What a run did on the map: margins from the surge limit and control lines, the detector's
//! surges, the rotor speed, and the operating point's path (docs/model.md §11).

use super::surge_detector::DetectedSurge;
use super::trajectory::{LoopResponse, LoopSample};
use crate::control::SurgeLines;
use crate::error::Result;

/// One point of the operating point's path.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct PathPoint {
    /// Time.
    pub t: f64,
    /// Compressor flow.
    pub phi: f64,
    /// Plenum pressure rise.
    pub psi: f64,
    /// Rotor speed.
    pub n: f64,
    /// Recycle flow.
    pub co: f64,
}

/// A run on the map, in numbers (read on a uniform grid of `sample_dt`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct AntiSurgeMetrics {
    /// Surges the detector counted.
    pub detected_surges: usize,
    /// The first one.
    pub first_detection_time: Option<f64>,
    /// When the counter latched.
    pub latched_at: Option<f64>,
    /// Smallest surge margin from the SLL (in the lines' convention; negative: past the SLL).
    pub min_sll_margin: f64,
    /// When.
    pub min_sll_margin_time: f64,
    /// Smallest `DEV` from the SCL (with the safety-on shift at that time).
    pub min_dev: f64,
    /// When.
    pub min_dev_time: f64,
    /// Smallest rotor speed.
    pub min_speed: f64,
    /// Rotor speed at the end.
    pub final_speed: f64,
    /// The grid spacing of the path and the minima.
    pub sample_dt: f64,
    /// The operating point's path.
    pub path: Vec<PathPoint>,
}

impl AntiSurgeMetrics {
    /// Read a run against `lines` on a grid of `points` intervals.
    ///
    /// ```
    /// use surge::control::{Mras, SurgeLines};
    /// use surge::sim::{simulate_loop, AntiSurgeMetrics, CoupledPlant, LoopConfig};
    /// let cfg = LoopConfig { plant: CoupledPlant::default().into(), ..LoopConfig::paper(0.35) };
    /// let k = Mras::new(1.0).unwrap();
    /// let run = simulate_loop(&cfg, &k).unwrap();
    /// let lines = SurgeLines::from_family(&Default::default(), 0.8, 0.1).unwrap();
    /// let m = AntiSurgeMetrics::of(&run, &lines, 3000).unwrap();
    /// assert_eq!(m.path.len(), 3001);
    /// assert!(m.min_sll_margin < m.path.iter().map(|p| lines.surge_margin(p.phi, p.psi)).fold(f64::MAX, f64::min) + 1e-15);
    /// ```
    pub fn of(run: &LoopResponse, lines: &SurgeLines, points: usize) -> Result<AntiSurgeMetrics> {
        let mut acc = AntiSurgeSampler::new(lines, run.last.t, points);
        acc.first_pass(&run.detections, run.latched_at);
        run.for_each_sample(acc.dt(), |s| {
            acc.take(s);
            Ok(())
        })?;
        Ok(acc.finish(&run.last))
    }

    /// Whether the run surged: the detector counted a surge.
    pub fn surged(&self) -> bool {
        self.detected_surges > 0
    }
}

/// The metrics on the map gathered sample by sample (for a streamed run, whose trajectory is not
/// kept): give it every sample of its grid ([`AntiSurgeSampler::dt`]), then the last.
pub struct AntiSurgeSampler<'a> {
    lines: &'a SurgeLines,
    detections: Vec<f64>,
    m: AntiSurgeMetrics,
    path: Vec<PathPoint>,
}

impl<'a> AntiSurgeSampler<'a> {
    /// For a run of `t_end`, read on `points` intervals.
    pub fn new(lines: &'a SurgeLines, t_end: f64, points: usize) -> AntiSurgeSampler<'a> {
        let dt = t_end / points.max(1) as f64;
        AntiSurgeSampler {
            lines,
            detections: vec![],
            m: AntiSurgeMetrics {
                detected_surges: 0,
                first_detection_time: None,
                latched_at: None,
                min_sll_margin: f64::INFINITY,
                min_sll_margin_time: 0.0,
                min_dev: f64::INFINITY,
                min_dev_time: 0.0,
                min_speed: f64::INFINITY,
                final_speed: 0.0,
                sample_dt: dt,
                path: vec![],
            },
            path: Vec::with_capacity(points + 2),
        }
    }

    /// The grid spacing.
    pub fn dt(&self) -> f64 {
        self.m.sample_dt
    }

    /// The detector's surges (they shift the control line: safety-on).
    pub fn first_pass(&mut self, detections: &[DetectedSurge], latched_at: Option<f64>) {
        self.detections = detections.iter().map(|d| d.t).collect();
        self.m.detected_surges = detections.len();
        self.m.first_detection_time = detections.first().map(|d| d.t);
        self.m.latched_at = latched_at;
    }

    /// The next sample.
    pub fn take(&mut self, s: &LoopSample) {
        let m = &mut self.m;
        let margin = self.lines.surge_margin(s.phi, s.psi);
        // A later minimum equal to an earlier one (to `1e-9 + 1e-7 |v|`) keeps the earlier time.
        let tie = super::extremum::tie;
        if margin < m.min_sll_margin - tie(m.min_sll_margin) {
            m.min_sll_margin = margin;
            m.min_sll_margin_time = s.t;
        }
        let surges = self.detections.iter().filter(|t| **t <= s.t).count() as u32;
        let dev = self.lines.dev(s.phi, s.psi, surges);
        if dev < m.min_dev - tie(m.min_dev) {
            m.min_dev = dev;
            m.min_dev_time = s.t;
        }
        m.min_speed = m.min_speed.min(s.n);
        self.path.push(PathPoint {
            t: s.t,
            phi: s.phi,
            psi: s.psi,
            n: s.n,
            co: s.co,
        });
    }

    /// The metrics, with the run's last sample.
    pub fn finish(self, last: &LoopSample) -> AntiSurgeMetrics {
        let mut m = self.m;
        m.final_speed = last.n;
        m.path = self.path;
        m
    }
}

impl super::simulate::SampleObserver for AntiSurgeSampler<'_> {
    fn dt(&self) -> f64 {
        self.m.sample_dt
    }
    fn first_pass(&mut self, detections: &[DetectedSurge], latched_at: Option<f64>) {
        AntiSurgeSampler::first_pass(self, detections, latched_at);
    }
    fn sample(&mut self, s: &LoopSample) -> Result<()> {
        self.take(s);
        Ok(())
    }
}
