//! Benchmarks: certified equilibria of a 4-state polynomial system in a box, and the
//! linearisation (with controllability, observability, Eising distances and the transfer
//! function) of a 10-state system.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use lure_system::{EquilibriumOptions, System, SystemSpec, Window};

fn bench(c: &mut Criterion) {
    // Eight equilibria (x1 = ±1, x2 = ±sqrt(x1 + 3), x3 = x1 x2, x4 = ±sqrt(1 + x3^2)).
    let poly = System::parse(&["x1^2 - 1", "x2^2 - x1 - 3", "x3 - x1*x2", "x4^2 - x3^2 - 1"]).unwrap();
    let window = Window::cube(4, -6.0, 6.5).unwrap();
    let opts = EquilibriumOptions::default();
    c.bench_function("equilibria/4-state polynomial", |b| {
        b.iter(|| black_box(&poly).equilibria(black_box(&window), &opts).unwrap())
    });

    // A chain of five nonlinear oscillators (10 states), force on the first mass, position of
    // the last measured.
    let mut states = Vec::new();
    for k in 0..5 {
        let (q, v) = (2 * k + 1, 2 * k + 2);
        states.push(format!("x{v}"));
        let left = if k > 0 { format!(" + (x{} - x{q})", q - 2) } else { String::new() };
        let right = if k < 4 { format!(" + (x{} - x{q})", q + 2) } else { String::new() };
        let force = if k == 0 { " + u1" } else { "" };
        states.push(format!("-x{q} - 0.1*x{v} - x{q}^3{left}{right}{force}"));
    }
    let refs: Vec<&str> = states.iter().map(|s| s.as_str()).collect();
    let chain =
        System::new(&SystemSpec { states: &refs, inputs: &[0.0], outputs: &["x9"], ..Default::default() }).unwrap();
    let x = [0.1, 0.0, -0.2, 0.0, 0.3, 0.0, 0.0, 0.0, 0.1, 0.0];
    c.bench_function("linearise/10-state chain", |b| {
        b.iter(|| black_box(&chain).linearise(black_box(&x), None).unwrap())
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
