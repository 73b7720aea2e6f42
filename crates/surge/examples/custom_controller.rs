//! A controller of your own behind `Controller`: an integral controller with conditional
//! integration, on the paper's loop, checked against the crate's PID with the same gains.
//!
//! `cargo run -p surge --example custom_controller`

use surge::control::{AffineLaw, AntiWindup, Controller, LoopStart, Pid, Signals, ValveMode};
use surge::sim::{LoopConfig, simulate_loop};

/// `u = ki ∫ (r − y)`, the integral held while the valve is saturated the way it pushes.
#[derive(Clone)]
struct Integral {
    ki: f64,
}

impl Controller for Integral {
    fn name(&self) -> &'static str {
        "integral"
    }
    /// One state: the integral of the error.
    fn states(&self) -> usize {
        1
    }
    fn initial_state(&self, _start: &LoopStart, c: &mut [f64]) {
        // At rest the valve is at its minimum and the error is zero.
        c[0] = 0.0;
    }
    fn law(&self, _s: &Signals, c: &[f64]) -> AffineLaw {
        AffineLaw {
            offset: self.ki * c[0],
            slope: 0.0,
        }
    }
    fn derivatives(&self, s: &Signals, _ydot: f64, _u: f64, _c: &[f64], dc: &mut [f64]) {
        let e = s.r - s.y;
        let pushing_out =
            (s.mode == ValveMode::High && e > 0.0) || (s.mode == ValveMode::Low && e < 0.0);
        dc[0] = if pushing_out || s.frozen { 0.0 } else { e };
    }
}

fn main() -> surge::Result<()> {
    let cfg = LoopConfig {
        t_end: 60.0,
        ..LoopConfig::paper(0.35)
    };
    let mine = simulate_loop(&cfg, &Integral { ki: 0.5 })?;
    let pid = Pid {
        kp: 0.0,
        ki: 0.5,
        kd: 0.0,
        anti_windup: AntiWindup::Clamp,
        derivative_filter: None,
    };
    let theirs = simulate_loop(&cfg, &pid)?;
    println!(
        "your controller: final y = {:.9} (r = 0.55), min y = {:.6} at t = {:.3}; the crate's PID: final y = {:.9}",
        mine.metrics.final_y, mine.metrics.min_y, mine.metrics.min_y_time, theirs.metrics.final_y
    );
    assert!((mine.metrics.final_y - 0.55).abs() < 1e-4);
    assert!((mine.metrics.final_y - theirs.metrics.final_y).abs() < 1e-9);
    Ok(())
}
