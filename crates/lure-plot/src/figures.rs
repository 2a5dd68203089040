//! The figures lure draws, built as data ([`Figure`]) from analysis results.

use crate::svg::{Figure, Item, Shape, Style};
use crate::PlotError;
use lure_descfn::Prediction;
use lure_lti::{NyquistOptions, Tf};
use lure_nonlinearities::Element;
use lure_phaseplane::{ForcedPortrait, ForcedStability, Kind, Nature, Portrait};
use lure_sim::Trace;
use num_complex::Complex64;

const BLUE: &str = "#1f5fbf";
const RED: &str = "#c0392b";
const GREEN: &str = "#1e8449";
const GREY: &str = "#8c8c8c";
const ORANGE: &str = "#d35400";
const PURPLE: &str = "#7d3c98";

fn style(colour: &'static str, width: f64) -> Style {
    Style { colour, width, dash: None }
}

/// A view box around points of interest: their bounding box enlarged by `pad` (relative) and
/// made to include the origin.
fn view(points: &[(f64, f64)], pad: f64) -> ((f64, f64), (f64, f64)) {
    let mut b = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for &(x, y) in points.iter().filter(|p| p.0.is_finite() && p.1.is_finite()) {
        b = (b.0.min(x), b.1.max(x), b.2.min(y), b.3.max(y));
    }
    let span = (b.1 - b.0).max(b.3 - b.2).max(1e-6);
    ((b.0 - pad * span, b.1 + pad * span), (b.2 - pad * span, b.3 + pad * span))
}

