//! `lure forced`: the forced response of the loop to $r = R\sin\omega t$ — the
//! describing-function solutions of $E\\,\lvert 1 + N(E)G(j\omega)\rvert = R$ with their
//! stability and jumps ([`lure_descfn::forced_response`]; Gelb & Vander Velde 1968, ch. 5), and
//! the exact forced orbits that check them ([`ExactForced`]).

use crate::error::{Error, Result};
use crate::fmt::fmt_sig;
use crate::io::LoopFile;
use crate::report::Figure;
use lure_descfn::{forced_response, ForcedError, ForcedResponse, Sweep};
use lure_lti::Tf;
use lure_nonlinearities::Element;
use lure_orbit::forced::sweep::{simulate_sweep, SimulatedSweep};
use lure_orbit::forced::{exact_forced, ExactForced};
use lure_plot::{Item, Series, Shape, Style};
use std::fmt;

/// Largest number of frequencies `N` of `--frequencies W1,W2,N`: the exact forced orbits cost
/// one Newton solve per grid frequency and branch (about 4 ms each), so 1000 frequencies take
/// about 4 s.
pub const MAX_FREQUENCIES: usize = 1000;

/// Largest number of gains `N` of `--gain K1,K2,N`: each grid gain costs an exact-orbit search
/// per predicted cycle and each fold a bisection of such searches (Problem 7 over 50 gains:
/// about 3 s).
pub const MAX_GAINS: usize = 100;

/// Default number of frequencies of `lure forced`.
pub const DEFAULT_FREQUENCIES: usize = 200;

/// A grid `A,B[,N]` for the option `flag`: $0 < A < B$ finite, $2 \le N \le$ `max_n`
/// ([`MAX_FREQUENCIES`] or [`MAX_GAINS`]; default `default_n`).
///
/// # Errors
/// [`Error::Input`] naming `flag` and the entry at fault.
pub fn grid_option(text: &str, flag: &str, default_n: usize, max_n: usize) -> Result<(f64, f64, usize)> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if !(2..=3).contains(&parts.len()) {
        return Err(Error::input(format!("{flag}: expected A,B or A,B,N (got `{text}`)")));
    }
    let num = |s: &str| -> Result<f64> {
        let x: f64 = s.parse().map_err(|_| Error::input(format!("{flag}: `{s}` is not a number")))?;
        if !(x.is_finite() && x > 0.0) {
            return Err(Error::input(format!("{flag}: `{s}` must be a finite number > 0")));
        }
        Ok(x)
    };
    let (a, b) = (num(parts[0])?, num(parts[1])?);
    if !(b > a) {
        return Err(Error::input(format!("{flag}: the upper end {b} must exceed the lower end {a}")));
    }
    let n = match parts.get(2) {
        None => default_n,
        Some(s) => {
            let n: usize = s
                .parse()
                .map_err(|_| Error::input(format!("{flag}: the count `{s}` must be an integer from 2 to {max_n}")))?;
            if !(2..=max_n).contains(&n) {
                return Err(Error::input(format!("{flag}: the count {n} must be from 2 to {max_n}")));
            }
            n
        }
    };
    Ok((a, b, n))
}

/// A descfn error as a report error, the option named by its flag.
pub(crate) fn forced_error(e: ForcedError) -> Error {
    match &e {
        ForcedError::InvalidInput { field, value, reason } => {
            let flag = match *field {
                "amplitude" => "--amplitude",
                "gain" => "--gain",
                _ => "--frequencies",
            };
            Error::input(format!("{flag}: {value}: {reason}"))
        }
        _ => Error::internal(e),
    }
}

/// The forced response of a loop: describing function and exact orbits.
#[derive(Debug, Clone, PartialEq)]
pub struct ForcedReport {
    /// The plant.
    pub plant: Tf,
    /// The element.
    pub element: Element,
    /// The describing-function response (solutions, jumps, bands).
    pub df: ForcedResponse,
    /// The exact forced orbits, or why they are missing.
    pub exact: ExactForced,
    /// The simulated frequency sweeps, when requested ([`ForcedReport::with_sweep`]).
    pub sweep: Option<SimulatedSweep>,
}

