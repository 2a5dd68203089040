//! Recursive-descent parser for the grammar in the crate documentation.

use crate::{b, Expr, ExprError, Func};

struct Parser<'a> {
    src: &'a str,
    bytes: &'a [u8],
    pos: usize,
    vars: &'a [&'a str],
    depth: usize,
}

/// Nesting bound: deeper input is rejected instead of overflowing the stack.
const MAX_DEPTH: usize = 200;

/// Longest run of terms (or factors) kept as the left-to-right chain the text describes;
/// longer runs are chains of this length joined in a balanced tree, so that the tree's depth
/// grows with the logarithm of the length, not with the length.
const CHAIN: usize = 16;

/// Bound on the depth of the parsed tree (every later pass — evaluation, derivatives,
/// printing — recurses over it).
pub(crate) const MAX_TREE_DEPTH: usize = 600;

/// Which operators a chain joins.
#[derive(Clone, Copy)]
enum Chain {
    /// `+` and `-`.
    Sum,
    /// `*` and `/`.
    Product,
}

/// `a op b`, where `inverse` selects `-` (or `/`) instead of `+` (or `*`).
fn join(kind: Chain, a: Expr, inverse: bool, c: Expr) -> Expr {
    match (kind, inverse) {
        (Chain::Sum, false) => Expr::Add(b(a), b(c)),
        (Chain::Sum, true) => Expr::Sub(b(a), b(c)),
        (Chain::Product, false) => Expr::Mul(b(a), b(c)),
        (Chain::Product, true) => Expr::Div(b(a), b(c)),
    }
}

/// The expression `t0 op1 t1 op2 t2 ...` (the first operand has `inverse == false`).
///
/// Up to [`CHAIN`] operands give the left-deep tree of left-to-right evaluation. Longer runs
/// are cut into chains of [`CHAIN`] operands and joined pairwise: a chain whose first operand
/// is subtracted (divided) is built with the signs of its other operands flipped and then
/// subtracted (divided) as a whole, which is the same expression.
fn chain(operands: Vec<(bool, Expr)>, kind: Chain) -> Expr {
    // (inverse, tree): the value is `tree`, or its negation (reciprocal) when `inverse`.
    let mut level: Vec<(bool, Expr)> = Vec::with_capacity(operands.len() / CHAIN + 1);
    let mut it = operands.into_iter().peekable();
    while let Some((lead, first)) = it.next() {
        let mut acc = first;
        for _ in 1..CHAIN {
            match it.next() {
                Some((inv, e)) => acc = join(kind, acc, inv != lead, e),
                None => break,
            }
        }
        level.push((lead, acc));
    }
    while level.len() > 1 {
        let mut next = Vec::with_capacity(level.len() / 2 + 1);
        let mut pairs = level.into_iter();
        while let Some((i1, t1)) = pairs.next() {
            match pairs.next() {
                // s1 t1 + s2 t2 = s1 (t1 + s1 s2 t2)
                Some((i2, t2)) => next.push((i1, join(kind, t1, i1 != i2, t2))),
                None => next.push((i1, t1)),
            }
        }
        level = next;
    }
    match level.pop() {
        Some((false, e)) => e,
        Some((true, e)) => match kind {
            Chain::Sum => Expr::Neg(b(e)),
            Chain::Product => Expr::Div(b(Expr::Num(1.0)), b(e)),
        },
        None => Expr::Num(0.0),
    }
}

pub(crate) fn parse(src: &str, vars: &[&str]) -> Result<Expr, ExprError> {
    let mut p = Parser { src, bytes: src.as_bytes(), pos: 0, vars, depth: 0 };
    let e = p.expr()?;
    p.skip_ws();
    if p.pos < p.bytes.len() {
        return Err(p.err("unexpected input after the end of the expression"));
    }
    let depth = e.depth();
    if depth > MAX_TREE_DEPTH {
        p.pos = 0;
        return Err(p.err(&format!("expression nested too deeply (depth {depth}, at most {MAX_TREE_DEPTH})")));
    }
    Ok(e)
}