/// The chapter's picture: $G(j\omega)$ with the critical locus $-1/N(A)$ (amplitude ticks along it)
/// and each predicted limit cycle marked (filled: stable, open: unstable).
pub fn nyquist_with_locus(g: &Tf, e: &Element, p: &Prediction) -> Figure {
    let mut interest: Vec<(f64, f64)> = vec![(-1.0, 0.0)];
    for lc in &p.limit_cycles {
        interest.push((lc.g.re, lc.g.im));
    }
    if let Ok(pc) = g.phase_crossovers(g.default_max_frequency().unwrap_or(100.0)) {
        interest.extend(pc.iter().map(|c| (c.g.re, c.g.im)));
    }
    let thr = e.threshold();
    let a0 = if thr > 0.0 { thr } else { 1e-3 * e.breakpoints(1e9).into_iter().fold(1.0, f64::max) };
    let amps: Vec<f64> = (0..=400).map(|k| a0 * (1.0 + 1e-9) * 10f64.powf(5.0 * k as f64 / 400.0)).collect();
    let locus: Vec<(f64, f64)> = amps
        .iter()
        .filter_map(|&a| {
            let n = lure_descfn::describing_function(e, a, lure_descfn::default_method(e)).ok()?;
            (n.norm() > 0.0).then(|| {
                let z = -1.0 / n;
                (z.re, z.im)
            })
        })
        .collect();
    if let Some(first) = locus.first() {
        if first.0.hypot(first.1) < 50.0 {
            interest.push(*first);
        }
    }
    let ((x0, x1), (y0, y1)) = view(&interest, 0.6);
    let mut f = Figure::new("Nyquist plot of G(jω) and the critical locus −1/N(A)", "Re", "Im", (x0, x1), (y0, y1));
    let ny = NyquistOptions::for_plant(g).ok().and_then(|o| g.nyquist(&o).ok()).unwrap_or_default();
    f.items.push(Item::Line {
        points: ny.iter().map(|p| (p.g.re, p.g.im)).collect(),
        style: style(BLUE, 2.0),
        label: Some("G(jω), ω > 0".into()),
    });
    // Direction of increasing frequency: an arrow at a visible point.
    let inside: Vec<_> = ny.iter().filter(|p| p.g.re > x0 && p.g.re < x1 && p.g.im > y0 && p.g.im < y1).collect();
    if inside.len() > 4 {
        let (a, b) = (inside[inside.len() / 3], inside[inside.len() / 3 + 1]);
        f.items.push(Item::Arrow { at: (b.g.re, b.g.im), dir: (b.g.re - a.g.re, b.g.im - a.g.im), colour: BLUE });
    }
    f.items.push(Item::Line {
        points: locus.clone(),
        style: Style { colour: RED, width: 2.0, dash: Some("7 4") },
        label: Some("−1/N(A), A increasing".into()),
    });
    if locus.len() > 10 {
        let k = locus.iter().position(|p| p.0 > x0 && p.0 < x1 && p.1 > y0 && p.1 < y1).unwrap_or(0);
        let j = (k + 40).min(locus.len() - 1);
        if j > k {
            f.items.push(Item::Arrow {
                at: locus[j],
                dir: (locus[j].0 - locus[j - 1].0, locus[j].1 - locus[j - 1].1),
                colour: RED,
            });
        }
    }
    // Amplitude ticks at 1-2-5 values inside the view.
    let mut tick = Vec::new();
    for d in -4..6 {
        for m in [1.0, 2.0, 5.0] {
            let a = m * 10f64.powi(d);
            if a <= thr {
                continue;
            }
            if let Ok(n) = lure_descfn::describing_function(e, a, lure_descfn::default_method(e)) {
                if n.norm() > 0.0 {
                    let z = -1.0 / n;
                    if z.re > x0 && z.re < x1 && z.im > y0 && z.im < y1 {
                        // Amplitudes that map to (nearly) the same point (saturation below its
                        // breakpoint): keep one label, the largest amplitude.
                        let close = |w: &Complex64| (w - z).norm() < 0.02 * (x1 - x0).max(y1 - y0);
                        if tick.last().is_some_and(|(_, w): &(f64, Complex64)| close(w)) {
                            tick.pop();
                        }
                        tick.push((a, z));
                    }
                }
            }
        }
    }
    for (a, z) in tick.iter().take(8) {
        f.items.push(Item::Marker {
            at: (z.re, z.im),
            shape: Shape::Square,
            colour: RED,
            label: Some(format!("A = {a}")),
        });
    }
    f.items.push(Item::Marker { at: (-1.0, 0.0), shape: Shape::Cross, colour: "#555", label: Some("−1".into()) });
    for lc in &p.limit_cycles {
        f.items.push(Item::Marker {
            at: (lc.g.re, lc.g.im),
            shape: if lc.stable { Shape::Disc } else { Shape::Circle },
            colour: if lc.stable { GREEN } else { ORANGE },
            label: Some(format!(
                "{} cycle: A = {:.4}, ω = {:.4}",
                if lc.stable { "stable" } else { "unstable" },
                lc.amplitude,
                lc.frequency
            )),
        });
    }
    f
}

/// $e$, $u$ and $y$ against time.
pub fn time_response(tr: &Trace) -> Figure {
    let t1 = tr.t.last().copied().unwrap_or(1.0);
    let all = tr.e.iter().chain(&tr.u).chain(&tr.y).copied().filter(|v| v.is_finite());
    let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| (a.0.min(v), a.1.max(v)));
    let pad = 0.08 * (hi - lo).max(1e-9);
    let mut f = Figure::new("Closed-loop response (r = 0)", "t (s)", "signal", (0.0, t1), (lo - pad, hi + pad));
    let zip = |v: &[f64]| tr.t.iter().copied().zip(v.iter().copied()).collect::<Vec<_>>();
    f.items.push(Item::Line { points: zip(&tr.u), style: style(GREY, 1.4), label: Some("u = f(e)".into()) });
    f.items.push(Item::Line { points: zip(&tr.y), style: style(BLUE, 1.8), label: Some("y".into()) });
    f.items.push(Item::Line { points: zip(&tr.e), style: style(RED, 1.8), label: Some("e = r − y".into()) });
    f
}

