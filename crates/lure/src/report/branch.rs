//! `lure branch`: the limit cycles of the autonomous loop $KG$ with the element, over a range
//! of gains $K$ — the describing-function branches with their folds and onset
//! ([`lure_descfn::gain_branches`]) and the exact orbits that continue them.

use crate::error::{Error, Result};
use crate::fmt::fmt_sig;
use crate::io::LoopFile;
use crate::report::forced::{branch_polylines, forced_error, PlotSolution, MAX_GAINS};
use crate::report::Figure;
use lure_descfn::{gain_branches, GainBranches};
use lure_lti::Tf;
use lure_nonlinearities::Element;
use lure_plot::{Item, Series, Shape, Style};
use std::fmt;

/// Default number of gains of `lure branch`.
pub const DEFAULT_GAINS: usize = 50;

pub use lure_orbit::forced::{ExactFold, ExactGainPoint, GainOrbit};

/// The branches over a gain range: describing function and exact orbits.
#[derive(Debug, Clone, PartialEq)]
pub struct BranchReport {
    /// The plant $G$ (unscaled).
    pub plant: Tf,
    /// The element.
    pub element: Element,
    /// The describing-function branches, folds and critical gain.
    pub df: GainBranches,
    /// The exact orbits at every grid gain (empty when `exact_missing_reason` is set).
    pub exact: Vec<ExactGainPoint>,
    /// The folds of the exact branches.
    pub exact_folds: Vec<ExactFold>,
    /// Why the exact orbits were not computed.
    pub exact_missing_reason: Option<String>,
}

/// The branches of a loop file over `n` geometrically spaced gains from `k1` to `k2`.
///
/// # Errors
/// No `[nonlinearity]`; a gain grid out of range ([`Error::Input`] naming `--gain`); a failed
/// computation.
pub fn branch(file: &LoopFile, k1: f64, k2: f64, n: usize) -> Result<BranchReport> {
    let e = file.require_element("lure branch")?;
    if !(k1.is_finite() && k1 > 0.0 && k2.is_finite() && k2 > k1) {
        return Err(Error::input(format!("--gain: need 0 < K1 < K2, finite (got {k1}, {k2})")));
    }
    if !(2..=MAX_GAINS).contains(&n) {
        return Err(Error::input(format!("--gain: the count {n} must be from 2 to {MAX_GAINS}")));
    }
    let g = &file.plant;
    let df = gain_branches(g, e, k1, k2, n).map_err(forced_error)?;
    let (exact, exact_folds, exact_missing_reason) = lure_orbit::forced::exact_gain_branches(g, e, &df);
    Ok(BranchReport { plant: g.clone(), element: e.clone(), df, exact, exact_folds, exact_missing_reason })
}

