//! Figure data: what each figure contains, and that rendering is deterministic.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure_descfn::predict;
use lure_lti::Tf;
use lure_nonlinearities::Element;
use lure_plot::{nyquist_with_locus, ticks, Item, Shape};

#[test]
fn example4_nyquist_figure_marks_the_cycle_on_both_curves() {
    let g = Tf::new(&[6.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
    let e = Element::relay(1.0, 0.0, 0.2).unwrap();
    let p = predict(&g, &e).unwrap();
    let f = nyquist_with_locus(&g, &e, &p);
    let lc = &p.limit_cycles[0];
    let cycle: Vec<_> = f.items.iter().filter(|i| matches!(i, Item::Marker { shape: Shape::Disc, .. })).collect();
    assert_eq!(cycle.len(), 1);
    if let Item::Marker { at, .. } = cycle[0] {
        assert!((at.0 - lc.g.re).abs() < 1e-12 && (at.1 - lc.g.im).abs() < 1e-12);
        // The marked point lies on the horizontal locus Im = -pi h / 4.
        assert!((at.1 + std::f64::consts::PI * 0.2 / 4.0).abs() < 1e-9);
    }
    // The locus line is the horizontal line Im = -pi h/4 (all its points).
    let Item::Line { points, .. } = &f.items[2] else { panic!("locus first") };
    assert!(points.iter().all(|p| (p.1 + std::f64::consts::PI * 0.2 / 4.0).abs() < 1e-12));
    // The view contains the cycle and the critical point.
    assert!(f.x_range.0 < lc.g.re && lc.g.re < f.x_range.1 && f.x_range.0 < -1.0);
    let a = f.to_svg();
    assert_eq!(a, nyquist_with_locus(&g, &e, &p).to_svg());
    assert!(a.starts_with("<svg") && a.trim_end().ends_with("</svg>"));
    assert!(!a.contains("NaN") && !a.contains("inf"));
}

#[test]
fn nice_ticks() {
    assert_eq!(ticks(0.0, 1.0, 5), vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]);
    assert_eq!(ticks(-2.0, 2.0, 4), vec![-2.0, -1.0, 0.0, 1.0, 2.0]);
    assert!(ticks(1.0, 1.0, 5).is_empty());
}
