//! Limit-cycle prediction: every solution of $1 + N(A)\,G(j\omega) = 0$.
//!
//! * Real $N$ (memoryless elements): $G(j\omega)$ must be real, so $\omega$ is a real-axis
//!   crossing of $G$ (exact, from `lure-lti`) and $A$ solves $N(A) = -1/G(j\omega)$ — all its
//!   roots, bracketed on a logarithmic amplitude grid that includes each element's thresholds
//!   and extrema, then refined by Brent's method (saturation has one root per crossing, a relay
//!   with dead zone two, the quantiser several).
//! * Complex $N$ (memory): the polylines of $-1/N(A)$ and $G(j\omega)$ are intersected for
//!   starting points, then Newton's method in $(A, \omega)$ on the two real equations.
//!
//! Stability is Loeb's criterion (Loeb 1956; Gelb & Vander Velde 1968, §2.6): with
//! $1 + N(A)G(j\omega) = U + jV$, a cycle is stable when
//! $$\frac{\partial U}{\partial A}\frac{\partial V}{\partial \omega} - \frac{\partial U}{\partial \omega}\frac{\partial V}{\partial A} > 0,$$
//! the analytic form of the chapter's rule (the locus, followed towards larger $A$, leaves the
//! region encircled by $G$); the sign is fixed on Example 3 (stable). It is combined with the
//! requirement that the other roots of the quasi-linear loop $D(s) + N(A)\,N_G(s) = 0$ lie in
//! the left half-plane (checked for rational $G$), so that plants with integrators, unstable
//! poles or complex $N$ are judged correctly.

use crate::error::DfError;
use crate::n_of;
use lure_lti::{Crossing, NyquistOptions, Poly, Tf};
use lure_nonlinearities::{Element, Sector};
use nalgebra::DMatrix;
use num_complex::Complex64;

/// A predicted limit cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitCycle {
    /// Amplitude $A$ of the sinusoid at the nonlinearity's input.
    pub amplitude: f64,
    /// Frequency $\omega$, rad/s.
    pub frequency: f64,
    /// $N(A)$ there.
    pub n: Complex64,
    /// $G(j\omega)$ there ($= -1/N(A)$ to rounding).
    pub g: Complex64,
    /// Loeb's determinant $U_A V_\omega - U_\omega V_A$ (positive: stable).
    pub loeb: f64,
    /// Whether the remaining roots of $D + N\,N_G$ are in the open left half-plane (`None` for
    /// a plant with dead time, where it is not checked).
    pub other_roots_stable: Option<bool>,
    /// The verdict: Loeb positive and the other roots stable.
    pub stable: bool,
    /// $\max(|G(3j\omega)|, |G(5j\omega)|) / |G(j\omega)|$: small means the harmonics are filtered.
    pub harmonic_ratio: f64,
}

/// Everything the describing function says about a loop.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// Predicted limit cycles, ascending amplitude.
    pub limit_cycles: Vec<LimitCycle>,
    /// $\inf\{\kappa > 0 : \kappa G \text{ meets } -1/N\}$; `None` when no $\kappa$ does.
    pub critical_gain: Option<f64>,
    /// The element's sector (`None` for an element with memory).
    pub sector: Option<Sector>,
    /// Remarks for the report (a harmonic ratio that is not small, a degenerate plant, ...).
    pub warnings: Vec<String>,
}

/// Options of [`predict_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictOptions {
    /// Upper frequency of the crossing search (default: [`Tf::default_max_frequency`]).
    pub max_frequency: Option<f64>,
    /// Harmonic ratio above which a warning is issued.
    pub harmonic_warning: f64,
}

impl Default for PredictOptions {
    fn default() -> Self {
        PredictOptions { max_frequency: None, harmonic_warning: 0.1 }
    }
}

/// Predicts the limit cycles of the loop $G$ with $f$ (unity negative feedback), with default
/// options.
///
/// # Errors
/// Failures of the plant's root finding; a non-finite intermediate result.
pub fn predict(g: &Tf, e: &Element) -> Result<Prediction, DfError> {
    predict_with(g, e, &PredictOptions::default())
}

