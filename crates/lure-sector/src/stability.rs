//! A certified Hurwitz test for the closed-loop polynomial $f = D + \kappa N$.
//!
//! # Method
//! Approximations $z_1, \dots, z_n$ of the roots (distinct) are refined by the Aberth–Ehrlich
//! iteration $z_i \leftarrow z_i - \nu_i/(1 - \nu_i\sum_{j\ne i}(z_i - z_j)^{-1})$,
//! $\nu_i = f(z_i)/f'(z_i)$ (Aberth, *Math. Comp.* 27, 1973). Then, with $c_n$ the leading
//! coefficient, the Weierstrass corrections $W_i = f(z_i)/(c_n\prod_{j\ne i}(z_i - z_j))$ give an
//! inclusion: by Lagrange interpolation $f/c_n = \prod_j(z - z_j)\\,(1 + \sum_i W_i/(z - z_i))$, so the
//! roots of $f$ are the eigenvalues of $\operatorname{diag}(z_i) - W\mathbf 1^T$ and by Gerschgorin's
//! theorem lie in $\bigcup_i \\{|z - z_i| \le n|W_i|\\}$, a connected component of $m$ discs holding
//! exactly $m$ roots (Carstensen, *Linear Algebra Appl.* 151, 1991). Each $|W_i|$ is enlarged by a
//! rigorous bound on the rounding error of the computed $f(z_i)$: $\gamma\sum_j|c_j||z_i|^j$ for
//! Horner's rule (Higham, *Accuracy and Stability of Numerical Algorithms*, §5.1), with the
//! coefficients' own rounding $|d_j| + |\kappa n_j|$, and $\gamma(|D(z_i)| + |\kappa N(z_i)|)$ for a
//! product of factors.
//!
//! The verdict is [`Stability::Hurwitz`] when every disc lies in the open left half-plane,
//! [`Stability::NotHurwitz`] when a component lies in the open right half-plane (or a root is
//! exactly at the origin, or the coefficients have both signs beyond rounding — a Hurwitz
//! polynomial's coefficients all have one sign), and [`Stability::Undecided`] otherwise: a root
//! within rounding error of the imaginary axis, which double precision cannot place.

use crate::factored::Factored;
use lure_lti::{Complex64, Poly};

/// The outcome of the certified Hurwitz test.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stability {
    /// Every root is certified in the open left half-plane.
    Hurwitz,
    /// A root is certified in the closed right half-plane.
    NotHurwitz,
    /// A root lies within rounding error of the imaginary axis (or the iteration failed).
    Undecided,
}

const EPS: f64 = f64::EPSILON;
const MAX_ITER: usize = 400;

/// Aberth–Ehrlich iteration from `z` with the Newton ratio `newton(z) = f(z)/f'(z)`. A root
/// whose step falls below $10^{-14}|z|$ is frozen; the iteration stops when all are frozen, or
/// when the largest step has not halved in ten sweeps (rounding noise, e.g. a multiple root).
fn aberth(z: &mut [Complex64], newton: &dyn Fn(Complex64) -> Complex64) {
    let n = z.len();
    let mut frozen = vec![false; n];
    let mut history: Vec<f64> = Vec::new();
    for _ in 0..MAX_ITER {
        let mut biggest: f64 = 0.0;
        for i in 0..n {
            if frozen[i] {
                continue;
            }
            let nu = newton(z[i]);
            if !(nu.re.is_finite() && nu.im.is_finite()) {
                frozen[i] = true;
                continue;
            }
            let mut s = Complex64::new(0.0, 0.0);
            for j in 0..n {
                if j != i {
                    s += (z[i] - z[j]).inv();
                }
            }
            let step = nu / (Complex64::new(1.0, 0.0) - nu * s);
            if step.re.is_finite() && step.im.is_finite() {
                z[i] -= step;
                let rel = step.norm() / (z[i].norm() + f64::MIN_POSITIVE);
                biggest = biggest.max(rel);
                if rel <= 1e-14 {
                    frozen[i] = true;
                }
            } else {
                frozen[i] = true;
            }
        }
        if frozen.iter().all(|f| *f) {
            return;
        }
        history.push(biggest);
        let k = history.len();
        if k > 10 && biggest < 1e-6 && history[k - 11] < 2.0 * biggest {
            return;
        }
    }
}

