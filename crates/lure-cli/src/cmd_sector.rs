//! `lure sector`.

use crate::fail::{Failure, Outcome};
use crate::input;
use crate::json::{num, num_or_unbounded, obj, print};
use lure_sector::{circle, hurwitz_sector, popov, SectorBounds};
use serde_json::Value;
use std::path::Path;

fn parse_sector(text: &str) -> Outcome<(f64, f64)> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 2 {
        return Err(Failure::input(format!("--sector must be K1,K2 (got `{text}`)")));
    }
    let p = |s: &str, name: &str| -> Outcome<f64> {
        match s {
            "inf" | "+inf" | "infinity" => Ok(f64::INFINITY),
            _ => s.parse::<f64>().map_err(|_| Failure::input(format!("--sector: {name} `{s}` is not a number"))),
        }
    };
    Ok((p(parts[0], "K1")?, p(parts[1], "K2")?))
}

fn fmt_k(k: f64) -> String {
    if k.is_infinite() {
        "inf".into()
    } else {
        format!("{k:.9}")
    }
}

/// Runs `lure sector`.
pub fn run(file: &Path, sector: Option<&str>, as_json: bool, plot: Option<&Path>) -> Outcome<()> {
    let (g, e) = input::read_loop(file)?;
    let (k1, k2) = match (sector, &e) {
        (Some(s), _) => parse_sector(s)?,
        (None, Some(el)) => match el.sector() {
            Some(s) => (s.k1, s.k2),
            None => {
                return Err(Failure::input(format!(
                    "nonlinearity: a {} element has memory and no sector; the circle and Popov criteria need a memoryless element (give --sector K1,K2)",
                    el.kind().name()
                )))
            }
        },
        (None, None) => return Err(Failure::input("no [nonlinearity] table and no --sector K1,K2: the sector is unknown")),
    };
    let s = SectorBounds::new(k1, k2).map_err(|err| Failure::input(format!("--{err}")))?;
    let internal = |err: lure_sector::SectorError| Failure::internal(err.to_string());
    let c = circle(&g, s).map_err(internal)?;
    let p = popov(&g, s).map_err(internal)?;
    let h = hurwitz_sector(&g).map_err(internal)?;
    if let Some(dir) = plot {
        crate::plot::dir(dir)?;
        crate::plot::write(&dir.join("circle.svg"), &lure_plot::circle_plot(&g, k1, k2).to_svg())?;
        let k = if k2.is_finite() {
            k2 - k1
        } else if p.max_k2.is_finite() {
            p.max_k2 - k1
        } else {
            1e3
        };
        if p.applicable && k > 0.0 {
            crate::plot::write(
                &dir.join("popov.svg"),
                &lure_plot::popov_plot(&g, p.q.unwrap_or(p.q_best), k).to_svg(),
            )?;
        }
    }
    if as_json {
        print(&obj(vec![
            ("sector", obj(vec![("k1", num(k1, "k1")?), ("k2", num_or_unbounded(k2, "k2")?)])),
            (
                "circle",
                obj(vec![
                    ("applicable", Value::Bool(c.applicable)),
                    ("proved", Value::Bool(c.proved)),
                    ("max_k2", num_or_unbounded(c.max_k2, "the circle max_k2")?),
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
                    ("note", Value::from(p.note.as_str())),
                ]),
            ),
            ("hurwitz_k", num_or_unbounded(h, "the Hurwitz sector")?),
        ]));
        return Ok(());
    }
    println!("Absolute stability for every memoryless nonlinearity in [{}, {}]", fmt_k(k1), fmt_k(k2));
    let verdict = |applicable: bool, proved: bool| {
        if !applicable {
            "not applicable"
        } else if proved {
            "PROVED"
        } else {
            "not proved"
        }
    };
    println!(
        "  circle criterion: {} (proves k2 < {} for k1 = {})",
        verdict(c.applicable, c.proved),
        fmt_k(c.max_k2),
        fmt_k(k1)
    );
    if !c.note.is_empty() {
        println!("    {}", c.note);
    }
    if p.applicable {
        println!(
            "  Popov criterion:  {} (proves k2 < {}{})",
            verdict(p.applicable, p.proved),
            fmt_k(p.max_k2),
            p.q.map(|q| format!(", with q = {q:.6}")).unwrap_or_default()
        );
    } else {
        println!("  Popov criterion:  not applicable");
    }
    if !p.note.is_empty() {
        println!("    {}", p.note);
    }
    println!("  Hurwitz sector (every constant gain in (0, k) stabilises): k = {}", fmt_k(h));
    Ok(())
}