impl Parser<'_> {
    fn err(&self, message: &str) -> ExprError {
        ExprError::Syntax { source_text: self.src.to_string(), position: self.pos, message: message.to_string() }
    }

    fn skip_ws(&mut self) {
        while self.pos < self.bytes.len() && self.bytes[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
    }

    fn peek(&mut self) -> Option<u8> {
        self.skip_ws();
        self.bytes.get(self.pos).copied()
    }

    fn eat(&mut self, c: u8) -> bool {
        if self.peek() == Some(c) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    fn enter(&mut self) -> Result<(), ExprError> {
        self.depth += 1;
        if self.depth > MAX_DEPTH {
            return Err(self.err("expression nested too deeply"));
        }
        Ok(())
    }

    fn expr(&mut self) -> Result<Expr, ExprError> {
        self.enter()?;
        // A flat list of terms, not a left-deep tree: a sum of any length keeps a bounded depth.
        let mut terms = vec![(false, self.term()?)];
        loop {
            if self.eat(b'+') {
                terms.push((false, self.term()?));
            } else if self.eat(b'-') {
                terms.push((true, self.term()?));
            } else {
                break;
            }
        }
        self.depth -= 1;
        Ok(chain(terms, Chain::Sum))
    }

    fn term(&mut self) -> Result<Expr, ExprError> {
        let mut factors = vec![(false, self.unary()?)];
        loop {
            if self.eat(b'*') {
                factors.push((false, self.unary()?));
            } else if self.eat(b'/') {
                factors.push((true, self.unary()?));
            } else {
                break;
            }
        }
        Ok(chain(factors, Chain::Product))
    }

    fn unary(&mut self) -> Result<Expr, ExprError> {
        self.enter()?;
        let e = if self.eat(b'-') {
            Expr::Neg(b(self.unary()?))
        } else if self.eat(b'+') {
            self.unary()?
        } else {
            self.power()?
        };
        self.depth -= 1;
        Ok(e)
    }

    fn power(&mut self) -> Result<Expr, ExprError> {
        let base = self.atom()?;
        if self.eat(b'^') {
            // Right associative; the exponent may carry its own sign (2^-1).
            let exp = self.unary()?;
            return Ok(Expr::Pow(b(base), b(exp)));
        }
        Ok(base)
    }

    fn atom(&mut self) -> Result<Expr, ExprError> {
        match self.peek() {
            None => Err(self.err("expected a number, a name or '('")),
            Some(b'(') => {
                self.pos += 1;
                let e = self.expr()?;
                if !self.eat(b')') {
                    return Err(self.err("expected ')'"));
                }
                Ok(e)
            }
            Some(c) if c.is_ascii_digit() || c == b'.' => self.number(),
            Some(c) if c.is_ascii_alphabetic() || c == b'_' => self.name(),
            Some(_) => Err(self.err("expected a number, a name or '('")),
        }
    }

    fn number(&mut self) -> Result<Expr, ExprError> {
        let start = self.pos;
        let bytes = self.bytes;
        let mut i = self.pos;
        while i < bytes.len() && (bytes[i].is_ascii_digit() || bytes[i] == b'.') {
            i += 1;
        }
        if i < bytes.len() && (bytes[i] == b'e' || bytes[i] == b'E') {
            let mut j = i + 1;
            if j < bytes.len() && (bytes[j] == b'+' || bytes[j] == b'-') {
                j += 1;
            }
            if j < bytes.len() && bytes[j].is_ascii_digit() {
                while j < bytes.len() && bytes[j].is_ascii_digit() {
                    j += 1;
                }
                i = j;
            }
        }
        let text = &self.src[start..i];
        match text.parse::<f64>() {
            Ok(v) if v.is_finite() => {
                self.pos = i;
                Ok(Expr::Num(v))
            }
            _ => Err(self.err(&format!("`{text}` is not a finite number"))),
        }
    }

    fn name(&mut self) -> Result<Expr, ExprError> {
        let start = self.pos;
        let mut i = self.pos;
        while i < self.bytes.len() && (self.bytes[i].is_ascii_alphanumeric() || self.bytes[i] == b'_') {
            i += 1;
        }
        let name = &self.src[start..i];
        self.pos = i;
        if self.peek() == Some(b'(') {
            let Some(func) = Func::from_name(name) else {
                return Err(ExprError::UnknownFunction { source_text: self.src.to_string(), name: name.to_string() });
            };
            self.pos += 1;
            let arg = self.expr()?;
            if !self.eat(b')') {
                return Err(self.err("expected ')' after the function's argument"));
            }
            return Ok(Expr::Call(func, b(arg)));
        }
        if let Some(i) = self.vars.iter().position(|v| *v == name) {
            return Ok(Expr::Var(i));
        }
        match name {
            "pi" => Ok(Expr::Num(std::f64::consts::PI)),
            "e" => Ok(Expr::Num(std::f64::consts::E)),
            _ if Func::from_name(name).is_some() => {
                Err(self.err(&format!("function `{name}` needs an argument in parentheses")))
            }
            _ => Err(ExprError::UnknownVariable {
                source_text: self.src.to_string(),
                name: name.to_string(),
                allowed: self.vars.join(", "),
            }),
        }
    }
}
