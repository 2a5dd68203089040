//! Errors of the `lure-orbit` crate.

use lure_lti::LtiError;
use lure_nonlinearities::NlError;
use lure_ode::OdeError;
use lure_sim::{PlantError, SimError};
use thiserror::Error;

/// Why an exact orbit is not computed for this loop (the reason is the answer: the pairing
/// reports it in place of an orbit).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum NotComputed {
    /// A biproper plant: the loop is algebraic.
    #[error("not computed for a biproper plant (algebraic loop)")]
    Biproper,
    /// A delay orbit by simulation needs a relay.
    #[error("exact orbits with dead time are computed for two-level relays only")]
    DelayNeedsRelay,
    /// A delay orbit by simulation needs a relay without dead zone.
    #[error("exact orbits with dead time are computed for two-level relays only (no dead zone)")]
    DelayNeedsNoDeadZone,
    /// An unstable cycle that neither the simulation nor the harmonic balance reaches.
    #[error(
        "an unstable cycle of a loop with dead time and an element with memory other than a relay \
         or backlash is not reached by simulation or harmonic balance: not computed"
    )]
    UnreachableUnstableCycle,
    /// The delayed relay conditions need a relay.
    #[error("the delayed relay conditions need a two-level relay")]
    ConditionsNeedRelay,
    /// The delayed relay conditions need a relay without dead zone.
    #[error("the delayed relay conditions need a two-level relay (no dead zone)")]
    ConditionsNeedNoDeadZone,
    /// The three-level conditions need a relay.
    #[error("the three-level conditions need a relay with dead zone")]
    ThreeLevelNeedsRelay,
    /// The three-level conditions need a dead zone.
    #[error("the three-level conditions need a relay with dead zone > 0")]
    ThreeLevelNeedsDeadZone,
    /// The relay-orbit conditions (`relay_orbit`) need a relay.
    #[error("relay_orbit needs a relay element")]
    RelayOrbitNeedsRelay,
    /// The harmonic balance covers memoryless elements and backlash.
    #[error("harmonic balance needs a memoryless element or backlash")]
    BalanceNeedsMemorylessOrBacklash,
    /// The element's output along the balanced waveform is not defined.
    #[error("the element cannot follow the balanced waveform")]
    WaveformNotFollowed,
    /// A pole on a harmonic of the orbit (a bias around an integrating plant).
    #[error("the plant has a pole on a harmonic of the orbit (a bias around an integrating plant is not balanced)")]
    PoleOnHarmonic,
    /// Backlash's state on the balanced orbit is not determined.
    #[error("backlash state on the balanced orbit")]
    BacklashState,
}

/// What can go wrong in a periodic-orbit computation.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum OrbitError {
    /// An option out of range (names the option).
    #[error("{field} must be {requirement} (got {value})")]
    InvalidOption {
        /// The option.
        field: &'static str,
        /// What it must be.
        requirement: &'static str,
        /// The value given.
        value: f64,
    },
    /// The orbit is not computed for this loop (see [`OrbitError::is_not_computed`]).
    #[error("{0}")]
    NotComputed(#[from] NotComputed),
    /// An element built for the computation is invalid.
    #[error("{0}")]
    Element(#[from] NlError),
    /// The eigenvalues of the monodromy matrix did not converge.
    #[error("eigenvalues of the monodromy did not converge")]
    MonodromyEigenvalues,
    /// The orbit grazes a switching surface, where the saltation matrix is not defined.
    #[error("the orbit grazes a switching surface (n'f = 0)")]
    Grazing,
    /// The index of a prediction beyond the predictions given.
    #[error("no such prediction")]
    NoSuchPrediction,
    /// The simulator failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The integrator failed.
    #[error(transparent)]
    Ode(#[from] OdeError),
}

impl OrbitError {
    /// Whether the error says that the orbit is not computed for this loop (a property of the
    /// plant or the element, not a failure of the computation): [`OrbitError::NotComputed`],
    /// a plant the loop cannot be simulated with ([`SimError::Plant`]), an invalid element.
    pub fn is_not_computed(&self) -> bool {
        matches!(self, OrbitError::NotComputed(_) | OrbitError::Element(_) | OrbitError::Sim(SimError::Plant(_)))
    }
}

impl From<PlantError> for OrbitError {
    fn from(err: PlantError) -> Self {
        OrbitError::Sim(SimError::Plant(err))
    }
}

impl From<LtiError> for OrbitError {
    fn from(err: LtiError) -> Self {
        OrbitError::Sim(SimError::from(err))
    }
}

/// `v` if it is finite and positive, else [`OrbitError::InvalidOption`] naming `field`.
///
/// # Errors
/// A non-finite or non-positive `v`.
pub fn positive(field: &'static str, v: f64) -> Result<f64, OrbitError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(OrbitError::InvalidOption { field, requirement: "a finite number > 0", value: v })
    }
}
