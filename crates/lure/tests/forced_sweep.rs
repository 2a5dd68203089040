//! The simulated frequency sweeps of `lure forced --sweep` against the folds of the exact branch
//! bracketed independently: natural-parameter continuation written here (Newton on the
//! one-period map of a fixed-step classical RK4 of the loop, its Jacobian by central
//! differences), stepping the frequency towards each fold from its own side and halving the
//! step where Newton loses the branch, until the bracket is $10^{-6}$ wide.
//! Loop: a unit saturation before $4/(s^2 + 0.2s + 1)$ driven by $r = \sin\omega t$.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

const LOOP: &str = r#"
[plant]
num = [4.0]
den = [1.0, 0.2, 1.0]
[nonlinearity]
kind = "saturation"
slope = 1.0
breakpoint = 1.0
"#;

/// $x_1' = x_2$, $x_2' = -x_1 - 0.2x_2 + \mathrm{sat}(e)$, $y = 4x_1$, $e = \sin\omega t - y$.
fn rhs(t: f64, x: [f64; 2], w: f64) -> [f64; 2] {
    let e = (w * t).sin() - 4.0 * x[0];
    [x[1], -x[0] - 0.2 * x[1] + e.clamp(-1.0, 1.0)]
}

/// One forcing period by RK4 with `steps` fixed steps; also half the peak-to-peak of y.
fn period(x0: [f64; 2], w: f64, steps: usize) -> ([f64; 2], f64) {
    let h = std::f64::consts::TAU / w / steps as f64;
    let add = |a: [f64; 2], b: [f64; 2], s: f64| [a[0] + s * b[0], a[1] + s * b[1]];
    let mut x = x0;
    let (mut hi, mut lo) = (f64::NEG_INFINITY, f64::INFINITY);
    for k in 0..steps {
        let t = k as f64 * h;
        hi = hi.max(4.0 * x[0]);
        lo = lo.min(4.0 * x[0]);
        let k1 = rhs(t, x, w);
        let k2 = rhs(t + h / 2.0, add(x, k1, h / 2.0), w);
        let k3 = rhs(t + h / 2.0, add(x, k2, h / 2.0), w);
        let k4 = rhs(t + h, add(x, k3, h), w);
        x = [
            x[0] + h / 6.0 * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
            x[1] + h / 6.0 * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]),
        ];
    }
    (x, 0.5 * (hi - lo))
}

const STEPS: usize = 8000;

/// Newton on $P(x) - x = 0$ at `w` from `x`: the orbit and the largest modulus of the
/// eigenvalues of $P'$ (the Floquet multipliers), or `None` when it does not converge in 12
/// iterations (to $10^{-11}$).
fn newton_mu(mut x: [f64; 2], w: f64) -> Option<([f64; 2], f64)> {
    for _ in 0..12 {
        let (p, _) = period(x, w, STEPS);
        let f = [p[0] - x[0], p[1] - x[1]];
        let d = 1e-7;
        let col = |k: usize| {
            let (mut a, mut b) = (x, x);
            a[k] += d;
            b[k] -= d;
            let (pa, pb) = (period(a, w, STEPS).0, period(b, w, STEPS).0);
            [(pa[0] - pb[0]) / (2.0 * d), (pa[1] - pb[1]) / (2.0 * d)]
        };
        let (c0, c1) = (col(0), col(1));
        let j = [[c0[0] - 1.0, c1[0]], [c0[1], c1[1] - 1.0]];
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        if det == 0.0 || !det.is_finite() {
            return None;
        }
        let dx = [(j[1][1] * f[0] - j[0][1] * f[1]) / det, (-j[1][0] * f[0] + j[0][0] * f[1]) / det];
        x = [x[0] - dx[0], x[1] - dx[1]];
        if !(x[0].is_finite() && x[1].is_finite()) || x[0].abs() > 100.0 {
            return None;
        }
        if dx[0].abs().max(dx[1].abs()) < 1e-11 {
            // Eigenvalues of the 2x2 monodromy [[c0[0], c1[0]], [c0[1], c1[1]]].
            let (tr, dt) = (c0[0] + c1[1], c0[0] * c1[1] - c1[0] * c0[1]);
            let disc = tr * tr - 4.0 * dt;
            let mu = if disc >= 0.0 {
                (0.5 * (tr.abs() + disc.sqrt())).abs().max((0.5 * (tr.abs() - disc.sqrt())).abs())
            } else {
                dt.sqrt()
            };
            return Some((x, mu));
        }
    }
    None
}

fn newton(x: [f64; 2], w: f64) -> Option<[f64; 2]> {
    newton_mu(x, w).map(|v| v.0)
}

