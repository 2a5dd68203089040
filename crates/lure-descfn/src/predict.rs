//! Limit-cycle prediction: every solution of $1 + N(A)\\,G(j\omega) = 0$, and of its biased
//! form for an element without odd symmetry.
//!
//! * Real $N$ (memoryless odd elements): $G(j\omega)$ must be real, so $\omega$ is a real-axis
//!   crossing of $G$ (exact, from `lure-lti`) and $A$ solves $N(A) = -1/G(j\omega)$ — all its
//!   roots, bracketed on a logarithmic amplitude grid that includes each element's thresholds
//!   and breakpoints, then refined by Brent's method ([`crate::solve`], to the last place of
//!   $A$). The grid reaches every root: a catalogue element is a line plus a bounded remainder,
//!   $|N(A) - k| \le 4D/(\pi A)$ (the private `scale` module), so no root of $N = n^*$ lies beyond
//!   $4D/(\pi|n^* - k|)$ — the loop's own amplitude scale, wherever it is relative to the
//!   element's breakpoints.
//! * Complex $N$ (memory): the polylines of $-1/N(A)$ and $G(j\omega)$ are intersected for
//!   starting points, and so are the branches $\omega_i(A)$ where $N(A)G(j\omega)$ is real
//!   and negative; Newton's method in $(A, \omega)$ on the two real equations refines them.
//! * An element without odd symmetry (a custom characteristic) is driven by
//!   $e = B + A\sin\omega t$: the bias balances through the plant's DC gain, $B = -G(0)F_0(A, B)$
//!   (with an integrator: $F_0(A, B) = 0$, which then fixes $B$), and the fundamental as
//!   $1 + N_1(A, B)G(j\omega) = 0$ ([`crate::dual`]; Gelb & Vander Velde 1968, ch. 6). For each
//!   amplitude of the grid every root $B$ of the bias equation is found (bracketed on a grid of
//!   biases covering the interval where the equation can hold, then Brent), the roots are
//!   followed from one amplitude to the next, and $N_1(A, B(A)) = -1/G(j\omega)$ is solved along
//!   each branch.
//!
//! Stability is Loeb's criterion (Loeb 1956; Gelb & Vander Velde 1968, §2.6): with
//! $1 + N(A)G(j\omega) = U + jV$, a cycle is stable when
//! $$\frac{\partial U}{\partial A}\frac{\partial V}{\partial \omega} - \frac{\partial U}{\partial \omega}\frac{\partial V}{\partial A} > 0,$$
//! the analytic form of the chapter's rule (the locus, followed towards larger $A$, leaves the
//! region encircled by $G$); the sign is fixed on Example 3 (stable). It is combined with the
//! requirement that the other roots of the quasi-linear loop $D(s) + N(A)\\,N_G(s) = 0$ lie in
//! the left half-plane (checked for rational $G$), so that plants with integrators, unstable
//! poles or complex $N$ are judged correctly. With a bias the judgment is made on the averaged
//! (slowly varying) dynamics of amplitude and bias (Gelb & Vander Velde 1968, ch. 6; the same
//! perturbation as Loeb's). A perturbation $\delta A, \delta B$ changes $1 + N_1G$ by
//! $G(N_{1,A}\delta A + N_{1,B}\delta B)$, which Loeb's argument turns into the amplitude rate
//! $\dot{\delta A} = -\frac{A}{|F_\omega|^2}(L_A\delta A + L_B\delta B)$ with
//! $L_X = \operatorname{Im}(\overline{GN_{1,X}}F_\omega)$, $F_\omega = N_1\\,dG/d\omega$; the bias moves
//! through the plant's DC behaviour. With one integrator, $G \approx K_0/s$:
//! $\dot{\delta B} = -K_0(F_{0,A}\delta A + F_{0,B}\delta B)$, and the cycle is stable when this
//! $2\times2$ system is (negative trace, positive determinant). With a finite $G(0)$ the bias
//! follows at once, $\delta B = -G(0)\delta F_0$: the DC loop needs $1 + G(0)F_{0,B} > 0$, and
//! Loeb's determinant is taken with $dB/dA = -M_A/M_B$ from the bias equation $M(A, B) = 0$
//! (the value the report shows in every case). With several integrators the averaged bias is
//! not damped to first order, and when the bias does not respond to its own equation
//! ($M_B = 0$) it is not determined: then the judgment is not made.
//!
//! The search range in $\omega$ and in $A$ follows the loop: the plant is handled with its time
//! normalised by a power of two (the private `scale` module), so that a plant at $10^7$ rad/s is solved like
//! one at 1 rad/s, and the amplitudes run from the element's thresholds to past the loop's own
//! amplitude scale.

use crate::dual::dual_input;
use crate::error::DfError;
use crate::n_of;
use crate::scale::{line_plus_bounded, normalise, power_law_root, sampled_line_plus_bounded};
use crate::solve::{brent, brent_with, golden_max};
use lure_lti::{Crossing, NyquistOptions, Poly, Tf};
use lure_nonlinearities::{Element, Sector};
use nalgebra::DMatrix;
use num_complex::Complex64;

/// Which harmonics the harmonic ratio counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Harmonics {
    /// $n = 3, 5$: an odd element (half-wave symmetric output, no even harmonics).
    Odd,
    /// $n = 2, 3, 4, 5$: an element without odd symmetry (its output has even harmonics).
    All,
}

impl Harmonics {
    /// The harmonic numbers counted.
    pub fn numbers(self) -> &'static [u32] {
        match self {
            Harmonics::Odd => &[3, 5],
            Harmonics::All => &[2, 3, 4, 5],
        }
    }
}

/// A predicted limit cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct LimitCycle {
    /// Amplitude $A$ of the sinusoid at the nonlinearity's input.
    pub amplitude: f64,
    /// Frequency $\omega$, rad/s.
    pub frequency: f64,
    /// $N(A)$ there ($N_1(A, B)$ with a bias).
    pub n: Complex64,
    /// $G(j\omega)$ there ($= -1/N(A)$ to rounding).
    pub g: Complex64,
    /// Loeb's determinant $U_A V_\omega - U_\omega V_A$ (positive: stable); with a bias, with
    /// the bias following the amplitude through its balance.
    pub loeb: f64,
    /// Whether the remaining roots of $D + N\\,N_G$ are in the open left half-plane (`None` for
    /// a plant with dead time, where it is not checked).
    pub other_roots_stable: Option<bool>,
    /// The verdict: Loeb positive (with a bias: the averaged amplitude-and-bias dynamics
    /// stable) and the other roots stable (`false` also when the judgment is not made: see
    /// `undecided`).
    pub stable: bool,
    /// The largest $|G(jn\omega)| / |G(j\omega)|$ over the harmonics in `harmonics`: small
    /// means the harmonics are filtered.
    pub harmonic_ratio: f64,
    /// The harmonics the ratio counts.
    pub harmonics: Harmonics,
    /// The bias $B$ of the element's input $e = B + A\sin\omega t$ (0 for an odd element).
    pub bias: f64,
    /// For a biased cycle: whether the averaged bias is stable on its own ($K_0F_{0,B} > 0$
    /// with one integrator $K_0/s$, $1 + G(0)F_{0,B} > 0$ with a finite $G(0)$); `None` for an
    /// odd element, a plant with a zero at $s = 0$ or several integrators.
    pub bias_loop_stable: Option<bool>,
    /// Why the stability is not decided (`None`: decided).
    pub undecided: Option<String>,
}

