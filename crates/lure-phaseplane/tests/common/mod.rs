//! Independent reference computations for the phase-plane tests (no lure code).
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure_phaseplane::{Equilibria, Window};

pub fn w(a: [f64; 2], b: [f64; 2]) -> Window {
    Window::new(a, b).unwrap()
}

/// The complete elliptic integral of the first kind $K(k)$ (modulus $k$) by the
/// arithmetic-geometric mean: $K = \pi / (2\,\mathrm{AGM}(1, \sqrt{1 - k^2}))$.
pub fn ellipk(k: f64) -> f64 {
    let (mut a, mut b) = (1.0f64, (1.0 - k * k).sqrt());
    for _ in 0..60 {
        let (an, bn) = (0.5 * (a + b), (a * b).sqrt());
        a = an;
        b = bn;
        if (a - b).abs() <= 1e-16 * a {
            break;
        }
    }
    std::f64::consts::PI / (2.0 * a)
}

fn rk4(f: &dyn Fn([f64; 2]) -> [f64; 2], x: [f64; 2], h: f64) -> [f64; 2] {
    let add = |a: [f64; 2], b: [f64; 2], s: f64| [a[0] + s * b[0], a[1] + s * b[1]];
    let k1 = f(x);
    let k2 = f(add(x, k1, h / 2.0));
    let k3 = f(add(x, k2, h / 2.0));
    let k4 = f(add(x, k3, h));
    [
        x[0] + h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
        x[1] + h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
    ]
}

/// The period of the closed orbit through `x0` by the classical fixed-step Runge–Kutta method
/// (step `h`): the time to the next crossing of the line $x_2 = x_{0,2}$ in the direction of
/// $f_2(x_0)$ (which must not vanish), the last step cut by bisection on the step length.
pub fn rk4_period(f: &dyn Fn([f64; 2]) -> [f64; 2], x0: [f64; 2], h: f64, t_max: f64) -> f64 {
    let s = f(x0)[1].signum();
    assert!(s != 0.0);
    let g = |x: [f64; 2]| s * (x[1] - x0[1]);
    let mut x = rk4(f, x0, h);
    let mut t = h;
    let mut left = false;
    while t < t_max {
        let xn = rk4(f, x, h);
        if g(x) < 0.0 {
            left = true;
        }
        if left && g(x) < 0.0 && g(xn) >= 0.0 {
            let (mut lo, mut hi) = (0.0, h);
            for _ in 0..60 {
                let m = 0.5 * (lo + hi);
                if g(rk4(f, x, m)) < 0.0 {
                    lo = m;
                } else {
                    hi = m;
                }
            }
            return t + 0.5 * (lo + hi);
        }
        x = xn;
        t += h;
    }
    panic!("no return within {t_max}");
}

/// No two listed equilibria are closer than `d` in window coordinates.
pub fn assert_each_once(eq: &Equilibria, win: &Window, d: f64) {
    for (i, a) in eq.points.iter().enumerate() {
        for b in &eq.points[i + 1..] {
            assert!(win.unit_dist(a.x, b.x) > d, "listed twice: {:?} and {:?}", a.x, b.x);
        }
    }
}
