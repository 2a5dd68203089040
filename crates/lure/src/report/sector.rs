//! `lure sector`: absolute stability by the circle and Popov criteria, and the Hurwitz sector.

use crate::error::{Error, Result};
use crate::io::LoopFile;
use crate::report::Figure;
use lure_lti::Tf;
use lure_nonlinearities::{Classified, Nonlinearity, StaticNonlinearity};
use lure_sector::{analyse, SectorBounds, SectorPlant, SectorReport};
use std::fmt;

fn fmt_k(k: f64) -> String {
    if k.is_infinite() {
        "inf".into()
    } else {
        format!("{k:.9}")
    }
}

/// An interval end for JSON: infinite ends are `null`.
#[cfg(feature = "serde")]
fn end(k: f64, what: &str) -> Result<serde_json::Value> {
    if k.is_infinite() {
        Ok(serde_json::Value::Null)
    } else {
        crate::report::json::num(k, what)
    }
}

fn fmt_end(k: f64) -> String {
    if k == f64::NEG_INFINITY {
        "-inf".into()
    } else {
        fmt_k(k)
    }
}

#[cfg(feature = "serde")]
fn falsified(k: Option<f64>) -> Result<serde_json::Value> {
    match k {
        Some(k) => crate::report::json::num(k, "falsified_by"),
        None => Ok(serde_json::Value::Null),
    }
}

/// The circle and Popov verdicts for a sector $[k_1, k_2]$ and the Hurwitz sector of the plant.
#[derive(Debug, Clone, PartialEq)]
pub struct SectorCriteriaReport {
    /// The plant.
    pub plant: Tf,
    /// $k_1$.
    pub k1: f64,
    /// $k_2$ (may be infinite).
    pub k2: f64,
    /// The verdicts (each checked against the stabilising gains).
    pub report: SectorReport,
}

/// Absolute stability of a loop file's plant for the sector `sector` ($k_1, k_2$), default the
/// element's own. The plant is analysed in factored form when the file gives its poles.
///
/// # Errors
/// No sector (no element, or one with memory, and no `sector`), a bad sector, or a failed
/// computation.
pub fn absolute_stability(file: &LoopFile, sector: Option<(f64, f64)>) -> Result<SectorCriteriaReport> {
    let g = &file.plant;
    let (k1, k2) = match (sector, &file.element) {
        (Some(s), _) => s,
        // The type split: only a memoryless element has a sector.
        (None, Some(el)) => match el.clone().classify() {
            Classified::Memoryless(m) => {
                let s = m.sector();
                (s.k1, s.k2)
            }
            Classified::WithMemory(w) => {
                return Err(Error::input(format!(
                    "nonlinearity: a {} element has memory and no sector; the circle and Popov criteria need a memoryless element (give --sector K1,K2)",
                    w.element().kind().name()
                )))
            }
        },
        (None, None) => return Err(Error::input("no [nonlinearity] table and no --sector K1,K2: the sector is unknown")),
    };
    let s = SectorBounds::new(k1, k2).map_err(|err| Error::input(format!("--{err}")))?;
    let bad = |e: lure_sector::SectorError| Error::input(format!("plant: {e}"));
    let sp = match (&file.factors, g.is_rational()) {
        (Some(fa), true) => SectorPlant::from_zpk(&fa.zeros, &fa.poles, fa.gain).map_err(bad)?,
        _ => SectorPlant::from_tf(g).map_err(bad)?,
    };
    let report = analyse(&sp, s).map_err(Error::internal)?;
    Ok(SectorCriteriaReport { plant: g.clone(), k1, k2, report })
}

impl SectorCriteriaReport {
    /// The figures: `circle.svg`, and `popov.svg` when the Popov criterion applies.
    ///
    /// # Errors
    /// A sector or Popov parameter the figures cannot show (not expected: the sector was
    /// validated when the report was made).
    pub fn figures(&self) -> Result<Vec<Figure>> {
        let (g, k1, k2, p) = (&self.plant, self.k1, self.k2, &self.report.popov);
        let plot = |e: lure_plot::PlotError| Error::internal(format!("figure: {e}"));
        let mut out = vec![Figure::new("circle.svg", &lure_plot::circle_plot(g, k1, k2).map_err(plot)?)];
        let k = if k2.is_finite() {
            k2 - k1
        } else if p.max_k2.is_finite() && p.max_k2 > k1 {
            p.max_k2 - k1
        } else {
            1e3
        };
        if p.applicable && k > 0.0 {
            out.push(Figure::new("popov.svg", &lure_plot::popov_plot(g, p.q.unwrap_or(p.q_best), k).map_err(plot)?));
        }
        Ok(out)
    }