/// The forced response of a loop file to $r = R\sin\omega t$ on `n` geometrically spaced
/// frequencies from `w1` to `w2`.
///
/// # Errors
/// No `[nonlinearity]`; an amplitude or grid out of range ([`Error::Input`] naming
/// `--amplitude` or `--frequencies`); a failed computation.
pub fn forced(file: &LoopFile, r: f64, w1: f64, w2: f64, n: usize) -> Result<ForcedReport> {
    let e = file.require_element("lure forced")?;
    if !(r.is_finite() && r > 0.0) {
        return Err(Error::input(format!("--amplitude: {r} must be a finite number > 0")));
    }
    if !(w1.is_finite() && w1 > 0.0 && w2.is_finite() && w2 > w1) {
        return Err(Error::input(format!("--frequencies: need 0 < W1 < W2, finite (got {w1}, {w2})")));
    }
    if !(2..=MAX_FREQUENCIES).contains(&n) {
        return Err(Error::input(format!("--frequencies: the count {n} must be from 2 to {MAX_FREQUENCIES}")));
    }
    let g = &file.plant;
    let df = forced_response(g, e, r, w1, w2, n).map_err(forced_error)?;
    let exact = exact_forced(g, e, &df);
    Ok(ForcedReport { plant: g.clone(), element: e.clone(), df, exact, sweep: None })
}

impl ForcedReport {
    /// The report with both simulated sweeps at the relative frequency change `rate` per
    /// forcing cycle ([`simulate_sweep`]; `lure forced --sweep`).
    #[must_use]
    pub fn with_sweep(mut self, rate: f64) -> Self {
        self.sweep = Some(simulate_sweep(&self.plant, &self.element, &self.df, &self.exact, rate));
        self
    }
}

fn sweep_text(s: Sweep) -> &'static str {
    match s {
        Sweep::Increasing => "a sweep of increasing frequency",
        Sweep::Decreasing => "a sweep of decreasing frequency",
    }
}

/// One solution at a grid point for [`branch_polylines`]: its ordering key (the amplitude the
/// solutions are sorted by), the plotted value and its stability.
pub(crate) type PlotSolution = (f64, f64, bool);

/// Points of a figure's polylines, broken at non-finite points.
pub(crate) type Polyline = Vec<(f64, f64)>;

/// Polylines (broken by NaN) joining solution `i` at one grid point to solution `i` at the next
/// where the count is unchanged, split by stability: `(stable, unstable)`. Each fold
/// `(x, key, y)` is joined to the two solutions straddling its key at the neighbouring grid
/// point with more solutions (the two branches that meet there).
pub(crate) fn branch_polylines(points: &[(f64, Vec<PlotSolution>)], folds: &[(f64, f64, f64)]) -> (Polyline, Polyline) {
    let (mut st, mut un) = (Vec::new(), Vec::new());
    let brk = (f64::NAN, f64::NAN);
    let mut seg = |p: (f64, f64), q: (f64, f64), stable: bool| {
        let target = if stable { &mut st } else { &mut un };
        // Continue the previous polyline when this segment starts where it ended.
        if target.last() != Some(&p) {
            target.push(brk);
            target.push(p);
        }
        target.push(q);
    };
    for w in points.windows(2) {
        let ((x0, a), (x1, b)) = (&w[0], &w[1]);
        if a.len() == b.len() {
            for (p, q) in a.iter().zip(b) {
                seg((*x0, p.1), (*x1, q.1), p.2 && q.2);
            }
            continue;
        }
        // One fold in the cell and two solutions fewer on one side: the others continue.
        let inside: Vec<&(f64, f64, f64)> = folds.iter().filter(|f| f.0 > *x0 && f.0 < *x1).collect();
        if inside.len() != 1 || a.len().abs_diff(b.len()) != 2 {
            continue;
        }
        let (more, fewer, more_first) = if a.len() > b.len() { (a, b, true) } else { (b, a, false) };
        let j = more.partition_point(|s| s.0 < inside[0].1);
        if j == 0 || j == more.len() {
            continue;
        }
        let rest = more.iter().enumerate().filter(|(k, _)| *k != j - 1 && *k != j).map(|(_, s)| s);
        for (m, q) in rest.zip(fewer) {
            let (p, q, xp, xq) = if more_first { (m, q, *x0, *x1) } else { (q, m, *x0, *x1) };
            seg((xp, p.1), (xq, q.1), p.2 && q.2);
        }
    }
    for &(xf, kf, yf) in folds {
        let i = points.partition_point(|p| p.0 < xf);
        let (lo, hi) = (i.checked_sub(1).map(|j| &points[j]), points.get(i));
        let side = match (lo, hi) {
            (Some(l), Some(h)) => Some(if l.1.len() >= h.1.len() { l } else { h }),
            (l, h) => l.or(h),
        };
        let Some((xs, sols)) = side else { continue };
        let j = sols.partition_point(|s| s.0 < kf);
        if j == 0 || j == sols.len() {
            continue;
        }
        seg((*xs, sols[j - 1].1), (xf, yf), sols[j - 1].2);
        seg((xf, yf), (*xs, sols[j].1), sols[j].2);
    }
    (st, un)
}