/// A phase portrait: trajectories with direction arrows, separatrices, nullclines, limit cycles
/// and the equilibria marked by kind.
pub fn phase_portrait(p: &Portrait) -> Figure {
    let w = p.window;
    let mut f = Figure::new("Phase portrait", "x1", "x2", (w.x1[0], w.x1[1]), (w.x2[0], w.x2[1]));
    for (k, seg) in p.nullclines.iter().enumerate() {
        let colour = if k == 0 { PURPLE } else { ORANGE };
        for (i, s) in seg.iter().enumerate() {
            let label = (i == 0).then(|| if k == 0 { "x1' = 0".to_string() } else { "x2' = 0".to_string() });
            f.items.push(Item::Line {
                points: vec![(s[0][0], s[0][1]), (s[1][0], s[1][1])],
                style: Style { colour, width: 1.2, dash: Some("4 3") },
                label,
            });
        }
    }
    for (i, tr) in p.trajectories.iter().enumerate() {
        let pts: Vec<(f64, f64)> = tr.x.iter().map(|x| (x[0], x[1])).collect();
        if pts.len() > 3 {
            let m = pts.len() / 3;
            f.items.push(Item::Arrow {
                at: pts[m],
                dir: (pts[m].0 - pts[m - 1].0, pts[m].1 - pts[m - 1].1),
                colour: GREY,
            });
        }
        f.items.push(Item::Line {
            points: pts,
            style: style(GREY, 1.0),
            label: (i == 0).then(|| "trajectories".to_string()),
        });
    }
    for (i, s) in p.separatrices.iter().enumerate() {
        f.items.push(Item::Line {
            points: s.x.iter().map(|x| (x[0], x[1])).collect(),
            style: style(RED, 1.8),
            label: (i == 0).then(|| "separatrices".to_string()),
        });
    }
    for (i, c) in p.limit_cycles.iter().enumerate() {
        let mut pts: Vec<(f64, f64)> = c.orbit.iter().map(|x| (x[0], x[1])).collect();
        if let Some(first) = pts.first().copied() {
            pts.push(first);
        }
        f.items.push(Item::Line {
            points: pts,
            style: Style { colour: BLUE, width: 3.0, dash: if c.stable { None } else { Some("6 4") } },
            label: (i == 0).then(|| {
                format!("{} limit cycle, T = {:.4} s", if c.stable { "stable" } else { "unstable" }, c.period)
            }),
        });
    }
    // Families of closed orbits: every third verified orbit (and the outermost), thin and
    // dashed, so that a continuum is not drawn like isolated limit cycles.
    for (i, fam) in p.families.iter().enumerate() {
        let n = fam.orbits.len();
        for (k, o) in fam.orbits.iter().enumerate().filter(|(k, _)| k % 3 == 0 || *k + 1 == n) {
            let mut pts: Vec<(f64, f64)> = o.iter().map(|x| (x[0], x[1])).collect();
            if let Some(first) = pts.first().copied() {
                pts.push(first);
            }
            f.items.push(Item::Line {
                points: pts,
                style: Style { colour: PURPLE, width: 1.2, dash: Some("2 2") },
                label: (i == 0 && k == 0).then(|| {
                    format!("closed orbits (a family), T = {:.4} … {:.4} s", fam.period_range[0], fam.period_range[1])
                }),
            });
        }
    }
    for e in &p.equilibria.points {
        let (shape, colour) = match e.kind {
            Kind::StableNode | Kind::StableFocus => (Shape::Disc, GREEN),
            Kind::UnstableNode | Kind::UnstableFocus => (Shape::Circle, RED),
            Kind::Saddle => (Shape::Cross, RED),
            Kind::Centre => (Shape::Triangle, BLUE),
            Kind::Degenerate => (Shape::Square, GREY),
        };
        let label = match e.nature {
            Nature::Filippov { .. } => "Filippov equilibrium".to_string(),
            _ => e.kind.name().replace('_', " "),
        };
        f.items.push(Item::Marker { at: (e.x[0], e.x[1]), shape, colour, label: Some(label) });
    }
    for c in &p.equilibria.curves {
        f.items.push(Item::Line {
            points: c.iter().map(|x| (x[0], x[1])).collect(),
            style: style(GREEN, 3.0),
            label: Some("equilibria".into()),
        });
    }
    for c in &p.equilibria.filippov_curves {
        f.items.push(Item::Line {
            points: c.iter().map(|x| (x[0], x[1])).collect(),
            style: style(GREY, 3.0),
            label: Some("Filippov equilibria".into()),
        });
    }
    f
}

