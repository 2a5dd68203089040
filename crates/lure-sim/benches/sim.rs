//! Simulation benchmarks (figures in docs/PERFORMANCE.md).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use lure_lti::Tf;
use lure_nonlinearities::Element;
use lure_sim::{simulate, SimOptions};

fn bench(c: &mut Criterion) {
    let g = Tf::new(&[6.0], &[1.0, 3.0, 2.0, 0.0]).expect("valid");
    let relay = Element::relay(1.0, 0.0, 0.2).expect("valid");
    let opts = SimOptions { t_end: 60.0, dt: Some(0.05), ..Default::default() };
    c.bench_function("simulate/example4/60s", |b| b.iter(|| simulate(black_box(&g), black_box(&relay), &opts)));
}

criterion_group!(benches, bench);
criterion_main!(benches);
