//! Aggressive early deflation (LAPACK's `xLAQR3`) and the reordering of a real Schur form by
//! swapping adjacent diagonal blocks (`xTREXC`, `xLAEXC`; Bai and Demmel, "On swapping diagonal
//! blocks in real Schur form", Linear Algebra Appl. 186, 1993).

use super::{
    lahqr::lahqr, lanv2, larfg, lartg, multiply_block_left, multiply_block_right, reflect_left, reflect_right,
    rot_cols, rot_rows, standardize_block,
};
use nalgebra::DMatrix;

/// Aggressive early deflation on the trailing window of order `nw` of the active block
/// `ktop..=kbot` of `h`: the window's Schur form, the eigenvalues whose spike entries are
/// negligible deflated, the rest returned as shifts in `wr`/`wi` just above the deflated ones.
/// Returns (number of shifts, number deflated).
#[allow(clippy::too_many_arguments)]
pub(super) fn aed(
    ktop: usize,
    kbot: usize,
    nw: usize,
    h: &mut DMatrix<f64>,
    z: &mut DMatrix<f64>,
    wr: &mut [f64],
    wi: &mut [f64],
) -> (usize, usize) {
    let n = h.nrows();
    let ulp = f64::EPSILON;
    let smlnum = f64::MIN_POSITIVE * (n as f64 / ulp);
    let jw = nw.min(kbot - ktop + 1);
    let kwtop = kbot + 1 - jw;
    let mut s = if kwtop == ktop { 0.0 } else { h[(kwtop, kwtop - 1)] };
    if kbot == kwtop {
        // A 1x1 window.
        wr[kwtop] = h[(kwtop, kwtop)];
        wi[kwtop] = 0.0;
        if s.abs() <= smlnum.max(ulp * h[(kwtop, kwtop)].abs()) {
            if kwtop > ktop {
                h[(kwtop, kwtop - 1)] = 0.0;
            }
            return (0, 1);
        }
        return (1, 0);
    }
    // The window's Schur form T = V^T H_w V.
    let mut t = DMatrix::zeros(jw, jw);
    for j in 0..jw {
        for i in 0..=(j + 1).min(jw - 1) {
            t[(i, j)] = h[(kwtop + i, kwtop + j)];
        }
    }
    let mut v = DMatrix::identity(jw, jw);
    let infqr = match lahqr(true, &mut t, 0, jw - 1, &mut wr[kwtop..=kbot], &mut wi[kwtop..=kbot], Some(&mut v)) {
        Ok(()) => 0,
        Err(first) => first,
    };
    for j in 0..jw.saturating_sub(3) {
        t[(j + 2, j)] = 0.0;
        t[(j + 3, j)] = 0.0;
    }
    if jw > 2 {
        t[(jw - 1, jw - 3)] = 0.0;
    }
    // Deflation detection: test the spike at the bottom block; move undeflatable blocks up.
    let mut ns = jw;
    let mut ilst = infqr;
    while ilst < ns {
        let bulge = ns > 1 && t[(ns - 1, ns - 2)] != 0.0;
        if !bulge {
            let mut size = t[(ns - 1, ns - 1)].abs();
            if size == 0.0 {
                size = s.abs();
            }
            if (s * v[(0, ns - 1)]).abs() <= smlnum.max(ulp * size) {
                ns -= 1;
            } else {
                trexc(&mut t, &mut v, ns - 1, &mut ilst);
                ilst += 1;
            }
        } else {
            let mut size =
                t[(ns - 1, ns - 1)].abs() + t[(ns - 1, ns - 2)].abs().sqrt() * t[(ns - 2, ns - 1)].abs().sqrt();
            if size == 0.0 {
                size = s.abs();
            }
            if (s * v[(0, ns - 1)]).abs().max((s * v[(0, ns - 2)]).abs()) <= smlnum.max(ulp * size) {
                ns -= 2;
            } else {
                trexc(&mut t, &mut v, ns - 1, &mut ilst);
                ilst += 2;
            }
        }
    }
    if ns == 0 {
        s = 0.0;
    }
    if ns < jw {
        sort_blocks(&mut t, &mut v, infqr, ns);
    }
    // The eigenvalues of the window, from its blocks.
    let mut i = jw as isize - 1;
    while i >= infqr as isize {
        let iu = i as usize;
        if iu == infqr || t[(iu, iu - 1)] == 0.0 {
            wr[kwtop + iu] = t[(iu, iu)];
            wi[kwtop + iu] = 0.0;
            i -= 1;
        } else {
            let r = lanv2(t[(iu - 1, iu - 1)], t[(iu - 1, iu)], t[(iu, iu - 1)], t[(iu, iu)]);
            (wr[kwtop + iu - 1], wi[kwtop + iu - 1], wr[kwtop + iu], wi[kwtop + iu]) = (r.rt1r, r.rt1i, r.rt2r, r.rt2i);
            i -= 2;
        }
    }
    if ns < jw || s == 0.0 {
        if ns > 1 && s != 0.0 {
            // Reflect the spike onto e1 and return the undeflated part to Hessenberg form.
            let mut w: Vec<f64> = (0..ns).map(|j| v[(0, j)]).collect();
            let (_, tau) = larfg(w[0], &mut w[1..]);
            w[0] = 1.0;
            for j in 0..jw {
                for i in j + 2..jw {
                    t[(i, j)] = 0.0;
                }
            }
            reflect_left(&mut t, 0, 0..jw, &w, tau);
            reflect_right(&mut t, 0..ns, 0, &w, tau);
            reflect_right(&mut v, 0..jw, 0, &w, tau);
            super::hessenberg::unblocked(&mut t, &mut v, ns);
        }
        if kwtop > 0 {
            h[(kwtop, kwtop - 1)] = s * v[(0, 0)];
        }
        for j in 0..jw {
            for i in 0..=(j + 1).min(jw - 1) {
                h[(kwtop + i, kwtop + j)] = t[(i, j)];
            }
        }
        // The window's transformation applied to the rest of H and to Z by matrix products.
        multiply_block_right(h, &v, 0, kwtop, kwtop);
        multiply_block_left(h, &v.transpose(), kwtop, kbot + 1, n - kbot - 1);
        let nz = z.nrows();
        multiply_block_right(z, &v, 0, kwtop, nz);
    }
    let nd = jw - ns;
    (ns - infqr, nd)
}

