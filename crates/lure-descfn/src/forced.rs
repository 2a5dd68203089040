//! Forced response by the describing function: jump resonance.
//!
//! The loop is driven at the summing junction by $r = R\sin\omega t$: $e = r - y$, $u = f(e)$,
//! $y = G u$ ($G$'s frequency response includes its dead time). With $e \approx E\sin(\omega t +
//! \psi)$ and the fundamental of $u$ equal to $N(E)$ times that of $e$, the phasors satisfy
//! $\varepsilon\\,(1 + N(E)G(j\omega)) = R$, $E = |\varepsilon|$, so every amplitude $E > 0$
//! of the error solves
//! $$\mathcal R(E, \omega) := E\\,\lvert 1 + N(E)\\,G(j\omega)\rvert = R$$
//! (Gelb & Vander Velde, *Multiple-Input Describing Functions and Nonlinear System Design*,
//! 1968, ch. 5, forced response and jump resonance; $N$ complex for elements with memory). The
//! output is $Y = |N(E)\\,E\\,G(j\omega)|$ with phase $\arg\frac{NG}{1+NG}$ relative to $r$.
//!
//! | entry point | what it gives |
//! |---|---|
//! | [`forced_response`] / [`forced_response_with`] | the whole [`ForcedResponse`]: every solution on a frequency grid, the jumps (folds located exactly), the bands with three or more solutions |
//! | [`solutions_at`] | every solution at one frequency |
//! | [`frequency_grid`] | the geometric grid $W_1 \dots W_2$ |
//!
//! ## Every root, with an argument
//! At fixed $\omega$ the roots of $\mathcal R(E) = R$ are found from the **extrema** of
//! $\mathcal R$: between two consecutive zeros of
//! $$\mathcal R_E = \frac{\operatorname{Re}\big(\bar h\\,(1 + m'(E)\\,G)\big)}{|h|},\qquad h = E + m(E)G,\quad m = EN(E),$$
//! $\mathcal R$ is monotone, so each such piece holds at most one root, which Brent's method
//! finds when the piece's ends bracket $R$. The zeros of $\mathcal R_E$ are bracketed by its sign
//! changes on a logarithmic grid of $E$ (`points_per_decade`, plus the element's breakpoints)
//! and refined by Brent. The range of $E$ is set by the problem's scales and holds every root:
//!
//! * **above**: a catalogue element is a line plus a bounded remainder, $f = kx + d$, $|d| \le D$,
//!   so $|m(E) - kE| \le 4D/\pi$ and $\mathcal R \ge E|1 + kG| - 4D|G|/\pi$: no root beyond
//!   $E_{hi} = (R + 4D|G|/\pi)/|1 + kG|$. For the power laws ($|N|$ growing as $E^p$),
//!   $\mathcal R \ge E(|NG| - 1)$ gives $E_{hi} = \max(R, E_2)$ with $|N(E_2)G| = 2$.
//! * **below**: under a threshold $t$ (dead zone, relay with dead zone or hysteresis, backlash,
//!   quantiser) $N = 0$ and $\mathcal R = E$ (the root $E = R$ when $R < t$, with $Y = 0$); a
//!   saturation is linear below its breakpoint $S$ ($\mathcal R = E|1 + KG|$, one root at most);
//!   a power law has $\mathcal R_E \ge 1 - (p+2)|NG| > 0$ while $|NG| < 1/(p+2)$ (one root at
//!   most, from $\mathcal R(0) = 0$); for the ideal relay and Coulomb friction $m = b + cE$ is
//!   affine and $\mathcal R^2$ is a quadratic in $E$, solved exactly for all $E > 0$.
//!
//! A root is missed only if $\mathcal R_E$ has two zeros inside one grid cell (an S-shaped wiggle
//! narrower than the cell). The falsifier: $\mathcal R_E$ is also evaluated at the geometric
//! midpoints of the cells, and when that shows more sign changes the grid is doubled (up to 16
//! times the density); a frequency whose count is still not stable is reported with
//! `complete: false`. A custom element has no tail bound: its range is six decades either side of
//! its scales and the response is marked not exhaustive.
//!
//! ## Stability
//! A perturbation $\eta$ of the error phasor changes the element's output phasor by
//! $N_1\eta + N_2\bar\eta$ with $N_1 = N + \tfrac E2N'(E)$, $N_2 = \tfrac E2N'(E)\\,e^{2j\psi}$ (the
//! incremental-input describing function of Gelb & Vander Velde 1968, ch. 5, with the
//! conjugate term kept). A perturbation $\propto e^{\lambda t}$ then obeys
//! $$\Delta(\lambda) = \big(1 + N_1G(\lambda + j\omega)\big)\big(1 + \bar N_1G(\lambda - j\omega)\big) - |N_2|^2\\,G(\lambda + j\omega)\\,G(\lambda - j\omega) = 0,$$
//! and $\Delta(0) = |1 + G N_1|^2 - |G N_2|^2 = \operatorname{Re}\big(\overline{(1 + NG)}\\,(1 + NG + EN'G)\big) = |1 + NG|\\,\mathcal R_E$:
//! $\Delta(0)$ has the sign of $d\mathcal R/dE$. Hence
//!
//! * **fold criterion** (Gelb & Vander Velde 1968, ch. 5; the jump-resonance condition of
//!   Levinson 1953 and West, Douce & Livesley 1956): where $d\mathcal R/dE < 0$ — the middle
//!   branch between two folds — $\Delta$ is negative at $\lambda = 0$ and tends to 1 as
//!   $\lambda \to +\infty$ for a strictly proper $G$, so it has a real root $\lambda > 0$: the
//!   solution is **unstable**, for any plant and any element (memory included, $N$ complex);
//! * for a **rational** plant, multiplying by $D(\lambda + j\omega)D(\lambda - j\omega)$ makes
//!   $\Delta$ a real polynomial of degree $2n$; the solution is **stable** when all its roots
//!   have negative real part. This decides plants that are not stable (the quasi-linear loop
//!   is what must be stable) and the oscillatory instabilities the fold criterion cannot see
//!   (a forced solution that coexists with a limit cycle), [`StabilityBasis::Characteristic`];
//! * for a plant with **dead time** $\Delta$ is transcendental and only the fold criterion is
//!   applied: $d\mathcal R/dE > 0$ is reported stable with [`StabilityBasis::FoldOnly`] — a
//!   verdict that presumes the quasi-linear loop has no oscillatory instability (stated in the
//!   report's warnings).
//!
//! These are describing-function verdicts (the element's harmonics are neglected).
//!
//! ## Folds and jumps
//! A fold at fixed $R$ is a point where $\mathcal R(E, \omega) = R$ and $\mathcal R_E = 0$: an
//! extremum value $\rho(\omega) = \mathcal R(E^*(\omega), \omega)$ of $\mathcal R$ in $E$ crosses
//! $R$. For every grid cell where an extremum (matched by its order in $E$ between the two
//! ends) crosses $R$, $\rho(\omega) - R = 0$ is solved by Brent's method on $\omega$, with
//! $E^*(\omega)$ found at each trial by Brent on $\mathcal R_E = 0$; by the envelope theorem
//! $d\rho/d\omega = \mathcal R_\omega$, so $\rho$ is smooth and the frequency is found to a few
//! units in the last place (the error of $E^*$ enters $\rho$ only quadratically). At the fold
//! the stable branch ending there jumps to the other stable solution at the same frequency;
//! `sweep` says which sweep meets it: `Increasing` when the pair of solutions exists below the
//! fold frequency (a sweep of increasing frequency on it finds its end there). The net change of
//! the number of solutions across each cell is checked against the folds located in it.

