//! Lyapunov-equation benchmarks at n = 10, 50, 200, 500, and the certified region-of-attraction
//! estimate of a three-state system (figures in docs/PERFORMANCE.md).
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

/// The three-state cascade of examples/roa-3state.toml (P from A'P + PA = -I, c* = 1.7587).
fn roa_3state(c: &mut Criterion) {
    use lure_expr::Function;
    use lure_lyapunov::roa_n::{roa_n, QuadraticForm, DEFAULT_ROA_BOXES};
    let vars = ["x1", "x2", "x3"];
    let f: Vec<Function> =
        ["-x1 + x2", "-2*x2 + x3", "-x3 + x1^2"].iter().map(|s| Function::parse(s, &vars).unwrap()).collect();
    let refs: Vec<&Function> = f.iter().collect();
    let a = DMatrix::from_row_slice(3, 3, &[-1.0, 1.0, 0.0, 0.0, -2.0, 1.0, 0.0, 0.0, -1.0]);
    let window = [[-3.0, 3.0], [-3.0, 3.0], [-3.0, 5.0]];
    let mut g = c.benchmark_group("roa");
    g.sample_size(10);
    g.bench_function("3state", |b| {
        b.iter(|| roa_n(&refs, QuadraticForm::Lyapunov(&a), &window, DEFAULT_ROA_BOXES).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench, roa_3state);
criterion_main!(benches);