/// Predicts the limit cycles of the loop $G$ with $f$.
///
/// # Errors
/// As [`predict`].
pub fn predict_with(g: &Tf, e: &Element, opts: &PredictOptions) -> Result<Prediction, DfError> {
    let wmax = match opts.max_frequency {
        Some(w) => w,
        None => g.default_max_frequency()?,
    };
    let mut warnings = Vec::new();
    let (cycles, critical_gain) = if e.has_memory() {
        complex_n(g, e, wmax)?
    } else {
        let crossings = g.real_axis_crossings(wmax)?;
        if crossings.degenerate {
            warnings.push(
                "G(jw) is real at every frequency: the describing function gives a continuum, not isolated cycles"
                    .into(),
            );
        }
        real_n(e, &crossings.crossings)?
    };
    let mut limit_cycles = Vec::new();
    for (a, w) in cycles {
        let lc = assess(g, e, a, w)?;
        if lc.harmonic_ratio > opts.harmonic_warning {
            warnings.push(format!(
                "the cycle at A = {:.6}, w = {:.6} has harmonic ratio {:.3}: G does not filter the harmonics well, treat the prediction with caution",
                lc.amplitude, lc.frequency, lc.harmonic_ratio
            ));
        }
        limit_cycles.push(lc);
    }
    limit_cycles.sort_by(|a, b| a.amplitude.total_cmp(&b.amplitude));
    Ok(Prediction { limit_cycles, critical_gain, sector: e.sector(), warnings })
}

/// The characteristic length of an element's amplitude axis: its threshold or largest
/// breakpoint; for an element without either whose describing function falls like $1/A$ (the
/// ideal relay, Coulomb friction), its output level, which sets the amplitude of a cycle
/// ($A = 4M|G|/\pi$ for the relay).
fn length_scale(e: &Element) -> f64 {
    let t = e.threshold();
    let b = e.breakpoints(f64::MAX).into_iter().filter(|x| *x > 0.0).fold(0.0, f64::max);
    match e {
        Element::Quantizer { step } => *step,
        Element::Relay { output, .. } | Element::Coulomb { force: output, .. } if t.max(b) == 0.0 && *output > 0.0 => {
            *output
        }
        _ => {
            let l = t.max(b);
            if l > 0.0 {
                l
            } else {
                1.0
            }
        }
    }
}