use crate::error::DfError;
use crate::n_of;
use crate::scale::{line_plus_bounded, normalise};
use crate::solve::brent;
use lure_lti::Tf;
use lure_nonlinearities::Element;
use num_complex::Complex64;
use std::f64::consts::PI;
use thiserror::Error;

/// What can go wrong in a forced-response or gain-branch computation.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ForcedError {
    /// An input outside its allowed range, with the field named.
    #[error("invalid `{field}` = {value}: {reason}")]
    InvalidInput {
        /// The field (`amplitude`, `frequencies`, `points`, `gain`, ...).
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What it must satisfy.
        reason: &'static str,
    },
    /// A describing-function failure.
    #[error(transparent)]
    Df(#[from] DfError),
    /// A continuation failure (gain branches).
    #[error(transparent)]
    Continuation(#[from] lure_continuation::ContinuationError),
}

/// Largest number of grid points (frequencies or gains) accepted.
pub const MAX_POINTS: usize = 100_000;

/// How the stability of a forced solution was decided (module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StabilityBasis {
    /// The roots of the real characteristic polynomial $D_+D_-\Delta(\lambda)$ (rational plant),
    /// or $d\mathcal R/dE < 0$ (unstable whatever the plant).
    Characteristic,
    /// Only the fold criterion $d\mathcal R/dE > 0$ (plant with dead time): stable provided the
    /// quasi-linear loop has no oscillatory instability.
    FoldOnly,
}

/// One describing-function solution at one frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForcedSolution {
    /// $E$, the amplitude of the error $e = r - y$ at the element's input.
    pub error_amplitude: f64,
    /// $Y = |N(E)\\,E\\,G(j\omega)|$.
    pub output_amplitude: f64,
    /// $\arg\big(NG/(1 + NG)\big)$, the phase of $y$ relative to $r$, in $(-\pi, \pi]$ (0 when $Y = 0$).
    pub output_phase: f64,
    /// The verdict (module documentation).
    pub stable: bool,
    /// $d\mathcal R/dE$ at the solution (negative: the middle branch, unstable).
    pub slope: f64,
    /// How `stable` was decided.
    pub basis: StabilityBasis,
}

/// Every solution at one frequency, ascending $E$.
#[derive(Debug, Clone, PartialEq)]
pub struct FrequencyPoint {
    /// $\omega$, rad/s.
    pub frequency: f64,
    /// The solutions, ascending `error_amplitude`.
    pub solutions: Vec<ForcedSolution>,
    /// Whether the scan's count of extrema was stable under refinement (module documentation).
    pub complete: bool,
}

/// Which frequency sweep meets a jump.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sweep {
    /// A sweep of increasing frequency (the branch exists below the jump frequency).
    Increasing,
    /// A sweep of decreasing frequency (the branch exists above it).
    Decreasing,
}

impl Sweep {
    /// `"increasing"` or `"decreasing"`.
    pub fn name(self) -> &'static str {
        match self {
            Sweep::Increasing => "increasing",
            Sweep::Decreasing => "decreasing",
        }
    }
}

/// A jump: a fold of the describing-function response, located exactly.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jump {
    /// The fold frequency $\omega_f$ ($\mathcal R = R$ and $\mathcal R_E = 0$ there).
    pub frequency: f64,
    /// The sweep that meets it.
    pub sweep: Sweep,
    /// $E$ at the fold (the double root).
    pub error_amplitude: f64,
    /// $Y$ on the branch that ends at the fold.
    pub from_output_amplitude: f64,
    /// $Y$ of the stable solution it jumps to at $\omega_f$ (the nearest in $E$ when there are
    /// several); `None` when there is none.
    pub to_output_amplitude: Option<f64>,
    /// $E$ of that solution.
    pub to_error_amplitude: Option<f64>,
}

