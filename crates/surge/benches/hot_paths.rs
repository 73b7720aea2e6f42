//! Hot functions: the model RHS, one DOPRI5 step, event location, the equilibrium, and the
//! workloads W1 (limit cycle) and W2 (MRAS loop). Run: `cargo bench -p surge`.

use divan::black_box;
use surge::analysis::{equilibrium, throttle_for};
use surge::control::Mras;
use surge::model::{Cubic, Greitzer};
use surge::ode::{Dopri5, Dopri5Options, Integrator, OdeSystem, find_root};
use surge::sim::{LoopConfig, StartPreset, simulate_loop};

fn main() {
    divan::main();
}

fn paper_model() -> Greitzer {
    let g = throttle_for(&Cubic::default(), 0.4).unwrap().g;
    Greitzer::new(Cubic::default(), 0.8, g).unwrap()
}

#[divan::bench]
fn greitzer_rhs(bencher: divan::Bencher) {
    let m = paper_model();
    let mut dy = [0.0; 2];
    bencher.bench_local(|| {
        m.rhs(0.0, black_box(&[0.41, 0.6746]), &mut dy);
        black_box(dy)
    });
}

#[divan::bench]
fn dopri5_one_step(bencher: divan::Bencher) {
    let m = paper_model();
    bencher
        .with_inputs(|| {
            Dopri5::new(
                &m,
                0.0,
                [0.41, 0.6746],
                1e9,
                Dopri5Options::tolerances(1e-6, 1e-9),
            )
            .unwrap()
        })
        .bench_local_refs(|s| *s.step(&m, 1e9).unwrap());
}

#[divan::bench]
fn event_root_on_interpolant(bencher: divan::Bencher) {
    let m = paper_model();
    let mut s = Dopri5::new(
        &m,
        0.0,
        [0.41, 0.6746],
        1e9,
        Dopri5Options::tolerances(1e-6, 1e-9),
    )
    .unwrap();
    // A step that crosses phi = 0.41 + something: find its root repeatedly.
    let seg = *s.step(&m, 1e9).unwrap();
    let level = 0.5 * (seg.y0[0] + seg.y1[0]);
    bencher.bench_local(|| {
        let f = |t: f64| seg.eval(t)[0] - level;
        black_box(find_root(&f, seg.t0, f(seg.t0), seg.t1, f(seg.t1), 1e-13))
    });
}

#[divan::bench]
fn equilibrium_from_throttle() -> f64 {
    equilibrium(&Cubic::default(), black_box(0.5)).unwrap().phi
}

#[divan::bench(sample_count = 20)]
fn w1_limit_cycle_t1000() -> f64 {
    let m = paper_model();
    Dopri5Options::tolerances(1e-6, 1e-9)
        .integrate(&m, 0.0, [0.41, 0.6746], 1000.0, &mut [], &mut |_| {})
        .unwrap()
        .y[0]
}

#[divan::bench(sample_count = 20)]
fn w2_mras_loop() -> f64 {
    let cfg = LoopConfig {
        start: StartPreset::Zero,
        ..LoopConfig::paper(0.35)
    };
    simulate_loop(&cfg, &Mras::new(1.0).unwrap())
        .unwrap()
        .metrics
        .final_y
}
