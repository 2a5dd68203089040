//! The expression language of lure's input files: systems (`-x2 - 10*sin(x1)`), custom
//! nonlinearities (`x - x^3/3`) and Lyapunov candidates.
//!
//! Grammar (precedence from loosest to tightest):
//!
//! | construct | meaning |
//! |---|---|
//! | `a + b`, `a - b` | left associative |
//! | `a * b`, `a / b` | left associative |
//! | `-a`, `+a` | unary sign |
//! | `a ^ b` | power, right associative, binds tighter than unary minus: `-x^2` $= -(x^2)$ |
//! | `f(a)` | `sin cos tan exp ln sqrt abs sgn sat` |
//! | `pi`, `e` | constants |
//!
//! `sgn(0) = 0` and `sat(x) = clamp(x, -1, 1)`.
//!
//! Besides evaluation, an [`Expr`] can be differentiated symbolically ([`Expr::derivative`]),
//! giving exact Jacobians and $\dot V = \nabla V \cdot f$; the kinks of `abs`, `sgn` and `sat`
//! differentiate to their almost-everywhere derivatives. It can also be evaluated over
//! intervals ([`Expr::eval_interval`]) to bound a function rigorously on a box — what a
//! region-of-attraction certificate needs.
//!
//! A hand-written parser (rather than a general expression crate) is used because the grammar
//! above is part of lure's file format, because `sgn`/`sat` must differentiate, and because the
//! tree must also be evaluated in interval arithmetic.

mod interval;
mod parse;

pub use interval::{bisect, Interval};

use std::fmt;
use thiserror::Error;

/// A parse or validation error, with the byte position in the source where it was found.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ExprError {
    /// The text is not a well-formed expression.
    #[error("cannot parse `{}` at position {position}: {message}", excerpt(source_text))]
    Syntax {
        /// The whole source text.
        source_text: String,
        /// Byte offset of the problem.
        position: usize,
        /// What was expected.
        message: String,
    },
    /// A name that is neither an allowed variable, a constant nor a function.
    #[error("unknown variable `{}` in `{}` (allowed: {allowed})", excerpt(name), excerpt(source_text))]
    UnknownVariable {
        /// The whole source text.
        source_text: String,
        /// The unknown name.
        name: String,
        /// The allowed variables, comma separated.
        allowed: String,
    },
    /// A function name that is not in the language.
    #[error(
        "unknown function `{}` in `{}` (known: sin cos tan exp ln sqrt abs sgn sat)",
        excerpt(name),
        excerpt(source_text)
    )]
    UnknownFunction {
        /// The whole source text.
        source_text: String,
        /// The unknown name.
        name: String,
    },
}

/// The text itself when short, else its first 60 characters and its length: an error message
/// stays one readable line whatever the size of the input.
fn excerpt(text: &str) -> String {
    const SHOWN: usize = 60;
    match text.char_indices().nth(SHOWN) {
        None => text.to_string(),
        Some((cut, _)) => format!("{}... ({} bytes in all)", &text[..cut], text.len()),
    }
}

/// A built-in function of one argument.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Func {
    /// $\sin$
    Sin,
    /// $\cos$
    Cos,
    /// $\tan$
    Tan,
    /// $e^x$
    Exp,
    /// natural logarithm
    Ln,
    /// $\sqrt{x}$
    Sqrt,
    /// $|x|$
    Abs,
    /// sign, with $\operatorname{sgn}(0) = 0$
    Sgn,
    /// $\operatorname{clamp}(x, -1, 1)$
    Sat,
    /// derivative of `sat`: 1 for $|x| < 1$, else 0 (appears only in derivatives)
    SatSlope,
}

impl Func {
    fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Exp => "exp",
            Func::Ln => "ln",
            Func::Sqrt => "sqrt",
            Func::Abs => "abs",
            Func::Sgn => "sgn",
            Func::Sat => "sat",
            Func::SatSlope => "satslope",
        }
    }

    fn from_name(s: &str) -> Option<Func> {
        Some(match s {
            "sin" => Func::Sin,
            "cos" => Func::Cos,
            "tan" => Func::Tan,
            "exp" => Func::Exp,
            "ln" => Func::Ln,
            "sqrt" => Func::Sqrt,
            "abs" => Func::Abs,
            "sgn" => Func::Sgn,
            "sat" => Func::Sat,
            "satslope" => Func::SatSlope,
            _ => return None,
        })
    }

    /// Applies the function to a number.
    #[inline]
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Tan => x.tan(),
            Func::Exp => x.exp(),
            Func::Ln => x.ln(),
            Func::Sqrt => x.sqrt(),
            Func::Abs => x.abs(),
            Func::Sgn => {
                if x > 0.0 {
                    1.0
                } else if x < 0.0 {
                    -1.0
                } else if x == 0.0 {
                    0.0
                } else {
                    f64::NAN
                }
            }
            Func::Sat => {
                if x.is_nan() {
                    f64::NAN
                } else {
                    x.clamp(-1.0, 1.0)
                }
            }
            Func::SatSlope => {
                if x.is_nan() {
                    f64::NAN
                } else if x.abs() < 1.0 {
                    1.0
                } else {
                    0.0
                }
            }
        }
    }

    /// Whether the function is discontinuous somewhere (`sgn`, and `satslope`).
    pub fn is_discontinuous(self) -> bool {
        matches!(self, Func::Sgn | Func::SatSlope)
    }
}

