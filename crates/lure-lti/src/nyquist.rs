//! Sampling of the Nyquist plot $G(j\omega)$, $\omega > 0$, fine where the curve bends.
//!
//! Poles on the imaginary axis are approached geometrically ($\omega_0(1 \pm 10^{-k})$) and never
//! sampled (the indentation of the Nyquist contour); every segment whose turning angle exceeds
//! the requested resolution, or whose chord is long compared with the curve's size there, is
//! bisected in $\log\omega$, up to a point budget. A sharp resonance therefore gets as many
//! points as it needs.

use crate::error::LtiError;
use crate::tf::Tf;
use num_complex::Complex64;

/// One sample of the frequency response.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NyquistPoint {
    /// Frequency in rad/s.
    pub frequency: f64,
    /// $G(j\omega)$.
    pub g: Complex64,
}

/// Options of [`Tf::nyquist`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NyquistOptions {
    /// Lowest frequency, rad/s.
    pub min_frequency: f64,
    /// Highest frequency, rad/s.
    pub max_frequency: f64,
    /// Largest turning angle between consecutive chords, radians.
    pub max_turn: f64,
    /// Point budget (the refinement stops there).
    pub max_points: usize,
}

impl NyquistOptions {
    /// From $10^{-3}$ to $10^2$ times the plant's largest frequency scale (the magnitudes of its
    /// poles, zeros and $1/T$; 1 rad/s when all are zero), 5° resolution, 4000 points. The range
    /// scales with the plant: rescaling time by $a$ rescales it by $a$.
    ///
    /// # Errors
    /// As [`Tf::poles`].
    pub fn for_plant(g: &Tf) -> Result<Self, LtiError> {
        let scale = g.frequency_scale()?;
        let scale = if scale > 0.0 && scale.is_finite() { scale } else { 1.0 };
        Ok(NyquistOptions {
            min_frequency: scale * 1e-3,
            max_frequency: scale * 1e2,
            max_turn: 5f64.to_radians(),
            max_points: 4000,
        })
    }
}

impl Tf {
    /// Samples $G(j\omega)$ on $[\omega_{\min}, \omega_{\max}]$, ascending in frequency.
    ///
    /// # Errors
    /// An invalid frequency range or point budget.
    pub fn nyquist(&self, opts: &NyquistOptions) -> Result<Vec<NyquistPoint>, LtiError> {
        let (lo, hi) = (opts.min_frequency, opts.max_frequency);
        if !(lo.is_finite() && lo > 0.0) {
            return Err(LtiError::InvalidFrequency { field: "min_frequency", value: lo });
        }
        if !(hi.is_finite() && hi > lo) {
            return Err(LtiError::InvalidFrequency { field: "max_frequency", value: hi });
        }
        let axis: Vec<f64> = self.imaginary_axis_poles()?.iter().map(|p| p.im).filter(|w| *w > 0.0).collect();
        let n0 = 200usize;
        let mut w: Vec<f64> = (0..n0).map(|k| lo * (hi / lo).powf(k as f64 / (n0 - 1) as f64)).collect();
        for &w0 in &axis {
            for k in 1..=6 {
                let e = 10f64.powi(-k);
                w.push(w0 * (1.0 - e));
                w.push(w0 * (1.0 + e));
            }
        }
        let near_pole = |x: f64| axis.iter().any(|&w0| (x - w0).abs() < w0 * 1e-7);
        w.retain(|x| *x >= lo && *x <= hi && !near_pole(*x));
        w.sort_by(f64::total_cmp);
        w.dedup();
        let mut pts: Vec<NyquistPoint> = w.iter().map(|&f| NyquistPoint { frequency: f, g: self.freq(f) }).collect();
        // Refinement passes: bisect segments that turn too sharply or are too long.
        for _ in 0..12 {
            if pts.len() >= opts.max_points {
                break;
            }
            let mut next = Vec::with_capacity(pts.len() * 2);
            let mut changed = false;
            for i in 0..pts.len() {
                next.push(pts[i]);
                if i + 1 == pts.len() || next.len() + (pts.len() - i) >= opts.max_points {
                    continue;
                }
                let (a, b) = (pts[i], pts[i + 1]);
                let spans_pole = axis.iter().any(|&w0| a.frequency < w0 && w0 < b.frequency);
                if spans_pole {
                    continue;
                }
                let chord = (b.g - a.g).norm();
                let size = a.g.norm().min(b.g.norm()).max(1e-300);
                let turn = if i > 0 {
                    let prev = a.g - pts[i - 1].g;
                    let cur = b.g - a.g;
                    if prev.norm() > 0.0 && cur.norm() > 0.0 {
                        (cur / prev).arg().abs()
                    } else {
                        0.0
                    }
                } else {
                    0.0
                };
                if turn > opts.max_turn || chord > 0.1 * size {
                    let m = (a.frequency * b.frequency).sqrt();
                    if m > a.frequency && m < b.frequency && !near_pole(m) {
                        next.push(NyquistPoint { frequency: m, g: self.freq(m) });
                        changed = true;
                    }
                }
            }
            pts = next;
            if !changed {
                break;
            }
        }
        Ok(pts)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resonance_is_resolved() {
        // Lightly damped: 1/(s^2 + 0.002 s + 1), peak |G| = 500 at w = 1.
        let g = Tf::new(&[1.0], &[1.0, 0.002, 1.0]).unwrap();
        let pts = g.nyquist(&NyquistOptions::for_plant(&g).unwrap()).unwrap();
        let peak = pts.iter().map(|p| p.g.norm()).fold(0.0, f64::max);
        assert!(peak > 0.99 * 500.0, "peak {peak}");
        assert!(pts.windows(2).all(|w| w[0].frequency < w[1].frequency));
    }

    #[test]
    fn integrator_poles_are_indented() {
        let g = Tf::new(&[1.0], &[1.0, 0.0, 1.0, 0.0]).unwrap();
        let pts = g.nyquist(&NyquistOptions::for_plant(&g).unwrap()).unwrap();
        assert!(pts.iter().all(|p| p.g.re.is_finite() && p.g.im.is_finite()));
        assert!(pts.iter().all(|p| (p.frequency - 1.0).abs() > 1e-8));
    }
}
