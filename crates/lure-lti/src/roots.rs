//! Roots of real polynomials: eigenvalues of the balanced companion matrix, then Newton
//! polishing, with multiple roots recovered from their clusters.
//!
//! # Method
//! For $p(s) = c_n \prod (s - r_k)$ the roots are the eigenvalues of the companion matrix of the
//! monic polynomial $p/c_n$ (Edelman & Murakami, *Polynomial roots from companion matrix
//! eigenvalues*, Math. Comp. 64, 1995). The matrix is first balanced (Parlett & Reinsch 1969) and
//! reduced to real Schur form by [`crate::schur`] (multishift QR, every loop bounded), so no
//! input can make it loop.
//!
//! A root of multiplicity $m$ is perturbed by about $\varepsilon^{1/m}$ by any backward-stable
//! method: the eigenvalues of $(s+1)^4$ scatter by $\sim 10^{-4}$. Each cluster of $m$ nearby
//! eigenvalues is therefore tested as one multiple root: Newton on $p^{(m-1)}$ (which has a simple
//! root there) from the cluster's centroid, accepted only when $p, p', \dots, p^{(m-1)}$ all vanish
//! there to rounding error. Other roots get a few Newton steps on $p$ itself, kept only when
//! they reduce $|p|$.

use crate::error::LtiError;
use crate::poly::Poly;
use nalgebra::DMatrix;
use num_complex::Complex64;

/// All complex roots of `p`, with multiplicity, sorted by real part then imaginary part.
///
/// Exact zero roots (vanishing low-order coefficients) are returned exactly. The zero polynomial
/// and constants have no roots (an empty list).
///
/// # Errors
/// [`LtiError::RootsNotConverged`] when the bounded Schur iteration fails (not seen in practice
/// for finite coefficients); [`LtiError::RootsOutOfRange`] when a root is not representable.
pub fn roots(p: &Poly) -> Result<Vec<Complex64>, LtiError> {
    let c = p.coeffs();
    let Some(n) = p.degree() else {
        return Ok(Vec::new());
    };
    if c.iter().any(|v| !v.is_finite()) {
        return Err(LtiError::RootsNotConverged { degree: n });
    }
    let zeros = c.iter().take_while(|v| **v == 0.0).count();
    let mut out = vec![Complex64::new(0.0, 0.0); zeros];
    let q = Poly::from_ascending(c[zeros..].to_vec());
    let m = n - zeros;
    if m > 0 {
        let raw = match companion_eigenvalues(&q) {
            Ok(r) => r,
            Err(e) => shifted_eigenvalues(&q).ok_or(e)?,
        };
        out.extend(refine(&q, raw));
    }
    if out.iter().any(|z| !(z.re.is_finite() && z.im.is_finite())) {
        let mags = c.iter().map(|v| v.abs()).filter(|v| *v > 0.0);
        return Err(LtiError::RootsOutOfRange {
            degree: n,
            min_coefficient: mags.clone().fold(f64::INFINITY, f64::min),
            max_coefficient: mags.fold(0.0, f64::max),
        });
    }
    out.sort_by(|a, b| a.re.total_cmp(&b.re).then(a.im.total_cmp(&b.im)));
    Ok(out)
}

/// A disc $|s - c| \le r$ that holds exactly `count` roots of a polynomial and of every
/// polynomial whose coefficients differ from its own by a relative rounding error, see
/// [`root_discs`].
#[derive(Debug, Clone, PartialEq)]
pub struct RootDisc {
    /// The centre $c$.
    pub center: Complex64,
    /// The radius $r$.
    pub radius: f64,
    /// The number of roots inside (with multiplicity).
    pub count: usize,
    /// Indices of the computed roots assigned to this disc.
    pub members: Vec<usize>,
}