impl ForcedReport {
    /// The figure `forced-response.svg`: $|Y|$ against $\log_{10}\omega$, stable
    /// describing-function branches solid, unstable dashed, the jumps as arrows, and the exact
    /// orbits' amplitudes as markers when computed.
    pub fn figures(&self) -> Vec<Figure> {
        let pts: Vec<(f64, Vec<PlotSolution>)> = self
            .df
            .response
            .iter()
            .map(|p| {
                let sols = p.solutions.iter().map(|s| (s.error_amplitude, s.output_amplitude, s.stable)).collect();
                (p.frequency.log10(), sols)
            })
            .collect();
        let folds: Vec<(f64, f64, f64)> =
            self.df.jumps.iter().map(|j| (j.frequency.log10(), j.error_amplitude, j.from_output_amplitude)).collect();
        let (st, un) = branch_polylines(&pts, &folds);
        let split = |v: &[(f64, f64)]| -> (Vec<f64>, Vec<f64>) { v.iter().copied().unzip() };
        let (sx, sy) = split(&st);
        let (ux, uy) = split(&un);
        let series = [
            Series { label: "describing function, stable".into(), x: &sx, y: &sy, dashed: false },
            Series { label: "describing function, unstable".into(), x: &ux, y: &uy, dashed: true },
        ];
        let mut fig = lure_plot::lines(
            &format!("Forced response to r = {} sin ωt", fmt_sig(self.df.input_amplitude, 4)),
            "log₁₀ ω (ω in rad/s)",
            "output amplitude |Y|",
            &series,
        );
        // Room above the curves for the legend.
        fig.y_range.1 += 0.3 * (fig.y_range.1 - fig.y_range.0);
        // The exact orbits as markers (discs stable, circles unstable), the range widened to hold them.
        for o in &self.exact.orbits {
            let at = (o.frequency.log10(), o.amplitude);
            let (shape, colour) = if o.stable { (Shape::Disc, "#1e8449") } else { (Shape::Circle, "#d35400") };
            fig.items.push(Item::Marker { at, shape, colour, label: None });
            fig.y_range.1 = fig.y_range.1.max(1.04 * o.amplitude);
        }
        if !self.exact.orbits.is_empty() {
            fig.items.push(Item::Line {
                points: vec![],
                style: Style { colour: "#1e8449", width: 1.8, dash: None },
                label: Some("exact orbit, half peak-to-peak of y: stable (disc), unstable (circle)".into()),
            });
        }
        for j in &self.exact.jumps {
            fig.items.push(Item::Marker {
                at: (j.frequency.log10(), j.amplitude),
                shape: Shape::Triangle,
                colour: "#1e8449",
                label: Some(format!("exact fold {}", fmt_sig(j.frequency, 5))),
            });
        }
        if let Some(sw) = &self.sweep {
            // The simulated sweeps: thin grey lines (increasing solid, decreasing dashed), their
            // jumps as grey arrows.
            for (pts, dash, label) in [
                (&sw.increasing, None, "simulated sweep, increasing ω"),
                (&sw.decreasing, Some("4 2"), "simulated sweep, decreasing ω"),
            ] {
                if pts.is_empty() {
                    continue;
                }
                let points: Vec<(f64, f64)> = pts.iter().map(|p| (p.frequency.log10(), p.amplitude)).collect();
                for p in &points {
                    fig.y_range.1 = fig.y_range.1.max(1.04 * p.1);
                }
                fig.items.push(Item::Line {
                    points,
                    style: Style { colour: "#808080", width: 0.8, dash },
                    label: Some(label.into()),
                });
            }
            for j in &sw.jumps {
                let x = j.frequency.log10();
                fig.items.push(Item::Arrow {
                    at: (x, j.to_amplitude),
                    dir: (0.0, j.to_amplitude - j.from_amplitude),
                    colour: "#808080",
                });
            }
        }
        for j in &self.df.jumps {
            let x = j.frequency.log10();
            fig.items.push(Item::Marker {
                at: (x, j.from_output_amplitude),
                shape: Shape::Square,
                colour: "#7d3c98",
                label: None,
            });
            if let Some(to) = j.to_output_amplitude {
                fig.items.push(Item::Line {
                    points: vec![(x, j.from_output_amplitude), (x, to)],
                    style: Style { colour: "#7d3c98", width: 1.2, dash: Some("2 3") },
                    label: None,
                });
                fig.items.push(Item::Arrow {
                    at: (x, to),
                    dir: (0.0, to - j.from_output_amplitude),
                    colour: "#7d3c98",
                });
            }
        }
        if !self.df.jumps.is_empty() {
            fig.items.push(Item::Line {
                points: vec![],
                style: Style { colour: "#7d3c98", width: 1.2, dash: Some("2 3") },
                label: Some("jump (fold, arrow: where the sweep lands)".into()),
            });
        }
        vec![Figure::new("forced-response.svg", &fig)]
    }
}

