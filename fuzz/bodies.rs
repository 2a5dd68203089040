//! The bodies of the fuzz targets, shared with the regression test that replays every saved
//! finding (`tests/tests/fuzz_regressions.rs`). Each panics only on a broken invariant.
//!
//! The files are read by `lure::io`, the readers of the command line.

use lure::io as input;

/// A loop file through the reader of `lure::io` and then the whole `analyze` pipeline (prediction,
/// exact orbits, circle and Popov criteria, Hurwitz sector) and a short simulation.
pub fn loop_file(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(doc) = input::parse_toml(text, "fuzz") else { return };
    let Ok(lp) = input::loop_doc(&doc) else { return };
    let (g, e) = (lp.plant, lp.element);
    let _ = lure_sector::hurwitz_sector(&g);
    let Some(e) = e else { return };
    let lp = lure::Loop::new(g.clone(), e.clone());
    if let Ok(r) = lp.report() {
        for lc in r.cycles.iter().map(|c| &c.predicted) {
            assert!(lc.amplitude.is_finite() && lc.frequency.is_finite());
        }
    }
    let opts = lure::sim::SimOptions { t_end: 5.0, ..Default::default() };
    let _ = lure::sim::simulate(&g, &e, &opts);
}

/// A planar-system file through the reader of `lure::io`, then equilibria and a small portrait.
pub fn system_file(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(doc) = input::parse_toml(text, "fuzz") else { return };
    let Ok(sf) = input::system_doc(doc) else { return };
    if let Ok(eq) = lure_phaseplane::equilibria(&sf.system, &sf.window) {
        for p in &eq.points {
            assert!(p.x[0].is_finite() && p.x[1].is_finite());
        }
    }
    let opts = lure_phaseplane::PortraitOptions { trajectories: 6, ..Default::default() };
    if let Ok(p) = lure_phaseplane::portrait(&sf.system, &sf.window, &opts) {
        for c in &p.limit_cycles {
            assert!(c.period > 0.0 && c.multiplier > 0.0, "{c:?}");
        }
    }
}

/// The inline element parser, then the element's describing function and characteristic.
pub fn element_inline(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(e) = lure_nonlinearities::Element::from_inline(text) else { return };
    let _ = e.sector();
    for x in [-3.0, -0.5, 0.0, 1e-9, 0.7, 2.0, 1e6] {
        let _ = e.characteristic(x);
    }
    let amps = [1e-6, 0.1, 0.5, 1.0, 2.5, 10.0, 1e4];
    for m in [lure_descfn::Method::Numeric, lure_descfn::default_method(&e)] {
        if let Ok(v) = lure_descfn::sweep(&e, &amps, m) {
            for n in v {
                assert!(n.re.is_finite() && n.im.is_finite(), "{text}: N = {n}");
            }
        }
    }
}

/// Expression parsing, evaluation (plain and interval), symbolic derivatives and the printed
/// form, which must parse back to the same values.
pub fn expression(data: &[u8]) {
    use lure_expr::{Function, Interval};
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(f) = Function::parse(text, &["x1", "x2", "t"]) else { return };
    let back = Function::parse(&f.to_string(), &["x1", "x2", "t"])
        .unwrap_or_else(|e| panic!("{text:?} printed as {f} does not parse: {e}"));
    for p in &[[0.3, -1.2, 0.0], [0.0, 0.0, 0.0], [1e3, -1e-3, 2.0]] {
        let (v, w) = (f.eval(p), back.eval(p));
        assert!(
            v.to_bits() == w.to_bits() || (v - w).abs() <= 1e-9 * v.abs().max(1.0) || (v.is_nan() && w.is_nan()),
            "{text:?} printed as {f}: {v} vs {w}"
        );
        for i in 0..3 {
            let _ = f.derivative(i).eval(p);
        }
        let iv =
            [Interval::new(p[0] - 0.1, p[0] + 0.1), Interval::new(p[1] - 0.1, p[1] + 0.1), Interval::new(p[2], p[2])];
        let r = f.expr().eval_interval(&iv);
        if v.is_finite() && r.lo.is_finite() && r.hi.is_finite() {
            assert!(r.lo <= v && v <= r.hi, "{text:?}: {v} outside [{}, {}]", r.lo, r.hi);
        }
    }
}

/// The real Schur form of a matrix built from the bytes (order from the first byte, entries
/// as little-endian doubles, non-finite ones replaced by powers of two from the byte): it must
/// converge, and $A = UTU^T$ with $U$ orthogonal and $T$ quasi-triangular in standard form,
/// checked at unit scale.
pub fn schur(data: &[u8]) {
    use lure_lti::schur::RealSchur;
    use nalgebra::DMatrix;
    let Some((&first, rest)) = data.split_first() else { return };
    let n = 1 + (first as usize % 48);
    let mut vals = rest.chunks_exact(8).map(|c| {
        let v = f64::from_le_bytes(c.try_into().unwrap_or([0; 8]));
        if v.is_finite() {
            v
        } else {
            2f64.powi(i32::from(c[0] % 64) - 32)
        }
    });
    let a = DMatrix::from_fn(n, n, |_, _| vals.next().unwrap_or(0.0));
    let s = match RealSchur::new(&a) {
        Ok(s) => s,
        // Entries near the largest double: T (whose norm is A's) may not be representable.
        Err(lure_lti::schur::SchurError::Overflow { .. }) if a.iter().any(|v| v.abs() > 1e300) => return,
        Err(e) => panic!("{n}x{n}: {e}"),
    };
    let amax = a.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    // A power of two in two factors (one alone overflows for subnormal entries).
    let e = if amax > 0.0 { -(amax.log2().round() as i32) } else { 0 };
    let (k1, k2) = (2f64.powi(e / 2), 2f64.powi(e - e / 2));
    let (a1, t1) = (&a * k1 * k2, &s.t * k1 * k2);
    let back = (&s.u * &t1 * s.u.transpose() - &a1).norm() / a1.norm().max(f64::MIN_POSITIVE);
    let orth = (s.u.transpose() * &s.u - DMatrix::identity(n, n)).norm();
    // T of a matrix of subnormal entries is itself subnormal: representable only to 2^-1074.
    let floor = (n * n) as f64 * 2f64.powi(-1074) * k1 * k2 / a1.norm().max(f64::MIN_POSITIVE);
    assert!(
        back <= 1e-13 * n as f64 + floor && orth <= 1e-13 * n as f64,
        "{n}x{n}: backward {back:e}, orthogonality {orth:e}"
    );
    for j in 0..n {
        for i in j + 2..n {
            assert_eq!(s.t[(i, j)], 0.0, "T[{i},{j}]");
        }
        if j + 1 < n && s.t[(j + 1, j)] != 0.0 {
            // (Signs, not the product b c, which underflows for tiny blocks.)
            let (b, c) = (s.t[(j, j + 1)], s.t[(j + 1, j)]);
            assert!(s.t[(j, j)] == s.t[(j + 1, j + 1)] && b != 0.0 && b.signum() != c.signum(), "block at {j}");
        }
    }
}
