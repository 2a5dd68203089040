//! `lure roa` on $n$-state files ($n \le 4$), and Krasovskii's test (`lure roa --krasovskii`)
//! on planar and $n$-state files.

use crate::error::{Error, Result};
use crate::fmt::fmt9;
use crate::io::{StateSystemFile, SystemFile};
use lure_expr::Function;
use lure_lyapunov::nalgebra_reexport::DMatrix;
use lure_lyapunov::roa_n::{roa_n, QuadraticForm, RoaEstimateN, DEFAULT_ROA_BOXES, MAX_ROA_STATES};
use lure_lyapunov::{krasovskii_n, KrasovskiiVerdictN, LyapunovError};
use std::fmt;

/// The work budget of `lure roa` on an $n$-state file: boxes of the branch and bound
/// (about 4 s for a three-state system on one core).
pub const ROA_N_BOXES: usize = DEFAULT_ROA_BOXES;

/// The work budget of `lure roa --krasovskii`: boxes of the branch and bound.
pub const KRASOVSKII_BOXES: usize = 200_000;

/// A certified region-of-attraction estimate $\\{V \le c\\}$ of the origin of an $n$-state
/// system at its nominal inputs.
#[derive(Debug, Clone, PartialEq)]
pub struct RoaStatesReport {
    /// $\dot x_k$ as written.
    pub states: Vec<String>,
    /// Whether $P$ was given (`[lyapunov] p`) rather than solved for.
    pub p_given: bool,
    /// The estimate.
    pub estimate: RoaEstimateN,
}

fn lyapunov_error(e: LyapunovError) -> Error {
    match e {
        LyapunovError::Invalid { .. } | LyapunovError::Shape { .. } | LyapunovError::NonFinite { .. } => {
            Error::input(e)
        }
        other => Error::internal(other),
    }
}

/// The region-of-attraction estimate of an $n$-state file ($n \le$
/// [`MAX_ROA_STATES`]) by [`lure_lyapunov::roa_n()`] within [`ROA_N_BOXES`] boxes: $P$ from
/// `[lyapunov] p`, else from $A^TP + PA = -I$ with $A = \partial f/\partial x(0, u^0)$, the
/// exact symbolic Jacobian of `lure-system`.
///
/// # Errors
/// More than [`MAX_ROA_STATES`] states, a right-hand side that uses `t`, an origin that is not
/// an equilibrium at the nominal inputs or (without `[lyapunov] p`) not proved asymptotically
/// stable by its linearisation, a `[lyapunov] p` that is not symmetric positive definite, a
/// window that does not hold the origin in its interior.
pub fn roa_states(file: &StateSystemFile) -> Result<RoaStatesReport> {
    let n = file.states();
    if n > MAX_ROA_STATES {
        return Err(Error::input(format!(
            "[system]: roa takes at most {MAX_ROA_STATES} states (this file has {n}): the interval proof's cost grows like a power of the resolution with every state"
        )));
    }
    let fs = file.system.vector_field().map_err(|e| Error::input(format!("system: {e}")))?;
    let refs: Vec<&Function> = fs.iter().collect();
    let window: Vec<[f64; 2]> = file.window_sides.iter().map(|&(lo, hi)| [lo, hi]).collect();
    let given = file.lyapunov_p.as_ref().map(|rows| DMatrix::from_fn(n, n, |i, j| rows[i][j]));
    let a = file.system.jacobian_x(&vec![0.0; n], file.system.nominal_inputs(), 0.0);
    let form = match &given {
        Some(p) => QuadraticForm::Given(p),
        None => QuadraticForm::Lyapunov(&a),
    };
    let estimate = roa_n(&refs, form, &window, ROA_N_BOXES).map_err(lyapunov_error)?;
    Ok(RoaStatesReport { states: file.states.clone(), p_given: given.is_some(), estimate })
}

