//! The elements, their characteristics, sectors and breakpoints.

use crate::error::NlError;
use crate::state::State;
use lure_expr::Function;

/// A sector $[k_1, k_2]$: $k_1 x^2 \le x f(x) \le k_2 x^2$ for every $x$ ($k_2$ may be $+\infty$).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sector {
    /// Lower slope $k_1$.
    pub k1: f64,
    /// Upper slope $k_2$ (`f64::INFINITY` when unbounded).
    pub k2: f64,
}

impl Sector {
    /// Whether $k_1 x^2 \le x y \le k_2 x^2$ (with a relative tolerance for rounding).
    pub fn contains(&self, x: f64, y: f64) -> bool {
        let xy = x * y;
        let x2 = x * x;
        let tol = 1e-12 * (xy.abs() + x2 * self.k1.abs().max(if self.k2.is_finite() { self.k2.abs() } else { 0.0 }));
        xy >= self.k1 * x2 - tol && (self.k2.is_infinite() || xy <= self.k2 * x2 + tol)
    }
}

/// The kinds of the catalogue, with their names in input files.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kind {
    /// `saturation`
    Saturation,
    /// `deadzone`
    DeadZone,
    /// `relay`
    Relay,
    /// `backlash`
    Backlash,
    /// `coulomb`
    Coulomb,
    /// `quantizer`
    Quantizer,
    /// `square_law`
    SquareLaw,
    /// `cubic`
    Cubic,
    /// `custom`
    Custom,
}

impl Kind {
    /// The name used in input files.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Saturation => "saturation",
            Kind::DeadZone => "deadzone",
            Kind::Relay => "relay",
            Kind::Backlash => "backlash",
            Kind::Coulomb => "coulomb",
            Kind::Quantizer => "quantizer",
            Kind::SquareLaw => "square_law",
            Kind::Cubic => "cubic",
            Kind::Custom => "custom",
        }
    }

    /// Looks a kind up by its file name.
    pub fn from_name(s: &str) -> Option<Kind> {
        Some(match s {
            "saturation" => Kind::Saturation,
            "deadzone" => Kind::DeadZone,
            "relay" => Kind::Relay,
            "backlash" => Kind::Backlash,
            "coulomb" => Kind::Coulomb,
            "quantizer" => Kind::Quantizer,
            "square_law" => Kind::SquareLaw,
            "cubic" => Kind::Cubic,
            "custom" => Kind::Custom,
            _ => return None,
        })
    }
}

/// A custom static element $y = f(x)$ from an expression in `x`.
#[derive(Debug, Clone, PartialEq)]
pub struct Custom {
    f: Function,
    odd: bool,
    /// The zeros of the arguments of its `sgn` calls on $|x| \le 10^3$ (its jumps).
    jumps: Vec<f64>,
    /// The zeros on $|x| \le 10^3$ of its [`Function::kink_functions`] (its kinks), jumps
    /// excluded.
    kinks: Vec<f64>,
    switching: Vec<Function>,
}

/// How many of a custom expression's kink functions are searched for zeros.
const MAX_KINK_FUNCTIONS: usize = 64;