#[cfg(feature = "serde")]
impl ForcedReport {
    /// The JSON object of `lure forced --json` (CLI.md).
    ///
    /// # Errors
    /// A non-finite number (an internal failure).
    pub fn to_json(&self) -> Result<serde_json::Value> {
        use crate::report::json::{complex, num, obj, opt_num};
        use serde_json::Value;
        let d = &self.df;
        let response = d
            .response
            .iter()
            .map(|p| {
                let sols = p
                    .solutions
                    .iter()
                    .map(|s| {
                        Ok(obj(vec![
                            ("error_amplitude", num(s.error_amplitude, "an error amplitude")?),
                            ("output_amplitude", num(s.output_amplitude, "an output amplitude")?),
                            ("output_phase", num(s.output_phase, "an output phase")?),
                            ("stable", Value::Bool(s.stable)),
                            ("slope", num(s.slope, "dR/dE")?),
                            (
                                "stability_basis",
                                Value::from(match s.basis {
                                    lure_descfn::StabilityBasis::Characteristic => "characteristic",
                                    lure_descfn::StabilityBasis::FoldOnly => "fold_only",
                                }),
                            ),
                        ]))
                    })
                    .collect::<Result<Vec<_>>>()?;
                Ok(obj(vec![
                    ("frequency", num(p.frequency, "a frequency")?),
                    ("solutions", Value::Array(sols)),
                    ("complete", Value::Bool(p.complete)),
                ]))
            })
            .collect::<Result<Vec<_>>>()?;
        let jumps = d
            .jumps
            .iter()
            .map(|j| {
                Ok(obj(vec![
                    ("frequency", num(j.frequency, "a jump frequency")?),
                    ("sweep", Value::from(j.sweep.name())),
                    ("error_amplitude", num(j.error_amplitude, "a jump amplitude")?),
                    ("from_output_amplitude", num(j.from_output_amplitude, "a jump amplitude")?),
                    ("to_output_amplitude", opt_num(j.to_output_amplitude, "a jump amplitude")?),
                    ("to_error_amplitude", opt_num(j.to_error_amplitude, "a jump amplitude")?),
                ]))
            })
            .collect::<Result<Vec<_>>>()?;
        let bands = d
            .three_solution_bands
            .iter()
            .map(|b| {
                Ok(obj(vec![
                    ("from", num(b.from, "a band end")?),
                    ("to", num(b.to, "a band end")?),
                    ("from_is_fold", Value::Bool(b.from_is_fold)),
                    ("to_is_fold", Value::Bool(b.to_is_fold)),
                    ("solutions", Value::from(b.solutions)),
                ]))
            })
            .collect::<Result<Vec<_>>>()?;
        let x = &self.exact;
        let ex_jumps = x
            .jumps
            .iter()
            .map(|j| {
                Ok(obj(vec![
                    ("frequency", num(j.frequency, "an exact fold frequency")?),
                    ("sweep", Value::from(j.sweep.name())),
                    ("amplitude", num(j.amplitude, "an exact fold amplitude")?),
                ]))
            })
            .collect::<Result<Vec<_>>>()?;
        let orbits = x
            .orbits
            .iter()
            .map(|o| {
                Ok(obj(vec![
                    ("frequency", num(o.frequency, "an orbit frequency")?),
                    ("amplitude", num(o.amplitude, "an orbit amplitude")?),
                    ("fundamental_amplitude", num(o.fundamental_amplitude, "an orbit fundamental")?),
                    ("stable", Value::Bool(o.stable)),
                    (
                        "floquet",
                        Value::Array(
                            o.floquet.iter().map(|m| complex(*m, "a Floquet multiplier")).collect::<Result<_>>()?,
                        ),
                    ),
                    ("period_multiple", Value::from(o.period_multiple)),
                ]))
            })
            .collect::<Result<Vec<_>>>()?;
        let subs = x
            .subharmonics
            .iter()
            .map(|s| {
                Ok(obj(vec![
                    ("frequency", num(s.frequency, "a subharmonic frequency")?),
                    ("period_multiple", Value::from(s.period_multiple)),
                    ("stable", Value::Bool(s.stable)),
                ]))
            })
            .collect::<Result<Vec<_>>>()?;
        let mut exact = vec![("jumps", Value::Array(ex_jumps)), ("orbits", Value::Array(orbits))];
        if let Some(why) = &x.missing_reason {
            exact.push(("exact_missing_reason", Value::from(why.as_str())));
        }
        exact.push(("warnings", Value::Array(x.warnings.iter().map(|w| Value::from(w.as_str())).collect())));
        let mut fields = vec![
            ("input_amplitude", num(d.input_amplitude, "the input amplitude")?),
            ("response", Value::Array(response)),
            ("jumps", Value::Array(jumps)),
            ("three_solution_bands", Value::Array(bands)),
            ("exhaustive", Value::Bool(d.exhaustive)),
            ("warnings", Value::Array(d.warnings.iter().map(|w| Value::from(w.as_str())).collect())),
            ("exact", obj(exact)),
            ("subharmonics", Value::Array(subs)),
        ];
        if let Some(sw) = &self.sweep {
            fields.push(("sweep", sweep_json(sw)?));
        }
        Ok(obj(fields))
    }
}

