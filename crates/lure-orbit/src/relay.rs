//! Exact symmetric oscillations of relay loops from the state-space matrices (the time-domain
//! counterpart of Tsypkin's method; Hamel 1949, Tsypkin 1984).
//!
//! With $u = \pm M$ constant between switches, the state after holding $u$ for a time $\tau$ is
//! $x(\tau) = \Phi(\tau)x_0 + \Gamma(\tau)u$, where
//! $\exp\\!\left(\begin{bmatrix}A & B\\\\ 0 & 0\end{bmatrix}\tau\right) = \begin{bmatrix}\Phi & \Gamma\\\\ 0 & 1\end{bmatrix}$
//! (the block form needs no inverse of $A$, so integrators are fine).
//!
//! *Two-level relay* (output $\pm M$, switching at $e = \pm h$): a symmetric orbit of half-period
//! $\tau$ satisfies $x(\tau) = -x_0$, so $x_0 = -(I + \Phi)^{-1}\Gamma M$, and the switching
//! condition $e(0) = -Cx_0 = h$ is one equation in $\tau$.
//!
//! *Three-level relay* (dead zone $\delta$): $+M$ for $\tau_1$ then $0$ for $\tau_2$;
//! $x_0 = -(I + \Phi_2\Phi_1)^{-1}\Phi_2\Gamma_1M$ with $e(0) = \delta + h$ and
//! $e(\tau_1) = \delta - h$: two equations in $(\tau_1, \tau_2)$, solved by Newton from the
//! describing-function guess.

use crate::error::{NotComputed, OrbitError};
use lure_lti::Tf;
use lure_nonlinearities::Element;
use lure_sim::PlantError;
use nalgebra::{DMatrix, DVector};

/// A symmetric relay oscillation.
///
/// For a two-level relay the orbit's monodromy matrix is assembled explicitly from the flows'
/// transition matrices and the saltation matrices of the two switches,
/// $M = S_1\Phi(\tau)S_2\Phi(\tau)$ with $S = I + (f^+ - f^-)n^T/(n^Tf^-)$, $n = \nabla e = -C^T$
/// (Aizerman & Gantmakher 1958; Leine & Nijmeijer 2004): its eigenvalues are the Floquet
/// multipliers, one of them the trivial 1.
#[derive(Debug, Clone, PartialEq)]
pub struct RelayOrbit {
    /// Period $T = 2(\tau_1 + \tau_2)$.
    pub period: f64,
    /// Time at $+M$ in each half-period.
    pub on_time: f64,
    /// Time at $0$ in each half-period (0 for a two-level relay).
    pub off_time: f64,
    /// The plant state at the switch to $+M$.
    pub state: Vec<f64>,
    /// Floquet multipliers from the explicit monodromy (two-level relays; empty otherwise),
    /// the trivial multiplier 1 removed.
    pub floquet: Vec<num_complex::Complex64>,
}

pub(crate) struct Mats {
    pub(crate) a: DMatrix<f64>,
    pub(crate) b: DVector<f64>,
    pub(crate) c: DVector<f64>,
}

impl Mats {
    /// $(\Phi(\tau), \Gamma(\tau))$ by the block exponential.
    pub(crate) fn flow(&self, tau: f64) -> (DMatrix<f64>, DVector<f64>) {
        let n = self.a.nrows();
        let mut m = DMatrix::<f64>::zeros(n + 1, n + 1);
        m.view_mut((0, 0), (n, n)).copy_from(&(&self.a * tau));
        m.view_mut((0, n), (n, 1)).copy_from(&(&self.b * tau));
        let e = m.exp();
        (e.view((0, 0), (n, n)).into_owned(), e.view((0, n), (n, 1)).column(0).into_owned())
    }
}

pub(crate) fn mats(g: &Tf) -> Result<Mats, OrbitError> {
    let ss = g.to_state_space()?;
    if ss.d != 0.0 {
        return Err(PlantError::NotStrictlyProper.into());
    }
    Ok(Mats { a: ss.a.clone(), b: ss.b.clone(), c: ss.c.transpose() })
}

