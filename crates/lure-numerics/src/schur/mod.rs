//! The real Schur form $A = UTU^T$ with a bounded iteration, and the eigenvalues from its
//! diagonal blocks: [`RealSchur::new`], [`eigenvalues`], [`eigenvalues_of`]; the bound is
//! [`iteration_bound`].
//!
//! $U$ is orthogonal and $T$ quasi-upper-triangular: $1\times1$ diagonal blocks for the real
//! eigenvalues, standardised $2\times2$ blocks $\begin{bmatrix}a&b\\\\c&a\end{bmatrix}$, $bc<0$,
//! for the complex pairs $a \pm j\sqrt{-bc}$. The computed factors satisfy
//! $\\|UTU^T - A\\|_F \le c\\,n\\,\varepsilon\\|A\\|_F$ and $\\|U^TU - I\\|_F \le c\\,n\\,\varepsilon$ with
//! a modest $c$ (backward stability of Householder and Givens transformations, Golub & Van Loan,
//! *Matrix Computations*, 4th ed., 2013, §7.5).
//!
//! ```
//! use lure_numerics::schur::RealSchur;
//! use nalgebra::DMatrix;
//! // Eigenvalues -1 and -2 (the chapter's Example 6).
//! let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -2.0, -3.0]);
//! let s = RealSchur::new(&a)?;
//! assert!((&s.u * &s.t * s.u.transpose() - &a).norm() < 1e-14);
//! let mut ev: Vec<f64> = s.eigenvalues().iter().map(|z| z.re).collect();
//! ev.sort_by(f64::total_cmp);
//! assert!((ev[0] + 2.0).abs() < 1e-14 && (ev[1] + 1.0).abs() < 1e-14);
//! # Ok::<(), lure_numerics::schur::SchurError>(())
//! ```
//!
//! The algorithm is the Francis double-shift QR iteration (Francis, "The QR transformation",
//! Comput. J. 4, 1961–62; Golub & Van Loan §7.5) in its multishift form: blocked Householder
//! reduction to Hessenberg form, then the small-bulge multishift QR algorithm with aggressive
//! early deflation of Braman, Byers and Mathias ("The multishift QR algorithm. Part I:
//! maintaining well-focused shifts and level 3 performance", and "Part II: aggressive early
//! deflation", SIAM J. Matrix Anal. Appl. 23(4), 2002), in the organisation of LAPACK's
//! `xLAQR0`/`xLAQR3`/`xLAQR5`: chains of $3\times3$ bulges are chased inside a window whose
//! orthogonal transformation is accumulated and then applied to the rest of $H$ and to $U$ by
//! matrix products. Small matrices, deflation windows and shift computations use the
//! double-shift Francis iteration of `xLAHQR` with the Ahues–Kressner deflation test. Every loop
//! has an explicit bound; failing it is an error, never a hang.

mod aed;
mod hessenberg;
mod lahqr;
mod sweep;

use nalgebra::DMatrix;
use num_complex::Complex64;
use thiserror::Error;

/// Why a real Schur form could not be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SchurError {
    /// The matrix is not square.
    #[error("a must be square (got {rows} x {cols})")]
    NotSquare {
        /// Its rows.
        rows: usize,
        /// Its columns.
        cols: usize,
    },
    /// An entry is NaN or infinite.
    #[error("a[{index}] is not a finite number ({value})")]
    NotFinite {
        /// The column-major index of the entry.
        index: usize,
        /// The entry.
        value: f64,
    },
    /// The iteration reached its bound ([`iteration_bound`] sweeps and deflation windows).
    #[error("the real Schur iteration did not converge (order {order})")]
    NotConverged {
        /// Order of the matrix.
        order: usize,
    },
    /// The Schur form of a matrix with entries near the largest double is not representable
    /// ($\\|T\\|_F = \\|A\\|_F$ can exceed it).
    #[error(
        "the real Schur form of the {order}x{order} matrix overflows (its entries are too close to the largest double)"
    )]
    Overflow {
        /// Order of the matrix.
        order: usize,
    },
}

/// The bound on the iteration for an active block of order $n$: $30\max(10, n)$ QR sweeps and
/// deflation windows (LAPACK's `ITMAX` in `xLAHQR` and `xLAQR0`). The multishift iteration
/// counts them over the whole matrix of order $n$, the double-shift iteration (small
/// matrices, windows) per deflation over its active block; reaching the bound is
/// [`SchurError::NotConverged`].
pub const fn iteration_bound(order: usize) -> usize {
    30 * if order > 10 { order } else { 10 }
}

