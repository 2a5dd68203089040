#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
use super::*;
use approx::assert_abs_diff_eq;

fn rng(seed: u64) -> impl FnMut() -> f64 {
    let mut s = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
    move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}

fn random(n: usize, seed: u64) -> DMatrix<f64> {
    let mut r = rng(seed);
    DMatrix::from_fn(n, n, |_, _| r())
}

/// Checks $A = UTU^T$, $U^TU = I$, $T$ quasi-triangular with standardised complex blocks, and
/// the eigenvalues against nalgebra's independent computation.
fn check(a: &DMatrix<f64>, what: &str) {
    let n = a.nrows();
    let (u, t) = real_schur(a).unwrap_or_else(|e| panic!("{what}: {e}"));
    let scale = a.norm().max(f64::MIN_POSITIVE);
    let back = (&u * &t * u.transpose() - a).norm() / scale;
    let orth = (u.transpose() * &u - DMatrix::identity(n, n)).norm();
    let tol = 1e-14 * (n as f64).max(1.0);
    assert!(back <= tol, "{what}: backward error {back:e}");
    assert!(orth <= tol, "{what}: orthogonality {orth:e}");
    let mut i = 0;
    while i < n {
        for r in i + 2..n {
            assert_eq!(t[(r, i)], 0.0, "{what}: T[{r},{i}]");
        }
        if i + 1 < n && t[(i + 1, i)] != 0.0 {
            assert_eq!(t[(i, i)], t[(i + 1, i + 1)], "{what}: block at {i} not standard");
            // (Signs, not the product, which underflows for tiny blocks.)
            let (b, c) = (t[(i, i + 1)], t[(i + 1, i)]);
            assert!(b != 0.0 && b.signum() != c.signum(), "{what}: block at {i} has real eigenvalues");
            assert!(i + 2 >= n || t[(i + 2, i + 1)] == 0.0, "{what}: blocks overlap at {i}");
            i += 2;
        } else {
            i += 1;
        }
    }
    // Eigenvalues: every one of nalgebra's has a match in ours (greedy, within a tolerance
    // scaled by the norm; multiple eigenvalues are only accurate to a root of eps).
    let ours = eigenvalues(&t);
    // (nalgebra's bounded Schur iteration: its unbounded `complex_eigenvalues` does not return
    // on the zero matrix. Above order 100 it takes seconds on the defective and cyclic cases; there
    // the backward error and orthogonality above already certify the factorisation.)
    if n > 100 {
        return;
    }
    let Some(theirs) = a.clone().try_schur(f64::EPSILON, 1000 * n.max(1)).map(|s| s.complex_eigenvalues()) else {
        return;
    };
    let mut used = vec![false; n];
    for z in theirs.iter() {
        let (best, d) = ours
            .iter()
            .enumerate()
            .filter(|(k, _)| !used[*k])
            .map(|(k, w)| (k, (w - z).norm()))
            .fold((usize::MAX, f64::INFINITY), |b, x| if x.1 < b.1 { x } else { b });
        assert!(d <= 1e-6 * scale.max(1.0), "{what}: eigenvalue {z} unmatched ({d:e})");
        used[best] = true;
    }
}

#[test]
fn random_matrices_of_every_size_class() {
    for (k, n) in [1usize, 2, 3, 4, 5, 10, 31, 74, 75, 76, 100, 149, 150, 151, 200, 260].into_iter().enumerate() {
        check(&random(n, 7 + k as u64), &format!("random n={n}"));
    }
}

