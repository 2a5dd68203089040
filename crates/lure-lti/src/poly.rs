//! Real polynomials $p(s) = \sum_{k=0}^{n} c_k s^k$.
//!
//! Coefficients are stored in ascending powers; the constructors that read user input take the
//! conventional descending order (`[1, 3, 2, 0]` is $s^3 + 3s^2 + 2s$).

use crate::error::LtiError;
use num_complex::Complex64;

/// A real polynomial with coefficients in ascending powers of the variable.
///
/// The zero polynomial is represented by an empty coefficient vector; otherwise the leading
/// (highest-power) coefficient is non-zero.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Poly {
    c: Vec<f64>,
}

impl Poly {
    /// From coefficients in ascending powers (`c[k]` multiplies $s^k$). Trailing zeros are dropped.
    pub fn from_ascending(c: Vec<f64>) -> Self {
        let mut p = Poly { c };
        p.trim();
        p
    }

    /// From coefficients in descending powers, checking that each is finite.
    ///
    /// `field` names the input in the error (`num`, `den`).
    pub fn try_from_descending(field: &'static str, c: &[f64]) -> Result<Self, LtiError> {
        if c.is_empty() {
            return Err(LtiError::Empty { field });
        }
        for (i, v) in c.iter().enumerate() {
            if !v.is_finite() {
                return Err(LtiError::NonFinite { field, index: i, value: *v });
            }
        }
        Ok(Self::from_ascending(c.iter().rev().copied().collect()))
    }

    /// The constant polynomial `a`.
    pub fn constant(a: f64) -> Self {
        Self::from_ascending(vec![a])
    }

    /// The monic polynomial $\prod_k (s - r_k)$ with real coefficients from roots given with
    /// their conjugates (complex roots must come in conjugate pairs; the imaginary parts of the
    /// product's coefficients, zero up to rounding, are dropped).
    pub fn from_roots(roots: &[Complex64]) -> Self {
        let mut c = vec![Complex64::new(1.0, 0.0)];
        for r in roots {
            let mut next = vec![Complex64::new(0.0, 0.0); c.len() + 1];
            for (k, ck) in c.iter().enumerate() {
                next[k + 1] += ck;
                next[k] -= ck * r;
            }
            c = next;
        }
        Self::from_ascending(c.into_iter().map(|z| z.re).collect())
    }

    fn trim(&mut self) {
        while matches!(self.c.last(), Some(v) if *v == 0.0) {
            self.c.pop();
        }
    }

    /// Coefficients in ascending powers.
    pub fn coeffs(&self) -> &[f64] {
        &self.c
    }

    /// Coefficients in descending powers.
    pub fn coeffs_descending(&self) -> Vec<f64> {
        self.c.iter().rev().copied().collect()
    }

    /// Whether this is the zero polynomial.
    pub fn is_zero(&self) -> bool {
        self.c.is_empty()
    }

    /// The degree; `None` for the zero polynomial.
    pub fn degree(&self) -> Option<usize> {
        self.c.len().checked_sub(1)
    }

    /// The leading coefficient (0 for the zero polynomial).
    pub fn leading(&self) -> f64 {
        self.c.last().copied().unwrap_or(0.0)
    }

    /// Evaluates at a real point (Horner).
    pub fn eval(&self, x: f64) -> f64 {
        self.c.iter().rev().fold(0.0, |acc, &ck| acc * x + ck)
    }

    /// Evaluates at a complex point (Horner).
    pub fn eval_complex(&self, z: Complex64) -> Complex64 {
        self.c.iter().rev().fold(Complex64::new(0.0, 0.0), |acc, &ck| acc * z + ck)
    }

    /// $\sum_k |c_k| |z|^k$: the scale against which a computed value $p(z)$ is judged
    /// (rounding error of Horner's rule is a small multiple of $\varepsilon$ times this).
    pub fn abs_scale(&self, r: f64) -> f64 {
        self.c.iter().rev().fold(0.0, |acc, &ck| acc * r + ck.abs())
    }

    /// The derivative $p'(s)$.
    pub fn derivative(&self) -> Poly {
        Poly::from_ascending(self.c.iter().enumerate().skip(1).map(|(k, ck)| k as f64 * ck).collect())
    }

    /// $p(s)\\,q(s)$.
    pub fn mul(&self, q: &Poly) -> Poly {
        if self.is_zero() || q.is_zero() {
            return Poly::default();
        }
        let mut c = vec![0.0; self.c.len() + q.c.len() - 1];
        for (i, a) in self.c.iter().enumerate() {
            for (j, b) in q.c.iter().enumerate() {
                c[i + j] += a * b;
            }
        }
        Poly::from_ascending(c)
    }

    /// $p(s) + q(s)$.
    pub fn add(&self, q: &Poly) -> Poly {
        let n = self.c.len().max(q.c.len());
        Poly::from_ascending(
            (0..n).map(|k| self.c.get(k).copied().unwrap_or(0.0) + q.c.get(k).copied().unwrap_or(0.0)).collect(),
        )
    }