/// Two-level relay: the residual $-Cx_0(\tau) - h$ and $x_0$.
pub(crate) fn two_level(m: &Mats, out: f64, h: f64, tau: f64) -> Option<(f64, DVector<f64>)> {
    let n = m.a.nrows();
    let (phi, gam) = m.flow(tau);
    let x0 = -(DMatrix::identity(n, n) + phi).lu().solve(&(gam * out))?;
    Some((-m.c.dot(&x0) - h, x0))
}

/// Three-level relay: residuals $(e(0) - (\delta + h), e(\tau_1) - (\delta - h))$ and $x_0$.
fn three_level(m: &Mats, out: f64, d: f64, h: f64, t1: f64, t2: f64) -> Option<([f64; 2], DVector<f64>)> {
    let n = m.a.nrows();
    let (p1, g1) = m.flow(t1);
    let (p2, _) = m.flow(t2);
    let lhs = DMatrix::identity(n, n) + &p2 * &p1;
    let x0 = -lhs.lu().solve(&(&p2 * &g1 * out))?;
    let x1 = &p1 * &x0 + &g1 * out;
    Some(([-m.c.dot(&x0) - (d + h), -m.c.dot(&x1) - (d - h)], x0))
}

/// The symmetric oscillation of a loop with a relay element near the half-period guess
/// `half_period` (and on-time fraction `on_fraction` for a relay with dead zone). `Ok(None)`
/// when the conditions have no solution near the guess.
///
/// # Errors
/// A plant that is not rational and strictly proper, or an element that is not a relay.
pub fn relay_orbit(g: &Tf, e: &Element, half_period: f64, on_fraction: f64) -> Result<Option<RelayOrbit>, OrbitError> {
    let Element::Relay { output, deadzone, hysteresis } = *e else {
        return Err(NotComputed::RelayOrbitNeedsRelay.into());
    };
    let m = mats(g)?;
    if deadzone == 0.0 {
        // Scan tau in [0.3, 3] x guess for a sign change, then bisect/secant (Brent).
        let f = |tau: f64| two_level(&m, output, hysteresis, tau).map_or(f64::NAN, |v| v.0);
        let n = 120;
        let grid: Vec<f64> = (0..=n).map(|k| half_period * (0.3 + 2.7 * k as f64 / n as f64)).collect();
        let mut best: Option<f64> = None;
        for w in grid.windows(2) {
            let (fa, fb) = (f(w[0]), f(w[1]));
            if fa.is_finite() && fb.is_finite() && fa.signum() != fb.signum() {
                let mut conv = roots::SimpleConvergency { eps: 1e-15, max_iter: 200 };
                if let Ok(t) = roots::find_root_brent(w[0], w[1], f, &mut conv) {
                    if best.is_none_or(|b| (t - half_period).abs() < (b - half_period).abs()) {
                        best = Some(t);
                    }
                }
            }
        }
        let Some(tau) = best else { return Ok(None) };
        let Some((_, x0)) = two_level(&m, output, hysteresis, tau) else { return Ok(None) };
        let floquet = monodromy_multipliers(&m, output, tau, &x0)?;
        return Ok(Some(RelayOrbit {
            period: 2.0 * tau,
            on_time: tau,
            off_time: 0.0,
            state: x0.iter().copied().collect(),
            floquet,
        }));
    }
    // Three-level: Newton in (t1, t2) from the guess.
    let residual = |t: [f64; 2]| three_level(&m, output, deadzone, hysteresis, t[0], t[1]).map(|r| r.0);
    let guess = [half_period * on_fraction, half_period * (1.0 - on_fraction)];
    let Some(t) = newton2(&residual, guess, 1e-13 * (1.0 + deadzone + hysteresis)) else { return Ok(None) };
    let Some((_, x0)) = three_level(&m, output, deadzone, hysteresis, t[0], t[1]) else { return Ok(None) };
    Ok(Some(RelayOrbit {
        period: 2.0 * (t[0] + t[1]),
        on_time: t[0],
        off_time: t[1],
        state: x0.iter().copied().collect(),
        floquet: Vec::new(),
    }))
}