/// Bubble sort of the diagonal blocks `from..ns` of `t` by decreasing magnitude (helps the
/// accuracy on graded matrices; tolerates rejected swaps).
fn sort_blocks(t: &mut DMatrix<f64>, v: &mut DMatrix<f64>, from: usize, ns: usize) {
    let size = |t: &DMatrix<f64>, i: usize, single: bool| {
        if single {
            t[(i, i)].abs()
        } else {
            t[(i, i)].abs() + t[(i + 1, i)].abs().sqrt() * t[(i, i + 1)].abs().sqrt()
        }
    };
    let mut sorted = false;
    let mut i = ns as isize;
    let mut passes = 0;
    while !sorted && passes <= ns * ns + 1 {
        passes += 1;
        sorted = true;
        let kend = i - 1;
        i = from as isize;
        let mut k = if i == ns as isize - 1 || t[(i as usize + 1, i as usize)] == 0.0 { i + 1 } else { i + 2 };
        while k <= kend {
            let (iu, ku) = (i as usize, k as usize);
            let evi = size(t, iu, k == i + 1);
            let evk = size(t, ku, k == kend || t[(ku + 1, ku)] == 0.0);
            if evi >= evk {
                i = k;
            } else {
                sorted = false;
                let mut to = ku;
                i = if trexc(t, v, iu, &mut to) { to as isize } else { k };
            }
            let iu = i as usize;
            k = if i == kend || t[(iu + 1, iu)] == 0.0 { i + 1 } else { i + 2 };
        }
    }
}

