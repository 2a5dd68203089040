//! Sliding-mode control of a plant in controllable canonical form.
//!
//! The plant $y^{(n)} + a_{n-1}y^{(n-1)} + \dots + a_0y = b_0\\,(u + d(t))$ — the transfer
//! function $b_0/P(s)$ — with state $x = (y, \dot y, \dots, y^{(n-1)})$. The switching function
//! is a Hurwitz polynomial in $d/dt$,
//! $$s = c(\tfrac{d}{dt})\\,y = c_0y + c_1\dot y + \dots + c_{n-1}y^{(n-1)},\qquad c_{n-1} > 0,$$
//! and the control $u = -M\operatorname{sgn}(s)$ (or $-M\operatorname{sat}(s/\varphi)$ with a
//! boundary layer). Two first-order conventions are in use and both are supported:
//!
//! * [`Surface::rate`]: $s = \dot x + \lambda x$ (the chapter's Section 29-8): on $s = 0$,
//!   $\dot x = -\lambda x$, time constant $1/\lambda$;
//! * [`Surface::position`]: $s = x + \lambda\dot x$ (the chapter's Problem 10): time constant
//!   $\lambda$.
//!
//! Higher orders use $c(p) = (p + \lambda)^{n-1}$ or any Hurwitz coefficients. Once on the
//! surface the motion obeys $c(d/dt)\\,y = 0$ whatever the plant coefficients and the matched
//! disturbance (the invariance of sliding modes; Utkin 1977, Slotine & Li 1991, §7.1), as long
//! as the equivalent control $u_{eq} = -k^TAx/(k^Tb) - d$ stays inside $[-M, M]$.
//!
//! The reaching condition $s\dot s \le -\eta|s|$ (Slotine & Li 1991, eq. 7.5) is measured along
//! the reaching phase, giving the reaching-time bound $|s(0)|/\eta$. An actuator delay or a
//! fast unmodelled pole destroys the ideal sliding and leaves chattering: a limit cycle of the
//! relay loop from $u$ to $s$, $G_s(p) = b_0c(p)/P(p)$ times the actuator, which the describing
//! function predicts and the simulation measures.

use crate::error::{non_negative, positive, DesignError};
use lure_lti::{Poly, Tf};
use lure_nonlinearities::Element;
use lure_sim::switched::{Actuator, Law, SwitchedLoop, SwitchedOptions, SwitchedTrace};
use nalgebra::{DMatrix, DVector};

/// The largest number of relay switches [`SlidingMode::simulate`] follows before it gives up
/// with [`lure_sim::SimError::TooManySwitches`]: fifty per sample of the default trace, far more
/// than a chattering the trace can show (a relay whose switching frequency keeps growing, as it
/// does around a loop of relative degree two, reaches it quickly).
pub const SWITCH_BUDGET: usize = 200_000;

/// A sliding surface $s = \sum_i c_i y^{(i)}$.
#[derive(Debug, Clone, PartialEq)]
pub struct Surface {
    coeffs: Vec<f64>,
    /// How it was specified (for the report).
    pub description: String,
}

/// Highest order of a surface built by [`Surface::rate`] or [`Surface::position`] (the
/// binomial coefficients of higher orders overflow long before any plant needs them).
pub const MAX_SURFACE_ORDER: usize = 256;

impl Surface {
    /// $s = (d/dt + \lambda)^{m}y$ with $m = $ `order` $- 1$: for a second-order plant
    /// $s = \dot y + \lambda y$ (Section 29-8), time constant $1/\lambda$.
    ///
    /// # Errors
    /// $\lambda \le 0$ or non-finite; an order below 1 or above [`MAX_SURFACE_ORDER`].
    pub fn rate(order: usize, lambda: f64) -> Result<Self, DesignError> {
        positive("lambda", lambda)?;
        if order == 0 {
            return Err(DesignError::InvalidParameter { field: "order", requirement: ">= 1", value: 0.0 });
        }
        if order > MAX_SURFACE_ORDER {
            return Err(DesignError::InvalidParameter { field: "order", requirement: "<= 256", value: order as f64 });
        }
        let mut c = vec![1.0];
        for _ in 1..order {
            // Multiply by (p + lambda).
            let mut next = vec![0.0; c.len() + 1];
            for (i, ci) in c.iter().enumerate() {
                next[i] += lambda * ci;
                next[i + 1] += ci;
            }
            c = next;
        }
        let description = if order == 2 {
            format!("s = x' + {lambda} x (rate form, time constant 1/lambda = {})", 1.0 / lambda)
        } else {
            format!("s = (d/dt + {lambda})^{} x", order - 1)
        };
        Ok(Surface { coeffs: c, description })
    }