/// An expression tree over numbered variables.
#[derive(Debug, Clone, PartialEq)]
pub enum Expr {
    /// A number.
    Num(f64),
    /// The variable with this index in the variable list the expression was parsed with.
    Var(usize),
    /// $-a$
    Neg(Box<Expr>),
    /// $a + b$
    Add(Box<Expr>, Box<Expr>),
    /// $a - b$
    Sub(Box<Expr>, Box<Expr>),
    /// $a b$
    Mul(Box<Expr>, Box<Expr>),
    /// $a / b$
    Div(Box<Expr>, Box<Expr>),
    /// $a^b$
    Pow(Box<Expr>, Box<Expr>),
    /// $f(a)$
    Call(Func, Box<Expr>),
}

/// An expression together with the names of its variables (for printing), and the same
/// expression compiled to a postfix program for fast evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct Function {
    expr: Expr,
    vars: Vec<String>,
    source: String,
    program: Program,
}

/// A binary operation of a compiled expression.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Bin {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
}

impl Bin {
    #[inline(always)]
    fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            Bin::Add => a + b,
            Bin::Sub => a - b,
            Bin::Mul => a * b,
            Bin::Div => a / b,
            Bin::Pow => pow(a, b),
        }
    }
}

/// One instruction of a compiled expression: postfix, evaluated on a small stack whose top is
/// held in a register. A number or a variable that is an operand of a binary operation is
/// folded into it (`BinNum`, `NumBin`, `BinVar`, `VarBin`), which leaves the operation, its
/// operands and their order unchanged, so that the value is the tree's to the bit.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Op {
    Num(f64),
    Var(usize),
    Neg,
    /// top = below ∘ top
    Bin(Bin),
    /// top = top ∘ c
    BinNum(Bin, f64),
    /// top = c ∘ top
    NumBin(f64, Bin),
    /// top = top ∘ x_i
    BinVar(Bin, usize),
    /// top = x_i ∘ top
    VarBin(usize, Bin),
    PowI(i32),
    Call(Func),
}

/// A postfix program and the stack depth it needs.
#[derive(Debug, Clone, PartialEq, Default)]
struct Program {
    ops: Vec<Op>,
    depth: usize,
}

/// Largest stack the fast evaluator uses; deeper programs fall back to the tree.
const STACK: usize = 32;

impl Program {
    fn compile(e: &Expr) -> Program {
        /// A leaf operand that folds into the operation using it.
        enum Leaf {
            Num(f64),
            Var(usize),
        }
        fn leaf(e: &Expr) -> Option<Leaf> {
            match e {
                Expr::Num(v) => Some(Leaf::Num(*v)),
                Expr::Var(i) => Some(Leaf::Var(*i)),
                _ => None,
            }
        }
        fn go(e: &Expr, ops: &mut Vec<Op>) -> usize {
            match e {
                Expr::Num(v) => {
                    ops.push(Op::Num(*v));
                    1
                }
                Expr::Var(i) => {
                    ops.push(Op::Var(*i));
                    1
                }
                Expr::Neg(a) => {
                    let d = go(a, ops);
                    ops.push(Op::Neg);
                    d
                }
                Expr::Call(f, a) => {
                    let d = go(a, ops);
                    ops.push(Op::Call(*f));
                    d
                }
                Expr::Pow(a, c) if matches!(**c, Expr::Num(n) if n == n.trunc() && n.abs() <= 1024.0) => {
                    let d = go(a, ops);
                    if let Expr::Num(n) = **c {
                        ops.push(Op::PowI(n as i32));
                    }
                    d
                }
                Expr::Add(a, c) | Expr::Sub(a, c) | Expr::Mul(a, c) | Expr::Div(a, c) | Expr::Pow(a, c) => {
                    let bin = match e {
                        Expr::Add(..) => Bin::Add,
                        Expr::Sub(..) => Bin::Sub,
                        Expr::Mul(..) => Bin::Mul,
                        Expr::Div(..) => Bin::Div,
                        _ => Bin::Pow,
                    };
                    // A leaf on the right folds into the operation; a leaf on the left too,
                    // once the right operand is on the stack (the order of the operands is
                    // kept: `NumBin` computes c ∘ top).
                    match (leaf(a), leaf(c)) {
                        (_, Some(r)) => {
                            let d = go(a, ops);
                            ops.push(match r {
                                Leaf::Num(v) => Op::BinNum(bin, v),
                                Leaf::Var(i) => Op::BinVar(bin, i),
                            });
                            d
                        }
                        (Some(l), None) => {
                            let d = go(c, ops);
                            ops.push(match l {
                                Leaf::Num(v) => Op::NumBin(v, bin),
                                Leaf::Var(i) => Op::VarBin(i, bin),
                            });
                            d
                        }
                        (None, None) => {
                            let da = go(a, ops);
                            let dc = go(c, ops);
                            ops.push(Op::Bin(bin));
                            da.max(dc + 1)
                        }
                    }
                }
            }
        }
        let mut ops = Vec::new();
        let depth = go(e, &mut ops);
        Program { ops, depth }
    }

