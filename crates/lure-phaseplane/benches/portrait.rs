//! A portrait of 1,000 damped-pendulum trajectories over t in [0, 20] at rtol 1e-8.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
use criterion::{criterion_group, criterion_main, Criterion};
use lure_phaseplane::{trajectory, ExprSystem, TrajectoryOptions, Window};
use rayon::prelude::*;

fn bench(c: &mut Criterion) {
    let sys = ExprSystem::parse("x2", "-x2 - 10*sin(x1)").expect("valid");
    let w = Window::new([-7.0, 7.0], [-6.0, 6.0]).expect("valid");
    let starts: Vec<[f64; 2]> =
        (0..1000).map(|k| [-6.0 + 12.0 * (k % 40) as f64 / 39.0, -5.0 + 10.0 * (k / 40) as f64 / 24.0]).collect();
    let opts = TrajectoryOptions {
        duration: 20.0,
        stop_at_window: false,
        samples_per_step: 1,
        ode: lure_ode::Options { rtol: 1e-8, atol: 1e-8, ..Default::default() },
        field_scale: 1.0,
        max_switches: 100_000,
    };
    let mut g = c.benchmark_group("portrait");
    g.sample_size(10);
    g.bench_function("pendulum/1000", |b| {
        b.iter(|| starts.par_iter().map(|&x0| trajectory(&sys, &w, 0.0, x0, &opts)).collect::<Result<Vec<_>, _>>())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
