//! Closed-form describing functions.
//!
//! For $x = A\sin\theta$ the fundamental of the output is $b_1\sin\theta + a_1\cos\theta$ with
//! $b_1 = \frac1\pi\int_0^{2\pi} y\sin\theta\\,d\theta$, $a_1 = \frac1\pi\int_0^{2\pi} y\cos\theta\\,d\theta$,
//! and $N(A) = (b_1 + j a_1)/A$. The forms below are the classical ones (Gelb & Vander Velde,
//! *Multiple-Input Describing Functions and Nonlinear System Design*, 1968, ch. 2; Slotine &
//! Li, *Applied Nonlinear Control*, 1991, §5.3), rewritten so that none cancels
//! catastrophically near its threshold: every $\sqrt{1 - (d/A)^2}$ is computed as
//! $\sqrt{(A-d)(A+d)}/A$, $\sin^{-1}$ near 1 as an `atan2`, and the differences that vanish at
//! the threshold by their series.

use lure_nonlinearities::Element;
use num_complex::Complex64;
use std::f64::consts::{FRAC_2_PI, PI};

/// $\sqrt{1 - (d/A)^2}$ without cancellation for $A \approx d$.
#[inline]
fn cos_of_asin(d: f64, a: f64) -> f64 {
    let p = (a - d) * (a + d);
    if p.is_finite() {
        p.max(0.0).sqrt() / a
    } else {
        // a^2 overflows (a beyond 1e154): the same quantity in the ratio u = d/a.
        let u = d / a;
        ((1.0 - u) * (1.0 + u)).max(0.0).sqrt()
    }
}

/// $g(r) = \sin^{-1} r - r\sqrt{1 - r^2} = \int_0^r \frac{2t^2}{\sqrt{1-t^2}}dt$, the
/// dead-zone bracket. For small $r$ by its series
/// $2\sum_k \binom{2k}{k}4^{-k} r^{2k+3}/(2k+3)$ (no cancellation).
fn deadzone_bracket(r: f64, u: f64) -> f64 {
    if r < 0.5 {
        let r2 = r * r;
        let mut term = 1.0; // binom(2k, k) / 4^k
        let mut pow = r2 * r; // r^(2k+3)
        let mut sum = 0.0;
        for k in 0..60 {
            let add = term * pow / (2 * k + 3) as f64;
            sum += add;
            if add < 1e-18 * sum {
                break;
            }
            term *= (2 * k + 1) as f64 / (2 * k + 2) as f64;
            pow *= r2;
        }
        2.0 * sum
    } else {
        r.atan2(u) - u * r
    }
}

/// $\psi - \sin\psi$ without cancellation for small $\psi$.
fn psi_minus_sin(psi: f64) -> f64 {
    if psi < 0.5 {
        let p2 = psi * psi;
        let mut term = psi * p2 / 6.0;
        let mut sum = 0.0;
        for k in 0..30 {
            sum += term;
            if term.abs() < 1e-18 * sum.abs() {
                break;
            }
            term *= -p2 / (((2 * k + 4) * (2 * k + 5)) as f64);
        }
        sum
    } else {
        psi - psi.sin()
    }
}

/// Saturation of slope $K$ and breakpoint $S$:
/// $$N(A) = \frac{2K}{\pi}\left[\sin^{-1}\frac SA + \frac SA\sqrt{1 - \frac{S^2}{A^2}}\right],\ A > S;\qquad N = K,\ A \le S.$$
pub fn saturation(k: f64, s: f64, a: f64) -> f64 {
    if a <= s {
        return k;
    }
    let u = s / a;
    let r = cos_of_asin(s, a);
    FRAC_2_PI * k * (u.atan2(r) + u * r)
}

/// Dead zone of slope $K$ and half-width $\delta$: $N = K - N_{\text{sat}}(S = \delta)$, i.e.
/// $$N(A) = \frac{2K}{\pi}\left[\cos^{-1}\frac\delta A - \frac\delta A\sqrt{1 - \frac{\delta^2}{A^2}}\right],\ A > \delta;\qquad N = 0,\ A \le \delta.$$
pub fn deadzone(k: f64, d: f64, a: f64) -> f64 {
    if a <= d {
        return 0.0;
    }
    let u = d / a;
    let r = cos_of_asin(d, a);
    FRAC_2_PI * k * deadzone_bracket(r, u)
}

