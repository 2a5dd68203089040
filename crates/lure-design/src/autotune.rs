//! Relay autotuning (Åström & Hägglund 1984, *Automatic tuning of simple regulators with
//! specifications on phase and amplitude margins*, Automatica 20).
//!
//! The experiment closes the loop with a relay $u = h\operatorname{sgn}(e)$ (optionally with
//! hysteresis $\varepsilon$), $e = -y$: most plants then oscillate near the frequency where
//! the phase of $G$ is $-180°$. The describing function of the relay,
//! $N(a) = 4h/(\pi a)$ (with hysteresis $\frac{4h}{\pi a^2}(\sqrt{a^2 - \varepsilon^2} - j\varepsilon)$),
//! turns the measured amplitude $a$ of $y$ and period $T$ into estimates of the ultimate gain and
//! period,
//! $$\hat K_u = \frac{4h}{\pi\sqrt{a^2 - \varepsilon^2}},\qquad \hat T_u = T,$$
//! which tuning rules map to PID settings. The estimate is only as good as the describing
//! function: the relay's output is a square wave, and what the plant passes of its harmonics
//! biases $a$. Here the experiment is simulated event-exactly (delay included, see
//! [`lure_sim::switched`]) and the estimate set beside the exact ultimate point of $G$ (its phase
//! crossover, from `lure-lti`), so the error is seen, not assumed.

use crate::error::{non_negative, positive, DesignError};
use lure_lti::Tf;
use lure_nonlinearities::Element;
use lure_sim::switched::{SwitchedLoop, SwitchedOptions, SwitchedTrace};

/// An ultimate point: the gain at which the proportional loop reaches the stability limit and
/// the period of the oscillation there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ultimate {
    /// $K_u$.
    pub gain: f64,
    /// $\omega_u$, rad/s.
    pub frequency: f64,
    /// $T_u = 2\pi/\omega_u$, s.
    pub period: f64,
}

/// PID settings from a tuning rule ($u = K_p(e + \frac{1}{T_i}\int e + T_d\dot e)$).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tuning {
    /// The rule and controller, e.g. "Ziegler-Nichols PID".
    pub rule: &'static str,
    /// $K_p$.
    pub kp: f64,
    /// $T_i$ (`None` for P).
    pub ti: Option<f64>,
    /// $T_d$ (`None` for P and PI).
    pub td: Option<f64>,
}

/// Stability margins of the loop $C(j\omega)G(j\omega)$ with the ideal PID
/// $C = K_p(1 + 1/(T_is) + T_ds)$.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Margins {
    /// Gain crossover $|CG| = 1$ (the first one), rad/s; `None` if $|CG|$ never reaches 1.
    pub crossover: Option<f64>,
    /// Phase margin $180° + \arg CG$ at the crossover, degrees.
    pub phase_margin: Option<f64>,
    /// Phase crossover (the first $\arg CG = -180°$), rad/s.
    pub phase_crossover: Option<f64>,
    /// Gain margin $1/|CG|$ there.
    pub gain_margin: Option<f64>,
}

/// A phase difference brought into $(-\pi, \pi]$.
fn wrap(d: f64) -> f64 {
    let tau = 2.0 * std::f64::consts::PI;
    d - tau * ((d + std::f64::consts::PI) / tau).ceil() + tau
}

