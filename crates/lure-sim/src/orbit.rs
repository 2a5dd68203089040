//! Exact periodic orbits of the Lur'e loop by shooting on a Poincaré section.
//!
//! The section is $\Sigma = \{x : e(x) = \bar e\}$ crossed upwards, parametrised by an
//! orthonormal basis $N$ of the hyperplane $Cx = r - \bar e$: $x = x_p + Nz$. The return map
//! $\Phi(z) = N^T(\Pi(x_p + Nz) - x_p)$, with $\Pi$ the hybrid flow (switches located as events)
//! to the next upward crossing, is solved for $\Phi(z) = z$ by Newton's method with a
//! finite-difference Jacobian. The Jacobian of $\Phi$ at the fixed point is the Poincaré map's
//! linearisation: its eigenvalues are the orbit's nontrivial Floquet multipliers (the
//! saltation matrices of the switches are included implicitly, because each perturbed return
//! is computed with its own switching instants; Parker & Chua, *Practical Numerical Algorithms
//! for Chaotic Systems*, 1989, §3). The orbit is stable when all have modulus < 1.

use crate::dopri::{integrate, Crossing, Options, Stop};
use crate::error::SimError;
use crate::lure_loop::{maybe_slide, switch, GuardKind, Loop, Mode};
use lure_lti::Tf;
use lure_nonlinearities::Element;
use nalgebra::{DMatrix, DVector};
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
    /// The plant state where the orbit crosses the section upwards.
    pub state: Vec<f64>,
    /// Newton's final residual $\|\Phi(z) - z\|$.
    pub residual: f64,
}

struct Flow<'a> {
    lp: Loop<'a>,
    ode: Options,
    level: f64,
    /// For backlash $(K, c)$: the section is the input's reversal at its minimum (contact-down
    /// to hold), where the held output $K(e + c)$ is a function of the plant state.
    backlash: Option<(f64, f64)>,
}

/// One return: state, element mode and time at the next upward crossing of $e = \bar e$.
struct Return {
    x: Vec<f64>,
    t: f64,
}

impl Flow<'_> {
    /// Section mode: the element state just below the section, approached from below.
    fn section_mode(&self, x: &[f64]) -> Mode {
        let e = self.lp.err(x);
        if let Some((k, c)) = self.backlash {
            return Mode::Memory(lure_nonlinearities::State::Backlash { y: k * (e + c), mode: 0 });
        }
        if self.lp.e.has_memory() {
            // Coming up from the negative half-wave: the state just below the section (a
            // two-level relay is still at -M there).
            Mode::Memory(self.lp.e.initial_state(-(e.abs() + 1.0) * 1e-12 - 1e-300))
        } else {
            Mode::Region(self.lp.region_of(e, true))
        }
    }

    /// Integrates the hybrid flow from `x` for at least `t_min`, then to the next upward
    /// crossing of the section, within `t_max`; records (t, e) when `rec` is given.
    fn run(
        &self,
        x0: &[f64],
        t_min: f64,
        t_max: f64,
        mut rec: Option<&mut Vec<(f64, f64)>>,
    ) -> Result<Option<Return>, SimError> {
        let mut mode = maybe_slide(&self.lp, self.section_mode(x0), x0);
        let mut x = x0.to_vec();
        let mut t = 0.0;
        let mut switches = 0usize;
        let mut armed = false;
        loop {
            if switches > 10_000 {
                return Err(SimError::Zeno { time: t, count: switches, window: t });
            }
            let (t_stop, with_section) = if armed { (t_max, self.backlash.is_none()) } else { (t_min, false) };
            // The section guard comes first, so that it wins a tie with a switching guard on the
            // same surface (an ideal relay switches exactly on the section).
            let mut spec = Vec::new();
            if with_section {
                spec.push((GuardKind::Level(self.level), Crossing::Rising));
            }
            spec.extend(self.lp.guard_spec(&mode));
            let offset = usize::from(with_section);
            let dirs: Vec<Crossing> = spec.iter().map(|s| s.1).collect();
            let m = mode;
            let lp = &self.lp;
            let level = self.level;
            let mut local: Vec<(f64, f64)> = Vec::new();
            let want = rec.is_some();
            let out = integrate(
                &mut |_, xx, dx| lp.rhs(&m, xx, dx),
                t,
                &x,
                t_stop,
                &self.ode,
                &dirs,
                &mut |_, xx, gv| {
                    for (k, s) in spec.iter().enumerate() {
                        gv[k] = if k >= offset { lp.guard_value(&s.0, &m, xx) } else { lp.err(xx) - level };
                    }
                },
                &mut |step| {
                    if want {
                        let mut xs = vec![0.0; step.r_len()];
                        for k in 0..8 {
                            let tt = step.t0 + (step.t1 - step.t0) * k as f64 / 8.0;
                            step.eval(tt, &mut xs);
                            local.push((tt, lp.err(&xs)));
                        }
                    }
                },
            )?;
            if let Some(r) = rec.as_deref_mut() {
                r.extend(local);
            }
            t = out.t;
            x = out.x;
            match out.stop {
                Stop::End => {
                    if armed {
                        return Ok(None);
                    }
                    armed = true;
                }
                Stop::Event { index, .. } => {
                    let backlash_return = armed
                        && self.backlash.is_some()
                        && spec[index].0 == GuardKind::Reversal
                        && matches!(mode, Mode::Memory(lure_nonlinearities::State::Backlash { mode: -1, .. }));
                    if (with_section && index == 0) || backlash_return {
                        if let Some(r) = rec.as_deref_mut() {
                            r.push((t, self.lp.err(&x)));
                        }
                        return Ok(Some(Return { x, t }));
                    }
                    mode = maybe_slide(&self.lp, switch(&self.lp, mode, spec[index].0, &x), &x);
                    switches += 1;
                }
            }
        }
    }
}