/// Relay of output $M$, dead zone $\delta$ and hysteresis $h$; for $A \ge \delta + h$ it
/// switches on at $A\sin\theta = \delta + h$ and off at $A\sin\theta = \delta - h$:
/// $$N(A) = \frac{2M}{\pi A}\left[\sqrt{1 - \left(\tfrac{\delta+h}{A}\right)^2} + \sqrt{1 - \left(\tfrac{\delta-h}{A}\right)^2}\right] - j\\,\frac{4Mh}{\pi A^2}.$$
/// Special cases: ideal relay $4M/(\pi A)$; dead zone $\frac{4M}{\pi A}\sqrt{1 - \delta^2/A^2}$;
/// hysteresis $\frac{4M}{\pi A}e^{-j\sin^{-1}(h/A)}$. $N = 0$ below $\delta + h$.
pub fn relay(m: f64, d: f64, h: f64, a: f64) -> Complex64 {
    if a < d + h {
        return Complex64::new(0.0, 0.0);
    }
    let re = 2.0 * m / (PI * a) * (cos_of_asin(d + h, a) + cos_of_asin((d - h).abs(), a));
    let im = -4.0 * m * h / (PI * a * a);
    Complex64::new(re, im)
}

/// Friction-controlled backlash of slope $K$ and total gap $b$ (half-gap $c = b/2$). With
/// $w = 2c/A - 1 = \cos\varphi$,
/// $$b_1 = \frac{KA}{\pi}\left[\varphi - \sin\varphi\cos\varphi\right] = \frac{KA}{2\pi}(\psi - \sin\psi),\ \psi = 2\varphi;\qquad a_1 = -\frac{4Kc}{\pi}\left(1 - \frac cA\right),$$
/// $N = (b_1 + j a_1)/A$ for $A > c$, and $0$ otherwise (the output never moves).
pub fn backlash(k: f64, b: f64, a: f64) -> Complex64 {
    let c = b / 2.0;
    if a <= c {
        return Complex64::new(0.0, 0.0);
    }
    if c == 0.0 {
        return Complex64::new(k, 0.0);
    }
    let one_minus_w = 2.0 * (a - c) / a;
    let one_plus_w = 2.0 * c / a;
    let w = 2.0 * c / a - 1.0;
    let sin_phi = (one_minus_w * one_plus_w).sqrt();
    let phi = sin_phi.atan2(w);
    let b1 = k * a / (2.0 * PI) * psi_minus_sin(2.0 * phi);
    let a1 = -4.0 * k * c / PI * ((a - c) / a);
    Complex64::new(b1 / a, a1 / a)
}

/// Coulomb force $F$ plus viscous $c$: $N(A) = \dfrac{4F}{\pi A} + c$.
pub fn coulomb(f: f64, c: f64, a: f64) -> f64 {
    4.0 * f / (PI * a) + c
}