/// From this order on the blocked Hessenberg reduction is used.
const BLOCKED_HESSENBERG: usize = 96;

/// Below this order the double-shift iteration alone is used (LAPACK's `NMIN`).
const NMIN: usize = 75;

/// A real Schur decomposition $A = UTU^T$.
#[derive(Debug, Clone, PartialEq)]
pub struct RealSchur {
    /// The orthogonal $U$ (the Schur vectors).
    pub u: DMatrix<f64>,
    /// The quasi-upper-triangular $T$: $1\times1$ blocks for the real eigenvalues, $2\times2$
    /// blocks $\begin{bmatrix}a&b\\\\c&a\end{bmatrix}$ with $bc < 0$ for the complex pairs
    /// $a \pm j\sqrt{-bc}$, zeros below.
    pub t: DMatrix<f64>,
}

impl RealSchur {
    /// The decomposition of the square, finite `a`.
    ///
    /// # Errors
    /// [`SchurError::NotSquare`], [`SchurError::NotFinite`] (with the column-major index),
    /// [`SchurError::NotConverged`] when the iteration reaches its bound, or
    /// [`SchurError::Overflow`] when $T$ is not representable (entries near the largest
    /// double).
    pub fn new(a: &DMatrix<f64>) -> Result<Self, SchurError> {
        if a.nrows() != a.ncols() {
            return Err(SchurError::NotSquare { rows: a.nrows(), cols: a.ncols() });
        }
        if let Some((index, &value)) = a.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(SchurError::NotFinite { index, value });
        }
        let (u, t) = real_schur(a)?;
        Ok(RealSchur { u, t })
    }

    /// The eigenvalues, in the order of the diagonal blocks of $T$ (see [`eigenvalues`]).
    pub fn eigenvalues(&self) -> Vec<Complex64> {
        eigenvalues(&self.t)
    }
}

/// The eigenvalues of the square, finite `a`, from its real Schur form.
///
/// # Errors
/// As [`RealSchur::new`].
pub fn eigenvalues_of(a: &DMatrix<f64>) -> Result<Vec<Complex64>, SchurError> {
    Ok(RealSchur::new(a)?.eigenvalues())
}

/// $U$ (orthogonal) and $T$ (quasi-upper-triangular, with $2\times2$ blocks only for complex
/// pairs, in the standard form of [`lanv2`]) with $A = UTU^T$; `a` square and finite.
fn real_schur(a: &DMatrix<f64>) -> Result<(DMatrix<f64>, DMatrix<f64>), SchurError> {
    let n = a.nrows();
    if n == 0 {
        return Ok((DMatrix::zeros(0, 0), DMatrix::zeros(0, 0)));
    }
    // As LAPACK's `xGEES`: a matrix whose largest entry is outside [SMLNUM, 1/SMLNUM] is scaled
    // by a power of two into that range first (the deflation tests compare with absolute
    // thresholds near underflow), and T scaled back exactly.
    let smlnum = f64::MIN_POSITIVE.sqrt() / f64::EPSILON;
    let anrm = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let exponent = if anrm > 0.0 && anrm < smlnum {
        (smlnum / anrm).log2().ceil() as i32
    } else if anrm > 1.0 / smlnum {
        -((anrm * smlnum).log2().ceil() as i32)
    } else {
        0
    };
    let scaled;
    let a = if exponent != 0 {
        scaled = a * 2f64.powi(exponent);
        &scaled
    } else {
        a
    };
    // Unblocked below the panel crossover. (Not nalgebra's reduction: it loses all accuracy
    // on some matrices whose entries are below about 1e-130, as a fuzzed sparse one showed.)
    let (mut u, mut t) = if n < BLOCKED_HESSENBERG {
        let mut t = a.clone();
        let mut u = DMatrix::identity(n, n);
        hessenberg::unblocked(&mut t, &mut u, n);
        (u, t)
    } else {
        hessenberg::hessenberg(a)
    };
    let mut wr = vec![0.0; n];
    let mut wi = vec![0.0; n];
    let result = if n < NMIN {
        lahqr::lahqr(true, &mut t, 0, n - 1, &mut wr, &mut wi, Some(&mut u)).map_err(|_| ())
    } else {
        multishift_qr(&mut t, &mut u, &mut wr, &mut wi)
    };
    if result.is_err() {
        return Err(SchurError::NotConverged { order: n });
    }
    // Entries below the first subdiagonal are rounding debris of the bulges.
    for j in 0..n {
        for i in j + 2..n {
            t[(i, j)] = 0.0;
        }
    }
    if exponent != 0 {
        t *= 2f64.powi(-exponent);
    }
    if t.iter().any(|v| !v.is_finite()) {
        return Err(SchurError::Overflow { order: n });
    }
    Ok((u, t))
}