/// The Poincaré (stroboscopic) section of a periodically forced system: the points
/// $x(nT)$ of long simulations after their transient, the periodic orbits of period $kT$
/// (thin: solid stable, dashed otherwise) and their $k$ fixed points of $P^k$ marked by
/// stability (disc: stable, cross: saddle, circle: unstable, square: no verdict).
pub fn poincare_section(p: &ForcedPortrait) -> Figure {
    let w = p.window;
    let title = format!("Poincaré section t = 0 mod T, T = 2π/ω = {:.4} s", p.period);
    let mut f = Figure::new(&title, "x1", "x2", (w.x1[0], w.x1[1]), (w.x2[0], w.x2[1]));
    let (mut first_stable, mut first_other) = (true, true);
    for o in &p.orbits {
        let stable = o.stability == ForcedStability::Stable;
        let first = if stable { &mut first_stable } else { &mut first_other };
        f.items.push(Item::Line {
            // Every fourth sample of the dense output (and the last) is smooth enough to draw.
            points: o
                .orbit
                .iter()
                .enumerate()
                .filter(|(i, _)| i % 4 == 0 || *i + 1 == o.orbit.len())
                .map(|(_, x)| (x[0], x[1]))
                .collect(),
            style: Style {
                colour: if stable { BLUE } else { ORANGE },
                width: 1.0,
                dash: if stable { None } else { Some("5 4") },
            },
            label: std::mem::take(first)
                .then(|| if stable { "stable periodic orbits x(t)" } else { "other periodic orbits x(t)" }.to_string()),
        });
    }
    let r = 0.008 * w.sides()[0].min(w.sides()[1]);
    let mut first = true;
    // Points closer than a disc's radius to one already drawn add nothing visible.
    let mut drawn: Vec<[f64; 2]> = Vec::new();
    for s in &p.section {
        for q in s {
            if drawn.iter().any(|d| w.unit_dist(*d, *q) < 0.004) {
                continue;
            }
            drawn.push(*q);
            f.items.push(Item::Disc {
                c: (q[0], q[1]),
                r,
                colour: GREY,
                label: std::mem::take(&mut first).then(|| "section points x(nT)".to_string()),
            });
        }
    }
    for o in &p.orbits {
        let (shape, colour) = match o.stability {
            ForcedStability::Stable => (Shape::Disc, GREEN),
            ForcedStability::Saddle => (Shape::Cross, RED),
            ForcedStability::Unstable => (Shape::Circle, RED),
            ForcedStability::Undecided => (Shape::Square, GREY),
        };
        let kt = if o.k == 1 { "T".to_string() } else { format!("{}T", o.k) };
        for (j, q) in o.points.iter().enumerate() {
            let label = (j == 0).then(|| format!("{kt} {}", o.stability.name()));
            f.items.push(Item::Marker { at: (q[0], q[1]), shape, colour, label });
        }
    }
    f
}

