//! Fuzz bodies for the public API of each library crate: every call is built from the bytes
//! (numbers anywhere in the range of doubles, NaN and infinities included, sizes and choices
//! from single bytes). Each body panics only on a broken contract: a panic inside the library,
//! or an `Ok` result carrying a non-finite number. Errors are the expected answer to bad input.
//!
//! Shared with the regression test that replays every saved finding
//! (`tests/tests/fuzz_regressions.rs`).

use num_complex::Complex64;

/// A cursor over the fuzzer's bytes; past the end every read gives zero.
pub struct Bytes<'a> {
    data: &'a [u8],
    at: usize,
}

impl<'a> Bytes<'a> {
    /// A cursor at the start of `data`.
    pub fn new(data: &'a [u8]) -> Self {
        Bytes { data, at: 0 }
    }

    /// One byte.
    pub fn byte(&mut self) -> u8 {
        let b = self.data.get(self.at).copied().unwrap_or(0);
        self.at += 1;
        b
    }

    /// A number below `n` (n ≥ 1).
    pub fn below(&mut self, n: usize) -> usize {
        self.byte() as usize % n.max(1)
    }

    /// Any double: one byte picks a class (raw bits, small integer, power of ten, or a special
    /// value), so that both the edges and the ordinary values are reached.
    pub fn f64(&mut self) -> f64 {
        match self.byte() % 8 {
            0 => {
                let mut b = [0u8; 8];
                for x in &mut b {
                    *x = self.byte();
                }
                f64::from_le_bytes(b)
            }
            1 => f64::from(self.byte() as i8) / 8.0,
            2 => {
                let e = i32::from(self.byte() as i8) * 3;
                let s = if self.byte().is_multiple_of(2) { 1.0 } else { -1.0 };
                s * 10f64.powi(e)
            }
            3 => [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0, -0.0, f64::MIN_POSITIVE, f64::MAX, 5e-324]
                [self.below(8)],
            _ => f64::from(self.byte()) / 32.0 + 0.125,
        }
    }

    /// A vector of `1..=max` doubles.
    pub fn vec(&mut self, max: usize) -> Vec<f64> {
        let n = 1 + self.below(max);
        (0..n).map(|_| self.f64()).collect()
    }
}

/// Asserts that an `Ok` value's numbers are finite.
fn finite(what: &str, v: f64) {
    assert!(v.is_finite(), "{what} = {v}");
}

fn finite_c(what: &str, z: Complex64) {
    assert!(z.re.is_finite() && z.im.is_finite(), "{what} = {z}");
}

/// A transfer function from the bytes (order ≤ 8, possibly with a dead time).
pub fn plant(b: &mut Bytes<'_>) -> Option<lure_lti::Tf> {
    let num = b.vec(4);
    let den = b.vec(8);
    let g = lure_lti::Tf::new(&num, &den).ok()?;
    if b.byte().is_multiple_of(4) {
        g.with_delay(b.f64()).ok()
    } else {
        Some(g)
    }
}

/// An element of the catalogue from the bytes.
pub fn element(b: &mut Bytes<'_>) -> Option<lure_nonlinearities::Element> {
    use lure_nonlinearities::Element;
    let (p, q, r) = (b.f64(), b.f64(), b.f64());
    match b.below(10) {
        0 => Element::saturation(p, q),
        1 => Element::deadzone(p, q),
        2 => Element::relay(p, q, r),
        3 => Element::backlash(p, q),
        4 => Element::coulomb(p, q),
        5 => Element::quantizer(p),
        6 => Element::square_law(p),
        7 => Element::cubic(p),
        8 => Element::custom(["sat(x)", "x^3 - x", "sgn(x) + 0.1*x", "abs(x)*x", "x/(1+x^2)"][b.below(5)]),
        _ => Element::from_inline(&String::from_utf8_lossy(&[b.byte(), b.byte(), b.byte(), b.byte()])),
    }
    .ok()
}

