use surge::control::*;
use surge::sim::*;
fn main() {
    for d in [0.35, 0.45, 0.6] {
        for gamma in [0.0, 1.0, 5.0] {
            let cfg = LoopConfig::paper(d);
            let r = simulate_loop(&cfg, &Mras::new(gamma).unwrap()).unwrap();
            println!(
                "D={d} gamma={gamma} {:?} switches={} stats={:?}",
                r.metrics,
                r.switches.len(),
                r.stats
            );
        }
    }
    for aw in [
        AntiWindup::None,
        AntiWindup::Clamp,
        AntiWindup::BackCalculation,
    ] {
        let mut p = Pid::pid(10.0, 24.0, 1.0).unwrap();
        p.anti_windup = aw;
        for start in [StartPreset::Rest, StartPreset::Zero] {
            let cfg = LoopConfig {
                start,
                ..LoopConfig::paper(0.35)
            };
            let r = simulate_loop(&cfg, &p).unwrap();
            println!(
                "PID {aw:?} {start:?} min_y={} at {} below={} final={}",
                r.metrics.min_y,
                r.metrics.min_y_time,
                r.metrics.time_below_surge_line,
                r.metrics.final_y
            );
        }
    }
    let cfg = LoopConfig {
        start: StartPreset::Zero,
        ..LoopConfig::paper(0.35)
    };
    let r = simulate_loop(&cfg, &Mras::new(1.0).unwrap()).unwrap();
    println!("zero MRAS {:?}", r.metrics);
    let r = simulate_loop(&cfg, &Pid::pd(10.0, 0.7).unwrap()).unwrap();
    println!("zero PD {:?}", r.metrics);
    let cfg = LoopConfig::paper(0.35);
    let r = simulate_loop(&cfg, &Pid::pd(10.0, 0.7).unwrap()).unwrap();
    println!("rest PD {:?}", r.metrics);
}