    #[inline]
    fn eval(&self, x: &[f64]) -> f64 {
        let var = |i: usize| x.get(i).copied().unwrap_or(0.0);
        // The top of the stack lives in `top`; `st[..sp]` holds the rest (its first slot the
        // initial, unused `top`).
        let mut st = [0.0f64; STACK + 1];
        let mut sp = 0usize;
        let mut top = 0.0f64;
        for op in &self.ops {
            match *op {
                Op::Num(v) => {
                    st[sp] = top;
                    sp += 1;
                    top = v;
                }
                Op::Var(i) => {
                    st[sp] = top;
                    sp += 1;
                    top = var(i);
                }
                Op::Neg => top = -top,
                Op::Call(f) => top = f.apply(top),
                Op::PowI(n) => top = top.powi(n),
                Op::Bin(b) => {
                    sp -= 1;
                    top = b.apply(st[sp], top);
                }
                Op::BinNum(b, c) => top = b.apply(top, c),
                Op::NumBin(c, b) => top = b.apply(c, top),
                Op::BinVar(b, i) => top = b.apply(top, var(i)),
                Op::VarBin(i, b) => top = b.apply(var(i), top),
            }
        }
        top
    }
}

impl Function {
    /// Parses `src` with the variables `vars` (their order fixes the argument order of
    /// [`Function::eval`]).
    ///
    /// # Errors
    /// [`ExprError`] naming the position or the unknown name.
    pub fn parse(src: &str, vars: &[&str]) -> Result<Self, ExprError> {
        let expr = parse::parse(src, vars)?;
        let program = Program::compile(&expr);
        Ok(Function { expr, vars: vars.iter().map(|s| s.to_string()).collect(), source: src.to_string(), program })
    }

    /// From a tree and variable names.
    pub fn from_expr(expr: Expr, vars: &[&str]) -> Self {
        let source = Printer { e: &expr, vars: &vars.iter().map(|s| s.to_string()).collect::<Vec<_>>() }.to_string();
        let program = Program::compile(&expr);
        Function { expr, vars: vars.iter().map(|s| s.to_string()).collect(), source, program }
    }

    /// The tree.
    pub fn expr(&self) -> &Expr {
        &self.expr
    }

    /// The variable names.
    pub fn vars(&self) -> &[String] {
        &self.vars
    }

    /// The text it was parsed from (or a printed form for derived functions).
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Evaluates at `x` (one value per variable; missing values count as 0).
    #[inline]
    pub fn eval(&self, x: &[f64]) -> f64 {
        if self.program.depth <= STACK {
            self.program.eval(x)
        } else {
            self.expr.eval(x)
        }
    }

    /// The partial derivative with respect to variable `i`, simplified.
    pub fn derivative(&self, i: usize) -> Function {
        let d = self.expr.derivative(i);
        let names: Vec<&str> = self.vars.iter().map(|s| s.as_str()).collect();
        Function::from_expr(d, &names)
    }

    /// Whether the variable with index `i` occurs.
    pub fn uses(&self, i: usize) -> bool {
        self.expr.uses(i)
    }

    /// Whether a discontinuous function (`sgn`) occurs.
    pub fn is_discontinuous(&self) -> bool {
        self.expr.is_discontinuous()
    }

    /// Whether the expression is smooth wherever it is defined (no `abs`, `sgn` or `sat`).
    pub fn is_smooth(&self) -> bool {
        fn walk(e: &Expr) -> bool {
            match e {
                Expr::Num(_) | Expr::Var(_) => true,
                Expr::Call(f, a) => !matches!(f, Func::Abs | Func::Sgn | Func::Sat | Func::SatSlope) && walk(a),
                Expr::Neg(a) => walk(a),
                Expr::Add(a, c) | Expr::Sub(a, c) | Expr::Mul(a, c) | Expr::Div(a, c) | Expr::Pow(a, c) => {
                    walk(a) && walk(c)
                }
            }
        }
        walk(&self.expr)
    }

    /// The arguments $s_k$ of the `sgn` calls, in evaluation order: the switching surfaces
    /// $s_k(x) = 0$ of a discontinuous field.
    pub fn switching_functions(&self) -> Vec<Function> {
        let mut out = Vec::new();
        self.expr.collect_sgn(&mut out);
        let names: Vec<&str> = self.vars.iter().map(|s| s.as_str()).collect();
        out.into_iter().map(|e| Function::from_expr(e, &names)).collect()
    }

    /// The functions whose zeros are the kinks of the expression (where it is continuous but
    /// its derivative jumps or is unbounded): $a$ of each $|a|$ and $\sqrt{a}$, $a - 1$ and
    /// $a + 1$ of each $\operatorname{sat}(a)$ (and of its derivative), $a$ of each $a^c$ with a
    /// non-integer exponent. The jumps are [`Function::switching_functions`].
    pub fn kink_functions(&self) -> Vec<Function> {
        let mut out = Vec::new();
        self.expr.collect_kinks(&mut out);
        let names: Vec<&str> = self.vars.iter().map(|s| s.as_str()).collect();
        out.into_iter().map(|e| Function::from_expr(e, &names)).collect()
    }

