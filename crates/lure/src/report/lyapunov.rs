//! `lure vdot` and `lure roa`: a Lyapunov candidate's derivative, and a certified region of
//! attraction.

use crate::error::{Error, Result};
use crate::fmt::fmt9;
use crate::io::SystemFile;
use lure_expr::Function;
use lure_lyapunov::{
    check_negative, roa as estimate_roa, vdot as vdot_of, vdot_exact, LyapunovError, RoaEstimate, SignCheck,
};
use std::fmt;

/// $\dot V$ along a planar system and its sign on the window.
#[derive(Debug, Clone)]
pub struct VdotReport {
    /// $V$ as written.
    pub v: String,
    /// $\dot x_1$ as written.
    pub x1: String,
    /// $\dot x_2$ as written.
    pub x2: String,
    /// $\dot V$ as shown (simplified).
    pub vdot: Function,
    /// $\dot V$ with exact constants (what the sign check evaluates).
    pub vdot_exact: Function,
    /// The sign check on the window.
    pub check: SignCheck,
}

/// $\dot V$ for the candidate `v` (an expression in `x1`, `x2`, `t`) along a system file's
/// system, and its sign on the window.
///
/// # Errors
/// `v` does not parse (naming `--v`), or $\dot V$ is not finite on the window.
pub fn vdot(file: &SystemFile, v: &str) -> Result<VdotReport> {
    let vf = Function::parse(v, &["x1", "x2", "t"]).map_err(|e| Error::input(format!("--v: {e}")))?;
    let fs = file.system.functions();
    let shown = vdot_of(&vf, [&fs[0], &fs[1]]);
    let vd = vdot_exact(&vf, [&fs[0], &fs[1]]);
    let w = file.window;
    let s = check_negative(&vd, w.x1, w.x2).map_err(Error::input)?;
    if !s.max_vdot.is_finite() && s.counterexample.is_none() && !s.certified {
        return Err(Error::input("dV/dt is not finite on the window"));
    }
    Ok(VdotReport { v: v.into(), x1: file.x1.clone(), x2: file.x2.clone(), vdot: shown, vdot_exact: vd, check: s })
}

impl VdotReport {
    /// The JSON object of `lure vdot --json`.
    ///
    /// # Errors
    /// A non-finite number (an internal failure).
    #[cfg(feature = "serde")]
    pub fn to_json(&self) -> Result<serde_json::Value> {
        use crate::report::json::{num, obj};
        use serde_json::Value;
        let s = &self.check;
        let ce = match s.counterexample {
            Some(p) => Value::Array(vec![num(p[0], "a counterexample")?, num(p[1], "a counterexample")?]),
            None => Value::Null,
        };
        Ok(obj(vec![
            ("vdot", Value::from(self.vdot.to_string())),
            ("negative_definite", Value::Bool(s.negative_definite)),
            ("counterexample", ce),
            ("certified", Value::Bool(s.certified)),
            ("method", Value::from(s.method.as_str())),
        ]))
    }
}

impl fmt::Display for VdotReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (s, vd) = (&self.check, &self.vdot_exact);
        writeln!(f, "dV/dt for V = {} along x1' = {}, x2' = {}:", self.v, self.x1, self.x2)?;
        writeln!(f, "  dV/dt = {}", self.vdot)?;
        match (s.negative_definite, s.counterexample) {
            (true, _) => writeln!(f, "  negative at every x != 0 of the window: {}", s.method),
            (false, Some(p)) => writeln!(
                f,
                "  not negative definite: dV/dt({}, {}) = {:.6e} >= 0 (the sign proved by interval evaluation)",
                fmt9(p[0]),
                fmt9(p[1]),
                vd.eval(&[p[0], p[1], 0.0])
            ),
            (false, None) => {
                writeln!(f, "  {}", s.method)?;
                match s.uncertain_point {
                    Some(p) => writeln!(
                        f,
                        "  (in floating point dV/dt({}, {}) = {:.6e} >= 0, but its sign there is not certain)",
                        fmt9(p[0]),
                        fmt9(p[1]),
                        vd.eval(&[p[0], p[1], 0.0])
                    ),
                    None => {
                        writeln!(f, "  (every sample had dV/dt < 0, max {:.3e}: evidence, not a proof)", s.max_vdot)
                    }
                }
            }
        }
    }
}

