//! The circle and Popov criteria and the Hurwitz sector.

use crate::rational::inf_on_half_line;
use crate::SectorError;
use lure_lti::{Poly, Tf};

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
    /// Whether the criterion's hypotheses hold (e.g. $G$ Hurwitz for $k_1 \le 0$).
    pub applicable: bool,
    /// Whether it proves the sector as given.
    pub proved: bool,
    /// $\sup k_2$ it proves for this $k_1$ (`f64::INFINITY`: unbounded; 0: nothing).
    pub max_k2: f64,
    /// The closest approach: the frequency (None: a limit at $0$ or $\infty$) and the margin of
    /// the inequality there (positive when it holds).
    pub closest: Option<(Option<f64>, f64)>,
    /// Why it is not applicable, or remarks.
    pub note: String,
}

/// The verdict of the Popov criterion.
#[derive(Debug, Clone, PartialEq)]
pub struct PopovVerdict {
    /// Whether the hypotheses hold ($G$ Hurwitz, or one simple pole at the origin with
    /// $\lim_{s\to0}sG(s) > 0$, after the loop transformation for $k_1 \ne 0$).
    pub applicable: bool,
    /// Whether it proves the sector as given.
    pub proved: bool,
    /// A multiplier $q$ that proves the given sector.
    pub q: Option<f64>,
    /// $\sup k_2$ it proves for this $k_1$ (original coordinates; `f64::INFINITY`: unbounded).
    pub max_k2: f64,
    /// The multiplier that attains `max_k2` (or the best found).
    pub q_best: f64,
    /// Remarks.
    pub note: String,
}

struct Parts {
    p: Poly,
    q: Poly,
    m: Poly,
    nr: Poly,
    ni: Poly,
    dr: Poly,
    di: Poly,
}

fn parts(num: &Poly, den: &Poly) -> Parts {
    let (nr, ni) = num.split_imaginary_axis();
    let (dr, di) = den.split_imaginary_axis();
    let p = nr.mul(&dr).add(&ni.mul(&di));
    let q = ni.mul(&dr).sub(&nr.mul(&di));
    let m = dr.mul(&dr).add(&di.mul(&di));
    Parts { p, q, m, nr, ni, dr, di }
}

fn hurwitz(p: &Poly) -> Result<bool, SectorError> {
    let tol = lure_lti::tf::AXIS_TOLERANCE;
    Ok(p.roots()?.iter().all(|z| z.re < -tol * (1.0 + z.norm())))
}

/// $\inf_\omega$ of $|G - c|^2 - r^2$ scaled by $|D|^2$, i.e. of $(|N - cD|^2 - r^2M)/M$.
fn disc_margin(pt: &Parts, c: f64, r: f64) -> Result<(f64, Option<f64>), SectorError> {
    let a = pt.nr.sub(&pt.dr.scale(c));
    let b = pt.ni.sub(&pt.di.scale(c));
    let num = a.mul(&a).add(&b.mul(&b)).sub(&pt.m.scale(r * r));
    let inf = inf_on_half_line(&num, &pt.m)?;
    Ok((inf.value, inf.at))
}

/// (applicable, proved, (margin, frequency of the closest approach)).
type CircleTest = (bool, bool, (f64, Option<f64>));

