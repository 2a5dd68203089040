//! One small-bulge multishift QR sweep (LAPACK's `xLAQR5`, Braman–Byers–Mathias Part I): a
//! chain of $3\times3$ bulges, one per pair of shifts, introduced at the top of the active
//! block and chased to its bottom. With `accumulate`, the chain moves inside a window whose
//! orthogonal transformation $U$ is accumulated; the rest of $H$ and the Schur vectors are then
//! updated by matrix products.

use super::{larfg, multiply_block_left, multiply_block_right, reflect3_right};
use nalgebra::DMatrix;

/// First column of $(H - s_1 I)(H - s_2 I)$ for the $3\times3$ block at `(r, r)`, scaled
/// (LAPACK's `xLAQR1`).
fn first_column3(h: &DMatrix<f64>, r: usize, sr1: f64, si1: f64, sr2: f64, si2: f64) -> [f64; 3] {
    let (h11, h21, h31) = (h[(r, r)], h[(r + 1, r)], h[(r + 2, r)]);
    let s = (h11 - sr2).abs() + si2.abs() + h21.abs() + h31.abs();
    if s == 0.0 {
        return [0.0; 3];
    }
    let (h21s, h31s) = (h21 / s, h31 / s);
    [
        (h11 - sr1) * ((h11 - sr2) / s) - si1 * (si2 / s) + h[(r, r + 1)] * h21s + h[(r, r + 2)] * h31s,
        h21s * (h11 + h[(r + 1, r + 1)] - sr1 - sr2) + h[(r + 1, r + 2)] * h31s,
        h31s * (h11 + h[(r + 2, r + 2)] - sr1 - sr2) + h21s * h[(r + 2, r + 1)],
    ]
}

/// As [`first_column3`] for a $2\times2$ block.
fn first_column2(h: &DMatrix<f64>, r: usize, sr1: f64, si1: f64, sr2: f64, si2: f64) -> [f64; 3] {
    let (h11, h21) = (h[(r, r)], h[(r + 1, r)]);
    let s = (h11 - sr2).abs() + si2.abs() + h21.abs();
    if s == 0.0 {
        return [0.0; 3];
    }
    let h21s = h21 / s;
    [
        h21s * h[(r, r + 1)] + (h11 - sr1) * ((h11 - sr2) / s) - si1 * (si2 / s),
        h21s * (h11 + h[(r + 1, r + 1)] - sr1 - sr2),
        0.0,
    ]
}