    /// $s = (1 + \lambda\\,d/dt)^{m}y$: for a second-order plant $s = y + \lambda\dot y$
    /// (Problem 10), time constant $\lambda$.
    ///
    /// # Errors
    /// As [`Surface::rate`].
    pub fn position(order: usize, lambda: f64) -> Result<Self, DesignError> {
        let r = Surface::rate(order, 1.0 / positive("lambda", lambda)?)?;
        let scale = lambda.powi(order as i32 - 1);
        let description = if order == 2 {
            format!("s = x + {lambda} x' (position form, time constant lambda = {lambda})")
        } else {
            format!("s = (1 + {lambda} d/dt)^{} x", order - 1)
        };
        Ok(Surface { coeffs: r.coeffs.iter().map(|c| c * scale).collect(), description })
    }

    /// Any Hurwitz coefficients $c_0, \dots, c_{n-1}$ (ascending, $c_{n-1} > 0$).
    ///
    /// # Errors
    /// Empty or non-finite coefficients, $c_{n-1} \le 0$, a polynomial that is not Hurwitz.
    pub fn from_coefficients(c: &[f64]) -> Result<Self, DesignError> {
        if c.is_empty() {
            return Err(DesignError::Dimension { field: "coefficients", expected: 1, got: 0 });
        }
        if let Some(v) = c.iter().find(|v| !v.is_finite()) {
            return Err(DesignError::InvalidParameter { field: "coefficients", requirement: "finite", value: *v });
        }
        let last = c[c.len() - 1];
        if !(last > 0.0) {
            return Err(DesignError::InvalidParameter {
                field: "coefficients",
                requirement: "a positive highest coefficient",
                value: last,
            });
        }
        let s = Surface { coeffs: c.to_vec(), description: format!("s = {}", describe(c)) };
        if s.poles()?.iter().any(|p| !(p.re < 0.0)) {
            return Err(DesignError::InvalidParameter {
                field: "coefficients",
                requirement: "Hurwitz (all roots of c(p) in the open left half-plane)",
                value: s.poles()?.iter().map(|p| p.re).fold(f64::NEG_INFINITY, f64::max),
            });
        }
        Ok(s)
    }

    /// Ascending coefficients $c_0, \dots, c_{n-1}$.
    pub fn coefficients(&self) -> &[f64] {
        &self.coeffs
    }

    /// The plant order this surface belongs to ($n$ = number of coefficients).
    pub fn plant_order(&self) -> usize {
        self.coeffs.len()
    }

    /// Roots of $c(p)$: the poles of the sliding motion.
    ///
    /// # Errors
    /// Failure of the root finder.
    pub fn poles(&self) -> Result<Vec<num_complex::Complex64>, DesignError> {
        if self.coeffs.len() == 1 {
            return Ok(Vec::new());
        }
        Ok(Poly::from_ascending(self.coeffs.clone()).roots()?)
    }

    /// Time constants $-1/\operatorname{Re} p_i$ of the sliding motion.
    ///
    /// # Errors
    /// As [`Surface::poles`].
    pub fn time_constants(&self) -> Result<Vec<f64>, DesignError> {
        let mut t: Vec<f64> = self.poles()?.iter().map(|p| -1.0 / p.re).collect();
        t.sort_by(|a, b| b.total_cmp(a));
        Ok(t)
    }

    /// $\sup|y|/\sup|s|$ on the surface dynamics: the $L^1$ norm of the impulse response of
    /// $1/c(p)$, equal to $1/c_0$ when every root is real (the response is then non-negative).
    /// `None` when a root is complex (the bound is then not computed).
    pub fn output_bound_gain(&self) -> Option<f64> {
        let poles = self.poles().ok()?;
        (poles.iter().all(|p| p.im == 0.0) && self.coeffs[0] > 0.0).then(|| 1.0 / self.coeffs[0])
    }
}

fn describe(c: &[f64]) -> String {
    let names = ["x", "x'", "x''", "x'''"];
    c.iter()
        .enumerate()
        .map(|(i, ci)| {
            let v = names.get(i).map_or_else(|| format!("x^({i})"), |s| (*s).to_string());
            format!("{ci} {v}")
        })
        .collect::<Vec<_>>()
        .join(" + ")
}

