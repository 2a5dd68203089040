//! The system $\dot x = f(x, u, t)$, $y = h(x, u, t)$ built from expression strings, and the
//! search box [`Window`].

use crate::error::SystemError;
use crate::rigor::{exact_derivative, substitute};
use lure_expr::{Expr, Function, Interval};
use nalgebra::DMatrix;

/// Largest number of states $n$: the certified search costs $O(n^3)$ per box and the
/// Jacobian has $n^2$ symbolic entries.
pub const MAX_STATES: usize = 32;
/// Largest number of inputs $m$.
pub const MAX_INPUTS: usize = 32;
/// Largest number of outputs $p$.
pub const MAX_OUTPUTS: usize = 32;

/// The description of a system, as read from a file: right-hand sides, nominal inputs,
/// outputs and parameters.
///
/// Variables in the expressions: the states `x1 ... xn`, the inputs `u1 ... um`, the time `t`
/// and the parameter names; the constants `pi`, `e` and the functions of `lure-expr`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SystemSpec<'a> {
    /// $f_1, \dots, f_n$: the right-hand sides of $\dot x_i = f_i(x, u, t)$.
    pub states: &'a [&'a str],
    /// The nominal values $u^0_1, \dots, u^0_m$ of the inputs (their count is $m$); the
    /// equilibria are those of $f(x, u^0) = 0$.
    pub inputs: &'a [f64],
    /// $h_1, \dots, h_p$: the outputs $y_j = h_j(x, u, t)$ (may be empty).
    pub outputs: &'a [&'a str],
    /// Named constants substituted into every expression.
    pub parameters: &'a [(&'a str, f64)],
}

/// How smooth the right-hand side is: what the equilibrium proof may assume.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Smoothness {
    /// No `abs`, `sgn`, `sat`: $f$ is $C^1$ wherever it is defined.
    Smooth,
    /// `abs` or `sat` but no `sgn`: $f$ is locally Lipschitz and piecewise smooth; the
    /// interval Jacobian of the almost-everywhere derivative encloses Clarke's generalised
    /// Jacobian, which the Krawczyk test accepts.
    Lipschitz,
    /// `sgn` occurs: $f$ jumps; boxes are only ever excluded, never certified.
    Discontinuous,
}

/// An $n$-state system $\dot x = f(x, u, t)$ with $m$ inputs and $p$ outputs
/// $y = h(x, u, t)$, parameters substituted, with its exact symbolic derivatives.
///
/// Every [`Function`] here takes its arguments in the order
/// $(x_1, \dots, x_n, u_1, \dots, u_m, t)$.
#[derive(Debug, Clone)]
pub struct System {
    n: usize,
    m: usize,
    p: usize,
    sources: Vec<String>,
    f: Vec<Function>,
    h: Vec<Function>,
    u0: Vec<f64>,
    /// $\partial f_i/\partial x_j$ (row major), simplified for fast evaluation.
    fx: Vec<Function>,
    fu: Vec<Function>,
    hx: Vec<Function>,
    hu: Vec<Function>,
    /// $\partial f_i/\partial x_j$ with exact constant folding, for interval evaluation.
    fx_exact: Vec<Expr>,
    smoothness: Smoothness,
    time_dependent: Option<usize>,
}