/// A sweep with the shifts `sr + i si` (complex ones in adjacent conjugate pairs) over the
/// active block `ktop..=kbot` of `h`, transforming all of `h` and the columns of `z`.
pub(super) fn sweep(
    accumulate: bool,
    ktop: usize,
    kbot: usize,
    sr: &[f64],
    si: &[f64],
    h: &mut DMatrix<f64>,
    z: &mut DMatrix<f64>,
) {
    let nshfts = sr.len();
    if nshfts < 2 || ktop >= kbot {
        return;
    }
    let (mut sr, mut si) = (sr.to_vec(), si.to_vec());
    // Real shifts in pairs: a lone real shift between pairs moves down.
    let mut i = 0;
    while i + 2 < nshfts {
        if si[i] != -si[i + 1] {
            let (a, b) = (sr[i], si[i]);
            sr[i] = sr[i + 1];
            si[i] = si[i + 1];
            sr[i + 1] = sr[i + 2];
            si[i + 1] = si[i + 2];
            sr[i + 2] = a;
            si[i + 2] = b;
        }
        i += 2;
    }
    let ns = nshfts - nshfts % 2;
    let n = h.nrows();
    let nz = z.nrows();
    let ulp = f64::EPSILON;
    let smlnum = f64::MIN_POSITIVE * ((kbot - ktop + 1) as f64 / ulp);
    if ktop + 2 <= kbot {
        h[(ktop + 2, ktop)] = 0.0;
    }
    let nbmps = ns / 2;
    let kdu = 6 * nbmps - 3;
    let mut vv = vec![[0.0f64; 3]; nbmps + 1];
    let mut u = if accumulate { DMatrix::zeros(kdu, kdu) } else { DMatrix::zeros(0, 0) };
    let (kt, kb) = (ktop as isize, kbot as isize);
    let nb = nbmps as isize;
    let mut incol = 3 * (1 - nb) + kt - 1;
    while incol <= kb - 2 {
        let ndcol = incol + kdu as isize;
        if accumulate {
            u.fill(0.0);
            u.fill_diagonal(1.0);
        }
        let krcol_end = (incol + 3 * nb - 3).min(kb - 2);
        for krcol in incol..=krcol_end {
            let mtop = if kt + 1 - krcol > 0 { ((kt + 1 - krcol) / 3) as usize } else { 0 };
            let mbot = nbmps.min(((kb - krcol) / 3) as usize);
            let m22 = mbot;
            let bmp22 = mbot < nbmps && krcol + 3 * m22 as isize == kb - 2;
            // Reflectors moving each bulge one column down.
            for m in mtop..mbot {
                let k = krcol + 3 * m as isize;
                let (s1, i1, s2, i2) = (sr[2 * m], si[2 * m], sr[2 * m + 1], si[2 * m + 1]);
                if k == kt - 1 {
                    let mut v = first_column3(h, ktop, s1, i1, s2, i2);
                    let (_, tau) = larfg(v[0], &mut v[1..3]);
                    v[0] = tau;
                    vv[m] = v;
                } else {
                    let k = k as usize;
                    let mut v = [0.0, h[(k + 2, k)], h[(k + 3, k)]];
                    let (beta, tau) = larfg(h[(k + 1, k)], &mut v[1..3]);
                    v[0] = tau;
                    if h[(k + 3, k)] != 0.0 || h[(k + 3, k + 1)] != 0.0 || h[(k + 3, k + 2)] == 0.0 {
                        h[(k + 1, k)] = beta;
                        h[(k + 2, k)] = 0.0;
                        h[(k + 3, k)] = 0.0;
                    } else {
                        // The bulge collapsed: a fresh one from the same shifts, if its fill
                        // is negligible.
                        let mut vt = first_column3(h, k + 1, s1, i1, s2, i2);
                        let (_, taut) = larfg(vt[0], &mut vt[1..3]);
                        vt[0] = taut;
                        let refsum = vt[0] * (h[(k + 1, k)] + vt[1] * h[(k + 2, k)]);
                        let fill = (h[(k + 2, k)] - refsum * vt[1]).abs() + (refsum * vt[2]).abs();
                        if fill > ulp * (h[(k, k)].abs() + h[(k + 1, k + 1)].abs() + h[(k + 2, k + 2)].abs()) {
                            h[(k + 1, k)] = beta;
                        } else {
                            h[(k + 1, k)] -= refsum;
                            v = vt;
                        }
                        h[(k + 2, k)] = 0.0;
                        h[(k + 3, k)] = 0.0;
                    }
                    vv[m] = v;
                }
            }
            if bmp22 {
                let k = krcol + 3 * m22 as isize;
                let (s1, i1, s2, i2) = (sr[2 * m22], si[2 * m22], sr[2 * m22 + 1], si[2 * m22 + 1]);
                if k == kt - 1 {
                    let mut v = first_column2(h, (k + 1) as usize, s1, i1, s2, i2);
                    let (_, tau) = larfg(v[0], &mut v[1..2]);
                    v[0] = tau;
                    vv[m22] = v;
                } else {
                    let k = k as usize;
                    let mut v = [0.0, h[(k + 2, k)], 0.0];
                    let (beta, tau) = larfg(h[(k + 1, k)], &mut v[1..2]);
                    v[0] = tau;
                    h[(k + 1, k)] = beta;
                    h[(k + 2, k)] = 0.0;
                    vv[m22] = v;
                }
            }
            // From the left, column by column.
            let jbot = if accumulate { ndcol.min(kb) as usize } else { n - 1 };
            {
                let ld = n;
                let data = h.as_mut_slice();
                for j in (kt.max(krcol) as usize)..=jbot {
                    let mend = mbot.min(((j as isize - krcol + 2) / 3) as usize);
                    let col = &mut data[j * ld..(j + 1) * ld];
                    for (m, v) in vv.iter().enumerate().take(mend).skip(mtop) {
                        // The reflector's first row (its bulge column may be ktop - 1 < 0).
                        let r = (krcol + 3 * m as isize + 1) as usize;
                        let c = &mut col[r..r + 3];
                        let refsum = v[0] * (c[0] + v[1] * c[1] + v[2] * c[2]);
                        c[0] -= refsum;
                        c[1] -= refsum * v[1];
                        c[2] -= refsum * v[2];
                    }
                }
            }
            if bmp22 {
                let r = (krcol + 3 * m22 as isize + 1) as usize;
                let v = vv[m22];
                for j in r..=jbot {
                    let refsum = v[0] * (h[(r, j)] + v[1] * h[(r + 1, j)]);
                    h[(r, j)] -= refsum;
                    h[(r + 1, j)] -= refsum * v[1];
                }
            }
            // From the right; the last row of each bulge is filled in after the deflation check.
            let jtop = if accumulate { kt.max(incol) as usize } else { 0 };
            let urow = (kt - incol - 1).max(0) as usize;
            for (m, v) in vv.iter().enumerate().take(mbot).skip(mtop) {
                if v[0] == 0.0 {
                    continue;
                }
                let r = (krcol + 3 * m as isize + 1) as usize;
                reflect3_right(h, jtop..kbot.min(r + 2) + 1, r, v[0], v[1], v[2]);
                if accumulate {
                    // Column r of H is column r - incol - 1 of U.
                    let kms = (r as isize - incol - 1) as usize;
                    reflect3_right(&mut u, urow..kdu, kms, v[0], v[1], v[2]);
                } else {
                    reflect3_right(z, 0..nz, r, v[0], v[1], v[2]);
                }
            }
            if bmp22 && vv[m22][0] != 0.0 {
                let r = (krcol + 3 * m22 as isize + 1) as usize;
                let v = vv[m22];
                let two = |a: &mut DMatrix<f64>, rows: std::ops::Range<usize>, c: usize| {
                    for j in rows {
                        let refsum = v[0] * (a[(j, c)] + v[1] * a[(j, c + 1)]);
                        a[(j, c)] -= refsum;
                        a[(j, c + 1)] -= refsum * v[1];
                    }
                };
                two(h, jtop..kbot.min(r + 2) + 1, r);
                if accumulate {
                    let kms = (r as isize - incol - 1) as usize;
                    two(&mut u, urow..kdu, kms);
                } else {
                    two(z, 0..nz, r);
                }
            }
            // Vigilant deflation check on the subdiagonal entries the bulges left behind.
            let mut mstart = mtop;
            if krcol + 3 * (mstart as isize) < kt {
                mstart += 1;
            }
            let mut mend = mbot;
            if bmp22 {
                mend += 1;
            }
            if krcol == kb - 2 {
                mend += 1;
            }
            for m in mstart..mend {
                let k = (kb - 1).min(krcol + 3 * m as isize) as usize;
                if h[(k + 1, k)] == 0.0 {
                    continue;
                }
                let mut tst1 = h[(k, k)].abs() + h[(k + 1, k + 1)].abs();
                if tst1 == 0.0 {
                    if k > ktop {
                        tst1 += h[(k, k - 1)].abs();
                    }
                    if k >= ktop + 2 {
                        tst1 += h[(k, k - 2)].abs();
                    }
                    if k >= ktop + 3 {
                        tst1 += h[(k, k - 3)].abs();
                    }
                    if k + 2 <= kbot {
                        tst1 += h[(k + 2, k + 1)].abs();
                    }
                    if k + 3 <= kbot {
                        tst1 += h[(k + 3, k + 1)].abs();
                    }
                    if k + 4 <= kbot {
                        tst1 += h[(k + 4, k + 1)].abs();
                    }
                }
                if h[(k + 1, k)].abs() <= smlnum.max(ulp * tst1) {
                    let h12 = h[(k + 1, k)].abs().max(h[(k, k + 1)].abs());
                    let h21 = h[(k + 1, k)].abs().min(h[(k, k + 1)].abs());
                    let diff = (h[(k, k)] - h[(k + 1, k + 1)]).abs();
                    let h11 = h[(k + 1, k + 1)].abs().max(diff);
                    let h22 = h[(k + 1, k + 1)].abs().min(diff);
                    let scl = h11 + h12;
                    let tst2 = h22 * (h11 / scl);
                    if tst2 == 0.0 || h21 * (h12 / scl) <= smlnum.max(ulp * tst2) {
                        h[(k + 1, k)] = 0.0;
                    }
                }
            }
            // Fill in the last row of each bulge.
            let mend = nbmps.min(((kb - krcol - 1) / 3) as usize);
            for (m, v) in vv.iter().enumerate().take(mend).skip(mtop) {
                let r = (krcol + 3 * m as isize + 1) as usize;
                let refsum = v[0] * v[2] * h[(r + 3, r + 2)];
                h[(r + 3, r)] = -refsum;
                h[(r + 3, r + 1)] = -refsum * v[1];
                h[(r + 3, r + 2)] -= refsum * v[2];
            }
        }
        if accumulate {
            // The window's accumulated transformation applied away from the diagonal.
            let k1 = (kt - incol - 1).max(0) as usize;
            let nu = kdu - (ndcol - kb).max(0) as usize - k1;
            let c0 = (incol + 1 + k1 as isize) as usize;
            let uu = u.view((k1, k1), (nu, nu));
            let jstart = (ndcol.min(kb) + 1) as usize;
            if jstart < n {
                multiply_block_left(h, &uu.transpose(), c0, jstart, n - jstart);
            }
            multiply_block_right(h, uu, 0, c0, kt.max(incol) as usize);
            multiply_block_right(z, uu, 0, c0, nz);
        }
        incol += 3 * nb - 2;
    }
}