/// Makes the approximations pairwise distinct (identical ones are spread on a tiny circle).
fn separate(z: &mut [Complex64]) {
    let n = z.len();
    for i in 0..n {
        let mut k = 0;
        for j in (i + 1)..n {
            if z[j] == z[i] {
                k += 1;
                let r = 1e-7 * (z[i].norm() + 1e-3);
                let t = 2.0 * std::f64::consts::PI * k as f64 / (n as f64 + 1.0) + 0.3;
                z[j] += Complex64::from_polar(r, t);
            }
        }
    }
}

/// Points on a circle (no two symmetric about the real axis, none on it).
fn circle_start(n: usize, centre: f64, radius: f64) -> Vec<Complex64> {
    (0..n)
        .map(|k| {
            let t = 2.0 * std::f64::consts::PI * k as f64 / n as f64 + std::f64::consts::PI / (2.0 * n as f64) + 0.1;
            Complex64::new(centre, 0.0) + Complex64::from_polar(radius, t)
        })
        .collect()
}

/// A complex number $m\cdot2^e$: a product of many factors with neither overflow nor
/// logarithms (the mantissa is renormalised by its binary exponent when it leaves
/// $[2^{-300}, 2^{300}]$).
#[derive(Debug, Clone, Copy)]
struct Big {
    m: Complex64,
    e: i64,
}

impl Big {
    fn new(m: Complex64) -> Self {
        let mut b = Big { m, e: 0 };
        b.renormalise();
        b
    }

    fn renormalise(&mut self) {
        let a = self.m.re.abs().max(self.m.im.abs());
        if a == 0.0 || !a.is_finite() || (a < 2f64.powi(300) && a > 2f64.powi(-300)) {
            return;
        }
        // The binary exponent of a (normal here, being below 2^-300 only by at most a
        // factor's range).
        let k = ((a.to_bits() >> 52) & 0x7ff) as i64 - 1023;
        self.m = Complex64::new(crate::scale::ldexp(self.m.re, -k), crate::scale::ldexp(self.m.im, -k));
        self.e += k;
    }

    fn mul(&mut self, z: Complex64) {
        self.m *= z;
        self.renormalise();
    }

    fn is_zero(&self) -> bool {
        self.m.re == 0.0 && self.m.im == 0.0
    }

    /// The mantissa rescaled to the exponent `e` (as an ordinary complex number).
    fn at(&self, e: i64) -> Complex64 {
        Complex64::new(crate::scale::ldexp(self.m.re, self.e - e), crate::scale::ldexp(self.m.im, self.e - e))
    }
}

/// The Gerschgorin disc of row $i$ of $\operatorname{diag}(z) - W\mathbf 1^T$: centre $z_i - W_i$,
/// radius $(n-1)|W_i|$, enlarged for an error up to `e` in $W_i$ and for the rounding of its
/// computation.
fn carstensen(z: Complex64, w: Complex64, e: f64, n: usize) -> (Complex64, f64) {
    let slack = 8.0 * n as f64 * EPS * (w.norm() + e);
    (z - w, (n as f64 - 1.0) * w.norm() + n as f64 * e + slack)
}

/// Connected components of overlapping discs (a representative index per disc).
fn components(discs: &[(Complex64, f64)]) -> Vec<usize> {
    let n = discs.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for i in 0..n {
        for j in (i + 1)..n {
            if (discs[i].0 - discs[j].0).norm() <= discs[i].1 + discs[j].1 {
                let (a, b) = (root(&mut parent, i), root(&mut parent, j));
                parent[a] = b;
            }
        }
    }
    (0..n).map(|i| root(&mut parent, i)).collect()
}

