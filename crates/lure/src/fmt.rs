//! Number formats of the text reports.

use lure_lti::Complex64;

/// A complex number with six decimals (negative zeros print as 0).
pub(crate) fn fmt_complex(z: Complex64) -> String {
    // Normalise negative zeros so that they print as 0.
    let z = Complex64::new(z.re + 0.0, z.im + 0.0);
    if z.im == 0.0 {
        format!("{:.6}", z.re)
    } else if z.im > 0.0 {
        format!("{:.6} + {:.6}j", z.re, z.im)
    } else {
        format!("{:.6} - {:.6}j", z.re, -z.im)
    }
}

/// A number as the reports print it: nine decimals for moderate magnitudes (every digit of a
/// double there), ten significant digits in scientific notation for very large or small ones.
pub(crate) fn fmt_num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-3..1e6).contains(&a) {
        format!("{x:.9}")
    } else {
        format!("{x:.9e}")
    }
}

/// A measured value with the digits its error estimate guarantees: rounded at the decimal
/// place of the error, so that the printed value is within one unit of its last digit.
pub(crate) fn fmt_measured(x: f64, err: Option<f64>) -> String {
    let Some(err) = err.filter(|e| e.is_finite() && *e > 0.0) else {
        // No estimate: four significant digits.
        return fmt_sig(x, 4);
    };
    if x == 0.0 {
        return format!("0 (± {err:.0e})");
    }
    let digits = (x.abs().log10().floor() - err.log10().floor()) as i32 + 1;
    fmt_sig(x, digits.clamp(1, 16) as usize)
}

/// `x` to `sig` significant digits (fixed notation for moderate magnitudes).
pub(crate) fn fmt_sig(x: f64, sig: usize) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let mag = x.abs().log10().floor() as i32;
    if (-3..6).contains(&mag) {
        let decimals = (sig as i32 - 1 - mag).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{:.*e}", sig.saturating_sub(1), x)
    }
}

/// A number with 9 decimals, in exponent form outside $[10^{-3}, 10^7)$ so that no scale is
/// printed as 0 or as a run of digits.
pub(crate) fn fmt9(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-3..1e7).contains(&a) {
        format!("{x:.9}")
    } else {
        format!("{x:.9e}")
    }
}

/// `x` with `decimals` decimals when its magnitude is between 1e-3 and 1e9 (or it is 0), else
/// in scientific notation with six significant digits: reports read the same at every scale.
pub(crate) fn sig(x: f64, decimals: usize) -> String {
    let a = x.abs();
    if x == 0.0 || (1e-3..1e9).contains(&a) {
        format!("{x:.decimals$}")
    } else {
        format!("{x:.5e}")
    }
}
