//! Expressions of any length: flat sums and products keep a bounded tree depth, deep nesting
//! is a clear error, and integer powers of any exponent return.

use lure_expr::{Function, Interval};

/// `1 - 2 + 3 - 4 + ... ± n` in the variable-free form `x*1 - x*2 + ...`, evaluated at x = 1.
/// Closed form: the alternating sum of 1..=n is (n+1)/2 for odd n and -n/2 for even n; every
/// partial sum is an integer below 2^53, so any association gives the exact value.
#[test]
fn long_alternating_sums_evaluate_exactly() {
    for n in [1usize, 2, 15, 16, 17, 33, 1000, 30_001, 200_000] {
        let mut src = String::from("x*1");
        for i in 2..=n {
            src.push_str(if i % 2 == 0 { " - x*" } else { " + x*" });
            src.push_str(&i.to_string());
        }
        let f = Function::parse(&src, &["x"]).expect("a flat sum parses");
        let want = if n % 2 == 1 { (n as f64 + 1.0) / 2.0 } else { -(n as f64) / 2.0 };
        assert_eq!(f.eval(&[1.0]), want, "n = {n}");
        assert!(f.expr().depth() < 64, "n = {n}: depth {}", f.expr().depth());
        // d/dx is the same sum with x = 1 substituted.
        assert_eq!(f.derivative(0).eval(&[0.0]), want, "derivative, n = {n}");
        let iv = f.expr().eval_interval(&[Interval::point(1.0)]);
        assert!(iv.lo <= want && want <= iv.hi, "interval, n = {n}");
    }
}

/// A sum whose first term of a later chunk is subtracted: `-x - x - ... - x` (n terms) is
/// exactly -n x.
#[test]
fn leading_minus_chunks_keep_their_sign() {
    for n in [16usize, 17, 32, 33, 100, 1001] {
        let src = vec!["x"; n].join(" - ");
        let f = Function::parse(&format!("0 - {src}"), &["x"]).expect("parses");
        assert_eq!(f.eval(&[3.0]), -3.0 * n as f64, "n = {n}");
        let f = Function::parse(&vec!["x"; n].join(" + "), &["x"]).expect("parses");
        assert_eq!(f.eval(&[3.0]), 3.0 * n as f64, "n = {n}");
    }
}

/// Products and quotients: `x / 2 * 2 / 2 ...` over powers of two are exact, so the value is
/// 2^(multiplications - divisions) x whatever the association.
#[test]
fn long_products_and_quotients_evaluate_exactly() {
    for n in [10usize, 17, 40, 1000] {
        let mut src = String::from("x");
        let mut exponent = 0i32;
        for i in 0..n {
            // Three divisions for every two multiplications, so the runs start with either.
            if i % 5 < 3 {
                src.push_str(" / 2");
                exponent -= 1;
            } else {
                src.push_str(" * 2");
                exponent += 1;
            }
        }
        let f = Function::parse(&src, &["x"]).expect("parses");
        assert_eq!(f.eval(&[3.0]), 3.0 * 2f64.powi(exponent), "n = {n}");
    }
}

#[test]
fn deep_nesting_is_a_clear_error() {
    let src = format!("{}x{}", "(".repeat(5000), ")".repeat(5000));
    let err = Function::parse(&src, &["x"]).expect_err("too deep");
    let msg = err.to_string();
    assert!(msg.contains("nested too deeply"), "{msg}");
    // The message stays one short line whatever the input's size.
    assert!(msg.len() < 300, "{} bytes", msg.len());
    // Nesting within the limit still works.
    let ok = format!("{}x{}", "(".repeat(90), ")".repeat(90));
    assert_eq!(Function::parse(&ok, &["x"]).expect("within the limit").eval(&[2.0]), 2.0);
}

/// Integer powers at the ends of the `i32` range return at once with a valid enclosure
/// (0.5^n underflows to 0 for huge n, 2^n overflows; both stay enclosures).
#[test]
fn integer_powers_of_any_exponent() {
    let x = Interval::new(0.5, 2.0);
    for n in [i32::MIN, i32::MIN + 1, -1_000_001, 1_000_001, i32::MAX - 1, i32::MAX] {
        let p = x.powi(n);
        assert!(p.lo <= p.hi, "n = {n}");
        assert!(p.lo >= 0.0, "n = {n}");
    }
    // Exact small cases: [-2, 3]^5 = [-32, 243], [-2, 3]^4 = [0, 81], both enclosed tightly.
    let y = Interval::new(-2.0, 3.0);
    let p5 = y.powi(5);
    assert!(p5.lo <= -32.0 && p5.lo > -32.0001 && p5.hi >= 243.0 && p5.hi < 243.001);
    let p4 = y.powi(4);
    assert!(p4.lo == 0.0 && p4.hi >= 81.0 && p4.hi < 81.001);
    // Odd exponent beyond the monotone range: 1.0001^2001 = exp(2001 ln 1.0001) (closed form).
    let z = Interval::point(1.0001).powi(2001);
    let want = (2001.0 * 1.0001f64.ln()).exp();
    assert!(z.lo <= want * (1.0 + 1e-12) && z.hi >= want * (1.0 - 1e-12), "{z:?} vs {want}");
}
