//! Periodic orbits by harmonic balance with many harmonics, for loops with dead time and a
//! memoryless element (saturation, dead zone, quantiser, Coulomb friction, custom
//! characteristics, ...) or backlash, stable or not.
//!
//! On a periodic orbit every harmonic balances exactly: with $\theta = \omega t$ and the
//! half-wave symmetry of an odd element, $e(\theta) = \operatorname{Re}\sum_{k\ \mathrm{odd}} E_k e^{ik\theta}$,
//! $u = f(e)$ with coefficients $U_k = \frac1\pi\int_0^{2\pi} u\\,e^{-ik\theta}\\,d\theta$, and
//! $$R_k = E_k + G(jk\omega)\\,U_k = 0 \qquad (k = 1, 3, \dots, 2H - 1),$$
//! because the plant's periodic response to a periodic input is $G(jk\omega)$ times each
//! harmonic, dead time included ($e^{-jk\omega L}$), whether or not $G$ is stable. The
//! describing function is the case $H = 1$. The phase is fixed by $E_1 = a_1 > 0$ real; the
//! unknowns are $a_1$, $\omega$ and $E_3, \dots$. Newton's method solves the $2H$ real
//! equations with the exact Jacobian of the Galerkin projection,
//! $$\frac{\partial U_k}{\partial\operatorname{Re}E_m} = \tfrac12(F_{k-m} + F_{k+m}),\quad
//! \frac{\partial U_k}{\partial\operatorname{Im}E_m} = \tfrac{j}{2}(F_{k-m} - F_{k+m}),$$
//! where $F_p$ are the coefficients of $f'(e(\theta))$; a jump $J$ of $f$ at a breakpoint is
//! the term $J\\,\delta(e - b)$ of $f'$, i.e. $J/|e'(\theta_c)|$ at each crossing $\theta_c$
//! (the crossing moves, and the integral of $u$ with it). Backlash (slope $K$, gap $b$) on a
//! waveform with one maximum $e_M$ per period holds $K(e_M - b/2)$ from the maximum until $e$
//! has fallen by $b$, then follows $K(e + b/2)$: its local gain is $K$ on contact, and the hold
//! adds the rank-one term $K\\,\partial e(\theta_M)/\partial x$ times the hold's coefficients. The integrals are computed on the pieces between
//! breakpoint crossings of $e(\theta)$, located by bisection, with 8-point Gauss–Legendre on
//! subintervals short enough that the highest harmonic of $u$ turns by at most $\pi/4$ on each,
//! so the coefficients are exact to rounding for the piecewise-polynomial elements. The truncation
//! error decays with the harmonics of $e$, $|G(jk\omega)|$ times those of $u$ ($1/k$ after a
//! jump, $1/k^2$ after a kink).
//! (Urabe 1965, Galerkin's procedure for periodic solutions; Nakhla & Vlach 1976.)
//!
//! An element without odd symmetry has orbits without half-wave symmetry: then every harmonic
//! $k = 0, 1, 2, \dots$ is kept, $e = E_0/2 + \operatorname{Re}\sum_{k\ge1}E_ke^{ik\theta}$, the
//! integrals run over the whole period, and the bias balances as $E_0 + G(0)U_0 = 0$ (for an
//! integrating plant $U_0 = 0$; the bias of its state is then not determined by the balance and
//! the orbit is not computed).
//!
//! Truncation: $H = 16, 32, 64, 128$ in turn, each started from the last, until the amplitude
//! changes by less than $10^{-9}$; the last change is reported as the truncation estimate.
//! Check: the loop is run by the method of steps (the exact simulator of [`lure_sim::delay`])
//! from the orbit's own past, and its deviation from the harmonic-balance waveform over the
//! first period is reported as the orbit's residual; stability is decided by that run continued
//! (the deviation's growth), as for the relay orbits of [`crate::delay_relay`].

use crate::delay_orbit::{attracts, crossings_per_period};
use crate::error::{positive, NotComputed, OrbitError};
use crate::periodic::PeriodicOrbit;
use lure_lti::Tf;
use lure_nonlinearities::{Element, State};
use lure_sim::{run_delayed_from, Start};
use nalgebra::{DMatrix, DVector};
use num_complex::Complex64;

/// 8-point Gauss–Legendre nodes and weights on $[-1, 1]$ (also the orbit measurements'
/// quadrature), from lure-numerics.
pub(crate) use lure_numerics::quadrature::GL8;

/// A harmonic-balance orbit with its truncation estimate and check.
#[derive(Debug, Clone, PartialEq)]
pub struct BalancedOrbit {
    /// The orbit (amplitude: half peak-to-peak of $e$; `residual`: Newton's final
    /// $\max_k|R_k|$ relative to $a_1$).
    pub orbit: PeriodicOrbit,
    /// The largest deviation of $e$ in the method-of-steps run from the orbit's past over its
    /// first period from the harmonic-balance waveform, relative to the amplitude.
    pub deviation: f64,
    /// Harmonics kept, $H$ (odd ones for an odd element, all from 0 otherwise).
    pub harmonics: usize,
    /// Change of the amplitude from $H/2$ to $H$ harmonics, relative.
    pub truncation: f64,
    /// The complex coefficients of $e(\theta)$: $E_1, E_3, \dots$ for an odd element,
    /// $E_0, E_1, E_2, \dots$ otherwise ($E_0$ real, the bias $E_0/2$).
    pub coefficients: Vec<Complex64>,
}

/// Which harmonics the waveform has.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Basis {
    /// Odd harmonics $1, 3, 5, \dots$ (an odd element: half-wave symmetric orbits); entry $j$
    /// is harmonic $2j + 1$.
    Odd,
    /// Every harmonic $0, 1, 2, \dots$ (an element without odd symmetry: the orbit has a bias
    /// $E_0/2$ and even harmonics); entry $j$ is harmonic $j$.
    All,
}

impl Basis {
    /// The harmonic number of entry `j`.
    fn k(self, j: usize) -> usize {
        match self {
            Basis::Odd => 2 * j + 1,
            Basis::All => j,
        }
    }