/// lure-lti: construction, evaluation, poles and zeros with their error bounds, stability,
/// real-axis crossings, state space, polynomial roots.
pub fn api_lti(data: &[u8]) {
    let mut b = Bytes::new(data);
    let Some(g) = plant(&mut b) else { return };
    let w = b.f64();
    if w.is_finite() && w.abs() < 1e150 {
        let _ = g.freq(w);
        let _ = g.freq_derivative(w);
    }
    if let Ok(p) = g.poles() {
        for z in &p {
            finite_c("pole", *z);
        }
    }
    let _ = g.zeros();
    let _ = g.pole_error_bounds();
    let _ = g.is_hurwitz();
    let _ = g.rhp_poles();
    let _ = g.frequency_scale();
    let _ = g.lowest_frequency_scale();
    let _ = g.to_state_space();
    let _ = g.characteristic(b.f64()).roots();
    if let Ok(c) = g.default_max_frequency() {
        if let Ok(x) = g.real_axis_crossings(c) {
            for c in x.negative_real() {
                finite("crossing frequency", c.frequency);
            }
        }
    }
    let m = b.f64();
    if m.is_finite() {
        let _ = g.real_axis_crossings(m);
    }
}

/// lure-nonlinearities: constructors, characteristic, sector, memory states and their guards.
pub fn api_nonlinearities(data: &[u8]) {
    let mut b = Bytes::new(data);
    let Some(e) = element(&mut b) else { return };
    let _ = e.sector();
    let _ = e.scale();
    let _ = e.threshold();
    let a = b.f64();
    let _ = e.breakpoints(a);
    for _ in 0..4 {
        let x = b.f64();
        let _ = e.characteristic(x);
        let _ = e.eval(x);
    }
    if let Ok(mut s) = e.try_initial_state(b.f64()) {
        for _ in 0..6 {
            let x = b.f64();
            let y = e.output(&s, x);
            if x.is_finite() {
                assert!(!y.is_nan(), "output at {x} is NaN");
            }
            let _ = e.guards(&s);
            let dir = if b.byte().is_multiple_of(2) {
                lure_nonlinearities::Direction::Rising
            } else {
                lure_nonlinearities::Direction::Falling
            };
            if e.next_switch(&s, dir).is_some() {
                e.cross(&mut s, dir);
            }
        }
    }
}

/// lure-descfn: the describing function (both methods), the dual-input describing function,
/// the locus and the limit-cycle prediction of a loop.
pub fn api_descfn(data: &[u8]) {
    use lure_descfn::Method;
    let mut b = Bytes::new(data);
    let Some(e) = element(&mut b) else { return };
    let a = b.f64();
    for m in [Method::Analytic, Method::Numeric] {
        if let Ok(n) = lure_descfn::describing_function(&e, a, m) {
            finite_c("N(A)", n);
        }
    }
    if let Ok(d) = lure_descfn::dual_input(&e, a, b.f64()) {
        finite("dual-input mean", d.mean);
    }
    let amps = b.vec(6);
    let _ = lure_descfn::sweep(&e, &amps, lure_descfn::default_method(&e));
    let _ = lure_descfn::locus(&e, &amps);
    let Some(g) = plant(&mut b) else { return };
    if let Ok(p) = lure_descfn::predict(&g, &e) {
        for lc in &p.limit_cycles {
            finite("predicted amplitude", lc.amplitude);
            finite("predicted frequency", lc.frequency);
        }
    }
}

/// lure-sector: the circle and Popov criteria, the Hurwitz sector and the stabilising gains.
pub fn api_sector(data: &[u8]) {
    let mut b = Bytes::new(data);
    let Some(g) = plant(&mut b) else { return };
    let Ok(s) = lure_sector::SectorBounds::new(b.f64(), b.f64()) else { return };
    if let Ok(v) = lure_sector::circle(&g, s) {
        assert!(!v.max_k2.is_nan(), "circle max_k2 is NaN");
    }
    if let Ok(v) = lure_sector::popov(&g, s) {
        assert!(!v.max_k2.is_nan(), "Popov max_k2 is NaN");
    }
    if let Ok(k) = lure_sector::hurwitz_sector(&g) {
        assert!(!k.is_nan(), "Hurwitz sector is NaN");
    }
    let _ = lure_sector::hurwitz_interval(&g);
    let _ = lure_sector::popov_plot(&g, b.f64(), b.f64());
}

/// A square matrix of order `1..=max` from the bytes (sometimes mis-shaped or empty).
fn matrix(b: &mut Bytes<'_>, max: usize) -> nalgebra::DMatrix<f64> {
    let (r, c) = match b.byte() % 16 {
        0 => (0, 0),
        1 => (2, 3),
        _ => {
            let n = 1 + b.below(max);
            (n, n)
        }
    };
    nalgebra::DMatrix::from_fn(r, c, |_, _| b.f64())
}