/// The eigenvalues of a quasi-triangular $T$, from its diagonal blocks (a $2\times2$ block
/// $\begin{bmatrix}a & b\\\\ c & d\end{bmatrix}$ has $\frac{a+d}{2} \pm \sqrt{(a-d)^2/4 + bc}$;
/// a standard one, $a = d$ and $bc < 0$, $a \pm j\sqrt{|b|}\sqrt{|c|}$).
pub fn eigenvalues(t: &DMatrix<f64>) -> Vec<Complex64> {
    let n = t.nrows();
    let mut ev = Vec::with_capacity(n);
    let mut i = 0;
    while i < n {
        if i + 1 < n && t[(i + 1, i)] != 0.0 {
            let (a, b, c, d) = (t[(i, i)], t[(i, i + 1)], t[(i + 1, i)], t[(i + 1, i + 1)]);
            if a == d && b != 0.0 && b.signum() != c.signum() {
                // A standard block: a +- j sqrt(|b|) sqrt(|c|), without the product bc (which
                // underflows for tiny blocks).
                let im = b.abs().sqrt() * c.abs().sqrt();
                ev.push(Complex64::new(a, im));
                ev.push(Complex64::new(a, -im));
                i += 2;
                continue;
            }
            let mean = 0.5 * (a + d);
            let disc = 0.25 * (a - d) * (a - d) + b * c;
            if disc >= 0.0 {
                let s = disc.sqrt();
                ev.push(Complex64::new(mean + s, 0.0));
                ev.push(Complex64::new(mean - s, 0.0));
            } else {
                let s = (-disc).sqrt();
                ev.push(Complex64::new(mean, s));
                ev.push(Complex64::new(mean, -s));
            }
            i += 2;
        } else {
            ev.push(Complex64::new(t[(i, i)], 0.0));
            i += 1;
        }
    }
    ev
}

/// Tuning of the multishift iteration for an active block of order `nh` (LAPACK's `IPARMQ`):
/// the number of shifts per sweep and the deflation window.
fn shifts_and_window(nh: usize) -> (usize, usize) {
    let mut ns = if nh < 30 {
        2
    } else if nh < 60 {
        4
    } else if nh < 150 {
        10
    } else if nh < 590 {
        let log2 = (nh as f64).log2().round() as usize;
        10.max(nh / log2.max(1))
    } else if nh < 3000 {
        64
    } else if nh < 6000 {
        128
    } else {
        256
    };
    ns = 2.max(ns - ns % 2);
    let nw = if nh <= 500 { ns } else { 3 * ns / 2 };
    (ns, nw)
}