/// The `sweep` object of `lure forced --sweep --json`.
#[cfg(feature = "serde")]
fn sweep_json(sw: &SimulatedSweep) -> Result<serde_json::Value> {
    use crate::report::json::{num, obj};
    use serde_json::Value;
    let pts = |v: &[lure_orbit::forced::sweep::SweepPoint]| -> Result<Value> {
        Ok(Value::Array(
            v.iter()
                .map(|p| {
                    Ok(obj(vec![
                        ("frequency", num(p.frequency, "a sweep frequency")?),
                        ("amplitude", num(p.amplitude, "a sweep amplitude")?),
                    ]))
                })
                .collect::<Result<Vec<_>>>()?,
        ))
    };
    let jumps = sw
        .jumps
        .iter()
        .map(|j| {
            Ok(obj(vec![
                ("frequency", num(j.frequency, "a sweep jump frequency")?),
                ("sweep", Value::from(j.sweep.name())),
                ("from_amplitude", num(j.from_amplitude, "a sweep jump amplitude")?),
                ("to_amplitude", num(j.to_amplitude, "a sweep jump amplitude")?),
            ]))
        })
        .collect::<Result<Vec<_>>>()?;
    let mut f = vec![
        ("rate", num(sw.rate, "the sweep rate")?),
        ("increasing", pts(&sw.increasing)?),
        ("decreasing", pts(&sw.decreasing)?),
        ("jumps", Value::Array(jumps)),
    ];
    if let Some(why) = &sw.missing_reason {
        f.push(("missing_reason", Value::from(why.as_str())));
    }
    f.push(("warnings", Value::Array(sw.warnings.iter().map(|w| Value::from(w.as_str())).collect())));
    Ok(obj(f))
}