/// The circle criterion's picture: $G(j\omega)$ for $\omega \gtrless 0$ and the critical disc on
/// $[-1/k_1, -1/k_2]$ (for $k_1 = 0$ the half-plane $\operatorname{Re} < -1/k_2$, drawn as its edge).
///
/// # Errors
/// [`PlotError::InvalidParameter`] unless $k_1$ is finite, $k_2$ is not NaN and $k_1 \le k_2$
/// ($k_2 = \infty$ is the half-plane).
pub fn circle_plot(g: &Tf, k1: f64, k2: f64) -> Result<Figure, PlotError> {
    if !k1.is_finite() {
        return Err(PlotError::InvalidParameter { field: "k1", requirement: "a finite number", value: k1 });
    }
    if k2.is_nan() || k2 < k1 {
        return Err(PlotError::InvalidParameter { field: "k2", requirement: "a number >= k1", value: k2 });
    }
    let ny = NyquistOptions::for_plant(g).ok().and_then(|o| g.nyquist(&o).ok()).unwrap_or_default();
    let mut interest: Vec<(f64, f64)> = ny.iter().map(|p| (p.g.re, p.g.im)).filter(|p| p.0.hypot(p.1) < 20.0).collect();
    let a = if k1 != 0.0 { -1.0 / k1 } else { f64::NAN };
    let b = if k2.is_finite() && k2 != 0.0 { -1.0 / k2 } else { 0.0 };
    interest.push((b, 0.0));
    if a.is_finite() {
        interest.push((a, 0.0));
    }
    let ((x0, x1), (y0, y1)) = view(&interest, 0.15);
    let mut f = Figure::new(
        &format!(
            "Circle criterion for the sector [{k1}, {}]",
            if k2.is_finite() { k2.to_string() } else { "∞".into() }
        ),
        "Re",
        "Im",
        (x0, x1),
        (y0, y1),
    );
    f.items.push(Item::Line {
        points: ny.iter().map(|p| (p.g.re, p.g.im)).collect(),
        style: style(BLUE, 2.0),
        label: Some("G(jω), ω > 0".into()),
    });
    f.items.push(Item::Line {
        points: ny.iter().map(|p| (p.g.re, -p.g.im)).collect(),
        style: Style { colour: BLUE, width: 1.2, dash: Some("5 3") },
        label: Some("ω < 0".into()),
    });
    if a.is_finite() {
        f.items.push(Item::Disc {
            c: (0.5 * (a + b), 0.0),
            r: 0.5 * (a - b).abs(),
            colour: RED,
            label: Some("critical disc".into()),
        });
    } else {
        f.items.push(Item::Line {
            points: vec![(b, y0 - 1e3), (b, y1 + 1e3)],
            style: style(RED, 2.0),
            label: Some(format!("Re = −1/k2 = {b:.4}")),
        });
    }
    Ok(f)
}

/// The Popov plot $(\operatorname{Re}G, \omega\operatorname{Im}G)$ with the Popov line through
/// $(-1/k, 0)$ of slope $1/q$.
///
/// # Errors
/// [`PlotError::InvalidParameter`] unless $q$ is finite and $k > 0$ ($k = \infty$ allowed).
pub fn popov_plot(g: &Tf, q: f64, k: f64) -> Result<Figure, PlotError> {
    if !q.is_finite() {
        return Err(PlotError::InvalidParameter { field: "q", requirement: "a finite number", value: q });
    }
    if !(k > 0.0) {
        return Err(PlotError::InvalidParameter { field: "k", requirement: "a number > 0", value: k });
    }
    let (pts, ((px, py), slope)) = match lure_sector::popov_plot(g, q, k) {
        Ok(v) => v,
        Err(_) => (Vec::new(), ((-1.0 / k, 0.0), 1.0)),
    };
    let mut interest: Vec<(f64, f64)> = pts.iter().map(|p| (p.x, p.y)).filter(|p| p.0.hypot(p.1) < 50.0).collect();
    interest.push((px, py));
    let ((x0, x1), (y0, y1)) = view(&interest, 0.15);
    let mut f =
        Figure::new(&format!("Popov plot, q = {q:.4}, k = {k:.4}"), "Re G(jω)", "ω Im G(jω)", (x0, x1), (y0, y1));
    f.items.push(Item::Line {
        points: pts.iter().map(|p| (p.x, p.y)).collect(),
        style: style(BLUE, 2.0),
        label: Some("(Re G, ω Im G)".into()),
    });
    let line = if slope.is_finite() {
        // Across the visible range only, so that the renderer never has to clip it.
        vec![(x0, py + slope * (x0 - px)), (x1, py + slope * (x1 - px))]
    } else {
        vec![(px, y0 - 1e3), (px, y1 + 1e3)]
    };
    f.items.push(Item::Line { points: line, style: style(RED, 2.0), label: Some("Popov line".into()) });
    f.items.push(Item::Marker {
        at: (px, py),
        shape: Shape::Cross,
        colour: RED,
        label: Some(format!("−1/k = {:.4}", -1.0 / k)),
    });
    Ok(f)
}