/// Amplitude grid for root bracketing: logarithmic over twelve decades around the element's
/// length scale, refined near thresholds and at known extrema.
fn amplitude_grid(e: &Element, points: usize) -> Vec<f64> {
    let l = length_scale(e);
    let t = e.threshold();
    let lo = if t > 0.0 { t } else { l * 1e-6 };
    let hi = l * 1e6;
    let mut v: Vec<f64> = (0..points).map(|k| lo * (hi / lo).powf(k as f64 / (points - 1) as f64)).collect();
    if t > 0.0 {
        for k in 1..=12 {
            v.push(t * (1.0 + 10f64.powi(-k)));
        }
    }
    for p in e.breakpoints(hi).into_iter().filter(|p| *p > 0.0).take(400) {
        for f in [1.0 + 1e-9, 1.0 + 1e-3, 1.02, 1.1, std::f64::consts::SQRT_2, 1.6, 2.0] {
            v.push(p * f);
        }
    }
    v.retain(|a| *a >= lo && *a <= hi);
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

/// Brent's method on $[a, b]$ to a few units in the last place of the amplitude: an absolute
/// tolerance would be below the spacing of doubles for amplitudes above 10, so every
/// iteration would run, each a describing-function evaluation (a numeric one costs up to tens
/// of ms). A NaN (a numeric describing function that did not converge) ends the search at once
/// with no root. Only the bracket's width is tested against that tolerance: the residual
/// $N(A) - N^*$ has the units of the describing function, and a root is accepted on it only
/// when it is exactly zero (with the amplitude's tolerance on the residual, amplitudes of
/// $10^{12}$ stopped with relative errors of $10^{-3}$).
fn brent(f: impl Fn(f64) -> f64, a: f64, b: f64) -> Option<f64> {
    let mut conv = BracketConvergency { eps: 4.0 * f64::EPSILON * a.abs().max(b.abs()), max_iter: 200 };
    let failed = std::cell::Cell::new(false);
    let g = |x: f64| {
        let v = f(x);
        if v.is_nan() {
            failed.set(true);
            return 0.0;
        }
        v
    };
    let r = roots::find_root_brent(a, b, g, &mut conv).ok();
    if failed.get() {
        None
    } else {
        r
    }
}

/// Brent's stopping rule on the bracket width alone (see [`brent`]).
struct BracketConvergency {
    eps: f64,
    max_iter: usize,
}

impl roots::Convergency<f64> for BracketConvergency {
    fn is_root_found(&mut self, y: f64) -> bool {
        y == 0.0
    }

    fn is_converged(&mut self, x1: f64, x2: f64) -> bool {
        (x1 - x2).abs() <= self.eps
    }

    fn is_iteration_limit_reached(&mut self, iter: usize) -> bool {
        iter >= self.max_iter
    }
}

type Cycles = Vec<(f64, f64)>;

fn real_n(e: &Element, crossings: &[Crossing]) -> Result<(Cycles, Option<f64>), DfError> {
    let grid = amplitude_grid(e, 241);
    let nvals: Vec<f64> = grid.iter().map(|&a| n_of(e, a).re).collect();
    let mut cycles = Vec::new();
    for c in crossings {
        if c.g.re == 0.0 {
            continue;
        }
        let target = -1.0 / c.g.re;
        // N(A) = 4F/(pi A) + c (the ideal relay: F = M, c = 0; Coulomb friction) is strictly
        // decreasing from infinity to c: the solution is in closed form, at any ratio of the
        // output level to the plant's gain (a grid about the element's scale would miss it).
        let hyperbolic = match *e {
            Element::Relay { output, deadzone, hysteresis } if deadzone == 0.0 && hysteresis == 0.0 => {
                Some((output, 0.0))
            }
            Element::Coulomb { force, viscous } if force > 0.0 => Some((force, viscous)),
            _ => None,
        };
        if let Some((force, viscous)) = hyperbolic {
            if target > viscous {
                cycles.push((4.0 * force / (std::f64::consts::PI * (target - viscous)), c.frequency));
            }
            continue;
        }
        let h = |a: f64| n_of(e, a).re - target;
        for i in 0..grid.len() {
            let hi = nvals[i] - target;
            if hi == 0.0 {
                // Exactly on a grid point; skip flat stretches (a continuum of solutions).
                let flat_left = i > 0 && nvals[i - 1] - target == 0.0;
                let flat_right = i + 1 < grid.len() && nvals[i + 1] - target == 0.0;
                if !flat_left && !flat_right {
                    cycles.push((grid[i], c.frequency));
                }
                continue;
            }
            if i + 1 < grid.len() {
                let hn = nvals[i + 1] - target;
                if hn != 0.0 && hi.signum() != hn.signum() {
                    if let Some(a) = brent(h, grid[i], grid[i + 1]) {
                        cycles.push((a, c.frequency));
                    }
                }
            }
        }
    }
    // Critical gain: kappa = -1/(N g) over crossings with N g < 0.
    let mut sup_pos = nvals.iter().copied().fold(0.0, f64::max);
    let mut sup_neg = nvals.iter().map(|v| -v).fold(0.0, f64::max);
    if unbounded_n(e) {
        sup_pos = f64::INFINITY;
    }
    // Suprema known in closed form (a dead zone's N tends to K without reaching it).
    let known = match e {
        Element::Saturation { slope, .. } | Element::DeadZone { slope, .. } => Some(*slope),
        Element::Relay { output, deadzone, hysteresis } if *hysteresis == 0.0 && *deadzone > 0.0 => {
            Some(2.0 * output / (std::f64::consts::PI * deadzone))
        }
        _ => None,
    };
    if let Some(k) = known {
        sup_pos = k;
    } else if let Some(i) = nvals.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).map(|(i, _)| i) {
        if sup_pos.is_finite() && i > 0 && i + 1 < grid.len() {
            sup_pos = sup_pos.max(golden_max(|a| n_of(e, a).re, grid[i - 1], grid[i + 1]));
        }
    }
    if let Some(i) = nvals.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)).map(|(i, _)| i) {
        if i > 0 && i + 1 < grid.len() && sup_neg > 0.0 {
            sup_neg = sup_neg.max(golden_max(|a| -n_of(e, a).re, grid[i - 1], grid[i + 1]));
        }
    }
    let mut kappa: Option<f64> = None;
    for c in crossings {
        let gr = c.g.re;
        let sup = if gr < 0.0 { sup_pos } else { sup_neg };
        if gr == 0.0 || sup <= 0.0 {
            continue;
        }
        let k = 1.0 / (gr.abs() * sup);
        kappa = Some(kappa.map_or(k, |m: f64| m.min(k)));
    }
    Ok((dedupe(cycles), kappa))
}

