//! The circle and Popov criteria, each checked against the constant gains before it is reported.
//!
//! # The circle criterion by loop transformation
//! For the sector $[k_1, k_2]$ write $G_t = G/(1 + k_1G) = N/D_k$, $D_k = D + k_1N$. The loop is
//! absolutely stable when $Z = (1 + k_2G)/(1 + k_1G)$ is strictly positive real (Khalil,
//! *Nonlinear Systems*, 3rd ed., Thm. 7.1 and its proof; Lemma 6.1 for SPR), i.e. when
//! 1. $D_k$ is Hurwitz (the constant gain $k_1$ stabilises), and
//! 2. $\operatorname{Re} Z(j\omega) > 0$ for all $\omega \in [0, \infty]$, which, since
//!    $Z = 1 + (k_2 - k_1)G_t$, is $1 + (k_2 - k_1)\operatorname{Re}G_t(j\omega) > 0$.
//!
//! With $\mu = \inf_\omega \operatorname{Re}G_t(j\omega)$ the criterion proves $[k_1, k_2]$ exactly
//! when $D_k$ is Hurwitz and $k_2 < k_1 - 1/\mu$ (every $k_2$ when $\mu \ge 0$): `max_k2` is in
//! closed form. This is the familiar graphical statement in every case at once —
//! $\operatorname{Re}[(1 + k_2G)\overline{(1 + k_1G)}] = 1 + (k_1 + k_2)\operatorname{Re}G + k_1k_2|G|^2$, so
//! condition 2 says: for $0 < k_1 < k_2$ (and $k_1 < k_2 < 0$) $G(j\omega)$ stays outside the disc
//! $D(k_1, k_2)$ on the diameter $[-1/k_1, -1/k_2]$, and condition 1 is then the Nyquist count
//! ($P$ counter-clockwise encirclements of the disc, $P$ the open right-half-plane poles of
//! $G$); for $k_1 = 0$, $\operatorname{Re}G > -1/k_2$ with $G$ Hurwitz; for $k_1 < 0 < k_2$,
//! $G(j\omega)$ strictly *inside* the disc on $[-1/k_2, -1/k_1]$, which with condition 1 forces $G$
//! Hurwitz (a plot inside a bounded disc that avoids $-1/k_1$ cannot encircle it). The
//! condition is decided exactly: $\operatorname{Re}G_t = \operatorname{Re}[N\overline{D_k}]/|D_k|^2$ is a
//! rational function of $\omega$ whose infimum [`crate::inf_on_half_line`] takes from the real
//! roots of its derivative's numerator and its limits.
//!
//! # The Popov criterion
//! For $[k_1, k_2]$ after the same transformation ($f \to f - k_1x$, sector $[0, k]$,
//! $k = k_2 - k_1$): $G_t$ Hurwitz, or one simple pole at the origin with the rest Hurwitz and
//! $\lim_{s\to0}sG_t(s) > 0$ (then $q > 0$ and the sector is $(0, k]$), and some $q \ge 0$ with
//! $\operatorname{Re}[(1 + j\omega q)G_t(j\omega)] + 1/k > 0$ for all $\omega$ (Popov 1961; Khalil
//! Thm. 7.3). $m(q) = \inf_\omega \operatorname{Re}[(1 + j\omega q)G_t]$ is an infimum of affine
//! functions of $q$, hence concave; it is maximised by golden-section search in $\log(1 + q)$,
//! each $m(q)$ exact. When every slope $Y(\omega) = -\omega\operatorname{Im}G_t(j\omega)$ is $\ge 0$
//! (decided exactly), $m$ is nondecreasing and its supremum is its limit as $q \to \infty$:
//! $\min\operatorname{Re}G_t$ over the zeros of $Y$ (the real-axis crossings of $G_t$, and $0^+$ or
//! $\infty$ where $Y \to 0$) — the bound is then not attained, every smaller $k_2$ is proved by a
//! finite $q$ (found by doubling). The theorem is for strictly proper plants ($y = Cx$); for a
//! biproper $G$ only $q = 0$ (the circle criterion's test) is used.
//!
//! # Scale
//! Everything is computed on the plant in its own time unit ([`crate::scale`]); gains are
//! invariant, frequencies and $q$ are mapped back.
//!
//! # The falsifier
//! A verdict is reported only after it survives a check independent of the frequency-domain
//! computation that produced it:
//! - the infimum is compared with $\operatorname{Re}G_t(j\omega)$ (or the Popov function) evaluated
//!   directly at 2000 logarithmically spaced frequencies and at the reported minimiser — a
//!   sample below it means the polynomial computation went wrong;
//! - every gain range the criterion claims ($[k_1, k_2]$ when proved, $[k_1, \texttt{max\\_k2})$
//!   always) must lie in one interval of stabilising constant gains ([`crate::gains`]), and
//!   about seventy gains sampled across it (its ends, 31 linearly and 16 or 32 logarithmically
//!   spaced interior points; up to $10^8\max(1, |k_1|)$ for an unbounded range) must each give a
//!   closed loop certified Hurwitz ([`crate::stability`]) — the necessary condition every
//!   absolute-stability proof implies. A `max_k2` above the interval's end by no more than
//!   $10^{-9}$ relative (rounding) is reported as the end itself.
//!
//! When a check fails the verdict is withheld: `proved` is false, `max_k2` is 0, and
//! `falsified_by` holds the offending gain. When the plant's expanded polynomials lose more
//! than eight digits on the imaginary axis (e.g. $(s+1)^{110}$), the criteria are not computed
//! and the note says so.