/// $-1/N(A)$ at the given amplitudes (`None` where $N = 0$): the data behind the locus.
pub fn locus_points(e: &Element, amplitudes: &[f64]) -> Vec<Option<Complex64>> {
    amplitudes
        .iter()
        .map(|&a| {
            lure_descfn::describing_function(e, a, lure_descfn::default_method(e))
                .ok()
                .and_then(|n| (n.norm() > 0.0).then(|| -1.0 / n))
        })
        .collect()
}

/// One curve of [`lines`].
#[derive(Debug, Clone, PartialEq)]
pub struct Series<'a> {
    /// Legend label.
    pub label: String,
    /// Abscissae.
    pub x: &'a [f64],
    /// Ordinates.
    pub y: &'a [f64],
    /// Dashed (for references and bounds).
    pub dashed: bool,
}

const PALETTE: [&str; 6] = [BLUE, RED, GREEN, ORANGE, PURPLE, GREY];

/// Curves on one set of axes, coloured in turn, the ranges fitted to the data.
pub fn lines(title: &str, x_label: &str, y_label: &str, series: &[Series<'_>]) -> Figure {
    let fin = |v: &&f64| v.is_finite();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for s in series {
        for v in s.x.iter().filter(fin) {
            x0 = x0.min(*v);
            x1 = x1.max(*v);
        }
        for v in s.y.iter().filter(fin) {
            y0 = y0.min(*v);
            y1 = y1.max(*v);
        }
    }
    if !(x1 > x0) {
        (x0, x1) = (x0.min(0.0) - 1.0, x0.max(0.0) + 1.0);
    }
    if !(y1 > y0) {
        (y0, y1) = (y0.min(0.0) - 1.0, y0.max(0.0) + 1.0);
    }
    let pad = 0.06 * (y1 - y0);
    let mut f = Figure::new(title, x_label, y_label, (x0, x1), (y0 - pad, y1 + pad));
    for (k, s) in series.iter().enumerate() {
        let colour = PALETTE[k % PALETTE.len()];
        f.items.push(Item::Line {
            points: s.x.iter().copied().zip(s.y.iter().copied()).collect(),
            style: Style { colour, width: if s.dashed { 1.4 } else { 1.8 }, dash: s.dashed.then_some("6 4") },
            label: Some(s.label.clone()),
        });
    }
    f
}

/// [`nyquist_with_locus`] for $G$ with the compensated loops $C_iG$ added (labelled curves).
pub fn nyquist_compensated(g: &Tf, e: &Element, p: &Prediction, compensated: &[(String, Tf)]) -> Figure {
    let mut f = nyquist_with_locus(g, e, p);
    f.title = "Describing-function compensation: C(jω)G(jω) against −1/N(A)".into();
    for (k, (label, cg)) in compensated.iter().enumerate() {
        let ny = NyquistOptions::for_plant(cg).ok().and_then(|o| cg.nyquist(&o).ok()).unwrap_or_default();
        f.items.push(Item::Line {
            points: ny.iter().map(|q| (q.g.re, q.g.im)).collect(),
            style: style([GREEN, PURPLE, ORANGE][k % 3], 1.8),
            label: Some(label.clone()),
        });
    }
    f
}

/// The panels of an $n$-state response: $x_i$ against $t$ for every state, then the
/// projections of the trajectory on the planes $(x_1, x_2)$ and, for $n \ge 3$, $(x_1, x_3)$
/// and $(x_2, x_3)$ (start marked by a disc, end by a square). `x[i][k]` is $x_{i+1}(t_k)$.
pub fn state_panels(t: &[f64], x: &[Vec<f64>]) -> Vec<Figure> {
    let t1 = t.last().copied().filter(|v| *v > 0.0).unwrap_or(1.0);
    let range = |v: &[f64]| {
        let (lo, hi) = v
            .iter()
            .filter(|a| a.is_finite())
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, &b| (a.0.min(b), a.1.max(b)));
        if lo > hi {
            return (-1.0, 1.0);
        }
        let pad = 0.06 * (hi - lo).max(1e-9 * (1.0 + lo.abs().max(hi.abs())));
        (lo - pad, hi + pad)
    };
    let colours = [BLUE, RED, GREEN, ORANGE, PURPLE, GREY];
    let mut out = Vec::new();
    for (i, xi) in x.iter().enumerate() {
        let name = format!("x{}", i + 1);
        let mut f = Figure::new(&format!("{name}(t)"), "t (s)", &name, (0.0, t1), range(xi));
        f.size = (720.0, 260.0);
        f.items.push(Item::Line {
            points: t.iter().copied().zip(xi.iter().copied()).collect(),
            style: style(colours[i % colours.len()], 1.4),
            label: None,
        });
        out.push(f);
    }
    let pairs: &[(usize, usize)] = match x.len() {
        0 | 1 => &[],
        2 => &[(0, 1)],
        _ => &[(0, 1), (0, 2), (1, 2)],
    };
    for &(a, b) in pairs {
        let (na, nb) = (format!("x{}", a + 1), format!("x{}", b + 1));
        let mut f = Figure::new(&format!("{na}–{nb} projection"), &na, &nb, range(&x[a]), range(&x[b]));
        f.size = (520.0, 440.0);
        let pts: Vec<(f64, f64)> = x[a].iter().copied().zip(x[b].iter().copied()).collect();
        let (first, last) = (pts.first().copied(), pts.last().copied());
        f.items.push(Item::Line { points: pts, style: style(BLUE, 0.9), label: None });
        if let Some(p) = first {
            f.items.push(Item::Marker { at: p, shape: Shape::Disc, colour: GREEN, label: None });
        }
        if let Some(p) = last {
            f.items.push(Item::Marker { at: p, shape: Shape::Square, colour: RED, label: None });
        }
        out.push(f);
    }
    out
}