/// A band of frequencies with three or more solutions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SolutionBand {
    /// Lower end: a fold frequency, or $W_1$ when the band starts before the grid.
    pub from: f64,
    /// Upper end: a fold frequency, or $W_2$.
    pub to: f64,
    /// Whether `from` is a located fold (false: the grid's end).
    pub from_is_fold: bool,
    /// Whether `to` is a located fold.
    pub to_is_fold: bool,
    /// The largest number of solutions in the band.
    pub solutions: usize,
}

/// The describing-function forced response of a loop.
#[derive(Debug, Clone, PartialEq)]
pub struct ForcedResponse {
    /// $R$.
    pub input_amplitude: f64,
    /// Every solution at every grid frequency, ascending frequency.
    pub response: Vec<FrequencyPoint>,
    /// The jumps, ascending frequency.
    pub jumps: Vec<Jump>,
    /// The bands with three or more solutions, ascending.
    pub three_solution_bands: Vec<SolutionBand>,
    /// Whether the amplitude range provably holds every root (false for a custom element or a
    /// frequency where $1 + kG = 0$) and every frequency was `complete` and every change of the
    /// solution count was explained by a located fold.
    pub exhaustive: bool,
    /// Remarks (unresolved cells, the fold-only stability basis, ...).
    pub warnings: Vec<String>,
}

/// Options of [`forced_response_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForcedOptions {
    /// Density of the amplitude scan (default 24 per decade; 4 to 10 000).
    pub points_per_decade: usize,
    /// Run the refinement falsifier (default true).
    pub verify: bool,
}

impl Default for ForcedOptions {
    fn default() -> Self {
        ForcedOptions { points_per_decade: 24, verify: true }
    }
}

/// The geometric grid $\omega_k = W_1 (W_2/W_1)^{k/(N-1)}$, $k = 0..N-1$ (the last point is
/// $W_2$ exactly).
///
/// # Errors
/// [`ForcedError::InvalidInput`] naming `frequencies` ($W_1 > 0$ finite, $W_2 > W_1$ finite)
/// or `points` ($2 \le N \le$ [`MAX_POINTS`]).
pub fn frequency_grid(w1: f64, w2: f64, n: usize) -> Result<Vec<f64>, ForcedError> {
    grid("frequencies", w1, w2, n)
}

pub(crate) fn grid(field: &'static str, w1: f64, w2: f64, n: usize) -> Result<Vec<f64>, ForcedError> {
    let bad = |value, reason| Err(ForcedError::InvalidInput { field, value, reason });
    if !(w1.is_finite() && w1 > 0.0) {
        return bad(w1, "the lower end must be a finite number > 0");
    }
    if !(w2.is_finite() && w2 > w1) {
        return bad(w2, "the upper end must be finite and greater than the lower end");
    }
    if !(2..=MAX_POINTS).contains(&n) {
        return Err(ForcedError::InvalidInput {
            field: "points",
            value: n as f64,
            reason: "the number of grid points must be between 2 and 100000",
        });
    }
    let mut v: Vec<f64> = (0..n).map(|k| w1 * (w2 / w1).powf(k as f64 / (n - 1) as f64)).collect();
    v[0] = w1;
    v[n - 1] = w2;
    Ok(v)
}

/// $dN/dA$: closed forms for the catalogue elements (module documentation of
/// [`crate::analytic`] differentiated), a central difference for a custom element. Infinite
/// slopes at a relay's switching levels come out as large finite or infinite values.
pub(crate) fn dn_da(e: &Element, a: f64) -> Complex64 {
    let c = |x: f64| Complex64::new(x, 0.0);
    let t = e.threshold();
    if a < t {
        return c(0.0);
    }
    // d/dA [sqrt(A^2 - p^2) / A^2] = (2p^2 - A^2) / (A^3 sqrt(A^2 - p^2)).
    let shape = |p: f64| {
        let q = ((a - p) * (a + p)).max(0.0).sqrt();
        (2.0 * p * p - a * a) / (a * a * a * q)
    };
    match *e {
        Element::Saturation { slope, breakpoint } => {
            if a <= breakpoint {
                c(0.0)
            } else {
                let r = ((a - breakpoint) * (a + breakpoint)).sqrt() / a;
                c(-4.0 * slope * breakpoint / (PI * a * a) * r)
            }
        }
        Element::DeadZone { slope, half_width } => {
            let r = ((a - half_width) * (a + half_width)).max(0.0).sqrt() / a;
            c(4.0 * slope * half_width / (PI * a * a) * r)
        }
        Element::Relay { output, deadzone, hysteresis } => {
            let re = 2.0 * output / PI * (shape(deadzone + hysteresis) + shape((deadzone - hysteresis).abs()));
            Complex64::new(re, 8.0 * output * hysteresis / (PI * a * a * a))
        }
        Element::Backlash { slope, gap } => {
            let cc = gap / 2.0;
            if cc == 0.0 {
                return c(0.0);
            }
            let sin_phi = ((2.0 - 2.0 * cc / a) * (2.0 * cc / a)).max(0.0).sqrt();
            let re = 4.0 * slope * cc / (PI * a * a) * sin_phi;
            let im = -4.0 * slope * cc / PI * (-1.0 / (a * a) + 2.0 * cc / (a * a * a));
            Complex64::new(re, im)
        }
        Element::Coulomb { force, .. } => c(-4.0 * force / (PI * a * a)),
        Element::Quantizer { step } => {
            let n = ((a / step + 0.5).floor() as i64).clamp(0, 10_000_000);
            let mut s = 0.0;
            for k in 1..=n {
                let d = (k as f64 - 0.5) * step;
                if d < a {
                    s += shape(d);
                }
            }
            c(4.0 * step / PI * s)
        }
        Element::SquareLaw { gain } => c(8.0 * gain / (3.0 * PI)),
        Element::Cubic { gain } => c(1.5 * gain * a),
        Element::Custom(_) => {
            let h = a * 1e-5;
            if a - h > t {
                (n_of(e, a + h) - n_of(e, a - h)) / (2.0 * h)
            } else {
                (n_of(e, a + h) - n_of(e, a)) / h
            }
        }
    }
}