/// Small-bulge multishift QR with aggressive early deflation on the whole Hessenberg matrix
/// `h`, accumulating the transformations into `z` (LAPACK's `xLAQR0` with `WANTT` and `WANTZ`).
fn multishift_qr(h: &mut DMatrix<f64>, z: &mut DMatrix<f64>, wr: &mut [f64], wi: &mut [f64]) -> Result<(), ()> {
    const KEXNW: usize = 5;
    const KEXSH: usize = 6;
    const NIBBLE: usize = 14;
    const WILK1: f64 = 0.75;
    const WILK2: f64 = -0.4375;
    let n = h.nrows();
    let (ilo, ihi) = (0usize, n - 1);
    let (nsr0, nwr0) = shifts_and_window(n);
    let nwr = nwr0.max(2).min(n).min((n - 1) / 3);
    let mut nsr = nsr0.min((n + 6) / 9).min(ihi - ilo);
    nsr = 2.max(nsr - nsr % 2);
    let nwmax = (n - 1) / 3;
    let mut nw = nwmax;
    let mut nsmax = (n + 6) / 9;
    nsmax -= nsmax % 2;
    // Accumulate each sweep's reflectors for matrix-product updates (LAPACK's KACC22 >= 1).
    let accumulate = nsr0 >= 14;
    let mut ndfl = 1usize;
    let mut ndec: isize = -1;
    let itmax = iteration_bound(n);
    let mut kbot = ihi as isize;
    for _ in 0..itmax {
        if kbot < ilo as isize {
            return Ok(());
        }
        let kb = kbot as usize;
        // The active block: rows ktop..=kb.
        let mut ktop = kb;
        while ktop > ilo && h[(ktop, ktop - 1)] != 0.0 {
            ktop -= 1;
        }
        let nh = kb - ktop + 1;
        let nwupbd = nh.min(nwmax);
        nw = if ndfl < KEXNW { nwupbd.min(nwr) } else { nwupbd.min(2 * nw) };
        if nw < nwmax {
            if nw + 1 >= nh {
                nw = nh;
            } else {
                let kwtop = kb + 1 - nw;
                if h[(kwtop, kwtop - 1)].abs() > h[(kwtop - 1, kwtop - 2)].abs() {
                    nw += 1;
                }
            }
        }
        if ndfl < KEXNW {
            ndec = -1;
        } else if ndec >= 0 || nw >= nwupbd {
            ndec += 1;
            if (nw as isize) - ndec < 2 {
                ndec = 0;
            }
            nw -= ndec as usize;
        }
        let (ls, ld) = aed::aed(ktop, kb, nw, h, z, wr, wi);
        kbot = kb as isize - ld as isize;
        if kbot < ktop as isize {
            // The whole active block deflated.
            ndfl = 1;
            continue;
        }
        let kb = kbot as usize;
        let mut ks = kb + 1 - ls;
        if ld == 0 || (100 * ld <= nw * NIBBLE && kb - ktop + 1 > NMIN.min(nwmax)) {
            let mut ns = nsmax.min(nsr).min(2.max(kb - ktop));
            ns -= ns % 2;
            if ndfl.is_multiple_of(KEXSH) {
                // Exceptional shifts.
                ks = kb + 1 - ns;
                let lo = (ks + 1).max(ktop + 2);
                let mut i = kb;
                while i >= lo {
                    let ss = h[(i, i - 1)].abs() + h[(i - 1, i - 2)].abs();
                    let aa = WILK1 * ss + h[(i, i)];
                    let r = lanv2(aa, ss, WILK2 * ss, aa);
                    (wr[i - 1], wi[i - 1], wr[i], wi[i]) = (r.rt1r, r.rt1i, r.rt2r, r.rt2i);
                    if i < 2 {
                        break;
                    }
                    i -= 2;
                }
                if ks == ktop {
                    wr[ks + 1] = h[(ks + 1, ks + 1)];
                    wi[ks + 1] = 0.0;
                    wr[ks] = wr[ks + 1];
                    wi[ks] = wi[ks + 1];
                }
            } else {
                // Too few shifts from the window: eigenvalues of a trailing submatrix.
                if kb + 1 - ks <= ns / 2 {
                    ks = kb + 1 - ns;
                    let mut tail = h.view((ks, ks), (ns, ns)).clone_owned();
                    if let Err(first) =
                        lahqr::lahqr(false, &mut tail, 0, ns - 1, &mut wr[ks..=kb], &mut wi[ks..=kb], None)
                    {
                        ks += first;
                    }
                    if ks >= kb {
                        let r = lanv2(h[(kb - 1, kb - 1)], h[(kb - 1, kb)], h[(kb, kb - 1)], h[(kb, kb)]);
                        (wr[kb - 1], wi[kb - 1], wr[kb], wi[kb]) = (r.rt1r, r.rt1i, r.rt2r, r.rt2i);
                        ks = kb - 1;
                    }
                }
                if kb + 1 - ks > ns {
                    // Sort by decreasing magnitude; bubble sort keeps conjugate pairs together.
                    let mut k = kb;
                    let mut sorted = false;
                    while !sorted && k > ks {
                        sorted = true;
                        for i in ks..k {
                            if wr[i].abs() + wi[i].abs() < wr[i + 1].abs() + wi[i + 1].abs() {
                                sorted = false;
                                wr.swap(i, i + 1);
                                wi.swap(i, i + 1);
                            }
                        }
                        k -= 1;
                    }
                }
                // Real shifts in pairs, conjugate pairs adjacent.
                let mut i = kb;
                while i >= ks + 2 {
                    if wi[i] != -wi[i - 1] {
                        let (sr, si) = (wr[i], wi[i]);
                        wr[i] = wr[i - 1];
                        wi[i] = wi[i - 1];
                        wr[i - 1] = wr[i - 2];
                        wi[i - 1] = wi[i - 2];
                        wr[i - 2] = sr;
                        wi[i - 2] = si;
                    }
                    i -= 2;
                }
            }
            // Two real shifts: use the one nearer the corner twice.
            if kb + 1 - ks == 2 && wi[kb] == 0.0 {
                if (wr[kb] - h[(kb, kb)]).abs() < (wr[kb - 1] - h[(kb, kb)]).abs() {
                    wr[kb - 1] = wr[kb];
                } else {
                    wr[kb] = wr[kb - 1];
                }
            }
            ns = ns.min(kb + 1 - ks);
            ns -= ns % 2;
            ks = kb + 1 - ns;
            sweep::sweep(accumulate, ktop, kb, &wr[ks..=kb], &wi[ks..=kb], h, z);
        }
        ndfl = if ld > 0 { 1 } else { ndfl + 1 };
    }
    // The bound reached (found by fuzzing on strongly graded matrices): the double-shift
    // iteration, with its relaxed deflation after stagnation, finishes the rows left.
    if kbot >= ilo as isize {
        return lahqr::lahqr(true, h, ilo, kbot as usize, wr, wi, Some(z)).map_err(|_| ());
    }
    Ok(())
}