/// An interval of loop-gain multipliers $\kappa$: from `from` to `to` (`None`: unbounded).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainInterval {
    /// Lower end.
    pub from: f64,
    /// Upper end, `None` for $\infty$.
    pub to: Option<f64>,
}

/// The amplitudes searched.
#[derive(Debug, Clone, PartialEq)]
pub struct AmplitudeSearch {
    /// Smallest amplitude examined.
    pub low: f64,
    /// Largest amplitude examined.
    pub high: f64,
    /// Whether the range provably contains every solution and the whole hunting range
    /// (catalogue elements: by the tail bound); `false` for a custom element, whose
    /// describing function outside the range is not known.
    pub exhaustive: bool,
    /// For a biased search: the biases examined at each amplitude, as a sentence.
    pub bias_note: Option<String>,
    /// The largest frequency examined (rad/s): every crossing of a rational plant lies below
    /// it; a plant with dead time has crossings without end, and only those below are found.
    pub max_frequency: f64,
}

/// Everything the describing function says about a loop.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// Predicted limit cycles, ascending amplitude.
    pub limit_cycles: Vec<LimitCycle>,
    /// $\inf\\{\kappa > 0 : \kappa G \text{ meets } -1/N\\}$; `None` when no $\kappa$ does.
    pub critical_gain: Option<f64>,
    /// Every $\kappa > 0$ for which $\kappa G$ meets the locus (a cycle is predicted for the
    /// loop $\kappa G$), as disjoint intervals, ascending; empty when no gain does.
    pub hunting_range: Vec<GainInterval>,
    /// The amplitudes searched, and whether that is provably everything.
    pub search: AmplitudeSearch,
    /// The element's sector (`None` for an element with memory).
    pub sector: Option<Sector>,
    /// Remarks for the report (a harmonic ratio that is not small, a degenerate plant, ...).
    pub warnings: Vec<String>,
}

/// Options of [`predict_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictOptions {
    /// Upper frequency of the crossing search (default: [`Tf::default_max_frequency`] of the
    /// time-normalised plant, mapped back).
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

/// A cycle found in the time-normalised units, before assessment.
#[derive(Debug, Clone, Copy)]
struct Found {
    a: f64,
    w: f64,
    b: f64,
}

/// What a search returns: cycles, hunting intervals, the amplitude search and remarks.
struct Search {
    cycles: Vec<Found>,
    hunting: Vec<GainInterval>,
    search: AmplitudeSearch,
    warnings: Vec<String>,
}

/// Predicts the limit cycles of the loop $G$ with $f$.
///
/// # Errors
/// As [`predict`].
pub fn predict_with(g: &Tf, e: &Element, opts: &PredictOptions) -> Result<Prediction, DfError> {
    let norm = normalise(g)?;
    let (gt, w0) = (&norm.g, norm.w0);
    let wmax = match opts.max_frequency {
        Some(w) => w / w0,
        None => gt.default_max_frequency()?,
    };
    let mut warnings = Vec::new();
    let (found, bias_mode) = if e.has_memory() {
        (complex_n(gt, e, wmax)?, None)
    } else {
        let crossings = gt.real_axis_crossings(wmax)?;
        if crossings.degenerate {
            warnings.push(
                "G(jw) is real at every frequency: the describing function gives a continuum, not isolated cycles"
                    .into(),
            );
        }
        if e.is_odd() {
            (real_n(e, &crossings.crossings)?, None)
        } else {
            let mode = BiasMode::of(gt);
            (biased(e, &crossings.crossings, mode)?, Some(mode))
        }
    };
    warnings.extend(found.warnings);
    let mut limit_cycles = Vec::new();
    for f in dedupe(found.cycles) {
        let mut lc = match bias_mode {
            None => assess(gt, e, f.a, f.w)?,
            Some(mode) => assess_biased(gt, e, mode, f)?,
        };
        lc.frequency *= w0;
        lc.loeb /= w0;
        if !(lc.frequency.is_finite() && lc.loeb.is_finite()) {
            return Err(DfError::NonFinite("the limit-cycle assessment"));
        }
        if lc.harmonic_ratio > opts.harmonic_warning {
            warnings.push(format!(
                "the cycle at A = {}, w = {} has harmonic ratio {:.3}: G does not filter the harmonics well, treat the prediction with caution",
                short(lc.amplitude),
                short(lc.frequency),
                lc.harmonic_ratio
            ));
        }
        limit_cycles.push(lc);
    }
    limit_cycles.sort_by(|a, b| a.amplitude.total_cmp(&b.amplitude));
    let hunting_range = merge(found.hunting);
    let critical_gain = hunting_range.first().map(|i| i.from);
    let search = AmplitudeSearch { max_frequency: wmax * w0, ..found.search };
    Ok(Prediction { limit_cycles, critical_gain, hunting_range, search, sector: e.sector(), warnings })
}

/// A number for a message: six decimals for moderate magnitudes, seven significant digits
/// otherwise.
fn short(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if (1e-3..1e6).contains(&x.abs()) {
        format!("{x:.6}")
    } else {
        format!("{x:.6e}")
    }
}

/// Sorts and merges overlapping (or touching) intervals.
fn merge(mut v: Vec<GainInterval>) -> Vec<GainInterval> {
    v.retain(|i| i.from.is_finite() && i.from >= 0.0 && i.to.is_none_or(|t| t.is_finite() && t >= i.from));
    v.sort_by(|a, b| a.from.total_cmp(&b.from));
    let mut out: Vec<GainInterval> = Vec::new();
    for i in v {
        if let Some(last) = out.last_mut() {
            let reach = last.to.unwrap_or(f64::INFINITY);
            if i.from <= reach * (1.0 + 1e-12) {
                last.to = match (last.to, i.to) {
                    (Some(a), Some(b)) => Some(a.max(b)),
                    _ => None,
                };
                continue;
            }
        }
        out.push(i);
    }
    out
}

/// A geometric grid from `lo` to `hi` with `per_decade` points per decade (at least 2 points).
fn geometric(lo: f64, hi: f64, per_decade: f64) -> Vec<f64> {
    let decades = (hi / lo).log10().max(0.0);
    let n = ((decades * per_decade).ceil() as usize).clamp(1, 20_000);
    (0..=n).map(|k| lo * (hi / lo).powf(k as f64 / n as f64)).collect()
}

/// Refinement points near thresholds and breakpoints (where $N$ turns), kept in $[lo, hi]$.
fn refine_points(e: &Element, lo: f64, hi: f64, v: &mut Vec<f64>) {
    let t = e.threshold();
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
}

/// The smallest and largest positive breakpoints of an element (the first 400).
fn breakpoint_span(e: &Element) -> Option<(f64, f64)> {
    let reach = match *e {
        Element::Quantizer { step } => 400.0 * step,
        _ => f64::MAX,
    };
    let bps: Vec<f64> = e.breakpoints(reach).into_iter().filter(|p| *p > 0.0).take(400).collect();
    let lo = bps.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = bps.iter().copied().fold(0.0, f64::max);
    (lo.is_finite() && hi > 0.0).then_some((lo, hi))
}