/// The problem at one frequency.
struct AtFrequency<'a> {
    e: &'a Element,
    g: Complex64,
}

impl AtFrequency<'_> {
    /// $(\mathcal R, \mathcal R_E)$ at $E$.
    fn eval(&self, a: f64) -> (f64, f64) {
        let n = n_of(self.e, a);
        let h = a + a * n * self.g;
        let m1 = n + a * dn_da(self.e, a);
        let hn = h.norm();
        let d = (h.conj() * (1.0 + m1 * self.g)).re / hn;
        (hn, d)
    }
    fn big_r(&self, a: f64) -> f64 {
        (a + a * n_of(self.e, a) * self.g).norm()
    }
    fn slope(&self, a: f64) -> f64 {
        self.eval(a).1
    }
}

/// An extremum of $\mathcal R(E)$ at fixed $\omega$.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Extremum {
    e: f64,
    value: f64,
    is_max: bool,
}

/// The raw roots and extrema at one frequency.
struct Scan {
    roots: Vec<f64>,
    extrema: Vec<Extremum>,
    complete: bool,
    bounded: bool,
}

/// How the small amplitudes of an element are treated.
enum Low {
    /// $N = 0$ below `t`: $\mathcal R = E$.
    Threshold(f64),
    /// $N$ constant (`k`) below `s`.
    Linear(f64, f64),
    /// $m = b + cE$: exact quadratic, no scan.
    Affine(f64, f64),
    /// Power law: monotone below the scan start.
    Power,
    /// No knowledge (custom).
    Unknown,
}

fn low_regime(e: &Element) -> Low {
    match *e {
        Element::Saturation { slope, breakpoint } => Low::Linear(slope, breakpoint),
        Element::Relay { output, deadzone, hysteresis } if deadzone + hysteresis == 0.0 => {
            Low::Affine(4.0 * output / PI, 0.0)
        }
        Element::Coulomb { force, viscous } => Low::Affine(4.0 * force / PI, viscous),
        Element::SquareLaw { .. } | Element::Cubic { .. } => Low::Power,
        Element::Custom(_) => Low::Unknown,
        _ => {
            let t = e.threshold();
            if t > 0.0 {
                Low::Threshold(t)
            } else {
                // Backlash with no gap is a linear gain; a dead zone of zero width too.
                Low::Linear(n_of(e, 1.0).re, f64::INFINITY)
            }
        }
    }
}

/// $|N(E)|$ for a power law, and the amplitude where $|N(E)||G| = z$.
fn power_amplitude(e: &Element, z: f64, g: f64) -> f64 {
    match *e {
        Element::SquareLaw { gain } => 3.0 * PI * z / (8.0 * gain.abs() * g),
        Element::Cubic { gain } => (4.0 * z / (3.0 * gain.abs() * g)).sqrt(),
        _ => f64::NAN,
    }
}

fn push_root(roots: &mut Vec<f64>, a: f64) {
    if a.is_finite() && a > 0.0 {
        roots.push(a);
    }
}

