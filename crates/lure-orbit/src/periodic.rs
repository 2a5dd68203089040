//! Periodic orbits and what is known of them: the orbit, the error estimates of its measures,
//! how it was found, the predicted cycle it continues.

use num_complex::Complex64;

/// A periodic orbit of the loop.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicOrbit {
    /// Period $T$, s.
    pub period: f64,
    /// $2\pi/T$.
    pub frequency: f64,
    /// Half the peak-to-peak of $e$ over one period.
    pub amplitude: f64,
    /// Amplitude of the first Fourier harmonic of $e$.
    pub fundamental_amplitude: f64,
    /// Nontrivial Floquet multipliers (eigenvalues of the Poincaré map's Jacobian).
    pub floquet: Vec<Complex64>,
    /// All multipliers inside the unit circle.
    pub stable: bool,
    /// The plant state where the orbit crosses the section upwards (controllable canonical
    /// form of the plant).
    pub state: Vec<f64>,
    /// Newton's final residual $\\|\Phi(z) - z\\|$.
    pub residual: f64,
}

/// Estimated absolute errors of an orbit's measures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitErrors {
    /// Of the amplitude.
    pub amplitude: f64,
    /// Of the fundamental amplitude.
    pub fundamental: f64,
    /// Of the frequency.
    pub frequency: f64,
    /// Of the bias.
    pub bias: f64,
    /// Of the Floquet multipliers (the largest distance; 0 when there are none).
    pub floquet: f64,
}

/// An exact orbit with what was measured on it beyond [`PeriodicOrbit`].
#[derive(Debug, Clone, PartialEq)]
pub struct ExactOrbit {
    /// The orbit.
    pub orbit: PeriodicOrbit,
    /// The mean of $e$ over a period (`None` where not measured).
    pub bias: Option<f64>,
    /// Error estimates (`None`: not estimated, e.g. an orbit measured on a simulation).
    pub errors: Option<OrbitErrors>,
    /// How it was found.
    pub method: &'static str,
}

/// A predicted cycle, as the pairing sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Predicted {
    /// Amplitude $A$ of the sinusoidal part of $e$.
    pub amplitude: f64,
    /// Frequency, rad/s.
    pub frequency: f64,
    /// The describing function there.
    pub n: Complex64,
    /// The bias $B$ of $e$.
    pub bias: f64,
    /// The predicted stability.
    pub stable: bool,
}

/// The exact orbit of one prediction, or why there is none.
#[derive(Debug, Clone, PartialEq)]
pub enum Continuation {
    /// The orbit that continues the prediction.
    Paired(ExactOrbit),
    /// No orbit pairs with the prediction: the reason.
    Missing(String),
}
