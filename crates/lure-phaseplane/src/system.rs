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
#[derive(Debug, Clone)]
pub struct ExprSystem {
    f: [Function; 2],
    jac: [[Function; 2]; 2],
    switching: Vec<Function>,
    grad: Vec<[Function; 2]>,
    autonomous: bool,
}

/// Variable names of system expressions.
pub const VARS: [&str; 3] = ["x1", "x2", "t"];

impl ExprSystem {
    /// Parses $\dot x_1$ and $\dot x_2$.
    ///
    /// # Errors
    /// [`PhaseError::Expr`] naming `x1` or `x2` for a syntax error or an unknown name.
    pub fn parse(x1: &str, x2: &str) -> Result<Self, PhaseError> {
        let f1 = Function::parse(x1, &VARS).map_err(|e| PhaseError::Expr { field: "system.x1", source: e })?;
        let f2 = Function::parse(x2, &VARS).map_err(|e| PhaseError::Expr { field: "system.x2", source: e })?;
        let jac = [[f1.derivative(0), f1.derivative(1)], [f2.derivative(0), f2.derivative(1)]];
        let mut switching = f1.switching_functions();
        switching.extend(f2.switching_functions());
        let grad = switching.iter().map(|s| [s.derivative(0), s.derivative(1)]).collect();
        let autonomous = !f1.uses(2) && !f2.uses(2);
        Ok(ExprSystem { f: [f1, f2], jac, switching, grad, autonomous })
    }

    /// The two right-hand sides.
    pub fn functions(&self) -> &[Function; 2] {
        &self.f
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
        let n1 = self.f[0].switching_functions().len();
        let (s1, s2) = signs.split_at(n1.min(signs.len()));
        [self.f[0].eval_with_signs(&v, s1), self.f[1].eval_with_signs(&v, s2)]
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