/// Whether $\sup_A N(A) = \infty$ for a catalogue element (ideal relay, Coulomb friction, the
/// polynomial elements).
fn unbounded_n(e: &Element) -> bool {
    match e {
        Element::Relay { deadzone, hysteresis, .. } => *deadzone == 0.0 && *hysteresis == 0.0,
        Element::Coulomb { force, .. } => *force > 0.0,
        Element::SquareLaw { .. } | Element::Cubic { .. } => true,
        _ => false,
    }
}

fn golden_max(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> f64 {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let mut c = b - r * (b - a);
    let mut d = a + r * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..200 {
        if (b - a).abs() <= 1e-14 * b.abs() {
            break;
        }
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - r * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + r * (b - a);
            fd = f(d);
        }
    }
    fc.max(fd)
}

fn dedupe(mut v: Cycles) -> Cycles {
    v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    v.dedup_by(|b, a| (b.0 - a.0).abs() <= 1e-9 * a.0 && (b.1 - a.1).abs() <= 1e-9 * a.1);
    v
}

/// $dN/dA$ by a central difference kept above the threshold.
fn dn_da(e: &Element, a: f64) -> Complex64 {
    let h = a * 1e-6;
    let t = e.threshold();
    if a - h > t {
        (n_of(e, a + h) - n_of(e, a - h)) / (2.0 * h)
    } else {
        (n_of(e, a + h) - n_of(e, a)) / h
    }
}

fn assess(g: &Tf, e: &Element, a: f64, w: f64) -> Result<LimitCycle, DfError> {
    let n = n_of(e, a);
    let gw = g.freq(w);
    let fa = dn_da(e, a) * gw;
    let fw = n * g.freq_derivative(w);
    let loeb = fa.re * fw.im - fw.re * fa.im;
    let other_roots_stable = if g.is_rational() { Some(other_roots_stable(g, n, w)?) } else { None };
    let g1 = gw.norm();
    let harmonic_ratio = g.freq(3.0 * w).norm().max(g.freq(5.0 * w).norm()) / g1;
    for v in [a, w, loeb, harmonic_ratio, n.re, n.im] {
        if !v.is_finite() {
            return Err(DfError::NonFinite("the limit-cycle assessment"));
        }
    }
    Ok(LimitCycle {
        amplitude: a,
        frequency: w,
        n,
        g: gw,
        loeb,
        other_roots_stable,
        stable: loeb > 0.0 && other_roots_stable != Some(false),
        harmonic_ratio,
    })
}