use crate::gains::{stabilising_gains, HurwitzSector};
use crate::plant::SectorPlant;
use crate::rational::inf_on_half_line;
use crate::stability::{poly_test, Stability};
use crate::SectorError;
use lure_lti::{Complex64, Poly, Tf};

/// A sector $[k_1, k_2]$ ($k_2 = \infty$ allowed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SectorBounds {
    /// $k_1$.
    pub k1: f64,
    /// $k_2 \ge k_1$ (may be `f64::INFINITY`).
    pub k2: f64,
}

impl SectorBounds {
    /// A checked sector.
    ///
    /// # Errors
    /// NaN bounds, $k_1 = \pm\infty$, or $k_1 > k_2$.
    pub fn new(k1: f64, k2: f64) -> Result<Self, SectorError> {
        if k1.is_nan() || k2.is_nan() {
            return Err(SectorError::InvalidSector(format!("bounds must be numbers (got [{k1}, {k2}])")));
        }
        if !k1.is_finite() || k2 == f64::NEG_INFINITY {
            return Err(SectorError::InvalidSector(format!("k1 must be finite and k2 > -inf (got [{k1}, {k2}])")));
        }
        if k1 > k2 {
            return Err(SectorError::InvalidSector(format!("k1 = {k1} exceeds k2 = {k2}")));
        }
        Ok(SectorBounds { k1, k2 })
    }
}

/// The verdict of the circle criterion.
#[derive(Debug, Clone, PartialEq)]
pub struct CircleVerdict {
    /// Whether the criterion's hypothesis holds: $G/(1 + k_1G)$ Hurwitz (for $k_1 = 0$: $G$
    /// Hurwitz; for $k_1 > 0$: the Nyquist plot encircles $-1/k_1$ $P$ times).
    pub applicable: bool,
    /// Whether it proves the sector as given (and the proof survived the falsifier).
    pub proved: bool,
    /// $\sup k_2$ it proves for this $k_1$ (`f64::INFINITY`: unbounded; 0: nothing, or withheld).
    pub max_k2: f64,
    /// The closest approach: the frequency in rad/s (None: a limit at $0$ or $\infty$) and the
    /// margin $1 + (k_2 - k_1)\operatorname{Re}G_t$ there (for $k_2 = \infty$: $\operatorname{Re}G_t$).
    pub closest: Option<(Option<f64>, f64)>,
    /// Why it is not applicable or not decided, or remarks.
    pub note: String,
    /// False when the test could not be carried out in double precision (then nothing is
    /// claimed: `proved` false, `max_k2` 0).
    pub decided: bool,
    /// A constant gain in the claimed range that is not certified stabilising: the
    /// computation's claim was refuted and withheld.
    pub falsified_by: Option<f64>,
}

/// The verdict of the Popov criterion.
#[derive(Debug, Clone, PartialEq)]
pub struct PopovVerdict {
    /// Whether the hypotheses hold ($G_t = G/(1 + k_1G)$ Hurwitz, or one simple pole at the
    /// origin with the rest Hurwitz and $\lim_{s\to0}sG_t(s) > 0$).
    pub applicable: bool,
    /// Whether it proves the sector as given (and the proof survived the falsifier).
    pub proved: bool,
    /// A multiplier $q$ (seconds) that proves the given sector.
    pub q: Option<f64>,
    /// $\sup k_2$ it proves for this $k_1$ (original coordinates; `f64::INFINITY`: unbounded;
    /// 0: nothing, or withheld).
    pub max_k2: f64,
    /// The multiplier that attains `max_k2` (or the best found), seconds.
    pub q_best: f64,
    /// Remarks.
    pub note: String,
    /// False when the test could not be carried out in double precision.
    pub decided: bool,
    /// A constant gain in the claimed range that is not certified stabilising.
    pub falsified_by: Option<f64>,
}

/// Everything `lure sector` reports for one plant and sector.
#[derive(Debug, Clone, PartialEq)]
pub struct SectorReport {
    /// The circle criterion.
    pub circle: CircleVerdict,
    /// The Popov criterion.
    pub popov: PopovVerdict,
    /// The stabilising constant gains and the Hurwitz sector.
    pub hurwitz: HurwitzSector,
}

struct Parts {
    p: Poly,
    q: Poly,
    m: Poly,
}

/// $N(j\omega)\overline{D(j\omega)} = P + jQ$ and $M = |D(j\omega)|^2$.
fn parts(num: &Poly, den: &Poly) -> Parts {
    let (nr, ni) = num.split_imaginary_axis();
    let (dr, di) = den.split_imaginary_axis();
    let p = nr.mul(&dr).add(&ni.mul(&di));
    let q = ni.mul(&dr).sub(&nr.mul(&di));
    let m = dr.mul(&dr).add(&di.mul(&di));
    Parts { p, q, m }
}

