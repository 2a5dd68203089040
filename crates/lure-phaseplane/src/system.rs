//! Planar systems $\dot x = f(t, x)$, $x \in \mathbb{R}^2$.

use crate::error::PhaseError;
use lure_expr::Function;

/// A planar vector field.
pub trait Field: Sync {
    /// $f(t, x)$.
    fn f(&self, t: f64, x: [f64; 2]) -> [f64; 2];

    /// The Jacobian $\partial f/\partial x$ at $(t, x)$. The default is a central difference with
    /// step $h_i = \varepsilon^{1/3}(1 + |x_i|)$, whose truncation error is $O(h^2)$, about
    /// $10^{-11}$ relative for smooth fields.
    fn jacobian(&self, t: f64, x: [f64; 2]) -> [[f64; 2]; 2] {
        let mut j = [[0.0; 2]; 2];
        for k in 0..2 {
            let h = f64::EPSILON.cbrt() * (1.0 + x[k].abs());
            let mut xp = x;
            let mut xm = x;
            xp[k] += h;
            xm[k] -= h;
            let (fp, fm) = (self.f(t, xp), self.f(t, xm));
            for i in 0..2 {
                j[i][k] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        j
    }

    /// The switching functions $s_k(x)$ of a discontinuous field (none by default).
    fn switching(&self, _x: [f64; 2]) -> Vec<f64> {
        Vec::new()
    }

    /// The field with the sign of the `k`-th switching function fixed (Filippov's one-sided
    /// fields); the default ignores the signs.
    fn f_signed(&self, t: f64, x: [f64; 2], _signs: &[f64]) -> [f64; 2] {
        self.f(t, x)
    }

    /// The Jacobian of the one-sided field [`Field::f_signed`] (central differences of it by
    /// default; each side is smooth up to the kinks of `abs`, `sat`, ...).
    fn jacobian_signed(&self, t: f64, x: [f64; 2], signs: &[f64]) -> [[f64; 2]; 2] {
        let mut j = [[0.0; 2]; 2];
        for k in 0..2 {
            let h = f64::EPSILON.cbrt() * (1.0 + x[k].abs());
            let mut xp = x;
            let mut xm = x;
            xp[k] += h;
            xm[k] -= h;
            let (fp, fm) = (self.f_signed(t, xp, signs), self.f_signed(t, xm, signs));
            for i in 0..2 {
                j[i][k] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        j
    }

    /// The kink functions $k_j(x)$: the field is continuous but not differentiable where one
    /// vanishes (arguments of `abs` and `sqrt`, $a \mp 1$ of `sat(a)`, ...). None by default.
    fn kinks(&self, _x: [f64; 2]) -> Vec<f64> {
        Vec::new()
    }

    /// $\nabla s_k(x)$ (by central differences by default).
    fn switching_gradient(&self, k: usize, x: [f64; 2]) -> [f64; 2] {
        let mut g = [0.0; 2];
        for i in 0..2 {
            let h = f64::EPSILON.cbrt() * (1.0 + x[i].abs());
            let mut xp = x;
            let mut xm = x;
            xp[i] += h;
            xm[i] -= h;
            g[i] = (self.switching(xp)[k] - self.switching(xm)[k]) / (2.0 * h);
        }
        g
    }

    /// Whether $f$ depends on $t$.
    fn is_autonomous(&self) -> bool {
        true
    }
}

/// A system from two expressions in `x1`, `x2` (and `t`), with its exact Jacobian by symbolic
/// differentiation.
///
/// The switching functions are the distinct arguments of the `sgn` calls of both right-hand
/// sides (an argument that occurs twice is one switching curve, with one sign).
#[derive(Debug, Clone)]
pub struct ExprSystem {
    f: [Function; 2],
    jac: [[Function; 2]; 2],
    switching: Vec<Function>,
    grad: Vec<[Function; 2]>,
    /// For each right-hand side, the switching function of each of its `sgn` calls.
    sgn_map: [Vec<usize>; 2],
    /// For each Jacobian entry, the switching function of each of its `sgn` calls (`None` when
    /// some argument is not one of the switching functions: the one-sided Jacobian is then
    /// taken by differences).
    jac_map: Option<[[Vec<usize>; 2]; 2]>,
    kinks: Vec<Function>,
    autonomous: bool,
}

/// Variable names of system expressions.
pub const VARS: [&str; 3] = ["x1", "x2", "t"];

/// `e` with the variables `3..` (the parameters) replaced by `values`.
fn substitute(e: &lure_expr::Expr, values: &[f64]) -> lure_expr::Expr {
    use lure_expr::Expr;
    let b = |a: &Expr| Box::new(substitute(a, values));
    match e {
        Expr::Var(i) if *i >= VARS.len() => Expr::Num(values[*i - VARS.len()]),
        Expr::Num(_) | Expr::Var(_) => e.clone(),
        Expr::Neg(a) => Expr::Neg(b(a)),
        Expr::Add(a, c) => Expr::Add(b(a), b(c)),
        Expr::Sub(a, c) => Expr::Sub(b(a), b(c)),
        Expr::Mul(a, c) => Expr::Mul(b(a), b(c)),
        Expr::Div(a, c) => Expr::Div(b(a), b(c)),
        Expr::Pow(a, c) => Expr::Pow(b(a), b(c)),
        Expr::Call(f, a) => Expr::Call(*f, b(a)),
    }
}

/// Index of `e` in `list`, appending it when absent.
fn intern(list: &mut Vec<Function>, keys: &mut Vec<lure_expr::Expr>, e: Function) -> usize {
    let key = e.expr().clone().simplify();
    if let Some(i) = keys.iter().position(|k| *k == key) {
        return i;
    }
    keys.push(key);
    list.push(e);
    list.len() - 1
}

/// Evaluates `f` with the signs of its `sgn` calls taken from `signs` through `map`; a
/// switching function beyond `signs` takes the sign of its value.
fn eval_mapped(f: &Function, v: &[f64; 3], map: &[usize], signs: &[f64], switching: &[Function]) -> f64 {
    if map.is_empty() {
        return f.eval(v);
    }
    let sign = |k: usize| match signs.get(k) {
        Some(s) => *s,
        None => switching.get(k).map_or(f64::NAN, |s| lure_expr::Func::Sgn.apply(s.eval(v))),
    };
    let mut buf = [0.0f64; 16];
    if map.len() <= buf.len() {
        for (b, &k) in buf.iter_mut().zip(map) {
            *b = sign(k);
        }
        f.eval_with_signs(v, &buf[..map.len()])
    } else {
        let s: Vec<f64> = map.iter().map(|&k| sign(k)).collect();
        f.eval_with_signs(v, &s)
    }
}

impl ExprSystem {
    /// Parses $\dot x_1$ and $\dot x_2$.
    ///
    /// # Errors
    /// [`PhaseError::Expr`] naming `x1` or `x2` for a syntax error or an unknown name.
    pub fn parse(x1: &str, x2: &str) -> Result<Self, PhaseError> {
        Self::parse_with_parameters(x1, x2, &[])
    }

    /// Parses $\dot x_1$ and $\dot x_2$ in `x1`, `x2`, `t` and the named constants
    /// `parameters`, each replaced by its value.
    ///
    /// # Errors
    /// [`PhaseError::Expr`] naming `x1` or `x2` for a syntax error or an unknown name.
    pub fn parse_with_parameters(x1: &str, x2: &str, parameters: &[(String, f64)]) -> Result<Self, PhaseError> {
        let mut vars: Vec<&str> = VARS.to_vec();
        vars.extend(parameters.iter().map(|(k, _)| k.as_str()));
        let values: Vec<f64> = parameters.iter().map(|(_, v)| *v).collect();
        let bind = |src: &str, field: &'static str| -> Result<Function, PhaseError> {
            let f = Function::parse(src, &vars).map_err(|e| PhaseError::Expr { field, source: e })?;
            if values.is_empty() {
                return Ok(f);
            }
            Ok(Function::from_expr(substitute(f.expr(), &values), &VARS))
        };
        let f1 = bind(x1, "system.x1")?;
        let f2 = bind(x2, "system.x2")?;
        let jac = [[f1.derivative(0), f1.derivative(1)], [f2.derivative(0), f2.derivative(1)]];
        let mut switching = Vec::new();
        let mut keys = Vec::new();
        let mut sgn_map: [Vec<usize>; 2] = [Vec::new(), Vec::new()];
        for (i, f) in [&f1, &f2].into_iter().enumerate() {
            for s in f.switching_functions() {
                let k = intern(&mut switching, &mut keys, s);
                sgn_map[i].push(k);
            }
        }
        let mut jac_map: [[Vec<usize>; 2]; 2] = Default::default();
        let mut complete = true;
        for i in 0..2 {
            for k in 0..2 {
                for s in jac[i][k].switching_functions() {
                    let key = s.expr().clone().simplify();
                    match keys.iter().position(|q| *q == key) {
                        Some(m) => jac_map[i][k].push(m),
                        None => complete = false,
                    }
                }
            }
        }
        let grad = switching.iter().map(|s| [s.derivative(0), s.derivative(1)]).collect();
        let mut kinks = Vec::new();
        let mut kkeys = Vec::new();
        for f in [&f1, &f2] {
            for k in f.kink_functions() {
                intern(&mut kinks, &mut kkeys, k);
            }
        }
        let autonomous = !f1.uses(2) && !f2.uses(2);
        Ok(ExprSystem {
            f: [f1, f2],
            jac,
            switching,
            grad,
            sgn_map,
            jac_map: complete.then_some(jac_map),
            kinks,
            autonomous,
        })
    }

    /// The two right-hand sides.
    pub fn functions(&self) -> &[Function; 2] {
        &self.f
    }

    /// The distinct switching functions (arguments of `sgn`), in the order of
    /// [`Field::switching`].
    pub fn switching_functions(&self) -> &[Function] {
        &self.switching
    }

    /// The distinct kink functions, in the order of [`Field::kinks`].
    pub fn kink_functions(&self) -> &[Function] {
        &self.kinks
    }
}

impl Field for ExprSystem {
    fn f(&self, t: f64, x: [f64; 2]) -> [f64; 2] {
        let v = [x[0], x[1], t];
        [self.f[0].eval(&v), self.f[1].eval(&v)]
    }

    fn jacobian(&self, t: f64, x: [f64; 2]) -> [[f64; 2]; 2] {
        let v = [x[0], x[1], t];
        [[self.jac[0][0].eval(&v), self.jac[0][1].eval(&v)], [self.jac[1][0].eval(&v), self.jac[1][1].eval(&v)]]
    }

    fn switching(&self, x: [f64; 2]) -> Vec<f64> {
        let v = [x[0], x[1], 0.0];
        self.switching.iter().map(|s| s.eval(&v)).collect()
    }

    fn f_signed(&self, t: f64, x: [f64; 2], signs: &[f64]) -> [f64; 2] {
        let v = [x[0], x[1], t];
        [
            eval_mapped(&self.f[0], &v, &self.sgn_map[0], signs, &self.switching),
            eval_mapped(&self.f[1], &v, &self.sgn_map[1], signs, &self.switching),
        ]
    }

    fn jacobian_signed(&self, t: f64, x: [f64; 2], signs: &[f64]) -> [[f64; 2]; 2] {
        let Some(map) = &self.jac_map else {
            // The default: differences of the one-sided field.
            let mut j = [[0.0; 2]; 2];
            for k in 0..2 {
                let h = f64::EPSILON.cbrt() * (1.0 + x[k].abs());
                let mut xp = x;
                let mut xm = x;
                xp[k] += h;
                xm[k] -= h;
                let (fp, fm) = (self.f_signed(t, xp, signs), self.f_signed(t, xm, signs));
                for i in 0..2 {
                    j[i][k] = (fp[i] - fm[i]) / (2.0 * h);
                }
            }
            return j;
        };
        let v = [x[0], x[1], t];
        let e = |i: usize, k: usize| eval_mapped(&self.jac[i][k], &v, &map[i][k], signs, &self.switching);
        [[e(0, 0), e(0, 1)], [e(1, 0), e(1, 1)]]
    }

    fn kinks(&self, x: [f64; 2]) -> Vec<f64> {
        let v = [x[0], x[1], 0.0];
        self.kinks.iter().map(|s| s.eval(&v)).collect()
    }

    fn switching_gradient(&self, k: usize, x: [f64; 2]) -> [f64; 2] {
        let v = [x[0], x[1], 0.0];
        [self.grad[k][0].eval(&v), self.grad[k][1].eval(&v)]
    }

    fn is_autonomous(&self) -> bool {
        self.autonomous
    }
}

/// A system from a closure (Jacobian by central differences).
pub struct ClosureSystem<F: Fn(f64, [f64; 2]) -> [f64; 2] + Sync>(pub F);

impl<F: Fn(f64, [f64; 2]) -> [f64; 2] + Sync> Field for ClosureSystem<F> {
    fn f(&self, t: f64, x: [f64; 2]) -> [f64; 2] {
        (self.0)(t, x)
    }
}

/// A rectangle $[x_{1,\min}, x_{1,\max}] \times [x_{2,\min}, x_{2,\max}]$.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Window {
    /// $x_1$ range.
    pub x1: [f64; 2],
    /// $x_2$ range.
    pub x2: [f64; 2],
}

impl Window {
    /// A checked window.
    ///
    /// # Errors
    /// Non-finite, empty or inverted ranges, naming `window.x1` or `window.x2`.
    pub fn new(x1: [f64; 2], x2: [f64; 2]) -> Result<Self, PhaseError> {
        for (field, r) in [("window.x1", x1), ("window.x2", x2)] {
            if !(r[0].is_finite() && r[1].is_finite()) {
                return Err(PhaseError::Window { field, reason: "bounds must be finite".into() });
            }
            if !(r[0] < r[1]) {
                return Err(PhaseError::Window {
                    field,
                    reason: format!("must be [min, max] with min < max (got [{}, {}])", r[0], r[1]),
                });
            }
        }
        Ok(Window { x1, x2 })
    }

    /// Whether $x$ lies in the closed window (with a relative tolerance of $10^{-12}$).
    pub fn contains(&self, x: [f64; 2]) -> bool {
        let t1 = 1e-12 * (self.x1[1] - self.x1[0]);
        let t2 = 1e-12 * (self.x2[1] - self.x2[0]);
        x[0] >= self.x1[0] - t1 && x[0] <= self.x1[1] + t1 && x[1] >= self.x2[0] - t2 && x[1] <= self.x2[1] + t2
    }

    /// The side lengths $(x_{1,\max} - x_{1,\min}, x_{2,\max} - x_{2,\min})$.
    pub fn sides(&self) -> [f64; 2] {
        [self.x1[1] - self.x1[0], self.x2[1] - self.x2[0]]
    }

    /// The centre.
    pub fn centre(&self) -> [f64; 2] {
        [0.5 * (self.x1[0] + self.x1[1]), 0.5 * (self.x2[0] + self.x2[1])]
    }

    /// Window coordinates $u_i = (x_i - c_i)/\ell_i$ (centre $c$, sides $\ell$): the window is
    /// $[-\tfrac12, \tfrac12]^2$ in them, whatever its scale or aspect ratio.
    pub fn to_unit(&self, x: [f64; 2]) -> [f64; 2] {
        let (c, l) = (self.centre(), self.sides());
        [(x[0] - c[0]) / l[0], (x[1] - c[1]) / l[1]]
    }

    /// The inverse of [`Window::to_unit`].
    pub fn from_unit(&self, u: [f64; 2]) -> [f64; 2] {
        let (c, l) = (self.centre(), self.sides());
        [c[0] + l[0] * u[0], c[1] + l[1] * u[1]]
    }

    /// A vector (a difference of points) in window coordinates.
    pub fn vec_to_unit(&self, v: [f64; 2]) -> [f64; 2] {
        let l = self.sides();
        [v[0] / l[0], v[1] / l[1]]
    }

    /// The distance of two points in window coordinates (1 is the side of the window): the
    /// scale-aware distance every merge and proximity test uses.
    pub fn unit_dist(&self, p: [f64; 2], q: [f64; 2]) -> f64 {
        let l = self.sides();
        ((p[0] - q[0]) / l[0]).hypot((p[1] - q[1]) / l[1])
    }

    /// The diagonal length.
    pub fn size(&self) -> f64 {
        ((self.x1[1] - self.x1[0]).powi(2) + (self.x2[1] - self.x2[0]).powi(2)).sqrt()
    }

    /// An $n \times n$ grid of points (cell centres).
    pub fn grid(&self, n: usize) -> Vec<[f64; 2]> {
        let mut v = Vec::with_capacity(n * n);
        for i in 0..n {
            for j in 0..n {
                v.push([
                    self.x1[0] + (self.x1[1] - self.x1[0]) * (i as f64 + 0.5) / n as f64,
                    self.x2[0] + (self.x2[1] - self.x2[0]) * (j as f64 + 0.5) / n as f64,
                ]);
            }
        }
        v
    }
}