/// The verdict from the inclusion discs `(centre, radius)`.
fn decide(discs: &[(Complex64, f64)]) -> Stability {
    let n = discs.len();
    if discs.iter().any(|(c, r)| !(c.re.is_finite() && c.im.is_finite() && r.is_finite())) {
        return Stability::Undecided;
    }
    if discs.iter().all(|(c, r)| c.re + r < 0.0) {
        return Stability::Hurwitz;
    }
    let comp = components(discs);
    let mut in_rhp = vec![true; n];
    for i in 0..n {
        if !(discs[i].0.re - discs[i].1 > 0.0) {
            in_rhp[comp[i]] = false;
        }
    }
    if (0..n).any(|i| comp[i] == i && in_rhp[i]) {
        Stability::NotHurwitz
    } else {
        Stability::Undecided
    }
}

/// Groups of approximations: connected components of "nearer than $10^{-3}$ of their size"
/// (the shape of a cluster around a multiple or nearly multiple root).
fn proximity_groups(z: &[Complex64]) -> Vec<usize> {
    let n = z.len();
    let near = |i: usize, j: usize| (z[i] - z[j]).norm() <= 1e-3 * 0.5 * (z[i].norm() + z[j].norm()) + 1e-300;
    let mut g: Vec<usize> = (0..n).collect();
    // n is the plant's order: the quadratic passes are cheap.
    let mut changed = true;
    while changed {
        changed = false;
        for i in 0..n {
            for j in (i + 1)..n {
                if near(i, j) && g[i] != g[j] {
                    let (a, b) = (g[i].min(g[j]), g[i].max(g[j]));
                    for v in g.iter_mut() {
                        if *v == b {
                            *v = a;
                        }
                    }
                    changed = true;
                }
            }
        }
    }
    g
}

/// Inclusion discs `(centre, radius)` of the roots from their approximations.
type Discs<'a> = &'a dyn Fn(&[Complex64]) -> Vec<(Complex64, f64)>;

/// The verdict from approximations `z` and the inclusion `discs_of`. A cluster of
/// approximations of a multiple root lands at an arbitrary arrangement whose Weierstrass discs
/// can be needlessly large (the iteration may even bring two of them far closer together than
/// the $\sim\varepsilon^{1/m}$ at which the rounding noise of $f$ balances); since the inclusion
/// holds for any distinct points, each cluster — first the groups of nearby approximations,
/// then the components of overlapping discs — is also tried as $m$ points equally spaced on a
/// circle about its centroid (radii from $10^{-12}$ to $10^{1/2}$ times its distance from 0),
/// keeping the arrangement that pushes the cluster's discs furthest from the imaginary axis.
fn certify(mut z: Vec<Complex64>, discs_of: Discs) -> Stability {
    let first = decide(&discs_of(&z));
    if first != Stability::Undecided || z.len() < 2 {
        return first;
    }
    for pass in 0..2 {
        let groups = if pass == 0 { proximity_groups(&z) } else { components(&discs_of(&z)) };
        let mut reps: Vec<usize> = groups.clone();
        reps.sort_unstable();
        reps.dedup();
        for r in reps {
            let members: Vec<usize> = (0..z.len()).filter(|i| groups[*i] == r).collect();
            let m = members.len();
            if m < 2 {
                continue;
            }
            let centre = members.iter().map(|i| z[*i]).sum::<Complex64>() / m as f64;
            let size = centre.norm() + 1e-300;
            let score = |zz: &[Complex64]| -> f64 {
                let d = discs_of(zz);
                // Signed distance of the cluster's union from the axis: negative is decided
                // (wholly left, or wholly right), positive measures the straddle.
                let right = members.iter().map(|i| d[*i].0.re + d[*i].1).fold(f64::NEG_INFINITY, f64::max);
                let left = members.iter().map(|i| d[*i].0.re - d[*i].1).fold(f64::INFINITY, f64::min);
                if right < 0.0 {
                    right
                } else if left > 0.0 {
                    -left
                } else {
                    right.min(-left).abs()
                }
            };
            let mut best = (score(&z), z.clone());
            for j in 0..=50 {
                let rho = size * 10f64.powf(-12.0 + j as f64 / 4.0);
                let mut trial = z.clone();
                for (k, i) in members.iter().enumerate() {
                    let t = 2.0 * std::f64::consts::PI * k as f64 / m as f64 + 0.3;
                    trial[*i] = centre + Complex64::from_polar(rho, t);
                }
                let sc = score(&trial);
                if sc < best.0 {
                    best = (sc, trial);
                }
            }
            z = best.1;
        }
        let verdict = decide(&discs_of(&z));
        if verdict != Stability::Undecided {
            return verdict;
        }
    }
    Stability::Undecided
}