/// Newton's method for two switching times $t$ with $r(t) = 0$: finite-difference Jacobian
/// (steps $10^{-7}(1 + t_k)$), each step halved until $\max|r|$ decreases, at most 50 steps, $t_1$
/// kept positive and $t_2$ non-negative.
/// `None` when $r$ is undefined on the way, the Jacobian is singular, or $\max|r| \le$ `tol` is
/// not reached.
pub(crate) fn newton2(r: &dyn Fn([f64; 2]) -> Option<[f64; 2]>, guess: [f64; 2], tol: f64) -> Option<[f64; 2]> {
    let floor = 1e-9 * (guess[0] + guess[1]);
    let mut t = guess;
    for _ in 0..50 {
        let f = r(t)?;
        if f[0].abs().max(f[1].abs()) <= tol {
            return Some(t);
        }
        let mut jac = [[0.0; 2]; 2];
        for k in 0..2 {
            let hstep = 1e-7 * (1.0 + t[k]);
            let mut tp = t;
            tp[k] += hstep;
            let fp = r(tp)?;
            jac[0][k] = (fp[0] - f[0]) / hstep;
            jac[1][k] = (fp[1] - f[1]) / hstep;
        }
        let det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0];
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let d0 = -(jac[1][1] * f[0] - jac[0][1] * f[1]) / det;
        let d1 = -(-jac[1][0] * f[0] + jac[0][0] * f[1]) / det;
        // Backtracking: halve the step (at most 30 times) until max|r| decreases.
        let norm = f[0].abs().max(f[1].abs());
        let mut lambda = 1.0;
        let mut next = None;
        for _ in 0..30 {
            let tn = [(t[0] + lambda * d0).max(floor), (t[1] + lambda * d1).max(0.0)];
            if let Some(fnew) = r(tn) {
                if fnew[0].abs().max(fnew[1].abs()) < norm {
                    next = Some(tn);
                    break;
                }
            }
            lambda *= 0.5;
        }
        t = next?;
    }
    None
}

/// The saltation matrix of a switch from input `u_before` to `u_after` on the surface with
/// normal $n = -C^T$ at state `x`.
fn saltation(m: &Mats, x: &DVector<f64>, u_before: f64, u_after: f64) -> Option<DMatrix<f64>> {
    let n = -&m.c;
    let f_minus = &m.a * x + &m.b * u_before;
    let f_plus = &m.a * x + &m.b * u_after;
    let den = n.dot(&f_minus);
    if den == 0.0 {
        return None;
    }
    let k = x.len();
    Some(DMatrix::identity(k, k) + (f_plus - f_minus) * n.transpose() / den)
}

/// Nontrivial eigenvalues of $S_1\Phi S_2\Phi$ for the two-level orbit through `x0`.
fn monodromy_multipliers(
    m: &Mats,
    out: f64,
    tau: f64,
    x0: &DVector<f64>,
) -> Result<Vec<num_complex::Complex64>, OrbitError> {
    let (phi, _) = m.flow(tau);
    let xm = -x0;
    let (Some(s2), Some(s1)) = (saltation(m, &xm, out, -out), saltation(m, x0, -out, out)) else {
        return Err(OrbitError::Grazing);
    };
    let mono = &s1 * &phi * &s2 * &phi;
    let mut ev: Vec<num_complex::Complex64> =
        lure_numerics::schur::eigenvalues_of(&mono).map_err(|_| OrbitError::MonodromyEigenvalues)?;
    // Remove the trivial multiplier (the one closest to 1).
    if let Some((i, _)) = ev.iter().enumerate().min_by(|a, b| (a.1 - 1.0).norm().total_cmp(&(b.1 - 1.0).norm())) {
        ev.remove(i);
    }
    Ok(ev)
}