    /// Evaluates with the `k`-th `sgn` call replaced by `signs[k]` where given (Filippov's
    /// one-sided fields); calls beyond the list are evaluated normally.
    pub fn eval_with_signs(&self, x: &[f64], signs: &[f64]) -> f64 {
        let mut k = 0;
        self.expr.eval_signs(x, signs, &mut k)
    }
}

impl fmt::Display for Function {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", Printer { e: &self.expr, vars: &self.vars })
    }
}

fn b(e: Expr) -> Box<Expr> {
    Box::new(e)
}

impl Expr {
    /// The depth of the tree (a leaf has depth 1), computed without recursion.
    pub fn depth(&self) -> usize {
        let mut deepest = 0;
        let mut stack = vec![(self, 1usize)];
        while let Some((e, d)) = stack.pop() {
            deepest = deepest.max(d);
            match e {
                Expr::Num(_) | Expr::Var(_) => {}
                Expr::Neg(a) | Expr::Call(_, a) => stack.push((a, d + 1)),
                Expr::Add(a, c) | Expr::Sub(a, c) | Expr::Mul(a, c) | Expr::Div(a, c) | Expr::Pow(a, c) => {
                    stack.push((a, d + 1));
                    stack.push((c, d + 1));
                }
            }
        }
        deepest
    }

    /// The number of nodes of the tree (numbers, variables and operations), computed without
    /// recursion: the cost of one evaluation.
    pub fn size(&self) -> usize {
        let mut count = 0;
        let mut stack = vec![self];
        while let Some(e) = stack.pop() {
            count += 1;
            match e {
                Expr::Num(_) | Expr::Var(_) => {}
                Expr::Neg(a) | Expr::Call(_, a) => stack.push(a),
                Expr::Add(a, c) | Expr::Sub(a, c) | Expr::Mul(a, c) | Expr::Div(a, c) | Expr::Pow(a, c) => {
                    stack.push(a);
                    stack.push(c);
                }
            }
        }
        count
    }

    /// Evaluates with `x[i]` for `Var(i)`.
    pub fn eval(&self, x: &[f64]) -> f64 {
        match self {
            Expr::Num(v) => *v,
            Expr::Var(i) => x.get(*i).copied().unwrap_or(0.0),
            Expr::Neg(a) => -a.eval(x),
            Expr::Add(a, c) => a.eval(x) + c.eval(x),
            Expr::Sub(a, c) => a.eval(x) - c.eval(x),
            Expr::Mul(a, c) => a.eval(x) * c.eval(x),
            Expr::Div(a, c) => a.eval(x) / c.eval(x),
            Expr::Pow(a, c) => pow(a.eval(x), c.eval(x)),
            Expr::Call(f, a) => f.apply(a.eval(x)),
        }
    }

    fn collect_sgn(&self, out: &mut Vec<Expr>) {
        match self {
            Expr::Num(_) | Expr::Var(_) => {}
            Expr::Call(Func::Sgn, a) => {
                a.collect_sgn(out);
                out.push((**a).clone());
            }
            Expr::Neg(a) | Expr::Call(_, a) => a.collect_sgn(out),
            Expr::Add(a, c) | Expr::Sub(a, c) | Expr::Mul(a, c) | Expr::Div(a, c) | Expr::Pow(a, c) => {
                a.collect_sgn(out);
                c.collect_sgn(out);
            }
        }
    }

    fn collect_kinks(&self, out: &mut Vec<Expr>) {
        match self {
            Expr::Num(_) | Expr::Var(_) => {}
            Expr::Call(f, a) => {
                a.collect_kinks(out);
                match f {
                    Func::Abs | Func::Sqrt => out.push((**a).clone()),
                    Func::Sat | Func::SatSlope => {
                        out.push(Expr::Sub(a.clone(), b(Expr::Num(1.0))));
                        out.push(Expr::Add(a.clone(), b(Expr::Num(1.0))));
                    }
                    _ => {}
                }
            }
            Expr::Neg(a) => a.collect_kinks(out),
            Expr::Pow(a, c) => {
                a.collect_kinks(out);
                c.collect_kinks(out);
                if !matches!(**c, Expr::Num(n) if n == n.trunc()) {
                    out.push((**a).clone());
                }
            }
            Expr::Add(a, c) | Expr::Sub(a, c) | Expr::Mul(a, c) | Expr::Div(a, c) => {
                a.collect_kinks(out);
                c.collect_kinks(out);
            }
        }
    }