/// The certified test for $D + \kappa N$ given by coefficients.
pub(crate) fn poly_closed_loop(d: &Poly, n: &Poly, kappa: f64) -> Stability {
    let len = d.coeffs().len().max(n.coeffs().len());
    let get = |p: &Poly, j: usize| p.coeffs().get(j).copied().unwrap_or(0.0);
    let c: Vec<f64> = (0..len).map(|j| get(d, j) + kappa * get(n, j)).collect();
    let a: Vec<f64> = (0..len).map(|j| get(d, j).abs() + (kappa * get(n, j)).abs()).collect();
    poly_test(&c, &a)
}

/// The certified test for a polynomial with coefficients `c` (ascending) whose entries carry
/// rounding errors up to a few units of `a` (the sums of the magnitudes they came from).
pub(crate) fn poly_test(c: &[f64], a: &[f64]) -> Stability {
    if c.iter().chain(a.iter()).any(|v| !v.is_finite()) {
        return Stability::Undecided;
    }
    let Some(deg) = c.iter().rposition(|v| *v != 0.0) else {
        return Stability::Undecided;
    };
    let nominal = a.iter().rposition(|v| *v != 0.0).unwrap_or(0);
    let gamma = (4 * nominal + 16) as f64 * EPS;
    if deg < nominal || c[deg].abs() <= gamma * a[deg] {
        // The leading coefficient cancelled: a root at infinity (a boundary gain).
        return Stability::Undecided;
    }
    if deg == 0 {
        return Stability::Hurwitz;
    }
    if a[0] == 0.0 {
        return Stability::NotHurwitz; // an exact root at the origin
    }
    // All coefficients of a Hurwitz polynomial are nonzero with the sign of the leading one
    // (an exactly zero coefficient, with nothing that could have rounded, is not Hurwitz).
    let sign = c[deg].signum();
    if c[..=deg].iter().zip(a).any(|(cj, aj)| cj * sign < -gamma * aj || *aj == 0.0) {
        return Stability::NotHurwitz;
    }
    // Degrees 1 to 3: the Routh conditions, with their rounding error bounded (they are exact
    // where the root inclusion cannot separate a root from the axis, e.g. s^2 + 1e-20 s + 1).
    let positive = c[..=deg].iter().zip(a).all(|(cj, aj)| cj * sign > gamma * aj);
    if positive && deg <= 2 {
        return Stability::Hurwitz;
    }
    if deg == 3 {
        // s^3 c3 + s^2 c2 + s c1 + c0 (c3 > 0 after the sign): Hurwitz iff all positive and
        // c2 c1 > c3 c0.
        let (c0, c1, c2, c3) = (c[0] * sign, c[1] * sign, c[2] * sign, c[3] * sign);
        let det = c2 * c1 - c3 * c0;
        let err = 4.0 * gamma * (a[2] * a[1] + a[3] * a[0]);
        if positive && det > err {
            return Stability::Hurwitz;
        }
        if det < -err {
            return Stability::NotHurwitz;
        }
    }
    let p = Poly::from_ascending(c[..=deg].to_vec());
    let dp = p.derivative();
    let mut z = match lure_lti::roots::roots(&p) {
        Ok(r) if r.len() == deg => r,
        _ => {
            let ratio = (c[0] / c[deg]).abs().powf(1.0 / deg as f64).max(1e-300);
            circle_start(deg, 0.0, 2.0 * ratio)
        }
    };
    separate(&mut z);
    let newton = |s: Complex64| p.eval_complex(s) / dp.eval_complex(s);
    aberth(&mut z, &newton);
    let lead = c[deg];
    let discs_of = |z: &[Complex64]| -> Vec<(Complex64, f64)> {
        (0..deg)
            .map(|i| {
                let zi = z[i];
                let r = zi.norm();
                let fz = p.eval_complex(zi);
                let err = gamma * a[..=deg].iter().rev().fold(0.0, |acc, aj| acc * r + aj);
                let mut ln_den = lead.abs().ln();
                for j in 0..deg {
                    if j != i {
                        ln_den += (zi - z[j]).norm().ln();
                    }
                }
                let mut arg = fz.arg() - if lead < 0.0 { std::f64::consts::PI } else { 0.0 };
                for j in 0..deg {
                    if j != i {
                        arg -= (zi - z[j]).arg();
                    }
                }
                let w = Complex64::from_polar((fz.norm().ln() - ln_den).exp(), arg);
                let e = (err.ln() - ln_den).exp();
                carstensen(zi, w, e, deg)
            })
            .collect()
    };
    certify(z, &discs_of)
}

