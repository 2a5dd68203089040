//! **lure** — analysis of nonlinear feedback systems: a linear plant $G(s)$ with a hard
//! nonlinearity $f$ in unity negative feedback (the Lur'e problem), and planar systems.
//!
//! This crate is the API boundary of the workspace: it reads the input files ([`io`], the only
//! module of the workspace that does I/O), computes every report the `lure` command prints
//! (one function and one report type per command: its text is its `Display`, its JSON its
//! `to_json` with the feature `serde`, its figures SVG documents), and re-exports the
//! workspace's crates, one module per crate.
//!
//! # Entry points
//!
//! | input ([`io`]) | report function | report | command |
//! |---|---|---|---|
//! | [`io::read_loop`] | [`plant()`] | [`PlantReport`] | `lure plant` |
//! | [`io::inline_element`], [`io::number_list`] | [`df()`] | [`DfReport`] | `lure df` |
//! | [`io::read_loop`] | [`analyze()`] | [`AnalyzeReport`] (each [`Cycle`] with its exact orbit or the reason there is none) | `lure analyze` |
//! | [`io::read_loop`], [`grid_option`] | [`forced()`] | [`ForcedReport`] (describing function and [`ExactForced`]) | `lure forced` |
//! | [`io::read_loop`], [`grid_option`] | [`branch()`] | [`BranchReport`] | `lure branch` |
//! | [`io::read_loop`] | [`simulate()`] | [`SimulateReport`] | `lure simulate` |
//! | [`io::read_any_system`], [`initial_state`] | [`simulate_system()`] | [`SimulateSystemReport`] | `lure simulate SYSTEM --x0 ...` |
//! | [`io::read_system`] | [`portrait()`] | [`PortraitReport`] | `lure portrait` |
//! | [`io::matrix`] | [`lyap()`] | [`LyapReport`] | `lure lyap` |
//! | [`io::read_system`] | [`vdot()`] | [`VdotReport`] | `lure vdot` |
//! | [`io::read_system`] | [`roa()`] | [`RoaReport`] | `lure roa` |
//! | [`io::read_state_system`] | [`equilibria()`] | [`EquilibriaReport`] | `lure equilibria` |
//! | [`io::read_state_system`], [`io::operating_point`] | [`linearise()`] | [`LineariseReport`] | `lure linearise` |
//! | [`io::read_loop`], [`io::sector_bounds`] | [`absolute_stability()`] | [`SectorCriteriaReport`] | `lure sector` |
//! | [`io::read_sliding`] | [`sliding()`] | [`SlidingReport`] | `lure design sliding` |
//! | [`io::read_antiwindup`] | [`antiwindup()`] | [`AntiwindupReport`] | `lure design antiwindup` |
//! | [`io::read_autotune`] | [`autotune()`] | [`AutotuneReport`] | `lure design autotune` |
//! | [`io::read_compensate`] | [`compensate()`] | [`CompensateReport`] | `lure design compensate` |
//! | [`io::read_schedule`] | [`schedule()`] | [`ScheduleReport`] | `lure design schedule` |
//!
//! Every report function returns [`Error`] (one line, naming the field; [`Error::is_input`]
//! tells a refused input from a failed computation). Figures are [`Figure`]s (a file name and
//! an SVG document). [`Loop::report`] runs everything that applies to a loop built in code.
//!
//! The chapter's Example 3 from its file, as `lure analyze` prints it (see also
//! `examples/loop_report.rs`):
//!
//! ```
//! let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/example3-saturation.toml");
//! let lp = lure::io::read_loop(std::path::Path::new(file))?;
//! let report = lure::analyze(&lp)?;
//! let text = report.to_string();
//! assert!(text.starts_with("Describing-function analysis: saturation before G(s) of order 3"));
//! // The exact orbit continuing the prediction, or the reason there is none.
//! assert!(report.cycles[0].paired().is_some() && report.cycles[0].missing_reason().is_none());
//! # Ok::<(), lure::Error>(())
//! ```
//!
//! # Modules
//!
//! | module | what |
//! |---|---|
//! | [`io`] | loop, system and design files (TOML), inline elements, number lists and matrices |
//! | [`lti`] | $G(s) = N(s)/D(s)\\,e^{-sT}$, exact crossings of the real axis |
//! | [`nonlinearities`] | the catalogue, sectors $k_1x^2 \le xf(x) \le k_2x^2$, memory and guards |
//! | [`descfn`] | $N(A)$ and the solutions of $1 + N(A)G(j\omega) = 0$ |
//! | [`ode`] | Dormand–Prince 5(4) with dense output and events, the hybrid event engine |
//! | [`sim`] | event-exact simulation of the loop (sliding, Zeno detection, dead time) and of switched loops |
//! | [`orbit`] | exact periodic orbits and Floquet multipliers, paired with the predictions |
//! | [`phaseplane`] | equilibria, portraits, limit cycles |
//! | [`lyapunov`] | $A^TP + PA = -Q$, $\dot V$, certified regions of attraction |
//! | [`sector`] | circle and Popov criteria |
//! | [`design`] | sliding mode, anti-windup, relay autotuning, describing-function compensation, bang-bang, feedback linearisation |
//! | [`plot`] | SVG figures |
//! | [`expr`] | expressions and their derivatives |
//! | [`system`] | $n$-state systems: certified equilibria, linearisation with inputs and outputs |
//!
//! A loop built in code:
//!
//! ```
//! use lure::prelude::*;
//! // The chapter's Example 3: unit saturation before 12/(s(s+1)(s+2)).
//! let lp = Loop::new(Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0])?, Element::saturation(1.0, 1.0)?);
//! let r = lp.report()?;
//! let lc = &r.cycles[0].predicted;
//! assert!((lc.amplitude - 2.4754).abs() < 1e-4 && lc.stable);
//! // The exact orbit (the prediction's continuation: stable too) is about 2 % larger.
//! let exact = r.paired(0).unwrap();
//! assert!((exact.orbit.amplitude / lc.amplitude - 1.0 - 0.0206).abs() < 0.002);
//! assert!(exact.orbit.stable && exact.errors.unwrap().amplitude < 1e-10);
//! assert!((r.prediction.critical_gain.unwrap() - 0.5).abs() < 1e-12);
//! // Every gain from 0.5 up meets the locus.
//! assert_eq!(r.prediction.hunting_range.len(), 1);
//! assert!(r.prediction.hunting_range[0].to.is_none());
//! // The loop is not absolutely stable for the whole sector [0, 1]: the Hurwitz sector is 0.5.
//! assert!((r.hurwitz_k - 0.5).abs() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! A phase portrait:
//!
//! ```
//! use lure::phaseplane::{equilibria, ExprSystem, Kind, Window};
//! let sys = ExprSystem::parse("x2", "(1 - x1^2)*x2 - x1")?;
//! let eq = equilibria(&sys, &Window::new([-4.0, 4.0], [-4.0, 4.0])?)?;
//! assert_eq!(eq.points[0].kind, Kind::UnstableFocus);
//! # Ok::<(), lure::phaseplane::PhaseError>(())
//! ```
//!
//! Absolute stability of $1/(s+1)^3$ for every nonlinearity in the sector $[0, 7]$: the circle
//! criterion proves only $k_2 < 4$, Popov (with $q = 1$) reaches the Hurwitz sector $8$:
//!
//! ```
//! use lure::prelude::*;
//! use lure::sector::{circle, hurwitz_sector, popov};
//! let g = Tf::new(&[1.0], &[1.0, 3.0, 3.0, 1.0])?;
//! let s = SectorBounds::new(0.0, 7.0)?;
//! assert!(!circle(&g, s)?.proved && popov(&g, s)?.proved);
//! assert!((hurwitz_sector(&g)? - 8.0).abs() < 1e-12);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Event-exact simulation of the chapter's Example 4 settles on the exact orbit:
//!
//! ```
//! use lure::prelude::*;
//! use lure::sim::{simulate, SimOptions};
//! let g = Tf::new(&[6.0], &[1.0, 3.0, 2.0, 0.0])?;
//! let tr = simulate(&g, &Element::relay(1.0, 0.0, 0.2)?, &SimOptions { t_end: 100.0, ..Default::default() })?;
//! let osc = tr.oscillation(0.25).unwrap();
//! assert!((osc.amplitude - 1.6911).abs() < 1e-3);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! A figure (SVG, no system libraries):
//!
//! ```
//! use lure::prelude::*;
//! let g = Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0])?;
//! let f = Element::saturation(1.0, 1.0)?;
//! let svg = lure::plot::nyquist_with_locus(&g, &f, &predict(&g, &f)?).to_svg();
//! assert!(svg.starts_with("<svg"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! A Lyapunov equation:
//!
//! ```
//! use lure::lyapunov::solve_continuous;
//! use lure::nalgebra::DMatrix;
//! let s = solve_continuous(&DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -2.0, -3.0]), &DMatrix::identity(2, 2))?;
//! assert!((s.p[(0, 0)] - 1.25).abs() < 1e-14);
//! # Ok::<(), lure::lyapunov::LyapunovError>(())
//! ```