/// Roots of $D(s) + n\,N_G(s)$ other than those at $\pm j\omega$ ($+j\omega$ only for complex
/// $n$) all have negative real part.
fn other_roots_stable(g: &Tf, n: Complex64, w: f64) -> Result<bool, DfError> {
    let d = g.den().coeffs();
    let num = g.num().coeffs();
    let len = d.len().max(num.len());
    let c: Vec<Complex64> = (0..len)
        .map(|k| Complex64::new(d.get(k).copied().unwrap_or(0.0), 0.0) + n * num.get(k).copied().unwrap_or(0.0))
        .collect();
    let mut r = complex_roots(&c)?;
    let mut targets = vec![Complex64::new(0.0, w)];
    if n.im.abs() <= 1e-14 * n.norm() {
        targets.push(Complex64::new(0.0, -w));
    }
    for t in targets {
        if let Some((i, _)) = r.iter().enumerate().min_by(|x, y| (x.1 - t).norm().total_cmp(&(y.1 - t).norm())) {
            r.remove(i);
        }
    }
    Ok(r.iter().all(|z| z.re < -1e-9 * (1.0 + z.norm())))
}

/// Roots of a polynomial with complex coefficients (ascending), by the eigenvalues of its
/// companion matrix (complex Schur form, bounded iterations), polished by Newton steps.
pub fn complex_roots(c: &[Complex64]) -> Result<Vec<Complex64>, DfError> {
    let mut c: Vec<Complex64> = c.to_vec();
    while matches!(c.last(), Some(z) if z.norm() == 0.0) {
        c.pop();
    }
    if c.len() <= 1 {
        return Ok(Vec::new());
    }
    let n = c.len() - 1;
    let lead = c[n];
    let mut m = DMatrix::<Complex64>::zeros(n, n);
    for j in 0..n {
        m[(0, j)] = -c[n - 1 - j] / lead;
    }
    for i in 1..n {
        m[(i, i - 1)] = Complex64::new(1.0, 0.0);
    }
    let schur = m
        .try_schur(f64::EPSILON, 100 * n.max(1))
        .ok_or(DfError::NotConverged { what: "complex Schur iteration", iterations: 100 * n })?;
    let (_, t) = schur.unpack();
    let eval = |z: Complex64| c.iter().rev().fold(Complex64::new(0.0, 0.0), |acc, ck| acc * z + ck);
    let dc: Vec<Complex64> = c.iter().enumerate().skip(1).map(|(k, ck)| ck * k as f64).collect();
    let deval = |z: Complex64| dc.iter().rev().fold(Complex64::new(0.0, 0.0), |acc, ck| acc * z + ck);
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut z = t[(i, i)];
        for _ in 0..5 {
            let d = deval(z);
            if d.norm() == 0.0 {
                break;
            }
            let cand = z - eval(z) / d;
            if eval(cand).norm() < eval(z).norm() {
                z = cand;
            } else {
                break;
            }
        }
        out.push(z);
    }
    Ok(out)
}

/// Complex $N$: polyline intersections for starting points, then Newton in $(A, \omega)$.
fn complex_n(g: &Tf, e: &Element, wmax: f64) -> Result<(Cycles, Option<f64>), DfError> {
    let grid = amplitude_grid(e, 361);
    let locus: Vec<(f64, Complex64)> = grid
        .iter()
        .filter_map(|&a| {
            let n = n_of(e, a);
            (n.norm() > 0.0).then(|| (a, -1.0 / n))
        })
        .collect();
    let mut opts = NyquistOptions::for_plant(g)?;
    opts.max_frequency = opts.max_frequency.min(wmax);
    if opts.min_frequency >= opts.max_frequency {
        opts.min_frequency = opts.max_frequency * 1e-4;
    }
    let ny = g.nyquist(&opts)?;
    let mut starts = Vec::new();
    for l in locus.windows(2) {
        let (p0, p1) = (l[0].1, l[1].1);
        let (lx0, lx1) = (p0.re.min(p1.re), p0.re.max(p1.re));
        let (ly0, ly1) = (p0.im.min(p1.im), p0.im.max(p1.im));
        for q in ny.windows(2) {
            let (q0, q1) = (q[0].g, q[1].g);
            if q0.re.max(q1.re) < lx0 || q0.re.min(q1.re) > lx1 || q0.im.max(q1.im) < ly0 || q0.im.min(q1.im) > ly1 {
                continue;
            }
            if let Some((s, t)) = segment_intersection(p0, p1, q0, q1) {
                let a = l[0].0 * (l[1].0 / l[0].0).powf(s);
                let w = q[0].frequency * (q[1].frequency / q[0].frequency).powf(t);
                starts.push((a, w));
            }
        }
    }
    let mut cycles = Vec::new();
    for (a0, w0) in starts {
        if let Some(sol) = newton_aw(g, e, a0, w0) {
            cycles.push(sol);
        }
    }
    let kappa = critical_gain_complex(g, e, &grid, wmax)?;
    Ok((dedupe(cycles), kappa))
}

