//! Out-of-range arguments to the public API return typed errors at once.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure_design::sliding::{Surface, MAX_SURFACE_ORDER};
use lure_design::DesignError;

#[test]
fn surface_orders_are_bounded() {
    for order in [MAX_SURFACE_ORDER + 1, usize::MAX] {
        let err = Surface::rate(order, 1.0).expect_err("too high");
        assert!(matches!(err, DesignError::InvalidParameter { field: "order", .. }), "{err}");
        assert!(Surface::position(order, 1.0).is_err());
    }
    assert!(Surface::rate(0, 1.0).is_err());
    assert!(Surface::rate(3, f64::NAN).is_err());
    // (p + 2)^2 = p^2 + 4p + 4 (closed form): coefficients ascending.
    let s = Surface::rate(3, 2.0).expect("valid");
    assert_eq!(s.coefficients(), &[4.0, 4.0, 1.0]);
}