/// A certified region-of-attraction estimate $\\{V \le c\\}$ of the origin.
#[derive(Debug, Clone, PartialEq)]
pub struct RoaReport {
    /// $\dot x_1$ as written.
    pub x1: String,
    /// $\dot x_2$ as written.
    pub x2: String,
    /// The estimate.
    pub estimate: RoaEstimate,
}

/// The region-of-attraction estimate of a system file (with its `[lyapunov] p`, if given).
///
/// # Errors
/// A malformed `lyapunov.p`, an origin that is not an equilibrium, or a failed computation.
pub fn roa(file: &SystemFile) -> Result<RoaReport> {
    let p = file.lyapunov_p()?;
    let fs = file.system.functions();
    let w = file.window;
    let est = estimate_roa([&fs[0], &fs[1]], p, w.x1, w.x2).map_err(|e| match e {
        LyapunovError::Invalid { .. } => Error::input(e),
        other => Error::internal(other),
    })?;
    Ok(RoaReport { x1: file.x1.clone(), x2: file.x2.clone(), estimate: est })
}

impl RoaReport {
    /// The JSON object of `lure roa --json`.
    ///
    /// # Errors
    /// A non-finite number (an internal failure).
    #[cfg(feature = "serde")]
    pub fn to_json(&self) -> Result<serde_json::Value> {
        use crate::report::json::{num, obj};
        use serde_json::Value;
        let est = &self.estimate;
        let pj = Value::Array(
            est.p
                .iter()
                .map(|r| Ok(Value::Array(vec![num(r[0], "P")?, num(r[1], "P")?])))
                .collect::<Result<Vec<_>>>()?,
        );
        Ok(obj(vec![
            ("p", pj),
            ("c", num(est.c, "c")?),
            ("limited_by", Value::from(est.limited_by.name())),
            ("certified", Value::Bool(est.certified)),
            ("method", Value::from(est.method.as_str())),
            ("candidate", num(est.candidate.min(f64::MAX), "the candidate")?),
            ("window_c", num(est.window_c, "the window bound")?),
        ]))
    }
}

impl fmt::Display for RoaReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let est = &self.estimate;
        writeln!(f, "Region of attraction of the origin of x1' = {}, x2' = {}", self.x1, self.x2)?;
        writeln!(
            f,
            "  V = x'Px with P = [[{}, {}], [{}, {}]]",
            fmt9(est.p[0][0]),
            fmt9(est.p[0][1]),
            fmt9(est.p[1][0]),
            fmt9(est.p[1][1])
        )?;
        writeln!(
            f,
            "  {{V <= {}}} is inside the window and inside {{dV/dt < 0}} (limited by {})",
            fmt9(est.c),
            est.limited_by.name()
        )?;
        writeln!(
            f,
            "  {}",
            if est.certified { "certified by interval arithmetic" } else { "not certified (sampled only)" }
        )?;
        writeln!(f, "  {}", est.method)
    }
}

/// The work budget of `lure vdot` on an $n$-state file (boxes of the branch and bound).
pub const VDOT_N_BOXES: usize = 200_000;

/// $\dot V$ along an $n$-state system (at its nominal inputs) and its sign on the window.
#[derive(Debug, Clone)]
pub struct VdotStatesReport {
    /// $V$ as written.
    pub v: String,
    /// $\dot x_k$ as written.
    pub states: Vec<String>,
    /// $\dot V$ as shown (simplified).
    pub vdot: Function,
    /// $\dot V$ with exact constants (what the sign check evaluates).
    pub vdot_exact: Function,
    /// The sign check on the window.
    pub check: lure_lyapunov::SignCheckN,
}