/// Orthonormal basis of the hyperplane $\{x : c^Tx = 0\}$ and the particular point $x_p$ with
/// $c^Tx_p = $ `rhs`.
fn section_basis(c: &[f64], rhs: f64) -> (DVector<f64>, DMatrix<f64>) {
    let n = c.len();
    let cv = DVector::from_column_slice(c);
    let c2 = cv.norm_squared();
    let xp = &cv * (rhs / c2);
    // Householder-free: QR of [c, I] gives an orthonormal basis whose last n-1 columns span c-perp.
    let mut m = DMatrix::<f64>::identity(n, n);
    m.set_column(0, &cv);
    let q = m.qr().q();
    let basis = q.columns(1, n - 1).into_owned();
    (xp, basis)
}

/// Finds the periodic orbit near a describing-function prediction $(A, \omega)$ with
/// $N = N(A)$: the quasi-linear state $x_0 = \operatorname{Im}\left[(j\omega I - A_p)^{-1}B\,N A\right]$
/// starts Newton's iteration on the return map.
///
/// Returns `Ok(None)` when no periodic orbit is found near the prediction (Newton does not
/// converge, or the flow does not return to the section).
///
/// # Errors
/// A plant that cannot be simulated; Zeno behaviour.
pub fn find_orbit(
    g: &Tf,
    e: &Element,
    amplitude: f64,
    frequency: f64,
    n: Complex64,
) -> Result<Option<PeriodicOrbit>, SimError> {
    let lp = Loop::new(g, e, 0.0)?;
    let nx = lp.ss.order();
    if nx == 0 || !(amplitude > 0.0 && frequency > 0.0) {
        return Ok(None);
    }
    let ode = Options { rtol: 1e-12, atol: 1e-13, ..Default::default() };
    let backlash = match *e {
        Element::Backlash { slope, gap } if gap > 0.0 => Some((slope, gap / 2.0)),
        _ => None,
    };
    let flow = Flow { lp, ode, level: 0.0, backlash };
    let period0 = 2.0 * std::f64::consts::PI / frequency;
    // Quasi-linear starting state.
    let s = Complex64::new(0.0, frequency);
    let m = DMatrix::<Complex64>::from_fn(
        nx,
        nx,
        |i, j| if i == j { s } else { Complex64::new(0.0, 0.0) } - Complex64::new(flow.lp.ss.a[(i, j)], 0.0),
    );
    let b =
        DVector::<Complex64>::from_iterator(nx, flow.lp.ss.b.iter().map(|v| Complex64::new(*v, 0.0) * n * amplitude));
    let Some(xc) = m.lu().solve(&b) else { return Ok(None) };
    let c: Vec<f64> = flow.lp.ss.c.iter().copied().collect();
    let (x0, (xp, basis)): (Vec<f64>, _) = match backlash {
        None => {
            // e = A sin(wt) at wt = 0; e = -C x = level  <=>  C x = -level.
            (xc.iter().map(|z| z.im).collect(), section_basis(&c, -flow.level))
        }
        Some((k, half)) => {
            // e at its minimum (wt = -pi/2). With the contact-down output u = K(e + c),
            // de/dt = -C(Ax + Bu) = 0 is the hyperplane (-CA + K CB C) x = K CB c.
            let ss = &flow.lp.ss;
            let cb: f64 = (0..nx).map(|i| ss.c[i] * ss.b[i]).sum();
            let ca = &ss.c * &ss.a;
            let normal: Vec<f64> = (0..nx).map(|j| -ca[j] + k * cb * ss.c[j]).collect();
            (xc.iter().map(|z| -z.re).collect(), section_basis(&normal, k * cb * half))
        }
    };
    let to_x = |z: &DVector<f64>| -> Vec<f64> { (&xp + &basis * z).iter().copied().collect() };
    let dim = nx - 1;
    let mut z = basis.transpose() * (DVector::from_column_slice(&x0) - &xp);
    let phi = |z: &DVector<f64>| -> Result<Option<(DVector<f64>, f64)>, SimError> {
        let x = to_x(z);
        match flow.run(&x, 0.5 * period0, 10.0 * period0, None)? {
            None => Ok(None),
            Some(r) => Ok(Some((basis.transpose() * (DVector::from_column_slice(&r.x) - &xp), r.t))),
        }
    };
    let mut converged = false;
    let mut jac = DMatrix::<f64>::identity(dim, dim);
    let mut period = period0;
    let mut residual = f64::INFINITY;
    for _ in 0..40 {
        let Some((pz, t)) = phi(&z)? else { return Ok(None) };
        period = t;
        let f = &pz - &z;
        residual = f.norm();
        let scale = 1.0 + z.norm();
        // Jacobian of Phi by central differences.
        for k in 0..dim {
            let h = 1e-6 * (1.0 + z[k].abs());
            let mut zp = z.clone();
            let mut zm = z.clone();
            zp[k] += h;
            zm[k] -= h;
            let (Some((fp, _)), Some((fm, _))) = (phi(&zp)?, phi(&zm)?) else { return Ok(None) };
            jac.set_column(k, &((fp - fm) / (2.0 * h)));
        }
        if residual <= 1e-10 * scale {
            converged = true;
            break;
        }
        let Some(step) = (&jac - DMatrix::identity(dim, dim)).lu().solve(&(-&f)) else { return Ok(None) };
        // Damped update.
        let mut lam = 1.0;
        let mut accepted = false;
        for _ in 0..12 {
            let zn = &z + &step * lam;
            if let Some((pzn, _)) = phi(&zn)? {
                if (&pzn - &zn).norm() < residual {
                    z = zn;
                    accepted = true;
                    break;
                }
            }
            lam *= 0.5;
        }
        if !accepted {
            break;
        }
    }
    if !converged {
        return Ok(None);
    }
    let x = to_x(&z);
    let mut rec = Vec::new();
    let Some(ret) = flow.run(&x, 0.5 * period, 10.0 * period, Some(&mut rec))? else { return Ok(None) };
    period = ret.t;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (_, ev) in &rec {
        lo = lo.min(*ev);
        hi = hi.max(*ev);
    }
    // Fundamental by the trapezoidal rule on the recorded (non-uniform) samples.
    let w = 2.0 * std::f64::consts::PI / period;
    let (mut a1, mut b1) = (0.0, 0.0);
    for p in rec.windows(2) {
        let ((t0, e0), (t1, e1)) = (p[0], p[1]);
        let dt = t1 - t0;
        a1 += 0.5 * dt * (e0 * (w * t0).cos() + e1 * (w * t1).cos());
        b1 += 0.5 * dt * (e0 * (w * t0).sin() + e1 * (w * t1).sin());
    }
    let fundamental_amplitude = 2.0 / period * (a1 * a1 + b1 * b1).sqrt();
    let floquet: Vec<Complex64> = if dim == 0 {
        Vec::new()
    } else {
        lure_lti::schur::eigenvalues_of(&jac)
            .map_err(|_| SimError::Orbit("eigenvalues of the monodromy did not converge".into()))?
    };
    let stable = floquet.iter().all(|m| m.norm() < 1.0);
    Ok(Some(PeriodicOrbit {
        period,
        frequency: w,
        amplitude: 0.5 * (hi - lo),
        fundamental_amplitude,
        floquet,
        stable,
        state: x,
        residual,
    }))
}