    fn eval_signs(&self, x: &[f64], signs: &[f64], k: &mut usize) -> f64 {
        match self {
            Expr::Num(v) => *v,
            Expr::Var(i) => x.get(*i).copied().unwrap_or(0.0),
            Expr::Neg(a) => -a.eval_signs(x, signs, k),
            Expr::Add(a, c) => a.eval_signs(x, signs, k) + c.eval_signs(x, signs, k),
            Expr::Sub(a, c) => a.eval_signs(x, signs, k) - c.eval_signs(x, signs, k),
            Expr::Mul(a, c) => a.eval_signs(x, signs, k) * c.eval_signs(x, signs, k),
            Expr::Div(a, c) => a.eval_signs(x, signs, k) / c.eval_signs(x, signs, k),
            Expr::Pow(a, c) => pow(a.eval_signs(x, signs, k), c.eval_signs(x, signs, k)),
            Expr::Call(Func::Sgn, a) => {
                let v = a.eval_signs(x, signs, k);
                let idx = *k;
                *k += 1;
                signs.get(idx).copied().unwrap_or_else(|| Func::Sgn.apply(v))
            }
            Expr::Call(f, a) => f.apply(a.eval_signs(x, signs, k)),
        }
    }

    /// Interval extension: an enclosure of the range over the box `x`.
    pub fn eval_interval(&self, x: &[Interval]) -> Interval {
        match self {
            Expr::Num(v) => Interval::point(*v),
            Expr::Var(i) => x.get(*i).copied().unwrap_or(Interval::point(0.0)),
            Expr::Neg(a) => -a.eval_interval(x),
            Expr::Add(a, c) => a.eval_interval(x) + c.eval_interval(x),
            Expr::Sub(a, c) => a.eval_interval(x) - c.eval_interval(x),
            Expr::Mul(a, c) => {
                if a == c {
                    a.eval_interval(x).sqr()
                } else {
                    a.eval_interval(x) * c.eval_interval(x)
                }
            }
            Expr::Div(a, c) => a.eval_interval(x) / c.eval_interval(x),
            Expr::Pow(a, c) => match **c {
                Expr::Num(n) if n == n.trunc() && n.abs() < 64.0 => a.eval_interval(x).powi(n as i32),
                _ => Interval::entire(),
            },
            Expr::Call(f, a) => a.eval_interval(x).apply(*f),
        }
    }

    /// Whether `Var(i)` occurs.
    pub fn uses(&self, i: usize) -> bool {
        match self {
            Expr::Num(_) => false,
            Expr::Var(j) => *j == i,
            Expr::Neg(a) | Expr::Call(_, a) => a.uses(i),
            Expr::Add(a, c) | Expr::Sub(a, c) | Expr::Mul(a, c) | Expr::Div(a, c) | Expr::Pow(a, c) => {
                a.uses(i) || c.uses(i)
            }
        }
    }

    fn is_discontinuous(&self) -> bool {
        match self {
            Expr::Num(_) | Expr::Var(_) => false,
            Expr::Call(f, a) => f.is_discontinuous() || a.is_discontinuous(),
            Expr::Neg(a) => a.is_discontinuous(),
            Expr::Add(a, c) | Expr::Sub(a, c) | Expr::Mul(a, c) | Expr::Div(a, c) | Expr::Pow(a, c) => {
                a.is_discontinuous() || c.is_discontinuous()
            }
        }
    }

    /// $\partial/\partial x_i$, simplified (constants folded, zeros and ones removed).
    pub fn derivative(&self, i: usize) -> Expr {
        self.derivative_with(i, &Expr::simplify)
    }

    /// $\partial/\partial x_i$ by the same rules as [`Expr::derivative`], with `fold` applied to
    /// every derivative node instead of [`Expr::simplify`] (for instance a fold that keeps
    /// only exact constant arithmetic, for rigorous evaluation).
    pub fn derivative_with(&self, i: usize, fold: &dyn Fn(Expr) -> Expr) -> Expr {
        use Expr::*;
        let d = match self {
            Num(_) => Num(0.0),
            Var(j) => Num(if *j == i { 1.0 } else { 0.0 }),
            Neg(a) => Neg(b(a.derivative_with(i, fold))),
            Add(a, c) => Add(b(a.derivative_with(i, fold)), b(c.derivative_with(i, fold))),
            Sub(a, c) => Sub(b(a.derivative_with(i, fold)), b(c.derivative_with(i, fold))),
            Mul(a, c) => {
                Add(b(Mul(b(a.derivative_with(i, fold)), c.clone())), b(Mul(a.clone(), b(c.derivative_with(i, fold)))))
            }
            Div(a, c) => Div(
                b(Sub(
                    b(Mul(b(a.derivative_with(i, fold)), c.clone())),
                    b(Mul(a.clone(), b(c.derivative_with(i, fold)))),
                )),
                b(Pow(c.clone(), b(Num(2.0)))),
            ),
            Pow(a, c) => {
                if !c.uses(i) {
                    // d(a^c) = c a^(c-1) a'
                    Mul(
                        b(Mul(c.clone(), b(Pow(a.clone(), b(Sub(c.clone(), b(Num(1.0)))))))),
                        b(a.derivative_with(i, fold)),
                    )
                } else {
                    // d(a^c) = a^c (c' ln a + c a'/a)
                    Mul(
                        b(self.clone()),
                        b(Add(
                            b(Mul(b(c.derivative_with(i, fold)), b(Call(Func::Ln, a.clone())))),
                            b(Div(b(Mul(c.clone(), b(a.derivative_with(i, fold)))), a.clone())),
                        )),
                    )
                }
            }
            Call(f, a) => {
                let inner = a.derivative_with(i, fold);
                let outer = match f {
                    Func::Sin => Call(Func::Cos, a.clone()),
                    Func::Cos => Neg(b(Call(Func::Sin, a.clone()))),
                    Func::Tan => Add(b(Num(1.0)), b(Pow(b(Call(Func::Tan, a.clone())), b(Num(2.0))))),
                    Func::Exp => Call(Func::Exp, a.clone()),
                    Func::Ln => Div(b(Num(1.0)), a.clone()),
                    Func::Sqrt => Div(b(Num(0.5)), b(Call(Func::Sqrt, a.clone()))),
                    Func::Abs => Call(Func::Sgn, a.clone()),
                    Func::Sgn | Func::SatSlope => Num(0.0),
                    Func::Sat => Call(Func::SatSlope, a.clone()),
                };
                Mul(b(outer), b(inner))
            }
        };
        fold(d)
    }