fn scan_at(e: &Element, g: Complex64, r: f64, opts: &ForcedOptions) -> Scan {
    let p = AtFrequency { e, g };
    let gn = g.norm();
    let mut roots = Vec::new();
    let mut bounded = true;
    let lo = match low_regime(e) {
        Low::Affine(b, c) => {
            // |aE + b0|^2 = R^2 with a = 1 + cG, b0 = bG.
            let a = 1.0 + c * g;
            let b0 = b * g;
            let qa = a.norm_sqr();
            let qb = 2.0 * (a.conj() * b0).re;
            let qc = b0.norm_sqr() - r * r;
            let mut extrema = Vec::new();
            if qa > 0.0 {
                let disc = qb * qb - 4.0 * qa * qc;
                if disc >= 0.0 {
                    let sq = disc.sqrt();
                    // Stable quadratic formula.
                    let q = -0.5 * (qb + sq.copysign(qb));
                    if q != 0.0 {
                        push_root(&mut roots, q / qa);
                        push_root(&mut roots, qc / q);
                    } else {
                        push_root(&mut roots, (-qb / qa).max(0.0).sqrt());
                    }
                }
                let emin = -qb / (2.0 * qa);
                if emin > 0.0 {
                    extrema.push(Extremum { e: emin, value: p.big_r(emin), is_max: false });
                }
            }
            roots.sort_by(f64::total_cmp);
            roots.dedup();
            return Scan { roots, extrema, complete: true, bounded: qa > 0.0 };
        }
        Low::Threshold(t) => {
            if r < t {
                roots.push(r);
            }
            t * (1.0 + 1e-12)
        }
        Low::Linear(k, s) => {
            let a = r / (1.0 + k * g).norm();
            if a <= s {
                push_root(&mut roots, a);
            }
            if !s.is_finite() {
                return Scan { roots, extrema: Vec::new(), complete: true, bounded: true };
            }
            s
        }
        Low::Power => {
            let m = power_amplitude(e, 0.2, gn);
            if !(m.is_finite() && m > 0.0) {
                // G = 0: the output is zero and E = R.
                return Scan { roots: vec![r], extrema: Vec::new(), complete: true, bounded: true };
            }
            // Monotone on (0, m] from R(0) = 0.
            let rm = p.big_r(m);
            if rm >= r {
                if let Some(a) = brent(&mut |a| p.big_r(a) - r, 0.0, m) {
                    push_root(&mut roots, a);
                }
            }
            m
        }
        Low::Unknown => {
            bounded = false;
            let own = e.breakpoints(f64::MAX).into_iter().filter(|x| *x > 0.0).fold(1.0f64, f64::max);
            (own.min(r) * 1e-6).max(e.threshold() * (1.0 + 1e-12))
        }
    };
    // The upper end from the tail bound.
    let hi = if let Some((k, d)) = line_plus_bounded(e) {
        let den = (1.0 + k * g).norm();
        if den > 1e-12 * (1.0 + (k * g).norm()) {
            (r + 4.0 * d * gn / PI) / den * (1.0 + 1e-9) + f64::MIN_POSITIVE
        } else {
            bounded = false;
            (r + 4.0 * d * gn / PI) * 1e6
        }
    } else if matches!(e, Element::SquareLaw { .. } | Element::Cubic { .. }) {
        power_amplitude(e, 2.0, gn).max(r) * (1.0 + 1e-9)
    } else {
        bounded = false;
        let own = e.breakpoints(f64::MAX).into_iter().filter(|x| *x > 0.0).fold(1.0f64, f64::max);
        own.max(r) * 1e6
    };
    if !(hi > lo) {
        roots.sort_by(f64::total_cmp);
        return Scan { roots, extrema: Vec::new(), complete: true, bounded };
    }
    // At most 30 decades are scanned; beyond, the range no longer provably holds every root.
    if hi > lo * 1e30 {
        bounded = false;
    }
    let hi = hi.min(lo * 1e30);
    // The grid: geometric plus the breakpoints (switching levels) inside.
    let decades = (hi / lo).log10();
    let ppd = opts.points_per_decade as f64;
    let mut density = ((decades * ppd).ceil() as usize).max(8);
    let breaks: Vec<f64> = e
        .breakpoints(hi)
        .into_iter()
        .filter(|x| *x > lo && *x < hi)
        .take(2000)
        .flat_map(|x| [x, x * (1.0 + 1e-9)])
        .collect();
    let build = |count: usize| {
        let mut v: Vec<f64> = (0..=count).map(|k| lo * (hi / lo).powf(k as f64 / count as f64)).collect();
        v[count] = hi;
        v.extend(breaks.iter().copied());
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let sign_changes = |xs: &[f64], ds: &[f64]| -> Vec<usize> {
        (0..xs.len() - 1)
            .filter(|&i| ds[i].is_finite() && ds[i + 1].is_finite() && (ds[i] > 0.0) != (ds[i + 1] > 0.0))
            .collect()
    };
    let mut complete = true;
    let mut xs;
    let mut vals: Vec<(f64, f64)>;
    let mut changes;
    let mut rounds = 0;
    loop {
        xs = build(density);
        vals = xs.iter().map(|&a| p.eval(a)).collect();
        let ds: Vec<f64> = vals.iter().map(|v| v.1).collect();
        changes = sign_changes(&xs, &ds);
        if !opts.verify {
            break;
        }
        // The falsifier: the slopes at the geometric midpoints.
        let mut xm = Vec::with_capacity(2 * xs.len());
        let mut dm = Vec::with_capacity(2 * xs.len());
        for i in 0..xs.len() {
            xm.push(xs[i]);
            dm.push(ds[i]);
            if i + 1 < xs.len() {
                let mid = (xs[i] * xs[i + 1]).sqrt();
                xm.push(mid);
                dm.push(p.slope(mid));
            }
        }
        let finer = sign_changes(&xm, &dm).len();
        if finer == changes.len() {
            break;
        }
        rounds += 1;
        if rounds > 4 {
            complete = false;
            break;
        }
        density *= 2;
    }
    // Extrema by Brent on the slope, then one root per monotone piece.
    let mut extrema = Vec::new();
    for &i in &changes {
        let (a, b) = (xs[i], xs[i + 1]);
        let mut f = |x: f64| p.slope(x);
        let x = crate::solve::brent_with(&mut f, (a, vals[i].1), (b, vals[i + 1].1)).unwrap_or(0.5 * (a + b));
        extrema.push(Extremum { e: x, value: p.big_r(x), is_max: vals[i].1 > 0.0 });
    }
    let mut knots: Vec<(f64, f64)> = vec![(xs[0], vals[0].0)];
    knots.extend(extrema.iter().map(|x| (x.e, x.value)));
    knots.push((hi, vals[vals.len() - 1].0));
    for w in knots.windows(2) {
        let ((a, ra), (b, rb)) = (w[0], w[1]);
        let (fa, fb) = (ra - r, rb - r);
        if fa == 0.0 {
            push_root(&mut roots, a);
        } else if fb != 0.0 && (fa > 0.0) != (fb > 0.0) {
            if let Some(x) = crate::solve::brent_with(&mut |x| p.big_r(x) - r, (a, fa), (b, fb)) {
                push_root(&mut roots, x);
            }
        }
    }
    let lr = knots.last().map_or(f64::NAN, |k| k.1);
    if lr == r {
        push_root(&mut roots, hi);
    }
    roots.sort_by(f64::total_cmp);
    roots.dedup_by(|b, a| (*b - *a).abs() <= 1e-12 * *a);
    Scan { roots, extrema, complete, bounded }
}

/// The plant's data for the stability polynomial.
struct Plant {
    g: Tf,
    /// The normalised plant and its frequency unit.
    gt: Tf,
    w0: f64,
    rational: bool,
}

impl Plant {
    fn new(g: &Tf) -> Result<Plant, ForcedError> {
        let n = normalise(g)?;
        Ok(Plant { g: g.clone(), rational: g.is_rational(), gt: n.g, w0: n.w0 })
    }
}

/// Coefficients (ascending) of $p(x + a)$ for a real polynomial $p$ (ascending coefficients).
fn shifted(c: &[f64], a: Complex64) -> Vec<Complex64> {
    let mut q: Vec<Complex64> = Vec::new();
    for &ck in c.iter().rev() {
        // q <- q (x + a) + ck
        let mut next = vec![Complex64::new(0.0, 0.0); q.len() + 1];
        for (i, qi) in q.iter().enumerate() {
            next[i + 1] += qi;
            next[i] += qi * a;
        }
        next[0] += ck;
        q = next;
    }
    q
}

fn cmul(a: &[Complex64], b: &[Complex64]) -> Vec<Complex64> {
    if a.is_empty() || b.is_empty() {
        return Vec::new();
    }
    let mut c = vec![Complex64::new(0.0, 0.0); a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            c[i + j] += x * y;
        }
    }
    c
}

