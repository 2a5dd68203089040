//! Lyapunov-equation benchmarks at n = 10, 50, 200, 500 (figures in docs/PERFORMANCE.md).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use lure_lyapunov::solve_continuous;
use nalgebra::DMatrix;

fn stable(n: usize) -> DMatrix<f64> {
    let mut s: u64 = 0x9E37_79B9_7F4A_7C15 ^ n as u64;
    let m = DMatrix::from_fn(n, n, |_, _| {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    });
    // Gershgorin shift: every eigenvalue has real part < -1.
    let shift = (0..n).map(|i| m.row(i).iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max) + 1.0;
    m - DMatrix::identity(n, n) * shift
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("lyap/continuous");
    g.sample_size(10);
    for n in [10usize, 50, 200, 500] {
        let a = stable(n);
        let q = DMatrix::identity(n, n);
        g.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| b.iter(|| solve_continuous(&a, &q)));
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