fn segment_intersection(p0: Complex64, p1: Complex64, q0: Complex64, q1: Complex64) -> Option<(f64, f64)> {
    let r = p1 - p0;
    let s = q1 - q0;
    let den = r.re * s.im - r.im * s.re;
    if den == 0.0 {
        return None;
    }
    let d = q0 - p0;
    let t = (d.re * s.im - d.im * s.re) / den;
    let u = (d.re * r.im - d.im * r.re) / den;
    ((0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&u)).then_some((t, u))
}

/// Damped Newton on $F(A, \omega) = 1 + N(A)G(j\omega)$; at most 60 iterations.
fn newton_aw(g: &Tf, e: &Element, mut a: f64, mut w: f64) -> Option<(f64, f64)> {
    let t = e.threshold();
    let f = |a: f64, w: f64| Complex64::new(1.0, 0.0) + n_of(e, a) * g.freq(w);
    let mut fv = f(a, w);
    for _ in 0..60 {
        let scale = 1.0 + (n_of(e, a) * g.freq(w)).norm();
        if fv.norm() <= 1e-14 * scale {
            return Some((a, w));
        }
        let fa = dn_da(e, a) * g.freq(w);
        let fw = n_of(e, a) * g.freq_derivative(w);
        let det = fa.re * fw.im - fw.re * fa.im;
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let da = -(fv.re * fw.im - fw.re * fv.im) / det;
        let dw = -(fa.re * fv.im - fv.re * fa.im) / det;
        let mut lam = 1.0;
        let mut accepted = false;
        for _ in 0..30 {
            let (na, nw) = (a + lam * da, w + lam * dw);
            if na > t && nw > 0.0 {
                let nf = f(na, nw);
                if nf.norm() < fv.norm() {
                    a = na;
                    w = nw;
                    fv = nf;
                    accepted = true;
                    break;
                }
            }
            lam *= 0.5;
        }
        if !accepted {
            let scale = 1.0 + (n_of(e, a) * g.freq(w)).norm();
            return (fv.norm() <= 1e-11 * scale).then_some((a, w));
        }
    }
    None
}