/// Natural-parameter continuation of the stable orbit `x` at `w` in the direction `dir` (±1)
/// until the branch is lost: the last frequency on the branch and the first beyond it
/// (relative width below 1e-6). Newton "loses" the branch when it fails, lands on an unstable
/// orbit (the middle branch) or jumps to an orbit whose amplitude differs by more than 8 % from
/// the last one (the other stable branch: 16 % away at the upper fold, 65 % at the lower).
fn bracket(mut x: [f64; 2], mut w: f64, dir: f64) -> (f64, f64) {
    let mut dw = 0.01 * w;
    let mut amp = period(x, w, STEPS).1;
    for _ in 0..400 {
        if dw < 1e-6 * w {
            return (w, w + dir * dw);
        }
        let wn = w + dir * dw;
        match newton_mu(x, wn) {
            Some((xn, mu)) if mu < 1.0 && (period(xn, wn, STEPS).1 / amp - 1.0).abs() < 0.08 => {
                x = xn;
                w = wn;
                amp = period(x, w, STEPS).1;
            }
            _ => dw *= 0.5,
        }
    }
    panic!("the bracket did not close");
}

/// Settles from rest at `w` (RK4, 600 periods) and corrects by Newton.
fn orbit_from_rest(w: f64) -> [f64; 2] {
    let mut x = [0.0, 0.0];
    for _ in 0..600 {
        x = period(x, w, 200).0;
    }
    newton(x, w).unwrap()
}

/// The jump frequency of each sweep at `rate`: (increasing, decreasing).
fn sweep_jumps(rate: f64) -> (lure::ForcedReport, f64, f64) {
    let lp = lure::io::loop_text(LOOP, "test").unwrap();
    let rep = lure::forced(&lp, 1.0, 1.3, 2.0, 30).unwrap().with_sweep(rate);
    let sw = rep.sweep.as_ref().unwrap();
    assert!(sw.missing_reason.is_none(), "{:?}", sw.missing_reason);
    assert!(sw.warnings.is_empty(), "{:?}", sw.warnings);
    // One cycle per point, the frequency changing by exp(±eps) per cycle.
    let n = ((2.0f64 / 1.3).ln() / rate).ceil() as usize;
    assert_eq!((sw.increasing.len(), sw.decreasing.len()), (n, n));
    let inc: Vec<_> = sw.jumps.iter().filter(|j| j.sweep == lure::descfn::Sweep::Increasing).collect();
    let dec: Vec<_> = sw.jumps.iter().filter(|j| j.sweep == lure::descfn::Sweep::Decreasing).collect();
    assert_eq!((inc.len(), dec.len()), (1, 1), "{:?}", sw.jumps);
    // Up to the upper branch on the way up, down to the lower one on the way down.
    assert!(inc[0].to_amplitude > 1.05 * inc[0].from_amplitude, "{:?}", inc[0]);
    assert!(dec[0].to_amplitude < 0.5 * dec[0].from_amplitude, "{:?}", dec[0]);
    let (wi, wd) = (inc[0].frequency, dec[0].frequency);
    (rep, wi, wd)
}