/// "about N of the 16 digits", or "every digit".
fn digits(lost: f64) -> String {
    if lost >= 15.5 {
        "every one of the 16 digits".into()
    } else {
        format!("about {lost:.0} of the 16 digits")
    }
}

/// The largest number of digits the polynomial computations may lose.
const MAX_DIGITS_LOST: f64 = 8.0;

/// Frequencies (rescaled) for the direct-evaluation checks.
fn check_grid(extra: Option<f64>) -> Vec<f64> {
    let mut w: Vec<f64> = (0..=2000).map(|i| 10f64.powf(-6.0 + 12.0 * i as f64 / 2000.0)).collect();
    if let Some(a) = extra {
        for d in [-1e-3, -1e-6, 0.0, 1e-6, 1e-3] {
            w.push(a * (1.0 + d));
        }
    }
    w
}

/// Compares an infimum with direct evaluation; `Some((w, value))` when a sample lies below it
/// by more than $10^{-8}$ of the size of the terms there plus $10^{-12}$ of their largest size
/// on the grid (`f` returns the real part of a complex number and that number's magnitude, the
/// scale of its rounding error; near a zero of $G$ on the axis both are tiny, but the polynomial
/// computation's error is relative to the function's overall size).
fn refute_infimum(f: &dyn Fn(f64) -> (f64, f64), inf: f64, at: Option<f64>) -> Option<(f64, f64)> {
    let samples: Vec<(f64, f64, f64)> = check_grid(at)
        .into_iter()
        .map(|w| {
            let (v, size) = f(w);
            (w, v, size)
        })
        .filter(|(_, v, size)| v.is_finite() && size.is_finite())
        .collect();
    let overall = samples.iter().map(|s| s.2).fold(inf.abs(), f64::max);
    samples
        .into_iter()
        .find(|(_, v, size)| *v < inf - 1e-8 * (size + inf.abs()) - 1e-12 * overall - 1e-300)
        .map(|(w, v, _)| (w, v))
}

/// The Hurwitz test of $G_t$'s denominator with an exact pole at the origin removed.
fn rest_stability(p: &SectorPlant, dk: &Poly, k1: f64) -> Stability {
    if k1 == 0.0 {
        if let Some(f) = p.factored() {
            let mut rest = f.poles().to_vec();
            if let Some(i) = rest.iter().position(|z| *z == Complex64::new(0.0, 0.0)) {
                rest.remove(i);
            }
            return if rest.iter().all(|z| z.re < 0.0) { Stability::Hurwitz } else { Stability::NotHurwitz };
        }
    }
    let c = dk.coeffs()[1..].to_vec();
    let n = p.scaled().num();
    let d = p.scaled().den();
    let a: Vec<f64> = (1..dk.coeffs().len())
        .map(|j| d.coeffs().get(j).map_or(0.0, |v| v.abs()) + (k1 * n.coeffs().get(j).copied().unwrap_or(0.0)).abs())
        .collect();
    poly_test(&c, &a)
}

fn withheld_note(k: f64, why: &str) -> String {
    format!("criterion claims proof but sampled gain κ={k:.9e} {why}: verdict withheld")
}

/// Samples the gain range from `lo` to `hi` (ends excluded when open; `hi` may be infinite)
/// and returns the first gain that is not certified stabilising, with the reason.
fn refute_range(
    p: &SectorPlant,
    h: &HurwitzSector,
    lo: f64,
    hi: f64,
    lo_open: bool,
    hi_open: bool,
) -> Option<(f64, String)> {
    // One interval of stabilising gains must hold the whole range.
    let inside = h.stabilising.iter().find(|i| {
        let low = if lo_open { lo >= i.k1 } else { lo > i.k1 };
        let high = if hi.is_infinite() {
            i.k2 == f64::INFINITY
        } else if hi_open {
            hi <= i.k2
        } else {
            hi < i.k2
        };
        low && high
    });
    if inside.is_none() {
        let holder = h.stabilising.iter().find(|i| (if lo_open { lo >= i.k1 } else { lo > i.k1 }) && lo < i.k2);
        let (bad, why) = match (holder, h.resolved) {
            (Some(i), _) => (i.k2, "is a boundary of the stabilising gains (a closed-loop root on the imaginary axis)"),
            (None, true) => (lo, "is not stabilising"),
            (None, false) => (lo, "is not in a resolved interval of stabilising gains"),
        };
        return Some((bad, why.to_string()));
    }
    let top = if hi.is_finite() { hi } else { lo.abs().max(1.0) * 1e8 };
    let a = if lo_open { lo + 1e-9 * (top - lo) } else { lo };
    let b = if hi_open && hi.is_finite() { hi - 1e-9 * (hi - lo) } else { top };
    let mut ks = vec![a, b];
    ks.extend((1..32).map(|i| a + (b - a) * i as f64 / 32.0));
    let mut logs = |x: f64, y: f64| {
        // 16 points geometrically spaced from x to y (same sign, |x| < |y|).
        let r = y / x;
        ks.extend((0..16).map(|i| x * r.powf(i as f64 / 15.0)));
    };
    if a < 0.0 && b > 0.0 {
        logs(-1e-6 * a.abs(), a);
        logs(1e-6 * b, b);
    } else if a > 0.0 {
        logs(a, b);
    } else if a == 0.0 && b > 0.0 {
        logs(1e-6 * b, b);
    } else if b < 0.0 {
        logs(b, a);
    } else if b == 0.0 && a < 0.0 {
        logs(1e-6 * a, a);
    }
    for k in ks {
        if !k.is_finite() {
            continue;
        }
        match p.closed_loop(k) {
            Stability::Hurwitz => {}
            Stability::NotHurwitz => return Some((k, "is not stabilising".into())),
            Stability::Undecided => {
                return Some((k, "cannot be certified stabilising in double precision".into()));
            }
        }
    }
    None
}

