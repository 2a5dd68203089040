//! Exact forced periodic orbits of the loop driven by $r = R\sin\omega t$.
//!
//! This is the only module of the facade that calls the ODE integrator directly (one `use`
//! line), so that moving the integrator changes one path.

use lure_descfn::Sweep;
use lure_lti::{Complex64, Tf};
use lure_nonlinearities::Element;

/// One exact forced orbit of period $2\pi/\omega$ (or a multiple of it).
#[derive(Debug, Clone, PartialEq)]
pub struct ForcedOrbit {
    /// $\omega$, rad/s (the forcing frequency).
    pub frequency: f64,
    /// Half the peak-to-peak of the output $y$ on the orbit.
    pub amplitude: f64,
    /// $|Y_1|$, the amplitude of the first Fourier harmonic (at $\omega$) of $y$.
    pub fundamental_amplitude: f64,
    /// Every Floquet multiplier inside the unit circle.
    pub stable: bool,
    /// The Floquet multipliers (eigenvalues of the monodromy matrix).
    pub floquet: Vec<Complex64>,
    /// The period in units of $2\pi/\omega$ (1 for the orbits of the forced branch).
    pub period_multiple: u32,
}

/// A fold of the exact branch: where a sweep of the forcing frequency jumps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExactJump {
    /// The fold frequency.
    pub frequency: f64,
    /// The sweep that meets it (the branch it ends exists on the lower side: increasing).
    pub sweep: Sweep,
    /// Half the peak-to-peak of $y$ at the fold.
    pub amplitude: f64,
}

/// A period-multiplying bifurcation of the exact branch (a Floquet multiplier through $-1$).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Subharmonic {
    /// The forcing frequency where the multiplier crosses $-1$.
    pub frequency: f64,
    /// The period of the orbit born there in units of $2\pi/\omega$.
    pub period_multiple: u32,
    /// Whether the period-1 orbit is stable on the side of larger $\omega$ (the crossing's direction).
    pub stable: bool,
}

/// The exact forced orbits on a frequency grid.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ExactForced {
    /// Every orbit found, ascending frequency then amplitude.
    pub orbits: Vec<ForcedOrbit>,
    /// The folds of the exact branches, ascending frequency.
    pub jumps: Vec<ExactJump>,
    /// Multipliers crossing $-1$.
    pub subharmonics: Vec<Subharmonic>,
    /// Why no exact orbit was computed (`None` when they were).
    pub missing_reason: Option<String>,
    /// Remarks (a check that failed, a branch that could not be continued).
    pub warnings: Vec<String>,
}

impl ExactForced {
    /// Nothing computed, for the reason given.
    pub fn missing(reason: impl Into<String>) -> Self {
        ExactForced { missing_reason: Some(reason.into()), ..Default::default() }
    }
}

/// The exact forced orbits of `g` with `e` at amplitude `r` on the frequency grid `ws`.
pub fn exact_forced(g: &Tf, e: &Element, r: f64, ws: &[f64]) -> ExactForced {
    let _ = (r, ws, e);
    if !g.is_rational() {
        return ExactForced::missing("dead time: exact forced orbits not computed");
    }
    ExactForced::missing("exact forced orbits are not computed by this version")
}

/// The exact autonomous orbits continuing the describing-function cycles of `df` at every grid
/// gain, the exact folds, or why they were not computed.
pub fn exact_gain_branches(
    g: &Tf,
    e: &Element,
    df: &lure_descfn::GainBranches,
) -> (Vec<crate::report::branch::ExactGainPoint>, Vec<crate::report::branch::ExactFold>, Option<String>) {
    let _ = (g, e, df);
    (Vec::new(), Vec::new(), Some("exact orbits over the gain are not computed by this version".into()))
}