/// Whether every root of $D_+D_-\Delta(\lambda)$ has negative real part (module docs).
fn characteristic_stable(pl: &Plant, n: Complex64, dn: Complex64, a: f64, w: f64) -> Result<bool, ForcedError> {
    let wt = Complex64::new(0.0, w / pl.w0);
    let d = pl.gt.den().coeffs();
    let nn = pl.gt.num().coeffs();
    let (dp, dm) = (shifted(d, wt), shifted(d, -wt));
    let (np, nm) = (shifted(nn, wt), shifted(nn, -wt));
    let n1 = n + 0.5 * a * dn;
    let n2sq = (0.5 * a * dn).norm_sqr();
    let add = |x: &[Complex64], y: &[Complex64], k: Complex64| -> Vec<Complex64> {
        let len = x.len().max(y.len());
        (0..len).map(|i| x.get(i).copied().unwrap_or_default() + k * y.get(i).copied().unwrap_or_default()).collect()
    };
    let ap = add(&dp, &np, n1);
    let am = add(&dm, &nm, n1.conj());
    let c = cmul(&np, &nm);
    let prod = cmul(&ap, &am);
    let len = prod.len().max(c.len());
    let poly: Vec<Complex64> = (0..len)
        .map(|i| {
            let v = prod.get(i).copied().unwrap_or_default() - n2sq * c.get(i).copied().unwrap_or_default();
            // The polynomial is real (its conjugate-coefficient twin is itself).
            Complex64::new(v.re, 0.0)
        })
        .collect();
    let real: Vec<f64> = poly.iter().map(|z| z.re).collect();
    if !real.iter().all(|x| x.is_finite()) {
        return Err(DfError::NonFinite("the forced-solution stability polynomial").into());
    }
    Ok(routh_hurwitz(&real))
}

/// Whether every root of the real polynomial (ascending coefficients) has negative real part,
/// by the Routh array (Routh 1877; Gantmacher, *The Theory of Matrices*, 1959, vol. II,
/// ch. XV): all entries of its first column of one sign. A first-column entry within
/// $10^{-12}$ of the scale of its row counts as zero: a root on or near the imaginary axis is
/// not called stable.
fn routh_hurwitz(c: &[f64]) -> bool {
    let mut c: Vec<f64> = c.to_vec();
    while matches!(c.last(), Some(x) if *x == 0.0) {
        c.pop();
    }
    let n = match c.len() {
        0 => return false,
        k => k - 1,
    };
    if n == 0 {
        return true;
    }
    // Descending, leading coefficient positive.
    let mut d: Vec<f64> = c.iter().rev().copied().collect();
    if d[0] < 0.0 {
        d.iter_mut().for_each(|x| *x = -*x);
    }
    let mut r0: Vec<f64> = d.iter().step_by(2).copied().collect();
    let mut r1: Vec<f64> = d.iter().skip(1).step_by(2).copied().collect();
    for _ in 0..n {
        let scale = r0.iter().chain(r1.iter()).fold(0.0f64, |m, x| m.max(x.abs()));
        let p = r1.first().copied().unwrap_or(0.0);
        if !(p > 1e-12 * scale) {
            return false;
        }
        if r0[0] <= 0.0 {
            return false;
        }
        let next: Vec<f64> = (0..r0.len().saturating_sub(1))
            .map(|k| r0[k + 1] - r0[0] / p * r1.get(k + 1).copied().unwrap_or(0.0))
            .collect();
        r0 = std::mem::replace(&mut r1, next);
        if r1.is_empty() {
            // Only the last row (a constant) remains: it must be positive too.
            return r0.first().is_some_and(|x| *x > 0.0);
        }
    }
    true
}

fn solution(pl: &Plant, e: &Element, w: f64, g: Complex64, a: f64) -> Result<ForcedSolution, ForcedError> {
    let n = n_of(e, a);
    let p = AtFrequency { e, g };
    let slope = p.slope(a);
    let ng = n * g;
    let y = (ng * a).norm();
    let phase = if y > 0.0 { (ng / (1.0 + ng)).arg() } else { 0.0 };
    let (stable, basis) = if slope < 0.0 {
        (false, StabilityBasis::Characteristic)
    } else if pl.rational {
        (characteristic_stable(pl, n, dn_da(e, a), a, w)?, StabilityBasis::Characteristic)
    } else {
        (true, StabilityBasis::FoldOnly)
    };
    for v in [a, y, phase] {
        if !v.is_finite() {
            return Err(DfError::NonFinite("the forced response").into());
        }
    }
    Ok(ForcedSolution {
        error_amplitude: a,
        output_amplitude: y,
        output_phase: phase,
        stable,
        slope: if slope.is_finite() { slope } else { f64::MAX.copysign(slope) },
        basis,
    })
}