/// Checks a claimed `max_k2` against the stabilising interval holding `k1`; clamps a value
/// that exceeds its end by rounding only.
fn check_max(p: &SectorPlant, h: &HurwitzSector, k1: f64, k1_open: bool, max_k2: f64) -> Result<f64, (f64, String)> {
    let Some(iv) = h.stabilising.iter().find(|i| (if k1_open { k1 >= i.k1 } else { k1 > i.k1 }) && k1 < i.k2) else {
        return Err((k1, "is not in a resolved interval of stabilising gains".into()));
    };
    let mut m = max_k2;
    if m > iv.k2 {
        if iv.k2.is_finite() && m.is_finite() && m - iv.k2 <= 1e-9 * (iv.k2 - k1).abs().max(iv.k2.abs()) {
            m = iv.k2;
        } else {
            return Err((
                iv.k2,
                "is a boundary of the stabilising gains (a closed-loop root on the imaginary axis)".into(),
            ));
        }
    }
    match refute_range(p, h, k1, m, k1_open, true) {
        Some(bad) => Err(bad),
        None => Ok(m),
    }
}

fn circle_raw(p: &SectorPlant, s: SectorBounds) -> Result<CircleVerdict, SectorError> {
    let base = CircleVerdict {
        applicable: false,
        proved: false,
        max_k2: 0.0,
        closest: None,
        note: String::new(),
        decided: true,
        falsified_by: None,
    };
    if !p.is_rational() {
        return Ok(CircleVerdict {
            note: "not applicable to a plant with dead time (decided exactly only for rational G)".into(),
            ..base
        });
    }
    let (k1, k2) = (s.k1, s.k2);
    match p.closed_loop(k1) {
        Stability::Hurwitz => {}
        Stability::NotHurwitz => {
            let note = if k1 == 0.0 {
                "G is not Hurwitz, which the circle criterion needs for k1 = 0".to_string()
            } else {
                format!("1 + k1 G is not Hurwitz: the constant gain k1 = {k1} does not stabilise (the Nyquist plot does not encircle -1/k1 P times), and every sector containing it fails")
            };
            return Ok(CircleVerdict { note, ..base });
        }
        Stability::Undecided => {
            return Ok(CircleVerdict {
                decided: false,
                note: "whether 1 + k1 G is Hurwitz is not decidable in double precision (a root within rounding of the imaginary axis)".into(),
                ..base
            });
        }
    }
    let applicable = CircleVerdict { applicable: true, ..base };
    let (lost, at) = p.digits_lost(k1);
    if lost > MAX_DIGITS_LOST {
        return Ok(CircleVerdict {
            decided: false,
            note: format!(
                "beyond double precision: the plant's expanded polynomials lose {} near w = {:.3e} rad/s; the circle test is not computed",
                digits(lost),
                at * p.frequency_scale()
            ),
            ..applicable
        });
    }
    let g = p.scaled();
    let dk = g.den().add(&g.num().scale(k1));
    let pt = parts(g.num(), &dk);
    let inf = inf_on_half_line(&pt.p, &pt.m)?;
    let mu = inf.value;
    let gt = |w: f64| {
        let v = p.eval(w);
        let z = v / (v * k1 + 1.0);
        (z.re, z.norm())
    };
    if let Some((w, v)) = refute_infimum(&gt, mu, inf.at) {
        return Ok(CircleVerdict {
            decided: false,
            note: format!(
                "the exact infimum of Re G/(1 + k1 G) ({mu:.6e}) is contradicted by its value {v:.6e} at w = {:.6e} rad/s: the polynomial computation lost precision; not decided",
                w * p.frequency_scale()
            ),
            ..applicable
        });
    }
    let max_k2 = if mu >= 0.0 { f64::INFINITY } else { k1 - 1.0 / mu };
    let (proved, margin) = if k1 == k2 {
        (true, 1.0)
    } else if k2.is_infinite() {
        (mu >= 0.0, mu)
    } else {
        let m = 1.0 + (k2 - k1) * mu;
        (m > 1e-12, m)
    };
    let note = if k1 == k2 {
        "k1 = k2: the disc is the point -1/k and the criterion is the Nyquist criterion".to_string()
    } else {
        String::new()
    };
    Ok(CircleVerdict {
        proved,
        max_k2,
        closest: Some((inf.at.map(|w| w * p.frequency_scale()), margin)),
        note,
        ..applicable
    })
}