/// Euclidean norm without overflow or harmful underflow: the plain sum of squares when it is
/// safely inside the range of doubles, otherwise scaled by the largest entry.
fn norm2(x: &[f64]) -> f64 {
    let ss: f64 = x.iter().map(|v| v * v).sum();
    if ss.is_finite() && ss > f64::MIN_POSITIVE / f64::EPSILON {
        return ss.sqrt();
    }
    let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return scale;
    }
    let ss: f64 = x.iter().map(|v| (v / scale) * (v / scale)).sum();
    scale * ss.sqrt()
}

/// $\sqrt{a^2 + b^2}$: the plain formula when the squares are safely representable, `hypot`
/// otherwise.
#[inline]
fn pythag(a: f64, b: f64) -> f64 {
    let ss = a * a + b * b;
    if ss.is_finite() && ss > f64::MIN_POSITIVE / f64::EPSILON {
        ss.sqrt()
    } else {
        a.hypot(b)
    }
}

/// Overwrites the block of `dst` at `(r0, c0)` with `src` (column slices, no iterator
/// adaptors).
fn write_block(dst: &mut DMatrix<f64>, r0: usize, c0: usize, src: &DMatrix<f64>) {
    let ld = dst.nrows();
    let nr = src.nrows();
    let data = dst.as_mut_slice();
    for (j, col) in src.as_slice().chunks_exact(nr.max(1)).enumerate().take(src.ncols()) {
        let start = (c0 + j) * ld + r0;
        data[start..start + nr].copy_from_slice(col);
    }
}

/// `H[r0.., c0..] = L * H[r0.., c0..]` for the block of `l.ncols()` rows and `nc` columns.
fn multiply_block_left(h: &mut DMatrix<f64>, l: &DMatrix<f64>, r0: usize, c0: usize, nc: usize) {
    if nc == 0 || l.ncols() == 0 {
        return;
    }
    let tmp = l * h.view((r0, c0), (l.ncols(), nc));
    write_block(h, r0, c0, &tmp);
}

/// `H[r0.., c0..] = H[r0.., c0..] * R` for the block of `nr` rows and `r.nrows()` columns.
fn multiply_block_right<'a>(
    h: &mut DMatrix<f64>,
    r: impl Into<nalgebra::DMatrixView<'a, f64>>,
    r0: usize,
    c0: usize,
    nr: usize,
) {
    let r = r.into();
    if nr == 0 || r.nrows() == 0 {
        return;
    }
    let tmp = h.view((r0, c0), (nr, r.nrows())) * r;
    write_block(h, r0, c0, &tmp);
}