/// The amplitude grid of a memoryless element for the targets $n^* = -1/G(j\omega_c)$: from
/// its threshold (or three decades below its smallest scale) to past every root — by the
/// tail bound for a catalogue element, by the sampled tail for a custom one — and the search
/// it represents.
fn real_grid(e: &Element, targets: &[f64]) -> (Vec<f64>, AmplitudeSearch) {
    let t = e.threshold();
    let span = breakpoint_span(e);
    if matches!(e, Element::Custom(_)) {
        // Six decades either side of the expression's own scale and of the amplitudes where its
        // sampled tail puts the roots.
        let scales = custom_scales(e, targets);
        let lo = if t > 0.0 { t } else { scales.iter().copied().fold(f64::INFINITY, f64::min) * 1e-6 };
        let hi = (scales.iter().copied().fold(0.0, f64::max) * 1e6).max(lo * 1e3);
        let mut v = geometric(lo, hi, 20.0);
        refine_points(e, lo, hi, &mut v);
        return (v, AmplitudeSearch { low: lo, high: hi, exhaustive: false, bias_note: None, max_frequency: f64::NAN });
    }
    // Amplitudes of the loop: where a root of N = n* can be at the largest.
    let mut loop_scales = Vec::new();
    for &n in targets {
        if let Some((k, d)) = line_plus_bounded(e) {
            if d > 0.0 && n != k {
                loop_scales.push(4.0 * d / (std::f64::consts::PI * (n - k).abs()));
            }
        }
        if let Some(a) = power_law_root(e, n.abs()) {
            loop_scales.push(a);
        }
    }
    loop_scales.retain(|a| a.is_finite() && *a > 0.0);
    let own_lo = span.map(|s| s.0).or(loop_scales.iter().copied().reduce(f64::min)).unwrap_or(1.0);
    // The quantiser's breakpoints never end; its describing function peaks at the first level
    // and then settles towards 1 within the tail bound.
    let own_hi = match *e {
        Element::Quantizer { step } => 10.0 * step,
        _ => span.map(|s| s.1).unwrap_or(own_lo),
    };
    let lo = if t > 0.0 { t } else { loop_scales.iter().copied().fold(own_lo, f64::min) * 1e-3 };
    let big = loop_scales.iter().copied().fold(own_hi, f64::max);
    let hi = (big * 10.0).max(own_hi * 10.0).max(lo * 1e3);
    let mut v = geometric(lo, hi, 20.0);
    refine_points(e, lo, hi, &mut v);
    (v, AmplitudeSearch { low: lo, high: hi, exhaustive: true, bias_note: None, max_frequency: f64::NAN })
}

/// The amplitude scales of a custom element in a loop with targets $n^*$: its own (the largest
/// breakpoint, or 1) and, from samples of its tail at $X = 10^6$ times that and at $X/10^3$,
/// where $N(A) = n^*$ would fall — for a tail that grows at most linearly, the line-plus-bounded
/// estimate $4D/(\pi|n^* - k|)$; for a power law $|f| \propto |x|^p$, $p > 1$, the amplitude
/// where $|f(A)|/A = |n^*|$. A guide for the search, not a bound.
fn custom_scales(e: &Element, targets: &[f64]) -> Vec<f64> {
    let own = breakpoint_span(e).map_or(1.0, |s| s.1);
    let mut scales = vec![own];
    let x = own.max(1.0) * 1e6;
    let mag = |x: f64| e.characteristic(x).abs().max(e.characteristic(-x).abs());
    let p = (mag(x) / mag(x * 1e-3)).log10() / 3.0;
    let (k, d) = sampled_line_plus_bounded(e, x);
    for &n in targets {
        if !(p > 1.05) {
            if d > 0.0 && n != k {
                scales.push(4.0 * d / (std::f64::consts::PI * (n - k).abs()));
            }
        } else if p.is_finite() && mag(x) > 0.0 {
            scales.push(x * (n.abs() * x / mag(x)).powf(1.0 / (p - 1.0)));
        }
    }
    scales.retain(|a| a.is_finite() && *a > 0.0);
    scales
}

/// $\lim N(A)$ at the low end of the amplitudes ($A \to$ threshold, or $A \to 0$) and for
/// $A \to \infty$, for a memoryless catalogue element (`None`: not known, a custom element).
fn real_limits(e: &Element) -> (Option<f64>, Option<f64>) {
    let high = match *e {
        Element::SquareLaw { .. } | Element::Cubic { .. } => Some(f64::INFINITY),
        _ => line_plus_bounded(e).map(|(k, _)| k),
    };
    let low = match *e {
        Element::Saturation { slope, .. } => Some(slope),
        Element::Relay { deadzone, hysteresis, .. } if deadzone + hysteresis == 0.0 => Some(f64::INFINITY),
        Element::Coulomb { force, viscous } => Some(if force > 0.0 { f64::INFINITY } else { viscous }),
        Element::SquareLaw { .. } | Element::Cubic { .. } => Some(0.0),
        Element::Custom(_) => None,
        _ => Some(n_of(e, e.threshold()).re),
    };
    (low, high)
}

type Cycles = Vec<Found>;

/// Every $\kappa > 0$ with $\kappa N g = -1$ for $N$ in $[n_{lo}, n_{hi}]$ (real $g$).
fn gains_for(g: f64, n_lo: f64, n_hi: f64) -> Option<GainInterval> {
    if g < 0.0 && n_hi > 0.0 {
        let to = if n_lo > 0.0 { Some(1.0 / (-g * n_lo)) } else { None };
        Some(GainInterval { from: 1.0 / (-g * n_hi), to: to.filter(|t| t.is_finite()) })
    } else if g > 0.0 && n_lo < 0.0 {
        let to = if n_hi < 0.0 { Some(1.0 / (g * -n_hi)) } else { None };
        Some(GainInterval { from: 1.0 / (g * -n_lo), to: to.filter(|t| t.is_finite()) })
    } else {
        None
    }
}