/// A sliding-mode design: plant, surface, gain, optional boundary layer and actuator.
#[derive(Debug, Clone, PartialEq)]
pub struct SlidingMode {
    plant: Tf,
    /// The surface.
    pub surface: Surface,
    /// The switching gain $M$.
    pub amplitude: f64,
    /// Boundary-layer half-width $\varphi$ (`None`: the ideal relay).
    pub boundary_layer: Option<f64>,
    /// Unmodelled actuator dynamics.
    pub actuator: Actuator,
}

/// The chattering left by a non-ideal actuator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chattering {
    /// Half peak-to-peak of $s$ over the last quarter of the run.
    pub amplitude_s: f64,
    /// Half peak-to-peak of $y$ over the same interval.
    pub amplitude_y: f64,
    /// Frequency, rad/s.
    pub frequency: f64,
    /// The describing-function prediction $(A_s, \omega)$ for the relay loop from $u$ to $s$,
    /// when one exists.
    pub predicted: Option<(f64, f64)>,
}

/// The outcome of [`SlidingMode::simulate`].
#[derive(Debug, Clone, PartialEq)]
pub struct SlidingReport {
    /// The simulated response.
    pub trace: SwitchedTrace,
    /// $s$ at $t = 0$.
    pub s0: f64,
    /// First time $s$ reaches zero (ideal relay) or the layer $|s| \le \varphi$.
    pub reaching_time: Option<f64>,
    /// The state there.
    pub reaching_point: Option<Vec<f64>>,
    /// $\eta = \min(-\dot s\operatorname{sgn}s)$ over the reaching phase (the reaching condition
    /// $s\dot s \le -\eta|s|$ holds with it when positive).
    pub eta: Option<f64>,
    /// Start of the first sliding motion (ideal relay only).
    pub sliding_start: Option<f64>,
    /// Time constants of the motion on the surface.
    pub time_constants: Vec<f64>,
    /// Largest deviation of $y$ during the first sliding interval from the surface dynamics
    /// $c(d/dt)y = 0$ started at the sliding point, relative to
    /// [`SlidingReport::deviation_scale`] (`None` when that scale is 0: a motion at rest
    /// throughout, whose absolute deviation is then the measure).
    pub sliding_deviation: Option<f64>,
    /// The same deviation, absolute (in the units of $y$).
    pub sliding_deviation_abs: Option<f64>,
    /// The scale the relative deviation is taken against: the largest
    /// $\\|(y, \dots, y^{(n-2)})\\|_\infty$ (for a first-order plant $|y|$) from $t = 0$ to the end
    /// of the first sliding interval. It does not vanish when the motion comes to rest on the
    /// surface, as the state at the sliding point may.
    pub deviation_scale: Option<f64>,
    /// $\min(M - |u_{eq}|)$ over the sliding intervals (positive: the gain suffices).
    pub equivalent_control_margin: Option<f64>,
    /// Largest $|s|$ after the reaching time.
    pub max_s_after_reaching: Option<f64>,
    /// With a boundary layer: the bound $\varphi\\,\\|h\\|_1$ on $|y|$ once inside the layer.
    pub layer_output_bound: Option<f64>,
    /// The steady chattering, when the run ends oscillating steadily.
    pub chattering: Option<Chattering>,
    /// What $s$ does over the last quarter of the run (the chattering when steady).
    pub last_quarter: lure_sim::Tail,
    /// Whether the run ends in an ideal sliding motion.
    pub ends_sliding: bool,
    /// With a boundary layer: whether $|s| \le \varphi$ holds from the reaching time to the end
    /// and the loop inside the layer is stable ([`SlidingMode::layer_loop_is_stable`]), so that
    /// the run cannot end chattering. `None` without a boundary layer.
    pub stays_in_stable_layer: Option<bool>,
    /// $|y|$ at the end time.
    pub final_abs_y: f64,
}

/// Options of [`SlidingMode::simulate`].
pub struct SlidingOptions<'a> {
    /// Initial state $(y, \dot y, \dots)$.
    pub x0: Vec<f64>,
    /// End time.
    pub t_end: f64,
    /// Sampling interval (default $T/4000$).
    pub dt: Option<f64>,
    /// A matched disturbance $d(t)$.
    pub disturbance: Option<&'a dyn Fn(f64) -> f64>,
}