/// Inclusion discs for the computed `roots` of `p`: discs that each hold exactly `count` roots of
/// $p$ and of every polynomial whose coefficients differ from those of $p$ by at most
/// $\delta = (4n + 5)\\,\varepsilon$ relative to each (the rounding of the coefficients plus that
/// of this computation), and the flag `complete`: the discs are pairwise disjoint and their counts
/// add up to the degree, so that every root lies in one of them.
///
/// A root that the data determines well gets a disc of radius a few $\varepsilon|z|$; a
/// multiple root or a tight cluster of $m$ roots one of radius about
/// $(\delta S/|p^{(m)}/m!|)^{1/m}$ about the cluster's centroid, with $S$ the size of the terms of
/// $p$ there ($(s+1)^{20}$ expanded: about 0.5); exact zero roots (vanishing low-order
/// coefficients, which a relative perturbation keeps) one disc of radius 0.
///
/// # Method
/// Pellet's theorem (Marden, *Geometry of Polynomials*, 1966, Theorem 28.1): if the Taylor
/// coefficients $a_k$ of $p$ at $c$ satisfy $|a_m| r^m > \sum_{k \ne m} |a_k| r^k$, then $p$ has
/// exactly $m$ roots in $|s - c| < r$. Applied with $|a_k|$ enlarged (and $|a_m|$ reduced) by
/// $\delta$ times the Taylor coefficients of $\sum_j |c_j| x^j$ at $|c|$, which bound the
/// perturbation's, the conclusion holds for every perturbed polynomial. The smallest $m$ for which
/// some $r$ works gives the smallest such disc (the Pellet discs for increasing $m$ are nested);
/// for fixed $m$ the admissible $r$ form an interval (Descartes' rule of signs), found by
/// bisection in $\log r$. A disc holding several computed roots is recentred on their centroid
/// (the test is sharp only about a cluster's centre) while that shrinks it; overlapping discs are
/// merged. Each centre is first moved to unit size by an exact power-of-two change of variable.
pub fn root_discs(p: &Poly, roots: &[Complex64]) -> (Vec<RootDisc>, bool) {
    let c = p.coeffs();
    let Some(n) = p.degree() else {
        return (Vec::new(), roots.is_empty());
    };
    let l = c.iter().take_while(|v| **v == 0.0).count();
    let delta = (4.0 * n as f64 + 5.0) * f64::EPSILON;
    let mut discs: Vec<RootDisc> = Vec::new();
    let mut assigned = vec![false; roots.len()];
    let zero_members: Vec<usize> = (0..roots.len()).filter(|&i| roots[i] == Complex64::new(0.0, 0.0)).take(l).collect();
    if l > 0 {
        for &i in &zero_members {
            assigned[i] = true;
        }
        discs.push(RootDisc { center: Complex64::new(0.0, 0.0), radius: 0.0, count: l, members: zero_members });
    }
    let centroid = |m: &[usize]| m.iter().map(|&j| roots[j]).sum::<Complex64>() / m.len() as f64;
    for i in 0..roots.len() {
        if assigned[i] {
            continue;
        }
        let z = roots[i];
        if !(z.re.is_finite() && z.im.is_finite()) {
            assigned[i] = true;
            discs.push(RootDisc { center: z, radius: f64::INFINITY, count: 0, members: vec![i] });
            continue;
        }
        let (mut center, (mut count, mut radius)) = (z, pellet_radius(p, z, delta, z.norm()));
        if count > 1 {
            for _ in 0..8 {
                let inside: Vec<usize> =
                    (0..roots.len()).filter(|&j| !assigned[j] && (roots[j] - center).norm() <= radius).collect();
                if inside.is_empty() {
                    break;
                }
                let cc = centroid(&inside);
                let (m2, r2) = pellet_radius(p, cc, delta, z.norm());
                if r2 < radius && m2 > 0 {
                    (center, count, radius) = (cc, m2, r2);
                } else {
                    break;
                }
            }
        }
        let mut members: Vec<usize> =
            (0..roots.len()).filter(|&j| !assigned[j] && (roots[j] - center).norm() <= radius).collect();
        if !members.contains(&i) {
            members.push(i);
        }
        for &j in &members {
            assigned[j] = true;
        }
        discs.push(RootDisc { center, radius, count, members });
    }
    // Merge overlapping discs (each merge removes one; bounded by their number).
    let bound = discs.len();
    for _ in 0..bound {
        let mut pair = None;
        'outer: for a in 0..discs.len() {
            for b in a + 1..discs.len() {
                if (discs[a].center - discs[b].center).norm() <= discs[a].radius + discs[b].radius {
                    pair = Some((a, b));
                    break 'outer;
                }
            }
        }
        let Some((a, b)) = pair else { break };
        let db = discs.swap_remove(b);
        let da = discs.swap_remove(a);
        let mut members = da.members;
        members.extend(db.members);
        let cc = centroid(&members);
        let size = members.iter().map(|&j| roots[j].norm()).fold(0.0, f64::max);
        let (count, radius) = pellet_radius(p, cc, delta, size);
        discs.push(RootDisc { center: cc, radius, count, members });
    }
    let disjoint = (0..discs.len()).all(|a| {
        (a + 1..discs.len()).all(|b| (discs[a].center - discs[b].center).norm() > discs[a].radius + discs[b].radius)
    });
    let total: usize = discs.iter().map(|d| d.count).sum();
    (discs, disjoint && total == n)
}