/// [`state_panels`] rendered into one SVG document: the time plots in the left column, each
/// projection below them or in the right column, whichever is shorter so far.
pub fn state_response_svg(t: &[f64], x: &[Vec<f64>]) -> String {
    use std::fmt::Write;
    let panels = state_panels(t, x);
    let n = x.len();
    let (mut left_y, mut right_y) = (0.0f64, 0.0f64);
    let mut body = String::new();
    for (k, p) in panels.iter().enumerate() {
        // Time plots on the left; each projection in the column that is shorter so far.
        let left = k < n || left_y < right_y;
        let (px, py) = if left { (0.0, left_y) } else { (720.0, right_y) };
        if left {
            left_y += p.size.1;
        } else {
            right_y += p.size.1;
        }
        // Each panel is a nested document with its own clip path id.
        let svg = p
            .to_svg()
            .replacen("<svg xmlns=\"http://www.w3.org/2000/svg\" ", &format!("<svg x=\"{px}\" y=\"{py}\" "), 1)
            .replace("id=\"plot\"", &format!("id=\"plot{k}\""))
            .replace("url(#plot)", &format!("url(#plot{k})"));
        body.push_str(&svg);
    }
    let width = if panels.len() > n { 1240.0 } else { 720.0 };
    let height = left_y.max(right_y).max(1.0);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="DejaVu Sans, Arial, sans-serif">"#
    );
    let _ = writeln!(s, r#"<rect width="{width}" height="{height}" fill="white"/>"#);
    s.push_str(&body);
    s.push_str("</svg>\n");
    s
}