/// Moves the diagonal block of `t` starting at (or containing) row `ifst` to row `ilst` by
/// swaps of adjacent blocks, accumulating into `q`. On return `ilst` is the block's final first
/// row; `false` if a swap was rejected as too ill-conditioned (the block stops there).
pub(super) fn trexc(t: &mut DMatrix<f64>, q: &mut DMatrix<f64>, ifst: usize, ilst: &mut usize) -> bool {
    let n = t.nrows();
    let mut ifst = ifst;
    if ifst > 0 && t[(ifst, ifst - 1)] != 0.0 {
        ifst -= 1;
    }
    let mut nbf = if ifst + 1 < n && t[(ifst + 1, ifst)] != 0.0 { 2 } else { 1 };
    if *ilst > 0 && t[(*ilst, *ilst - 1)] != 0.0 {
        *ilst -= 1;
    }
    let nbl = if *ilst + 1 < n && t[(*ilst + 1, *ilst)] != 0.0 { 2 } else { 1 };
    if ifst == *ilst {
        return true;
    }
    let mut here = ifst;
    if ifst < *ilst {
        if nbf == 2 && nbl == 1 {
            *ilst -= 1;
        }
        if nbf == 1 && nbl == 2 {
            *ilst += 1;
        }
        while here < *ilst {
            if nbf != 3 {
                let mut nbnext = 1;
                if here + nbf + 1 < n && t[(here + nbf + 1, here + nbf)] != 0.0 {
                    nbnext = 2;
                }
                if !laexc(t, q, here, nbf, nbnext) {
                    *ilst = here;
                    return false;
                }
                here += nbnext;
                if nbf == 2 && t[(here + 1, here)] == 0.0 {
                    nbf = 3;
                }
            } else {
                // A split 2x2 block: two 1x1 blocks moved one by one.
                let mut nbnext = 1;
                if here + 3 < n && t[(here + 3, here + 2)] != 0.0 {
                    nbnext = 2;
                }
                if !laexc(t, q, here + 1, 1, nbnext) {
                    *ilst = here;
                    return false;
                }
                if nbnext == 1 {
                    laexc(t, q, here, 1, 1);
                    here += 1;
                } else {
                    if t[(here + 2, here + 1)] == 0.0 {
                        nbnext = 1;
                    }
                    if nbnext == 2 {
                        if !laexc(t, q, here, 1, 2) {
                            *ilst = here;
                            return false;
                        }
                    } else {
                        laexc(t, q, here, 1, 1);
                        laexc(t, q, here + 1, 1, 1);
                    }
                    here += 2;
                }
            }
        }
    } else {
        while here > *ilst {
            if nbf != 3 {
                let mut nbnext = 1;
                if here >= 2 && t[(here - 1, here - 2)] != 0.0 {
                    nbnext = 2;
                }
                if !laexc(t, q, here - nbnext, nbnext, nbf) {
                    *ilst = here;
                    return false;
                }
                here -= nbnext;
                if nbf == 2 && t[(here + 1, here)] == 0.0 {
                    nbf = 3;
                }
            } else {
                let mut nbnext = 1;
                if here >= 2 && t[(here - 1, here - 2)] != 0.0 {
                    nbnext = 2;
                }
                if !laexc(t, q, here - nbnext, nbnext, 1) {
                    *ilst = here;
                    return false;
                }
                if nbnext == 1 {
                    laexc(t, q, here, 1, 1);
                    here -= 1;
                } else {
                    if t[(here, here - 1)] == 0.0 {
                        nbnext = 1;
                    }
                    if nbnext == 2 {
                        if !laexc(t, q, here - 1, 2, 1) {
                            *ilst = here;
                            return false;
                        }
                    } else {
                        laexc(t, q, here, 1, 1);
                        laexc(t, q, here - 1, 1, 1);
                    }
                    here -= 2;
                }
            }
        }
    }
    *ilst = here;
    true
}