impl fmt::Display for ForcedReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let d = &self.df;
        let n = d.response.len();
        let (w1, w2) = (d.response[0].frequency, d.response[n - 1].frequency);
        writeln!(
            f,
            "Forced response: {} before G(s) of order {}, r = R sin(wt) with R = {}",
            self.element.kind().name(),
            self.plant.order(),
            fmt_sig(d.input_amplitude, 6)
        )?;
        writeln!(
            f,
            "  describing function: every E > 0 with E |1 + N(E) G(jw)| = R at {n} frequencies from {} to {} rad/s (geometric)",
            fmt_sig(w1, 6),
            fmt_sig(w2, 6)
        )?;
        writeln!(
            f,
            "  {:>12}  solutions: Y = output amplitude, phase of y relative to r (rad), stability",
            "w (rad/s)"
        )?;
        for p in &d.response {
            let sols: Vec<String> = p
                .solutions
                .iter()
                .map(|s| {
                    format!(
                        "Y = {} at {:+.4} rad {}",
                        fmt_sig(s.output_amplitude, 6),
                        s.output_phase,
                        if s.stable { "stable" } else { "unstable" }
                    )
                })
                .collect();
            let mark = if p.complete { "" } else { "  (scan incomplete)" };
            writeln!(f, "  {:>12}  {}{mark}", fmt_sig(p.frequency, 6), sols.join(" | "))?;
            let exact: Vec<String> = self
                .exact
                .orbits
                .iter()
                .filter(|o| o.frequency == p.frequency)
                .map(|o| {
                    let period = if o.period_multiple > 1 {
                        format!(" (period {} x 2pi/w)", o.period_multiple)
                    } else {
                        String::new()
                    };
                    format!(
                        "a = {} (|Y1| = {}) {}{period}",
                        fmt_sig(o.amplitude, 6),
                        fmt_sig(o.fundamental_amplitude, 6),
                        if o.stable { "stable" } else { "unstable" }
                    )
                })
                .collect();
            if !exact.is_empty() {
                writeln!(f, "  {:>12}    exact: {}", "", exact.join(" | "))?;
            }
        }
        if d.jumps.is_empty() {
            writeln!(f, "  no jump: the number of solutions does not change on the grid")?;
        } else {
            writeln!(f, "  jumps (folds of the describing-function response, located exactly):")?;
            for j in &d.jumps {
                let to = match j.to_output_amplitude {
                    Some(y) => format!("Y {} -> {}", fmt_sig(j.from_output_amplitude, 6), fmt_sig(y, 6)),
                    None => format!("Y {} -> (no other stable solution)", fmt_sig(j.from_output_amplitude, 6)),
                };
                writeln!(f, "    w = {} rad/s, met by {}: {to}", fmt_sig(j.frequency, 9), sweep_text(j.sweep))?;
            }
        }
        for b in &d.three_solution_bands {
            let end = |w: f64, fold: bool| {
                if fold {
                    fmt_sig(w, 9)
                } else {
                    format!("{} (grid end)", fmt_sig(w, 6))
                }
            };
            writeln!(
                f,
                "  {} solutions for w from {} to {} rad/s (the middle one unstable)",
                b.solutions,
                end(b.from, b.from_is_fold),
                end(b.to, b.to_is_fold)
            )?;
        }
        if !d.exhaustive {
            writeln!(f, "  the scan is not exhaustive: a solution may be missing")?;
        }
        for w in &d.warnings {
            writeln!(f, "  warning: {w}")?;
        }
        let x = &self.exact;
        match &x.missing_reason {
            Some(why) => writeln!(f, "  exact forced orbits: not computed ({why})")?,
            None => {
                writeln!(
                    f,
                    "  exact forced orbits of period 2pi/w: {} on the grid (shooting, Floquet multipliers from the monodromy matrix)",
                    x.orbits.len()
                )?;
                if x.jumps.is_empty() {
                    writeln!(f, "    no fold of the exact branch on the grid")?;
                }
                for j in &x.jumps {
                    let df =
                        d.jumps.iter().filter(|k| k.sweep == j.sweep).min_by(|a, b| {
                            (a.frequency - j.frequency).abs().total_cmp(&(b.frequency - j.frequency).abs())
                        });
                    let cmp = df.map_or(String::new(), |k| {
                        format!(
                            " (describing function {}, {:+.3} %)",
                            fmt_sig(k.frequency, 6),
                            100.0 * (k.frequency / j.frequency - 1.0)
                        )
                    });
                    writeln!(
                        f,
                        "    exact fold w = {} rad/s, met by {}, y amplitude {}{cmp}",
                        fmt_sig(j.frequency, 9),
                        sweep_text(j.sweep),
                        fmt_sig(j.amplitude, 6)
                    )?;
                }
                for s in &x.subharmonics {
                    writeln!(
                        f,
                        "    a Floquet multiplier crosses -1 at w = {} rad/s: an orbit of period {} x 2pi/w branches off",
                        fmt_sig(s.frequency, 6),
                        s.period_multiple
                    )?;
                }
            }
        }
        for w in &x.warnings {
            writeln!(f, "  warning: {w}")?;
        }
        if let Some(sw) = &self.sweep {
            match &sw.missing_reason {
                Some(why) => writeln!(f, "  simulated sweeps: not computed ({why})")?,
                None => {
                    writeln!(
                        f,
                        "  simulated sweeps (w changing by a factor exp(+-{}) per forcing cycle, {} + {} cycles; half peak-to-peak of y per cycle):",
                        fmt_sig(sw.rate, 4),
                        sw.increasing.len(),
                        sw.decreasing.len()
                    )?;
                    for (name, pts) in [("increasing", &sw.increasing), ("decreasing", &sw.decreasing)] {
                        if let (Some(a), Some(b)) = (pts.first(), pts.last()) {
                            writeln!(
                                f,
                                "    {name}: from y amplitude {} at w = {} to {} at w = {}",
                                fmt_sig(a.amplitude, 6),
                                fmt_sig(a.frequency, 6),
                                fmt_sig(b.amplitude, 6),
                                fmt_sig(b.frequency, 6)
                            )?;
                        }
                    }
                    if sw.jumps.is_empty() {
                        writeln!(f, "    no jump in either sweep")?;
                    }
                    for j in &sw.jumps {
                        let fold = x.jumps.iter().filter(|k| k.sweep == j.sweep).min_by(|a, b| {
                            (a.frequency - j.frequency).abs().total_cmp(&(b.frequency - j.frequency).abs())
                        });
                        let cmp = fold.map_or(String::new(), |k| {
                            format!(
                                " (exact fold {}, {:+.3} %)",
                                fmt_sig(k.frequency, 6),
                                100.0 * (j.frequency / k.frequency - 1.0)
                            )
                        });
                        writeln!(
                            f,
                            "    jump of {} at w = {} rad/s: y amplitude {} -> {}{cmp}",
                            sweep_text(j.sweep),
                            fmt_sig(j.frequency, 6),
                            fmt_sig(j.from_amplitude, 6),
                            fmt_sig(j.to_amplitude, 6)
                        )?;
                    }
                }
            }
            for w in &sw.warnings {
                writeln!(f, "  warning: {w}")?;
            }
        }
        Ok(())
    }
}