/// The margins of a tuning on the plant (dead time included), from the continuously unwrapped
/// phase on a logarithmic grid of 4 000 points over eight decades around the plant's scale, each
/// crossing refined by bisection.
///
/// # Errors
/// Failures of the plant's frequency scale.
pub fn margins(g: &Tf, t: &Tuning) -> Result<Margins, DesignError> {
    let c = |w: f64| {
        let jw = num_complex::Complex64::new(0.0, w);
        let mut v = num_complex::Complex64::new(1.0, 0.0);
        if let Some(ti) = t.ti {
            v += 1.0 / (jw * ti);
        }
        if let Some(td) = t.td {
            v += jw * td;
        }
        v * t.kp
    };
    let l = |w: f64| c(w) * g.freq(w);
    let scale = g.frequency_scale()?.max(1e-12);
    let (lo, hi) = (1e-4 * scale, 1e4 * scale);
    let n = 4000;
    let grid: Vec<f64> = (0..=n).map(|k| lo * (hi / lo).powf(k as f64 / n as f64)).collect();
    // Phase unwrapped along the grid from its principal value at the lowest frequency (where an
    // integrating controller gives about -90°, a proportional one about 0).
    let mut phase = Vec::with_capacity(grid.len());
    let mut prev = l(grid[0]).arg();
    let mut acc = prev;
    for &w in &grid {
        let a = l(w).arg();
        acc += wrap(a - prev);
        prev = a;
        phase.push(acc);
    }
    let bisect = |a: f64, b: f64, f: &dyn Fn(f64) -> f64| {
        let (mut a, mut b, fa) = (a, b, f(a));
        for _ in 0..100 {
            let m = (a * b).sqrt();
            if (f(m) > 0.0) == (fa > 0.0) {
                a = m;
            } else {
                b = m;
            }
        }
        (a * b).sqrt()
    };
    let mut crossover = None;
    for k in 1..grid.len() {
        let (m0, m1) = (l(grid[k - 1]).norm(), l(grid[k]).norm());
        if (m0 - 1.0) * (m1 - 1.0) <= 0.0 && m0 != m1 {
            crossover = Some((k, bisect(grid[k - 1], grid[k], &|w| l(w).norm() - 1.0)));
            break;
        }
    }
    // The unwrapped phase at a refined frequency: the grid value plus the small step to it.
    let phase_at = |k: usize, w: f64| phase[k] + wrap(l(w).arg() - l(grid[k]).arg());
    let (crossover_w, phase_margin) = match crossover {
        Some((k, w)) => (Some(w), Some(180.0 + phase_at(k, w).to_degrees())),
        None => (None, None),
    };
    let mut phase_crossover = None;
    for k in 1..grid.len() {
        let target = -std::f64::consts::PI;
        if (phase[k - 1] - target) * (phase[k] - target) <= 0.0 && phase[k - 1] != phase[k] {
            let w = bisect(grid[k - 1], grid[k], &|w| phase_at(k - 1, w) - target);
            phase_crossover = Some(w);
            break;
        }
    }
    Ok(Margins {
        crossover: crossover_w,
        phase_margin,
        phase_crossover,
        gain_margin: phase_crossover.map(|w| 1.0 / l(w).norm()),
    })
}

/// Ziegler–Nichols (1942) and Tyreus–Luyben (1992) settings from an ultimate point.
pub fn tuning_rules(u: &Ultimate) -> Vec<Tuning> {
    let (ku, tu) = (u.gain, u.period);
    vec![
        Tuning { rule: "Ziegler-Nichols P", kp: 0.5 * ku, ti: None, td: None },
        Tuning { rule: "Ziegler-Nichols PI", kp: 0.45 * ku, ti: Some(tu / 1.2), td: None },
        Tuning { rule: "Ziegler-Nichols PID", kp: 0.6 * ku, ti: Some(0.5 * tu), td: Some(0.125 * tu) },
        Tuning { rule: "Tyreus-Luyben PI", kp: ku / 3.2, ti: Some(2.2 * tu), td: None },
        Tuning { rule: "Tyreus-Luyben PID", kp: ku / 2.2, ti: Some(2.2 * tu), td: Some(tu / 6.3) },
    ]
}

/// The exact ultimate point of $G$: its first phase crossover $G(j\omega_u) < 0$,
/// $K_u = -1/G(j\omega_u)$. `None` when the Nyquist plot never crosses the negative real axis.
///
/// # Errors
/// Failures of the crossing search.
pub fn exact_ultimate(g: &Tf) -> Result<Option<Ultimate>, DesignError> {
    let wmax = g.default_max_frequency()?;
    let pc = g.real_axis_crossings(wmax)?.negative_real();
    Ok(pc.first().map(|c| Ultimate {
        gain: -1.0 / c.g.re,
        frequency: c.frequency,
        period: 2.0 * std::f64::consts::PI / c.frequency,
    }))
}

/// The relay experiment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RelayTest {
    /// Relay output $h > 0$.
    pub amplitude: f64,
    /// Hysteresis half-width $\varepsilon \ge 0$ (noise immunity).
    pub hysteresis: f64,
    /// Length of the experiment (default: 40 periods of the exact ultimate frequency, or 200 s).
    pub t_end: Option<f64>,
}

/// The most relay switches an experiment may be expected to make (two per ultimate period):
/// a longer `t_end` is refused before simulating. The simulation's own switch budget is twenty
/// times larger, so that the relay's true period, which differs from the ultimate period by the
/// describing function's error, cannot exhaust it; at about 10 µs a switch the largest accepted
/// experiment takes about a second.
pub const AUTOTUNE_MAX_SWITCHES: f64 = 1e5;

