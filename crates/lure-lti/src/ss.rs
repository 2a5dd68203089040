//! State-space realisation $\dot x = Ax + Bu$, $y = Cx + Du$.

use crate::error::LtiError;
use crate::tf::Tf;
use nalgebra::{DMatrix, DVector, RowDVector};

/// A single-input single-output state-space model.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// State matrix $A$ ($n \times n$).
    pub a: DMatrix<f64>,
    /// Input vector $B$ ($n \times 1$).
    pub b: DVector<f64>,
    /// Output row $C$ ($1 \times n$).
    pub c: RowDVector<f64>,
    /// Direct feed-through $D$ (non-zero only for a biproper plant).
    pub d: f64,
}

impl StateSpace {
    /// Controllable canonical form of a rational $G = N/D$ with monic
    /// $D = s^n + a_{n-1}s^{n-1} + \dots + a_0$ and $N = b_n s^n + \dots + b_0$:
    ///
    /// $$A = \begin{bmatrix} 0 & 1 & & \\\\ & \ddots & \ddots & \\\\ & & 0 & 1 \\\\ -a_0 & -a_1 & \cdots & -a_{n-1}\end{bmatrix},\quad
    /// B = e_n,\quad C_k = b_k - b_n a_k,\quad D = b_n .$$
    ///
    /// # Errors
    /// [`LtiError::DelayNotSupported`] for a plant with dead time.
    pub fn from_tf(g: &Tf) -> Result<Self, LtiError> {
        if !g.is_rational() {
            return Err(LtiError::DelayNotSupported { operation: "a state-space realisation" });
        }
        let n = g.order();
        let den = g.den().coeffs();
        let num = g.num().coeffs();
        let bn = num.get(n).copied().unwrap_or(0.0);
        let mut a = DMatrix::zeros(n, n);
        for i in 0..n.saturating_sub(1) {
            a[(i, i + 1)] = 1.0;
        }
        for j in 0..n {
            if n > 0 {
                a[(n - 1, j)] = -den[j];
            }
        }
        let mut b = DVector::zeros(n);
        if n > 0 {
            b[n - 1] = 1.0;
        }
        let c = RowDVector::from_iterator(n, (0..n).map(|k| num.get(k).copied().unwrap_or(0.0) - bn * den[k]));
        Ok(StateSpace { a, b, c, d: bn })
    }

    /// Number of states.
    pub fn order(&self) -> usize {
        self.a.nrows()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_complex::Complex64;

    #[test]
    fn realisation_reproduces_the_frequency_response() {
        let g = Tf::new(&[2.0, 1.0, 12.0], &[1.0, 3.0, 2.0, 0.5]).unwrap();
        let ss = g.to_state_space().unwrap();
        for w in [0.1, 1.0, 3.7, 20.0] {
            let s = Complex64::new(0.0, w);
            let n = ss.order();
            let m = DMatrix::<Complex64>::from_fn(n, n, |i, j| {
                let id = if i == j { s } else { Complex64::new(0.0, 0.0) };
                id - Complex64::new(ss.a[(i, j)], 0.0)
            });
            let bc = DVector::<Complex64>::from_iterator(n, ss.b.iter().map(|v| Complex64::new(*v, 0.0)));
            let x = m.lu().solve(&bc).unwrap();
            let y: Complex64 = (0..n).map(|k| x[k] * ss.c[k]).sum::<Complex64>() + ss.d;
            assert!((y - g.freq(w)).norm() < 1e-12 * (1.0 + y.norm()));
        }
    }

    #[test]
    fn biproper_plant_has_feedthrough() {
        let g = Tf::new(&[2.0, 3.0], &[1.0, 1.0]).unwrap();
        let ss = g.to_state_space().unwrap();
        assert_eq!(ss.d, 2.0);
        assert_eq!(ss.c[0], 1.0);
    }
}