/// The circle verdict after the falsifier.
fn circle_checked(p: &SectorPlant, s: SectorBounds, h: &HurwitzSector) -> Result<CircleVerdict, SectorError> {
    Ok(falsify_circle(p, s, h, circle_raw(p, s)?))
}

/// The falsifier applied to a circle verdict (see the module notes).
fn falsify_circle(p: &SectorPlant, s: SectorBounds, h: &HurwitzSector, mut c: CircleVerdict) -> CircleVerdict {
    if !(c.applicable && c.decided) {
        return c;
    }
    let claim = if c.proved { refute_range(p, h, s.k1, s.k2, false, false) } else { None };
    let claim = claim.or_else(|| match check_max(p, h, s.k1, false, c.max_k2) {
        Ok(m) => {
            c.max_k2 = m;
            None
        }
        Err(bad) => Some(bad),
    });
    if let Some((k, why)) = claim {
        c.note = withheld_note(k, &why);
        c.proved = false;
        c.max_k2 = 0.0;
        c.falsified_by = Some(k);
    }
    c
}

/// $m(q) = \inf_{\omega>0}\operatorname{Re}[(1 + j\omega q)G_t(j\omega)] = \inf (P - q\omega Q)/M$.
fn popov_inf(pt: &Parts, q: f64) -> Result<(f64, Option<f64>), SectorError> {
    let w = Poly::from_ascending(vec![0.0, 1.0]);
    let num = pt.p.sub(&w.mul(&pt.q).scale(q));
    let r = inf_on_half_line(&num, &pt.m)?;
    Ok((r.value, r.at))
}

/// $\lim_{q\to\infty} m(q)$ for $Y = -\omega\operatorname{Im}G_t \ge 0$: the least
/// $\operatorname{Re}G_t$ over the zeros of $Y$ — the real-axis crossings of $G_t$ ($Q = 0$,
/// $Q(\omega) = \omega\\,Q_2(\omega^2)$, exactly from the roots of $Q_2$) and $0^+$ or $\infty$ where
/// $Y$ tends to 0.
fn popov_limit(pt: &Parts, y: &Poly) -> Result<f64, SectorError> {
    let (r0, r_inf) = crate::rational::limits(&pt.p, &pt.m);
    let (y0, y_inf) = crate::rational::limits(y, &pt.m);
    let mut m = f64::INFINITY;
    if y0 == 0.0 {
        m = m.min(r0);
    }
    if y_inf == 0.0 {
        m = m.min(r_inf);
    }
    let q2 = Poly::from_ascending(pt.q.coeffs().iter().skip(1).step_by(2).copied().collect());
    if q2.degree().unwrap_or(0) > 0 {
        for x in q2.roots()? {
            if x.re > 0.0 && x.im.abs() <= 1e-6 * x.norm() {
                let w = x.re.sqrt();
                let v = pt.p.eval(w) / pt.m.eval(w);
                if v.is_finite() {
                    m = m.min(v);
                }
            }
        }
    }
    Ok(m)
}

