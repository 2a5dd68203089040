//! Benchmarks of the linear-plant primitives.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use lure_lti::Tf;

fn bench(c: &mut Criterion) {
    let g = Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0]).expect("valid plant");
    c.bench_function("phase_crossovers/example3", |b| b.iter(|| black_box(&g).phase_crossovers(100.0)));
    let d = Tf::new(&[1.0], &[1.0, 1.0]).expect("valid plant").with_delay(1.0).expect("valid delay");
    c.bench_function("real_axis_crossings/delay", |b| b.iter(|| black_box(&d).real_axis_crossings(100.0)));
    let p = lure_lti::Poly::from_ascending((0..=20).map(|k| 1.0 / (k as f64 + 1.0)).collect());
    c.bench_function("roots/degree20", |b| b.iter(|| black_box(&p).roots()));
}

criterion_group!(benches, bench);
criterion_main!(benches);