impl SlidingMode {
    /// A design for the plant $b_0/P(s)$ (constant numerator, no dead time).
    ///
    /// # Errors
    /// A plant with zeros or dead time; a surface of the wrong order; $M \le 0$; $\varphi \le 0$;
    /// negative actuator parameters; a boundary layer with an actuator delay.
    pub fn new(
        plant: &Tf,
        surface: Surface,
        amplitude: f64,
        boundary_layer: Option<f64>,
        actuator: Actuator,
    ) -> Result<Self, DesignError> {
        if !plant.is_rational() {
            return Err(DesignError::Plant(
                "a sliding-mode design needs a rational plant; model a delay as the actuator's delay".into(),
            ));
        }
        if plant.num().degree().unwrap_or(0) != 0 {
            return Err(DesignError::Plant(
                "sliding-mode design needs controllable canonical form b0/P(s) (a constant numerator)".into(),
            ));
        }
        if plant.order() != surface.plant_order() {
            return Err(DesignError::Dimension {
                field: "surface",
                expected: plant.order(),
                got: surface.plant_order(),
            });
        }
        let b0 = plant.num().coeffs()[0];
        if !(b0 > 0.0) {
            return Err(DesignError::Plant(format!(
                "the input gain b0 must be positive for u = -M sgn(s) to attract (got {b0})"
            )));
        }
        positive("amplitude", amplitude)?;
        if let Some(phi) = boundary_layer {
            positive("boundary_layer", phi)?;
            if actuator.delay > 0.0 {
                return Err(DesignError::Unsupported(
                    "an actuator delay is simulated exactly with the ideal relay only; give the boundary-layer design an actuator lag instead".into(),
                ));
            }
        }
        non_negative("actuator_delay", actuator.delay)?;
        non_negative("actuator_lag", actuator.lag)?;
        Ok(SlidingMode { plant: plant.clone(), surface, amplitude, boundary_layer, actuator })
    }

    /// The plant.
    pub fn plant(&self) -> &Tf {
        &self.plant
    }

    /// $A$ and $b$ of the plant in the state $x = (y, \dot y, \dots)$.
    fn matrices(&self) -> (DMatrix<f64>, DVector<f64>) {
        let n = self.plant.order();
        let den = self.plant.den().coeffs();
        let lead = den[n];
        let mut a = DMatrix::zeros(n, n);
        for i in 0..n - 1 {
            a[(i, i + 1)] = 1.0;
        }
        for j in 0..n {
            a[(n - 1, j)] = -den[j] / lead;
        }
        let mut b = DVector::zeros(n);
        b[n - 1] = self.plant.num().coeffs()[0] / lead;
        (a, b)
    }

    /// The loop from the applied input $u$ to $s$: $b_0c(p)/P(p)$ times the actuator.
    ///
    /// # Errors
    /// Invalid transfer function (cannot happen for a valid design).
    pub fn switching_loop(&self) -> Result<Tf, DesignError> {
        let c = Poly::from_ascending(self.surface.coeffs.clone());
        let num = c.mul(self.plant.num());
        let mut den = self.plant.den().clone();
        for _ in 0..self.actuator.states() {
            den = den.mul(&Poly::from_ascending(vec![1.0, self.actuator.lag]));
        }
        let g = Tf::from_polys(num, den)?;
        Ok(if self.actuator.delay > 0.0 { g.with_delay(self.actuator.delay)? } else { g })
    }

    /// With a boundary layer: whether the loop inside the layer, $u = -(M/\varphi)s$ closed around
    /// [`SlidingMode::switching_loop`] (actuator lags included), is linear with every pole in
    /// the open left half-plane (the roots of $D + (M/\varphi)N$). A motion that stays inside
    /// the layer then cannot chatter: what remains of it is the response to the disturbance.
    /// `None` without a boundary layer.
    ///
    /// # Errors
    /// Failure of the root finder.
    pub fn layer_loop_is_stable(&self) -> Result<Option<bool>, DesignError> {
        let Some(phi) = self.boundary_layer else { return Ok(None) };
        let g = self.switching_loop()?;
        let cp = g.den().add(&g.num().scale(self.amplitude / phi));
        Ok(Some(cp.roots()?.iter().all(|r| r.re < 0.0)))
    }

