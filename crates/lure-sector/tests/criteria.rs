//! The sector criteria on cases with known answers.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use approx::{abs_diff_eq, assert_abs_diff_eq};
use lure_lti::Tf;
use lure_sector::{circle, hurwitz_sector, popov, SectorBounds};

fn tf(n: &[f64], d: &[f64]) -> Tf {
    Tf::new(n, d).unwrap()
}

#[test]
fn third_order_lag() {
    // G = 1/(s+1)^3: Hurwitz sector 8 (crossover at sqrt 3, G = -1/8); the circle criterion
    // with k1 = 0 proves up to 4 (min Re G = -1/4 at w = 1/sqrt 3... Re G = (1 - 3w^2)/(1+w^2)^3);
    // Popov reaches the Hurwitz sector.
    let g = tf(&[1.0], &[1.0, 3.0, 3.0, 1.0]);
    assert_abs_diff_eq!(hurwitz_sector(&g).unwrap(), 8.0, epsilon = 1e-12);
    let c = circle(&g, SectorBounds::new(0.0, 3.9).unwrap()).unwrap();
    assert!(c.applicable && c.proved);
    assert!(abs_diff_eq!(c.max_k2, 4.0, epsilon = 1e-9), "{}", c.max_k2);
    assert!(!circle(&g, SectorBounds::new(0.0, 4.0).unwrap()).unwrap().proved);
    let p = popov(&g, SectorBounds::new(0.0, 7.9).unwrap()).unwrap();
    assert!(p.applicable && p.proved && p.q.is_some());
    assert!(abs_diff_eq!(p.max_k2, 8.0, epsilon = 1e-6), "{}", p.max_k2);
    assert!(!popov(&g, SectorBounds::new(0.0, 8.0).unwrap()).unwrap().proved);
}

#[test]
fn popov_unbounded_for_a_second_order_lag() {
    // (1 + s) G = 1/(s + 1) is positive real: every k is proved, reported as unbounded.
    let g = tf(&[1.0], &[1.0, 2.0, 1.0]);
    let p = popov(&g, SectorBounds::new(0.0, 1e9).unwrap()).unwrap();
    assert!(p.proved && p.max_k2.is_infinite());
    assert!(hurwitz_sector(&g).unwrap().is_infinite());
    // The circle criterion is finite here: min Re G = -1/8 (at w = sqrt 3), max k2 = 8.
    let c = circle(&g, SectorBounds::new(0.0, 1.0).unwrap()).unwrap();
    assert!(abs_diff_eq!(c.max_k2, 8.0, epsilon = 1e-9), "{}", c.max_k2);
}

#[test]
fn degenerate_disc_is_the_nyquist_criterion() {
    let g = tf(&[1.0], &[1.0, 3.0, 3.0, 1.0]);
    assert!(circle(&g, SectorBounds::new(7.0, 7.0).unwrap()).unwrap().proved);
    assert!(!circle(&g, SectorBounds::new(9.0, 9.0).unwrap()).unwrap().proved);
}

#[test]
fn unstable_plant_with_positive_k1() {
    // G = 1/((s - 1)(s + 2)): one RHP pole. With k1 = 3, 1 + 3G = (s^2 + s + 1)/... is stable and
    // the plot must encircle the disc once.
    let g = tf(&[1.0], &[1.0, 1.0, -2.0]);
    let c = circle(&g, SectorBounds::new(3.0, 4.0).unwrap()).unwrap();
    assert!(c.applicable && c.proved, "{c:?}");
    // k1 = 1 is below the stabilising gain 2: not proved.
    assert!(!circle(&g, SectorBounds::new(1.0, 4.0).unwrap()).unwrap().proved);
    // k1 = 0 needs a Hurwitz G: not applicable.
    let c0 = circle(&g, SectorBounds::new(0.0, 4.0).unwrap()).unwrap();
    assert!(!c0.applicable && !c0.proved && c0.max_k2 == 0.0);
    assert_eq!(hurwitz_sector(&g).unwrap(), 0.0);
}

#[test]
fn integrator_plant() {
    // G = 1/(s (s + 1)): circle with k1 = 0 not applicable; Popov applies with q > 0 and proves
    // every sector (0, k] (Re[(1 + jwq) G] = (q - 1)/(1 + w^2) >= 0 for q >= 1).
    let g = tf(&[1.0], &[1.0, 1.0, 0.0]);
    assert!(!circle(&g, SectorBounds::new(0.0, 1.0).unwrap()).unwrap().applicable);
    let p = popov(&g, SectorBounds::new(0.0, 100.0).unwrap()).unwrap();
    assert!(p.applicable && p.proved && p.max_k2.is_infinite(), "{p:?}");
    assert!(p.q.unwrap() > 0.0);
}

#[test]
fn negative_lower_bound_inside_the_disc() {
    // G = 1/(s+1)^3, sector [-0.5, 2]: the plot must stay inside the disc on [-0.5, 2] — it does
    // (|G| <= 1 and Re G >= -1/4 ...), checked against the exact margin.
    let g = tf(&[1.0], &[1.0, 3.0, 3.0, 1.0]);
    let c = circle(&g, SectorBounds::new(-0.5, 2.0).unwrap()).unwrap();
    assert!(c.applicable);
    // Re G(0) = 1 = -1/k1 - 1: inside the disc on [-0.5, 2]? The disc has centre 0.75 and radius
    // 1.25: |G(0) - 0.75| = 0.25 < 1.25.
    assert!(c.proved, "{c:?}");
}

#[test]
fn bad_sectors() {
    assert!(SectorBounds::new(2.0, 1.0).is_err());
    assert!(SectorBounds::new(f64::NAN, 1.0).is_err());
    assert!(SectorBounds::new(0.0, f64::NAN).is_err());
    assert!(SectorBounds::new(f64::NEG_INFINITY, 1.0).is_err());
}

#[test]
fn popov_plot_lies_right_of_the_line_when_proved() {
    let g = tf(&[1.0], &[1.0, 3.0, 3.0, 1.0]);
    let p = popov(&g, SectorBounds::new(0.0, 7.5).unwrap()).unwrap();
    let q = p.q.unwrap();
    let (pts, ((x0, _), _)) = lure_sector::popov_plot(&g, q, 7.5).unwrap();
    assert!(pts.len() > 100);
    for pt in pts {
        // X - q Y > -1/k on every sampled frequency (the exact test covers all of them).
        assert!(pt.x - q * pt.y > x0, "{pt:?}");
    }
}
