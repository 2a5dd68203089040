//! The constant gains that stabilise the loop: $\\{\kappa \in \mathbb R : D + \kappa N \text{ Hurwitz}\\}$,
//! and the Hurwitz (Aizerman) sector, its interval at $0$.
//!
//! # Method
//! A root of $D + \kappa N$ is on the imaginary axis at $s = j\omega$ exactly when
//! $\kappa = -1/G(j\omega)$ with $G(j\omega)$ real ($\omega > 0$ a real-axis crossing of the
//! Nyquist plot, or $\omega = 0$), and the degree drops at $\kappa = -1/G(\infty)$ for a biproper
//! plant. Between consecutive such gains (the candidates, with $0$ always added) the number of
//! closed-loop roots in the right half-plane is constant (the roots move continuously and cannot
//! cross the axis), so one certified Hurwitz test ([`crate::stability`]) decides each gap. For
//! crossings from polynomial roots three points are tested per gap; if they disagree a boundary
//! was missed by the crossing computation, and it is located by bisection on the test itself
//! and inserted (the phase isolation of a factored plant is rigorous: one point per gap). The candidates
//! themselves are tested too: a candidate that is certified stabilising is interior (e.g. $0$
//! for a Hurwitz $G$) and joins its neighbours.
//!
//! The crossings come from the phase of a factored plant ([`crate::factored`]) or, for a plant
//! given by polynomials, from the positive roots of
//! $\operatorname{Im}[N(j\omega)\overline{D(j\omega)}] = \omega\\,Q(\omega^2)$ in $x = \omega^2$; both in
//! the plant's own time unit ([`crate::scale`]).
//!
//! For a Hurwitz $G$ this is the Nyquist criterion: the interval at $0$ is
//! $(-1/x_{\max}, -1/x_{\min})$ over the real values $x$ of the Nyquist plot (Khalil, *Nonlinear
//! Systems*, 3rd ed., §7.1, the "Hurwitz sector" of Aizerman's conjecture).

use crate::plant::SectorPlant;
use crate::rational::inf_on_half_line;
use crate::stability::Stability;
use crate::SectorError;
use lure_lti::{Complex64, Poly};

/// An open interval of gains $(k_1, k_2)$; the ends may be infinite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainInterval {
    /// Lower end ($-\infty$ allowed).
    pub k1: f64,
    /// Upper end ($+\infty$ allowed).
    pub k2: f64,
}

impl GainInterval {
    /// Whether `k` lies in the open interval.
    pub fn contains(&self, k: f64) -> bool {
        k > self.k1 && k < self.k2
    }
}

/// The stabilising constant gains and the Hurwitz sector of a plant.
#[derive(Debug, Clone, PartialEq)]
pub struct HurwitzSector {
    /// Whether $G$ itself is Hurwitz (`None`: not decidable in double precision).
    pub plant_hurwitz: Option<bool>,
    /// $\sup\\{k > 0 : 1 + \kappa G \text{ Hurwitz } \forall\kappa \in (0, k)\\}$ (0 when even small
    /// positive gains do not stabilise, `INFINITY` when unbounded).
    pub k: f64,
    /// The interval of stabilising gains at $0$: containing $0$ when $G$ is Hurwitz, with $0$ as an
    /// end when $G$ is not but gains on one side of $0$ stabilise (e.g. an integrator); `None`
    /// when no gain near $0$ stabilises.
    pub interval: Option<GainInterval>,
    /// Every maximal open interval of stabilising gains, ascending (rational plants).
    pub stabilising: Vec<GainInterval>,
    /// Whether every gap between boundary gains was decided (no root within rounding of the
    /// axis at a test point, no unresolved crossing).
    pub resolved: bool,
    /// Remarks (how the interval was obtained, what was not resolved).
    pub note: String,
}

/// Boundary candidate gains, and a range of gains that are all boundaries (when $G(j\omega)$ is
/// real at every frequency).
type Candidates = (Vec<f64>, Option<(f64, f64)>);

