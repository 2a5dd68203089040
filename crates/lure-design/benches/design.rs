//! Benchmarks of the design methods.
#![allow(missing_docs, clippy::unwrap_used)]

use criterion::{criterion_group, criterion_main, Criterion};
use lure_design::antiwindup::{Experiment, Pid};
use lure_design::autotune::{autotune, RelayTest};
use lure_design::compensate::compensate;
use lure_design::sliding::{SlidingMode, SlidingOptions, Surface};
use lure_lti::Tf;
use lure_nonlinearities::Element;
use lure_sim::switched::Actuator;

fn benches(c: &mut Criterion) {
    let g2 = Tf::new(&[1.0], &[1.0, 0.0, 0.0]).unwrap();
    let sm = SlidingMode::new(&g2, Surface::rate(2, 1.0).unwrap(), 1.0, None, Actuator::default()).unwrap();
    c.bench_function("sliding mode, Example 2 plant, 10 s", |b| {
        b.iter(|| {
            sm.simulate(&SlidingOptions { x0: vec![1.0, 0.0], t_end: 10.0, dt: None, disturbance: None }).unwrap()
        })
    });
    let fopdt = Tf::new(&[1.0], &[1.0, 1.0]).unwrap().with_delay(1.0).unwrap();
    c.bench_function("relay autotune, e^-s/(s+1), 40 periods", |b| {
        b.iter(|| autotune(&fopdt, &RelayTest { amplitude: 1.0, hysteresis: 0.0, t_end: None }).unwrap())
    });
    let ex = Experiment::new(
        &Tf::new(&[1.0], &[1.0, 0.0]).unwrap(),
        Pid { kp: 2.0, ti: 2.0, td: 0.0, n: 10.0 },
        (-0.3, 0.3),
        1.0,
        40.0,
    )
    .unwrap();
    c.bench_function("anti-windup, three rules, 1/s", |b| b.iter(|| ex.compare(None).unwrap()));
    let g3 = Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
    let sat = Element::saturation(1.0, 1.0).unwrap();
    let mut group = c.benchmark_group("slow");
    group.sample_size(10);
    group.bench_function("compensate Example 3 (search + 3 verifying simulations)", |b| {
        b.iter(|| compensate(&g3, &sat, 2.0).unwrap())
    });
    group.finish();
}

criterion_group!(design, benches);
criterion_main!(design);