pub use lure_descfn as descfn;
pub use lure_design as design;
pub use lure_expr as expr;
pub use lure_lti as lti;
pub use lure_lyapunov as lyapunov;
pub use lure_lyapunov::nalgebra_reexport as nalgebra;
pub use lure_nonlinearities as nonlinearities;
pub use lure_ode as ode;
pub use lure_orbit as orbit;
pub use lure_phaseplane as phaseplane;
pub use lure_plot as plot;
pub use lure_sector as sector;
pub use lure_sim as sim;
pub use lure_system as system;

mod error;
mod fmt;
pub mod io;
mod report;

pub use error::{Error, Result};
pub use report::*;

/// The most used items.
pub mod prelude {
    pub use crate::{Cycle, Loop, LoopReport};
    pub use lure_descfn::{describing_function, predict, LimitCycle, Method, Prediction};
    pub use lure_lti::{Complex64, Tf};
    pub use lure_nonlinearities::{Element, Sector};
    pub use lure_sector::SectorBounds;
}

/// Errors of a loop report (from the crate that failed).
#[derive(Debug, thiserror::Error)]
pub enum LoopError {
    /// Describing-function analysis.
    #[error(transparent)]
    Df(#[from] lure_descfn::DfError),
    /// Simulation.
    #[error(transparent)]
    Sim(#[from] lure_sim::SimError),
    /// A periodic-orbit computation failed.
    #[error(transparent)]
    Orbit(#[from] lure_orbit::OrbitError),
    /// Sector criteria.
    #[error(transparent)]
    Sector(#[from] lure_sector::SectorError),
}

/// A Lur'e loop: plant $G$ and element $f$, $u = f(r - y)$.
#[derive(Debug, Clone, PartialEq)]
pub struct Loop {
    /// The plant.
    pub plant: lure_lti::Tf,
    /// The element.
    pub element: lure_nonlinearities::Element,
}

/// Everything lure says about a loop.
#[derive(Debug, Clone, PartialEq)]
pub struct LoopReport {
    /// Describing-function prediction (critical gain, hunting range); its `limit_cycles` are
    /// in [`LoopReport::cycles`].
    pub prediction: lure_descfn::Prediction,
    /// Each predicted cycle with the exact periodic orbit that continues it (same stability
    /// type, the nearest, isolated), or why there is none.
    pub cycles: Vec<Cycle>,
    /// Circle criterion for the element's sector (memoryless elements).
    pub circle: Option<lure_sector::CircleVerdict>,
    /// Popov criterion for the element's sector (memoryless elements).
    pub popov: Option<lure_sector::PopovVerdict>,
    /// The Hurwitz sector of the plant.
    pub hurwitz_k: f64,
}

impl LoopReport {
    /// The exact orbit paired with predicted cycle `i`, if any.
    pub fn paired(&self, i: usize) -> Option<&lure_orbit::ExactOrbit> {
        self.cycles.get(i)?.paired()
    }
}

impl Loop {
    /// A loop.
    pub fn new(plant: lure_lti::Tf, element: lure_nonlinearities::Element) -> Self {
        Loop { plant, element }
    }

    /// The whole report.
    ///
    /// # Errors
    /// Failures of the underlying analyses (non-convergence of a bounded iteration, ...).
    pub fn report(&self) -> std::result::Result<LoopReport, LoopError> {
        let prediction = lure_descfn::predict(&self.plant, &self.element)?;
        // The same pairing as `lure analyze`: an orbit that cannot be computed carries the reason.
        let (prediction, cycles) = predict_with_orbits(&self.plant, &self.element, prediction);
        // One prepared plant and one stabilising-gain computation serve both criteria (each
        // verdict checked against it) and the Hurwitz sector.
        let plant = lure_sector::SectorPlant::from_tf(&self.plant)?;
        let (circle, popov, hurwitz_k) = match self.element.sector() {
            Some(s) => {
                let r = lure_sector::analyse(&plant, lure_sector::SectorBounds::new(s.k1, s.k2)?)?;
                (Some(r.circle), Some(r.popov), r.hurwitz.k)
            }
            None => (None, None, lure_sector::stabilising_gains(&plant)?.k),
        };
        Ok(LoopReport { prediction, cycles, circle, popov, hurwitz_k })
    }
}