impl BranchReport {
    /// The figure `branch.svg`: the cycle amplitude $A$ against $\log_{10}K$, stable cycles
    /// solid, unstable dashed, folds and the critical gain marked, exact orbits as markers.
    pub fn figures(&self) -> Vec<Figure> {
        let pts: Vec<(f64, Vec<PlotSolution>)> = self
            .df
            .df
            .iter()
            .map(|p| (p.gain.log10(), p.cycles.iter().map(|c| (c.amplitude, c.amplitude, c.stable)).collect()))
            .collect();
        let folds: Vec<(f64, f64, f64)> =
            self.df.folds.iter().map(|f| (f.gain.log10(), f.amplitude, f.amplitude)).collect();
        let (st, un) = branch_polylines(&pts, &folds);
        let (sx, sy): (Vec<f64>, Vec<f64>) = st.iter().copied().unzip();
        let (ux, uy): (Vec<f64>, Vec<f64>) = un.iter().copied().unzip();
        let series = [
            Series { label: "describing function, stable".into(), x: &sx, y: &sy, dashed: false },
            Series { label: "describing function, unstable".into(), x: &ux, y: &uy, dashed: true },
        ];
        let mut fig = lure_plot::lines(
            "Limit cycles of the loop K G(s) against the gain K",
            "log₁₀ K",
            "amplitude A at the element's input",
            &series,
        );
        let (k0, k1) = (self.df.df[0].gain.log10(), self.df.df[self.df.df.len() - 1].gain.log10());
        fig.x_range = (k0, k1);
        if fig.y_range.0 > 0.0 || !fig.y_range.0.is_finite() {
            fig.y_range.0 = 0.0;
        }
        // Room above the curves for the legend.
        fig.y_range.1 += 0.3 * (fig.y_range.1 - fig.y_range.0);
        for p in &self.exact {
            for o in &p.orbits {
                let (shape, colour) = if o.stable { (Shape::Disc, "#1e8449") } else { (Shape::Circle, "#d35400") };
                fig.items.push(Item::Marker { at: (p.gain.log10(), o.amplitude), shape, colour, label: None });
                fig.y_range.1 = fig.y_range.1.max(1.04 * o.amplitude);
            }
        }
        if self.exact.iter().any(|p| !p.orbits.is_empty()) {
            fig.items.push(Item::Line {
                points: vec![],
                style: Style { colour: "#1e8449", width: 1.8, dash: None },
                label: Some("exact orbit: stable (disc), unstable (circle)".into()),
            });
        }
        for fo in &self.df.folds {
            fig.items.push(Item::Marker {
                at: (fo.gain.log10(), fo.amplitude),
                shape: Shape::Square,
                colour: "#7d3c98",
                label: Some(format!("fold K = {}", fmt_sig(fo.gain, 5))),
            });
        }
        for fo in &self.exact_folds {
            fig.items.push(Item::Marker {
                at: (fo.gain.log10(), fo.amplitude),
                shape: Shape::Triangle,
                colour: "#1e8449",
                label: Some(format!("exact fold K = {}", fmt_sig(fo.gain, 5))),
            });
        }
        if let Some(kc) = self.df.critical_gain.filter(|k| *k > 0.0 && (k0..=k1).contains(&k.log10())) {
            fig.items.push(Item::Line {
                points: vec![(kc.log10(), fig.y_range.0), (kc.log10(), fig.y_range.1)],
                style: Style { colour: "#8c8c8c", width: 1.0, dash: Some("4 4") },
                label: Some(format!("critical gain {}", fmt_sig(kc, 5))),
            });
        }
        vec![Figure::new("branch.svg", &fig)]
    }
}

#[cfg(feature = "serde")]
impl BranchReport {
    /// The JSON object of `lure branch --json` (CLI.md).
    ///
    /// # Errors
    /// A non-finite number (an internal failure).
    pub fn to_json(&self) -> Result<serde_json::Value> {
        use crate::report::json::{num, obj};
        use serde_json::Value;
        let df = self
            .df
            .df
            .iter()
            .map(|p| {
                let cycles = p
                    .cycles
                    .iter()
                    .map(|c| {
                        Ok(obj(vec![
                            ("amplitude", num(c.amplitude, "a cycle amplitude")?),
                            ("frequency", num(c.frequency, "a cycle frequency")?),
                            ("stable", Value::Bool(c.stable)),
                        ]))
                    })
                    .collect::<Result<Vec<_>>>()?;
                Ok(obj(vec![("gain", num(p.gain, "a gain")?), ("cycles", Value::Array(cycles))]))
            })
            .collect::<Result<Vec<_>>>()?;
        let exact = self
            .exact
            .iter()
            .map(|p| {
                let orbits = p
                    .orbits
                    .iter()
                    .map(|o| {
                        Ok(obj(vec![
                            ("amplitude", num(o.amplitude, "an orbit amplitude")?),
                            ("frequency", num(o.frequency, "an orbit frequency")?),
                            ("stable", Value::Bool(o.stable)),
                        ]))
                    })
                    .collect::<Result<Vec<_>>>()?;
                Ok(obj(vec![("gain", num(p.gain, "a gain")?), ("orbits", Value::Array(orbits))]))
            })
            .collect::<Result<Vec<_>>>()?;
        let mut folds = self
            .df
            .folds
            .iter()
            .map(|fo| {
                Ok(obj(vec![
                    ("gain", num(fo.gain, "a fold gain")?),
                    ("amplitude", num(fo.amplitude, "a fold amplitude")?),
                    ("frequency", num(fo.frequency, "a fold frequency")?),
                    ("source", Value::from("df")),
                ]))
            })
            .collect::<Result<Vec<_>>>()?;
        for fo in &self.exact_folds {
            folds.push(obj(vec![
                ("gain", num(fo.gain, "a fold gain")?),
                ("gain_error", num(fo.gain_error, "a fold bracket")?),
                ("amplitude", num(fo.amplitude, "a fold amplitude")?),
                ("source", Value::from("exact")),
            ]));
        }
        let mut out = vec![
            ("df", Value::Array(df)),
            ("exact", Value::Array(exact)),
            ("folds", Value::Array(folds)),
            (
                "critical_gain",
                match self.df.critical_gain {
                    Some(k) => num(k, "the critical gain")?,
                    None => Value::Null,
                },
            ),
        ];
        if let Some(why) = &self.exact_missing_reason {
            out.push(("exact_missing_reason", Value::from(why.as_str())));
        }
        out.push(("warnings", Value::Array(self.df.warnings.iter().map(|w| Value::from(w.as_str())).collect())));
        Ok(obj(out))
    }
}