/// Midtread quantiser of step $q$, a sum of relays with dead zones $(k - \tfrac12)q$ and
/// output $q$: $$N(A) = \frac{4q}{\pi A}\sum_{k=1}^{n}\sqrt{1 - \left(\frac{(2k-1)q}{2A}\right)^2},\quad n = \left\lfloor \frac Aq + \frac12\right\rfloor.$$
///
/// Above [`QUANTIZER_DIRECT_LEVELS`] levels the sum, a midpoint rule for
/// $\frac4\pi\int_0^1\sqrt{1-x^2}\\,dx = 1$ with $h = q/A$, is evaluated in constant time: the
/// 1024 terms next to the square-root end are summed and the rest replaced by the integral and
/// the midpoint rule's Euler–Maclaurin corrections $\frac{B_{2k}(1/2)}{(2k)!}h^{2k}f^{(2k-1)}$,
/// $k = 1, 2$ (Abramowitz & Stegun 23.1.32 with the Bernoulli polynomials at $1/2$), so that any
/// number of levels costs the same and every amplitude gets its value.
pub fn quantizer(q: f64, a: f64) -> f64 {
    let levels = (a / q + 0.5).floor();
    if !(levels >= 1.0) {
        return 0.0;
    }
    if levels <= QUANTIZER_DIRECT_LEVELS {
        let mut s = 0.0;
        for k in 1..=levels as u32 {
            let d = (f64::from(k) - 0.5) * q;
            if d <= a {
                s += cos_of_asin(d, a);
            }
        }
        return 4.0 * q / (PI * a) * s;
    }
    // With h = q/A, N = (4/pi) h sum_k f((k - 1/2) h), f(x) = sqrt(1 - x^2): a midpoint sum.
    // The last QUANTIZER_TAIL terms, near the square-root end x = 1, are summed; the rest, where
    // f is smooth, is the integral of f plus the midpoint rule's Euler–Maclaurin corrections
    // -h^2/24 f'(x_e) + 7h^4/5760 f'''(x_e) (f' and f''' vanish at 0); the next term is below
    // h^(1/2) TAIL^(-5.5), far below the rounding error.
    let h = q / a;
    // 1 - x at the last level, (A - (levels - 1/2) q)/A, in [0, h).
    let rem = ((a - (levels - 0.5) * q) / a).max(0.0);
    let mut tail = 0.0;
    for j in 0..QUANTIZER_TAIL {
        let one_minus_x = rem + f64::from(j) * h;
        tail += (one_minus_x * (2.0 - one_minus_x)).max(0.0).sqrt();
    }
    // The smooth part's nodes cover [0, x_e].
    let one_minus_xe = rem + (f64::from(QUANTIZER_TAIL) - 0.5) * h;
    let xe = 1.0 - one_minus_xe;
    let s2 = one_minus_xe * (2.0 - one_minus_xe);
    let r = s2.sqrt();
    let integral = 0.5 * (xe * r + xe.asin());
    // -h^2/24 f'(x_e) with f' = -x/r, and 7h^4/5760 f'''(x_e) with f''' = -3x/(s2^2 r), written
    // in ratios that neither overflow nor make 0 * inf for subnormal h.
    let c1 = h * (h / r) * xe / 24.0;
    let g2 = h * h / s2;
    let c3 = -21.0 / 5760.0 * xe * g2 * g2 / r;
    let smooth = integral + c1 + c3;
    4.0 / PI * (smooth + h * tail)
}

/// Levels up to which [`quantizer`] sums the closed form term by term; above, the sum is
/// evaluated in constant time (its Euler–Maclaurin form).
pub const QUANTIZER_DIRECT_LEVELS: f64 = 4096.0;

/// Terms next to the square-root end that [`quantizer`] sums when it uses the Euler–Maclaurin
/// form for the others.
const QUANTIZER_TAIL: u32 = 1024;

/// Square law $c\\,x|x|$: $N(A) = \dfrac{8cA}{3\pi}$.
pub fn square_law(c: f64, a: f64) -> f64 {
    8.0 * c * a / (3.0 * PI)
}

/// Cubic $c x^3$: $N(A) = \tfrac34 c A^2$.
pub fn cubic(c: f64, a: f64) -> f64 {
    0.75 * c * a * a
}

/// The closed form for `e` at amplitude `a > 0`, or `None` for a custom element.
pub fn eval(e: &Element, a: f64) -> Option<Complex64> {
    let r = |x: f64| Some(Complex64::new(x, 0.0));
    match *e {
        Element::Saturation { slope, breakpoint } => r(saturation(slope, breakpoint, a)),
        Element::DeadZone { slope, half_width } => r(deadzone(slope, half_width, a)),
        Element::Relay { output, deadzone, hysteresis } => Some(relay(output, deadzone, hysteresis, a)),
        Element::Backlash { slope, gap } => Some(backlash(slope, gap, a)),
        Element::Coulomb { force, viscous } => r(coulomb(force, viscous, a)),
        Element::Quantizer { step } => r(quantizer(step, a)),
        Element::SquareLaw { gain } => r(square_law(gain, a)),
        Element::Cubic { gain } => r(cubic(gain, a)),
        Element::Custom(_) => None,
    }
}
