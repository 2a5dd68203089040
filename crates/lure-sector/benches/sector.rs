//! A full sector analysis of a third-order plant (figures in docs/PERFORMANCE.md).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use lure_lti::Tf;
use lure_sector::{circle, hurwitz_sector, popov, SectorBounds};

fn bench(c: &mut Criterion) {
    let g = Tf::new(&[1.0], &[1.0, 3.0, 3.0, 1.0]).unwrap();
    let s = SectorBounds::new(0.0, 5.0).unwrap();
    c.bench_function("sector/full/third-order", |b| {
        b.iter(|| (circle(black_box(&g), s), popov(black_box(&g), s), hurwitz_sector(black_box(&g))))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