fn is_identifier(s: &str) -> bool {
    let mut c = s.chars();
    matches!(c.next(), Some(ch) if ch.is_ascii_alphabetic() || ch == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}

const RESERVED: [&str; 12] = ["pi", "e", "t", "sin", "cos", "tan", "exp", "ln", "sqrt", "abs", "sgn", "sat"];

impl System {
    /// An autonomous system without inputs or outputs: `states[i]` is $f_{i+1}(x)$.
    ///
    /// ```
    /// use lure_system::System;
    /// let s = System::parse(&["x2", "-x1 - x2"])?;
    /// assert_eq!(s.states(), 2);
    /// # Ok::<(), lure_system::SystemError>(())
    /// ```
    ///
    /// # Errors
    /// As [`System::new`].
    pub fn parse(states: &[&str]) -> Result<Self, SystemError> {
        Self::new(&SystemSpec { states, ..SystemSpec::default() })
    }

    /// Builds the system of `spec`.
    ///
    /// ```
    /// use lure_system::{System, SystemSpec};
    /// // A damped pendulum driven by a torque u1, measured by its angle.
    /// let s = System::new(&SystemSpec {
    ///     states: &["x2", "-g*sin(x1) - c*x2 + u1"],
    ///     inputs: &[0.0],
    ///     outputs: &["x1"],
    ///     parameters: &[("g", 9.81), ("c", 0.5)],
    /// })?;
    /// assert_eq!((s.states(), s.inputs(), s.outputs()), (2, 1, 1));
    /// # Ok::<(), lure_system::SystemError>(())
    /// ```
    ///
    /// # Errors
    /// [`SystemError::NoStates`]; [`SystemError::TooLarge`] beyond [`MAX_STATES`],
    /// [`MAX_INPUTS`] or [`MAX_OUTPUTS`]; [`SystemError::NonFinite`] for a nominal input or a
    /// parameter; [`SystemError::BadParameter`] for a parameter name that is not an identifier,
    /// is repeated or clashes with a variable, constant or function;
    /// [`SystemError::Expression`] naming the equation (`x2`, `y1`) whose expression does not
    /// parse or uses an unknown variable.
    pub fn new(spec: &SystemSpec<'_>) -> Result<Self, SystemError> {
        let (n, m, p) = (spec.states.len(), spec.inputs.len(), spec.outputs.len());
        if n == 0 {
            return Err(SystemError::NoStates);
        }
        for (what, count, max) in [("states", n, MAX_STATES), ("inputs", m, MAX_INPUTS), ("outputs", p, MAX_OUTPUTS)] {
            if count > max {
                return Err(SystemError::TooLarge { what, count, max });
            }
        }
        for (k, &u) in spec.inputs.iter().enumerate() {
            if !u.is_finite() {
                return Err(SystemError::NonFinite { field: format!("u{}", k + 1), value: u });
            }
        }
        let mut names: Vec<String> = (1..=n).map(|i| format!("x{i}")).collect();
        names.extend((1..=m).map(|k| format!("u{k}")));
        names.push("t".to_string());
        let base = names.len();
        let mut values = Vec::with_capacity(spec.parameters.len());
        for (name, value) in spec.parameters {
            let reason = if !is_identifier(name) {
                Some("not an identifier (letters, digits and _, starting with a letter)")
            } else if RESERVED.contains(name) || names.iter().any(|v| v == name) {
                Some("clashes with a variable, a constant or a function of the expression language")
            } else {
                None
            };
            if let Some(reason) = reason {
                return Err(SystemError::BadParameter { name: name.to_string(), reason });
            }
            if !value.is_finite() {
                return Err(SystemError::NonFinite { field: name.to_string(), value: *value });
            }
            names.push(name.to_string());
            values.push(*value);
        }
        let all: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
        let vars = &all[..base];
        let build = |field: String, src: &str| -> Result<Function, SystemError> {
            let g = Function::parse(src, &all).map_err(|source| SystemError::Expression { field, source })?;
            Ok(Function::from_expr(substitute(g.expr().clone(), base, &values), vars))
        };
        let f = spec
            .states
            .iter()
            .enumerate()
            .map(|(i, s)| build(format!("x{}", i + 1), s))
            .collect::<Result<Vec<_>, _>>()?;
        let h = spec
            .outputs
            .iter()
            .enumerate()
            .map(|(j, s)| build(format!("y{}", j + 1), s))
            .collect::<Result<Vec<_>, _>>()?;
        let jac = |g: &[Function], first: usize, count: usize| -> Vec<Function> {
            g.iter().flat_map(|gi| (first..first + count).map(move |j| gi.derivative(j))).collect()
        };
        let fx = jac(&f, 0, n);
        let fu = jac(&f, n, m);
        let hx = jac(&h, 0, n);
        let hu = jac(&h, n, m);
        let fx_exact = f.iter().flat_map(|fi| (0..n).map(move |j| exact_derivative(fi.expr(), j))).collect();
        let smoothness = if f.iter().any(|fi| fi.is_discontinuous()) {
            Smoothness::Discontinuous
        } else if f.iter().all(|fi| fi.is_smooth()) {
            Smoothness::Smooth
        } else {
            Smoothness::Lipschitz
        };
        let time_dependent = f.iter().position(|fi| fi.uses(n + m));
        Ok(System {
            n,
            m,
            p,
            sources: spec.states.iter().map(|s| s.to_string()).collect(),
            f,
            h,
            u0: spec.inputs.to_vec(),
            fx,
            fu,
            hx,
            hu,
            fx_exact,
            smoothness,
            time_dependent,
        })
    }

    /// The number of states $n$.
    pub fn states(&self) -> usize {
        self.n
    }

    /// The number of inputs $m$.
    pub fn inputs(&self) -> usize {
        self.m
    }

    /// The number of outputs $p$.
    pub fn outputs(&self) -> usize {
        self.p
    }

    /// The nominal input $u^0$.
    pub fn nominal_inputs(&self) -> &[f64] {
        &self.u0
    }

    /// The right-hand sides as given (before parameter substitution).
    pub fn sources(&self) -> &[String] {
        &self.sources
    }

    /// $f_1, \dots, f_n$ with arguments $(x, u, t)$, parameters substituted.
    pub fn rhs(&self) -> &[Function] {
        &self.f
    }

    /// $h_1, \dots, h_p$ with arguments $(x, u, t)$.
    pub fn output_functions(&self) -> &[Function] {
        &self.h
    }

    /// How smooth $f$ is (what the equilibrium proof may assume).
    pub fn smoothness(&self) -> Smoothness {
        self.smoothness
    }

    /// The index (0-based) of the first state equation that uses the time `t`, if any.
    pub fn time_dependent(&self) -> Option<usize> {
        self.time_dependent
    }

    /// The autonomous vector field $f(\cdot, u^0)$ as functions of exactly the variables
    /// $x_1, \dots, x_n$ in that order, the nominal inputs substituted: what a Lyapunov or
    /// Krasovskii analysis in $n$ dimensions takes.
    ///
    /// ```
    /// use lure_system::{System, SystemSpec};
    /// let s = System::new(&SystemSpec { states: &["x2", "-x1 + u1"], inputs: &[2.0], ..Default::default() })?;
    /// let f = s.vector_field()?;
    /// assert_eq!(f[1].vars(), ["x1", "x2"]);
    /// assert_eq!(f[1].eval(&[1.0, 0.0]), 1.0);
    /// # Ok::<(), lure_system::SystemError>(())
    /// ```
    ///
    /// # Errors
    /// [`SystemError::TimeDependent`] naming the first equation that uses `t`.
    pub fn vector_field(&self) -> Result<Vec<Function>, SystemError> {
        if let Some(i) = self.time_dependent {
            return Err(SystemError::TimeDependent { field: format!("x{}", i + 1) });
        }
        let names: Vec<String> = (1..=self.n).map(|i| format!("x{i}")).collect();
        let vars: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
        let mut fixed = self.u0.clone();
        fixed.push(0.0);
        Ok(self.f.iter().map(|fi| Function::from_expr(substitute(fi.expr().clone(), self.n, &fixed), &vars)).collect())
    }

    /// The argument vector $(x, u, t)$.
    pub(crate) fn args(&self, x: &[f64], u: &[f64], t: f64) -> Vec<f64> {
        let mut v = Vec::with_capacity(self.n + self.m + 1);
        v.extend_from_slice(x);
        v.extend_from_slice(u);
        v.push(t);
        v
    }

    /// $f(x, u, t)$.
    pub fn eval(&self, x: &[f64], u: &[f64], t: f64) -> Vec<f64> {
        let a = self.args(x, u, t);
        self.f.iter().map(|fi| fi.eval(&a)).collect()
    }

    /// $h(x, u, t)$.
    pub fn eval_outputs(&self, x: &[f64], u: &[f64], t: f64) -> Vec<f64> {
        let a = self.args(x, u, t);
        self.h.iter().map(|hj| hj.eval(&a)).collect()
    }

    fn matrix(g: &[Function], rows: usize, cols: usize, a: &[f64]) -> DMatrix<f64> {
        DMatrix::from_fn(rows, cols, |i, j| g[i * cols + j].eval(a))
    }

    /// $\partial f/\partial x$ at $(x, u, t)$, from the symbolic derivatives.
    pub fn jacobian_x(&self, x: &[f64], u: &[f64], t: f64) -> DMatrix<f64> {
        Self::matrix(&self.fx, self.n, self.n, &self.args(x, u, t))
    }

    /// $\partial f/\partial u$ at $(x, u, t)$.
    pub fn jacobian_u(&self, x: &[f64], u: &[f64], t: f64) -> DMatrix<f64> {
        Self::matrix(&self.fu, self.n, self.m, &self.args(x, u, t))
    }

    /// $\partial h/\partial x$ at $(x, u, t)$.
    pub fn output_jacobian_x(&self, x: &[f64], u: &[f64], t: f64) -> DMatrix<f64> {
        Self::matrix(&self.hx, self.p, self.n, &self.args(x, u, t))
    }

    /// $\partial h/\partial u$ at $(x, u, t)$.
    pub fn output_jacobian_u(&self, x: &[f64], u: &[f64], t: f64) -> DMatrix<f64> {
        Self::matrix(&self.hu, self.p, self.m, &self.args(x, u, t))
    }

    /// Enclosure of $f(X, u^0, 0)$ over a box of states.
    pub(crate) fn eval_box(&self, x: &[Interval]) -> Vec<Interval> {
        let a = self.box_args(x);
        self.f.iter().map(|fi| crate::rigor::ieval(fi.expr(), &a)).collect()
    }

    /// Enclosure of $\partial f/\partial x$ over a box (row major).
    pub(crate) fn jacobian_box_raw(&self, x: &[Interval]) -> Vec<Interval> {
        let a = self.box_args(x);
        self.fx_exact.iter().map(|e| crate::rigor::ieval(e, &a)).collect()
    }

    fn box_args(&self, x: &[Interval]) -> Vec<Interval> {
        let mut a = Vec::with_capacity(self.n + self.m + 1);
        a.extend_from_slice(x);
        a.extend(self.u0.iter().map(|&u| Interval::point(u)));
        a.push(Interval::point(0.0));
        a
    }
}

/// A box $X = [a_1, b_1] \times \dots \times [a_n, b_n]$ of states, $a_i < b_i$ finite.
#[derive(Debug, Clone, PartialEq)]
pub struct Window {
    sides: Vec<Interval>,
}

impl Window {
    /// From the sides $[a_i, b_i]$ of $x_1, \dots, x_n$.
    ///
    /// ```
    /// use lure_system::Window;
    /// assert!(Window::new(&[(-1.0, 1.0), (0.0, 2.0)]).is_ok());
    /// assert!(Window::new(&[(1.0, -1.0)]).is_err());
    /// ```
    ///
    /// # Errors
    /// [`SystemError::NonFinite`] (field `window x2`) for a NaN or infinite bound,
    /// [`SystemError::EmptyWindow`] for $a_i \ge b_i$, [`SystemError::WrongCount`] for an
    /// empty list.
    pub fn new(sides: &[(f64, f64)]) -> Result<Self, SystemError> {
        if sides.is_empty() {
            return Err(SystemError::WrongCount { field: "window", expected: 1, got: 0 });
        }
        let mut out = Vec::with_capacity(sides.len());
        for (i, &(lo, hi)) in sides.iter().enumerate() {
            for v in [lo, hi] {
                if !v.is_finite() {
                    return Err(SystemError::NonFinite { field: format!("window x{}", i + 1), value: v });
                }
            }
            if !(lo < hi) {
                return Err(SystemError::EmptyWindow { field: format!("x{}", i + 1), lo, hi });
            }
            out.push(Interval { lo, hi });
        }
        Ok(Window { sides: out })
    }

    /// The same box for every one of `n` states: $[a, b]^n$.
    ///
    /// # Errors
    /// As [`Window::new`].
    pub fn cube(n: usize, lo: f64, hi: f64) -> Result<Self, SystemError> {
        Self::new(&vec![(lo, hi); n])
    }

    /// The sides.
    pub fn sides(&self) -> &[Interval] {
        &self.sides
    }

    /// The dimension $n$.
    pub fn dim(&self) -> usize {
        self.sides.len()
    }
}