fn real_n(e: &Element, crossings: &[Crossing]) -> Result<Search, DfError> {
    let targets: Vec<f64> = crossings.iter().filter(|c| c.g.re != 0.0).map(|c| -1.0 / c.g.re).collect();
    let (grid, search) = real_grid(e, &targets);
    let nvals: Vec<f64> = grid.iter().map(|&a| n_of(e, a).re).collect();
    let mut cycles = Vec::new();
    for c in crossings {
        if c.g.re == 0.0 {
            continue;
        }
        let target = -1.0 / c.g.re;
        let mut h = |a: f64| n_of(e, a).re - target;
        for i in 0..grid.len() {
            let hi = nvals[i] - target;
            if hi == 0.0 {
                // Exactly on a grid point; skip flat stretches (a continuum of solutions).
                let flat_left = i > 0 && nvals[i - 1] - target == 0.0;
                let flat_right = i + 1 < grid.len() && nvals[i + 1] - target == 0.0;
                if !flat_left && !flat_right {
                    cycles.push(Found { a: grid[i], w: c.frequency, b: 0.0 });
                }
                continue;
            }
            if i + 1 < grid.len() {
                let hn = nvals[i + 1] - target;
                if hn != 0.0 && hi.signum() != hn.signum() {
                    if let Some(a) = brent_with(&mut h, (grid[i], hi), (grid[i + 1], hn)) {
                        cycles.push(Found { a, w: c.frequency, b: 0.0 });
                    }
                }
            }
        }
    }
    // The range of N over the amplitudes: the grid, its extremes refined, the known limits.
    let mut n_hi = nvals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut n_lo = nvals.iter().copied().fold(f64::INFINITY, f64::min);
    let imax = nvals.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1)).map(|(i, _)| i);
    let imin = nvals.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1)).map(|(i, _)| i);
    if let Some(i) = imax.filter(|i| *i > 0 && i + 1 < grid.len()) {
        n_hi = n_hi.max(golden_max(&mut |a| n_of(e, a).re, grid[i - 1], grid[i + 1]).1);
    }
    if let Some(i) = imin.filter(|i| *i > 0 && i + 1 < grid.len()) {
        n_lo = n_lo.min(-golden_max(&mut |a| -n_of(e, a).re, grid[i - 1], grid[i + 1]).1);
    }
    let (low, high) = real_limits(e);
    for l in [low, high].into_iter().flatten() {
        n_hi = n_hi.max(l);
        n_lo = n_lo.min(l);
    }
    // Suprema known in closed form (the slope K of a saturation or a dead zone, whose N tends
    // to K without reaching it; the relay with dead zone peaks at A = delta sqrt 2).
    match *e {
        Element::Saturation { slope, .. } | Element::DeadZone { slope, .. } => n_hi = slope,
        Element::Relay { output, deadzone, hysteresis } if hysteresis == 0.0 && deadzone > 0.0 => {
            n_hi = 2.0 * output / (std::f64::consts::PI * deadzone);
        }
        _ => {}
    }
    if e.threshold() > 0.0 {
        // Below the threshold the output has no fundamental: N = 0 is not a cycle.
        n_lo = n_lo.max(0.0);
    }
    let hunting = crossings.iter().filter_map(|c| gains_for(c.g.re, n_lo, n_hi)).collect();
    Ok(Search { cycles, hunting, search, warnings: Vec::new() })
}

fn dedupe(mut v: Cycles) -> Cycles {
    v.sort_by(|a, b| a.a.total_cmp(&b.a).then(a.w.total_cmp(&b.w)));
    v.dedup_by(|b, a| {
        (b.a - a.a).abs() <= 1e-9 * a.a
            && (b.w - a.w).abs() <= 1e-9 * a.w
            && (b.b - a.b).abs() <= 1e-9 * (a.a + a.b.abs())
    });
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

/// The largest $|G(jn\omega)|/|G(j\omega)|$ over the harmonics counted.
fn harmonic_ratio(g: &Tf, w: f64, which: Harmonics) -> f64 {
    let g1 = g.freq(w).norm();
    which.numbers().iter().map(|&n| g.freq(f64::from(n) * w).norm()).fold(0.0, f64::max) / g1
}

fn assess(g: &Tf, e: &Element, a: f64, w: f64) -> Result<LimitCycle, DfError> {
    let n = n_of(e, a);
    let gw = g.freq(w);
    let fa = dn_da(e, a) * gw;
    let fw = n * g.freq_derivative(w);
    let loeb = fa.re * fw.im - fw.re * fa.im;
    let other_roots_stable = if g.is_rational() { Some(other_roots_stable(g, n, w)?) } else { None };
    let harmonic_ratio = harmonic_ratio(g, w, Harmonics::Odd);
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
        harmonics: Harmonics::Odd,
        bias: 0.0,
        bias_loop_stable: None,
        undecided: None,
    })
}

