//! Bad input to the constructors and random input to everything: typed errors, never a panic.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use approx::assert_abs_diff_eq;
use lure_lti::{Complex64, LtiError, Poly, Tf};
use proptest::prelude::*;
use std::time::{Duration, Instant};

#[test]
fn non_finite_coefficients_name_the_field() {
    let e = Tf::new(&[f64::NAN], &[1.0, 1.0]).unwrap_err();
    assert!(matches!(e, LtiError::NonFinite { field: "num", index: 0, value } if value.is_nan()), "{e}");
    let e = Tf::new(&[1.0], &[1.0, f64::INFINITY]).unwrap_err();
    assert!(matches!(e, LtiError::NonFinite { field: "den", index: 1, .. }), "{e}");
    assert!(e.to_string().starts_with("den[1]"));
}

#[test]
fn empty_and_zero_denominators() {
    assert_eq!(Tf::new(&[1.0], &[]).unwrap_err(), LtiError::Empty { field: "den" });
    assert_eq!(Tf::new(&[], &[1.0]).unwrap_err(), LtiError::Empty { field: "num" });
    assert_eq!(Tf::new(&[1.0], &[0.0, 0.0]).unwrap_err(), LtiError::ZeroDenominator);
}

#[test]
fn improper_plants_are_rejected() {
    assert_eq!(Tf::new(&[1.0, 2.0, 3.0], &[1.0, 1.0]).unwrap_err(), LtiError::Improper { num: 2, den: 1 });
    // Leading zeros do not count towards the degree.
    assert!(Tf::new(&[0.0, 0.0, 1.0], &[1.0, 1.0]).is_ok());
}

#[test]
fn negative_or_non_finite_delay() {
    let g = Tf::new(&[1.0], &[1.0, 1.0]).unwrap();
    assert_eq!(g.clone().with_delay(-0.1).unwrap_err(), LtiError::InvalidDelay(-0.1));
    assert!(matches!(g.with_delay(f64::INFINITY).unwrap_err(), LtiError::InvalidDelay(_)));
}

#[test]
fn zpk_validation() {
    let c = |re, im| Complex64::new(re, im);
    assert!(matches!(
        Tf::from_zpk(&[], &[c(-1.0, 2.0)], 1.0),
        Err(LtiError::MissingConjugate { field: "poles", index: 0 })
    ));
    assert_eq!(Tf::from_zpk(&[], &[c(-1.0, 0.0)], 0.0).unwrap_err(), LtiError::ZeroGain);
    assert!(matches!(Tf::from_zpk(&[c(1.0, 0.0), c(2.0, 0.0)], &[c(-1.0, 0.0)], 1.0), Err(LtiError::Improper { .. })));
    let g = Tf::from_zpk(&[], &[c(0.0, 0.0), c(-1.0, 0.0), c(-2.0, 0.0)], 12.0).unwrap();
    assert_eq!(g, Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0]).unwrap());
}

#[test]
fn extreme_coefficients_give_finite_crossings() {
    // Found by the property test: products of 1e214 and 1e131 overflowed when the crossing
    // polynomial was formed from unscaled coefficients.
    let g = Tf::new(&[-1.8491794626975894e214, 0.0], &[-522.6810240005366, 1.5601585957148665e131, -665.7865060279773])
        .unwrap();
    let c = g.real_axis_crossings(50.0).unwrap();
    for x in c.crossings {
        assert!(x.g.re.is_finite() && x.g.im.is_finite());
    }
}

#[test]
fn invalid_frequency_bounds() {
    let g = Tf::new(&[1.0], &[1.0, 1.0]).unwrap();
    for w in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(g.real_axis_crossings(w), Err(LtiError::InvalidFrequency { field: "max_frequency", .. })));
    }
}

#[test]
fn repeated_and_clustered_roots_within_their_conditioning() {
    // s (s+1)(s+2): well conditioned, exact to rounding.
    let r = Poly::try_from_descending("p", &[1.0, 3.0, 2.0, 0.0]).unwrap().roots().unwrap();
    for (z, want) in r.iter().zip([-2.0, -1.0, 0.0]) {
        assert_abs_diff_eq!(z.re, want, epsilon = 1e-15);
        assert!(z.im == 0.0);
    }
    // (s+1)^5 expanded: recovered as one multiple root.
    let r = Poly::try_from_descending("p", &[1.0, 5.0, 10.0, 10.0, 5.0, 1.0]).unwrap().roots().unwrap();
    assert!(r.iter().all(|z| (z + 1.0).norm() < 1e-12), "{r:?}");
    // A cluster of distinct roots 1e-3 apart: each to better than 1e-8 (condition ~ 1e5).
    let want: Vec<Complex64> = [1.0, 1.001, 1.002].iter().map(|&x| Complex64::new(x, 0.0)).collect();
    let r = Poly::from_roots(&want).roots().unwrap();
    for (z, w) in r.iter().zip(&want) {
        assert!((z - w).norm() < 1e-8, "{z} vs {w}");
    }
}

#[test]
fn degree_forty_polynomials_finish_quickly() {
    // Bounded iterations: awkward polynomials terminate (with roots or an error) in well under
    // a second each.
    let cases: Vec<Vec<f64>> = vec![
        (0..=40).map(|k| if k % 7 == 0 { 1e8 } else { 1e-8 }).collect(),
        (0..=40).map(|k| (k as f64).sin()).collect(),
        {
            let mut v = vec![0.0; 41];
            v[0] = 1.0;
            v[40] = 1.0;
            v
        },
    ];
    for c in cases {
        let t = Instant::now();
        let _ = Poly::from_ascending(c).roots();
        assert!(t.elapsed() < Duration::from_secs(5));
    }
}

proptest! {
    #[test]
    fn random_coefficients_never_panic(
        num in proptest::collection::vec(prop_oneof![any::<f64>(), -1e3..1e3f64], 0..6),
        den in proptest::collection::vec(prop_oneof![any::<f64>(), -1e3..1e3f64, Just(0.0)], 0..7),
        w in prop_oneof![any::<f64>(), 0.0..100.0f64],
        delay in prop_oneof![Just(0.0), -1.0..2.0f64],
    ) {
        if let Ok(g) = Tf::new(&num, &den) {
            let _ = g.freq(w);
            let _ = g.poles();
            let _ = g.rhp_poles();
            if let Ok(g) = g.with_delay(delay) {
                if let Ok(c) = g.real_axis_crossings(50.0) {
                    for x in c.crossings {
                        prop_assert!(x.frequency > 0.0 && x.frequency <= 50.0);
                        prop_assert!(x.g.re.is_finite());
                    }
                }
            }
        }
    }

    #[test]
    fn computed_roots_have_small_residuals(c in proptest::collection::vec(-10.0..10.0f64, 2..10)) {
        let p = Poly::from_ascending(c);
        if let Ok(r) = p.roots() {
            prop_assert_eq!(r.len(), p.degree().unwrap_or(0));
            for z in r {
                // Backward error: a small multiple of eps times the size of the terms, relative
                // to |p'| for simple roots. Here: the residual is small relative to the scale.
                prop_assert!(p.eval_complex(z).norm() <= 1e-6 * p.abs_scale(z.norm()).max(1.0));
            }
        }
    }
}