#[test]
fn structured_matrices() {
    for n in [6usize, 80, 160] {
        // Skew-symmetric: every eigenvalue on the imaginary axis.
        let r = random(n, 11);
        check(&(&r - r.transpose()), &format!("skew n={n}"));
        // Symmetric: real eigenvalues only.
        check(&(&r + r.transpose()), &format!("symmetric n={n}"));
        // A Jordan block (a defective eigenvalue) and a shifted one.
        let j = DMatrix::from_fn(n, n, |i, k| {
            if i == k {
                -1.0
            } else if k == i + 1 {
                1.0
            } else {
                0.0
            }
        });
        check(&j, &format!("jordan n={n}"));
        // Already triangular, diagonal, zero, identity.
        check(&r.upper_triangle(), &format!("triangular n={n}"));
        check(&DMatrix::from_diagonal(&r.column(0).clone_owned()), &format!("diagonal n={n}"));
        check(&DMatrix::zeros(n, n), &format!("zero n={n}"));
        check(&DMatrix::identity(n, n), &format!("identity n={n}"));
        // A companion matrix (cyclic shift: the n-th roots of unity).
        let c = DMatrix::from_fn(n, n, |i, k| if i == (k + 1) % n { 1.0 } else { 0.0 });
        check(&c, &format!("cyclic n={n}"));
        // Graded entries over many orders of magnitude.
        let g = DMatrix::from_fn(n, n, |i, k| r[(i, k)] * 10f64.powi(-((i + k) as i32) / 8));
        check(&g, &format!("graded n={n}"));
    }
}

#[test]
fn blocked_hessenberg_reduction() {
    for n in [0usize, 1, 2, 3, 4, 33, 34, 35, 64, 65, 97, 300] {
        let a = random(n, 40 + n as u64);
        let (q, h) = hessenberg::hessenberg(&a);
        let scale = a.norm().max(1.0);
        let back = (&q * &h * q.transpose() - &a).norm() / scale;
        let orth = (q.transpose() * &q - DMatrix::identity(n, n)).norm();
        assert!(back <= 1e-14 * n.max(1) as f64, "n={n}: {back:e}");
        assert!(orth <= 1e-14 * n.max(1) as f64, "n={n}: {orth:e}");
        for j in 0..n {
            for i in j + 2..n {
                assert_eq!(h[(i, j)], 0.0, "n={n}: H[{i},{j}]");
            }
        }
        // Independent check: the same Hessenberg matrix as nalgebra's unblocked reduction up
        // to the signs of the reflectors, so equal entries in absolute value.
        if n > 2 {
            let hn = a.clone().hessenberg().h();
            let diff = (h.map(f64::abs) - hn.map(f64::abs)).norm() / scale;
            assert!(diff <= 1e-10, "n={n}: differs from nalgebra's by {diff:e}");
        }
    }
}

#[test]
fn lanv2_standardises_and_reproduces_the_block() {
    let mut r = rng(3);
    for _ in 0..2000 {
        let (a, b, c, d) = (r(), r(), r(), r());
        let s = lanv2(a, b, c, d);
        // [a b; c d] = R [a' b'; c' d'] R^T with R = [cs -sn; sn cs].
        let rot = DMatrix::from_row_slice(2, 2, &[s.cs, -s.sn, s.sn, s.cs]);
        let m = DMatrix::from_row_slice(2, 2, &[s.a, s.b, s.c, s.d]);
        let back = &rot * m * rot.transpose();
        let orig = DMatrix::from_row_slice(2, 2, &[a, b, c, d]);
        assert!((back - orig).norm() <= 1e-15 * 8.0, "{a} {b} {c} {d}");
        assert!(s.c == 0.0 || (s.a == s.d && s.b * s.c < 0.0));
    }
}

#[test]
fn block_swaps_keep_the_similarity() {
    // Blocks of every combination of orders, moved to the top and back.
    let mut r = rng(5);
    for pattern in [[1usize, 1], [1, 2], [2, 1], [2, 2]] {
        let n = 6;
        let mut t = DMatrix::from_fn(n, n, |i, j| if j >= i { r() } else { 0.0 });
        let mut i = 0;
        for &size in pattern.iter().chain([1usize, 1].iter()) {
            if size == 2 && i + 1 < n {
                // A complex pair in standard form.
                t[(i + 1, i + 1)] = t[(i, i)];
                t[(i, i + 1)] = 1.0 + r().abs();
                t[(i + 1, i)] = -(0.5 + r().abs());
            }
            i += size;
        }
        let orig = t.clone();
        let mut q = DMatrix::identity(n, n);
        let mut to = 0;
        assert!(aed::trexc(&mut t, &mut q, pattern[0], &mut to));
        let back = (&q * &t * q.transpose() - &orig).norm() / orig.norm();
        assert!(back < 1e-14, "{pattern:?}: {back:e}");
        let mut to = n - 1;
        assert!(aed::trexc(&mut t, &mut q, 0, &mut to));
        let back = (&q * &t * q.transpose() - &orig).norm() / orig.norm();
        assert!(back < 1e-14, "{pattern:?} down: {back:e}");
    }
}