/// The certified test for $D + \kappa N$ of a factored plant, evaluated from its factors.
pub(crate) fn factored_closed_loop(f: &Factored, kappa: f64) -> Stability {
    let poles = f.poles();
    let zeros = f.zeros();
    let n = poles.len();
    let m = zeros.len();
    if kappa == 0.0 {
        return if f.is_hurwitz() {
            Stability::Hurwitz
        } else if poles.iter().any(|p| p.re >= 0.0) {
            Stability::NotHurwitz
        } else {
            Stability::Undecided
        };
    }
    let kg = kappa * f.gain();
    let gamma = (8 * n + 16) as f64 * EPS;
    let lead = if m < n { 1.0 } else { 1.0 + kg };
    if m == n && lead.abs() <= gamma * (1.0 + kg.abs()) {
        return Stability::Undecided;
    }
    if n == 0 {
        return Stability::Hurwitz; // a nonzero constant: no roots
    }
    let exact_origin = poles.iter().any(|p| *p == Complex64::new(0.0, 0.0));
    let zero_origin = zeros.iter().any(|z| *z == Complex64::new(0.0, 0.0));
    if exact_origin && zero_origin {
        return Stability::NotHurwitz;
    }
    // D(s) and kappa N(s) as products of their factors.
    let parts = |s: Complex64| -> (Big, Big) {
        let mut d = Big::new(Complex64::new(1.0, 0.0));
        for p in poles {
            d.mul(s - p);
        }
        let mut v = Big::new(Complex64::new(kg, 0.0));
        for w in zeros {
            v.mul(s - w);
        }
        (d, v)
    };
    // f/f' with f'/f = (D sum 1/(s - p) + kappa N sum 1/(s - z)) / (D + kappa N), both terms
    // scaled alike (no cancellation of the two 1/(s - p) sums at a cancelled pole).
    let newton = |s: Complex64| -> Complex64 {
        let (d, v) = parts(s);
        let top = if d.is_zero() {
            v.e
        } else if v.is_zero() {
            d.e
        } else {
            d.e.max(v.e)
        };
        let (u, v) = (d.at(top), v.at(top));
        let sp: Complex64 = poles.iter().map(|p| (s - p).inv()).sum();
        let sz: Complex64 = zeros.iter().map(|z| (s - z).inv()).sum();
        (u + v) / (u * sp + v * sz)
    };
    // Starting points: for a gain small against the spread of the poles, next to the poles
    // (where the closed-loop roots are); otherwise on a circle enclosing the poles and the root
    // locus' reach. If the first start does not certify, the other is tried.
    let centre = poles.iter().map(|p| p.re).sum::<f64>() / n as f64;
    let spread = poles.iter().chain(zeros.iter()).map(|c| (c - centre).norm()).fold(0.0, f64::max);
    let reach = if m < n { kg.abs().powf(1.0 / (n - m) as f64) } else { (kg / lead).abs() * (spread + 1.0) };
    let near_poles = || -> Vec<Complex64> {
        poles
            .iter()
            .enumerate()
            .map(|(k, p)| p + Complex64::from_polar(1e-3 * (p.norm() + reach) + 1e-300, 0.7 + 2.1 * k as f64))
            .collect()
    };
    let on_circle = || circle_start(n, centre, 2.0 * (spread + reach) + 1e-300);
    let starts: [Vec<Complex64>; 2] =
        if reach < 0.1 * spread { [near_poles(), on_circle()] } else { [on_circle(), near_poles()] };
    // W_i = (D(z_i) + kappa N(z_i)) / (lead prod_{j != i}(z_i - z_j)), every product kept as
    // mantissa and exponent, so that neither overflows nor a root that rounded onto a pole
    // (D(z_i) = 0) spoils the sum.
    let discs_of = |z: &[Complex64]| -> Vec<(Complex64, f64)> {
        (0..n)
            .map(|i| {
                let zi = z[i];
                let mut den = Big::new(Complex64::new(lead, 0.0));
                for j in 0..n {
                    if j != i {
                        den.mul(zi - z[j]);
                    }
                }
                let (d, v) = parts(zi);
                if d.is_zero() && v.is_zero() {
                    return (zi, 0.0); // a common root of D and N: an exact root of D + kappa N
                }
                if den.is_zero() {
                    return (zi, f64::INFINITY);
                }
                let top = if d.is_zero() {
                    v.e
                } else if v.is_zero() {
                    d.e
                } else {
                    d.e.max(v.e)
                };
                let (u, v) = (d.at(top), v.at(top));
                let back = |x: f64| crate::scale::ldexp(x, top - den.e);
                let q = (u + v) / den.m;
                let w = Complex64::new(back(q.re), back(q.im));
                let err = back(gamma * (u.norm() + v.norm()) / den.m.norm());
                carstensen(zi, w, err, n)
            })
            .collect()
    };
    let mut verdict = Stability::Undecided;
    for mut z in starts {
        separate(&mut z);
        aberth(&mut z, &newton);
        // Tight discs that still straddle the axis: a root really is within rounding of it,
        // and another start would only find it again.
        let tight = discs_of(&z).iter().all(|(c, r)| *r <= 1e-8 * (c.norm() + reach + spread));
        verdict = certify(z, &discs_of);
        if verdict != Stability::Undecided || tight {
            break;
        }
    }
    verdict
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poly(desc: &[f64]) -> Poly {
        Poly::from_ascending(desc.iter().rev().copied().collect())
    }

    #[test]
    fn routh_boundary_of_a_cubic() {
        // s^3 + 6 s^2 + 11 s + 6 + 24 k: Routh: Hurwitz for -0.25 < k < 2.5.
        let d = poly(&[1.0, 6.0, 11.0, 6.0]);
        let n = poly(&[24.0]);
        for (k, want) in [
            (0.0, Stability::Hurwitz),
            (2.49, Stability::Hurwitz),
            (-0.249, Stability::Hurwitz),
            (2.51, Stability::NotHurwitz),
            (-0.26, Stability::NotHurwitz),
            (100.0, Stability::NotHurwitz),
        ] {
            assert_eq!(poly_closed_loop(&d, &n, k), want, "k = {k}");
        }
        // At k = 2.5 the roots are -6 and +-j sqrt 11: on the axis, undecidable, never Hurwitz.
        assert_ne!(poly_closed_loop(&d, &n, 2.5), Stability::Hurwitz);
    }

    #[test]
    fn repeated_roots_and_origin() {
        // (s + 1)^4 from its coefficients: a cluster, still certified.
        assert_eq!(poly_closed_loop(&poly(&[1.0, 4.0, 6.0, 4.0, 1.0]), &Poly::default(), 0.0), Stability::Hurwitz);
        // s (s + 1): exact root at the origin.
        assert_eq!(poly_closed_loop(&poly(&[1.0, 1.0, 0.0]), &Poly::default(), 0.0), Stability::NotHurwitz);
        // s^2 + 1e-3 s + 1: lightly damped, certified; s^2 - 1e-3 s + 1: certified unstable.
        assert_eq!(poly_closed_loop(&poly(&[1.0, 1e-3, 1.0]), &Poly::default(), 0.0), Stability::Hurwitz);
        assert_eq!(poly_closed_loop(&poly(&[1.0, -1e-3, 1.0]), &Poly::default(), 0.0), Stability::NotHurwitz);
    }

    #[test]
    #[allow(clippy::unwrap_used)]
    fn factored_high_order() {
        // (s+1)^110 + k: roots -1 + k^(1/110) e^{j pi (2m+1)/110}; Hurwitz iff
        // k^(1/110) cos(pi/110) < 1, i.e. k < sec(pi/110)^110 = 1.045890...
        let f = Factored::new(&[], &vec![Complex64::new(-1.0, 0.0); 110], 1.0).unwrap();
        let kc = (std::f64::consts::PI / 110.0).cos().powi(-110);
        assert_eq!(factored_closed_loop(&f, 0.5), Stability::Hurwitz);
        assert_eq!(factored_closed_loop(&f, kc * 0.999), Stability::Hurwitz);
        assert_eq!(factored_closed_loop(&f, kc * 1.001), Stability::NotHurwitz);
        assert_eq!(factored_closed_loop(&f, -0.999), Stability::Hurwitz);
        assert_eq!(factored_closed_loop(&f, -1.001), Stability::NotHurwitz);
    }

    #[test]
    #[allow(clippy::unwrap_used)]
    fn cancelled_poles() {
        // (s + 1)/((s + 1)(s + 2)): D + kN = (s + 1)(s + 2 + k), the root -1 stays for every k;
        // with (s - 1) cancelled instead, the root +1 stays.
        let c = |r: f64| Complex64::new(r, 0.0);
        let f = Factored::new(&[c(-1.0)], &[c(-1.0), c(-2.0)], 1.0).unwrap();
        for k in [1.0, 1e6, 1e12, -1.5] {
            assert_eq!(factored_closed_loop(&f, k), Stability::Hurwitz, "k = {k}");
        }
        assert_eq!(factored_closed_loop(&f, -2.5), Stability::NotHurwitz);
        let u = Factored::new(&[c(1.0)], &[c(1.0), c(-2.0)], 1.0).unwrap();
        for k in [0.5, 10.0, 1e9] {
            assert_eq!(factored_closed_loop(&u, k), Stability::NotHurwitz, "k = {k}");
        }
    }

    #[test]
    #[allow(clippy::unwrap_used)]
    fn a_doubly_cancelled_pole_from_coefficients() {
        // (s + 2.375)^2 in both N and D (a double root of D + kN for every k) next to a simple
        // root 0.4 % away: the iteration packs the double root's two approximations far closer
        // than the noise of f allows, and only the regrouped cluster certifies. All roots are
        // in the left half-plane (those of D + kN other than -2.375 move continuously from the
        // poles; at k = 1.41 numpy.roots gives max Re = -0.113).
        let c = Complex64::new;
        let zeros =
            [c(-2.625, 0.0), c(-0.625, 0.625), c(-0.625, -0.625), c(-2.375, 0.0), c(0.625, 0.0), c(-2.375, 0.0)];
        let poles = [
            c(-2.0, 0.0),
            c(-2.375, 0.0),
            c(-2.375, 0.0),
            c(-0.125, 1.375),
            c(-0.125, -1.375),
            c(-1.625, 0.0),
            c(-2.125, 0.0),
        ];
        let tf = lure_lti::Tf::from_zpk(&zeros, &poles, -0.12094561981359586).unwrap();
        assert_eq!(poly_closed_loop(tf.den(), tf.num(), 1.413714464007185), Stability::Hurwitz);
    }
}
