//! Describing-function benchmarks (figures in docs/PERFORMANCE.md).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use lure_descfn::{describing_function, predict, Method};
use lure_lti::Tf;
use lure_nonlinearities::Element;

fn bench(c: &mut Criterion) {
    let sat = Element::saturation(1.0, 1.0).expect("valid");
    let amps: Vec<f64> = (0..10_000).map(|k| 1.0 + 9.0 * k as f64 / 9_999.0).collect();
    c.bench_function("df/saturation/numeric/10k", |b| {
        b.iter(|| lure_descfn::sweep(black_box(&sat), &amps, Method::Numeric))
    });
    c.bench_function("df/saturation/numeric/10k/serial", |b| {
        b.iter(|| {
            amps.iter()
                .map(|&a| describing_function(black_box(&sat), a, Method::Numeric))
                .collect::<Result<Vec<_>, _>>()
        })
    });
    c.bench_function("df/saturation/analytic/10k", |b| {
        b.iter(|| {
            amps.iter()
                .map(|&a| describing_function(black_box(&sat), a, Method::Analytic))
                .collect::<Result<Vec<_>, _>>()
        })
    });
    let g3 = Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0]).expect("valid");
    c.bench_function("predict/example3", |b| b.iter(|| predict(black_box(&g3), black_box(&sat))));
    let g4 = Tf::new(&[6.0], &[1.0, 3.0, 2.0, 0.0]).expect("valid");
    let relay = Element::relay(1.0, 0.0, 0.2).expect("valid");
    c.bench_function("predict/example4", |b| b.iter(|| predict(black_box(&g4), black_box(&relay))));
    // A 200-frequency forced response with two jumps (saturation before 4/(s^2 + 0.2 s + 1)).
    let gf = Tf::new(&[4.0], &[1.0, 0.2, 1.0]).expect("valid");
    c.bench_function("forced/saturation/200", |b| {
        b.iter(|| lure_descfn::forced_response(black_box(&gf), black_box(&sat), 1.0, 0.5, 4.0, 200))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