/// Roots of $D(s) + n\\,N_G(s)$ other than those at $\pm j\omega$ ($+j\omega$ only for complex
/// $n$) all have negative real part.
fn other_roots_stable(g: &Tf, n: Complex64, w: f64) -> Result<bool, DfError> {
    let mut r = loop_roots(g, n)?;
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

/// The roots of $D(s) + n\\,N_G(s)$.
fn loop_roots(g: &Tf, n: Complex64) -> Result<Vec<Complex64>, DfError> {
    let d = g.den().coeffs();
    let num = g.num().coeffs();
    let len = d.len().max(num.len());
    let c: Vec<Complex64> = (0..len)
        .map(|k| Complex64::new(d.get(k).copied().unwrap_or(0.0), 0.0) + n * num.get(k).copied().unwrap_or(0.0))
        .collect();
    complex_roots(&c)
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

// ---------------------------------------------------------------------------------------------
// Elements without odd symmetry: bias and sinusoid.
// ---------------------------------------------------------------------------------------------

/// How the bias balances through the plant's DC gain.
#[derive(Debug, Clone, Copy, PartialEq)]
enum BiasMode {
    /// A pole at $s = 0$: the mean of the element's output must vanish, $F_0(A, B) = 0$.
    Integrating,
    /// A zero at $s = 0$: the bias of $e$ is zero.
    Blocking,
    /// Finite nonzero $G(0)$: $B + G(0)F_0(A, B) = 0$.
    Finite(f64),
}

impl BiasMode {
    fn of(g: &Tf) -> Self {
        let d0 = g.den().coeffs().first().copied().unwrap_or(0.0);
        let n0 = g.num().coeffs().first().copied().unwrap_or(0.0);
        if d0 == 0.0 {
            BiasMode::Integrating
        } else if n0 == 0.0 {
            BiasMode::Blocking
        } else {
            BiasMode::Finite(n0 / d0)
        }
    }

    /// The bias equation $M(A, B)$ at loop gain 1.
    fn residual(self, d: DualInput2) -> f64 {
        match self {
            BiasMode::Integrating => d.mean,
            BiasMode::Blocking => d.b,
            BiasMode::Finite(g0) => d.b + g0 * d.mean,
        }
    }
}

/// The dual-input values with the bias they were computed at.
#[derive(Debug, Clone, Copy)]
struct DualInput2 {
    b: f64,
    mean: f64,
    n1: f64,
}

fn dual(e: &Element, a: f64, b: f64) -> Result<DualInput2, DfError> {
    let d = dual_input(e, a, b)?;
    Ok(DualInput2 { b, mean: d.mean, n1: d.n1 })
}

/// The hull $[z_-, z_+]$ of the inputs where the characteristic vanishes or changes sign
/// (sampled over its breakpoints and a logarithmic grid out to `x_max`); `None` when it never
/// does there.
fn sign_change_hull(e: &Element, x_max: f64) -> Option<(f64, f64)> {
    let mut xs: Vec<f64> = vec![0.0];
    for i in 0..=600 {
        let x = x_max * 10f64.powf(-15.0 * (600 - i) as f64 / 600.0);
        xs.push(x);
        xs.push(-x);
    }
    for p in e.breakpoints(x_max) {
        xs.extend([p, p * (1.0 + 1e-9) + 1e-300, p * (1.0 - 1e-9) - 1e-300]);
    }
    xs.sort_by(f64::total_cmp);
    let vals: Vec<f64> = xs.iter().map(|&x| e.characteristic(x)).collect();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..xs.len() {
        let here = vals[i] == 0.0 || (i + 1 < xs.len() && (vals[i] < 0.0) != (vals[i + 1] < 0.0) && vals[i + 1] != 0.0);
        if here {
            let x1 = if vals[i] == 0.0 { xs[i] } else { xs[i + 1] };
            lo = lo.min(xs[i]);
            hi = hi.max(x1);
        }
    }
    // The neighbours of a breakpoint at 0 are +-1e-300: that is 0.
    let snap = |v: f64| if v.abs() < 1e-200 { 0.0 } else { v };
    (lo <= hi).then_some((snap(lo), snap(hi)))
}

/// Whether the characteristic is non-decreasing on samples out to `x_max` (a logarithmic grid
/// either side of 0 and the breakpoints).
fn non_decreasing(e: &Element, x_max: f64) -> bool {
    let mut xs: Vec<f64> = vec![0.0];
    for i in 0..=2000 {
        let x = x_max * 10f64.powf(-15.0 * (2000 - i) as f64 / 2000.0);
        xs.push(x);
        xs.push(-x);
    }
    xs.extend(e.breakpoints(x_max));
    xs.sort_by(f64::total_cmp);
    let v: Vec<f64> = xs.iter().map(|&x| e.characteristic(x)).collect();
    v.windows(2).all(|w| w[1] >= w[0] - 1e-12 * (w[0].abs() + w[1].abs()))
}

/// The bias equation whose roots in $B$ form the branches for the crossing with value `gc`:
/// with an integrator or a blocking zero it does not depend on the gain; with a finite $G(0)$
/// the loop $\kappa G$ balances its bias as $B + \kappa G(0)F_0 = 0$ with
/// $\kappa = -1/(N_1 g_c)$, i.e. $B N_1 g_c - G(0)F_0 = 0$.
fn branch_residual(mode: BiasMode, gc: f64, d: DualInput2) -> f64 {
    match mode {
        BiasMode::Finite(g0) => d.b * d.n1 * gc - g0 * d.mean,
        _ => mode.residual(d),
    }
}

/// Every root $B$ of the branch residual at amplitude `a` in $[b_{lo}, b_{hi}]$: sign changes
/// on a grid of `m` intervals, refined by Brent.
fn bias_roots(
    e: &Element,
    mode: BiasMode,
    gc: f64,
    a: f64,
    (blo, bhi): (f64, f64),
    m: usize,
) -> Result<Vec<f64>, DfError> {
    if mode == BiasMode::Blocking {
        return Ok(vec![0.0]);
    }
    let bs: Vec<f64> = (0..=m).map(|k| blo + (bhi - blo) * k as f64 / m as f64).collect();
    let mut vals = Vec::with_capacity(bs.len());
    for &b in &bs {
        vals.push(branch_residual(mode, gc, dual(e, a, b)?));
    }
    let mut failed = None;
    let mut f = |b: f64| match dual(e, a, b) {
        Ok(d) => branch_residual(mode, gc, d),
        Err(err) => {
            failed = Some(err);
            f64::NAN
        }
    };
    let mut out = Vec::new();
    for k in 0..m {
        if vals[k] == 0.0 {
            out.push(bs[k]);
        } else if (vals[k] < 0.0) != (vals[k + 1] < 0.0) && vals[k + 1] != 0.0 {
            if let Some(b) = brent_with(&mut f, (bs[k], vals[k]), (bs[k + 1], vals[k + 1])) {
                out.push(b);
            }
        }
    }
    if vals[m] == 0.0 {
        out.push(bs[m]);
    }
    if let Some(err) = failed {
        return Err(err);
    }
    Ok(out)
}

/// The biases examined at amplitude $A$: where the bias equation can hold. With an integrator
/// $F_0 = 0$ needs the input's range $[B - A, B + A]$ to meet the characteristic's sign
/// changes, $B \in [z_- - A, z_+ + A]$; with a finite $G(0)$ also $|B| \le |G(0)|\max|f|$ over
/// that range, searched with a margin; with a blocking zero $B = 0$.
fn bias_interval(e: &Element, mode: BiasMode, hull: (f64, f64), a: f64) -> (f64, f64) {
    let (zlo, zhi) = hull;
    match mode {
        BiasMode::Integrating | BiasMode::Blocking => (zlo - a, zhi + a),
        BiasMode::Finite(g0) => {
            let x = zlo.abs().max(zhi.abs()) + 2.0 * a;
            let fmax = (0..=64)
                .map(|k| x * (k as f64 / 32.0 - 1.0))
                .map(|xx| e.characteristic(xx).abs())
                .filter(|v| v.is_finite())
                .fold(0.0, f64::max);
            let r = g0.abs() * fmax * 2.0;
            (zlo - a - r, zhi + a + r)
        }
    }
}

/// One point of a bias branch.
#[derive(Debug, Clone, Copy)]
struct BranchPoint {
    a: f64,
    b: f64,
    /// $N_1(A, B)$ there.
    n1: f64,
}

/// The bias branches over the amplitude grid and the ranges of $N_1$ they cover.
struct Branches {
    /// The roots $B$ (with $N_1$) at each amplitude of the grid.
    rows: Vec<Vec<BranchPoint>>,
    /// Intervals $[\min N_1, \max N_1]$ covered: each branch piece between neighbouring grid
    /// amplitudes (interior extrema refined by golden section), and the single points where
    /// the branches cannot be paired.
    n1_ranges: Vec<(f64, f64)>,
}

/// The branches of the bias equation for the crossing value `gc` (ignored unless the plant has
/// a finite nonzero $G(0)$).
fn branches(
    e: &Element,
    mode: BiasMode,
    gc: f64,
    grid: &[f64],
    hull: (f64, f64),
    m: usize,
) -> Result<Branches, DfError> {
    let mut rows: Vec<Vec<BranchPoint>> = Vec::with_capacity(grid.len());
    for &a in grid {
        let mut row = Vec::new();
        for b in bias_roots(e, mode, gc, a, bias_interval(e, mode, hull, a), m)? {
            row.push(BranchPoint { a, b, n1: dual(e, a, b)?.n1 });
        }
        rows.push(row);
    }
    let mut n1_ranges = Vec::new();
    for j in 0..rows.len() {
        n1_ranges.extend(rows[j].iter().map(|p| (p.n1, p.n1)));
        if !(j + 1 < rows.len() && rows[j].len() == rows[j + 1].len()) {
            continue;
        }
        for (i, (p, q)) in rows[j].iter().zip(&rows[j + 1]).enumerate() {
            n1_ranges.push((p.n1.min(q.n1), p.n1.max(q.n1)));
            // An interior extremum at j + 1: refined by golden section along the branch.
            if j + 2 < rows.len() && rows[j + 2].len() == rows[j + 1].len() {
                let r = &rows[j + 2][i];
                let (n0, n1, n2) = (p.n1, q.n1, r.n1);
                if (n1 > n0 && n1 > n2) || (n1 < n0 && n1 < n2) {
                    let sign = if n1 > n0 { 1.0 } else { -1.0 };
                    let w = roots_window(&rows, j, (p.b.min(r.b), p.b.max(r.b)), p.a);
                    let mut nf = |a: f64| match bias_on_branch(e, mode, gc, a, w) {
                        Ok(Some(b)) => dual(e, a, b).map_or(f64::NEG_INFINITY, |d| sign * d.n1),
                        _ => f64::NEG_INFINITY,
                    };
                    let (_, v) = golden_max(&mut nf, p.a, r.a);
                    let v = sign * v;
                    if v.is_finite() {
                        n1_ranges.push((v.min(n1), v.max(n1)));
                    }
                }
            }
        }
    }
    Ok(Branches { rows, n1_ranges })
}

/// Cycles and hunting range of an element without odd symmetry.
fn biased(e: &Element, crossings: &[Crossing], mode: BiasMode) -> Result<Search, DfError> {
    let targets: Vec<f64> = crossings.iter().filter(|c| c.g.re != 0.0).map(|c| -1.0 / c.g.re).collect();
    let (_, mut search) = real_grid(e, &targets);
    // Each amplitude solves the bias equation, so the grid is coarser than for an odd element
    // and spans three decades either side of the element's breakpoints and of the amplitudes
    // where the sampled tail puts the roots (the breakpoints keep their refinement points).
    let mut scales = custom_scales(e, &targets);
    if let Some((lo, _)) = breakpoint_span(e) {
        scales.push(lo);
    }
    if let (Some(lo), Some(hi)) = (scales.iter().copied().reduce(f64::min), scales.iter().copied().reduce(f64::max)) {
        search.low = lo * 1e-3;
        search.high = hi * 1e3;
    }
    let mut grid = geometric(search.low, search.high, 8.0);
    refine_points(e, search.low, search.high, &mut grid);
    let x_max = breakpoint_span(e).map_or(1.0, |s| s.1).max(search.high) * 10.0;
    let mut warnings = Vec::new();
    let Some(hull) = sign_change_hull(e, x_max) else {
        if mode == BiasMode::Integrating {
            warnings.push(
                "the element's output never changes sign: with an integrating plant its mean cannot vanish, so there is no periodic balance (the integrator drifts)"
                    .into(),
            );
        }
        search.bias_note = Some("the characteristic never changes sign: no bias balances".into());
        return Ok(Search { cycles: Vec::new(), hunting: Vec::new(), search, warnings });
    };
    search.bias_note = Some(match mode {
        BiasMode::Integrating if hull.0 == hull.1 => format!(
            "with the integrator the bias B solves F0(A, B) = 0 (the output's mean vanishes), searched over B within A of {} where f changes sign",
            short(hull.0)
        ),
        BiasMode::Integrating => format!(
            "with the integrator the bias B solves F0(A, B) = 0 (the output's mean vanishes), searched over B from {} - A to {} + A, where f changes sign",
            short(hull.0),
            short(hull.1)
        ),
        BiasMode::Blocking => "G(0) = 0: the bias is zero".into(),
        BiasMode::Finite(g0) => {
            format!("the bias solves B + G(0) F0(A, B) = 0 with G(0) = {}, searched over B within 2 |G(0)| max|f| of [z-, z+] widened by A", short(g0))
        }
    });
    // The bias grid: with a non-decreasing characteristic (checked on samples) the mean
    // F0(A, B) is non-decreasing in B and the integrator's bias equation has one root interval,
    // so a coarse grid suffices; otherwise a finer one looks for several roots.
    let m = if mode == BiasMode::Integrating && non_decreasing(e, x_max) { 4 } else { 24 };
    let mut cycles = Vec::new();
    let mut hunting = Vec::new();
    // With an integrator or a blocking zero the branches do not depend on the crossing: they
    // and the range of N1 along them are computed once.
    let shared = if matches!(mode, BiasMode::Finite(_)) { None } else { Some(branches(e, mode, 0.0, &grid, hull, m)?) };
    for c in crossings.iter().filter(|c| c.g.re != 0.0) {
        let gc = c.g.re;
        let own;
        let br = match &shared {
            Some(br) => br,
            None => {
                own = branches(e, mode, gc, &grid, hull, m)?;
                &own
            }
        };
        hunting.extend(br.n1_ranges.iter().filter_map(|&(lo, hi)| gains_for(gc, lo, hi)));
        // Cycles: N1 = -1/g_c along a branch.
        let target = -1.0 / gc;
        for (j, (row, next)) in br.rows.iter().zip(br.rows.iter().skip(1)).enumerate() {
            if row.len() != next.len() {
                continue;
            }
            for (p, q) in row.iter().zip(next) {
                if (p.n1 < target) != (q.n1 < target) {
                    let win = roots_window(&br.rows, j, (p.b, q.b), p.a);
                    if let Some(f) = solve_along_branch(e, mode, c, (p, q), win)? {
                        cycles.push(f);
                    }
                }
            }
        }
    }
    search.exhaustive = false;
    Ok(Search { cycles, hunting, search, warnings })
}

/// The bias bracket for following a branch between grid amplitudes: the roots' span, widened by
/// four times the span (at least $10^{-3}A$) but at most to half the distance to the
/// neighbouring roots at those amplitudes.
fn roots_window(pts: &[Vec<BranchPoint>], j: usize, (b0, b1): (f64, f64), a: f64) -> (f64, f64) {
    let (lo, hi) = (b0.min(b1), b0.max(b1));
    let mut below = f64::NEG_INFINITY;
    let mut above = f64::INFINITY;
    for row in &pts[j..(j + 3).min(pts.len())] {
        for p in row {
            if p.b < lo {
                below = below.max(p.b);
            }
            if p.b > hi {
                above = above.min(p.b);
            }
        }
    }
    let pad = (4.0 * (hi - lo)).max(1e-3 * a);
    let l = if below.is_finite() { (0.5 * (lo + below)).max(lo - pad) } else { lo - pad };
    let h = if above.is_finite() { (0.5 * (hi + above)).min(hi + pad) } else { hi + pad };
    (l, h)
}

/// The bias on a branch at amplitude `a`, in the bracket `win`.
fn bias_on_branch(e: &Element, mode: BiasMode, gc: f64, a: f64, win: (f64, f64)) -> Result<Option<f64>, DfError> {
    if mode == BiasMode::Blocking {
        return Ok(Some(0.0));
    }
    let mut failed = None;
    let mut f = |b: f64| match dual(e, a, b) {
        Ok(d) => branch_residual(mode, gc, d),
        Err(err) => {
            failed = Some(err);
            f64::NAN
        }
    };
    let r = brent(&mut f, win.0, win.1);
    if let Some(err) = failed {
        return Err(err);
    }
    Ok(r)
}

/// The cycle $N_1(A, B(A)) = -1/g_c$ on a branch between two grid points: Brent in $A$, the
/// bias re-solved at each amplitude inside the branch's window.
fn solve_along_branch(
    e: &Element,
    mode: BiasMode,
    c: &Crossing,
    (p, q): (&BranchPoint, &BranchPoint),
    win: (f64, f64),
) -> Result<Option<Found>, DfError> {
    let gc = c.g.re;
    let target = -1.0 / gc;
    let mut failed = None;
    let mut h = |a: f64| -> f64 {
        match bias_on_branch(e, mode, gc, a, win) {
            Ok(Some(b)) => match dual(e, a, b) {
                Ok(d) => d.n1 - target,
                Err(err) => {
                    failed = Some(err);
                    f64::NAN
                }
            },
            Ok(None) => f64::NAN,
            Err(err) => {
                failed = Some(err);
                f64::NAN
            }
        }
    };
    let a = brent_with(&mut h, (p.a, p.n1 - target), (q.a, q.n1 - target));
    if let Some(err) = failed {
        return Err(err);
    }
    let Some(a) = a else { return Ok(None) };
    let Some(b) = bias_on_branch(e, mode, gc, a, win)? else { return Ok(None) };
    Ok(Some(Found { a, w: c.frequency, b }))
}

/// Loeb's criterion with the bias following the amplitude, the other roots and the bias loop.
fn assess_biased(g: &Tf, e: &Element, mode: BiasMode, f: Found) -> Result<LimitCycle, DfError> {
    let (a, w, b) = (f.a, f.w, f.b);
    let d = dual(e, a, b)?;
    let n = Complex64::new(d.n1, 0.0);
    let gw = g.freq(w);
    // Partial derivatives by central differences.
    let ha = 1e-6 * a;
    let hb = 1e-6 * (a + b.abs());
    let (dap, dam) = (dual(e, a + ha, b)?, dual(e, a - ha, b)?);
    let (dbp, dbm) = (dual(e, a, b + hb)?, dual(e, a, b - hb)?);
    let n_a = (dap.n1 - dam.n1) / (2.0 * ha);
    let n_b = (dbp.n1 - dbm.n1) / (2.0 * hb);
    let m_a = (mode.residual(dap) - mode.residual(dam)) / (2.0 * ha);
    let m_b = (mode.residual(dbp) - mode.residual(dbm)) / (2.0 * hb);
    let f0_a = (dap.mean - dam.mean) / (2.0 * ha);
    let f0_b = (dbp.mean - dbm.mean) / (2.0 * hb);
    let mut undecided: Option<String> = None;
    // Loeb's determinant with the bias following the amplitude through its balance
    // (dB/dA = -M_A/M_B), the number the report shows.
    let db_da = match mode {
        BiasMode::Blocking => 0.0,
        _ if m_b != 0.0 && m_b.is_finite() => -m_a / m_b,
        _ => 0.0,
    };
    let gp = g.freq_derivative(w);
    let fw = n * gp;
    let loeb_of = |dn: f64| {
        let fa = gw * dn;
        fa.re * fw.im - fw.re * fa.im
    };
    let loeb = loeb_of(n_a + n_b * db_da);
    let other_roots_stable = if g.is_rational() { Some(other_roots_stable(g, n, w)?) } else { None };
    // The averaged (slowly varying) dynamics of the amplitude and the bias: from Loeb's
    // perturbation, dA/dt = -(A/|F_w|^2)(L_A dA + L_B dB) with L_X = Im(conj(G N1_X) F_w);
    // the bias through the plant's DC behaviour.
    let d = g.den().coeffs();
    let poles_at_zero = d.iter().take_while(|v| **v == 0.0).count();
    let (stable_slow, bias_loop_stable) = match mode {
        BiasMode::Blocking => (loeb > 0.0, None),
        BiasMode::Finite(g0) => {
            // dB = -G(0)(F0_A dA + F0_B dB) at once: the DC loop 1 + G(0) dF0/dB must be
            // positive, and the bias follows the amplitude.
            let dc = 1.0 + g0 * f0_b > 0.0;
            (dc && loeb > 0.0, Some(dc))
        }
        BiasMode::Integrating if poles_at_zero == 1 => {
            // G ~ K0/s: dB/dt = -K0 (F0_A dA + F0_B dB); stable when the 2x2 rates have a
            // negative trace and a positive determinant.
            let k0 = g.num().coeffs().first().copied().unwrap_or(0.0) / d[1];
            let r = a / fw.norm_sqr();
            let (la, lb) = (loeb_of(n_a), loeb_of(n_b));
            let (j11, j12, j21, j22) = (-r * la, -r * lb, -k0 * f0_a, -k0 * f0_b);
            let trace = j11 + j22;
            let det = j11 * j22 - j12 * j21;
            (trace < 0.0 && det > 0.0, Some(k0 * f0_b > 0.0))
        }
        BiasMode::Integrating => {
            undecided = Some(format!(
                "with {poles_at_zero} poles at s = 0 the averaged bias is not damped to first order: its stability is not decided"
            ));
            (false, None)
        }
    };
    if undecided.is_none() && !(m_b.abs() > 1e-9 * m_a.abs().max(f64::MIN_POSITIVE)) && mode != BiasMode::Blocking {
        undecided = Some(
            "the bias equation does not respond to the bias (dM/dB = 0): the bias is not determined near the cycle"
                .into(),
        );
    }
    let harmonic_ratio = harmonic_ratio(g, w, Harmonics::All);
    for v in [a, w, b, loeb, harmonic_ratio, n.re, f0_a, f0_b] {
        if !v.is_finite() {
            return Err(DfError::NonFinite("the limit-cycle assessment"));
        }
    }
    let stable = undecided.is_none() && stable_slow && other_roots_stable != Some(false);
    Ok(LimitCycle {
        amplitude: a,
        frequency: w,
        n,
        g: gw,
        loeb,
        other_roots_stable,
        stable,
        harmonic_ratio,
        harmonics: Harmonics::All,
        bias: b,
        bias_loop_stable,
        undecided,
    })
}

// ---------------------------------------------------------------------------------------------
// Complex N: elements with memory.
// ---------------------------------------------------------------------------------------------

/// The amplitude grid of an element with memory: from its threshold to past the loop's
/// amplitude scale $4D|g_c|/\pi$ at every real-axis crossing $g_c$ (where $|N| \approx 1/|g_c|$),
/// or $4D|g_c|/(\pi|1 + kg_c|)$ when $N$ tends to $k \ne 0$.
fn memory_grid(g: &Tf, e: &Element, wmax: f64) -> Result<(Vec<f64>, AmplitudeSearch), DfError> {
    let t = e.threshold();
    let (k, d) = line_plus_bounded(e).unwrap_or((0.0, t));
    let mut hi = t * 1e6;
    for c in g.real_axis_crossings(wmax)?.crossings {
        let gm = c.g.norm();
        let denom = if k == 0.0 { 1.0 } else { (1.0 + k * c.g).norm().max(1e-6) };
        hi = hi.max(1e3 * 4.0 * d * gm / (std::f64::consts::PI * denom));
    }
    let lo = t;
    let mut v = geometric(lo, hi, 30.0);
    refine_points(e, lo, hi, &mut v);
    Ok((v, AmplitudeSearch { low: lo, high: hi, exhaustive: true, bias_note: None, max_frequency: f64::NAN }))
}

/// Complex $N$: polyline intersections and branch sign changes for starting points, then
/// Newton in $(A, \omega)$; the hunting range from the branches $\kappa_i(A)$.
fn complex_n(g: &Tf, e: &Element, wmax: f64) -> Result<Search, DfError> {
    let (grid, mut search) = memory_grid(g, e, wmax)?;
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
    let branches = kappa_branches(g, e, &grid, wmax)?;
    starts.extend(branches.starts.iter().copied());
    let mut cycles = Vec::new();
    for (a0, w0) in starts {
        if let Some((a, w)) = newton_aw(g, e, a0, w0) {
            cycles.push(Found { a, w, b: 0.0 });
        }
    }
    let mut hunting = branches.intervals;
    if let Some(first) = branches.first_low {
        if locus_start_meets_low_frequency_asymptote(g, e)? {
            // The smallest kappa sits at the threshold end of the locus, whose end point lies
            // in the direction in which G(jw) goes to infinity as w -> 0 (an integrator):
            // kappa -> 0 there, and the infimum is 0 (not attained).
            hunting.push(GainInterval { from: 0.0, to: Some(first) });
        }
    }
    search.exhaustive = branches.resolved;
    Ok(Search { cycles, hunting, search, warnings: Vec::new() })
}

/// The branches $\kappa_i(A) = -1/\operatorname{Re}(N(A)G(j\omega_i(A)))$ where $N G$ is real
/// and negative.
struct KappaBranches {
    /// Hunting intervals covered by the sampled branches.
    intervals: Vec<GainInterval>,
    /// Starting points where $\kappa_i - 1$ changes sign along a branch.
    starts: Vec<(f64, f64)>,
    /// The smallest $\kappa$ near the first amplitude of the grid (the threshold end).
    first_low: Option<f64>,
    /// Whether every branch reaching the largest amplitude was resolved by its limit.
    resolved: bool,
}

/// One root of a branch at one amplitude.
#[derive(Debug, Clone, Copy)]
struct Node {
    w: f64,
    kappa: Option<f64>,
}

fn nodes_at(g: &Tf, e: &Element, a: f64, wmax: f64) -> Result<Vec<Node>, DfError> {
    let n = n_of(e, a);
    if n.norm() == 0.0 {
        return Ok(Vec::new());
    }
    let mut ws = real_product_frequencies(g, n, wmax)?;
    ws.sort_by(f64::total_cmp);
    Ok(ws
        .into_iter()
        .map(|w| {
            let p = n * g.freq(w);
            Node { w, kappa: (p.re < 0.0).then(|| -1.0 / p.re).filter(|k| k.is_finite()) }
        })
        .collect())
}

/// The hunting intervals and the starting points of one cell $[a_0, a_1]$ whose roots pair in
/// order.
fn add_cell(
    (a0, a1): (f64, f64),
    l0: &[Node],
    l1: &[Node],
    intervals: &mut Vec<GainInterval>,
    starts: &mut Vec<(f64, f64)>,
) {
    for (p, q) in l0.iter().zip(l1) {
        if let (Some(kp), Some(kq)) = (p.kappa, q.kappa) {
            intervals.push(GainInterval { from: kp.min(kq), to: Some(kp.max(kq)) });
            if (kp - 1.0).signum() != (kq - 1.0).signum() {
                let s = ((1.0 - kp) / (kq - kp)).clamp(0.0, 1.0);
                starts.push((a0 * (a1 / a0).powf(s), p.w * (q.w / p.w).powf(s)));
            }
        }
    }
}

fn kappa_branches(g: &Tf, e: &Element, grid: &[f64], wmax: f64) -> Result<KappaBranches, DfError> {
    let mut levels: Vec<Vec<Node>> = Vec::with_capacity(grid.len());
    for &a in grid {
        levels.push(nodes_at(g, e, a, wmax)?);
    }
    let mut intervals = Vec::new();
    let mut starts = Vec::new();
    for j in 0..grid.len() {
        for nd in &levels[j] {
            if let Some(k) = nd.kappa {
                intervals.push(GainInterval { from: k, to: Some(k) });
            }
        }
        if j + 1 == grid.len() {
            break;
        }
        if levels[j].len() == levels[j + 1].len() {
            add_cell((grid[j], grid[j + 1]), &levels[j], &levels[j + 1], &mut intervals, &mut starts);
        } else {
            // A fold (roots appear or vanish): subdivide the cell and pair what can be paired.
            let sub = geometric(grid[j], grid[j + 1], 1.0).len().max(2);
            let n = 16.max(sub);
            let mut prev = (grid[j], levels[j].clone());
            for s in 1..=n {
                let a = grid[j] * (grid[j + 1] / grid[j]).powf(s as f64 / n as f64);
                let here = if s == n { levels[j + 1].clone() } else { nodes_at(g, e, a, wmax)? };
                for nd in &here {
                    if let Some(k) = nd.kappa {
                        intervals.push(GainInterval { from: k, to: Some(k) });
                    }
                }
                if prev.1.len() == here.len() {
                    add_cell((prev.0, a), &prev.1, &here, &mut intervals, &mut starts);
                }
                prev = (a, here);
            }
        }
    }
    // Interior extrema of each branch: refine by golden section on the paired neighbours.
    for j in 1..grid.len().saturating_sub(1) {
        let (l0, l1, l2) = (&levels[j - 1], &levels[j], &levels[j + 1]);
        if l0.len() != l1.len() || l1.len() != l2.len() {
            continue;
        }
        for i in 0..l1.len() {
            let (Some(k0), Some(k1), Some(k2)) = (l0[i].kappa, l1[i].kappa, l2[i].kappa) else { continue };
            let w_guess = l1[i].w;
            let track = |a: f64| -> Option<f64> {
                let nodes = nodes_at(g, e, a, wmax).ok()?;
                nodes
                    .iter()
                    .filter(|nd| nd.kappa.is_some())
                    .min_by(|x, y| (x.w - w_guess).abs().total_cmp(&(y.w - w_guess).abs()))
                    .and_then(|nd| nd.kappa)
            };
            if k1 > k0 && k1 > k2 {
                let (_, v) = golden_max(&mut |a| track(a).unwrap_or(f64::NEG_INFINITY), grid[j - 1], grid[j + 1]);
                if v.is_finite() {
                    intervals.push(GainInterval { from: k1, to: Some(v.max(k1)) });
                }
            } else if k1 < k0 && k1 < k2 {
                let (_, v) = golden_max(&mut |a| track(a).map_or(f64::NEG_INFINITY, |k| -k), grid[j - 1], grid[j + 1]);
                if v.is_finite() {
                    intervals.push(GainInterval { from: (-v).min(k1), to: Some(k1) });
                }
            }
        }
    }
    // A branch near the end of the frequency search may continue beyond it.
    let mut resolved = !levels.iter().flatten().any(|nd| nd.kappa.is_some() && nd.w > 0.5 * wmax);
    // The large-amplitude end: a branch converging on a real-axis crossing g_c tends to
    // -1/(k g_c) (N -> k), to infinity when k = 0.
    if let Some(last) = levels.last() {
        let (k, _) = line_plus_bounded(e).unwrap_or((0.0, 0.0));
        let crossings = g.real_axis_crossings(wmax)?.crossings;
        for nd in last.iter().filter(|nd| nd.kappa.is_some()) {
            let near = crossings.iter().find(|c| (c.frequency - nd.w).abs() <= 1e-2 * c.frequency && c.g.re < 0.0);
            match near {
                Some(_) if k == 0.0 => intervals.push(GainInterval { from: nd.kappa.unwrap_or(0.0), to: None }),
                Some(c) => {
                    let lim = -1.0 / (k * c.g.re);
                    let kk = nd.kappa.unwrap_or(lim);
                    intervals.push(GainInterval { from: kk.min(lim), to: Some(kk.max(lim)) });
                }
                None => resolved = false,
            }
        }
    }
    // The threshold end: the amplitudes within 10 % of the first.
    let first_low = grid
        .iter()
        .zip(&levels)
        .take_while(|(a, _)| **a <= 1.1 * grid[0])
        .flat_map(|(_, l)| l.iter().filter_map(|nd| nd.kappa))
        .reduce(f64::min);
    Ok(KappaBranches { intervals, starts, first_low, resolved })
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

/// Frequencies $\omega \in (0, \omega_{\max}]$ where $n\\,G(j\omega)$ is real.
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
        let mut f = |w: f64| (n * g.freq(w)).im;
        let lo = wmax * 1e-6;
        let grid: Vec<f64> = (0..=3000).map(|k| lo * (wmax / lo).powf(k as f64 / 3000.0)).collect();
        let mut out = Vec::new();
        for w in grid.windows(2) {
            let (f0, f1) = (f(w[0]), f(w[1]));
            if f0.is_finite() && f1.is_finite() && f0.signum() != f1.signum() {
                if let Some(r) = brent_with(&mut f, (w[0], f0), (w[1], f1)) {
                    out.push(r);
                }
            }
        }
        Ok(out)
    }
}