/// Whether the circle criterion proves $[k_1, k_2]$ (both finite), with the margin.
fn circle_test(g: &Tf, pt: &Parts, k1: f64, k2: f64) -> Result<CircleTest, SectorError> {
    // The plant's own test: its given poles when it is in factored form.
    let hurwitz_g = g.is_hurwitz()?;
    if k1 > 0.0 {
        // Outside the disc on [-1/k1, -1/k2] and P encirclements: the closed loop with gain k1 is
        // Hurwitz exactly when the encirclement count is right (the plot avoids the disc).
        let c = -0.5 * (1.0 / k1 + 1.0 / k2);
        let r = 0.5 * (1.0 / k1 - 1.0 / k2);
        let (m, at) = disc_margin(pt, c, r)?;
        let enc = hurwitz(&g.characteristic(k1))?;
        Ok((true, m > 0.0 && enc, (m, at)))
    } else if k1 == 0.0 {
        if !hurwitz_g {
            return Ok((false, false, (f64::NAN, None)));
        }
        // Re G > -1/k2  <=>  (P + M/k2)/M > 0.
        let inf = inf_on_half_line(&pt.p.add(&pt.m.scale(1.0 / k2)), &pt.m)?;
        Ok((true, inf.value > 0.0, (inf.value, inf.at)))
    } else if k2 > 0.0 {
        if !hurwitz_g {
            return Ok((false, false, (f64::NAN, None)));
        }
        // Inside the disc on [-1/k2, -1/k1].
        let c = -0.5 * (1.0 / k1 + 1.0 / k2);
        let r = 0.5 * (1.0 / k2 - 1.0 / k1);
        let (m, at) = disc_margin(pt, c, r)?;
        Ok((true, -m > 0.0 && m.is_finite(), (-m, at)))
    } else {
        // k1 < k2 <= 0: -G with [-k2, -k1].
        let neg = Tf::from_polys(g.num().scale(-1.0), g.den().clone())?;
        let pn = parts(neg.num(), neg.den());
        if k2 == 0.0 {
            return circle_test(&neg, &pn, 0.0, -k1);
        }
        circle_test(&neg, &pn, -k2, -k1)
    }
}