/// A planar vector field of expressions from the bytes.
fn field(b: &mut Bytes<'_>) -> Option<[lure_expr::Function; 2]> {
    const F: [&str; 8] = [
        "x2",
        "-x1 - x2",
        "-x1 + x1^3 - x2",
        "-sin(x1) - 0.5*x2",
        "x1*x2 - x1",
        "-sgn(x1)",
        "-x2^3 - x1",
        "(1 - x1^2)*x2 - x1",
    ];
    let v = ["x1", "x2"];
    Some([lure_expr::Function::parse(F[b.below(8)], &v).ok()?, lure_expr::Function::parse(F[b.below(8)], &v).ok()?])
}

fn range(b: &mut Bytes<'_>) -> [f64; 2] {
    let (lo, hi) = (b.f64(), b.f64());
    [lo, hi]
}

/// lure-lyapunov: the Lyapunov equations (plain and certified), definiteness, dV/dt and its
/// sign on a box, the certified region of attraction and Krasovskii's method.
pub fn api_lyapunov(data: &[u8]) {
    let mut b = Bytes::new(data);
    let a = matrix(&mut b, 12);
    let q =
        if b.byte().is_multiple_of(2) { nalgebra::DMatrix::identity(a.nrows(), a.ncols()) } else { matrix(&mut b, 12) };
    if let Ok(s) = lure_lyapunov::solve_continuous(&a, &q) {
        assert!(s.p.iter().all(|v| v.is_finite()), "P not finite");
    }
    let _ = lure_lyapunov::solve_discrete(&a, &q);
    let _ = lure_lyapunov::solve_continuous_certified(&a, &q);
    let _ = lure_lyapunov::definiteness(&q);
    let _ = lure_lyapunov::certify_pd(&q);
    let Some(f) = field(&mut b) else { return };
    let v = lure_expr::Function::parse(
        ["x1^2 + x2^2", "x1^2 + x1*x2 + 2*x2^2", "1 - cos(x1) + x2^2/2"][b.below(3)],
        &["x1", "x2"],
    );
    let Ok(v) = v else { return };
    let vd = lure_lyapunov::vdot(&v, [&f[0], &f[1]]);
    let (x1, x2) = (range(&mut b), range(&mut b));
    let _ = lure_lyapunov::check_negative(&vd, x1, x2);
    let p = [[b.f64(), b.f64()], [b.f64(), b.f64()]];
    let _ = lure_lyapunov::roa([&f[0], &f[1]], if b.byte().is_multiple_of(2) { None } else { Some(p) }, x1, x2);
    let _ = lure_lyapunov::krasovskii([&f[0], &f[1]], p, x1, x2);
}

/// lure-phaseplane: equilibria, trajectories and the portrait of a planar system on a window.
pub fn api_phaseplane(data: &[u8]) {
    let mut b = Bytes::new(data);
    let Some(f) = field(&mut b) else { return };
    let Ok(sys) = lure_phaseplane::ExprSystem::parse(f[0].source(), f[1].source()) else { return };
    let Ok(w) = lure_phaseplane::Window::new(range(&mut b), range(&mut b)) else { return };
    if let Ok(eq) = lure_phaseplane::equilibria(&sys, &w) {
        for p in &eq.points {
            finite("equilibrium x1", p.x[0]);
            finite("equilibrium x2", p.x[1]);
        }
    }
    let opts = lure_phaseplane::TrajectoryOptions { duration: b.f64(), ..Default::default() };
    let _ = lure_phaseplane::trajectory(&sys, &w, b.f64(), [b.f64(), b.f64()], &opts);
    let popts = lure_phaseplane::PortraitOptions { trajectories: 1 + b.below(8), ..Default::default() };
    let _ = lure_phaseplane::portrait(&sys, &w, &popts);
}

/// lure-design: relay autotuning, describing-function compensation and time-optimal control.
pub fn api_design(data: &[u8]) {
    use lure_design::autotune::{autotune, exact_ultimate, RelayTest};
    let mut b = Bytes::new(data);
    let (x0, v0, umax) = (b.f64(), b.f64(), b.f64());
    let _ = lure_design::optimal::time_optimal(x0, v0, umax);
    let Some(g) = plant(&mut b) else { return };
    let _ = exact_ultimate(&g);
    let t_end = if b.byte().is_multiple_of(2) { None } else { Some(b.f64()) };
    let test = RelayTest { amplitude: b.f64(), hysteresis: b.f64(), t_end };
    let _ = autotune(&g, &test);
    if let Some(e) = element(&mut b) {
        let _ = lure_design::compensate::compensate(&g, &e, b.f64());
    }
}