/// For each computed root $z_i$ of `p`, a radius $r_i$ such that $|s - z_i| \le r_i$ contains a
/// root of $p$ and of every polynomial within a relative rounding error of it: the radius of
/// its [disc](root_discs) plus its distance from the disc's centre (0 for exact zero roots).
pub fn error_bounds(p: &Poly, roots: &[Complex64]) -> Vec<f64> {
    let (discs, _) = root_discs(p, roots);
    let mut out = vec![f64::INFINITY; roots.len()];
    for d in &discs {
        for &i in &d.members {
            out[i] = d.radius + (roots[i] - d.center).norm();
        }
    }
    out
}

/// $(m, r)$: the smallest Pellet disc about `z` for `q` and perturbation `delta`, see
/// [`root_discs`]; `size` (the magnitude of the roots concerned) sets the unit when $z = 0$.
fn pellet_radius(q: &Poly, z: Complex64, delta: f64, size: f64) -> (usize, f64) {
    let unit_size = if z.norm() > 0.0 { z.norm() } else { size };
    if !(unit_size > 0.0 && unit_size.is_finite()) || q.degree().unwrap_or(0) == 0 {
        return (0, f64::INFINITY);
    }
    // Non-dimensional: sigma = s / 2^e with |z / 2^e| in [1, 2) (or the size in [1, 2)).
    let e = crate::poly::exponent(unit_size);
    let (qs, _) = q.rescaled(e);
    let unit = crate::poly::ldexp(1.0, -e);
    let zs = z * unit;
    let Some(m) = qs.degree() else {
        return (0, f64::INFINITY);
    };
    let cs = qs.coeffs();
    // Taylor coefficients at zs (complex) and of the magnitudes at |zs|.
    let mut a: Vec<Complex64> = cs.iter().map(|&v| Complex64::new(v, 0.0)).collect();
    let mut s: Vec<f64> = cs.iter().map(|v| v.abs()).collect();
    let za = zs.norm();
    for i in 0..m {
        for j in (i..m).rev() {
            let next = a[j + 1];
            a[j] += zs * next;
            s[j] += za * s[j + 1];
        }
    }
    // Fujiwara's bound on the roots' magnitudes: 2 max |c_{m-k}/c_m|^(1/k).
    let lead = cs[m].abs();
    let fuj = (1..=m).map(|k| (cs[m - k].abs() / lead).powf(1.0 / k as f64)).fold(0.0, f64::max);
    let t_hi = (2.0 * (za + 2.0 * fuj)).ln();
    let t_lo = (1e-20 * za.max(crate::poly::ldexp(unit_size, -e))).ln();
    let lb: Vec<f64> = (0..=m).map(|k| (a[k].norm() + delta * s[k]).ln()).collect();
    for mm in 1..=m {
        let am = a[mm].norm() - delta * s[mm];
        if !(am > 0.0) {
            continue;
        }
        let la = am.ln();
        // F(t) = ln sum_{k != mm} B_k e^{kt} - (ln A + mm t); the disc exists where F < 0.
        let f = |t: f64| -> f64 {
            let big = (0..=m).filter(|&k| k != mm).map(|k| lb[k] + k as f64 * t).fold(f64::NEG_INFINITY, f64::max);
            if big == f64::NEG_INFINITY {
                return f64::NEG_INFINITY;
            }
            let sum: f64 = (0..=m).filter(|&k| k != mm).map(|k| (lb[k] + k as f64 * t - big).exp()).sum();
            big + sum.ln() - (la + mm as f64 * t)
        };
        // Sign of F'(t): sum (k - mm) B_k e^{kt}.
        let df = |t: f64| -> f64 {
            let big = (0..=m).filter(|&k| k != mm).map(|k| lb[k] + k as f64 * t).fold(f64::NEG_INFINITY, f64::max);
            (0..=m).filter(|&k| k != mm).map(|k| (k as f64 - mm as f64) * (lb[k] + k as f64 * t - big).exp()).sum()
        };
        let t_star = if df(t_lo) >= 0.0 {
            t_lo
        } else if df(t_hi) <= 0.0 {
            t_hi
        } else {
            let (mut lo, mut hi) = (t_lo, t_hi);
            for _ in 0..80 {
                let mid = 0.5 * (lo + hi);
                if df(mid) < 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            hi
        };
        if !(f(t_star) < 0.0) {
            continue;
        }
        let t = if f(t_lo) < 0.0 {
            t_lo
        } else {
            let (mut lo, mut hi) = (t_lo, t_star);
            for _ in 0..80 {
                let mid = 0.5 * (lo + hi);
                if f(mid) < 0.0 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            hi
        };
        return (mm, crate::poly::ldexp(t.exp(), e));
    }
    (m, crate::poly::ldexp(2.0 * (za + 2.0 * fuj), e))
}

fn companion_eigenvalues(q: &Poly) -> Result<Vec<Complex64>, LtiError> {
    let c = q.coeffs();
    let n = c.len() - 1;
    let lead = c[n];
    if n == 1 {
        return Ok(vec![Complex64::new(-c[0] / lead, 0.0)]);
    }
    if n == 2 {
        return Ok(quadratic(c[2], c[1], c[0]));
    }
    let mut a = DMatrix::<f64>::zeros(n, n);
    for j in 0..n {
        a[(0, j)] = -c[n - 1 - j] / lead;
    }
    for i in 1..n {
        a[(i, i - 1)] = 1.0;
    }
    balance(&mut a);
    let v = crate::schur::eigenvalues_of(&a).map_err(|_| LtiError::RootsNotConverged { degree: n })?;
    if v.iter().any(|z| !z.re.is_finite() || !z.im.is_finite()) {
        return Err(LtiError::RootsNotConverged { degree: n });
    }
    Ok(v)
}

/// Fallback for companion matrices on which the QR iteration stalls (structured ones such as
/// that of $s^4 + c$, a scaled cyclic permutation): the roots of $p(t + \sigma)$ for a few
/// shifts $\sigma$ of the size of the roots (Cauchy's bound), shifted back.
fn shifted_eigenvalues(q: &Poly) -> Option<Vec<Complex64>> {
    let c = q.coeffs();
    let n = c.len() - 1;
    let lead = c[n];
    let bound = 1.0 + c[..n].iter().map(|v| (v / lead).abs()).fold(0.0, f64::max);
    for f in [0.173, -0.291, 0.417, -0.533] {
        let sigma = f * bound.min(1e6);
        // Taylor shift: coefficients of p(t + sigma) by repeated synthetic division.
        let mut a: Vec<f64> = c.to_vec();
        for i in 0..n {
            for j in (i..n).rev() {
                a[j] += sigma * a[j + 1];
            }
        }
        let shifted = Poly::from_ascending(a);
        if shifted.degree() != Some(n) {
            continue;
        }
        if let Ok(r) = companion_eigenvalues(&shifted) {
            return Some(r.into_iter().map(|z| z + sigma).collect());
        }
    }
    None
}

/// Roots of $a s^2 + b s + c$ without cancellation.
fn quadratic(a: f64, b: f64, c: f64) -> Vec<Complex64> {
    let disc = b * b - 4.0 * a * c;
    if disc >= 0.0 {
        let q = -0.5 * (b + b.signum() * disc.sqrt());
        if q == 0.0 {
            return vec![Complex64::new(0.0, 0.0); 2];
        }
        vec![Complex64::new(q / a, 0.0), Complex64::new(c / q, 0.0)]
    } else {
        let re = -b / (2.0 * a);
        let im = (-disc).sqrt() / (2.0 * a.abs());
        vec![Complex64::new(re, -im), Complex64::new(re, im)]
    }
}

/// Parlett–Reinsch balancing by powers of two (exact in floating point).
fn balance(a: &mut DMatrix<f64>) {
    let n = a.nrows();
    for _ in 0..50 {
        let mut converged = true;
        for i in 0..n {
            let mut r = 0.0;
            let mut col = 0.0;
            for j in 0..n {
                if j != i {
                    col += a[(j, i)].abs();
                    r += a[(i, j)].abs();
                }
            }
            if col == 0.0 || r == 0.0 || !col.is_finite() || !r.is_finite() {
                continue;
            }
            let s = col + r;
            let mut f = 1.0;
            let mut cc = col;
            let mut rr = r;
            let mut guard = 0;
            while cc < rr / 2.0 && guard < 2100 {
                guard += 1;
                cc *= 2.0;
                rr /= 2.0;
                f *= 2.0;
            }
            while cc >= rr * 2.0 && guard < 4200 {
                guard += 1;
                cc /= 2.0;
                rr *= 2.0;
                f /= 2.0;
            }
            if (cc + rr) < 0.95 * s {
                converged = false;
                for j in 0..n {
                    a[(i, j)] /= f;
                    a[(j, i)] *= f;
                }
            }
        }
        if converged {
            break;
        }
    }
}

fn derivatives(p: &Poly, upto: usize) -> Vec<Poly> {
    let mut d = vec![p.clone()];
    for k in 0..upto {
        let next = d[k].derivative();
        d.push(next);
    }
    d
}

/// Newton on `p` from `z`: at most `iters` steps, each kept only if it reduces |p|.
fn newton(p: &Poly, dp: &Poly, mut z: Complex64, iters: usize) -> Complex64 {
    let mut fz = p.eval_complex(z).norm();
    for _ in 0..iters {
        if fz <= 2.0 * f64::EPSILON * p.abs_scale(z.norm()) {
            break;
        }
        let d = dp.eval_complex(z);
        if d.norm() == 0.0 {
            break;
        }
        let cand = z - p.eval_complex(z) / d;
        let fc = p.eval_complex(cand).norm();
        if !(fc < fz) {
            break;
        }
        z = cand;
        fz = fc;
    }
    z
}

fn refine(p: &Poly, raw: Vec<Complex64>) -> Vec<Complex64> {
    let n = raw.len();
    let ders = derivatives(p, n.min(8));
    let mut used = vec![false; n];
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        if used[i] {
            continue;
        }
        let radius = 1e-2 * (1.0 + raw[i].norm());
        let group: Vec<usize> = (i..n).filter(|&j| !used[j] && (raw[j] - raw[i]).norm() <= radius).collect();
        let m = group.len();
        if m > 1 && m < ders.len() {
            let centroid = group.iter().map(|&j| raw[j]).sum::<Complex64>() / m as f64;
            let c = newton(&ders[m - 1], &ders[m], centroid, 30);
            let tol = 64.0 * (n as f64) * f64::EPSILON;
            let ok = (0..m)
                .all(|k| ders[k].eval_complex(c).norm() <= tol * ders[k].abs_scale(c.norm()) * 10f64.powi(k as i32));
            if ok && (c - centroid).norm() <= radius {
                let conj_closed =
                    group.iter().all(|&j| group.iter().any(|&l| (raw[l] - raw[j].conj()).norm() <= radius));
                let c = if conj_closed { Complex64::new(c.re, 0.0) } else { c };
                for &j in &group {
                    used[j] = true;
                    out.push(c);
                }
                continue;
            }
        }
        used[i] = true;
        let z = newton(p, &ders[1], raw[i], 8);
        out.push(z);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::{abs_diff_eq, assert_abs_diff_eq};

    fn c(re: f64, im: f64) -> Complex64 {
        Complex64::new(re, im)
    }

    #[test]
    fn cubic_from_the_design_notes() {
        // x^3 + x^2 + 2x + 3: the real root is -1.2756822036... (a crate that reads the
        // coefficients in reverse would report -2.3247, a root of x^3 + 3x^2 + 2x + 1).
        let p = Poly::from_ascending(vec![3.0, 2.0, 1.0, 1.0]);
        let r = roots(&p).unwrap();
        let real: Vec<_> = r.iter().filter(|z| z.im == 0.0).collect();
        assert_eq!(real.len(), 1);
        assert!((p.eval(real[0].re)).abs() < 1e-14);
        assert_abs_diff_eq!(real[0].re, -1.275_682_203_650_985, epsilon = 1e-13);
    }

    #[test]
    fn quadruple_root_is_recovered_exactly() {
        let p = Poly::from_ascending(vec![1.0, 4.0, 6.0, 4.0, 1.0]);
        let r = roots(&p).unwrap();
        assert_eq!(r.len(), 4);
        for z in r {
            assert!((z - c(-1.0, 0.0)).norm() < 1e-12, "{z}");
        }
    }

    #[test]
    fn integrator_roots_are_exact_zeros() {
        let p = Poly::from_ascending(vec![0.0, 2.0, 3.0, 1.0]);
        let r = roots(&p).unwrap();
        assert_eq!(r, vec![c(-2.0, 0.0), c(-1.0, 0.0), c(0.0, 0.0)]);
    }

    #[test]
    fn close_distinct_roots_are_not_merged() {
        // (s - 1)(s - 1.001)(s + 2): the two near roots are distinct.
        let p = Poly::from_roots(&[c(1.0, 0.0), c(1.001, 0.0), c(-2.0, 0.0)]);
        let r = roots(&p).unwrap();
        assert!(abs_diff_eq!(r[1].re, 1.0, epsilon = 1e-10), "{r:?}");
        assert!(abs_diff_eq!(r[2].re, 1.001, epsilon = 1e-10), "{r:?}");
    }

    #[test]
    fn wilkinson_like_reconstruction() {
        // Roots 1..=12: the polynomial rebuilt from the computed roots matches (relative).
        let want: Vec<_> = (1..=12).map(|k| c(k as f64, 0.0)).collect();
        let p = Poly::from_roots(&want);
        let r = roots(&p).unwrap();
        for (a, b) in r.iter().zip(&want) {
            assert!((a - b).norm() / b.norm() < 1e-6, "{a} vs {b}");
            assert!(p.eval_complex(*a).norm() <= 1e-10 * p.abs_scale(a.norm()));
        }
    }

    #[test]
    fn structured_companion_matrices() {
        // s^8 + 1 and s^4 - 2: companion matrices that are scaled cyclic permutations.
        for c in [vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0], vec![-2.0, 0.0, 0.0, 0.0, 1.0]] {
            let p = Poly::from_ascending(c);
            let r = roots(&p).unwrap();
            assert_eq!(r.len(), p.degree().unwrap());
            for z in r {
                assert!(p.eval_complex(z).norm() < 1e-13 * p.abs_scale(z.norm()), "{z}");
            }
        }
    }

    #[test]
    fn complex_pairs() {
        // (s^2 + 2s + 5)(s^2 + 1): -1 ± 2j, ±j.
        let p = Poly::from_roots(&[c(-1.0, 2.0), c(-1.0, -2.0), c(0.0, 1.0), c(0.0, -1.0)]);
        let r = roots(&p).unwrap();
        let want = [c(-1.0, -2.0), c(-1.0, 2.0), c(0.0, -1.0), c(0.0, 1.0)];
        for (a, b) in r.iter().zip(&want) {
            assert!((a - b).norm() < 1e-13, "{a} vs {b}");
        }
    }
}