/// Matrices built to provoke the corner cases: exact zeros scattered through the matrix
/// (splittings anywhere), repeated and clustered eigenvalues, entries over many orders of
/// magnitude and near underflow and overflow, and sizes on both sides of every switch. (The
/// 1e-150 and 1e-161 cases found a reflector taken for zero when the squares of its entries
/// underflowed, which stalled the iteration; the sparse tiny ones, that nalgebra's Hessenberg
/// reduction loses all accuracy below about 1e-130.) Each either factorises accurately or
/// reports non-convergence; none may panic.
#[test]
fn adversarial_structures_factorise_or_fail_cleanly() {
    let mut r = rng(99);
    let mut failures = 0;
    for case in 0..264 {
        let n = [1usize, 2, 3, 5, 8, 40, 74, 75, 90, 120, 151, 170][case % 12];
        let kind = case / 12 % 11;
        let a = DMatrix::from_fn(n, n, |i, j| {
            let x = r();
            match kind {
                // Sparse: three quarters exact zeros.
                0 => {
                    if r() > 0.5 {
                        x
                    } else {
                        0.0
                    }
                }
                // Clustered: a multiple of the identity plus a tiny perturbation.
                1 => f64::from(u8::from(i == j)) * 2.0 + 1e-13 * x,
                // Badly scaled rows and columns.
                2 => x * 10f64.powi(((i as i32) - (j as i32)) % 12),
                // Integers in a small range (many repeated eigenvalues).
                3 => (3.0 * x).round(),
                // Huge and tiny magnitudes.
                4 => x * 1e150,
                5 => x * 1e-150,
                // Squares underflow (1e-161); entries near underflow and near overflow.
                6 => x * 1e-161,
                7 => x * 1e-300,
                8 => x * 1e300,
                // Sparse and tiny (nalgebra's Hessenberg reduction fails on these).
                9 => {
                    if (i + j) % 3 == 0 && r() > 0.5 {
                        x * 1e-180
                    } else {
                        0.0
                    }
                }
                // Block upper triangular with rotation blocks.
                _ => {
                    if j + 1 >= i {
                        x
                    } else {
                        0.0
                    }
                }
            }
        });
        match real_schur(&a) {
            Ok((u, t)) => {
                // Checked at unit scale (a power of two, exact), so that the norms neither
                // overflow nor underflow.
                let amax = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                let s = if amax > 0.0 { 2f64.powi(-(amax.log2().round() as i32)) } else { 1.0 };
                let (a1, t1) = (&a * s, &t * s);
                let scale = a1.norm().max(f64::MIN_POSITIVE);
                let back = (&u * &t1 * u.transpose() - &a1).norm() / scale;
                let orth = (u.transpose() * &u - DMatrix::identity(n, n)).norm();
                assert!(
                    back <= 1e-14 * n as f64 && orth <= 1e-14 * n as f64,
                    "case {case} (n={n}, kind {kind}): {back:e} {orth:e}"
                );
            }
            Err(_) => failures += 1,
        }
    }
    assert_eq!(failures, 0, "the iteration gave up on {failures} matrices");
}

/// The skew-symmetric orders on which faer-evd 0.17's multishift QR failed.
#[test]
fn large_skew_symmetric_matrices() {
    for n in [500usize, 589] {
        let r = random(n, n as u64);
        let a = &r - r.transpose();
        let (u, t) = real_schur(&a).unwrap();
        let back = (&u * &t * u.transpose() - &a).norm() / a.norm();
        assert!(back <= 1e-14 * n as f64, "n={n}: {back:e}");
        // Every eigenvalue on the imaginary axis, to rounding.
        let re = eigenvalues(&t).iter().fold(0.0f64, |m, z| m.max(z.re.abs()));
        assert!(re <= 1e-12 * a.norm(), "n={n}: real part {re:e}");
    }
}