    /// Constant folding and removal of additive zeros and multiplicative ones.
    #[allow(clippy::redundant_guards)] // guards on float values read more clearly than float patterns
    pub fn simplify(self) -> Expr {
        use Expr::*;
        match self {
            Neg(a) => match a.simplify() {
                Num(v) => Num(-v),
                Neg(x) => *x,
                x => Neg(b(x)),
            },
            Add(a, c) => match (a.simplify(), c.simplify()) {
                (Num(x), Num(y)) => Num(x + y),
                (Num(z), e) | (e, Num(z)) if z == 0.0 => e,
                (x, Neg(y)) => Sub(b(x), y),
                (x, y) => Add(b(x), b(y)),
            },
            Sub(a, c) => match (a.simplify(), c.simplify()) {
                (Num(x), Num(y)) => Num(x - y),
                (e, Num(z)) if z == 0.0 => e,
                (Num(z), e) if z == 0.0 => Neg(b(e)).simplify(),
                (x, Neg(y)) => Add(b(x), y),
                (x, y) => Sub(b(x), b(y)),
            },
            Mul(a, c) => match (a.simplify(), c.simplify()) {
                (Num(x), Num(y)) => Num(x * y),
                (Num(z), _) | (_, Num(z)) if z == 0.0 => Num(0.0),
                (Num(o), e) | (e, Num(o)) if o == 1.0 => e,
                (Num(o), e) | (e, Num(o)) if o == -1.0 => Neg(b(e)).simplify(),
                (Neg(x), Neg(y)) => Mul(x, y).simplify(),
                (Neg(x), y) | (y, Neg(x)) => Neg(b(Mul(x, b(y)).simplify())),
                (Num(x), Mul(p, q)) => match *p {
                    Num(y) => Mul(b(Num(x * y)), q),
                    p => Mul(b(Num(x)), b(Mul(b(p), q))),
                },
                (e, Num(x)) => Mul(b(Num(x)), b(e)),
                (x, y) => Mul(b(x), b(y)),
            },
            Div(a, c) => match (a.simplify(), c.simplify()) {
                (Num(x), Num(y)) if y != 0.0 => Num(x / y),
                (Num(z), _) if z == 0.0 => Num(0.0),
                (e, Num(o)) if o == 1.0 => e,
                (x, y) => Div(b(x), b(y)),
            },
            Pow(a, c) => match (a.simplify(), c.simplify()) {
                (Num(x), Num(y)) => Num(pow(x, y)),
                (_, Num(z)) if z == 0.0 => Num(1.0),
                (e, Num(o)) if o == 1.0 => e,
                (x, y) => Pow(b(x), b(y)),
            },
            Call(f, a) => match a.simplify() {
                Num(x) => Num(f.apply(x)),
                x => Call(f, b(x)),
            },
            e => e,
        }
    }
}

/// $x^y$ with integer exponents computed by repeated multiplication (exact signs for
/// negative bases).
pub fn pow(x: f64, y: f64) -> f64 {
    if y == y.trunc() && y.abs() <= 1024.0 {
        x.powi(y as i32)
    } else {
        x.powf(y)
    }
}

struct Printer<'a> {
    e: &'a Expr,
    vars: &'a [String],
}

fn prec(e: &Expr) -> u8 {
    match e {
        Expr::Add(..) | Expr::Sub(..) => 1,
        Expr::Mul(..) | Expr::Div(..) => 2,
        Expr::Neg(..) => 3,
        Expr::Pow(..) => 4,
        Expr::Num(v) if *v < 0.0 => 3,
        _ => 5,
    }
}

impl Printer<'_> {
    fn sub(&self, e: &Expr, min: u8, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = Printer { e, vars: self.vars };
        if prec(e) < min {
            write!(f, "({p})")
        } else {
            write!(f, "{p}")
        }
    }
}