impl RoaStatesReport {
    /// The JSON object of `lure roa --json` for an $n$-state file: the planar report's fields
    /// (`p` $n \times n$, `c`, `limited_by`, `certified`, `method`, `window_c`) and `upper` (a
    /// certified upper bound of the true level, or null), `counterexample` (the point it is
    /// the level of, or null), `boxes`, `budget`, `budget_exhausted`.
    ///
    /// # Errors
    /// A non-finite number (an internal failure).
    #[cfg(feature = "serde")]
    pub fn to_json(&self) -> Result<serde_json::Value> {
        use crate::report::json::{arr, num, obj};
        use serde_json::Value;
        let est = &self.estimate;
        let pj = Value::Array(est.p.iter().map(|r| arr(r, "P")).collect::<Result<Vec<_>>>()?);
        let upper = match est.upper {
            Some(u) => num(u, "the upper bound")?,
            None => Value::Null,
        };
        let ce = match &est.counterexample {
            Some(x) => arr(x, "a counterexample")?,
            None => Value::Null,
        };
        Ok(obj(vec![
            ("p", pj),
            ("c", num(est.c, "c")?),
            ("limited_by", Value::from(est.limited_by.name())),
            ("certified", Value::Bool(est.certified)),
            ("method", Value::from(est.method.as_str())),
            ("window_c", num(est.window_c, "the window bound")?),
            ("upper", upper),
            ("counterexample", ce),
            ("boxes", Value::from(est.boxes)),
            ("budget", Value::from(est.budget)),
            ("budget_exhausted", Value::Bool(est.budget_exhausted)),
        ]))
    }
}

fn equations(states: &[String]) -> String {
    let eqs: Vec<String> = states.iter().enumerate().map(|(i, e)| format!("x{}' = {e}", i + 1)).collect();
    eqs.join(", ")
}

impl fmt::Display for RoaStatesReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let est = &self.estimate;
        writeln!(
            f,
            "Region of attraction of the origin of the {}-state system {}",
            self.states.len(),
            equations(&self.states)
        )?;
        let rows: Vec<String> =
            est.p.iter().map(|r| format!("[{}]", r.iter().map(|v| fmt9(*v)).collect::<Vec<_>>().join(", "))).collect();
        let source = if self.p_given { "[lyapunov] p" } else { "A'P + PA = -I" };
        writeln!(f, "  V = x'Px with P = [{}] ({source})", rows.join(", "))?;
        if est.certified {
            // When the box budget ran out, the search stopped before the binding constraint
            // was reached: the level is proved, but what limits it is the budget.
            let limit = if est.budget_exhausted {
                format!("limited by the work budget of {} boxes", est.budget)
            } else {
                format!("limited by {}", est.limited_by.name())
            };
            writeln!(f, "  {{V <= {}}} is inside the window and inside {{dV/dt < 0}} ({limit})", fmt9(est.c))?;
            writeln!(f, "  certified by interval arithmetic")?;
        } else {
            writeln!(f, "  no level c > 0 was proved (c = 0): not certified")?;
        }
        if let (Some(u), Some(x)) = (est.upper, &est.counterexample) {
            let xs: Vec<String> = x.iter().map(|v| fmt9(*v)).collect();
            writeln!(f, "  the true level is at most {} (dV/dt >= 0 proved at x = ({}))", fmt9(u), xs.join(", "))?;
        }
        writeln!(f, "  {}", est.method)
    }
}

/// Krasovskii's test on a system file's window: $V = f^Tf$, $\dot V = f^T(J + J^T)f$, and
/// whether $J + J^T$ is negative definite on the whole window.
#[derive(Debug, Clone, PartialEq)]
pub struct KrasovskiiReport {
    /// $\dot x_k$ as written.
    pub states: Vec<String>,
    /// Whether the enclosure of $f(0)$ is exactly 0 (the origin is an equilibrium).
    pub origin_equilibrium: bool,
    /// Whether the window holds the origin.
    pub origin_in_window: bool,
    /// The verdict.
    pub verdict: KrasovskiiVerdictN,
}

fn krasovskii_of(states: Vec<String>, f: &[&Function], window: &[[f64; 2]]) -> Result<KrasovskiiReport> {
    let n = f.len();
    let zero = vec![lure_expr::Interval::point(0.0); n];
    let origin_equilibrium = f.iter().all(|fi| {
        let v = lure_lyapunov::rigor::ieval(fi.expr(), &zero);
        v.lo == 0.0 && v.hi == 0.0
    });
    let origin_in_window = window.iter().all(|w| w[0] <= 0.0 && 0.0 <= w[1]);
    let verdict = krasovskii_n(f, &DMatrix::identity(n, n), window, KRASOVSKII_BOXES).map_err(lyapunov_error)?;
    Ok(KrasovskiiReport { states, origin_equilibrium, origin_in_window, verdict })
}

