//! Nullclines and isoclines by contouring on a grid (marching squares with linear
//! interpolation, each crossing refined by bisection on the edge).

use crate::system::{Field, Window};

/// Segments of the curve $g(x) = 0$ on an $n \times n$ grid of the window.
pub fn contour(g: &dyn Fn([f64; 2]) -> f64, w: &Window, n: usize) -> Vec<[[f64; 2]; 2]> {
    let n = n.max(2);
    let px = |i: usize, j: usize| {
        [w.x1[0] + (w.x1[1] - w.x1[0]) * i as f64 / n as f64, w.x2[0] + (w.x2[1] - w.x2[0]) * j as f64 / n as f64]
    };
    let vals: Vec<Vec<f64>> = (0..=n).map(|i| (0..=n).map(|j| g(px(i, j))).collect()).collect();
    // Bisection refinement of the crossing on the edge (30 halvings); `None` when the sign change
    // is a jump of a discontinuous function (sgn) rather than a zero.
    let edge = |a: [f64; 2], fa: f64, b: [f64; 2], fb: f64| -> Option<[f64; 2]> {
        let (mut lo, mut hi, mut flo) = (a, b, fa);
        for _ in 0..30 {
            let m = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
            let fm = g(m);
            if (fm < 0.0) == (flo < 0.0) {
                lo = m;
                flo = fm;
            } else {
                hi = m;
            }
        }
        let p = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
        let (gl, gh) = (g(lo), g(hi));
        ((gl - gh).abs() <= 1e-3 * (fa.abs() + fb.abs())).then_some(p)
    };
    let mut segs = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let c = [px(i, j), px(i + 1, j), px(i + 1, j + 1), px(i, j + 1)];
            let v = [vals[i][j], vals[i + 1][j], vals[i + 1][j + 1], vals[i][j + 1]];
            if v.iter().any(|x| !x.is_finite()) {
                continue;
            }
            let mut cross = Vec::new();
            for k in 0..4 {
                let (a, b) = (k, (k + 1) % 4);
                if (v[a] < 0.0) != (v[b] < 0.0) {
                    if let Some(p) = edge(c[a], v[a], c[b], v[b]) {
                        cross.push(p);
                    }
                }
            }
            if cross.len() == 2 {
                segs.push([cross[0], cross[1]]);
            } else if cross.len() == 4 {
                segs.push([cross[0], cross[1]]);
                segs.push([cross[2], cross[3]]);
            }
        }
    }
    segs
}

/// The $\dot x_1 = 0$ and $\dot x_2 = 0$ nullclines.
pub fn nullclines(sys: &dyn Field, w: &Window, n: usize) -> [Vec<[[f64; 2]; 2]>; 2] {
    [contour(&|x| sys.f(0.0, x)[0], w, n), contour(&|x| sys.f(0.0, x)[1], w, n)]
}

/// The isocline of slope $m$: the curve $f_2 = m f_1$ where trajectories have $dx_2/dx_1 = m$.
pub fn isocline(sys: &dyn Field, w: &Window, m: f64, n: usize) -> Vec<[[f64; 2]; 2]> {
    contour(
        &|x| {
            let f = sys.f(0.0, x);
            f[1] - m * f[0]
        },
        w,
        n,
    )
}

/// The vector field on an $n \times n$ grid of cell centres: `(point, f(point))`.
pub fn vector_field(sys: &dyn Field, w: &Window, n: usize) -> Vec<([f64; 2], [f64; 2])> {
    w.grid(n.max(1)).into_iter().map(|p| (p, sys.f(0.0, p))).collect()
}