/// lure-plot: the figures of a loop (Nyquist with the locus, circle and Popov plots) rendered
/// to SVG; the SVG must be well formed enough to hold no NaN.
pub fn api_plot(data: &[u8]) {
    let mut b = Bytes::new(data);
    let Some(g) = plant(&mut b) else { return };
    let (k1, k2) = (b.f64(), b.f64());
    if let Ok(f) = lure_plot::circle_plot(&g, k1, k2) {
        assert!(!f.to_svg().contains("NaN"), "circle plot with NaN");
    }
    if let Ok(f) = lure_plot::popov_plot(&g, b.f64(), b.f64()) {
        assert!(!f.to_svg().contains("NaN"), "Popov plot with NaN");
    }
    let Some(e) = element(&mut b) else { return };
    if let Ok(p) = lure_descfn::predict(&g, &e) {
        let svg = lure_plot::nyquist_with_locus(&g, &e, &p).to_svg();
        assert!(!svg.contains("NaN"), "Nyquist plot with NaN");
    }
}

/// lure-expr: interval arithmetic — every operation's enclosure contains the point value.
pub fn api_interval(data: &[u8]) {
    use lure_expr::{Func, Interval};
    let mut b = Bytes::new(data);
    let (x, d) = (b.f64(), b.f64().abs());
    if !(x.is_finite() && d.is_finite()) {
        let _ = Interval::new(x, x + d).powi(i32::from_le_bytes([b.byte(), b.byte(), b.byte(), b.byte()]));
        return;
    }
    let iv = Interval::new(x - d, x + d);
    let n = i32::from(b.byte() as i8);
    let p = iv.powi(n);
    let v = x.powi(n);
    if v.is_finite() && p.lo.is_finite() && p.hi.is_finite() {
        assert!(p.lo <= v && v <= p.hi, "{x}^{n} = {v} outside [{}, {}]", p.lo, p.hi);
    }
    let _ = iv.powi(i32::MIN);
    let _ = iv.powi(i32::MAX);
    let funcs = [Func::Sin, Func::Cos, Func::Exp, Func::Tan, Func::Ln, Func::Abs, Func::Sqrt, Func::Sgn, Func::Sat];
    let f = funcs[b.below(funcs.len())];
    let r = iv.apply(f);
    let v = f.apply(x);
    if v.is_finite() && r.lo.is_finite() && r.hi.is_finite() {
        assert!(r.lo <= v && v <= r.hi, "{f:?}({x}) = {v} outside [{}, {}]", r.lo, r.hi);
    }
}

/// lure-sim: the event-exact loop simulation of a plant and an element from the bytes, with
/// options from the bytes (horizon, sampling, initial output, reference).
pub fn api_sim(data: &[u8]) {
    let mut b = Bytes::new(data);
    let Some(g) = plant(&mut b) else { return };
    let Some(e) = element(&mut b) else { return };
    let t_end = b.f64();
    let dt = if b.byte().is_multiple_of(2) { None } else { Some(b.f64()) };
    let opts = lure_sim::SimOptions { t_end, dt, y0: b.f64(), reference: b.f64(), ..Default::default() };
    if let Ok(tr) = lure_sim::simulate(&g, &e, &opts) {
        for v in tr.y.iter().chain(&tr.e) {
            assert!(!v.is_nan(), "NaN in the trace");
        }
        let _ = tr.oscillation(b.f64());
    }
}

/// lure-orbit: the exact periodic orbit near a guess from the bytes.
pub fn api_orbit(data: &[u8]) {
    let mut b = Bytes::new(data);
    let Some(g) = plant(&mut b) else { return };
    let Some(e) = element(&mut b) else { return };
    let (a, w) = (b.f64(), b.f64());
    let n = Complex64::new(b.f64(), b.f64());
    if let Ok(Some(o)) = lure_orbit::exact_orbit(&g, &e, a, w, n, b.byte().is_multiple_of(2)) {
        finite("orbit amplitude", o.amplitude);
        finite("orbit period", o.period);
    }
}