fn popov_raw(p: &SectorPlant, s: SectorBounds) -> Result<PopovVerdict, SectorError> {
    let base = PopovVerdict {
        applicable: false,
        proved: false,
        q: None,
        max_k2: 0.0,
        q_best: 0.0,
        note: String::new(),
        decided: true,
        falsified_by: None,
    };
    let na = |note: &str| PopovVerdict { note: note.into(), ..base.clone() };
    if !p.is_rational() {
        return Ok(na("not applicable to a plant with dead time (decided exactly only for rational G)"));
    }
    let (k1, k2) = (s.k1, s.k2);
    let g = p.scaled();
    let dk = g.den().add(&g.num().scale(k1));
    let at_origin = dk.coeffs().iter().take_while(|c| **c == 0.0).count();
    let mut note = String::new();
    let need_q_positive = match at_origin {
        0 => match p.closed_loop(k1) {
            Stability::Hurwitz => false,
            Stability::NotHurwitz => {
                return Ok(na(if k1 != 0.0 {
                    "G/(1 + k1 G) is not Hurwitz"
                } else {
                    "G is not Hurwitz (and not a simple integrator with a Hurwitz rest)"
                }))
            }
            Stability::Undecided => {
                return Ok(PopovVerdict {
                    decided: false,
                    note: "whether G/(1 + k1 G) is Hurwitz is not decidable in double precision".into(),
                    ..base
                })
            }
        },
        1 => {
            match rest_stability(p, &dk, k1) {
                Stability::Hurwitz => {}
                Stability::NotHurwitz => {
                    return Ok(na("G/(1 + k1 G) has a pole at the origin and its other poles are not all in the open left half-plane"))
                }
                Stability::Undecided => {
                    return Ok(PopovVerdict {
                        decided: false,
                        note: "whether the poles of G/(1 + k1 G) other than the origin are in the open left half-plane is not decidable in double precision".into(),
                        ..base
                    })
                }
            }
            // lim s->0 s Gt(s) = N(0) / (Dk/s)(0) > 0.
            let lim = g.num().eval(0.0) / dk.coeffs().get(1).copied().unwrap_or(f64::NAN);
            if !(lim > 0.0) {
                return Ok(na("G has a pole at the origin but lim sG(s) <= 0"));
            }
            note = if k1 == 0.0 {
                "G has a simple pole at the origin: q > 0 and sector (0, k] (global stability also needs the integral of f to diverge)".into()
            } else {
                format!("G/(1 + k1 G) has a simple pole at the origin: q > 0 and sector ({k1}, k2] (global stability also needs the integral of f - k1 x to diverge)")
            };
            true
        }
        _ => return Ok(na("G/(1 + k1 G) has more than one pole at the origin")),
    };
    let applicable = PopovVerdict { applicable: true, note: note.clone(), ..base.clone() };
    let (lost, at) = p.digits_lost(k1);
    if lost > MAX_DIGITS_LOST {
        return Ok(PopovVerdict {
            decided: false,
            note: format!(
                "beyond double precision: the plant's expanded polynomials lose {} near w = {:.3e} rad/s; the Popov test is not computed",
                digits(lost),
                at * p.frequency_scale()
            ),
            ..applicable
        });
    }
    let pt = parts(g.num(), &dk);
    // Popov's theorem is for a strictly proper G (y = Cx, Khalil Thm. 7.3): with a direct
    // feedthrough only q = 0, the circle criterion's test, is used.
    let biproper = g.num().degree() == g.den().degree();
    if biproper && need_q_positive {
        return Ok(na(
            "G is biproper and has a pole at the origin: Popov's theorem (strictly proper G) does not apply",
        ));
    }
    // Maximise m(q) over q >= 0 (q > 0 with an integrator), q in the plant's time unit.
    let mut grid: Vec<f64> = if need_q_positive { vec![] } else { vec![0.0] };
    if !biproper {
        grid.extend((-12..=12).map(|j| 10f64.powf(j as f64 * 0.5)));
    } else {
        note = "G is biproper (direct feedthrough): Popov's theorem is for strictly proper G, so only q = 0 is used"
            .into();
    }
    let applicable = PopovVerdict { note: note.clone(), ..applicable };
    let mut vals = Vec::new();
    for &q in &grid {
        vals.push(popov_inf(&pt, q)?.0);
    }
    let (mut ib, mut mb) = (0, f64::NEG_INFINITY);
    for (i, v) in vals.iter().enumerate() {
        if *v > mb {
            mb = *v;
            ib = i;
        }
    }
    // Still rising at the top of the grid: extend it (bounded, to q = 1e15).
    while !biproper && ib + 1 == grid.len() && grid[ib] < 1e15 {
        let q = grid[ib] * 10f64.sqrt();
        let v = popov_inf(&pt, q)?.0;
        grid.push(q);
        if v > mb {
            mb = v;
            ib += 1;
        } else {
            break;
        }
    }
    let mut q_best = grid[ib];
    if mb < 0.0 && !biproper && ib + 1 < grid.len() {
        let lo = if ib > 0 { grid[ib - 1] } else { grid[0] };
        let hi = grid[ib + 1];
        let (mut a, mut b) = ((1.0 + lo).ln(), (1.0 + hi).ln());
        let r = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..200 {
            if b - a <= 1e-15 * (1.0 + b.abs()) {
                break;
            }
            let c = b - r * (b - a);
            let d = a + r * (b - a);
            let (fc, fd) = (popov_inf(&pt, c.exp_m1())?.0, popov_inf(&pt, d.exp_m1())?.0);
            if fc > mb {
                mb = fc;
                q_best = c.exp_m1();
            }
            if fd > mb {
                mb = fd;
                q_best = d.exp_m1();
            }
            if fc > fd {
                b = d;
            } else {
                a = c;
            }
        }
    }
    // When Y = -w Im G_t >= 0 everywhere, every affine piece of m(q) rises with q: m is
    // nondecreasing and its supremum is the limit as q -> infinity, exactly
    // min Re G_t over the points where Y vanishes (the real-axis crossings of G_t, and 0 or
    // infinity where Y tends to 0): away from them qY dominates.
    let mut limit = None;
    if !biproper {
        let w = Poly::from_ascending(vec![0.0, 1.0]);
        let y = w.mul(&pt.q).scale(-1.0);
        // (Y identically 0: m(q) = m(0) for every q, nothing to add.)
        if !y.is_zero() && inf_on_half_line(&y, &pt.m)?.value >= 0.0 {
            let m_inf = popov_limit(&pt, &y)?;
            if m_inf > mb {
                limit = Some(m_inf);
            }
        }
    }
    let (m_check, at_check) = popov_inf(&pt, q_best)?;
    let popov_fn = |w: f64| {
        let v = p.eval(w);
        let gt = v / (v * k1 + 1.0);
        let z = Complex64::new(1.0, w * q_best) * gt;
        (z.re, gt.norm() * (1.0 + w * q_best))
    };
    if let Some((w, v)) = refute_infimum(&popov_fn, m_check.min(mb), at_check) {
        return Ok(PopovVerdict {
            decided: false,
            note: format!(
                "the exact infimum of the Popov function ({mb:.6e}) is contradicted by its value {v:.6e} at w = {:.6e} rad/s: the polynomial computation lost precision; not decided",
                w * p.frequency_scale()
            ),
            ..applicable
        });
    }
    let scale = p.frequency_scale();
    let sup_m = limit.unwrap_or(mb);
    let max_k = if sup_m >= 0.0 { f64::INFINITY } else { -1.0 / sup_m };
    let max_k2 = if max_k.is_infinite() { f64::INFINITY } else { k1 + max_k };
    let k = k2 - k1;
    let (proved, q) = if k2.is_infinite() {
        (max_k.is_infinite(), (mb >= 0.0).then_some(q_best / scale))
    } else if k <= 0.0 {
        (false, None)
    } else if 1.0 / k + mb > 1e-12 / k {
        (true, Some(q_best / scale))
    } else if limit.is_some_and(|l| 1.0 / k + l > 1e-12 / k) {
        // The limit clears 1/k: a finite q does too (m rises to it); find one by doubling.
        let mut q = q_best.max(1.0);
        let mut found = None;
        for _ in 0..400 {
            q *= 2.0;
            if !q.is_finite() {
                break;
            }
            if 1.0 / k + popov_inf(&pt, q)?.0 > 1e-12 / k {
                found = Some(q);
                break;
            }
        }
        (found.is_some(), found.map(|q| q / scale))
    } else {
        (false, None)
    };
    let mut note = applicable.note.clone();
    if limit.is_some() {
        if !note.is_empty() {
            note.push_str("; ");
        }
        note.push_str("the supremum is approached as q -> inf (Y = w Im G(jw) <= 0 everywhere) and not attained");
    }
    let applicable = PopovVerdict { note, ..applicable };
    Ok(PopovVerdict { proved, q, max_k2, q_best: q_best / scale, ..applicable })
}