/// The boundary candidates of a plant given by polynomials (rescaled).
fn poly_candidates(num: &Poly, den: &Poly) -> Result<Candidates, SectorError> {
    let (nr, ni) = num.split_imaginary_axis();
    let (dr, di) = den.split_imaginary_axis();
    let q = ni.mul(&dr).sub(&nr.mul(&di));
    let n_at = |w: f64| num.eval_complex(Complex64::new(0.0, w));
    let d_at = |w: f64| den.eval_complex(Complex64::new(0.0, w));
    let mut out = Vec::new();
    if q.is_zero() {
        // G(jw) real for every w: the boundary gains -D/N fill an interval.
        let a = nr.mul(&dr).add(&ni.mul(&di)).scale(-1.0);
        let b = nr.mul(&nr).add(&ni.mul(&ni));
        let lo = inf_on_half_line(&a, &b)?.value;
        let hi = -inf_on_half_line(&a.scale(-1.0), &b)?.value;
        return Ok((out, Some((lo, hi))));
    }
    let q2 = Poly::from_ascending(q.coeffs().iter().skip(1).step_by(2).copied().collect());
    if q2.degree().unwrap_or(0) > 0 {
        let dq2 = q2.derivative();
        for x in q2.roots()? {
            if !(x.re > 0.0) || x.im.abs() > 1e-6 * x.norm() {
                continue;
            }
            let mut x = x.re;
            for _ in 0..6 {
                let (v, dv) = (q2.eval(x), dq2.eval(x));
                if dv == 0.0 {
                    break;
                }
                let next = x - v / dv;
                if next > 0.0 && q2.eval(next).abs() < v.abs() {
                    x = next;
                } else {
                    break;
                }
            }
            let w = x.sqrt();
            let nv = n_at(w);
            // |N(jw)| at rounding level: a zero on the axis, where G = 0 (no finite boundary gain).
            if nv.norm() > 1e-12 * num.abs_scale(w) {
                let k = -(d_at(w) / nv).re;
                if k.is_finite() {
                    out.push(k);
                }
            }
        }
    }
    Ok((out, None))
}

/// Test points inside the gap `(lo, hi)`: linear for a narrow gap, geometric for a wide one
/// (anchored at `min(|hi|, 1)/1000` when it starts at 0, so that a gap reaching a huge gain —
/// whose closed-loop roots sit near the zeros — is also tested at moderate gains).
fn gap_points(lo: f64, hi: f64) -> [f64; 3] {
    let geometric = |a: f64, b: f64| -> [f64; 3] {
        let r = b / a;
        [a * r.powf(0.25), a * r.sqrt(), a * r.powf(0.75)]
    };
    match (lo.is_finite(), hi.is_finite()) {
        (true, true) => {
            if lo >= 0.0 && (lo == 0.0 || hi / lo > 10.0) {
                geometric(if lo > 0.0 { lo } else { 1e-3 * hi.min(1.0) }, hi)
            } else if hi <= 0.0 && (hi == 0.0 || lo / hi > 10.0) {
                let [a, b, c] = geometric(if hi < 0.0 { -hi } else { 1e-3 * (-lo).min(1.0) }, -lo);
                [-a, -b, -c]
            } else {
                [lo + 0.25 * (hi - lo), lo + 0.5 * (hi - lo), lo + 0.75 * (hi - lo)]
            }
        }
        (false, true) => {
            let d = hi.abs().max(1.0);
            [hi - d, hi - 1e3 * d, hi - 1e8 * d]
        }
        (true, false) => {
            let d = lo.abs().max(1.0);
            [lo + d, lo + 1e3 * d, lo + 1e8 * d]
        }
        (false, false) => [-1.0, 0.5, 1.0],
    }
}