/// $\dot V$ for the candidate `v` (an expression in `x1 ... xn`) along an $n$-state file's
/// system $f(x, u^0)$, and its sign on the window by [`lure_lyapunov::check_negative_n`]
/// within [`VDOT_N_BOXES`] boxes.
///
/// # Errors
/// `v` does not parse (naming `--v`); a right-hand side that uses `t`.
pub fn vdot_states(file: &crate::io::StateSystemFile, v: &str) -> Result<VdotStatesReport> {
    let n = file.states();
    let names: Vec<String> = (1..=n).map(|i| format!("x{i}")).collect();
    let vars: Vec<&str> = names.iter().map(String::as_str).collect();
    let vf = Function::parse(v, &vars).map_err(|e| Error::input(format!("--v: {e}")))?;
    let fs = file.system.vector_field().map_err(|e| Error::input(format!("system: {e}")))?;
    let refs: Vec<&Function> = fs.iter().collect();
    let shown = lure_lyapunov::vdot_n(&vf, &refs, &vars);
    let vd = lure_lyapunov::vdot_exact_n(&vf, &refs, &vars);
    let window: Vec<[f64; 2]> = file.window_sides.iter().map(|&(lo, hi)| [lo, hi]).collect();
    let check = lure_lyapunov::check_negative_n(&vd, &window, VDOT_N_BOXES).map_err(Error::input)?;
    Ok(VdotStatesReport { v: v.into(), states: file.states.clone(), vdot: shown, vdot_exact: vd, check })
}

impl VdotStatesReport {
    /// The JSON object of `lure vdot --json` for an $n$-state file (the fields of the planar
    /// report, `counterexample` with $n$ coordinates, and `boxes`).
    ///
    /// # Errors
    /// A non-finite number (an internal failure).
    #[cfg(feature = "serde")]
    pub fn to_json(&self) -> Result<serde_json::Value> {
        use crate::report::json::{arr, obj};
        use serde_json::Value;
        let s = &self.check;
        let ce = match &s.counterexample {
            Some(p) => arr(p, "a counterexample")?,
            None => Value::Null,
        };
        Ok(obj(vec![
            ("vdot", Value::from(self.vdot.to_string())),
            ("negative_definite", Value::Bool(s.negative_definite)),
            ("counterexample", ce),
            ("certified", Value::Bool(s.certified)),
            ("method", Value::from(s.method.as_str())),
            ("boxes", Value::from(s.boxes)),
        ]))
    }
}

impl fmt::Display for VdotStatesReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = &self.check;
        let eqs: Vec<String> = self.states.iter().enumerate().map(|(i, e)| format!("x{}' = {e}", i + 1)).collect();
        writeln!(f, "dV/dt for V = {} along the {}-state system {}:", self.v, self.states.len(), eqs.join(", "))?;
        writeln!(f, "  dV/dt = {}", self.vdot)?;
        match (s.negative_definite, &s.counterexample) {
            (true, _) => writeln!(f, "  negative at every x != 0 of the window: {}", s.method),
            (false, Some(p)) => {
                let xs: Vec<String> = p.iter().map(|v| fmt9(*v)).collect();
                writeln!(
                    f,
                    "  not negative definite: dV/dt({}) = {:.6e} >= 0 (the sign proved by interval evaluation)",
                    xs.join(", "),
                    self.vdot_exact.eval(p)
                )?;
                writeln!(f, "  {}", s.method)
            }
            (false, None) => {
                writeln!(f, "  {}", s.method)?;
                writeln!(f, "  (the largest sampled dV/dt away from 0 is {:.3e}: evidence, not a proof)", s.max_vdot)
            }
        }
    }
}