/// The Popov verdict after the falsifier.
fn popov_checked(p: &SectorPlant, s: SectorBounds, h: &HurwitzSector) -> Result<PopovVerdict, SectorError> {
    Ok(falsify_popov(p, s, h, popov_raw(p, s)?))
}

/// The falsifier applied to a Popov verdict (see the module notes).
fn falsify_popov(p: &SectorPlant, s: SectorBounds, h: &HurwitzSector, mut v: PopovVerdict) -> PopovVerdict {
    if !(v.applicable && v.decided) {
        return v;
    }
    // With a pole of G/(1 + k1 G) at the origin the sector is (k1, k2]: k1 itself is excluded.
    let g = p.scaled();
    let open = g.den().add(&g.num().scale(s.k1)).coeffs().first().is_none_or(|c| *c == 0.0);
    let claim = if v.proved { refute_range(p, h, s.k1, s.k2, open, false) } else { None };
    let claim = claim.or_else(|| match check_max(p, h, s.k1, open, v.max_k2) {
        Ok(m) => {
            v.max_k2 = m;
            None
        }
        Err(bad) => Some(bad),
    });
    if let Some((k, why)) = claim {
        v.note = withheld_note(k, &why);
        v.proved = false;
        v.max_k2 = 0.0;
        v.q = None;
        v.falsified_by = Some(k);
    }
    v
}

/// The circle criterion, the Popov criterion and the stabilising gains of a prepared plant,
/// every verdict checked by the falsifier (see the module notes).
///
/// # Errors
/// Root-finding failures; the crossing isolation's work budget.
pub fn analyse(p: &SectorPlant, s: SectorBounds) -> Result<SectorReport, SectorError> {
    let hurwitz = stabilising_gains(p)?;
    let circle = circle_checked(p, s, &hurwitz)?;
    let popov = popov_checked(p, s, &hurwitz)?;
    Ok(SectorReport { circle, popov, hurwitz })
}

/// The circle criterion for the sector $[k_1, k_2]$ (checked by the falsifier).
///
/// # Errors
/// Root-finding failures.
pub fn circle(g: &Tf, s: SectorBounds) -> Result<CircleVerdict, SectorError> {
    let p = SectorPlant::from_tf(g)?;
    let h = stabilising_gains(&p)?;
    circle_checked(&p, s, &h)
}

/// The Popov criterion for the sector $[k_1, k_2]$ (after the loop transformation
/// $G \to G/(1 + k_1G)$, $f \to f - k_1x$ when $k_1 \ne 0$; checked by the falsifier).
///
/// # Errors
/// Root-finding failures.
pub fn popov(g: &Tf, s: SectorBounds) -> Result<PopovVerdict, SectorError> {
    let p = SectorPlant::from_tf(g)?;
    let h = stabilising_gains(&p)?;
    popov_checked(&p, s, &h)
}

