//! `lure sector`.

use crate::fail::{Failure, Outcome};
use crate::input;
use crate::json::{num, num_or_unbounded, obj, print};
use lure_sector::{analyse, SectorBounds, SectorPlant};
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

/// An interval end for JSON: infinite ends are `null`.
fn end(k: f64, what: &str) -> Outcome<Value> {
    if k.is_infinite() {
        Ok(Value::Null)
    } else {
        num(k, what)
    }
}

fn fmt_end(k: f64) -> String {
    if k == f64::NEG_INFINITY {
        "-inf".into()
    } else {
        fmt_k(k)
    }
}

/// The plant as the sector analysis should see it: factored when the file gives poles.
fn sector_plant(doc: &toml::Table, g: &lure_lti::Tf) -> Outcome<SectorPlant> {
    let bad = |e: lure_sector::SectorError| Failure::input(format!("plant: {e}"));
    let plant = input::section(doc, "plant")?;
    if let Some(t) = plant {
        if let (Some(p), true) = (t.get("poles"), g.is_rational()) {
            let zeros = match t.get("zeros") {
                Some(z) => input::roots_list(z, "plant.zeros")?,
                None => Vec::new(),
            };
            let gain = match t.get("gain") {
                Some(k) => input::number(k, "plant.gain")?,
                None => 1.0,
            };
            let poles = input::roots_list(p, "plant.poles")?;
            return SectorPlant::from_zpk(&zeros, &poles, gain).map_err(bad);
        }
    }
    SectorPlant::from_tf(g).map_err(bad)
}

fn falsified(k: Option<f64>) -> Outcome<Value> {
    match k {
        Some(k) => num(k, "falsified_by"),
        None => Ok(Value::Null),
    }
}

/// Runs `lure sector`.
pub fn run(file: &Path, sector: Option<&str>, as_json: bool, plot: Option<&Path>) -> Outcome<()> {
    let doc = input::read_toml(file)?;
    let (g, e) = input::loop_doc(&doc)?;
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
    let sp = sector_plant(&doc, &g)?;
    let internal = |err: lure_sector::SectorError| Failure::internal(err.to_string());
    let r = analyse(&sp, s).map_err(internal)?;
    let (c, p, h) = (&r.circle, &r.popov, &r.hurwitz);
    if let Some(dir) = plot {
        crate::plot::dir(dir)?;
        crate::plot::write(&dir.join("circle.svg"), &lure_plot::circle_plot(&g, k1, k2).to_svg())?;
        let k = if k2.is_finite() {
            k2 - k1
        } else if p.max_k2.is_finite() && p.max_k2 > k1 {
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
        print(&obj(vec![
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
        ]));
        return Ok(());
    }
    println!("Absolute stability for every memoryless nonlinearity in [{}, {}]", fmt_k(k1), fmt_k(k2));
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
        println!(
            "  circle criterion: {} (proves k2 < {} for k1 = {})",
            verdict(c.applicable, c.proved, c.decided, false),
            fmt_k(c.max_k2),
            fmt_k(k1)
        );
    } else {
        println!("  circle criterion: {}", verdict(c.applicable, c.proved, c.decided, c.falsified_by.is_some()));
    }
    if !c.note.is_empty() {
        println!("    {}", c.note);
    }
    if p.applicable && p.decided && p.falsified_by.is_none() {
        println!(
            "  Popov criterion:  {} (proves k2 < {}{})",
            verdict(p.applicable, p.proved, p.decided, false),
            fmt_k(p.max_k2),
            p.q.map(|q| format!(", with q = {q:.6e} s")).unwrap_or_default()
        );
    } else {
        println!("  Popov criterion:  {}", verdict(p.applicable, p.proved, p.decided, p.falsified_by.is_some()));
    }
    if !p.note.is_empty() {
        println!("    {}", p.note);
    }
    println!("  Hurwitz sector (every constant gain in (0, k) stabilises): k = {}", fmt_k(h.k));
    match (h.interval, h.plant_hurwitz) {
        (Some(i), Some(true)) => {
            println!(
                "    every constant gain in ({}, {}) stabilises (the interval containing 0)",
                fmt_end(i.k1),
                fmt_end(i.k2)
            )
        }
        (Some(i), Some(false)) => println!(
            "    every constant gain in ({}, {}) stabilises; G is not Hurwitz, so 0 itself does not",
            fmt_end(i.k1),
            fmt_end(i.k2)
        ),
        (Some(i), None) => println!(
            "    every constant gain in ({}, {}) stabilises; whether 0 itself does (G Hurwitz) is not decidable in double precision",
            fmt_end(i.k1),
            fmt_end(i.k2)
        ),
        (None, _) => {
            let all: Vec<String> =
                h.stabilising.iter().map(|i| format!("({}, {})", fmt_end(i.k1), fmt_end(i.k2))).collect();
            if all.is_empty() {
                println!("    no constant gain near 0 stabilises, and no stabilising gain was found");
            } else {
                println!("    no constant gain near 0 stabilises; the stabilising gains are {}", all.join(", "));
            }
        }
    }
    if !h.note.is_empty() {
        println!("    {}", h.note);
    }
    Ok(())
}