/// The zeros on $|x| \le 10^3$ of one-variable functions: sign changes between finite values
/// on a grid of 20 000 intervals refined by 60 bisections, and exact zeros of the grid (of a
/// run of exact zeros, such as the argument of `abs(x - sat(x))` on $|x| \le 1$, only its
/// ends); sorted, near-duplicates merged.
fn zeros_of(fs: &[Function]) -> Vec<f64> {
    let n = 20_000;
    let xs = |k: usize| -1e3 + 2e3 * k as f64 / n as f64;
    let mut out = Vec::new();
    for s in fs {
        let vals: Vec<f64> = (0..=n).map(|k| s.eval(&[xs(k)])).collect();
        for k in 0..=n {
            let v = vals[k];
            if v == 0.0 {
                if k == 0 || k == n || vals[k - 1] != 0.0 || vals[k + 1] != 0.0 {
                    out.push(xs(k));
                }
                continue;
            }
            let prev = if k > 0 { vals[k - 1] } else { f64::NAN };
            if prev != 0.0 && prev.is_finite() && v.is_finite() && (v < 0.0) != (prev < 0.0) {
                let (mut a, mut b) = (xs(k - 1), xs(k));
                for _ in 0..60 {
                    let m = 0.5 * (a + b);
                    if (s.eval(&[m]) < 0.0) == (prev < 0.0) {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                out.push(0.5 * (a + b));
            }
        }
    }
    out.sort_by(f64::total_cmp);
    out.dedup_by(|b, a| (*b - *a).abs() <= 1e-12 * (1.0 + a.abs()));
    out
}

impl Custom {
    /// Parses and checks an expression in `x` (finite on a test grid of $|x| \le 100$).
    ///
    /// # Errors
    /// [`NlError::Expr`] for a syntax error or a name other than `x`; [`NlError::NotFinite`]
    /// when the expression is NaN or infinite at a test point.
    pub fn new(expr: &str) -> Result<Self, NlError> {
        let f = Function::parse(expr, &["x"])?;
        let mut odd = true;
        for k in 0..=800 {
            let x = -100.0 + 0.5 * (k / 2) as f64 + if k % 2 == 1 { 0.013 } else { 0.0 };
            let y = f.eval(&[x]);
            if !y.is_finite() {
                return Err(NlError::NotFinite { x, value: y });
            }
            let ym = f.eval(&[-x]);
            if (y + ym).abs() > 1e-12 * (1.0 + y.abs()) {
                odd = false;
            }
        }
        let switching = f.switching_functions();
        let jumps = zeros_of(&switching);
        // Kinks only improve the quadrature (it converges without them), so the search is
        // bounded: the first 64 kink functions.
        let kink_fns = f.kink_functions();
        let mut kinks = zeros_of(&kink_fns[..kink_fns.len().min(MAX_KINK_FUNCTIONS)]);
        kinks.retain(|k| !jumps.iter().any(|j| (k - j).abs() <= 1e-12 * (1.0 + j.abs())));
        Ok(Custom { f, odd, jumps, kinks, switching })
    }

    /// The inputs in $|x| \le 10^3$ where the expression jumps (zeros of its `sgn` arguments).
    pub fn jumps(&self) -> &[f64] {
        &self.jumps
    }

    /// The inputs in $|x| \le 10^3$ where the expression is continuous but not smooth (the
    /// zeros of the arguments of `abs` and `sqrt`, where the argument of `sat` is ±1, the bases
    /// of non-integer powers; from the first 64 such arguments, found by sign changes, so a
    /// zero where an argument only touches 0 is missed).
    pub fn kinks(&self) -> &[f64] {
        &self.kinks
    }

    /// The expression.
    pub fn function(&self) -> &Function {
        &self.f
    }
}

/// An element of the catalogue. Construct with the `new_*` functions or by
/// [`Element::from_params`] / [`Element::from_inline`], which validate every parameter.
#[derive(Debug, Clone, PartialEq)]
pub enum Element {
    /// Saturation (amplifier or actuator limit):
    /// $y = Kx$ for $|x| \le S$, $y = KS\\,\operatorname{sgn} x$ beyond. Sector $[0, K]$.
    Saturation {
        /// Slope $K > 0$.
        slope: f64,
        /// Input breakpoint $S > 0$.
        breakpoint: f64,
    },
    /// Dead zone (valve overlap, static friction in a drive):
    /// $y = 0$ for $|x| \le \delta$, $y = K(x - \delta\operatorname{sgn}x)$ beyond. Sector $[0, K]$.
    DeadZone {
        /// Slope $K > 0$.
        slope: f64,
        /// Half-width $\delta \ge 0$.
        half_width: f64,
    },
    /// Relay with output $M$, dead zone $\delta$ and hysteresis $h$ (on–off thrusters,
    /// thermostats): output in $\\{-M, 0, M\\}$; it goes to $+M$ when $x$ rises to $\delta + h$,
    /// leaves $+M$ when $x$ falls to $\delta - h$ (to $0$, or to $-M$ if $x$ also reaches
    /// $-(\delta + h)$), symmetrically for $-M$. With $h = 0$ it is memoryless,
    /// $y = M\operatorname{sgn}x$ for $|x| \ge \delta$ ($\operatorname{sgn}0 = 0$), sector
    /// $[0, M/\delta]$ ($[0, \infty)$ for $\delta = 0$). With $h > 0$ it has memory and no sector.
    Relay {
        /// Output level $M > 0$.
        output: f64,
        /// Dead zone $\delta \ge 0$.
        deadzone: f64,
        /// Hysteresis $h \ge 0$.
        hysteresis: f64,
    },
    /// Friction-controlled backlash of total gap $b$ (gear play): the output follows
    /// $K(x - b/2)$ while the input rises in contact, $K(x + b/2)$ while it falls in contact, and
    /// holds in between. Memory; no sector ($x f(x) < 0$ on a return branch near $x = 0$).
    Backlash {
        /// Slope $K > 0$.
        slope: f64,
        /// Total gap $b \ge 0$ (play $\pm b/2$).
        gap: f64,
    },
    /// Coulomb plus viscous friction: $y = F\operatorname{sgn}x + c x$. Sector $[c, \infty)$
    /// ($[c, c]$ when $F = 0$).
    Coulomb {
        /// Coulomb force $F \ge 0$.
        force: f64,
        /// Viscous coefficient $c \ge 0$.
        viscous: f64,
    },
    /// Midtread quantiser (A/D converter, stepper): $y = q\\,\operatorname{round}(x/q)$, levels
    /// switching at odd multiples of $q/2$ (halves round away from zero). Sector $[0, 2]$.
    Quantizer {
        /// Step $q > 0$.
        step: f64,
    },
    /// Square law (turbulent flow, aerodynamic drag): $y = c\\,x|x|$. Sector $[0, \infty)$.
    SquareLaw {
        /// Gain $c > 0$.
        gain: f64,
    },
    /// Cubic (hardening spring): $y = c x^3$. Sector $[0, \infty)$.
    Cubic {
        /// Gain $c > 0$.
        gain: f64,
    },
    /// A static element from an expression in `x` (assumed memoryless; its sector is
    /// estimated by sampling, see [`Element::sector`]).
    Custom(Box<Custom>),
}

fn positive(kind: Kind, param: &'static str, v: f64) -> Result<f64, NlError> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(NlError::InvalidValue { kind: kind.name(), param, requirement: "a finite number > 0", value: v })
    }
}

fn non_negative(kind: Kind, param: &'static str, v: f64) -> Result<f64, NlError> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(NlError::InvalidValue { kind: kind.name(), param, requirement: "a finite number >= 0", value: v })
    }
}