/// Householder reflector (LAPACK's `xLARFG`): for $[\alpha, x]$ returns $(\beta, \tau)$ and
/// overwrites $x$ with $v_{1:}$ so that $(I - \tau v v^T)[\alpha; x] = [\beta; 0]$, $v_0 = 1$.
fn larfg(alpha: f64, x: &mut [f64]) -> (f64, f64) {
    let ss: f64 = x.iter().map(|v| v * v).sum();
    let safmin = f64::MIN_POSITIVE / (0.5 * f64::EPSILON);
    let total = alpha * alpha + ss;
    // (Squares of entries below 1e-154 underflow: only a sum safely above the underflow
    // threshold takes the short path; a zero vector is recognised by the scaled norm below.)
    if ss > safmin && total.is_finite() {
        // The common case: no scaling needed, one square root.
        let beta = -total.sqrt().copysign(alpha);
        let scal = 1.0 / (alpha - beta);
        x.iter_mut().for_each(|v| *v *= scal);
        return (beta, (beta - alpha) / beta);
    }
    let mut xnorm = norm2(x);
    if xnorm == 0.0 {
        return (alpha, 0.0);
    }
    let mut alpha = alpha;
    let mut beta = -pythag(alpha, xnorm).copysign(alpha);
    let mut knt = 0;
    if beta.abs() < safmin {
        let rsafmn = 1.0 / safmin;
        while beta.abs() < safmin && knt < 20 {
            knt += 1;
            x.iter_mut().for_each(|v| *v *= rsafmn);
            beta *= rsafmn;
            alpha *= rsafmn;
        }
        xnorm = norm2(x);
        beta = -pythag(alpha, xnorm).copysign(alpha);
    }
    let tau = (beta - alpha) / beta;
    let scal = 1.0 / (alpha - beta);
    x.iter_mut().for_each(|v| *v *= scal);
    for _ in 0..knt {
        beta *= safmin;
    }
    (beta, tau)
}

/// Plane rotation (LAPACK's `xLARTG`): $(c, s)$ with $c f + s g = r$, $-s f + c g = 0$.
fn lartg(f: f64, g: f64) -> (f64, f64) {
    if g == 0.0 {
        (1.0, 0.0)
    } else if f == 0.0 {
        (0.0, 1.0f64.copysign(g))
    } else {
        let d = pythag(f, g);
        let r = d.copysign(f);
        (f.abs() / d, g / r)
    }
}

/// Rows `p` and `q` of `a`, columns `cols`: $x \leftarrow c x + s y$, $y \leftarrow c y - s x$.
fn rot_rows(a: &mut DMatrix<f64>, p: usize, q: usize, cols: std::ops::Range<usize>, c: f64, s: f64) {
    for j in cols {
        let (x, y) = (a[(p, j)], a[(q, j)]);
        a[(p, j)] = c * x + s * y;
        a[(q, j)] = c * y - s * x;
    }
}

/// Columns `p` and `q` of `a`, rows `rows`, as [`rot_rows`].
fn rot_cols(a: &mut DMatrix<f64>, p: usize, q: usize, rows: std::ops::Range<usize>, c: f64, s: f64) {
    if rows.is_empty() {
        return;
    }
    let ld = a.nrows();
    let data = a.as_mut_slice();
    let (lo, hi) = (p.min(q), p.max(q));
    let (left, right) = data.split_at_mut(hi * ld);
    let (x, y) = (&mut left[lo * ld + rows.start..lo * ld + rows.end], &mut right[rows.start..rows.end]);
    let (x, y) = if p < q { (x, y) } else { (y, x) };
    for (xi, yi) in x.iter_mut().zip(y.iter_mut()) {
        let (u, v) = (*xi, *yi);
        *xi = c * u + s * v;
        *yi = c * v - s * u;
    }
}

/// $(I - \tau v v^T)$ applied from the left to rows `r0..r0+v.len()` of columns `cols`.
fn reflect_left(a: &mut DMatrix<f64>, r0: usize, cols: std::ops::Range<usize>, v: &[f64], tau: f64) {
    if tau == 0.0 {
        return;
    }
    let ld = a.nrows();
    let data = a.as_mut_slice();
    for j in cols {
        let col = &mut data[j * ld + r0..j * ld + r0 + v.len()];
        let sum: f64 = col.iter().zip(v).map(|(x, y)| x * y).sum();
        let f = tau * sum;
        col.iter_mut().zip(v).for_each(|(x, y)| *x -= f * y);
    }
}

