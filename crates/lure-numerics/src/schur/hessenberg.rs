//! Blocked Householder reduction to upper Hessenberg form, $A = Q H Q^T$ (the scheme of
//! LAPACK's `xGEHRD`/`xLAHR2`: Quintana-Ortí and van de Geijn, "Improving the performance of
//! reduction to Hessenberg form", ACM TOMS 32(2), 2006).
//!
//! A panel of `NB` columns is reduced with the right-hand transformations held back as
//! $A \leftarrow A - YV^T$, $Y = AVT$ (the compact WY form $I - VTV^T$ of the panel's
//! reflectors); the trailing matrix then receives both sides by matrix products. Only the
//! product of the trailing matrix with each new reflector remains a matrix–vector product.

use super::{larfg, reflect_left, reflect_right};
use nalgebra::{DMatrix, DVector};

/// Panel width.
const NB: usize = 32;

/// One panel's reflectors: `v` (rows `p+1..n`, unit lower trapezoidal) and `t` (upper
/// triangular), $I - VTV^T$.
struct Panel {
    p: usize,
    v: DMatrix<f64>,
    t: DMatrix<f64>,
}

/// $(Q, H)$ with $A = QHQ^T$, $Q$ orthogonal, $H$ upper Hessenberg (zeros below the
/// subdiagonal).
pub(super) fn hessenberg(a: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = a.nrows();
    let mut h = a.clone();
    let mut panels = Vec::new();
    let mut p = 0;
    while p + 2 < n {
        let nb = NB.min(n - 2 - p);
        panels.push(reduce_panel(&mut h, p, nb));
        p += nb;
    }
    // Q = Q_0 Q_1 ... accumulated from the last panel back.
    let mut q = DMatrix::identity(n, n);
    for panel in panels.iter().rev() {
        let m = n - panel.p - 1;
        let mut sub = q.view_mut((panel.p + 1, panel.p + 1), (m, m));
        apply_block_left(&mut sub, &panel.v, &panel.t, false);
    }
    (q, h)
}

/// $C \leftarrow (I - VT^{(T)}V^T)C$ with $T$ transposed when `transpose`.
fn apply_block_left(c: &mut nalgebra::DMatrixViewMut<'_, f64>, v: &DMatrix<f64>, t: &DMatrix<f64>, transpose: bool) {
    let vt = v.transpose();
    let w = &vt * &*c;
    let w = if transpose { t.transpose() * w } else { t * w };
    c.gemm(-1.0, v, &w, 1.0);
}

/// Reduces columns `p..p+nb` of `h` and applies the panel's transformation to the rest.
fn reduce_panel(h: &mut DMatrix<f64>, p: usize, nb: usize) -> Panel {
    let n = h.nrows();
    let m = n - p - 1; // rows p+1..n
    let mut v = DMatrix::zeros(m, nb);
    let mut t = DMatrix::zeros(nb, nb);
    // Rows p+1..n of Y = A V T during the panel; rows 0..=p afterwards.
    let mut y = DMatrix::zeros(m, nb);
    let mut w = DVector::zeros(nb);
    for i in 0..nb {
        let c = p + i;
        if i > 0 {
            // The held-back right transformations of this column: b -= Y V[c, :]^T.
            let vrow = v.view((i - 1, 0), (1, i)).transpose();
            let mut b = h.view_mut((p + 1, c), (m, 1));
            b.gemm(-1.0, &y.columns(0, i), &vrow, 1.0);
            // The left transformations: b -= V T^T V^T b.
            let vi = v.columns(0, i);
            let mut wi = w.rows_mut(0, i);
            wi.gemv_tr(1.0, &vi, &b.column(0), 0.0);
            let tt = t.view((0, 0), (i, i));
            let tw = tt.tr_mul(&wi);
            b.column_mut(0).gemv(-1.0, &vi, &tw, 1.0);
        }
        // The reflector annihilating rows c+2.. of column c.
        let len = n - c - 1;
        let mut x: Vec<f64> = (c + 2..n).map(|r| h[(r, c)]).collect();
        let (beta, tau) = larfg(h[(c + 1, c)], &mut x);
        h[(c + 1, c)] = beta;
        for r in c + 2..n {
            h[(r, c)] = 0.0;
        }
        // v: rows c+1..n of the full height, i.e. rows i..m of the panel's V.
        v[(i, i)] = 1.0;
        for (k, &xk) in x.iter().enumerate() {
            v[(i + 1 + k, i)] = xk;
        }
        let vi = v.view((i, i), (len, 1)).clone_owned();
        // y_i = tau (A v - Y (V^T v)) on rows p+1..n (A's columns c+1.. are still untouched).
        let mut yi = DVector::zeros(m);
        yi.gemv(1.0, &h.view((p + 1, c + 1), (m, len)), &vi.column(0), 0.0);
        if i > 0 {
            let mut wi = w.rows_mut(0, i);
            wi.gemv_tr(1.0, &v.view((i, 0), (len, i)), &vi.column(0), 0.0);
            yi.gemv(-1.0, &y.columns(0, i), &wi, 1.0);
            // T[0..i, i] = -tau T[0..i, 0..i] w.
            let tw = t.view((0, 0), (i, i)) * &wi;
            for r in 0..i {
                t[(r, i)] = -tau * tw[r];
            }
        }
        t[(i, i)] = tau;
        yi *= tau;
        y.set_column(i, &yi);
    }
    // Rows 0..=p of Y: A[0..=p, p+1..n] V T (those rows of A are untouched by the panel).
    let ytop = (h.view((0, p + 1), (p + 1, m)) * &v) * &t;
    let vt = v.transpose();
    // Right transformation of the panel's own columns in rows 0..=p.
    if nb > 1 {
        let mut top = h.view_mut((0, p + 1), (p + 1, nb - 1));
        top.gemm(-1.0, &ytop, &vt.view((0, 0), (nb, nb - 1)), 1.0);
    }
    // Trailing columns: right (all rows), then left (rows p+1..n).
    let nt = n - p - nb;
    if nt > 0 {
        let c0 = p + nb;
        let vtail = vt.view((0, nb - 1), (nb, nt));
        {
            let mut top = h.view_mut((0, c0), (p + 1, nt));
            top.gemm(-1.0, &ytop, &vtail, 1.0);
        }
        {
            let mut bottom = h.view_mut((p + 1, c0), (m, nt));
            bottom.gemm(-1.0, &y, &vtail, 1.0);
        }
        let mut trailing = h.view_mut((p + 1, c0), (m, nt));
        apply_block_left(&mut trailing, &v, &t, true);
    }
    Panel { p, v, t }
}

/// Householder reduction of the leading `ns` rows and columns of `t` to Hessenberg form (the
/// trailing columns of those rows transformed too), accumulated into the columns of `v`
/// (the whole matrix with `ns = n` and `v = I`; LAPACK's `xGEHD2`).
pub(super) fn unblocked(t: &mut DMatrix<f64>, v: &mut DMatrix<f64>, ns: usize) {
    let jw = t.nrows();
    for c in 0..ns.saturating_sub(2) {
        let mut w: Vec<f64> = (c + 1..ns).map(|i| t[(i, c)]).collect();
        let (beta, tau) = larfg(w[0], &mut w[1..]);
        w[0] = 1.0;
        t[(c + 1, c)] = beta;
        for i in c + 2..ns {
            t[(i, c)] = 0.0;
        }
        reflect_left(t, c + 1, c + 1..jw, &w, tau);
        reflect_right(t, 0..ns, c + 1, &w, tau);
        reflect_right(v, 0..jw, c + 1, &w, tau);
    }
}