/// The Hurwitz (Aizerman) sector's upper end:
/// $\sup\\{k > 0 : D + \kappa N \text{ Hurwitz for all } \kappa \in (0, k)\\}$; `f64::INFINITY` when
/// unbounded, 0 when even small gains are unstable. See [`hurwitz_interval`] for both ends.
///
/// # Errors
/// Root-finding failures.
pub fn hurwitz_sector(g: &Tf) -> Result<f64, SectorError> {
    Ok(hurwitz_interval(g)?.k)
}

/// The stabilising constant gains of $G$ and its Hurwitz sector (see [`crate::gains`]).
///
/// # Errors
/// Root-finding failures.
pub fn hurwitz_interval(g: &Tf) -> Result<HurwitzSector, SectorError> {
    stabilising_gains(&SectorPlant::from_tf(g)?)
}

/// A point of the Popov plot: $(\operatorname{Re}G(j\omega), \omega\operatorname{Im}G(j\omega))$.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PopovPoint {
    /// $\omega$, rad/s.
    pub frequency: f64,
    /// $X = \operatorname{Re}G(j\omega)$.
    pub x: f64,
    /// $Y = \omega\operatorname{Im}G(j\omega)$.
    pub y: f64,
}

/// The Popov line as (a point on it, its slope $dY/dX = 1/q$).
pub type PopovLine = ((f64, f64), f64);

/// The Popov plot of $G$ sampled on its Nyquist frequencies, and the Popov line
/// $X - qY = -1/k$ through $(-1/k, 0)$ with slope $1/q$ as `(point, slope)`: the criterion holds
/// when the plot lies strictly to the right of the line.
///
/// # Errors
/// Root-finding failures of the frequency range.
pub fn popov_plot(g: &Tf, q: f64, k: f64) -> Result<(Vec<PopovPoint>, PopovLine), SectorError> {
    let opts = lure_lti::NyquistOptions::for_plant(g)?;
    let pts = g
        .nyquist(&opts)?
        .into_iter()
        .map(|p| PopovPoint { frequency: p.frequency, x: p.g.re, y: p.frequency * p.g.im })
        .collect();
    let slope = if q > 0.0 { 1.0 / q } else { f64::INFINITY };
    Ok((pts, ((-1.0 / k, 0.0), slope)))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use approx::abs_diff_eq;

    fn p3() -> SectorPlant {
        // 24/((s+1)(s+2)(s+3)): stabilising constant gains (-0.25, 2.5) (Routh).
        let poles: Vec<Complex64> = [-1.0, -2.0, -3.0].iter().map(|r| Complex64::new(*r, 0.0)).collect();
        SectorPlant::from_zpk(&[], &poles, 24.0).unwrap()
    }

    /// The claims the circle criterion made before the disc condition was corrected
    /// ("[-0.2, 100] proved, every k2") are refuted and withheld.
    #[test]
    fn a_false_circle_claim_is_withheld() {
        let p = p3();
        let s = SectorBounds::new(-0.2, 100.0).unwrap();
        let h = stabilising_gains(&p).unwrap();
        let wrong = CircleVerdict {
            applicable: true,
            proved: true,
            max_k2: f64::INFINITY,
            closest: None,
            note: String::new(),
            decided: true,
            falsified_by: None,
        };
        let c = falsify_circle(&p, s, &h, wrong.clone());
        assert!(!c.proved && c.max_k2 == 0.0, "{c:?}");
        // The boundary gain 2.5 (roots +-j sqrt 11) lies in the claimed sector.
        assert!(abs_diff_eq!(c.falsified_by.unwrap(), 2.5, epsilon = 1e-9), "{c:?}");
        assert!(c.note.contains("verdict withheld"));
        // A max_k2 beyond the Hurwitz end alone is refuted too.
        let c = falsify_circle(
            &p,
            SectorBounds::new(-0.2, 0.5).unwrap(),
            &h,
            CircleVerdict { proved: false, max_k2: 3.0, ..wrong.clone() },
        );
        assert_eq!(c.falsified_by, Some(2.5));
        // [-1, 1]: -1 is below the Hurwitz end -0.25.
        let c = falsify_circle(&p, SectorBounds::new(-1.0, 1.0).unwrap(), &h, CircleVerdict { max_k2: 1.5, ..wrong });
        assert!(!c.proved && c.falsified_by.is_some(), "{c:?}");
    }

    #[test]
    fn a_false_popov_claim_is_withheld() {
        let p = p3();
        let h = stabilising_gains(&p).unwrap();
        let wrong = PopovVerdict {
            applicable: true,
            proved: true,
            q: Some(1.0),
            max_k2: 2.6,
            q_best: 1.0,
            note: String::new(),
            decided: true,
            falsified_by: None,
        };
        let v = falsify_popov(&p, SectorBounds::new(0.0, 2.55).unwrap(), &h, wrong.clone());
        assert!(!v.proved && v.q.is_none() && v.falsified_by.is_some(), "{v:?}");
        // A correct claim survives: max_k2 = 2.5 is the Hurwitz end.
        let ok = falsify_popov(&p, SectorBounds::new(0.0, 2.4).unwrap(), &h, PopovVerdict { max_k2: 2.5, ..wrong });
        assert!(ok.proved && ok.falsified_by.is_none(), "{ok:?}");
    }
}