/// Krasovskii's test ([`lure_lyapunov::krasovskii_n`] with $P = I$) for an $n$-state file at
/// its nominal inputs, within [`KRASOVSKII_BOXES`] boxes.
///
/// # Errors
/// A right-hand side that uses `t`.
pub fn krasovskii_states(file: &StateSystemFile) -> Result<KrasovskiiReport> {
    let fs = file.system.vector_field().map_err(|e| Error::input(format!("system: {e}")))?;
    let refs: Vec<&Function> = fs.iter().collect();
    let window: Vec<[f64; 2]> = file.window_sides.iter().map(|&(lo, hi)| [lo, hi]).collect();
    krasovskii_of(file.states.clone(), &refs, &window)
}

/// Krasovskii's test for a planar file (as [`krasovskii_states`]).
///
/// # Errors
/// A right-hand side that uses `t`.
pub fn krasovskii_planar(file: &SystemFile) -> Result<KrasovskiiReport> {
    let fs = file.system.functions();
    if fs.iter().any(|fi| fi.expr().uses(2)) {
        return Err(Error::input("system: Krasovskii's method needs an autonomous system (the equations use t)"));
    }
    let w = file.window;
    krasovskii_of(vec![file.x1.clone(), file.x2.clone()], &[&fs[0], &fs[1]], &[w.x1, w.x2])
}

impl KrasovskiiReport {
    /// The JSON object of `lure roa --krasovskii --json`: `v` ("f'f"), `negative_definite`
    /// ($J + J^T \prec 0$ proved on the window), `counterexample` (a point where it is proved
    /// not to be, or null), `certified`, `asymptotically_stable` (proved: negative definite on
    /// a window holding the equilibrium at the origin), `boxes`, `budget_exhausted`, `method`.
    ///
    /// # Errors
    /// A non-finite number (an internal failure).
    #[cfg(feature = "serde")]
    pub fn to_json(&self) -> Result<serde_json::Value> {
        use crate::report::json::{arr, obj};
        use serde_json::Value;
        let v = &self.verdict;
        let ce = match &v.counterexample {
            Some(x) => arr(x, "a counterexample")?,
            None => Value::Null,
        };
        Ok(obj(vec![
            ("v", Value::from("f'f")),
            ("negative_definite", Value::Bool(v.negative_definite)),
            ("counterexample", ce),
            ("certified", Value::Bool(v.certified)),
            ("asymptotically_stable", Value::Bool(self.proves_stability())),
            ("boxes", Value::from(v.boxes)),
            ("budget_exhausted", Value::Bool(v.budget_exhausted)),
            ("method", Value::from(v.method.as_str())),
        ]))
    }

    /// Whether the test proves the origin asymptotically stable (and the only equilibrium of
    /// the window): $J + J^T \prec 0$ proved on a window that holds the equilibrium at 0.
    pub fn proves_stability(&self) -> bool {
        self.verdict.negative_definite && self.origin_equilibrium && self.origin_in_window
    }
}

impl fmt::Display for KrasovskiiReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v = &self.verdict;
        writeln!(f, "Krasovskii's method for the {}-state system {}", self.states.len(), equations(&self.states))?;
        writeln!(f, "  V = f'f, dV/dt = f'(J + J')f")?;
        match (&v.counterexample, v.negative_definite) {
            (_, true) => {
                writeln!(f, "  J + J' is negative definite at every point of the window: {}", v.method)?;
                if self.proves_stability() {
                    writeln!(f, "  so the origin is asymptotically stable and the only equilibrium in the window")?;
                } else {
                    writeln!(f, "  (the origin is not an equilibrium inside the window: no verdict on its stability)")?;
                }
                Ok(())
            }
            (Some(x), false) => {
                let xs: Vec<String> = x.iter().map(|c| fmt9(*c)).collect();
                writeln!(f, "  J + J' is not negative definite at x = ({}): {}", xs.join(", "), v.method)?;
                writeln!(f, "  Krasovskii's test fails on this window (no verdict on stability)")
            }
            (None, false) => writeln!(f, "  {}", v.method),
        }
    }
}