    /// The entry of the fundamental, whose coefficient $E_1 = a_1 > 0$ fixes the phase.
    fn first(self) -> usize {
        match self {
            Basis::Odd => 0,
            Basis::All => 1,
        }
    }
}

/// $e(\theta)$ and $de/d\theta$ from the coefficients
/// ($e = [E_0/2] + \operatorname{Re}\sum_{k \ge 1} E_k e^{ik\theta}$).
fn eval(basis: Basis, c: &[Complex64], theta: f64) -> (f64, f64) {
    let z = Complex64::from_polar(1.0, theta);
    let (mut w, step, skip) = match basis {
        Basis::Odd => (z, z * z, 0),
        Basis::All => (z, z, 1),
    };
    let (mut v, mut dv) = if skip == 1 { (0.5 * c.first().map_or(0.0, |c0| c0.re), 0.0) } else { (0.0, 0.0) };
    for (j, cj) in c.iter().enumerate().skip(skip) {
        let k = basis.k(j) as f64;
        let p = cj * w;
        v += p.re;
        dv -= k * p.im;
        w *= step;
    }
    (v, dv)
}

/// $e(\theta)$ alone, at `P` angles at once: for each angle the operations of [`eval`] that
/// give its value, in the same order (so the same bits), the angles interleaved so that
/// their recurrences overlap instead of waiting on each other.
#[inline]
fn values<const P: usize>(basis: Basis, c: &[Complex64], theta: [f64; P]) -> [f64; P] {
    let z: [Complex64; P] = theta.map(|t| Complex64::from_polar(1.0, t));
    let (mut w, step, skip) = match basis {
        Basis::Odd => (z, z.map(|z| z * z), 0),
        Basis::All => (z, z, 1),
    };
    let mut v = [if skip == 1 { 0.5 * c.first().map_or(0.0, |c0| c0.re) } else { 0.0 }; P];
    for cj in c.iter().skip(skip) {
        for p in 0..P {
            v[p] += (cj * w[p]).re;
            w[p] *= step[p];
        }
    }
    v
}

/// $e(\theta)$ alone: [`eval`]'s first value.
#[inline]
fn value(basis: Basis, c: &[Complex64], theta: f64) -> f64 {
    values(basis, c, [theta])[0]
}

/// $e$ at every angle of `theta`, eight at a time ([`values`]).
fn values_at(basis: Basis, c: &[Complex64], theta: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(theta.len());
    let mut chunks = theta.chunks_exact(8);
    for ch in &mut chunks {
        let t: [f64; 8] = std::array::from_fn(|i| ch[i]);
        out.extend_from_slice(&values(basis, c, t));
    }
    out.extend(chunks.remainder().iter().map(|&t| value(basis, c, t)));
    out
}

/// The Galerkin data of $u = f(e(\theta))$: the coefficients $U_k$ (odd $k < 2H$), the
/// coefficients $F_p$ (even $p < 4H$) of the local gain $\partial u/\partial e$, and for
/// backlash the hold term (the held output depends on $e$ at its maximum $\theta_M$):
/// $\partial U_k/\partial x \mathrel{+}= \frac{\partial e(\theta_M)}{\partial x}\\,KH_k$.
struct Coeffs {
    u: Vec<Complex64>,
    fp: Vec<Complex64>,
    hold: Option<(f64, Vec<Complex64>)>,
}

/// [`Coeffs`] of the element for the waveform `c`; `None` when backlash cannot follow it
/// (the amplitude does not exceed half the gap, or $e$ has more than one maximum per period).
fn coefficients(basis: Basis, el: &Element, bps: &[f64], c: &[Complex64]) -> Option<Coeffs> {
    if let Element::Backlash { slope, gap } = *el {
        return (basis == Basis::Odd).then(|| backlash_coefficients(slope, gap, c)).flatten();
    }
    let (u, fp) = memoryless_coefficients(basis, el, bps, c);
    Some(Coeffs { u, fp, hold: None })
}

/// $\int_a^b e^{-ik\theta}\\,d\theta$.
fn exp_integral(k: f64, a: f64, b: f64) -> Complex64 {
    if k == 0.0 {
        return Complex64::new(b - a, 0.0);
    }
    (Complex64::from_polar(1.0, -k * b) - Complex64::from_polar(1.0, -k * a)) * Complex64::new(0.0, 1.0 / k)
}

/// The maximum of $e(\theta)$ and where: the largest of 32 samples per harmonic, refined by
/// bisection on $e'$.
fn maximum(c: &[Complex64]) -> (f64, f64) {
    let basis = Basis::Odd;
    let n = 32 * c.len().max(8);
    let two_pi = 2.0 * std::f64::consts::PI;
    let (mut imax, mut vmax) = (0usize, f64::NEG_INFINITY);
    for i in 0..n {
        let v = eval(basis, c, two_pi * i as f64 / n as f64).0;
        if v > vmax {
            (imax, vmax) = (i, v);
        }
    }
    let (mut a, mut b) = (two_pi * (imax as f64 - 1.0) / n as f64, two_pi * (imax as f64 + 1.0) / n as f64);
    // e' > 0 before the maximum, < 0 after.
    for _ in 0..80 {
        let m = 0.5 * (a + b);
        if eval(basis, c, m).1 > 0.0 {
            a = m;
        } else {
            b = m;
        }
    }
    let tm = 0.5 * (a + b);
    (tm, eval(basis, c, tm).0.max(vmax))
}