/// Bisection on the certified test between a stabilising and a non-stabilising gain.
fn locate(p: &SectorPlant, mut a: f64, mut b: f64) -> f64 {
    let sa = p.closed_loop(a);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if !(m != a && m != b) {
            break;
        }
        match p.closed_loop(m) {
            s if s == sa => a = m,
            Stability::Undecided => return m,
            _ => b = m,
        }
    }
    0.5 * (a + b)
}

/// The stabilising gains and the Hurwitz sector (see the module notes).
///
/// # Errors
/// Root-finding failures; the crossing isolation's work budget.
pub fn stabilising_gains(p: &SectorPlant) -> Result<HurwitzSector, SectorError> {
    if !p.is_rational() {
        return delay_sector(p);
    }
    let g = p.scaled();
    let mut notes: Vec<String> = Vec::new();
    let mut cands = vec![0.0];
    let mut forced: Option<(f64, f64)> = None;
    let mut resolved_below = f64::INFINITY;
    let mut rigorous = false;
    let mut resolved = true;
    match p.factored() {
        Some(f) if !f.looks_real_on_axis() => {
            rigorous = true;
            let c = f.real_axis_crossings()?;
            resolved_below = c.resolved_below;
            if c.incomplete || resolved_below.is_finite() {
                // The phase isolation left a region open: add the expanded polynomial's
                // crossings if it keeps its digits (then three test points per gap).
                if p.digits_lost(0.0).0 <= 8.0 {
                    cands.extend(poly_candidates(g.num(), g.den())?.0);
                    resolved_below = f64::INFINITY;
                    rigorous = false;
                } else {
                    resolved = false;
                    notes.push("the real-axis crossings of the Nyquist plot are not resolved everywhere (the phase approaches a multiple of pi to high order) and the expanded polynomial is beyond double precision".into());
                }
            }
            for w in c.frequencies {
                let v = f.eval(Complex64::new(0.0, w));
                let k = -(v.inv()).re;
                // A crossing at a zero on the axis (G = 0 there) gives no finite boundary gain.
                let at_zero = f.zeros().iter().any(|z| z.re == 0.0 && (z.im - w).abs() <= 1e-12 * w);
                if k.is_finite() && v.norm() > 0.0 && !at_zero {
                    cands.push(k);
                }
            }
            if f.poles().iter().chain(f.zeros()).all(|c| *c != Complex64::new(0.0, 0.0)) {
                let g0 = f.eval(Complex64::new(0.0, 0.0));
                if g0.norm() > 0.0 && g0.norm().is_finite() {
                    cands.push(-1.0 / g0.re);
                }
            }
            if f.zeros().len() == f.poles().len() {
                cands.push(-1.0 / f.gain());
            }
        }
        _ => {
            let (c, deg) = poly_candidates(g.num(), g.den())?;
            cands.extend(c);
            forced = deg;
            let (n0, d0) = (g.num().eval(0.0), g.den().eval(0.0));
            if n0 != 0.0 {
                cands.push(-d0 / n0);
            }
            if g.num().degree() == g.den().degree() {
                cands.push(-1.0 / g.num().leading());
            }
        }
    }
    if let Some((lo, hi)) = forced.filter(|(lo, hi)| lo < hi) {
        cands.extend([lo, hi].iter().filter(|v| v.is_finite()));
        notes.push("G(jw) is real at every frequency: every gain between the extremes of -1/G(jw) puts a root on the imaginary axis".into());
    }
    if resolved_below.is_finite() {
        cands.extend([resolved_below, -resolved_below]);
        notes.push(format!("crossings of the Nyquist plot near the origin are not resolved: gains with |k| > {resolved_below:.6e} are undecided"));
    }
    let mut inserted = 0;
    let (cands, point, gap) = loop {
        cands.retain(|k| k.is_finite());
        // -0 and +0 are the same gain.
        cands.iter_mut().for_each(|k| *k += 0.0);
        cands.sort_by(f64::total_cmp);
        cands.dedup_by(|b, a| (*b - *a).abs() <= 1e-13 * a.abs().max(b.abs()));
        let point: Vec<Stability> = cands.iter().map(|k| p.closed_loop(*k)).collect();
        let mut gap = Vec::with_capacity(cands.len() + 1);
        let mut missed = None;
        for i in 0..=cands.len() {
            let lo = if i == 0 { f64::NEG_INFINITY } else { cands[i - 1] };
            let hi = cands.get(i).copied().unwrap_or(f64::INFINITY);
            let beyond = resolved_below.is_finite() && (lo >= resolved_below || hi <= -resolved_below);
            let inside_forced = forced.is_some_and(|(a, b)| a < b && lo >= a && hi <= b);
            if inside_forced {
                gap.push(Stability::NotHurwitz);
                continue;
            }
            let pts = gap_points(lo, hi);
            // The phase isolation of a factored plant is rigorous: one test point per gap; the
            // polynomial crossings get three, to catch a root the eigenvalues lost.
            let pts = if rigorous { &pts[1..2] } else { &pts[..] };
            let st: Vec<(f64, Stability)> = pts.iter().map(|k| (*k, p.closed_loop(*k))).collect();
            let good = st.iter().find(|s| s.1 == Stability::Hurwitz);
            let bad = st.iter().find(|s| s.1 == Stability::NotHurwitz);
            let s = match (good, bad) {
                (Some(a), Some(b)) => {
                    missed = Some((a.0, b.0));
                    Stability::Undecided
                }
                (Some(_), None) => Stability::Hurwitz,
                (None, Some(_)) => Stability::NotHurwitz,
                (None, None) => Stability::Undecided,
            };
            gap.push(if beyond { Stability::Undecided } else { s });
        }
        match missed {
            Some((a, b)) if inserted < 32 => {
                inserted += 1;
                cands.push(locate(p, a, b));
            }
            Some(_) => {
                resolved = false;
                break (cands, point, gap);
            }
            None => break (cands, point, gap),
        }
    };
    if std::env::var("LURE_DBG").is_ok() {
        eprintln!("cands {cands:?}\npoint {point:?}\ngap {gap:?}");
    }
    if inserted > 0 {
        notes.push(format!("{inserted} boundary gain(s) missed by the crossing computation were located by bisection on the closed-loop test"));
    }
    if gap.contains(&Stability::Undecided) {
        resolved = false;
    }
    // Maximal runs of stabilising gaps joined through stabilising candidates.
    let mut stabilising = Vec::new();
    let mut start: Option<f64> = None;
    for i in 0..gap.len() {
        let lo = if i == 0 { f64::NEG_INFINITY } else { cands[i - 1] };
        let hi = cands.get(i).copied().unwrap_or(f64::INFINITY);
        if gap[i] == Stability::Hurwitz {
            if start.is_none() {
                start = Some(lo);
            }
            let joins = i < cands.len() && point[i] == Stability::Hurwitz && gap[i + 1] == Stability::Hurwitz;
            if !joins {
                if let Some(s) = start.take() {
                    stabilising.push(GainInterval { k1: s, k2: hi });
                }
            }
        } else {
            start = None;
        }
    }
    let plant_hurwitz = match p.plant_stability() {
        Stability::Hurwitz => Some(true),
        Stability::NotHurwitz => Some(false),
        Stability::Undecided => None,
    };
    let interval = match plant_hurwitz {
        Some(true) => stabilising.iter().copied().find(|i| i.contains(0.0)),
        _ => stabilising
            .iter()
            .copied()
            .find(|i| i.k1 == 0.0)
            .or_else(|| stabilising.iter().copied().find(|i| i.k2 == 0.0)),
    };
    let k = interval.filter(|i| i.k1 <= 0.0 && i.k2 > 0.0).map_or(0.0, |i| i.k2);
    if plant_hurwitz.is_none() {
        notes.push("whether G itself is Hurwitz is not decidable in double precision (a pole within rounding of the imaginary axis)".into());
        resolved = false;
    }
    if !resolved && notes.is_empty() {
        notes.push(
            "some gains put a closed-loop root within rounding error of the imaginary axis and were not decided".into(),
        );
    }
    Ok(HurwitzSector { plant_hurwitz, k, interval, stabilising, resolved, note: notes.join("; ") })
}