    /// The JSON object of `lure sector --json`.
    ///
    /// # Errors
    /// A non-finite number (an internal failure).
    #[cfg(feature = "serde")]
    pub fn to_json(&self) -> Result<serde_json::Value> {
        use crate::report::json::{num, num_or_unbounded, obj};
        use serde_json::Value;
        let (k1, k2) = (self.k1, self.k2);
        let (c, p, h) = (&self.report.circle, &self.report.popov, &self.report.hurwitz);
        let interval = match h.interval {
            Some(i) => obj(vec![("k1", end(i.k1, "hurwitz_sector.k1")?), ("k2", end(i.k2, "hurwitz_sector.k2")?)]),
            None => Value::Null,
        };
        let mut gains = Vec::new();
        for i in &h.stabilising {
            gains.push(obj(vec![
                ("k1", end(i.k1, "stabilising_gains.k1")?),
                ("k2", end(i.k2, "stabilising_gains.k2")?),
            ]));
        }
        Ok(obj(vec![
            ("sector", obj(vec![("k1", num(k1, "k1")?), ("k2", num_or_unbounded(k2, "k2")?)])),
            (
                "circle",
                obj(vec![
                    ("applicable", Value::Bool(c.applicable)),
                    ("proved", Value::Bool(c.proved)),
                    ("max_k2", num_or_unbounded(c.max_k2, "the circle max_k2")?),
                    ("decided", Value::Bool(c.decided)),
                    ("falsified_by", falsified(c.falsified_by)?),
                    ("note", Value::from(c.note.as_str())),
                ]),
            ),
            (
                "popov",
                obj(vec![
                    ("applicable", Value::Bool(p.applicable)),
                    ("proved", Value::Bool(p.proved)),
                    (
                        "q",
                        match p.q {
                            Some(q) => num(q, "q")?,
                            None => Value::Null,
                        },
                    ),
                    ("max_k2", num_or_unbounded(p.max_k2, "the Popov max_k2")?),
                    ("decided", Value::Bool(p.decided)),
                    ("falsified_by", falsified(p.falsified_by)?),
                    ("note", Value::from(p.note.as_str())),
                ]),
            ),
            ("hurwitz_k", num_or_unbounded(h.k, "the Hurwitz sector")?),
            ("hurwitz_sector", interval),
            ("plant_hurwitz", h.plant_hurwitz.map_or(Value::Null, Value::Bool)),
            ("stabilising_gains", Value::Array(gains)),
            ("hurwitz_resolved", Value::Bool(h.resolved)),
            ("hurwitz_note", Value::from(h.note.as_str())),
        ]))
    }
}

impl fmt::Display for SectorCriteriaReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        macro_rules! writeln {
            ($($t:tt)*) => { std::writeln!($($t)*)? };
        }
        let (k1, k2) = (self.k1, self.k2);
        let (c, p, h) = (&self.report.circle, &self.report.popov, &self.report.hurwitz);
        writeln!(f, "Absolute stability for every memoryless nonlinearity in [{}, {}]", fmt_k(k1), fmt_k(k2));
        let verdict = |applicable: bool, proved: bool, decided: bool, falsified: bool| {
            if falsified {
                "verdict withheld"
            } else if !decided {
                "not decided"
            } else if !applicable {
                "not applicable"
            } else if proved {
                "PROVED"
            } else {
                "not proved"
            }
        };
        if c.applicable && c.decided && c.falsified_by.is_none() {
            writeln!(
                f,
                "  circle criterion: {} (proves k2 < {} for k1 = {})",
                verdict(c.applicable, c.proved, c.decided, false),
                fmt_k(c.max_k2),
                fmt_k(k1)
            );
        } else {
            writeln!(f, "  circle criterion: {}", verdict(c.applicable, c.proved, c.decided, c.falsified_by.is_some()));
        }
        if !c.note.is_empty() {
            writeln!(f, "    {}", c.note);
        }
        if p.applicable && p.decided && p.falsified_by.is_none() {
            writeln!(
                f,
                "  Popov criterion:  {} (proves k2 < {}{})",
                verdict(p.applicable, p.proved, p.decided, false),
                fmt_k(p.max_k2),
                p.q.map(|q| format!(", with q = {q:.6e} s")).unwrap_or_default()
            );
        } else {
            writeln!(f, "  Popov criterion:  {}", verdict(p.applicable, p.proved, p.decided, p.falsified_by.is_some()));
        }
        if !p.note.is_empty() {
            writeln!(f, "    {}", p.note);
        }
        writeln!(f, "  Hurwitz sector (every constant gain in (0, k) stabilises): k = {}", fmt_k(h.k));
        match (h.interval, h.plant_hurwitz) {
        (Some(i), Some(true)) => {
            writeln!(f,
                "    every constant gain in ({}, {}) stabilises (the interval containing 0)",
                fmt_end(i.k1),
                fmt_end(i.k2)
            )
        }
        (Some(i), Some(false)) => writeln!(f,
            "    every constant gain in ({}, {}) stabilises; G is not Hurwitz, so 0 itself does not",
            fmt_end(i.k1),
            fmt_end(i.k2)
        ),
        (Some(i), None) => writeln!(f,
            "    every constant gain in ({}, {}) stabilises; whether 0 itself does (G Hurwitz) is not decidable in double precision",
            fmt_end(i.k1),
            fmt_end(i.k2)
        ),
        (None, _) => {
            let all: Vec<String> =
                h.stabilising.iter().map(|i| format!("({}, {})", fmt_end(i.k1), fmt_end(i.k2))).collect();
            if all.is_empty() {
                writeln!(f, "    no constant gain near 0 stabilises, and no stabilising gain was found");
            } else {
                writeln!(f, "    no constant gain near 0 stabilises; the stabilising gains are {}", all.join(", "));
            }
        }
    }
        if !h.note.is_empty() {
            writeln!(f, "    {}", h.note);
        }
        Ok(())
    }
}
