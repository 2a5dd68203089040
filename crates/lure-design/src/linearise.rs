//! Feedback linearisation of the pendulum
//! $\ddot\theta = -a\sin\theta - c\\,\dot\theta + b\\,u$ ($a = g/l$, $c$ the damping per unit
//! inertia, $b = 1/(ml^2)$).
//!
//! The control cancels the nonlinearity with the controller's model $(\hat a, \hat c, \hat b)$
//! and places the poles of the remaining double integrator (Isidori, *Nonlinear Control
//! Systems*, 1995, §4.2; Slotine & Li 1991, §6.1):
//! $$u = \frac{1}{\hat b}\big(\hat a\sin\theta + \hat c\\,\dot\theta - k_1\theta - k_2\dot\theta\big),
//! \qquad k_1 = \omega_n^2,\ k_2 = 2\zeta\omega_n .$$
//! With an exact model the closed loop is the linear $\ddot\theta + k_2\dot\theta + k_1\theta = 0$
//! globally — the pendulum's saddles at $\theta = \pm\pi$ disappear. With a wrong model the
//! residual nonlinearity $(\hat a b/\hat b - a)\sin\theta$ remains, which the phase-plane tools
//! show. [`FeedbackLinearisation::closed_loop`] writes the closed loop as an expression system
//! for them.

use crate::error::{finite, positive, DesignError};
use lure_phaseplane::ExprSystem;

/// Pendulum parameters $\ddot\theta = -a\sin\theta - c\dot\theta + bu$.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pendulum {
    /// $a = g/l$.
    pub a: f64,
    /// $c \ge 0$: viscous damping per unit inertia.
    pub c: f64,
    /// $b = 1/(ml^2) > 0$.
    pub b: f64,
}

/// The linearising controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FeedbackLinearisation {
    /// The controller's model of the pendulum.
    pub model: Pendulum,
    /// $k_1 = \omega_n^2$.
    pub k1: f64,
    /// $k_2 = 2\zeta\omega_n$.
    pub k2: f64,
}

impl FeedbackLinearisation {
    /// The controller for `model` placing the closed-loop poles at natural frequency
    /// $\omega_n$ and damping ratio $\zeta$.
    ///
    /// # Errors
    /// Non-finite or non-positive $\omega_n$, $\zeta$, $a$, $b$; negative $c$.
    pub fn new(model: Pendulum, wn: f64, zeta: f64) -> Result<Self, DesignError> {
        positive("wn", wn)?;
        positive("zeta", zeta)?;
        finite("a", model.a)?;
        positive("b", model.b)?;
        crate::error::non_negative("c", model.c)?;
        Ok(FeedbackLinearisation { model, k1: wn * wn, k2: 2.0 * zeta * wn })
    }

    /// The control $u(\theta, \dot\theta)$.
    pub fn control(&self, theta: f64, omega: f64) -> f64 {
        let m = self.model;
        (m.a * theta.sin() + m.c * omega - self.k1 * theta - self.k2 * omega) / m.b
    }

    /// The closed loop with the true pendulum `plant`, as an expression system in
    /// $x_1 = \theta$, $x_2 = \dot\theta$.
    ///
    /// # Errors
    /// Invalid `plant` parameters.
    pub fn closed_loop(&self, plant: &Pendulum) -> Result<ExprSystem, DesignError> {
        finite("a", plant.a)?;
        finite("b", plant.b)?;
        finite("c", plant.c)?;
        let m = self.model;
        let r = plant.b / m.b;
        let f2 = format!(
            "-({a})*sin(x1) - ({c})*x2 + ({r})*(({ma})*sin(x1) + ({mc})*x2 - ({k1})*x1 - ({k2})*x2)",
            a = plant.a,
            c = plant.c,
            ma = m.a,
            mc = m.c,
            k1 = self.k1,
            k2 = self.k2
        );
        ExprSystem::parse("x2", &f2)
            .map_err(|e| DesignError::Expression { field: "closed_loop", message: e.to_string() })
    }
}