/// The outcome of [`autotune`].
#[derive(Debug, Clone, PartialEq)]
pub struct Autotune {
    /// The simulated experiment.
    pub trace: SwitchedTrace,
    /// Measured amplitude $a$ of $y$ (half peak-to-peak, last quarter of the run).
    pub amplitude: f64,
    /// Measured period $T$ (from the located switching instants).
    pub period: f64,
    /// The estimate $(\hat K_u, \hat\omega_u, \hat T_u)$ from the describing function of the relay.
    pub estimate: Ultimate,
    /// The exact ultimate point of $G$ (`None` when it has no phase crossover).
    pub exact: Option<Ultimate>,
    /// The describing-function prediction of the relay oscillation $(a, \omega)$ itself.
    pub predicted: Option<(f64, f64)>,
    /// $\hat K_u/K_u - 1$.
    pub gain_error: Option<f64>,
    /// $\hat T_u/T_u - 1$.
    pub period_error: Option<f64>,
    /// Settings from the estimate.
    pub tunings: Vec<Tuning>,
    /// The margins each of those settings gives on the true plant (same order).
    pub margins: Vec<Margins>,
    /// Settings from the exact ultimate point.
    pub exact_tunings: Vec<Tuning>,
}

/// Runs the relay experiment on $G$ (delay allowed) and derives the settings.
///
/// # Errors
/// Invalid relay parameters; a plant with direct feed-through; an experiment that does not
/// settle into an oscillation (e.g. a first-order plant without delay, where the relay chatters
/// without limit — reported, not hidden); the simulator's errors.
pub fn autotune(g: &Tf, test: &RelayTest) -> Result<Autotune, DesignError> {
    let h = positive("relay.amplitude", test.amplitude)?;
    let eps = non_negative("relay.hysteresis", test.hysteresis)?;
    let rational = g.rational_part()?;
    if rational.relative_degree() == 0 {
        return Err(DesignError::Plant("the relay experiment needs a strictly proper plant".into()));
    }
    if rational.relative_degree() == 1 && g.delay() == 0.0 && eps == 0.0 {
        return Err(DesignError::NoOscillation(
            "a relay without hysteresis around a plant of relative degree 1 without delay chatters at an infinite frequency (sliding): give the relay hysteresis".into(),
        ));
    }
    let exact = exact_ultimate(g)?;
    let t_end = match test.t_end {
        Some(t) => positive("relay.t_end", t)?,
        None => exact.map_or(200.0, |u| 40.0 * u.period),
    };
    let (lp, n) = SwitchedLoop::relay_feedback(g, h, eps)?;
    let mut opts = SwitchedOptions::new(t_end);
    opts.dt = t_end / 200_000.0;
    if let Some(u) = exact {
        // The relay switches about twice per ultimate period (the relay's own period differs
        // from Tu by the describing function's error, a few per cent for a first-order lag with
        // dead time): decline a run that would spend half the switch budget before its end
        // rather than simulate until it does.
        let expected = 2.0 * t_end / u.period;
        if expected > AUTOTUNE_MAX_SWITCHES {
            return Err(DesignError::Unsupported(format!(
                "relay.t_end = {t_end} s holds about {expected:.3e} relay switches (two per ultimate period Tu = {:.6e} s), more than the experiment's budget of {AUTOTUNE_MAX_SWITCHES:e}: give t_end at most {:.3e} s (40 periods, the default, are enough)",
                u.period,
                0.5 * AUTOTUNE_MAX_SWITCHES * u.period
            )));
        }
    }
    let trace = lp.simulate(&vec![0.0; n], &opts)?;
    let (amplitude, period) = trace.steady_oscillation(0.75 * t_end).ok_or_else(|| {
        DesignError::NoOscillation(format!(
            "the relay did not settle into an oscillation in the last quarter of the {t_end} s experiment"
        ))
    })?;
    let kin = if amplitude > eps {
        (amplitude * amplitude - eps * eps).sqrt()
    } else {
        return Err(DesignError::NoOscillation(format!(
            "the oscillation amplitude {amplitude} does not exceed the hysteresis {eps}"
        )));
    };
    let gain = 4.0 * h / (std::f64::consts::PI * kin);
    let estimate = Ultimate { gain, frequency: 2.0 * std::f64::consts::PI / period, period };
    let (gn, k) = crate::normalised(g)?;
    let relay = Element::relay(h * k, 0.0, eps).map_err(|e| DesignError::Unsupported(e.to_string()))?;
    let predicted = lure_descfn::predict(&gn, &relay)?
        .limit_cycles
        .iter()
        .filter(|c| c.stable)
        .min_by(|a, b| a.frequency.total_cmp(&b.frequency))
        .map(|c| (c.amplitude, c.frequency));
    Ok(Autotune {
        amplitude,
        period,
        estimate,
        exact,
        predicted,
        gain_error: exact.map(|u| estimate.gain / u.gain - 1.0),
        period_error: exact.map(|u| estimate.period / u.period - 1.0),
        margins: tuning_rules(&estimate).iter().map(|t| margins(g, t)).collect::<Result<_, _>>()?,
        tunings: tuning_rules(&estimate),
        exact_tunings: exact.map(|u| tuning_rules(&u)).unwrap_or_default(),
        trace,
    })
}