/// Both Hessenberg reductions at every scale from 1e-300 to 1e300, on sparse matrices (a fuzzed
/// one of this pattern made nalgebra's reduction lose all accuracy below about 1e-130).
#[test]
fn hessenberg_reductions_are_scale_invariant() {
    let mut r = rng(31);
    for n in [19usize, 120] {
        let base = DMatrix::from_fn(n, n, |i, j| {
            let x = r();
            if (i + j) % 3 == 0 && r() > 0.5 {
                x
            } else {
                0.0
            }
        });
        for k in (-990..=990).step_by(30) {
            let s = 2f64.powi(k);
            let a = &base * s;
            let (q, h) = if n < BLOCKED_HESSENBERG {
                let mut h = a.clone();
                let mut q = DMatrix::identity(n, n);
                hessenberg::unblocked(&mut h, &mut q, n);
                (q, h)
            } else {
                hessenberg::hessenberg(&a)
            };
            // At unit scale (exact powers of two).
            let back = (&q * (&h / s) * q.transpose() - &base).norm() / base.norm();
            assert!(back <= 1e-14 * n as f64, "n={n}, scale 2^{k}: {back:e}");
        }
    }
}

#[test]
fn public_entry_points_check_their_input() {
    let r = RealSchur::new(&DMatrix::zeros(2, 3));
    assert!(matches!(r, Err(SchurError::NotSquare { rows: 2, cols: 3 })));
    let mut a = DMatrix::identity(3, 3);
    a[(1, 2)] = f64::NAN;
    assert!(matches!(RealSchur::new(&a), Err(SchurError::NotFinite { index: 7, .. })));
    a[(1, 2)] = f64::INFINITY;
    assert!(matches!(eigenvalues_of(&a), Err(SchurError::NotFinite { .. })));
    // Entries at the largest double: the eigenvalue 2 * 1.5e308 overflows.
    let big = DMatrix::from_element(2, 2, 1.5e308);
    assert!(matches!(RealSchur::new(&big), Err(SchurError::Overflow { order: 2 })));
    // One subnormal entry: scaled up, factorised, scaled back exactly.
    let mut tiny = DMatrix::zeros(46, 46);
    tiny[(3, 7)] = 9.098847323849e-311;
    let s = RealSchur::new(&tiny).unwrap();
    assert_eq!((&s.u * &s.t * s.u.transpose())[(3, 7)], 9.098847323849e-311);
    // A tiny rotation block: the imaginary parts survive (b c underflows).
    let ev = eigenvalues_of(&DMatrix::from_row_slice(2, 2, &[0.0, 1e-200, -1e-170, 0.0])).unwrap();
    assert_eq!(ev.len(), 2);
    for z in &ev {
        assert_abs_diff_eq!(z.im.abs(), 1e-185, epsilon = 1e-199);
    }
    // The empty matrix has an empty decomposition.
    let e = RealSchur::new(&DMatrix::zeros(0, 0)).unwrap();
    assert!(e.u.is_empty() && e.t.is_empty() && e.eigenvalues().is_empty());
    // A rotation generator: the pair +-2j.
    let ev = eigenvalues_of(&DMatrix::from_row_slice(2, 2, &[0.0, 2.0, -2.0, 0.0])).unwrap();
    assert_eq!(ev.len(), 2);
    for z in &ev {
        assert_abs_diff_eq!(z.re, 0.0, epsilon = 1e-15);
        assert_abs_diff_eq!(z.im.abs(), 2.0, epsilon = 1e-15);
    }
}

/// Found by fuzzing: entries from 1e-4 to 1e268. The conservative deflation test refused every
/// subdiagonal (each perturbs a tiny eigenvalue) and the iteration stalled at its bound; after
/// half the bound the classical test now deflates, backward stable in norm.
#[test]
fn strongly_graded_matrix_converges() {
    let a = DMatrix::from_column_slice(
        3,
        3,
        &[
            -1.2999379664683721e208,
            1.5863648870734253e268,
            113.00628196623857,
            -303.1340604073973,
            92.04719918142621,
            -0.0009774207686138012,
            4.645825814168285,
            0.0,
            0.0,
        ],
    );
    let s = RealSchur::new(&a).unwrap();
    let k = 2f64.powi(-890);
    let back = (&s.u * (&s.t * k) * s.u.transpose() - &a * k).norm() / (&a * k).norm();
    assert!(back <= 1e-15, "{back:e}");
}