/// $(I - \tau v v^T)$ applied from the right to columns `c0..c0+v.len()` of rows `rows`.
fn reflect_right(a: &mut DMatrix<f64>, rows: std::ops::Range<usize>, c0: usize, v: &[f64], tau: f64) {
    if tau == 0.0 || rows.is_empty() {
        return;
    }
    let ld = a.nrows();
    let data = a.as_mut_slice();
    if v.len() <= 4 {
        // Short reflectors (block swaps): row by row, no workspace.
        for i in rows {
            let s: f64 = v.iter().enumerate().map(|(k, vk)| vk * data[(c0 + k) * ld + i]).sum();
            let f = tau * s;
            v.iter().enumerate().for_each(|(k, vk)| data[(c0 + k) * ld + i] -= f * vk);
        }
        return;
    }
    let mut w = vec![0.0; rows.len()];
    for (k, &vk) in v.iter().enumerate() {
        let col = &data[(c0 + k) * ld + rows.start..(c0 + k) * ld + rows.end];
        w.iter_mut().zip(col).for_each(|(x, y)| *x += vk * y);
    }
    for (k, &vk) in v.iter().enumerate() {
        let f = tau * vk;
        let col = &mut data[(c0 + k) * ld + rows.start..(c0 + k) * ld + rows.end];
        col.iter_mut().zip(&w).for_each(|(x, y)| *x -= f * y);
    }
}

/// A $3$-reflector $I - t\\,[1, v_1, v_2][1, v_1, v_2]^T$ applied from the right to columns
/// `c..c+3` of rows `rows` (the hot loop of the bulge chase).
fn reflect3_right(a: &mut DMatrix<f64>, rows: std::ops::Range<usize>, c: usize, t: f64, v1: f64, v2: f64) {
    if rows.is_empty() {
        return;
    }
    let ld = a.nrows();
    let data = &mut a.as_mut_slice()[c * ld..(c + 3) * ld];
    let (c0, rest) = data.split_at_mut(ld);
    let (c1, c2) = rest.split_at_mut(ld);
    let r = rows;
    for ((x, y), z) in c0[r.clone()].iter_mut().zip(c1[r.clone()].iter_mut()).zip(c2[r].iter_mut()) {
        let s = t * (*x + v1 * *y + v2 * *z);
        *x -= s;
        *y -= s * v1;
        *z -= s * v2;
    }
}

/// As [`reflect3_right`] from the left: rows `r..r+3` of columns `cols`.
fn reflect3_left(a: &mut DMatrix<f64>, r: usize, cols: std::ops::Range<usize>, t: f64, v1: f64, v2: f64) {
    let ld = a.nrows();
    let data = a.as_mut_slice();
    for j in cols {
        let col = &mut data[j * ld + r..j * ld + r + 3];
        let s = t * (col[0] + v1 * col[1] + v2 * col[2]);
        col[0] -= s;
        col[1] -= s * v1;
        col[2] -= s * v2;
    }
}

/// The standardised Schur factorisation of a real $2\times2$ block (LAPACK's `xLANV2`).
#[derive(Debug, Clone, Copy)]
struct Lanv2 {
    a: f64,
    b: f64,
    c: f64,
    d: f64,
    rt1r: f64,
    rt1i: f64,
    rt2r: f64,
    rt2i: f64,
    cs: f64,
    sn: f64,
}