/// Swaps the adjacent diagonal blocks of orders `n1` and `n2` starting at row `j1` of `t`
/// (accumulated into `q`); `false` (and `t` untouched) if the swap would be inaccurate.
fn laexc(t: &mut DMatrix<f64>, q: &mut DMatrix<f64>, j1: usize, n1: usize, n2: usize) -> bool {
    let n = t.nrows();
    let nq = q.nrows();
    if n1 == 0 || n2 == 0 || j1 + n1 >= n {
        return true;
    }
    let (j2, j3, j4) = (j1 + 1, j1 + 2, j1 + 3);
    if n1 == 1 && n2 == 1 {
        let (t11, t22) = (t[(j1, j1)], t[(j2, j2)]);
        let (cs, sn) = lartg(t[(j1, j2)], t22 - t11);
        if j3 < n {
            rot_rows(t, j1, j2, j3..n, cs, sn);
        }
        rot_cols(t, j1, j2, 0..j1, cs, sn);
        t[(j1, j1)] = t22;
        t[(j2, j2)] = t11;
        rot_cols(q, j1, j2, 0..nq, cs, sn);
        return true;
    }
    let nd = n1 + n2;
    let mut d = DMatrix::from_fn(nd, nd, |i, j| t[(j1 + i, j1 + j)]);
    let dnorm = d.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let eps = f64::EPSILON;
    let smlnum = f64::MIN_POSITIVE / eps;
    let thresh = (10.0 * eps * dnorm).max(smlnum);
    let x = small_sylvester(&d, n1, n2);
    let scale = 1.0;
    match (n1, n2) {
        (1, 2) => {
            let mut u = [scale, x[(0, 0)], x[(0, 1)]];
            let (_, tau) = {
                let (head, last) = u.split_at_mut(2);
                let r = larfg(last[0], head);
                last[0] = 1.0;
                r
            };
            let t11 = t[(j1, j1)];
            reflect_left(&mut d, 0, 0..3, &u, tau);
            reflect_right(&mut d, 0..3, 0, &u, tau);
            if d[(2, 0)].abs().max(d[(2, 1)].abs()).max((d[(2, 2)] - t11).abs()) > thresh {
                return false;
            }
            reflect_left(t, j1, j1..n, &u, tau);
            reflect_right(t, 0..j2 + 1, j1, &u, tau);
            t[(j3, j1)] = 0.0;
            t[(j3, j2)] = 0.0;
            t[(j3, j3)] = t11;
            reflect_right(q, 0..nq, j1, &u, tau);
        }
        (2, 1) => {
            let mut u = [-x[(0, 0)], -x[(1, 0)], scale];
            let (_, tau) = larfg(u[0], &mut u[1..]);
            u[0] = 1.0;
            let t33 = t[(j3, j3)];
            reflect_left(&mut d, 0, 0..3, &u, tau);
            reflect_right(&mut d, 0..3, 0, &u, tau);
            if d[(1, 0)].abs().max(d[(2, 0)].abs()).max((d[(0, 0)] - t33).abs()) > thresh {
                return false;
            }
            reflect_right(t, 0..j3 + 1, j1, &u, tau);
            reflect_left(t, j1, j2..n, &u, tau);
            t[(j1, j1)] = t33;
            t[(j2, j1)] = 0.0;
            t[(j3, j1)] = 0.0;
            reflect_right(q, 0..nq, j1, &u, tau);
        }
        _ => {
            let mut u1 = [-x[(0, 0)], -x[(1, 0)], scale];
            let (_, tau1) = larfg(u1[0], &mut u1[1..]);
            u1[0] = 1.0;
            let temp = -tau1 * (x[(0, 1)] + u1[1] * x[(1, 1)]);
            let mut u2 = [-temp * u1[1] - x[(1, 1)], -temp * u1[2], scale];
            let (_, tau2) = larfg(u2[0], &mut u2[1..]);
            u2[0] = 1.0;
            reflect_left(&mut d, 0, 0..4, &u1, tau1);
            reflect_right(&mut d, 0..4, 0, &u1, tau1);
            reflect_left(&mut d, 1, 0..4, &u2, tau2);
            reflect_right(&mut d, 0..4, 1, &u2, tau2);
            if d[(2, 0)].abs().max(d[(2, 1)].abs()).max(d[(3, 0)].abs()).max(d[(3, 1)].abs()) > thresh {
                return false;
            }
            reflect_left(t, j1, j1..n, &u1, tau1);
            reflect_right(t, 0..j4 + 1, j1, &u1, tau1);
            reflect_left(t, j2, j1..n, &u2, tau2);
            reflect_right(t, 0..j4 + 1, j2, &u2, tau2);
            t[(j3, j1)] = 0.0;
            t[(j3, j2)] = 0.0;
            t[(j4, j1)] = 0.0;
            t[(j4, j2)] = 0.0;
            reflect_right(q, 0..nq, j1, &u1, tau1);
            reflect_right(q, 0..nq, j2, &u2, tau2);
        }
    }
    if n2 == 2 {
        standardize_block(t, j1, 0, n, Some(q));
    }
    if n1 == 2 {
        standardize_block(t, j1 + n2, 0, n, Some(q));
    }
    true
}

