//! Nonlinear design with lure: the methods that use a nonlinearity on purpose.
//!
//! | module | what |
//! |---|---|
//! | [`sliding`] | sliding-mode control $u = -M\operatorname{sgn}(s)$ on a Hurwitz surface, boundary layer, chattering |
//! | [`antiwindup`] | PI(D) with a saturated actuator: clamping and back-calculation |
//! | [`autotune`] | Åström–Hägglund relay autotuning, Ziegler–Nichols and Tyreus–Luyben settings |
//! | [`compensate`] | the smallest gain change or lag/lead compensator that stops a predicted limit cycle |
//! | [`optimal`] | time-optimal (bang-bang) control of the double integrator |
//! | [`linearise`] | feedback linearisation of the pendulum |
//! | [`schedule`] | gain scheduling on the output's set point: equilibria, local PI or pole-placement designs, interpolation, checked by simulation |
//!
//! Sliding mode on the chapter's Example 2 plant $\ddot x = u$ with $s = \dot x + x$: the state
//! reaches the line at $x = \sqrt3 - 1$ and then decays with time constant $1/\lambda = 1$.
//!
//! ```
//! use lure_design::sliding::{SlidingMode, SlidingOptions, Surface};
//! use lure_lti::Tf;
//! use lure_sim::switched::Actuator;
//! let plant = Tf::new(&[1.0], &[1.0, 0.0, 0.0])?;
//! let sm = SlidingMode::new(&plant, Surface::rate(2, 1.0)?, 1.0, None, Actuator::default())?;
//! let r = sm.simulate(&SlidingOptions { x0: vec![1.0, 0.0], t_end: 10.0, dt: None, disturbance: None })?;
//! let x_reach = r.reaching_point.as_ref().unwrap()[0];
//! assert!((x_reach - (3f64.sqrt() - 1.0)).abs() < 1e-10);
//! assert!((r.time_constants[0] - 1.0).abs() < 1e-12 && r.sliding_deviation.unwrap() < 1e-8);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Relay autotuning of $e^{-s}/(s+1)$: the describing-function estimate of the ultimate gain is
//! 11 % below the exact one, the error the square wave's harmonics make.
//!
//! ```
//! use lure_design::autotune::{autotune, RelayTest};
//! let g = lure_lti::Tf::new(&[1.0], &[1.0, 1.0])?.with_delay(1.0)?;
//! let r = autotune(&g, &RelayTest { amplitude: 1.0, hysteresis: 0.0, t_end: None })?;
//! assert!((r.exact.unwrap().gain - 2.261826).abs() < 1e-6);
//! assert!((r.gain_error.unwrap() + 0.1095).abs() < 1e-3);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod antiwindup;
pub mod autotune;
pub mod compensate;
pub mod error;
pub mod linearise;
pub mod optimal;
pub mod schedule;
pub mod sliding;

pub use error::{DesignError, MAX_HORIZON_RADIANS};

/// $G/k$ and $k$, with $k$ a power of two near the size of $|G(j\omega)|$ about the plant's
/// frequency scale ([`lure_sim::switched::median_gain`]; 1 when that is undefined).
///
/// The describing-function equation $1 + N(A)G(j\omega) = 0$ is unchanged when $G$ is divided
/// by $k$ and the element's output multiplied by $k$; the frequency-domain searches are made on
/// the normalised plant, so that their answers do not depend on the units of its gain.
pub(crate) fn normalised(g: &lure_lti::Tf) -> Result<(lure_lti::Tf, f64), DesignError> {
    let rho = g.frequency_scale()?;
    let k = if rho > 0.0 && rho.is_finite() {
        lure_sim::switched::median_gain(rho, |w| g.freq(w).norm()).filter(|k| *k > 0.0 && k.is_finite())
    } else {
        None
    };
    let k = k.map_or(1.0, |k| 2f64.powi(k.log2().round().clamp(-1000.0, 1000.0) as i32));
    let n = lure_lti::Tf::from_polys(g.num().scale(1.0 / k), g.den().clone())?;
    Ok((if g.delay() > 0.0 { n.with_delay(g.delay())? } else { n }, k))
}
