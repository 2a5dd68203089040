//! Periodic-orbit benchmarks (figures in docs/PERFORMANCE.md).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use lure_lti::Tf;
use lure_nonlinearities::Element;

fn bench(c: &mut Criterion) {
    // Unstable cycles with dead time (examples/relay-deadzone-dead-time.toml,
    // examples/deadzone-dead-time.toml): the orbit plus its stability run.
    let fopdt = Tf::new(&[1.0], &[1.0, 1.0]).expect("valid").with_delay(1.0).expect("valid");
    let r3 = Element::relay(1.0, 0.2, 0.0).expect("valid");
    c.bench_function("orbit/three-level-relay-dead-time", |b| {
        b.iter(|| lure_orbit::delayed_three_level_conditions(black_box(&fopdt), &r3, 0.216699682, 2.028757838))
    });
    let integ = Tf::new(&[3.0], &[1.0, 1.0, 0.0]).expect("valid").with_delay(0.5).expect("valid");
    let dz = Element::deadzone(1.0, 0.5).expect("valid");
    let mut group = c.benchmark_group("orbit");
    group.sample_size(10);
    group.bench_function("harmonic-balance/deadzone-dead-time", |b| {
        b.iter(|| lure_orbit::harmonic_balance(black_box(&integ), &dz, 2.2270076, 1.3065424))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