/// Where backlash re-engages after the maximum $e_M$ at $\theta_M$: $e(\theta_1) = e_M - b$ on
/// $(\theta_M, \theta_M + \pi)$, where $e$ falls monotonically (bisection).
fn reengagement(c: &[Complex64], tm: f64, em: f64, gap: f64) -> f64 {
    let basis = Basis::Odd;
    let (mut a, mut b) = (tm, tm + std::f64::consts::PI);
    for _ in 0..100 {
        let m = 0.5 * (a + b);
        if eval(basis, c, m).0 > em - gap {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// Backlash of slope $K$ and gap $b$ driven by the half-wave symmetric $e(\theta)$ with one
/// maximum $e_M$ at $\theta_M$ per period: from $\theta_M$ it holds $K(e_M - b/2)$ until $e$
/// has fallen by $b$ (at $\theta_1$), then follows $K(e + b/2)$ down to the minimum at
/// $\theta_M + \pi$; the other half mirrors it. The hold is integrated in closed form, the
/// contact by Gauss–Legendre.
fn backlash_coefficients(k: f64, gap: f64, c: &[Complex64]) -> Option<Coeffs> {
    let basis = Basis::Odd;
    let h = c.len();
    let pi = std::f64::consts::PI;
    let (tm, em) = maximum(c);
    if !(em > 0.5 * gap) {
        return None;
    }
    // One maximum per period: e falls monotonically over (tm, tm + pi).
    let grid = 32 * h.max(8);
    for i in 1..grid {
        if eval(basis, c, tm + pi * i as f64 / grid as f64).1 > 1e-9 * em {
            return None;
        }
    }
    let t1 = reengagement(c, tm, em, gap);
    let held = k * (em - 0.5 * gap);
    let mut u: Vec<Complex64> = (0..h).map(|j| exp_integral((2 * j + 1) as f64, tm, t1) * (2.0 / pi * held)).collect();
    let hold: Vec<Complex64> = (0..h).map(|j| exp_integral((2 * j + 1) as f64, tm, t1) * (2.0 / pi * k)).collect();
    // Indexed by p; the odd ones vanish (the contact indicator repeats every half-period).
    let fp: Vec<Complex64> = (0..4 * h)
        .map(|p| if p % 2 == 0 { exp_integral(p as f64, t1, tm + pi) * (2.0 / pi * k) } else { Complex64::default() })
        .collect();
    let pieces = ((tm + pi - t1) / (pi / (16.0 * h as f64))).ceil().max(1.0) as usize;
    let step = (tm + pi - t1) / pieces as f64;
    for piece in 0..pieces {
        let mid = t1 + step * (piece as f64 + 0.5);
        for (x, wt) in GL8 {
            let th = mid + 0.5 * step * x;
            let out = k * (eval(basis, c, th).0 + 0.5 * gap);
            let q = 2.0 / pi * wt * 0.5 * step * out;
            let zi = Complex64::from_polar(1.0, -th);
            let zi2 = zi * zi;
            let mut r = zi;
            for uk in u.iter_mut() {
                *uk += r * q;
                r *= zi2;
            }
        }
    }
    Some(Coeffs { u, fp, hold: Some((tm, hold)) })
}

/// The coefficients $U_k$ of $f(e(\theta))$ (the harmonics of `basis`) and $F_p$ of
/// $f'(e(\theta))$ (indexed by $p$, up to twice the highest harmonic) for a memoryless element,
/// by Gauss–Legendre on the pieces between breakpoint crossings: over $[0, \pi]$ doubled for
/// odd harmonics (the odd harmonics of $u$ and the even ones of $f'$ repeat over the second
/// half-period), over $[0, 2\pi]$ otherwise.
fn memoryless_coefficients(
    basis: Basis,
    el: &Element,
    bps: &[f64],
    c: &[Complex64],
) -> (Vec<Complex64>, Vec<Complex64>) {
    let h = c.len();
    // Subintervals on which the highest harmonic of u turns by at most pi/4 (pi/2 for those of
    // f', which only steer Newton); twice as many for a custom characteristic: its kinks are
    // located from the expression by sign changes, so one whose argument only touches zero
    // (`sqrt((x - 0.3)^2)`) is not found and may fall inside a piece.
    let m = if matches!(el, Element::Custom(_)) { 16 } else { 8 } * h.max(4);
    let pi = std::f64::consts::PI;
    let (span, factor, pstep) = match basis {
        Basis::Odd => (pi, 2.0 / pi, 2usize),
        Basis::All => (2.0 * pi, 1.0 / pi, 1usize),
    };
    let kmax = basis.k(h - 1);
    // Cut points: the uniform grid plus every breakpoint crossing.
    let mut cuts: Vec<f64> = (0..=m).map(|i| span * i as f64 / m as f64).collect();
    let mut jumps: Vec<(f64, f64)> = Vec::new();
    let vals: Vec<f64> = values_at(basis, c, &cuts);
    for &b in bps {
        for i in 0..m {
            let (fa, fb) = (vals[i] - b, vals[i + 1] - b);
            if (fa < 0.0) != (fb < 0.0) {
                let (mut lo, mut hi) = (cuts[i], cuts[i + 1]);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if mid <= lo || mid >= hi {
                        break;
                    }
                    if ((value(basis, c, mid) - b) < 0.0) == (fa < 0.0) {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                let tc = 0.5 * (lo + hi);
                cuts.push(tc);
                jumps.push((tc, b));
            }
        }
    }
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let mut u = vec![Complex64::new(0.0, 0.0); h];
    let mut fp = vec![Complex64::new(0.0, 0.0); 2 * kmax + 1];
    let ustart = if basis == Basis::Odd { 1 } else { 0 };
    for w in cuts.windows(2) {
        let (a, b) = (w[0], w[1]);
        if !(b > a) {
            continue;
        }
        let at = value(basis, c, 0.5 * (a + b));
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        // The eight nodes together: each coefficient receives the nodes' terms in node order,
        // each node's powers are the same recurrence, so the sums are those of a loop over
        // the nodes one by one, to the bit.
        let th: [f64; 8] = GL8.map(|(x, _)| mid + half * x);
        let ev = values(basis, c, th);
        let mut uq = [0.0; 8];
        let mut dq = [0.0; 8];
        for i in 0..8 {
            let fv = el.branch(at, ev[i]);
            let step = 1e-6 * (1.0 + ev[i].abs());
            let dfv = (el.branch(at, ev[i] + step) - el.branch(at, ev[i] - step)) / (2.0 * step);
            let q = factor * GL8[i].1 * half;
            uq[i] = q * fv;
            dq[i] = q * dfv;
        }
        let zi: [Complex64; 8] = th.map(|t| Complex64::from_polar(1.0, -t));
        let zstep = if basis == Basis::Odd { zi.map(|z| z * z) } else { zi };
        let mut r = if ustart == 1 { zi } else { [Complex64::new(1.0, 0.0); 8] };
        for uk in u.iter_mut() {
            for i in 0..8 {
                *uk += r[i] * uq[i];
                r[i] *= zstep[i];
            }
        }
        let zp: [Complex64; 8] = th.map(|t| Complex64::from_polar(1.0, -(pstep as f64) * t));
        let mut r = [Complex64::new(1.0, 0.0); 8];
        for fk in fp.iter_mut().step_by(pstep) {
            for i in 0..8 {
                *fk += r[i] * dq[i];
                r[i] *= zp[i];
            }
        }
    }
    // A jump J of f at a breakpoint b is J delta(e - b) in f', i.e. J / |e'| at each crossing
    // (the motion of the crossing changes the integral of u by exactly that).
    for (tc, b) in jumps {
        let eps = 1e-9 * (1.0 + b.abs());
        let jump = el.characteristic(b + eps) - el.characteristic(b - eps);
        let slope = eval(basis, c, tc).1.abs();
        if jump.abs() <= 1e-12 * (1.0 + jump.abs()) || !(slope > 0.0) {
            continue;
        }
        let zp = Complex64::from_polar(1.0, -(pstep as f64) * tc);
        let mut r = Complex64::new(1.0, 0.0);
        for fk in fp.iter_mut().step_by(pstep) {
            *fk += r * (factor * jump / slope);
            r *= zp;
        }
    }
    (u, fp)
}

/// $F_p$ for any $p$ (negative: the conjugate; beyond the computed ones: 0).
fn f_at(fp: &[Complex64], p: i64) -> Complex64 {
    let idx = p.unsigned_abs() as usize;
    let v = fp.get(idx).copied().unwrap_or_default();
    if p < 0 {
        v.conj()
    } else {
        v
    }
}

/// One unknown of the balance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Var {
    /// $\operatorname{Re}E$ of entry `j`.
    Re(usize),
    /// $\operatorname{Im}E$ of entry `j`.
    Im(usize),
    /// The frequency.
    Omega,
}

/// The unknowns, in order: $a_1 = E_1$ (real: the phase), $\omega$, then the real and imaginary
/// parts of the other harmonics; with every harmonic the bias $E_0$ (real) comes first. The
/// equations are the real and imaginary parts of $R_k$ in entry order ($R_0$: its real part).
fn unknowns(basis: Basis, h: usize) -> Vec<Var> {
    let mut v = Vec::with_capacity(2 * h);
    if basis == Basis::All {
        v.push(Var::Re(0));
    }
    v.push(Var::Re(basis.first()));
    v.push(Var::Omega);
    for j in basis.first() + 1..h {
        v.push(Var::Re(j));
        v.push(Var::Im(j));
    }
    v
}

/// Newton's method on $R_k = E_k + G(jk\omega)U_k$ (for $k = 0$ with an integrating plant:
/// $R_0 = U_0$, the input's mean must vanish) at the harmonics of `c` from `c` and `w`; at most
/// `max_steps` steps, each halved (at most 12 times) until $\\|R\\|$ decreases. Returns the
/// coefficients, the frequency, the final $\\|R\\|_\infty$ and the coefficients $U_k$ of the
/// element's output on the final waveform (which [`plant_state_from`] needs).
fn newton(
    basis: Basis,
    (g, el, bps): (&Tf, &Element, &[f64]),
    (mut c, mut w): (Vec<Complex64>, f64),
    max_steps: usize,
) -> Option<(Vec<Complex64>, f64, f64, Vec<Complex64>)> {
    let h = c.len();
    let first = basis.first();
    let g0 = g.freq(0.0);
    let integrating = !(g0.re.is_finite() && g0.im.is_finite());
    let gain = |j: usize, w: f64| if basis.k(j) == 0 { g0 } else { g.freq(basis.k(j) as f64 * w) };
    // The residual with the coefficients it was computed from (the Jacobian at an accepted
    // point reuses them).
    let residual = |c: &[Complex64], w: f64| -> Option<(Vec<Complex64>, Coeffs)> {
        let co = coefficients(basis, el, bps, c)?;
        let r = (0..h)
            .map(|j| if basis.k(j) == 0 && integrating { co.u[j] } else { c[j] + gain(j, w) * co.u[j] })
            .collect();
        Some((r, co))
    };
    let norm = |r: &[Complex64]| r.iter().fold(0.0f64, |a, v| a.max(v.norm()));
    let vars = unknowns(basis, h);
    let n = vars.len();
    let (mut r, mut co) = residual(&c, w)?;
    for _ in 0..max_steps {
        let scale = c[first].re.abs().max(f64::MIN_POSITIVE);
        if norm(&r) <= 1e-13 * scale {
            let fin = norm(&r);
            return Some((c, w, fin, co.u));
        }
        let Coeffs { u, fp, hold } = &co;
        let mut jac = DMatrix::<f64>::zeros(n, n);
        let mut row = 0;
        for j in 0..h {
            let kj = basis.k(j) as i64;
            let bias_only = kj == 0 && integrating;
            let gj = if bias_only { Complex64::new(1.0, 0.0) } else { gain(j, w) };
            let eye = if bias_only { 0.0 } else { 1.0 };
            let mut d = vec![Complex64::default(); n];
            for (col, var) in vars.iter().enumerate() {
                d[col] = match *var {
                    Var::Omega if kj == 0 => Complex64::default(),
                    Var::Omega => g.freq_derivative(kj as f64 * w) * kj as f64 * u[j],
                    Var::Re(m) | Var::Im(m) => {
                        let km = basis.k(m) as i64;
                        let (plus, minus) = (f_at(fp, kj + km), f_at(fp, kj - km));
                        let mut du = match *var {
                            Var::Re(_) if km == 0 => f_at(fp, kj) * 0.5,
                            Var::Re(_) => (minus + plus) * 0.5,
                            _ => (minus - plus) * Complex64::new(0.0, 0.5),
                        };
                        if let Some((tm, kh)) = &hold {
                            // e(theta_M) = Re sum E_m e^{i k_m theta_M}.
                            let phase = km as f64 * tm;
                            du += kh[j] * if matches!(var, Var::Re(_)) { phase.cos() } else { -phase.sin() };
                        }
                        let own = if m == j {
                            if matches!(var, Var::Re(_)) {
                                Complex64::new(eye, 0.0)
                            } else {
                                Complex64::new(0.0, eye)
                            }
                        } else {
                            Complex64::default()
                        };
                        own + gj * du
                    }
                };
            }
            for (col, dv) in d.iter().enumerate() {
                jac[(row, col)] = dv.re;
            }
            row += 1;
            if kj != 0 {
                for (col, dv) in d.iter().enumerate() {
                    jac[(row, col)] = dv.im;
                }
                row += 1;
            }
        }
        let rhs = DVector::from_iterator(
            n,
            r.iter().enumerate().flat_map(|(j, v)| if basis.k(j) == 0 { vec![-v.re] } else { vec![-v.re, -v.im] }),
        );
        let step = jac.lu().solve(&rhs)?;
        let old = norm(&r);
        let mut lambda = 1.0;
        let mut accepted = false;
        for _ in 0..12 {
            let mut cn = c.clone();
            let mut wn = w;
            for (col, var) in vars.iter().enumerate() {
                match *var {
                    Var::Re(m) => cn[m].re += lambda * step[col],
                    Var::Im(m) => cn[m].im += lambda * step[col],
                    Var::Omega => wn += lambda * step[col],
                }
            }
            if wn > 0.0 && cn[first].re > 0.0 {
                let Some((rn, con)) = residual(&cn, wn) else {
                    lambda *= 0.5;
                    continue;
                };
                if norm(&rn) < old {
                    (c, w, r, co) = (cn, wn, rn, con);
                    accepted = true;
                    break;
                }
            }
            lambda *= 0.5;
        }
        if !accepted {
            break;
        }
    }
    let scale = c[first].re.abs().max(f64::MIN_POSITIVE);
    let fin = norm(&r);
    (fin <= 1e-10 * scale).then_some((c, w, fin, co.u))
}

/// Half peak-to-peak of $e(\theta)$: the largest and smallest of 16 samples per harmonic
/// entry over a period, each refined by golden section.
fn peak(basis: Basis, c: &[Complex64]) -> f64 {
    let n = 32 * c.len().max(8);
    let two_pi = 2.0 * std::f64::consts::PI;
    let thetas: Vec<f64> = (0..n).map(|i| two_pi * i as f64 / n as f64).collect();
    let samples = values_at(basis, c, &thetas);
    let extreme = |sign: f64| -> f64 {
        let (mut imax, mut vmax) = (0usize, f64::NEG_INFINITY);
        for (i, e) in samples.iter().enumerate() {
            let v = sign * e;
            if v > vmax {
                (imax, vmax) = (i, v);
            }
        }
        let (mut a, mut b) = (two_pi * (imax as f64 - 1.0) / n as f64, two_pi * (imax as f64 + 1.0) / n as f64);
        let gr = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..80 {
            let (p, q) = (b - gr * (b - a), a + gr * (b - a));
            let [ep, eq] = values(basis, c, [p, q]);
            if sign * ep > sign * eq {
                b = q;
            } else {
                a = p;
            }
        }
        vmax.max(sign * value(basis, c, 0.5 * (a + b)))
    };
    0.5 * (extreme(1.0) + extreme(-1.0))
}

/// The periodic orbit near a describing-function prediction $(A, \omega)$ by harmonic balance
/// (module docs), stable or not, for a memoryless element or backlash, with its check by
/// the method of steps and its stability from that run. `Ok(None)`: Newton's method finds no
/// balance near the prediction, or the balance is not confirmed by the simulation (its first
/// period deviates by more than 1 % of the amplitude).
///
/// # Errors
/// An element with memory other than backlash; non-positive guesses;
/// a plant that is not strictly proper.
pub fn harmonic_balance(
    g: &Tf,
    el: &Element,
    amplitude: f64,
    frequency: f64,
) -> Result<Option<BalancedOrbit>, OrbitError> {
    harmonic_balance_biased(g, el, amplitude, frequency, 0.0)
}

/// [`harmonic_balance`] from a prediction with bias: $e \approx B + A\sin\omega t$ (the
/// bias is used by an element without odd symmetry, whose orbits keep every harmonic).
///
/// # Errors
/// As [`harmonic_balance`]; a non-finite bias.
pub fn harmonic_balance_biased(
    g: &Tf,
    el: &Element,
    amplitude: f64,
    frequency: f64,
    bias: f64,
) -> Result<Option<BalancedOrbit>, OrbitError> {
    positive("amplitude_guess", amplitude)?;
    positive("frequency_guess", frequency)?;
    if !bias.is_finite() {
        return Err(OrbitError::InvalidOption { field: "bias", requirement: "finite", value: bias });
    }
    lure_sim::strictly_proper_part(g)?;
    let (basis, bps) = setup(el, amplitude + bias.abs())?;
    let mut c = vec![Complex64::new(0.0, 0.0); basis.first() + 1];
    c[basis.first()] = Complex64::new(amplitude, 0.0);
    if basis == Basis::All {
        c[0] = Complex64::new(2.0 * bias, 0.0);
    }
    let mut w = frequency;
    let mut last_amp = f64::NAN;
    let mut newton_residual = f64::NAN;
    let mut result = None;
    // The output's coefficients on the last waveform (Newton's last residual computed them;
    // the plant state below needs the same numbers).
    let mut u = Vec::new();
    for h in [16usize, 32, 64, 128] {
        c.resize(h, Complex64::new(0.0, 0.0));
        // From the prediction: up to 40 steps; from the balance at half as many harmonics, the
        // new ones small, Newton converges in a few.
        let max_steps = if h == 16 { 40 } else { 10 };
        let Some((cn, wn, r, un)) = newton(basis, (g, el, &bps), (c.clone(), w), max_steps) else { return Ok(None) };
        (c, w, newton_residual, u) = (cn, wn, r, un);
        let amp = peak(basis, &c);
        let change = ((amp - last_amp) / amp).abs();
        result = Some((h, change, amp));
        if change < 1e-9 {
            break;
        }
        last_amp = amp;
    }
    let Some((harmonics, truncation, amplitude)) = result else { return Ok(None) };
    // The same oscillation as predicted (a delay loop has many balances).
    if (w / frequency - 1.0).abs() > 0.5 {
        return Ok(None);
    }
    let x0 = plant_state_from(basis, g, &c, w, &u)?;
    let (deviation, stable) = check_by_simulation(basis, (g, el, &bps), &c, w, amplitude, &x0)?;
    if !(deviation <= 0.01) {
        return Ok(None);
    }
    Ok(Some(BalancedOrbit {
        orbit: PeriodicOrbit {
            period: 2.0 * std::f64::consts::PI / w,
            frequency: w,
            amplitude,
            fundamental_amplitude: c[basis.first()].norm(),
            floquet: Vec::new(),
            stable,
            state: x0,
            residual: newton_residual / c[basis.first()].re,
        },
        deviation,
        harmonics,
        truncation,
        coefficients: c,
    }))
}

/// A harmonic balance continued from a prediction (16 then 32 harmonics, each from the last),
/// as a start for shooting: the plant state where $e$ rises through its mean (for backlash: at
/// its minimum, the shooting's section) and the frequency. `Ok(None)` when Newton's method
/// finds no balance near the prediction.
///
/// # Errors
/// As [`harmonic_balance_biased`].
pub(crate) fn balance_state(
    g: &Tf,
    el: &Element,
    amplitude: f64,
    frequency: f64,
    bias: f64,
) -> Result<Option<(Vec<f64>, f64)>, OrbitError> {
    positive("amplitude_guess", amplitude)?;
    positive("frequency_guess", frequency)?;
    lure_sim::strictly_proper_part(g)?;
    let (basis, bps) = setup(el, amplitude + bias.abs())?;
    let mut c = vec![Complex64::new(0.0, 0.0); basis.first() + 1];
    c[basis.first()] = Complex64::new(amplitude, 0.0);
    if basis == Basis::All {
        c[0] = Complex64::new(2.0 * bias, 0.0);
    }
    let mut w = frequency;
    for h in [16usize, 32] {
        c.resize(h, Complex64::new(0.0, 0.0));
        let steps = if h == 16 { 40 } else { 10 };
        let Some((cn, wn, _, _)) = newton(basis, (g, el, &bps), (c.clone(), w), steps) else { return Ok(None) };
        (c, w) = (cn, wn);
    }
    if (w / frequency - 1.0).abs() > 0.5 {
        return Ok(None);
    }
    // Where to start: the upward crossing of the mean nearest theta = -pi/2 (for backlash, the
    // minimum), found on a fine grid and bisected.
    let level = if basis == Basis::All { 0.5 * c[0].re } else { 0.0 };
    let two_pi = 2.0 * std::f64::consts::PI;
    let n = 64 * c.len();
    let theta = if matches!(el, Element::Backlash { .. }) {
        let (tm, _) = maximum(&c);
        tm + std::f64::consts::PI
    } else {
        let mut best: Option<f64> = None;
        let thetas: Vec<f64> = (0..=n).map(|i| two_pi * i as f64 / n as f64).collect();
        let samples = values_at(basis, &c, &thetas);
        for i in 0..n {
            let (t0, t1) = (thetas[i], thetas[i + 1]);
            let (v0, v1) = (samples[i] - level, samples[i + 1] - level);
            if v0 < 0.0 && v1 >= 0.0 {
                let (mut a, mut b) = (t0, t1);
                for _ in 0..80 {
                    let m = 0.5 * (a + b);
                    if value(basis, &c, m) - level < 0.0 {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                let cand = 0.5 * (a + b);
                let far = |t: f64| {
                    ((t - 1.5 * std::f64::consts::PI).rem_euclid(two_pi))
                        .min((1.5 * std::f64::consts::PI - t).rem_euclid(two_pi))
                };
                if best.is_none_or(|b| far(cand) < far(b)) {
                    best = Some(cand);
                }
            }
        }
        let Some(t) = best else { return Ok(None) };
        t
    };
    // Shift the time origin to theta: E_k -> E_k e^{i k theta}.
    let shifted: Vec<Complex64> =
        c.iter().enumerate().map(|(j, cj)| cj * Complex64::from_polar(1.0, basis.k(j) as f64 * theta)).collect();
    let x = match plant_state(basis, (g, el, &bps), &shifted, w) {
        Ok(x) => x,
        Err(err) if err.is_not_computed() => return Ok(None),
        Err(err) => return Err(err),
    };
    Ok(x.iter().all(|v| v.is_finite()).then_some((x, w)))
}

/// The plant state at $\theta = 0$: $x = \operatorname{Re}\sum_k (jk\omega I - A)^{-1}B\\,U_k e^{-jk\omega L}$
/// (the bias: $-A^{-1}BU_0/2$).
fn plant_state(
    basis: Basis,
    (g, el, bps): (&Tf, &Element, &[f64]),
    c: &[Complex64],
    w: f64,
) -> Result<Vec<f64>, OrbitError> {
    let Some(Coeffs { u, .. }) = coefficients(basis, el, bps, c) else {
        return Err(NotComputed::WaveformNotFollowed.into());
    };
    plant_state_from(basis, g, c, w, &u)
}

/// [`plant_state`] from the element's output coefficients `u` on the waveform `c` (as
/// [`coefficients`] gives them).
fn plant_state_from(basis: Basis, g: &Tf, c: &[Complex64], w: f64, u: &[Complex64]) -> Result<Vec<f64>, OrbitError> {
    let ss = lure_sim::strictly_proper_part(g)?.to_state_space()?;
    let n = ss.order();
    let a = ss.a.map(|v| Complex64::new(v, 0.0));
    let b = ss.b.map(|v| Complex64::new(v, 0.0));
    let mut x = vec![0.0; n];
    for (j, uj) in u.iter().enumerate() {
        let kw = basis.k(j) as f64 * w;
        if basis.k(j) == 0 {
            // The bias: the steady state A x + B v = 0 with -C x = E_0/2 (bordered, so that an
            // integrating plant, whose balance has U_0 = 0, is covered); without a bias through
            // the plant (a zero at s = 0) the plain steady state -A^{-1} B U_0/2.
            let mut big = DMatrix::<f64>::zeros(n + 1, n + 1);
            big.view_mut((0, 0), (n, n)).copy_from(&ss.a);
            for i in 0..n {
                big[(i, n)] = ss.b[i];
                big[(n, i)] = ss.c[i];
            }
            let mut rhs = DVector::<f64>::zeros(n + 1);
            rhs[n] = -0.5 * c[0].re;
            if let Some(sol) = big.lu().solve(&rhs).filter(|v| v.iter().all(|x| x.is_finite())) {
                for i in 0..n {
                    x[i] += sol[i];
                }
                continue;
            }
        }
        let m = DMatrix::<Complex64>::identity(n, n) * Complex64::new(0.0, kw) - &a;
        let weight = if basis.k(j) == 0 { 0.5 } else { 1.0 };
        let rhs = &b * (uj * Complex64::from_polar(weight, -kw * g.delay()));
        let Some(xk) = m.lu().solve(&rhs) else {
            return Err(NotComputed::PoleOnHarmonic.into());
        };
        for i in 0..n {
            x[i] += xk[i].re;
        }
    }
    Ok(x)
}

/// The basis of the element's orbits and its breakpoints out to 100 times `size`; an element
/// with memory other than backlash is refused.
fn setup(el: &Element, size: f64) -> Result<(Basis, Vec<f64>), OrbitError> {
    if el.has_memory() && !matches!(el, Element::Backlash { .. }) {
        return Err(NotComputed::BalanceNeedsMemorylessOrBacklash.into());
    }
    let basis = if el.is_odd() { Basis::Odd } else { Basis::All };
    let mut bps = el.breakpoints(100.0 * (size + el.threshold()));
    bps.truncate(1000);
    Ok((basis, bps))
}

/// The waveform as the past of a run in time $s$: $e(\omega s)$, or $\dot e = \omega e'(\omega s)$.
fn waveform_past(basis: Basis, c: &[Complex64], w: f64, s: f64, rate: bool) -> f64 {
    if rate {
        w * eval(basis, c, w * s).1
    } else {
        value(basis, c, w * s)
    }
}

/// What a run of the method of steps needs to start on a waveform (its past over $[-L, 0]$ is
/// the waveform itself).
struct OrbitStart {
    x0: Vec<f64>,
    crossings: Vec<f64>,
    state: State,
    switches: Vec<(f64, State)>,
    level: f64,
}

/// The plant state at 0 (`x0`, or [`plant_state`] when not given), the breakpoint crossings of
/// the past (memoryless elements), the element's state and switches there (backlash) and the
/// mean level of the waveform `c`.
fn orbit_start(
    basis: Basis,
    (g, el, bps): (&Tf, &Element, &[f64]),
    c: &[Complex64],
    w: f64,
    x0: Option<&[f64]>,
) -> Result<OrbitStart, OrbitError> {
    let l = g.delay();
    let past = |s: f64| value(basis, c, w * s);
    // Breakpoint crossings of the past over (-L, 0), on a fine grid then bisection. The past is
    // periodic: one period (or the whole of (-L, 0) if shorter) is scanned and its crossings
    // repeated every period.
    let mut crossings = Vec::new();
    if l > 0.0 && !bps.is_empty() {
        let period = std::f64::consts::TAU / w;
        let span = period.min(l);
        let steps = ((span * w / std::f64::consts::PI) * 64.0 * c.len() as f64).ceil().min(1e6) as usize;
        // The samples of the past, shared by every breakpoint.
        let times: Vec<f64> =
            (0..=steps).map(|i| if i == 0 { -l } else { -l + span * i as f64 / steps as f64 }).collect();
        let thetas: Vec<f64> = times.iter().map(|s| w * s).collect();
        let grid: Vec<(f64, f64)> = times.into_iter().zip(values_at(basis, c, &thetas)).collect();
        for &b in bps {
            let mut first = Vec::new();
            let mut prev = (-l, grid[0].1 - b);
            for &(s, ps) in &grid[1..] {
                let v = ps - b;
                if (prev.1 < 0.0) != (v < 0.0) {
                    let (mut lo, mut hi) = (prev.0, s);
                    for _ in 0..60 {
                        let mid = 0.5 * (lo + hi);
                        if (past(mid) - b < 0.0) == (prev.1 < 0.0) {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    first.push(0.5 * (lo + hi));
                }
                prev = (s, v);
            }
            let periods = if span < l { (l / period).ceil() as usize + 1 } else { 1 };
            for k in 0..periods {
                crossings.extend(first.iter().map(|&s| s + k as f64 * period).filter(|&s| s < 0.0));
            }
        }
    }
    let x0 = match x0 {
        Some(x) => x.to_vec(),
        None => plant_state(basis, (g, el, bps), c, w)?,
    };
    let (state, switches) = match *el {
        Element::Backlash { slope, gap } => backlash_past(slope, gap, c, w, l)?,
        _ => (State::Memoryless, Vec::new()),
    };
    let level = if basis == Basis::All { 0.5 * c[0].re } else { 0.0 };
    Ok(OrbitStart { x0, crossings, state, switches, level })
}

/// Runs the loop by the method of steps from the balanced orbit `b` scaled by `scale`: its
/// waveform over $[-L, 0]$ as the past and its plant state at 0, both times `scale` (1: the
/// orbit itself), to `t_end`, sampled every `dt`. Started just above or below an unstable
/// orbit, the loop departs one way or the other; started on a stable one, it stays.
///
/// # Errors
/// Non-positive or non-finite `scale`, `t_end` or `dt`; an element the balance does not
/// cover; the simulator's errors.
pub fn run_from_balance(
    g: &Tf,
    el: &Element,
    b: &BalancedOrbit,
    scale: f64,
    (t_end, dt): (f64, f64),
) -> Result<lure_sim::Trace, OrbitError> {
    positive("scale", scale)?;
    positive("t_end", t_end)?;
    positive("dt", dt)?;
    let (basis, bps) = setup(el, scale * b.orbit.amplitude)?;
    let c: Vec<Complex64> = b.coefficients.iter().map(|v| v * scale).collect();
    let w = b.orbit.frequency;
    let past = |s: f64, rate: bool| waveform_past(basis, &c, w, s, rate);
    let OrbitStart { x0, crossings, state, switches, level } = orbit_start(basis, (g, el, &bps), &c, w, None)?;
    let start = Start { x0, past: &past, state, switches, crossings, level };
    Ok(run_delayed_from(g, el, (0.0, Some(&start)), (t_end, dt), f64::INFINITY)?.trace)
}

/// Runs the loop by the method of steps from the orbit's past (its waveform over $[-L, 0]$,
/// the plant state `x0` from [`plant_state`]) and returns the largest deviation of $e$ from the
/// waveform over the first period (relative to the amplitude) and whether the orbit attracts
/// (from a start perturbed by $10^{-7}$, by [`attracts`]).
fn check_by_simulation(
    basis: Basis,
    (g, el, bps): (&Tf, &Element, &[f64]),
    c: &[Complex64],
    w: f64,
    amplitude: f64,
    x0: &[f64],
) -> Result<(f64, bool), OrbitError> {
    let past = |s: f64, rate: bool| waveform_past(basis, c, w, s, rate);
    let OrbitStart { x0: x_orbit, crossings, state, switches, level } =
        orbit_start(basis, (g, el, bps), c, w, Some(x0))?;
    let period = 2.0 * std::f64::consts::PI / w;
    // Crossings of the mean level, per period, counted on the waveform.
    let per_period = crossings_per_period(|t| value(basis, c, w * t), period, level, 64 * c.len());
    // The first period, unperturbed: the deviation from the waveform.
    let exact = Start { x0: x_orbit, past: &past, state, switches, crossings, level };
    let run = match run_delayed_from(g, el, (0.0, Some(&exact)), (period, period / 400.0), 1e3 * (1.0 + amplitude)) {
        Ok(r) => r,
        Err(err) if err.is_divergence() => return Ok((f64::INFINITY, false)),
        Err(err) => return Err(err.into()),
    };
    let deviation =
        run.trace.t.iter().zip(&run.trace.e).fold(0.0f64, |a, (t, e)| a.max((e - past(*t, false)).abs())) / amplitude;
    Ok((deviation, attracts(g, el, &exact, (period, amplitude), per_period)?))
}

/// Backlash on the balanced orbit over the past $[-L, 0]$: its state for the input at $-L$ and
/// its changes after (to hold at each extremum of $e$, to contact where $e$ has moved by the
/// gap since), in input time.
fn backlash_past(
    slope: f64,
    gap: f64,
    c: &[Complex64],
    w: f64,
    l: f64,
) -> Result<(State, Vec<(f64, State)>), OrbitError> {
    let pi = std::f64::consts::PI;
    let (tm, em) = maximum(c);
    let t1 = reengagement(c, tm, em, gap);
    let held = slope * (em - 0.5 * gap);
    // Events in theta: the maximum (j even) or minimum (j odd) at tm + j pi, then re-engagement
    // at t1 + j pi, driving down after a maximum, up after a minimum.
    let theta_l = -w * l;
    let j_lo = ((theta_l - tm) / pi).floor() as i64 - 1;
    let j_hi = ((0.0 - tm) / pi).ceil() as i64 + 1;
    let mut events: Vec<(f64, State)> = Vec::new();
    for j in j_lo..=j_hi {
        let sign = if j.rem_euclid(2) == 0 { 1.0 } else { -1.0 };
        let mode: i8 = if j.rem_euclid(2) == 0 { -1 } else { 1 };
        events.push((tm + j as f64 * pi, State::Backlash { y: sign * held, mode: 0 }));
        events.push((t1 + (j as f64) * pi, State::Backlash { y: sign * held, mode }));
    }
    events.sort_by(|p, q| p.0.total_cmp(&q.0));
    let Some(state) = events.iter().rev().find(|e| e.0 <= theta_l).map(|e| e.1) else {
        return Err(NotComputed::BacklashState.into());
    };
    let switches = events.iter().filter(|e| e.0 > theta_l && e.0 < 0.0).map(|e| (e.0 / w, e.1)).collect();
    Ok((state, switches))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
    use super::*;

    /// The crossings of the past found over one period and repeated are those of a scan of
    /// the whole delay: the same count and the same times to 1e-12.
    #[test]
    fn past_crossings_repeat_every_period() {
        let (l, w) = (2.0, 19.0); // about six periods in the delay
        let g = Tf::new(&[20.0], &[1.0, 1.0]).unwrap().with_delay(l).unwrap();
        let el = Element::saturation(1.0, 1.0).unwrap();
        let (basis, bps) = setup(&el, 1.5).unwrap();
        let c = vec![Complex64::new(1.5, 0.0), Complex64::from_polar(0.3, 0.7), Complex64::from_polar(0.1, -1.1)];
        let start = orbit_start(basis, (&g, &el, &bps), &c, w, None).unwrap();
        let mut brute = Vec::new();
        let steps = 2_000_000;
        for &b in &bps {
            let f = |s: f64| eval(basis, &c, w * s).0 - b;
            let mut prev = (-l, f(-l));
            for i in 1..=steps {
                let s = -l + l * i as f64 / steps as f64;
                let v = f(s);
                if (prev.1 < 0.0) != (v < 0.0) {
                    let (mut lo, mut hi) = (prev.0, s);
                    for _ in 0..60 {
                        let mid = 0.5 * (lo + hi);
                        if (f(mid) < 0.0) == (prev.1 < 0.0) {
                            lo = mid;
                        } else {
                            hi = mid;
                        }
                    }
                    brute.push(0.5 * (lo + hi));
                }
                prev = (s, v);
            }
        }
        assert!(brute.len() > 12, "{}", brute.len());
        assert_eq!(start.crossings.len(), brute.len());
        for (a, b) in start.crossings.iter().zip(&brute) {
            assert!(approx::abs_diff_eq!(a, b, epsilon = 1e-12), "{a} vs {b}");
        }
    }
}