    /// The describing-function prediction of the chattering (amplitude of $s$, frequency):
    /// the stable limit cycle of the relay (or saturation, with a boundary layer) closed
    /// around [`SlidingMode::switching_loop`]. `None` when none is predicted.
    ///
    /// # Errors
    /// Failures of the prediction.
    pub fn predicted_chattering(&self) -> Result<Option<(f64, f64)>, DesignError> {
        let g = self.switching_loop()?;
        if g.relative_degree() < 2 && g.is_rational() {
            return Ok(None);
        }
        // On the normalised loop (the element's output carries the plant's gain).
        let (g, k) = crate::normalised(&g)?;
        let e = match self.boundary_layer {
            None => Element::relay(self.amplitude * k, 0.0, 0.0),
            Some(phi) => Element::saturation(self.amplitude * k / phi, phi),
        }
        .map_err(|e| DesignError::Unsupported(e.to_string()))?;
        let p = lure_descfn::predict(&g, &e)?;
        Ok(p.limit_cycles
            .iter()
            .filter(|c| c.stable)
            .max_by(|a, b| a.amplitude.total_cmp(&b.amplitude))
            .map(|c| (c.amplitude, c.frequency)))
    }

    /// Simulates the closed loop and measures reaching, sliding and chattering.
    ///
    /// # Errors
    /// Invalid options ($x_0$ of the wrong length, $T \le 0$); the simulator's errors.
    pub fn simulate(&self, opts: &SlidingOptions<'_>) -> Result<SlidingReport, DesignError> {
        let n = self.plant.order();
        if opts.x0.len() != n {
            return Err(DesignError::Dimension { field: "x0", expected: n, got: opts.x0.len() });
        }
        positive("t_end", opts.t_end)?;
        // The loop's fastest rate: the plant's poles and zeros, the surface's roots and, inside
        // a boundary layer, the linear gain M/phi through the plant's high-frequency gain.
        let mut rates = vec![self.plant.frequency_scale()?];
        rates.extend(self.surface.poles()?.iter().map(|p| p.norm()));
        if let (Some(phi), Some(c)) = (self.boundary_layer, self.surface.coeffs.last()) {
            rates
                .push(self.amplitude / phi * (self.plant.num().leading() / self.plant.den().leading()).abs() * c.abs());
        }
        crate::error::horizon("t_end", opts.t_end, &rates)?;
        let (a, b) = self.matrices();
        let k = DVector::from_vec(self.surface.coeffs.clone());
        let law = match self.boundary_layer {
            None => Law::Relay { amplitude: self.amplitude, hysteresis: 0.0 },
            Some(phi) => Law::BoundaryLayer { amplitude: self.amplitude, width: phi },
        };
        let lp = SwitchedLoop {
            a: a.clone(),
            b: b.clone(),
            k: k.clone(),
            offset: 0.0,
            law,
            actuator: self.actuator,
            disturbance: opts.disturbance,
        };
        let mut so = SwitchedOptions::new(opts.t_end);
        so.max_switches = SWITCH_BUDGET;
        if let Some(dt) = opts.dt {
            so.dt = positive("dt", dt)?;
        }
        let trace = lp.simulate(&opts.x0, &so)?;
        let s0 = trace.sigma[0];
        let phi = self.boundary_layer.unwrap_or(0.0);
        // Reaching: the first sample with |s| <= phi (ideal relay: the first switch or
        // sliding start, located exactly).
        let reach_idx = if self.boundary_layer.is_some() {
            trace.sigma.iter().position(|s| s.abs() <= phi * (1.0 + 1e-9))
        } else {
            trace.switch_times.first().and_then(|ts| trace.t.iter().position(|t| t >= ts))
        };
        let reaching_time = reach_idx.map(|i| trace.t[i]);
        let reaching_point = reach_idx.map(|i| trace.x[i].clone());
        let d = |t: f64| opts.disturbance.map_or(0.0, |f| f(t));
        let sdot = |i: usize| -> f64 {
            let x = &trace.x[i];
            let mut v = 0.0;
            for r in 0..n {
                let mut ax = b[r] * (trace.u[i] + d(trace.t[i]));
                for c in 0..n {
                    ax += a[(r, c)] * x[c];
                }
                v += k[r] * ax;
            }
            v
        };
        let eta = reach_idx.and_then(|ir| {
            (0..ir)
                .filter(|&i| trace.sigma[i].abs() > phi)
                .map(|i| -sdot(i) * trace.sigma[i].signum())
                .min_by(|a, b| a.total_cmp(b))
        });
        let sliding_start = trace.sliding.first().map(|s| s.0);
        let time_constants = self.surface.time_constants()?;
        let deviation = trace.sliding.first().and_then(|&(ts, te)| self.sliding_deviation(&trace, ts, te));
        let sliding_deviation_abs = deviation.map(|d| d.0);
        let deviation_scale = deviation.map(|d| d.1);
        let sliding_deviation = deviation.and_then(|(d, sc)| (sc > 0.0).then(|| d / sc));
        let mut margin: Option<f64> = None;
        for &(ts, te) in &trace.sliding {
            for (i, t) in trace.t.iter().enumerate() {
                if *t >= ts && *t <= te {
                    let m = self.amplitude - trace.u[i].abs();
                    margin = Some(margin.map_or(m, |v: f64| v.min(m)));
                }
            }
        }
        let max_s_after_reaching = reach_idx.map(|i| trace.sigma[i..].iter().fold(0.0f64, |m, s| m.max(s.abs())));
        let layer_output_bound = self.boundary_layer.and_then(|phi| self.surface.output_bound_gain().map(|g| g * phi));
        let ends_sliding = trace.sliding.last().is_some_and(|s| s.1 >= opts.t_end);
        let (chattering, last_quarter) = {
            let lt = lure_sim::Trace {
                t: trace.t.clone(),
                e: trace.sigma.clone(),
                u: trace.u.clone(),
                y: trace.x.iter().map(|x| x[0]).collect(),
                ..Default::default()
            };
            let tail = lt.tail(0.25);
            let chattering = match (ends_sliding, tail.steady()) {
                (false, Some(o)) => {
                    let i0 = trace.t.iter().position(|t| *t >= 0.75 * opts.t_end).unwrap_or(0);
                    let ys = &lt.y[i0..];
                    let (lo, hi) =
                        ys.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |a, v| (a.0.min(*v), a.1.max(*v)));
                    Some(Chattering {
                        amplitude_s: o.amplitude,
                        amplitude_y: 0.5 * (hi - lo),
                        frequency: o.frequency,
                        predicted: self.predicted_chattering()?,
                    })
                }
                _ => None,
            };
            (chattering, tail)
        };
        let stays_in_stable_layer = match (self.layer_loop_is_stable()?, max_s_after_reaching) {
            (None, _) => None,
            (Some(stable), Some(ms)) => Some(stable && ms <= phi * (1.0 + 1e-9)),
            (Some(_), None) => Some(false),
        };
        let final_abs_y = trace.x.last().map_or(0.0, |x| x[0].abs());
        Ok(SlidingReport {
            trace,
            s0,
            reaching_time,
            reaching_point,
            eta,
            sliding_start,
            time_constants,
            sliding_deviation,
            sliding_deviation_abs,
            deviation_scale,
            equivalent_control_margin: margin,
            max_s_after_reaching,
            layer_output_bound,
            chattering,
            last_quarter,
            ends_sliding,
            stays_in_stable_layer,
            final_abs_y,
        })
    }

    /// Compares the simulated $y$ on $[t_s, t_e]$ with the surface dynamics started at $t_s$:
    /// the largest absolute deviation, and the scale to relate it to (the largest size of the
    /// reduced state $(y, \dots, y^{(n-2)})$ from $t = 0$ to $t_e$; $|y|$ for $n = 1$).
    fn sliding_deviation(&self, tr: &SwitchedTrace, ts: f64, te: f64) -> Option<(f64, f64)> {
        let n = self.plant.order();
        let i0 = tr.t.iter().position(|t| *t >= ts)?;
        let m = (n - 1).max(1);
        let scale =
            tr.t.iter()
                .zip(&tr.x)
                .take_while(|(t, _)| **t <= te)
                .fold(0.0f64, |acc, (_, x)| x[..m].iter().fold(acc, |a, v| a.max(v.abs())));
        if n == 1 {
            let worst =
                tr.t.iter()
                    .zip(&tr.x)
                    .filter(|(t, _)| **t >= ts && **t <= te)
                    .fold(0.0f64, |m, (_, x)| m.max(x[0].abs()));
            return Some((worst, scale));
        }
        // Reduced dynamics of (y, ..., y^(n-2)): companion matrix of c(p)/c_{n-1}.
        let c = &self.surface.coeffs;
        let mut ar = DMatrix::zeros(m, m);
        for i in 0..m - 1 {
            ar[(i, i + 1)] = 1.0;
        }
        for j in 0..m {
            ar[(m - 1, j)] = -c[j] / c[m];
        }
        let z0 = DVector::from_iterator(m, tr.x[i0][..m].iter().copied());
        let mut worst = 0.0f64;
        for (t, x) in tr.t.iter().zip(&tr.x).skip(i0) {
            if *t > te {
                break;
            }
            let z = (&ar * (*t - tr.t[i0])).exp() * &z0;
            worst = worst.max((z[0] - x[0]).abs());
        }
        Some((worst, scale))
    }
}