/// lure-numerics: the bracketed root finder on polynomials from the bytes, with tolerances and
/// brackets anywhere.
pub fn api_numerics(data: &[u8]) {
    use lure_numerics::roots::{brent, Tolerance};
    let mut b = Bytes::new(data);
    let c = b.vec(5);
    let mut f = |x: f64| c.iter().fold(0.0, |acc, k| acc * x + k);
    let (lo, hi) = (b.f64(), b.f64());
    let (flo, fhi) = (f(lo), f(hi));
    let tol = Tolerance { relative: b.f64(), absolute: b.f64(), max_iterations: b.below(400) };
    if let Ok(r) = brent(&mut f, lo, hi, flo, fhi, tol) {
        assert!(!r.x.is_nan(), "root is NaN");
    }
}

/// lure-continuation: a curve of a small polynomial system from the bytes, followed with
/// options from the bytes.
pub fn api_continuation(data: &[u8]) {
    use lure_continuation::{continue_curve, FnSystem, Options};
    use nalgebra::DVector;
    let mut b = Bytes::new(data);
    let c = [b.f64(), b.f64(), b.f64(), b.f64()];
    let mut sys = FnSystem::new(1, move |u: &DVector<f64>, l: f64| {
        DVector::from_element(1, c[0] * u[0].powi(3) + c[1] * u[0] + c[2] * l + c[3] * l * l)
    });
    let opts = Options {
        initial_step: b.f64(),
        max_step: b.f64().abs(),
        max_steps: b.below(2000),
        lambda_range: (b.f64(), b.f64()),
        ..Default::default()
    };
    if let Ok(br) = continue_curve(&mut sys, &DVector::from_element(1, b.f64()), b.f64(), &opts) {
        for p in &br.points {
            finite("branch parameter", p.lambda);
        }
    }
}

/// lure-system: an n-state system of expressions from the bytes, its certified equilibria in a
/// box and a linearisation.
pub fn api_system(data: &[u8]) {
    const F: [&str; 10] = [
        "x2",
        "-x1",
        "x1*x2 - 1",
        "x3 - x1^2",
        "sin(x1) + x2",
        "-x3",
        "x1^3 - x1",
        "sgn(x2) - x1",
        "sqrt(x1)",
        "x1/x2",
    ];
    let mut b = Bytes::new(data);
    let n = 1 + b.below(3);
    let exprs: Vec<&str> = (0..n).map(|_| F[b.below(F.len())]).collect();
    let Ok(sys) = lure_system::System::parse(&exprs) else { return };
    let sides: Vec<(f64, f64)> = (0..n).map(|_| (b.f64(), b.f64())).collect();
    if let Ok(w) = lure_system::Window::new(&sides) {
        let opts = lure_system::EquilibriumOptions { max_boxes: 1 + b.below(5000), ..Default::default() };
        if let Ok(r) = sys.equilibria(&w, &opts) {
            for e in &r.equilibria {
                for v in &e.x {
                    finite("equilibrium", *v);
                }
            }
        }
    }
    let x: Vec<f64> = (0..n).map(|_| b.f64()).collect();
    let _ = sys.linearise(&x, None);
}

/// lure-ode: the Dormand–Prince integrator on a linear or polynomial field from the bytes, with
/// options, horizon and a guard from the bytes.
pub fn api_ode(data: &[u8]) {
    use lure_ode::{integrate, Crossing, Options};
    let mut b = Bytes::new(data);
    let n = 1 + b.below(3);
    let a: Vec<f64> = (0..n * n).map(|_| b.f64()).collect();
    let cubic = b.f64();
    let x0: Vec<f64> = (0..n).map(|_| b.f64()).collect();
    let (t0, t_end) = (b.f64(), b.f64());
    let opts =
        Options { rtol: b.f64(), atol: b.f64(), max_step: b.f64(), max_steps: b.below(100_000), ..Default::default() };
    let level = b.f64();
    let dir = [Crossing::Rising, Crossing::Falling, Crossing::Both][b.below(3)];
    let mut f = |_t: f64, x: &[f64], out: &mut [f64]| {
        for i in 0..n {
            out[i] = (0..n).map(|j| a[i * n + j] * x[j]).sum::<f64>() + cubic * x[i] * x[i] * x[i];
        }
    };
    let mut g = |_t: f64, x: &[f64], out: &mut [f64]| out[0] = x[0] - level;
    if let Ok(o) = integrate(&mut f, t0, &x0, t_end, &opts, &[dir], &mut g, &mut |_| {}) {
        assert!(!o.t.is_nan(), "end time NaN");
    }
}