/// $X$ ($n_1\times n_2$, $n_1, n_2 \le 2$) with $T_{11}X - XT_{22} = T_{12}$ for the blocks of
/// `d` (LAPACK's `xLASY2`): the Kronecker system by Gaussian elimination with complete
/// pivoting, tiny pivots raised to $\varepsilon\max|a_{ij}|$.
fn small_sylvester(d: &DMatrix<f64>, n1: usize, n2: usize) -> DMatrix<f64> {
    let m = n1 * n2;
    let mut a = [[0.0f64; 4]; 4];
    let mut b = [0.0f64; 4];
    // vec(X) column-major: x[i + n1 j]; row (i, j): sum_k T11[i,k] X[k,j] - sum_k X[i,k] T22[k,j].
    for j in 0..n2 {
        for i in 0..n1 {
            let r = i + n1 * j;
            b[r] = d[(i, n1 + j)];
            for k in 0..n1 {
                a[r][k + n1 * j] += d[(i, k)];
            }
            for k in 0..n2 {
                a[r][i + n1 * k] -= d[(n1 + k, n1 + j)];
            }
        }
    }
    let amax = a.iter().flatten().fold(0.0f64, |s, x| s.max(x.abs()));
    let smin = (f64::EPSILON * amax).max(f64::MIN_POSITIVE / f64::EPSILON);
    let mut perm = [0usize, 1, 2, 3];
    for p in 0..m {
        let (mut pi, mut pj, mut best) = (p, p, -1.0);
        for (i, row) in a.iter().enumerate().take(m).skip(p) {
            for (j, &x) in row.iter().enumerate().take(m).skip(p) {
                if x.abs() > best {
                    best = x.abs();
                    pi = i;
                    pj = j;
                }
            }
        }
        a.swap(p, pi);
        b.swap(p, pi);
        if pj != p {
            for row in a.iter_mut() {
                row.swap(p, pj);
            }
            perm.swap(p, pj);
        }
        if a[p][p].abs() < smin {
            a[p][p] = smin;
        }
        for i in p + 1..m {
            let f = a[i][p] / a[p][p];
            for j in p..m {
                a[i][j] -= f * a[p][j];
            }
            b[i] -= f * b[p];
        }
    }
    let mut y = [0.0f64; 4];
    for p in (0..m).rev() {
        let s: f64 = (p + 1..m).map(|j| a[p][j] * y[j]).sum();
        y[p] = (b[p] - s) / a[p][p];
    }
    let mut x = DMatrix::zeros(n1, n2);
    for p in 0..m {
        let idx = perm[p];
        x[(idx % n1, idx / n1)] = y[p];
    }
    x
}
