//! Section 16: an emergency shutdown on the four networks.

use super::super::results::{ESD_IDEAL, Results};
use crate::plot::{BLUE, Figure, GREEN, GREY, Kind, ORANGE, PURPLE};

impl Results {
    /// The trip's time line (the runs share it).
    fn with_trip(&self, f: Figure) -> Figure {
        match self.esd.first() {
            Some(r) => f.vline(r.trip_s, "trip"),
            None => f,
        }
    }

    /// The compressor's flow after the trip in the networks (the ideal check valve's run left out).
    pub(super) fn esd_compressor_flow(&self) -> Figure {
        let mut f = Figure::new(
            "esd_compressor_flow",
            "ESD on a network — the compressor's flow after the trip",
            "time (s)",
            "mass flow (kg/s)",
        );
        for (r, c) in self.esd.iter().zip([PURPLE, GREEN, BLUE, ORANGE, GREY]) {
            if r.file != ESD_IDEAL {
                f = f.add(
                    r.file.trim_end_matches(".toml"),
                    r.compressor.clone(),
                    c,
                    Kind::Solid,
                );
            }
        }
        self.with_trip(f).hline(0.0, "zero flow")
    }

    /// The flow through the check valve, ideal against slow.
    pub(super) fn esd_check_valve(&self) -> Figure {
        let mut f = Figure::new(
            "esd_check_valve",
            "ESD on a network — the flow through the check valve",
            "time (s)",
            "mass flow (kg/s)",
        );
        for (r, c) in self.esd.iter().zip([PURPLE, GREEN, BLUE, ORANGE, GREY]) {
            if r.file == ESD_IDEAL {
                f = f.add(
                    "the same with an ideal check valve",
                    r.check.clone(),
                    GREEN,
                    Kind::Solid,
                );
            } else if r.file == "esd_check_valve_slow.toml" {
                f = f.add(
                    "check valve closing in 1.5 s",
                    r.check.clone(),
                    c,
                    Kind::Solid,
                );
            }
        }
        self.with_trip(f).hline(0.0, "zero flow")
    }
}
