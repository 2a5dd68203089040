//! The double-shift Francis QR iteration on a Hessenberg matrix (LAPACK's `xLAHQR`).

use super::{iteration_bound, larfg, reflect3_left, reflect3_right, standardize_block};
use nalgebra::DMatrix;

/// Exceptional shifts every `KEXSH` iterations without deflation.
const KEXSH: usize = 10;
const DAT1: f64 = 0.75;
const DAT2: f64 = -0.4375;

/// Reduces rows and columns `ilo..=ihi` of the Hessenberg `h` to quasi-triangular form, storing
/// the eigenvalues in `wr[ilo..=ihi]`, `wi[ilo..=ihi]`. With `wantt` the whole of `h` is
/// transformed (the full Schur form), otherwise only the active block; the transformations are
/// accumulated into the columns of `z` when given.
///
/// `Err(k)`: the iteration bound ([`iteration_bound`] of $n_h$ per deflation) was reached; the eigenvalues
/// from index `k` on have converged.
pub(super) fn lahqr(
    wantt: bool,
    h: &mut DMatrix<f64>,
    ilo: usize,
    ihi: usize,
    wr: &mut [f64],
    wi: &mut [f64],
    mut z: Option<&mut DMatrix<f64>>,
) -> Result<(), usize> {
    let n = h.ncols();
    if ilo == ihi {
        wr[ilo] = h[(ilo, ilo)];
        wi[ilo] = 0.0;
        return Ok(());
    }
    for j in ilo..(ihi + 1).saturating_sub(3) {
        h[(j + 2, j)] = 0.0;
        h[(j + 3, j)] = 0.0;
    }
    if ilo + 2 <= ihi {
        h[(ihi, ihi - 2)] = 0.0;
    }
    let nh = ihi - ilo + 1;
    let ulp = f64::EPSILON;
    let smlnum = f64::MIN_POSITIVE * (nh as f64 / ulp);
    let (mut i1, mut i2) = (0usize, n - 1);
    let itmax = iteration_bound(nh);
    let mut kdefl = 0usize;
    let mut i = ihi as isize;
    while i >= ilo as isize {
        let iu = i as usize;
        let mut l = ilo;
        let mut split = false;
        for its in 0..=itmax {
            // After half the budget the classical test alone (still backward stable in norm):
            // on strongly graded matrices the conservative one can refuse every subdiagonal.
            // (Not in LAPACK's xLAHQR, which reports the failure; both found by fuzzing.)
            let relaxed = its >= itmax / 2;
            // And then also a subdiagonal below eps times the active block's largest entry
            // (when the neighbouring diagonal entries are themselves negligible, the local test
            // keeps an entry that the QR step cannot reduce either).
            let anorm = if relaxed {
                let mut m = 0.0f64;
                for j in l..=iu {
                    for r in l..=(j + 1).min(iu) {
                        m = m.max(h[(r, j)].abs());
                    }
                }
                m
            } else {
                0.0
            };
            // A single negligible subdiagonal entry.
            let mut k = iu;
            while k > l {
                let hkk1 = h[(k, k - 1)].abs();
                if hkk1 <= smlnum || (relaxed && hkk1 <= ulp * anorm) {
                    break;
                }
                let mut tst = h[(k - 1, k - 1)].abs() + h[(k, k)].abs();
                if tst == 0.0 {
                    if k >= ilo + 2 {
                        tst += h[(k - 1, k - 2)].abs();
                    }
                    if k < ihi {
                        tst += h[(k + 1, k)].abs();
                    }
                }
                // Ahues and Kressner's conservative criterion.
                if hkk1 <= ulp * tst {
                    if relaxed {
                        break;
                    }
                    let hk1k = h[(k - 1, k)].abs();
                    let ab = hkk1.max(hk1k);
                    let ba = hkk1.min(hk1k);
                    let diff = (h[(k - 1, k - 1)] - h[(k, k)]).abs();
                    let aa = h[(k, k)].abs().max(diff);
                    let bb = h[(k, k)].abs().min(diff);
                    let s = aa + ab;
                    if ba * (ab / s) <= smlnum.max(ulp * (bb * (aa / s))) {
                        break;
                    }
                }
                k -= 1;
            }
            l = k;
            if l > ilo {
                h[(l, l - 1)] = 0.0;
            }
            if l + 1 >= iu {
                split = true;
                break;
            }
            kdefl += 1;
            if !wantt {
                i1 = l;
                i2 = iu;
            }
            let (h11, h12, h21, h22) = if kdefl.is_multiple_of(2 * KEXSH) {
                let s = h[(iu, iu - 1)].abs() + h[(iu - 1, iu - 2)].abs();
                let h11 = DAT1 * s + h[(iu, iu)];
                (h11, DAT2 * s, s, h11)
            } else if kdefl.is_multiple_of(KEXSH) {
                let s = h[(l + 1, l)].abs() + h[(l + 2, l + 1)].abs();
                let h11 = DAT1 * s + h[(l, l)];
                (h11, DAT2 * s, s, h11)
            } else {
                (h[(iu - 1, iu - 1)], h[(iu - 1, iu)], h[(iu, iu - 1)], h[(iu, iu)])
            };
            // The shifts: eigenvalues of the trailing 2x2 (of the real pair, the one nearer h22).
            let s = h11.abs() + h12.abs() + h21.abs() + h22.abs();
            let (rt1r, rt1i, rt2r, rt2i) = if s == 0.0 {
                (0.0, 0.0, 0.0, 0.0)
            } else {
                let (h11, h12, h21, h22) = (h11 / s, h12 / s, h21 / s, h22 / s);
                let tr = 0.5 * (h11 + h22);
                let det = (h11 - tr) * (h22 - tr) - h12 * h21;
                let rtdisc = det.abs().sqrt();
                if det >= 0.0 {
                    (tr * s, rtdisc * s, tr * s, -rtdisc * s)
                } else {
                    let (a, b) = (tr + rtdisc, tr - rtdisc);
                    let r = if (a - h22).abs() <= (b - h22).abs() { a * s } else { b * s };
                    (r, 0.0, r, 0.0)
                }
            };
            // Two consecutive small subdiagonal entries: start the sweep at row m.
            let mut m = iu - 2;
            let mut v = [0.0f64; 3];
            loop {
                let h21s = h[(m + 1, m)];
                let s = (h[(m, m)] - rt2r).abs() + rt2i.abs() + h21s.abs();
                let h21s = h21s / s;
                v[0] = h21s * h[(m, m + 1)] + (h[(m, m)] - rt1r) * ((h[(m, m)] - rt2r) / s) - rt1i * (rt2i / s);
                v[1] = h21s * (h[(m, m)] + h[(m + 1, m + 1)] - rt1r - rt2r);
                v[2] = h21s * h[(m + 2, m + 1)];
                let s = v[0].abs() + v[1].abs() + v[2].abs();
                if s == 0.0 || !s.is_finite() {
                    // (H - s1)(H - s2) e_m vanishes (the shifts are exact there, or it
                    // underflows): an identity step, left to the exceptional shifts and the
                    // relaxed deflation; dividing by s would fill H with NaN (found by fuzzing).
                    v = [1.0, 0.0, 0.0];
                    if m == l {
                        break;
                    }
                    m -= 1;
                    continue;
                }
                v.iter_mut().for_each(|x| *x /= s);
                if m == l {
                    break;
                }
                let h00 = h[(m, m - 1)].abs() * (v[1].abs() + v[2].abs());
                let h01 = v[0].abs() * (h[(m - 1, m - 1)].abs() + h[(m, m)].abs() + h[(m + 1, m + 1)].abs());
                if h00 <= ulp * h01 {
                    break;
                }
                m -= 1;
            }
            // The double-shift sweep.
            for k in m..iu {
                let nr = 3.min(iu - k + 1);
                if k > m {
                    for r in 0..nr {
                        v[r] = h[(k + r, k - 1)];
                    }
                }
                let (beta, t1) = larfg(v[0], &mut v[1..nr]);
                v[0] = beta;
                if k > m {
                    h[(k, k - 1)] = beta;
                    h[(k + 1, k - 1)] = 0.0;
                    if k + 1 < iu {
                        h[(k + 2, k - 1)] = 0.0;
                    }
                } else if m > l {
                    h[(k, k - 1)] *= 1.0 - t1;
                }
                if nr == 3 {
                    let (v2, v3) = (v[1], v[2]);
                    reflect3_left(h, k, k..i2 + 1, t1, v2, v3);
                    reflect3_right(h, i1..(k + 3).min(iu) + 1, k, t1, v2, v3);
                    if let Some(z) = z.as_deref_mut() {
                        let nz = z.nrows();
                        reflect3_right(z, 0..nz, k, t1, v2, v3);
                    }
                } else {
                    let v2 = v[1];
                    let t2 = t1 * v2;
                    for j in k..=i2 {
                        let sum = h[(k, j)] + v2 * h[(k + 1, j)];
                        h[(k, j)] -= sum * t1;
                        h[(k + 1, j)] -= sum * t2;
                    }
                    for j in i1..=iu {
                        let sum = h[(j, k)] + v2 * h[(j, k + 1)];
                        h[(j, k)] -= sum * t1;
                        h[(j, k + 1)] -= sum * t2;
                    }
                    if let Some(z) = z.as_deref_mut() {
                        for j in 0..z.nrows() {
                            let sum = z[(j, k)] + v2 * z[(j, k + 1)];
                            z[(j, k)] -= sum * t1;
                            z[(j, k + 1)] -= sum * t2;
                        }
                    }
                }
            }
        }
        if !split {
            return Err(iu + 1);
        }
        if l == iu {
            wr[iu] = h[(iu, iu)];
            wi[iu] = 0.0;
        } else {
            // A 2x2 block split off: its standard form, applied to the rest when wanted.
            let r = if wantt {
                standardize_block(h, iu - 1, i1, i2 + 1, z.as_deref_mut())
            } else {
                standardize_block(h, iu - 1, iu - 1, iu + 1, z.as_deref_mut())
            };
            (wr[iu - 1], wi[iu - 1], wr[iu], wi[iu]) = (r.rt1r, r.rt1i, r.rt2r, r.rt2i);
        }
        kdefl = 0;
        i = l as isize - 1;
    }
    Ok(())
}