/// The largest $k_2$ a monotone test proves for fixed $k_1$, by bisection on $s = \arctan k_2$
/// (80 halvings); `f64::INFINITY` when it proves $k_2 = 10^{15}$ (beyond that, unbounded), 0 when
/// it proves nothing above $k_1$.
fn sup_k2(k1: f64, test: &dyn Fn(f64) -> Result<bool, SectorError>) -> Result<f64, SectorError> {
    let big = 1e15_f64.max(1e6 * k1.abs());
    if test(big)? {
        return Ok(f64::INFINITY);
    }
    let (mut lo, mut hi) = (k1.atan(), big.atan());
    let lo_k = k1 + 1e-12 * (1.0 + k1.abs());
    if !test(lo_k)? {
        return Ok(0.0);
    }
    lo = lo.max(lo_k.atan());
    for _ in 0..80 {
        if hi - lo <= 4.0 * f64::EPSILON * hi.abs().max(lo.abs()) {
            break;
        }
        let mid = 0.5 * (lo + hi);
        if test(mid.tan())? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(lo.tan())
}

/// The circle criterion for the sector $[k_1, k_2]$.
///
/// # Errors
/// An invalid sector; root-finding failures.
pub fn circle(g: &Tf, s: SectorBounds) -> Result<CircleVerdict, SectorError> {
    if !g.is_rational() {
        return Ok(CircleVerdict {
            applicable: false,
            proved: false,
            max_k2: 0.0,
            closest: None,
            note: "not applicable to a plant with dead time (decided exactly only for rational G)".into(),
        });
    }
    let pt = parts(g.num(), g.den());
    let (k1, k2) = (s.k1, s.k2);
    if k1 == k2 {
        // The disc collapses to the point -1/k: the Nyquist criterion for 1 + kG.
        let ok = hurwitz(&g.characteristic(k1))?;
        let max = sup_k2(k1, &|k: f64| Ok(circle_test(g, &pt, k1, k)?.1))?;
        return Ok(CircleVerdict {
            applicable: true,
            proved: ok,
            max_k2: max,
            closest: None,
            note: "k1 = k2: the disc is the point -1/k and the criterion is the Nyquist criterion".into(),
        });
    }
    let test = |k: f64| -> Result<bool, SectorError> { Ok(circle_test(g, &pt, k1, k)?.1) };
    let probe = if k2.is_finite() { k2 } else { 1e15_f64.max(1e6 * k1.abs()) };
    let (applicable, proved_finite, closest) = circle_test(g, &pt, k1, probe)?;
    if !applicable {
        return Ok(CircleVerdict {
            applicable: false,
            proved: false,
            max_k2: 0.0,
            closest: None,
            note: "G is not Hurwitz, which the circle criterion needs for k1 <= 0".into(),
        });
    }
    let max_k2 = sup_k2(k1, &test)?;
    let proved = if k2.is_finite() { proved_finite } else { max_k2 == f64::INFINITY };
    Ok(CircleVerdict { applicable: true, proved, max_k2, closest: Some((closest.1, closest.0)), note: String::new() })
}

/// $m(q) = \inf_{\omega>0}\operatorname{Re}[(1 + j\omega q)G(j\omega)] = \inf (P - q\omega Q)/M$.
fn popov_inf(pt: &Parts, q: f64) -> Result<f64, SectorError> {
    let w = Poly::from_ascending(vec![0.0, 1.0]);
    let num = pt.p.sub(&w.mul(&pt.q).scale(q));
    Ok(inf_on_half_line(&num, &pt.m)?.value)
}

/// The Popov criterion for the sector $[k_1, k_2]$ (after the loop transformation
/// $G \to G/(1 + k_1G)$, $f \to f - k_1x$ when $k_1 \ne 0$).
///
/// The best multiplier maximises the concave function $m(q)$ (an infimum of affine functions of
/// $q$) by golden-section search in $\log(1 + q)$ after bracketing on $q = 0, 10^{-3}, \dots, 10^6$;
/// each $m(q)$ is exact.
///
/// # Errors
/// An invalid sector; root-finding failures.
pub fn popov(g: &Tf, s: SectorBounds) -> Result<PopovVerdict, SectorError> {
    let na = |note: &str| PopovVerdict {
        applicable: false,
        proved: false,
        q: None,
        max_k2: 0.0,
        q_best: 0.0,
        note: note.into(),
    };
    if !g.is_rational() {
        return Ok(na("not applicable to a plant with dead time (decided exactly only for rational G)"));
    }
    let (k1, k2) = (s.k1, s.k2);
    let den = if k1 != 0.0 { g.characteristic(k1) } else { g.den().clone() };
    // k1 = 0: the plant itself (its given poles when it is in factored form).
    let gt = if k1 != 0.0 { Tf::from_polys(g.num().clone(), den)? } else { g.clone() };
    let poles = gt.poles()?;
    let tol = lure_lti::tf::AXIS_TOLERANCE;
    let at_origin = poles.iter().filter(|p| p.norm() <= 1e-9).count();
    let others_stable = poles.iter().filter(|p| p.norm() > 1e-9).all(|p| p.re < -tol * (1.0 + p.norm()));
    let mut note = String::new();
    let need_q_positive = match (at_origin, others_stable) {
        (0, true) => false,
        (1, true) => {
            // lim s->0 s G(s) = N(0) / (D/s)(0) > 0.
            let d = gt.den().coeffs();
            let lim = gt.num().coeffs().first().copied().unwrap_or(0.0) / d.get(1).copied().unwrap_or(f64::NAN);
            if !(lim > 0.0) {
                return Ok(na("G has a pole at the origin but lim sG(s) <= 0"));
            }
            note = "G has a simple pole at the origin: q > 0 and sector (0, k] (global stability also needs the integral of f to diverge)".into();
            true
        }
        _ => {
            return Ok(na(if k1 != 0.0 {
                "G/(1 + k1 G) is not Hurwitz"
            } else {
                "G is not Hurwitz (and not a simple integrator with a Hurwitz rest)"
            }))
        }
    };
    let pt = parts(gt.num(), gt.den());
    // Maximise m(q) over q >= 0 (q > 0 with an integrator).
    let mut grid: Vec<f64> = if need_q_positive { vec![] } else { vec![0.0] };
    grid.extend((-6..=12).map(|j| 10f64.powf(j as f64 * 0.5)));
    let mut vals = Vec::new();
    for &q in &grid {
        vals.push(popov_inf(&pt, q)?);
    }
    let (mut ib, mut mb) = (0, f64::NEG_INFINITY);
    for (i, v) in vals.iter().enumerate() {
        if *v > mb {
            mb = *v;
            ib = i;
        }
    }
    let mut q_best = grid[ib];
    if mb < 0.0 {
        let lo = if ib > 0 { grid[ib - 1] } else { grid[0] };
        let hi = if ib + 1 < grid.len() { grid[ib + 1] } else { grid[ib] * 10.0 };
        let (mut a, mut b) = ((1.0 + lo).ln(), (1.0 + hi).ln());
        let r = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..100 {
            if b - a <= 1e-13 * (1.0 + b.abs()) {
                break;
            }
            let c = b - r * (b - a);
            let d = a + r * (b - a);
            let (fc, fd) = (popov_inf(&pt, c.exp() - 1.0)?, popov_inf(&pt, d.exp() - 1.0)?);
            if fc > mb {
                mb = fc;
                q_best = c.exp() - 1.0;
            }
            if fd > mb {
                mb = fd;
                q_best = d.exp() - 1.0;
            }
            if fc > fd {
                b = d;
            } else {
                a = c;
            }
        }
    }
    let max_k = if mb >= 0.0 { f64::INFINITY } else { -1.0 / mb };
    let max_k2 = if max_k.is_infinite() { f64::INFINITY } else { k1 + max_k };
    let k = k2 - k1;
    let (proved, q) = if k2.is_infinite() {
        (max_k.is_infinite(), max_k.is_infinite().then_some(q_best))
    } else if k <= 0.0 {
        (false, None)
    } else {
        let ok = mb > -1.0 / k;
        (ok, ok.then_some(q_best))
    };
    Ok(PopovVerdict { applicable: true, proved, q, max_k2, q_best, note })
}

/// The Hurwitz (Aizerman) sector: $\sup\{k > 0 : D + \kappa N \text{ Hurwitz for all } \kappa \in (0, k)\}$;
/// `f64::INFINITY` when unbounded, 0 when even small gains are unstable.
///
/// The gains where a closed-loop root crosses the imaginary axis are $\kappa = -1/G(j\omega)$ at
/// the phase crossovers and $\kappa = -1/G(0)$; stability is tested between consecutive ones.
///
/// # Errors
/// Root-finding failures.
pub fn hurwitz_sector(g: &Tf) -> Result<f64, SectorError> {
    let wmax = g.default_max_frequency()?;
    let mut cands: Vec<f64> =
        g.phase_crossovers(wmax)?.iter().map(|c| -1.0 / c.g.re).filter(|k| *k > 0.0 && k.is_finite()).collect();
    if g.is_rational() {
        let n0 = g.num().eval(0.0);
        let d0 = g.den().eval(0.0);
        if n0 != 0.0 && -d0 / n0 > 0.0 {
            cands.push(-d0 / n0);
        }
    }
    cands.sort_by(f64::total_cmp);
    cands.dedup_by(|b, a| (*b - *a).abs() <= 1e-12 * a.abs());
    if !g.is_rational() {
        // Stable plant with dead time: the Nyquist plot first reaches -1/k at the smallest
        // candidate.
        let stable = g.rhp_poles()? == 0 && g.imaginary_axis_poles()?.is_empty();
        return Ok(if !stable { 0.0 } else { cands.first().copied().unwrap_or(f64::INFINITY) });
    }
    let small = cands.first().map_or(1e-9, |k| k * 1e-9);
    if !hurwitz(&g.characteristic(small))? {
        return Ok(0.0);
    }
    for (i, &k) in cands.iter().enumerate() {
        let next = cands.get(i + 1).copied().unwrap_or(k * 2.0 + 1.0);
        if !hurwitz(&g.characteristic(0.5 * (k + next)))? {
            return Ok(k);
        }
    }
    Ok(f64::INFINITY)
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
