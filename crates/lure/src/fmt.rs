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

/// Writes `x` as `format!("{x:>width$.decimals$}")` does, byte for byte, for
/// $10^{-3} \le |x| < 10^{7}$ and at most 9 decimals (and for 0), without the formatting
/// machinery: $x = m\,2^{e}$ exactly, so $x\,10^{d} = m\,10^{d}/2^{-e}$ is an integer quotient
/// and remainder in 128 bits, rounded to nearest with ties to even as the standard library's
/// exact mode does. Any other value goes to the standard formatter.
pub(crate) fn write_fixed(out: &mut dyn std::fmt::Write, x: f64, decimals: usize, width: usize) -> std::fmt::Result {
    let a = x.abs();
    if !(decimals <= 9 && (x == 0.0 || (1e-3..1e7).contains(&a))) {
        return write!(out, "{x:>width$.decimals$}");
    }
    let bits = a.to_bits();
    let (exp, frac) = ((bits >> 52) as i32, bits & ((1u64 << 52) - 1));
    let mut digits = [0u8; 24];
    let mut len = 0;
    // The rounded value of |x| 10^d as an integer (below 10^16: it fits 64 bits).
    let n: u128 = if a == 0.0 {
        0
    } else {
        // Normal numbers only in this range: m has its hidden bit, e = exp - 1075 < 0.
        let m = (frac | (1u64 << 52)) as u128;
        let shift = (1075 - exp) as u32;
        let scaled = m * 10u128.pow(decimals as u32);
        let (q, r) = (scaled >> shift, scaled & ((1u128 << shift) - 1));
        let half = 1u128 << (shift - 1);
        if r > half || (r == half && q & 1 == 1) {
            q + 1
        } else {
            q
        }
    };
    // Digits of n, least significant first, with at least decimals + 1 of them.
    let mut v = n as u64;
    while v > 0 || len <= decimals {
        digits[len] = b'0' + (v % 10) as u8;
        v /= 10;
        len += 1;
    }
    // The padding, the sign, the digits and the point, written at once.
    let body = len + usize::from(decimals > 0) + usize::from(x.is_sign_negative());
    let mut text = [b' '; 64];
    let pad = width.saturating_sub(body);
    // Padding beyond the buffer (a width above 40) goes first, one space at a time.
    let inline = pad.min(text.len() - body);
    for _ in inline..pad {
        out.write_char(' ')?;
    }
    let mut t = inline;
    if x.is_sign_negative() {
        text[t] = b'-';
        t += 1;
    }
    for i in (0..len).rev() {
        text[t] = digits[i];
        t += 1;
        if i == decimals && decimals > 0 {
            text[t] = b'.';
            t += 1;
        }
    }
    // Only ASCII spaces, digits, sign and point were written.
    out.write_str(std::str::from_utf8(&text[..t]).map_err(|_| std::fmt::Error)?)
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

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::write_fixed;

    fn fixed(x: f64, d: usize, w: usize) -> String {
        let mut s = String::new();
        write_fixed(&mut s, x, d, w).unwrap();
        s
    }

    /// `write_fixed` against the standard library's `{:>w$.d$}` (the reference: exact decimal
    /// expansion, ties to even): 400 000 log-uniform values of both signs over
    /// [1e-4, 1e8] (inside and outside the fast range), every dyadic tie j/2^k (j odd, k ≤ 40)
    /// in a sample, the ends of the range, zeros and non-finite values.
    #[test]
    fn fixed_notation_is_the_standard_librarys_byte_for_byte() {
        let mut s = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut xs: Vec<f64> = Vec::new();
        for _ in 0..200_000 {
            let x = 10f64.powf(-4.0 + 12.0 * next());
            xs.push(x);
            xs.push(-x);
        }
        for k in 1..=40 {
            for _ in 0..200 {
                let j = (2.0 * (next() * 1e6).floor() + 1.0) * 2f64.powi(-k);
                xs.push(j);
                xs.push(-j);
            }
        }
        let below = f64::from_bits(1e7f64.to_bits() - 1);
        xs.extend([1e-3, -1e-3, f64::from_bits(1e-3f64.to_bits() - 1), below, -below, 1e7, 0.0, -0.0]);
        xs.extend([0.5, 1.5, 2.5, 0.0078125, 0.0009765625, 9_999_999.5, f64::NAN, f64::INFINITY, -f64::INFINITY]);
        for &x in &xs {
            for (d, w) in [(6, 22), (9, 14), (9, 0), (0, 3), (1, 0), (3, 12), (9, 70)] {
                assert_eq!(fixed(x, d, w), format!("{x:>w$.d$}"), "{x:e} with {d} decimals, width {w}");
            }
        }
    }
}
