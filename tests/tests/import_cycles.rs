//! The module graph of each crate: an edge from file `a` to file `b` when `a` names
//! `crate::b` (or an item `lib.rs` re-exports from `b`) outside comments and unit tests. No
//! strongly connected component may span more than two files (two files that call each other,
//! such as a simulation and its dead-time variant, are allowed).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let p = entry.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The identifiers that follow `crate::` in `text`.
fn crate_refs(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find("crate::") {
        rest = &rest[i + 7..];
        let id: String = rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
        if !id.is_empty() {
            out.push(id);
        }
    }
    out
}

/// The import graph of one crate's `src`: module name (path below `src`, `::`-joined) → targets.
fn graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let module = |p: &Path| {
        let rel = p.strip_prefix(src).unwrap().with_extension("");
        let m = rel.to_string_lossy().replace('/', "::");
        m.strip_suffix("::mod").map(str::to_string).unwrap_or(m)
    };
    // Top-level modules only: a reference `crate::a::b` counts as one to `a`.
    let top = |m: &str| m.split("::").next().unwrap().to_string();
    let mods: BTreeSet<String> = files.iter().map(|p| top(&module(p))).filter(|m| m != "lib").collect();
    let mut reexports = BTreeMap::new();
    if let Ok(lib) = std::fs::read_to_string(src.join("lib.rs")) {
        for line in lib.lines().filter(|l| l.trim_start().starts_with("pub use ")) {
            let body = line.trim_start().trim_start_matches("pub use ");
            let Some((m, items)) = body.split_once("::") else { continue };
            for item in items.split(|c: char| !(c.is_alphanumeric() || c == '_')).filter(|s| !s.is_empty()) {
                reexports.insert(item.to_string(), m.to_string());
            }
        }
    }
    let mut g: BTreeMap<String, BTreeSet<String>> = mods.iter().map(|m| (m.clone(), BTreeSet::new())).collect();
    for p in &files {
        let m = top(&module(p));
        if m == "lib" {
            continue;
        }
        let text = std::fs::read_to_string(p).unwrap();
        let code = text.split("#[cfg(test)]").next().unwrap();
        let code: String = code.lines().filter(|l| !l.trim_start().starts_with("//")).collect::<Vec<_>>().join("\n");
        for r in crate_refs(&code) {
            let target = if mods.contains(&r) { Some(r) } else { reexports.get(&r).cloned() };
            if let Some(t) = target.filter(|t| *t != m && mods.contains(t)) {
                g.get_mut(&m).unwrap().insert(t);
            }
        }
    }
    g
}

/// The strongly connected components (Tarjan).
fn components(g: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    struct State<'a> {
        g: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on: BTreeSet<&'a str>,
        out: Vec<Vec<String>>,
    }
    fn visit<'a>(s: &mut State<'a>, v: &'a str) {
        let k = s.index.len();
        s.index.insert(v, k);
        s.low.insert(v, k);
        s.stack.push(v);
        s.on.insert(v);
        for w in &s.g[v] {
            let w = w.as_str();
            if !s.index.contains_key(w) {
                visit(s, w);
                let l = s.low[v].min(s.low[w]);
                s.low.insert(v, l);
            } else if s.on.contains(w) {
                let l = s.low[v].min(s.index[w]);
                s.low.insert(v, l);
            }
        }
        if s.low[v] == s.index[v] {
            let mut comp = Vec::new();
            while let Some(w) = s.stack.pop() {
                s.on.remove(w);
                comp.push(w.to_string());
                if w == v {
                    break;
                }
            }
            s.out.push(comp);
        }
    }
    let mut s = State {
        g,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        out: Vec::new(),
    };
    for v in g.keys() {
        if !s.index.contains_key(v.as_str()) {
            visit(&mut s, v);
        }
    }
    s.out
}

#[test]
fn the_detector_finds_a_three_file_cycle() {
    let g: BTreeMap<String, BTreeSet<String>> = [("a", "b"), ("b", "c"), ("c", "a"), ("d", "a")]
        .iter()
        .map(|(x, y)| (x.to_string(), [y.to_string()].into_iter().collect()))
        .collect();
    let big: Vec<_> = components(&g).into_iter().filter(|c| c.len() > 2).collect();
    assert_eq!(big.len(), 1);
    assert_eq!(crate_refs("use crate::error::X; crate::poly::ldexp(1.0)"), ["error", "poly"]);
}

#[test]
fn no_import_cycle_spans_more_than_two_files() {
    let crates = Path::new(env!("CARGO_MANIFEST_DIR")).join("../crates");
    let mut offences = Vec::new();
    let mut n = 0;
    for entry in std::fs::read_dir(&crates).unwrap() {
        let src = entry.unwrap().path().join("src");
        if !src.is_dir() {
            continue;
        }
        n += 1;
        for c in components(&graph(&src)) {
            if c.len() > 2 {
                offences.push(format!("{}: {}", src.display(), c.join(", ")));
            }
        }
    }
    assert!(n >= 16, "only {n} crates found");
    assert!(offences.is_empty(), "import cycles through more than two files:\n{}", offences.join("\n"));
}