/// $\kappa(A)$: the smallest $\kappa > 0$ with $\kappa N(A) G(j\omega) = -1$ for some $\omega$,
/// minimised over $A$. For rational $G$ the frequencies where $N(A)G(j\omega)$ is real solve the
/// polynomial $\operatorname{Re}N\cdot Q(\omega) + \operatorname{Im}N\cdot P(\omega) = 0$ with
/// $N_G(j\omega)\overline{D(j\omega)} = P + jQ$.
fn critical_gain_complex(g: &Tf, e: &Element, grid: &[f64], wmax: f64) -> Result<Option<f64>, DfError> {
    let kappa_at = |a: f64| -> Result<Option<f64>, DfError> {
        let n = n_of(e, a);
        if n.norm() == 0.0 {
            return Ok(None);
        }
        let ws = real_product_frequencies(g, n, wmax)?;
        let mut best: Option<f64> = None;
        for w in ws {
            let p = n * g.freq(w);
            if p.re < 0.0 {
                let k = -1.0 / p.re;
                best = Some(best.map_or(k, |b: f64| b.min(k)));
            }
        }
        Ok(best)
    };
    let mut best: Option<(f64, usize)> = None;
    let vals: Vec<Option<f64>> = grid.iter().map(|&a| kappa_at(a)).collect::<Result<_, _>>()?;
    for (i, v) in vals.iter().enumerate() {
        if let Some(k) = v {
            if best.is_none_or(|(b, _)| *k < b) {
                best = Some((*k, i));
            }
        }
    }
    let Some((mut k, i)) = best else { return Ok(None) };
    if i <= 13 && locus_start_meets_low_frequency_asymptote(g, e)? {
        // The smallest kappa sits at the threshold end of the locus, whose end point lies in
        // the direction in which G(jw) goes to infinity as w -> 0 (an integrator): kappa -> 0
        // there, and the infimum is 0 (not attained).
        return Ok(Some(0.0));
    }
    if i > 0 && i + 1 < grid.len() {
        let f = |a: f64| kappa_at(a).ok().flatten().map_or(f64::NEG_INFINITY, |v| -v);
        let m = -golden_max(f, grid[i - 1], grid[i + 1]);
        if m.is_finite() && m > 0.0 {
            k = k.min(m);
        }
    }
    Ok(Some(k))
}

/// Whether $-1/N(A_0)$ at the threshold $A_0$ points in the direction of $\lim_{\omega\to0}G(j\omega)$
/// for a plant with $m \ge 1$ poles at the origin, where $G \approx K_0/(j\omega)^m$.
fn locus_start_meets_low_frequency_asymptote(g: &Tf, e: &Element) -> Result<bool, DfError> {
    let d = g.den().coeffs();
    let m = d.iter().take_while(|v| **v == 0.0).count();
    if m == 0 {
        return Ok(false);
    }
    let n0 = g.num().coeffs().first().copied().unwrap_or(0.0);
    let k0 = n0 / d[m];
    if k0 == 0.0 {
        return Ok(false);
    }
    let n = n_of(e, e.threshold());
    if n.norm() == 0.0 {
        return Ok(false);
    }
    let p = -1.0 / n;
    let dir = Complex64::new(k0, 0.0) * Complex64::new(0.0, -1.0).powi(m as i32);
    let angle = (p / dir).arg().abs();
    Ok(angle <= 1e-9)
}

/// Frequencies $\omega \in (0, \omega_{\max}]$ where $n\,G(j\omega)$ is real.
fn real_product_frequencies(g: &Tf, n: Complex64, wmax: f64) -> Result<Vec<f64>, DfError> {
    if g.is_rational() {
        let (nr, ni) = g.num().split_imaginary_axis();
        let (dr, di) = g.den().split_imaginary_axis();
        let p = nr.mul(&dr).add(&ni.mul(&di));
        let q = ni.mul(&dr).sub(&nr.mul(&di));
        let poly: Poly = q.scale(n.re).add(&p.scale(n.im));
        if poly.is_zero() {
            return Ok(Vec::new());
        }
        let mut out = Vec::new();
        for z in poly.roots()? {
            if z.im.abs() <= 1e-9 * z.norm() && z.re > 0.0 && z.re <= wmax {
                let d = g.den().eval_complex(Complex64::new(0.0, z.re));
                if d.norm() > 1e-9 * g.den().abs_scale(z.re) {
                    out.push(z.re);
                }
            }
        }
        Ok(out)
    } else {
        let f = |w: f64| (n * g.freq(w)).im;
        let lo = wmax * 1e-6;
        let grid: Vec<f64> = (0..=3000).map(|k| lo * (wmax / lo).powf(k as f64 / 3000.0)).collect();
        let mut out = Vec::new();
        for w in grid.windows(2) {
            let (f0, f1) = (f(w[0]), f(w[1]));
            if f0.is_finite() && f1.is_finite() && f0.signum() != f1.signum() {
                if let Some(r) = brent(f, w[0], w[1]) {
                    out.push(r);
                }
            }
        }
        Ok(out)
    }
}