fn sgn(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

impl Element {
    /// Saturation of slope $K$ with input breakpoint $S$.
    ///
    /// # Errors
    /// $K$ or $S$ not finite and positive.
    pub fn saturation(slope: f64, breakpoint: f64) -> Result<Self, NlError> {
        Ok(Element::Saturation {
            slope: positive(Kind::Saturation, "slope", slope)?,
            breakpoint: positive(Kind::Saturation, "breakpoint", breakpoint)?,
        })
    }

    /// Dead zone of slope $K$ and half-width $\delta$.
    ///
    /// # Errors
    /// $K \le 0$, $\delta < 0$, or a non-finite value.
    pub fn deadzone(slope: f64, half_width: f64) -> Result<Self, NlError> {
        Ok(Element::DeadZone {
            slope: positive(Kind::DeadZone, "slope", slope)?,
            half_width: non_negative(Kind::DeadZone, "half_width", half_width)?,
        })
    }

    /// Relay of output $M$, dead zone $\delta$ and hysteresis $h$.
    ///
    /// # Errors
    /// $M \le 0$, $\delta < 0$, $h < 0$, or a non-finite value.
    pub fn relay(output: f64, deadzone: f64, hysteresis: f64) -> Result<Self, NlError> {
        Ok(Element::Relay {
            output: positive(Kind::Relay, "output", output)?,
            deadzone: non_negative(Kind::Relay, "deadzone", deadzone)?,
            hysteresis: non_negative(Kind::Relay, "hysteresis", hysteresis)?,
        })
    }

    /// Backlash of slope $K$ and total gap $b$.
    ///
    /// # Errors
    /// $K \le 0$, $b < 0$, or a non-finite value.
    pub fn backlash(slope: f64, gap: f64) -> Result<Self, NlError> {
        Ok(Element::Backlash {
            slope: positive(Kind::Backlash, "slope", slope)?,
            gap: non_negative(Kind::Backlash, "gap", gap)?,
        })
    }

    /// Coulomb force $F$ plus viscous friction $c$.
    ///
    /// # Errors
    /// Negative or non-finite values, or both zero.
    pub fn coulomb(force: f64, viscous: f64) -> Result<Self, NlError> {
        let force = non_negative(Kind::Coulomb, "force", force)?;
        let viscous = non_negative(Kind::Coulomb, "viscous", viscous)?;
        if force == 0.0 && viscous == 0.0 {
            return Err(NlError::InvalidValue {
                kind: "coulomb",
                param: "force",
                requirement: "> 0 when viscous is 0",
                value: 0.0,
            });
        }
        Ok(Element::Coulomb { force, viscous })
    }

    /// Midtread quantiser of step $q$.
    ///
    /// # Errors
    /// $q$ not finite and positive.
    pub fn quantizer(step: f64) -> Result<Self, NlError> {
        Ok(Element::Quantizer { step: positive(Kind::Quantizer, "step", step)? })
    }

    /// Square law $c\\,x|x|$.
    ///
    /// # Errors
    /// $c$ not finite and positive.
    pub fn square_law(gain: f64) -> Result<Self, NlError> {
        Ok(Element::SquareLaw { gain: positive(Kind::SquareLaw, "gain", gain)? })
    }

    /// Cubic $c x^3$.
    ///
    /// # Errors
    /// $c$ not finite and positive.
    pub fn cubic(gain: f64) -> Result<Self, NlError> {
        Ok(Element::Cubic { gain: positive(Kind::Cubic, "gain", gain)? })
    }

    /// Custom static element from an expression in `x`.
    ///
    /// # Errors
    /// See [`Custom::new`].
    pub fn custom(expr: &str) -> Result<Self, NlError> {
        Ok(Element::Custom(Box::new(Custom::new(expr)?)))
    }

    /// The kind.
    pub fn kind(&self) -> Kind {
        match self {
            Element::Saturation { .. } => Kind::Saturation,
            Element::DeadZone { .. } => Kind::DeadZone,
            Element::Relay { .. } => Kind::Relay,
            Element::Backlash { .. } => Kind::Backlash,
            Element::Coulomb { .. } => Kind::Coulomb,
            Element::Quantizer { .. } => Kind::Quantizer,
            Element::SquareLaw { .. } => Kind::SquareLaw,
            Element::Cubic { .. } => Kind::Cubic,
            Element::Custom(_) => Kind::Custom,
        }
    }

    /// Whether the output depends on the input's history (backlash, relay with $h > 0$).
    pub fn has_memory(&self) -> bool {
        match self {
            Element::Relay { hysteresis, .. } => *hysteresis > 0.0,
            Element::Backlash { gap, .. } => *gap > 0.0,
            _ => false,
        }
    }

    /// Whether $f(-x) = -f(x)$ (for memory elements: half-wave symmetric loops).
    pub fn is_odd(&self) -> bool {
        match self {
            Element::Custom(c) => c.odd,
            _ => true,
        }
    }

    /// Whether the characteristic jumps somewhere (relays, Coulomb friction, quantiser), so a
    /// simulator must treat its breakpoints as switching surfaces.
    pub fn is_discontinuous(&self) -> bool {
        match self {
            Element::Relay { .. } | Element::Quantizer { .. } => true,
            Element::Coulomb { force, .. } => *force > 0.0,
            Element::Custom(c) => c.f.is_discontinuous(),
            _ => false,
        }
    }

    /// The exact sector of a memoryless element; `None` for an element with memory.
    ///
    /// For a custom element the sector is estimated from $f(x)/x$ on a logarithmic grid of
    /// $10^{-6} \le |x| \le 10^{6}$ (see [`Element::sector_is_exact`]).
    pub fn sector(&self) -> Option<Sector> {
        if self.has_memory() {
            return None;
        }
        Some(match self {
            Element::Saturation { slope, .. } | Element::DeadZone { slope, .. } => Sector { k1: 0.0, k2: *slope },
            Element::Relay { output, deadzone, .. } => {
                Sector { k1: 0.0, k2: if *deadzone > 0.0 { output / deadzone } else { f64::INFINITY } }
            }
            Element::Coulomb { force, viscous } => {
                Sector { k1: *viscous, k2: if *force > 0.0 { f64::INFINITY } else { *viscous } }
            }
            Element::Quantizer { .. } => Sector { k1: 0.0, k2: 2.0 },
            Element::SquareLaw { .. } | Element::Cubic { .. } => Sector { k1: 0.0, k2: f64::INFINITY },
            Element::Custom(c) => {
                let mut k1 = f64::INFINITY;
                let mut k2 = f64::NEG_INFINITY;
                for i in 0..=1200 {
                    let m = 10f64.powf(-6.0 + 12.0 * i as f64 / 1200.0);
                    for x in [m, -m] {
                        let r = c.f.eval(&[x]) / x;
                        if r.is_finite() {
                            k1 = k1.min(r);
                            k2 = k2.max(r);
                        }
                    }
                }
                Sector { k1, k2 }
            }
            Element::Backlash { slope, .. } => Sector { k1: *slope, k2: *slope },
        })
    }

    /// Whether [`Element::sector`] is exact (false only for custom elements).
    pub fn sector_is_exact(&self) -> bool {
        !matches!(self, Element::Custom(_))
    }

    /// The natural scale of $N(A)$: the slope or gain, or the output over its threshold
    /// (used to state tolerances).
    pub fn scale(&self) -> f64 {
        match self {
            Element::Saturation { slope, .. } | Element::DeadZone { slope, .. } | Element::Backlash { slope, .. } => {
                *slope
            }
            Element::Relay { output, deadzone, hysteresis } => {
                let t = deadzone + hysteresis;
                if t > 0.0 {
                    output / t
                } else {
                    *output
                }
            }
            Element::Coulomb { force, viscous } => force + viscous,
            Element::Quantizer { .. } => 1.0,
            Element::SquareLaw { gain } | Element::Cubic { gain } => *gain,
            Element::Custom(_) => 1.0,
        }
    }

    /// The input amplitude below which a sinusoid produces no fundamental (the element never
    /// leaves its rest state): $\delta + h$ for a relay, $\delta$ for a dead zone, $b/2$ for
    /// backlash, $q/2$ for the quantiser, 0 otherwise.
    pub fn threshold(&self) -> f64 {
        match self {
            Element::Relay { deadzone, hysteresis, .. } => deadzone + hysteresis,
            Element::DeadZone { half_width, .. } => *half_width,
            Element::Backlash { gap, .. } => gap / 2.0,
            Element::Quantizer { step } => step / 2.0,
            _ => 0.0,
        }
    }

    /// Inputs in $[-a, a]$ where the characteristic has a kink or a jump (for memory elements:
    /// the fixed switching levels), ascending.
    pub fn breakpoints(&self, a: f64) -> Vec<f64> {
        if let Element::Custom(c) = self {
            let mut v: Vec<f64> = c.jumps.iter().chain(&c.kinks).copied().filter(|x| x.abs() <= a).collect();
            v.sort_by(f64::total_cmp);
            return v;
        }
        let mut v: Vec<f64> = match self {
            Element::Saturation { breakpoint, .. } => vec![*breakpoint],
            Element::DeadZone { half_width, .. } => vec![*half_width],
            Element::Relay { deadzone, hysteresis, .. } => vec![deadzone + hysteresis, (deadzone - hysteresis).abs()],
            Element::Coulomb { .. } | Element::SquareLaw { .. } => vec![0.0],
            Element::Quantizer { step } => {
                let n = ((a / step + 0.5).floor() as i64).clamp(0, 1_000_000);
                (1..=n).map(|k| (k as f64 - 0.5) * step).collect()
            }
            Element::Backlash { .. } | Element::Cubic { .. } | Element::Custom(_) => vec![],
        };
        let neg: Vec<f64> = v.iter().map(|x| -x).collect();
        v.extend(neg);
        v.retain(|x| x.abs() <= a);
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    }

    /// The static characteristic $y = f(x)$; `None` for an element with memory.
    pub fn eval(&self, x: f64) -> Option<f64> {
        if self.has_memory() {
            return None;
        }
        Some(self.characteristic(x))
    }

    /// The static characteristic without the memory check: for a relay with hysteresis its
    /// $h = 0$ limit, for backlash $Kx$. Use [`Element::eval`] unless the element is known to be
    /// memoryless.
    pub fn characteristic(&self, x: f64) -> f64 {
        match self {
            Element::Saturation { slope, breakpoint } => slope * x.clamp(-breakpoint, *breakpoint),
            Element::DeadZone { slope, half_width } => {
                if x.abs() <= *half_width {
                    0.0
                } else {
                    slope * (x - half_width * sgn(x))
                }
            }
            Element::Relay { output, deadzone, .. } => {
                if *deadzone == 0.0 || x.abs() >= *deadzone {
                    output * sgn(x)
                } else {
                    0.0
                }
            }
            Element::Coulomb { force, viscous } => force * sgn(x) + viscous * x,
            Element::Quantizer { step } => step * (x / step).round(),
            Element::SquareLaw { gain } => gain * x * x.abs(),
            Element::Cubic { gain } => gain * x * x * x,
            Element::Custom(c) => c.f.eval(&[x]),
            Element::Backlash { slope, .. } => slope * x,
        }
    }

    /// The smooth piece of the static characteristic that holds at `at`, continued
    /// analytically to `x` (for example the constant $KS$ of a saturated branch, or the line
    /// $Kx$ of its linear branch). A simulator evaluates its right-hand side with the piece of the
    /// region it is in, so that a step that overshoots a breakpoint before the event is located
    /// stays smooth. For elements without breakpoints this is the characteristic itself.
    pub fn branch(&self, at: f64, x: f64) -> f64 {
        match self {
            Element::Saturation { slope, breakpoint } => {
                if at.abs() < *breakpoint {
                    slope * x
                } else {
                    slope * breakpoint * sgn(at)
                }
            }
            Element::DeadZone { slope, half_width } => {
                if at.abs() < *half_width {
                    0.0
                } else {
                    slope * (x - half_width * sgn(at))
                }
            }
            Element::Relay { .. } | Element::Quantizer { .. } => self.characteristic(at),
            Element::Coulomb { force, viscous } => force * sgn(at) + viscous * x,
            Element::SquareLaw { gain } => gain * sgn(at) * x * x,
            Element::Custom(c) if !c.switching.is_empty() => {
                // The expression with each sgn fixed to its sign at `at`.
                let signs: Vec<f64> = c.switching.iter().map(|s| sgn(s.eval(&[at]))).collect();
                c.f.eval_with_signs(&[x], &signs)
            }
            _ => self.characteristic(x),
        }
    }

    /// Output for input `x` in state `s` (see [`State`]); for a memoryless element the state
    /// is ignored.
    pub fn output(&self, s: &State, x: f64) -> f64 {
        match (self, s) {
            (Element::Relay { output, .. }, State::Relay { level }) if self.has_memory() => output * f64::from(*level),
            (Element::Backlash { slope, gap }, State::Backlash { y, mode }) => match mode {
                1 => slope * (x - gap / 2.0),
                -1 => slope * (x + gap / 2.0),
                _ => *y,
            },
            _ => self.characteristic(x),
        }
    }
}