fn check_inputs(e: &Element, r: f64, opts: &ForcedOptions) -> Result<(), ForcedError> {
    if !(r.is_finite() && r > 0.0) {
        return Err(ForcedError::InvalidInput { field: "amplitude", value: r, reason: "must be a finite number > 0" });
    }
    if !(4..=10_000).contains(&opts.points_per_decade) {
        return Err(ForcedError::InvalidInput {
            field: "points_per_decade",
            value: opts.points_per_decade as f64,
            reason: "must be between 4 and 10000",
        });
    }
    let _ = e;
    Ok(())
}

/// Every describing-function solution of the forced loop at one frequency `w`.
///
/// # Errors
/// [`ForcedError::InvalidInput`] naming `amplitude` ($R$ not finite or $\le 0$) or `frequency`
/// ($\omega$ not finite or $\le 0$); a non-finite intermediate result.
pub fn solutions_at(g: &Tf, e: &Element, amplitude: f64, w: f64) -> Result<FrequencyPoint, ForcedError> {
    let opts = ForcedOptions::default();
    check_inputs(e, amplitude, &opts)?;
    if !(w.is_finite() && w > 0.0) {
        return Err(ForcedError::InvalidInput { field: "frequency", value: w, reason: "must be a finite number > 0" });
    }
    let pl = Plant::new(g)?;
    Ok(point_at(&pl, e, amplitude, w, &opts)?.0)
}

fn point_at(
    pl: &Plant,
    e: &Element,
    r: f64,
    w: f64,
    opts: &ForcedOptions,
) -> Result<(FrequencyPoint, Scan), ForcedError> {
    let g = pl.g.freq(w);
    if !(g.re.is_finite() && g.im.is_finite()) {
        return Err(ForcedError::InvalidInput {
            field: "frequencies",
            value: w,
            reason: "the plant has a pole on the imaginary axis at this frequency",
        });
    }
    let scan = scan_at(e, g, r, opts);
    let solutions = scan.roots.iter().map(|&a| solution(pl, e, w, g, a)).collect::<Result<Vec<_>, ForcedError>>()?;
    Ok((FrequencyPoint { frequency: w, solutions, complete: scan.complete }, scan))
}

/// [`forced_response_with`] with default options.
///
/// # Errors
/// As [`forced_response_with`].
pub fn forced_response(
    g: &Tf,
    e: &Element,
    amplitude: f64,
    w1: f64,
    w2: f64,
    n: usize,
) -> Result<ForcedResponse, ForcedError> {
    forced_response_with(g, e, amplitude, w1, w2, n, &ForcedOptions::default())
}

/// The extremum of $\mathcal R(E)$ at frequency `w` near `guess`, of the given kind.
fn extremum_near(e: &Element, g: Complex64, guess: f64, is_max: bool) -> Option<(f64, f64)> {
    let p = AtFrequency { e, g };
    let t = e.threshold();
    let want = |d: f64| if is_max { d > 0.0 } else { d < 0.0 };
    let mut delta = 1e-3;
    for _ in 0..14 {
        let a = (guess / (1.0 + delta)).max(t * (1.0 + 1e-12));
        let b = guess * (1.0 + delta);
        let (da, db) = (p.slope(a), p.slope(b));
        if want(da) && !want(db) && db.is_finite() && da.is_finite() {
            let x = crate::solve::brent_with(&mut |x| p.slope(x), (a, da), (b, db))?;
            return Some((x, p.big_r(x)));
        }
        delta *= 2.0;
    }
    None
}