#[test]
fn simulated_sweeps_jump_past_the_exact_folds_by_the_slow_passage_lag() {
    let (rep, wi1, wd1) = sweep_jumps(1e-3);
    let (_, wi2, wd2) = sweep_jumps(2.5e-4);
    // The low branch (from rest at w = 1.3) ends at the upper fold; the high branch (from rest
    // at w = 2) at the lower fold.
    let (up_lo, up_hi) = bracket(orbit_from_rest(1.3), 1.3, 1.0);
    let (dn_hi, dn_lo) = bracket(orbit_from_rest(2.0), 2.0, -1.0);
    // The exact folds of the report lie in the brackets. (RK4 steps over the saturation's
    // kinks without locating them, an O(h^3) error at each crossing: at 2000 steps a period it
    // moves the lower fold by 5e-6, at 8000 steps by 64 times less.)
    eprintln!("brackets: up [{up_lo}, {up_hi}], down [{dn_lo}, {dn_hi}]; sweep jumps {wi1} {wi2} {wd1} {wd2}");
    let up = rep.exact.jumps.iter().find(|j| j.sweep == lure::descfn::Sweep::Increasing).unwrap();
    let dn = rep.exact.jumps.iter().find(|j| j.sweep == lure::descfn::Sweep::Decreasing).unwrap();
    assert!(up.frequency >= up_lo - 1e-6 && up.frequency <= up_hi + 1e-6, "{up_lo} {} {up_hi}", up.frequency);
    assert!(dn.frequency >= dn_lo - 1e-6 && dn.frequency <= dn_hi + 1e-6, "{dn_lo} {} {dn_hi}", dn.frequency);
    // A sweep leaves its branch only after the fold (the branch exists up to it): every jump
    // lies beyond its bracket, on the far side.
    for wi in [wi1, wi2] {
        assert!(wi > up_hi, "increasing sweep jumps at {wi}, the fold is in [{up_lo}, {up_hi}]");
    }
    for wd in [wd1, wd2] {
        assert!(wd < dn_lo, "decreasing sweep jumps at {wd}, the fold is in [{dn_lo}, {dn_hi}]");
    }
    // The lag of a finite sweep: the slow passage through a saddle-node leaves the vanished
    // branch late by O(eps^(2/3)) in ln w (Haberman 1979), so a rate 4 times slower divides the
    // lag by 4^(2/3) = 2.52 up to O(eps) terms; at eps = 1e-3 it is at most 2 % here.
    let lag = |w: f64, fold: f64| (w / fold).ln().abs();
    let r = 4f64.powf(2.0 / 3.0);
    for (w1, w2, fold) in [(wi1, wi2, 0.5 * (up_lo + up_hi)), (wd1, wd2, 0.5 * (dn_lo + dn_hi))] {
        let (l1, l2) = (lag(w1, fold), lag(w2, fold));
        assert!(l1 < 0.02, "lag {l1} at eps = 1e-3");
        let ratio = l1 / l2;
        assert!(ratio > 1.8 && ratio < 3.2, "lag ratio {ratio} (eps^(2/3) scaling: {r})");
        // Extrapolated to eps -> 0 (Richardson with the exponent 2/3) the jump lands on the
        // fold within the O(eps) remainder, 1e-3 in ln w.
        let w0 = ((r * w2.ln() - w1.ln()) / (r - 1.0)).exp();
        assert!(lag(w0, fold) < 1e-3, "extrapolated jump {w0} vs fold {fold}");
    }
    // Away from the folds the envelope sits on the exact stable orbit of its branch (within
    // the tracking lag): at the cycles nearest w = 1.4 on the way up and w = 1.9 on the way down.
    let sw = rep.sweep.as_ref().unwrap();
    for (pts, w, start) in [(&sw.increasing, 1.4, 1.3), (&sw.decreasing, 1.9, 2.0)] {
        let p = pts.iter().min_by(|a, b| (a.frequency - w).abs().total_cmp(&(b.frequency - w).abs())).unwrap();
        let x = newton(orbit_from_rest(start), p.frequency).unwrap();
        let amp = period(x, p.frequency, STEPS).1;
        assert!((p.amplitude / amp - 1.0).abs() < 0.01, "at w = {}: sweep {} vs orbit {amp}", p.frequency, p.amplitude);
    }
}

/// The relay with hysteresis of `forced_exact.rs` (output 1, h = 0.3, before
/// $2/(s^2 + 0.6s + 1)$, $R = 2$): the decreasing sweep rides the entrained orbit, whose
/// amplitude at $\omega = 1.3$ is 2.482794287114086 by mpmath (closed-form arcs, see
/// `relay_with_hysteresis_forced_orbit_matches_the_closed_form`), and leaves it past the fold.
#[test]
fn relay_sweep_rides_the_closed_form_orbit_and_drops_past_the_fold() {
    let toml = "[plant]\nnum = [2.0]\nden = [1.0, 0.6, 1.0]\n[nonlinearity]\nkind = \"relay\"\noutput = 1.0\nhysteresis = 0.3\n";
    let lp = lure::io::loop_text(toml, "t").unwrap();
    let rep = lure::forced(&lp, 2.0, 1.0, 1.6, 7).unwrap().with_sweep(1e-3);
    let sw = rep.sweep.as_ref().unwrap();
    assert!(sw.missing_reason.is_none(), "{:?}", sw.missing_reason);
    let p =
        sw.decreasing.iter().min_by(|a, b| (a.frequency - 1.3).abs().total_cmp(&(b.frequency - 1.3).abs())).unwrap();
    assert!((p.frequency / 1.3 - 1.0).abs() < 1e-3);
    // Within the tracking lag and the 0.1 % frequency offset of the cycle (dlna/dlnw is about
    // -2.5 there, so 0.25 % at most).
    assert!((p.amplitude / 2.482794287114086 - 1.0).abs() < 5e-3, "sweep {} at w = {}", p.amplitude, p.frequency);
    // The exact branch from the upper end folds where the entrainment is lost; the
    // decreasing sweep drops below it within the slow-passage lag (O(eps^(2/3)) = 1 %).
    let fold = rep.exact.jumps.iter().find(|j| j.sweep == lure::descfn::Sweep::Decreasing).unwrap().frequency;
    let drop = sw.jumps.iter().find(|j| j.sweep == lure::descfn::Sweep::Decreasing).unwrap().frequency;
    assert!(drop < fold && drop > 0.97 * fold, "drop at {drop}, exact fold {fold}");
}