    /// $a\\,p(s)$.
    pub fn scale(&self, a: f64) -> Poly {
        Poly::from_ascending(self.c.iter().map(|ck| a * ck).collect())
    }

    /// $p(s) - q(s)$.
    pub fn sub(&self, q: &Poly) -> Poly {
        self.add(&q.scale(-1.0))
    }

    /// Splits $p(j\omega) = R(\omega) + j\\,I(\omega)$ into two real polynomials in $\omega$.
    ///
    /// With $j^k$ cycling through $1, j, -1, -j$: $R$ takes the even powers with alternating
    /// signs and $I$ the odd ones.
    pub fn split_imaginary_axis(&self) -> (Poly, Poly) {
        let mut re = vec![0.0; self.c.len()];
        let mut im = vec![0.0; self.c.len()];
        for (k, &ck) in self.c.iter().enumerate() {
            match k % 4 {
                0 => re[k] = ck,
                1 => im[k] = ck,
                2 => re[k] = -ck,
                _ => im[k] = -ck,
            }
        }
        (Poly::from_ascending(re), Poly::from_ascending(im))
    }

    /// All complex roots (with multiplicity), see [`crate::roots::roots`].
    pub fn roots(&self) -> Result<Vec<Complex64>, LtiError> {
        crate::roots::roots(self)
    }

    /// The polynomial $|p|(x) = \sum_k |c_k|\\,x^k$ of the coefficients' magnitudes: the
    /// coefficient-wise scale of the terms that make up $p$ (rounding errors of sums and
    /// products are small multiples of $\varepsilon$ times it).
    pub fn abs(&self) -> Poly {
        Poly::from_ascending(self.c.iter().map(|v| v.abs()).collect())
    }

    /// The polynomial in the non-dimensional variable $\sigma = s/2^e$:
    /// returns $(\hat p, E)$ with $p(2^e\sigma) = 2^E\\,\hat p(\sigma)$ and the largest
    /// coefficient of $\hat p$ in $[1, 2)$.
    ///
    /// Scaling by a power of two is exact (no rounding) unless a coefficient of $\hat p$ falls
    /// below the smallest normal double, where it is as close as the format allows; the
    /// intermediate $c_k 2^{ek}$, which may lie outside the floating-point range, is never formed.
    pub fn rescaled(&self, e: i32) -> (Poly, i32) {
        if self.is_zero() {
            return (Poly::default(), 0);
        }
        // Exponent of each term: exponent(c_k) + e k.
        let exps: Vec<Option<i64>> = self
            .c
            .iter()
            .enumerate()
            .map(|(k, &ck)| (ck != 0.0).then(|| i64::from(exponent(ck)) + i64::from(e) * k as i64))
            .collect();
        let big = exps.iter().flatten().copied().max().unwrap_or(0);
        let big = big.clamp(i64::from(i32::MIN / 2), i64::from(i32::MAX / 2));
        let c = self
            .c
            .iter()
            .zip(&exps)
            .map(|(&ck, ex)| match ex {
                // c_k 2^(e k - big) = m_k 2^(exp_k - big) with m_k = c_k 2^-exponent(c_k) in [1, 2).
                Some(x) => ldexp(ldexp(ck, -exponent(ck)), (x - big).clamp(-2200, 0) as i32),
                None => 0.0,
            })
            .collect();
        (Poly::from_ascending(c), big as i32)
    }
}

/// The binary exponent $\lfloor\log_2|x|\rfloor$ of a finite non-zero `x` (0 for 0 and
/// non-finite values).
pub(crate) fn exponent(x: f64) -> i32 {
    if x == 0.0 || !x.is_finite() {
        return 0;
    }
    let bits = x.abs().to_bits();
    let raw = ((bits >> 52) & 0x7ff) as i32;
    if raw == 0 {
        // Subnormal: normalise first.
        exponent(x * 2f64.powi(64)) - 64
    } else {
        raw - 1023
    }
}

/// $x\\,2^k$, exact whenever the result is a normal double, in steps that never overflow an
/// intermediate.
pub(crate) fn ldexp(x: f64, k: i32) -> f64 {
    let mut x = x;
    let mut k = k;
    // Each step multiplies by at most 2^1000 (a normal double); at most four steps for any i32
    // that matters (beyond +-2200 the result is 0 or infinite anyway).
    let k_clamped = k.clamp(-2200, 2200);
    k = k_clamped;
    while k > 1000 {
        x *= f64::from_bits(((1000 + 1023) as u64) << 52);
        k -= 1000;
    }
    while k < -1000 {
        x *= f64::from_bits(((-1000i32 + 1023) as u64) << 52);
        k += 1000;
    }
    x * f64::from_bits(((k + 1023) as u64) << 52)
}