/// $\begin{bmatrix}a&b\\c&d\end{bmatrix} = \begin{bmatrix}c_s&-s_n\\s_n&c_s\end{bmatrix}
/// \begin{bmatrix}a'&b'\\c'&d'\end{bmatrix}\begin{bmatrix}c_s&s_n\\-s_n&c_s\end{bmatrix}$ with
/// either $c' = 0$ (real eigenvalues) or $a' = d'$ and $b'c' < 0$ (a complex pair).
fn lanv2(a: f64, b: f64, c: f64, d: f64) -> Lanv2 {
    const MULTPL: f64 = 4.0;
    let eps = f64::EPSILON;
    let safmin = f64::MIN_POSITIVE;
    // base^(int(log(safmin / eps) / log(base) / 2))
    let safmn2 = 2f64.powi(((safmin / eps).log2() / 2.0) as i32);
    let safmx2 = 1.0 / safmn2;
    let (mut a, mut b, mut c, mut d) = (a, b, c, d);
    let (mut cs, mut sn);
    if c == 0.0 {
        cs = 1.0;
        sn = 0.0;
    } else if b == 0.0 {
        cs = 0.0;
        sn = 1.0;
        std::mem::swap(&mut a, &mut d);
        b = -c;
        c = 0.0;
    } else if a - d == 0.0 && b.signum() != c.signum() {
        cs = 1.0;
        sn = 0.0;
    } else {
        let temp = a - d;
        let mut p = 0.5 * temp;
        let bcmax = b.abs().max(c.abs());
        let bcmis = b.abs().min(c.abs()) * b.signum() * c.signum();
        let scale = p.abs().max(bcmax);
        let mut z = (p / scale) * p + (bcmax / scale) * bcmis;
        if z >= MULTPL * eps {
            // Real eigenvalues.
            z = p + (scale.sqrt() * z.sqrt()).copysign(p);
            a = d + z;
            d -= (bcmax / z) * bcmis;
            let tau = pythag(c, z);
            cs = z / tau;
            sn = c / tau;
            b -= c;
            c = 0.0;
        } else {
            // Complex or nearly equal real eigenvalues: make the diagonal equal.
            let mut count = 0;
            let mut sigma = b + c;
            let mut temp = temp;
            loop {
                count += 1;
                let scale = temp.abs().max(sigma.abs());
                if scale >= safmx2 && count <= 20 {
                    sigma *= safmn2;
                    temp *= safmn2;
                    continue;
                }
                if scale <= safmn2 && count <= 20 {
                    sigma *= safmx2;
                    temp *= safmx2;
                    continue;
                }
                break;
            }
            p = 0.5 * temp;
            let tau = pythag(sigma, temp);
            cs = (0.5 * (1.0 + sigma.abs() / tau)).sqrt();
            sn = -(p / (tau * cs)) * 1f64.copysign(sigma);
            let aa = a * cs + b * sn;
            let bb = -a * sn + b * cs;
            let cc = c * cs + d * sn;
            let dd = -c * sn + d * cs;
            a = aa * cs + cc * sn;
            b = bb * cs + dd * sn;
            c = -aa * sn + cc * cs;
            d = -bb * sn + dd * cs;
            let temp = 0.5 * (a + d);
            a = temp;
            d = temp;
            if c != 0.0 {
                if b != 0.0 {
                    if b.signum() == c.signum() {
                        // Real eigenvalues: reduce to upper triangular form.
                        let sab = b.abs().sqrt();
                        let sac = c.abs().sqrt();
                        p = (sab * sac).copysign(c);
                        let tau = 1.0 / (b + c).abs().sqrt();
                        a = temp + p;
                        d = temp - p;
                        b -= c;
                        c = 0.0;
                        let cs1 = sab * tau;
                        let sn1 = sac * tau;
                        let t = cs * cs1 - sn * sn1;
                        sn = cs * sn1 + sn * cs1;
                        cs = t;
                    }
                } else {
                    b = -c;
                    c = 0.0;
                    let t = cs;
                    cs = -sn;
                    sn = t;
                }
            }
        }
    }
    let (rt1i, rt2i) = if c == 0.0 {
        (0.0, 0.0)
    } else {
        let im = b.abs().sqrt() * c.abs().sqrt();
        (im, -im)
    };
    Lanv2 { a, b, c, d, rt1r: a, rt1i, rt2r: d, rt2i, cs, sn }
}

/// Standardises the $2\times2$ block at rows/columns `i, i+1` of the quasi-triangular `t` in
/// place, rotating the rest of `t` (columns `cols_end` exclusive, rows from `rows_start`) and
/// the columns of `q`; returns the factorisation.
fn standardize_block(
    t: &mut DMatrix<f64>,
    i: usize,
    rows_start: usize,
    cols_end: usize,
    q: Option<&mut DMatrix<f64>>,
) -> Lanv2 {
    let j = i + 1;
    let r = lanv2(t[(i, i)], t[(i, j)], t[(j, i)], t[(j, j)]);
    (t[(i, i)], t[(i, j)], t[(j, i)], t[(j, j)]) = (r.a, r.b, r.c, r.d);
    if cols_end > j + 1 {
        rot_rows(t, i, j, j + 1..cols_end, r.cs, r.sn);
    }
    rot_cols(t, i, j, rows_start..i, r.cs, r.sn);
    if let Some(q) = q {
        let nq = q.nrows();
        rot_cols(q, i, j, 0..nq, r.cs, r.sn);
    }
    r
}

#[cfg(test)]
mod tests;