/// The describing-function forced response on the geometric grid of `n` frequencies from `w1`
/// to `w2` (module documentation): every solution at every frequency with its stability, the
/// jumps with their sweep direction and the amplitudes before and after, and the bands with
/// three or more solutions.
///
/// # Errors
/// [`ForcedError::InvalidInput`] naming `amplitude`, `frequencies`, `points` or
/// `points_per_decade`; a failure of the plant's polynomial algebra or a non-finite result.
pub fn forced_response_with(
    g: &Tf,
    e: &Element,
    amplitude: f64,
    w1: f64,
    w2: f64,
    n: usize,
    opts: &ForcedOptions,
) -> Result<ForcedResponse, ForcedError> {
    check_inputs(e, amplitude, opts)?;
    let ws = frequency_grid(w1, w2, n)?;
    let r = amplitude;
    let pl = Plant::new(g)?;
    let mut response = Vec::with_capacity(n);
    let mut scans = Vec::with_capacity(n);
    let mut warnings = Vec::new();
    let mut exhaustive = true;
    for &w in &ws {
        let (pt, scan) = point_at(&pl, e, r, w, opts)?;
        exhaustive &= scan.complete && scan.bounded;
        response.push(pt);
        scans.push(scan);
    }
    if response.iter().any(|p| !p.complete) {
        warnings.push("at some frequencies the amplitude scan's count of extrema did not settle under refinement: a solution may be missing there (complete = false)".into());
    }
    if !pl.rational {
        warnings.push("the plant has dead time: stability is judged by the fold criterion only (dR/dE < 0 is unstable; dR/dE > 0 is reported stable, presuming the quasi-linear loop has no oscillatory instability)".into());
    }
    // Folds in each cell.
    struct FoldAt {
        w: f64,
        a: f64,
        sweep: Sweep,
    }
    let mut folds: Vec<FoldAt> = Vec::new();
    for i in 0..n - 1 {
        let (s0, s1) = (&scans[i], &scans[i + 1]);
        let dcount = s1.roots.len() as i64 - s0.roots.len() as i64;
        let mut net = 0i64;
        // Pair the extrema of the two ends: by order when their kinds line up, else each with
        // the nearest (in log E) of the same kind not yet taken (a pair born in a cusp inside
        // the cell has no partner).
        let mut pairs: Vec<(Extremum, Extremum)> = Vec::new();
        if s0.extrema.len() == s1.extrema.len() && s0.extrema.iter().zip(&s1.extrema).all(|(a, b)| a.is_max == b.is_max)
        {
            pairs.extend(s0.extrema.iter().copied().zip(s1.extrema.iter().copied()));
        } else {
            let mut taken = vec![false; s1.extrema.len()];
            for x0 in &s0.extrema {
                let best = s1
                    .extrema
                    .iter()
                    .enumerate()
                    .filter(|(k, x1)| !taken[*k] && x1.is_max == x0.is_max && (x1.e / x0.e).ln().abs() < 0.5)
                    .min_by(|a, b| (a.1.e / x0.e).ln().abs().total_cmp(&(b.1.e / x0.e).ln().abs()));
                if let Some((k, x1)) = best {
                    taken[k] = true;
                    pairs.push((*x0, *x1));
                }
            }
        }
        {
            for (x0, x1) in pairs.iter() {
                let (f0, f1) = (x0.value - r, x1.value - r);
                if f0 == 0.0 || f1 == 0.0 || (f0 > 0.0) == (f1 > 0.0) {
                    continue;
                }
                let (wa, wb) = (ws[i], ws[i + 1]);
                let (la, lb) = (x0.e.ln(), x1.e.ln());
                let mut last = x0.e;
                let mut rho = |w: f64| {
                    let t = (w / wa).ln() / (wb / wa).ln();
                    let guess = if last.is_finite() { last } else { (la + t * (lb - la)).exp() };
                    match extremum_near(e, pl.g.freq(w), guess, x0.is_max) {
                        Some((a, v)) => {
                            last = a;
                            v - r
                        }
                        None => f64::NAN,
                    }
                };
                let Some(wf) = crate::solve::brent_with(&mut rho, (wa, f0), (wb, f1)) else {
                    warnings.push(format!("a fold between w = {wa} and w = {wb} could not be located"));
                    exhaustive = false;
                    continue;
                };
                let Some((af, _)) = extremum_near(e, pl.g.freq(wf), last, x0.is_max) else { continue };
                // The pair exists where (max and rho > 0) or (min and rho < 0).
                let pair_below = (x0.is_max && f0 > 0.0) || (!x0.is_max && f0 < 0.0);
                net += if pair_below { -2 } else { 2 };
                folds.push(FoldAt {
                    w: wf,
                    a: af,
                    sweep: if pair_below { Sweep::Increasing } else { Sweep::Decreasing },
                });
            }
        }
        if net != dcount {
            exhaustive = false;
            warnings.push(format!(
                "between w = {} and w = {} the number of solutions changes from {} to {} but the located folds account for {net}",
                ws[i],
                ws[i + 1],
                s0.roots.len(),
                s1.roots.len()
            ));
        }
    }
    folds.sort_by(|a, b| a.w.total_cmp(&b.w));
    // The jumps.
    let mut jumps = Vec::new();
    for f in &folds {
        let gf = pl.g.freq(f.w);
        let y_from = (n_of(e, f.a) * f.a * gf).norm();
        let (pt, _) = point_at(&pl, e, r, f.w, opts)?;
        let to = pt
            .solutions
            .iter()
            .filter(|s| s.stable && (s.error_amplitude - f.a).abs() > 1e-4 * f.a)
            .min_by(|x, y| (x.error_amplitude / f.a).ln().abs().total_cmp(&(y.error_amplitude / f.a).ln().abs()));
        if !y_from.is_finite() {
            return Err(DfError::NonFinite("a jump's output amplitude").into());
        }
        jumps.push(Jump {
            frequency: f.w,
            sweep: f.sweep,
            error_amplitude: f.a,
            from_output_amplitude: y_from,
            to_output_amplitude: to.map(|s| s.output_amplitude),
            to_error_amplitude: to.map(|s| s.error_amplitude),
        });
    }
    // Bands: the count is constant between consecutive folds; take it at each sub-interval's
    // geometric midpoint.
    let mut cuts: Vec<(f64, bool)> = vec![(w1, false)];
    cuts.extend(folds.iter().map(|f| (f.w, true)));
    cuts.push((w2, false));
    let mut bands: Vec<SolutionBand> = Vec::new();
    for c in cuts.windows(2) {
        let ((a, fa), (b, fb)) = (c[0], c[1]);
        if !(b > a) {
            continue;
        }
        let mid = (a * b).sqrt();
        let count = scan_at(e, pl.g.freq(mid), r, opts).roots.len();
        if count >= 3 {
            match bands.last_mut() {
                Some(last) if last.to == a => {
                    last.to = b;
                    last.to_is_fold = fb;
                    last.solutions = last.solutions.max(count);
                }
                _ => bands.push(SolutionBand { from: a, to: b, from_is_fold: fa, to_is_fold: fb, solutions: count }),
            }
        }
    }
    Ok(ForcedResponse { input_amplitude: r, response, jumps, three_solution_bands: bands, exhaustive, warnings })
}