impl fmt::Display for BranchReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let d = &self.df;
        let n = d.df.len();
        writeln!(
            f,
            "Limit cycles against the gain: {} before K G(s), G of order {}, K from {} to {} ({n} gains, geometric)",
            self.element.kind().name(),
            self.plant.order(),
            fmt_sig(d.df[0].gain, 6),
            fmt_sig(d.df[n - 1].gain, 6)
        )?;
        match d.critical_gain {
            Some(k) => writeln!(f, "  critical gain (onset of the first predicted cycle): K0 = {}", fmt_sig(k, 9))?,
            None => writeln!(f, "  critical gain: none (no gain K makes K G meet the -1/N(A) locus)")?,
        }
        let exact_at = |k: f64| self.exact.iter().find(|p| p.gain == k);
        writeln!(f, "  {:>12}  describing-function cycles: A (at the element's input), w (rad/s), stability", "K")?;
        for p in &d.df {
            let cyc: Vec<String> = p
                .cycles
                .iter()
                .map(|c| {
                    format!(
                        "A = {}, w = {} {}",
                        fmt_sig(c.amplitude, 6),
                        fmt_sig(c.frequency, 6),
                        if c.stable { "stable" } else { "unstable" }
                    )
                })
                .collect();
            let cyc = if cyc.is_empty() { "none".to_string() } else { cyc.join(" | ") };
            writeln!(f, "  {:>12}  {cyc}", fmt_sig(p.gain, 6))?;
            if let Some(x) = exact_at(p.gain) {
                let orb: Vec<String> = x
                    .orbits
                    .iter()
                    .map(|o| {
                        format!(
                            "A = {}, w = {} {}",
                            fmt_sig(o.amplitude, 6),
                            fmt_sig(o.frequency, 6),
                            if o.stable { "stable" } else { "unstable" }
                        )
                    })
                    .collect();
                if !orb.is_empty() {
                    writeln!(f, "  {:>12}    exact: {}", "", orb.join(" | "))?;
                }
            }
        }
        if d.folds.is_empty() {
            writeln!(f, "  no fold located on the grid (describing function)")?;
        }
        for fo in &d.folds {
            writeln!(
                f,
                "  fold (describing function): K = {}, A = {}, w = {} rad/s: two cycles, one stable and one unstable, are born or die together",
                fmt_sig(fo.gain, 9),
                fmt_sig(fo.amplitude, 6),
                fmt_sig(fo.frequency, 6)
            )?;
        }
        for fo in &self.exact_folds {
            writeln!(
                f,
                "  fold (exact orbits): K = {} ± {:.1e}, amplitude {}",
                fmt_sig(fo.gain, 9),
                fo.gain_error,
                fmt_sig(fo.amplitude, 6)
            )?;
        }
        if let Some(why) = &self.exact_missing_reason {
            writeln!(f, "  exact orbits: not computed ({why})")?;
        }
        for w in &d.warnings {
            writeln!(f, "  warning: {w}")?;
        }
        Ok(())
    }
}