/// A plant with dead time: the Nyquist criterion from the crossings found by the scan of
/// [`lure_lti::Tf::real_axis_crossings`] (not certified), for a Hurwitz $D$ (interval
/// $(-1/x_{\max}, -1/x_{\min})$) or a simple pole at the origin with the rest Hurwitz (the
/// indentation puts the plot's large arc on the side of $\lim sG$: for $\lim sG > 0$ the
/// interval is $(0, -1/x_{\min})$, else $(-1/x_{\max}, 0)$).
fn delay_sector(p: &SectorPlant) -> Result<HurwitzSector, SectorError> {
    let g = p.scaled();
    let c = g.den().coeffs();
    let origin = c.iter().take_while(|v| **v == 0.0).count();
    let rest: Vec<f64> = c[origin.min(c.len())..].to_vec();
    let abs: Vec<f64> = rest.iter().map(|v| v.abs()).collect();
    let rest_stable = crate::stability::poly_test(&rest, &abs);
    let plant_hurwitz = match (origin, rest_stable) {
        (0, Stability::Hurwitz) => Some(true),
        (_, Stability::Undecided) => None,
        _ => Some(false),
    };
    let unknown = |note: &str| HurwitzSector {
        plant_hurwitz,
        k: 0.0,
        interval: None,
        stabilising: Vec::new(),
        resolved: false,
        note: note.into(),
    };
    if rest_stable != Stability::Hurwitz || origin > 1 {
        let note = if rest_stable == Stability::NotHurwitz {
            "with dead time and a pole in the open right half-plane no small gain stabilises; other stabilising gains are not computed"
        } else {
            "with dead time the stabilising gains are computed only for a Hurwitz G or a single integrator with a Hurwitz rest"
        };
        return Ok(unknown(note));
    }
    let wmax = g.default_max_frequency()?;
    let mut xs: Vec<f64> = g.real_axis_crossings(wmax)?.crossings.iter().map(|c| c.g.re).collect();
    let side = if origin == 0 {
        xs.push(g.num().eval(0.0) / g.den().eval(0.0));
        0.0
    } else {
        // lim s G(s) = N(0) / (D/s)(0).
        let lim = g.num().eval(0.0) / rest.first().copied().unwrap_or(f64::NAN);
        if !(lim != 0.0 && lim.is_finite()) {
            return Ok(unknown(
                "with dead time and an integrator whose residue vanishes the stabilising gains are not computed",
            ));
        }
        lim.signum()
    };
    let x_min = xs.iter().copied().filter(|x| *x < 0.0).fold(0.0, f64::min);
    let x_max = xs.iter().copied().filter(|x| *x > 0.0).fold(0.0, f64::max);
    let k2 = if x_min < 0.0 { -1.0 / x_min } else { f64::INFINITY };
    let k1 = if x_max > 0.0 { -1.0 / x_max } else { f64::NEG_INFINITY };
    let interval = if side > 0.0 {
        GainInterval { k1: 0.0, k2 }
    } else if side < 0.0 {
        GainInterval { k1, k2: 0.0 }
    } else {
        GainInterval { k1, k2 }
    };
    Ok(HurwitzSector {
        plant_hurwitz,
        k: if interval.k2 > 0.0 { interval.k2 } else { 0.0 },
        interval: Some(interval),
        stabilising: vec![interval],
        resolved: false,
        note: format!(
            "with dead time: the Nyquist criterion on the real-axis crossings found up to {:.6e} rad/s (a scan, not certified)",
            wmax * p.frequency_scale()
        ),
    })
}
