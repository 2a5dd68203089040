//! Forced-response benchmarks: the describing-function response on 200 frequencies, and the
//! exact forced branch of a third-order loop continued through both folds.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
use criterion::{black_box, criterion_group, criterion_main, Criterion};

const SECOND: &str = "[plant]\nnum = [4.0]\nden = [1.0, 0.2, 1.0]\n[nonlinearity]\nkind = \"saturation\"\nslope = 1.0\nbreakpoint = 1.0\n";
/// $40/((s + 10)(s^2 + 0.2s + 1))$ with a unit saturation: exact folds at 1.3517 and 1.7237 rad/s for $R = 1$.
const THIRD: &str = "[plant]\nnum = [40.0]\nden = [1.0, 10.2, 3.0, 10.0]\n[nonlinearity]\nkind = \"saturation\"\nslope = 1.0\nbreakpoint = 1.0\n";

fn bench(c: &mut Criterion) {
    let second = lure::io::loop_text(SECOND, "second").unwrap();
    let g = second.plant.clone();
    let e = second.element.clone().unwrap();
    c.bench_function("forced/df/200", |b| {
        b.iter(|| lure::descfn::forced_response(black_box(&g), black_box(&e), 1.0, 0.5, 5.0, 200).unwrap())
    });
    let third = lure::io::loop_text(THIRD, "third").unwrap();
    let mut group = c.benchmark_group("forced/exact");
    group.sample_size(10);
    // Two grid points: the continuation from each end through both folds.
    group.bench_function("third-order/both-folds", |b| {
        b.iter(|| lure::forced(black_box(&third), 1.0, 0.5, 5.0, 2).unwrap())
    });
    group.bench_function("second-order/200", |b| {
        b.iter(|| lure::forced(black_box(&second), 1.0, 0.5, 5.0, 200).unwrap())
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