impl fmt::Display for Printer<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.e {
            Expr::Num(v) => write!(f, "{v}"),
            Expr::Var(i) => write!(f, "{}", self.vars.get(*i).map(|s| s.as_str()).unwrap_or("?")),
            Expr::Neg(a) => {
                write!(f, "-")?;
                // A chain of negations prints as `--x`, not `-(-(x))`: the parentheses would
                // nest deeper than the parser allows for a long chain it accepted.
                if matches!(**a, Expr::Neg(_)) {
                    write!(f, "{}", Printer { e: a, vars: self.vars })
                } else {
                    self.sub(a, 4, f)
                }
            }
            Expr::Add(a, c) => {
                self.sub(a, 1, f)?;
                write!(f, " + ")?;
                self.sub(c, 2, f)
            }
            Expr::Sub(a, c) => {
                self.sub(a, 1, f)?;
                write!(f, " - ")?;
                self.sub(c, 2, f)
            }
            Expr::Mul(a, c) => {
                self.sub(a, 2, f)?;
                write!(f, "*")?;
                self.sub(c, 4, f)
            }
            Expr::Div(a, c) => {
                self.sub(a, 2, f)?;
                write!(f, "/")?;
                self.sub(c, 4, f)
            }
            Expr::Pow(a, c) => {
                self.sub(a, 5, f)?;
                write!(f, "^")?;
                self.sub(c, 4, f)
            }
            Expr::Call(func, a) => write!(f, "{}({})", func.name(), Printer { e: a, vars: self.vars }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::{abs_diff_eq, assert_abs_diff_eq};

    fn f(s: &str) -> Function {
        Function::parse(s, &["x1", "x2", "t"]).unwrap()
    }

    #[test]
    fn kink_functions_name_every_corner() {
        let kinks = f("abs(x1 - 1) + sat(2*x2) + sqrt(x1^2) + x1^1.5 + x2^2 + sgn(x1)").kink_functions();
        let names: Vec<String> = kinks.iter().map(|g| g.to_string()).collect();
        // abs's argument, sat's argument minus and plus one, sqrt's argument, the base of the
        // non-integer power; the integer power and sgn (a jump, not a kink) give none.
        assert_eq!(kinks.len(), 5, "{names:?}");
        for (g, at) in [(0, [1.0, 0.0]), (1, [0.0, 0.5]), (2, [0.0, -0.5]), (3, [0.0, 0.0]), (4, [0.0, 0.0])] {
            assert_eq!(kinks[g].eval(&[at[0], at[1], 0.0]), 0.0, "{} at {at:?}", names[g]);
        }
        // Away from the corners none vanishes.
        assert!(kinks.iter().all(|g| g.eval(&[0.3, 0.2, 0.0]) != 0.0), "{names:?}");
        assert!(f("x1^3 - sin(x2)").kink_functions().is_empty());
    }

    #[test]
    fn precedence_follows_the_file_format() {
        assert_eq!(f("-x1^2").eval(&[3.0, 0.0]), -9.0);
        assert_eq!(f("2^3^2").eval(&[]), 512.0);
        assert_eq!(f("2*3+4").eval(&[]), 10.0);
        assert_eq!(f("8/2/2").eval(&[]), 2.0);
        assert_eq!(f("1 - 2 - 3").eval(&[]), -4.0);
        assert_eq!(f("2^-1").eval(&[]), 0.5);
        assert_eq!(f("-2^2").eval(&[]), -4.0);
        assert_eq!(f("(-2)^2").eval(&[]), 4.0);
        assert!((f("pi").eval(&[]) - std::f64::consts::PI).abs() == 0.0);
        assert!((f("e").eval(&[]) - std::f64::consts::E).abs() == 0.0);
        assert_eq!(f("1e-3*1E3").eval(&[]), 1.0);
        assert_eq!(f(".5 + 0.5").eval(&[]), 1.0);
    }

    #[test]
    fn functions() {
        assert_eq!(f("sgn(0)").eval(&[]), 0.0);
        assert_eq!(f("sgn(-3)").eval(&[]), -1.0);
        assert_eq!(f("sat(2.5)").eval(&[]), 1.0);
        assert_eq!(f("sat(-0.25)").eval(&[]), -0.25);
        assert_eq!(f("abs(-2) + sqrt(4) + ln(e) + exp(0)").eval(&[]), 6.0);
        assert_abs_diff_eq!(f("sin(x1)^2 + cos(x1)^2").eval(&[0.7]), 1.0, epsilon = 1e-15);
        assert!((f("tan(x1)").eval(&[0.3]) - 0.3f64.tan()).abs() == 0.0);
    }

    #[test]
    fn errors_name_the_problem() {
        assert!(
            matches!(Function::parse("x1 + y", &["x1", "x2"]), Err(ExprError::UnknownVariable { name, .. }) if name == "y")
        );
        assert!(
            matches!(Function::parse("foo(x1)", &["x1"]), Err(ExprError::UnknownFunction { name, .. }) if name == "foo")
        );
        for bad in ["", "1 +", "(1", "1)", "x1 x2", "*2", "sin", "sin()", "1..2", "2 $ 3", "sin(1,2)"] {
            assert!(matches!(Function::parse(bad, &["x1", "x2"]), Err(ExprError::Syntax { .. })), "{bad}");
        }
    }

    #[test]
    fn pendulum_jacobian() {
        let g = f("-x2 - 10*sin(x1)");
        let d1 = g.derivative(0);
        let d2 = g.derivative(1);
        assert_eq!(d2.eval(&[0.3, 0.1]), -1.0);
        assert_abs_diff_eq!(d1.eval(&[0.3, 0.1]), -(10.0 * 0.3f64.cos()), epsilon = 1e-15);
        assert_eq!(d1.to_string(), "-(10*cos(x1))");
    }

    #[test]
    fn derivatives_match_central_differences() {
        let cases = [
            "x1*x2^3 - x1/(1 + x2^2)",
            "exp(-x1)*sin(2*x2)",
            "sqrt(1 + x1^2) + ln(2 + x2)",
            "x1^x2",
            "abs(x1)*sat(x2)",
            "tan(x1)*x2",
        ];
        for src in cases {
            let g = f(src);
            for p in [[0.3, 0.7], [1.1, -0.4], [-0.8, 0.45]] {
                for i in 0..2 {
                    let h = 1e-6;
                    let mut a = p;
                    let mut c = p;
                    a[i] += h;
                    c[i] -= h;
                    let fd = (g.eval(&a) - g.eval(&c)) / (2.0 * h);
                    let exact = g.derivative(i).eval(&p);
                    if !exact.is_nan() {
                        assert!(
                            abs_diff_eq!(fd, exact, epsilon = 1e-7 * (1.0 + exact.abs())),
                            "{src} d/dx{i} at {p:?}: {fd} vs {exact}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn compiled_programs_agree_with_the_tree() {
        for src in [
            "x1*x2^3 - x1/(1 + x2^2)",
            "-x1^2 - 10*sin(x1)*x2",
            "2^x1 + x2^-2",
            "sat(x1) + sgn(x2) - abs(t)",
            "((((x1+1)*2)-3)/4)^2",
        ] {
            let g = f(src);
            for p in [[0.3, 0.7, 1.3], [-1.1, -0.4, 2.0]] {
                let (a, b) = (g.eval(&p), g.expr().eval(&p));
                assert!(a == b || (a.is_nan() && b.is_nan()), "{src}: {a} vs {b}");
            }
        }
        // Deep nesting beyond the fast stack falls back to the tree.
        let deep = format!("{}x1{}", "(1+".repeat(60), ")".repeat(60));
        assert_eq!(f(&deep).eval(&[1.0]), 61.0);
    }

    /// The compiled program against the tree walk on 3 000 random trees (every operation,
    /// function and operand kind, leaves on either side of every operation), at 20 points
    /// each: the same bits, or NaN for both.
    #[test]
    fn compiled_programs_are_bit_identical_to_the_tree_on_random_trees() {
        let mut seed = 0x2545_F491_4F6C_DD1Du64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        fn tree(next: &mut dyn FnMut() -> u64, depth: usize) -> Expr {
            let r = next();
            if depth == 0 || r.is_multiple_of(7) {
                return match r % 3 {
                    0 => Expr::Num([0.25, -1.5, 2.0, 3.0, 0.1, -0.75][(r >> 8) as usize % 6]),
                    _ => Expr::Var((r >> 8) as usize % 3),
                };
            }
            let a = b(tree(next, depth - 1));
            match (r >> 4) % 8 {
                0 => Expr::Neg(a),
                1 => Expr::Call(
                    [
                        Func::Sin,
                        Func::Cos,
                        Func::Tan,
                        Func::Exp,
                        Func::Ln,
                        Func::Sqrt,
                        Func::Abs,
                        Func::Sgn,
                        Func::Sat,
                        Func::SatSlope,
                    ][(r >> 8) as usize % 10],
                    a,
                ),
                k => {
                    let c = b(tree(next, depth - 1));
                    match k {
                        2 => Expr::Add(a, c),
                        3 => Expr::Sub(a, c),
                        4 | 7 => Expr::Mul(a, c),
                        5 => Expr::Div(a, c),
                        _ => Expr::Pow(a, c),
                    }
                }
            }
        }
        for _ in 0..3000 {
            let e = tree(&mut next, 6);
            let g = Function::from_expr(e.clone(), &["x1", "x2", "t"]);
            for _ in 0..20 {
                let mut p = [0.0; 3];
                for v in p.iter_mut() {
                    *v = ((next() >> 11) as f64 / (1u64 << 53) as f64) * 6.0 - 3.0;
                }
                let (a, t) = (g.eval(&p), e.eval(&p));
                assert!(a.to_bits() == t.to_bits() || (a.is_nan() && t.is_nan()), "{g} at {p:?}: {a} vs {t}");
            }
        }
    }

    #[test]
    fn printing_round_trips() {
        for src in
            ["-x1^2", "x1 - (x2 - 1)", "x1/(x2*t)", "(x1 + 1)^2", "-(x1 + x2)", "2^3^2", "(2^3)^2", "-2*x1", "x1*-2"]
        {
            let g = f(src);
            let again = f(&g.to_string());
            for p in [[0.3, 0.7, 1.3], [1.1, -0.4, 2.0]] {
                assert_eq!(g.eval(&p), again.eval(&p), "{src} printed as {g}");
            }
        }
    }
}
