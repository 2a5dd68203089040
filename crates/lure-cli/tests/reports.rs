//! Snapshots of the text reports of every example file (numbers rounded to 6 significant
//! digits first, so that the last-digit differences of a different libm do not count).
//! Regenerate with `cargo xtask regen`; CI compares with INSTA_UPDATE=no.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::process::Command;

/// Rounds every decimal number in `s` to 6 significant digits.
fn round_numbers(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = String::with_capacity(s.len());
    let mut i = 0;
    while i < b.len() {
        let starts = b[i].is_ascii_digit()
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b'.'));
        if !starts {
            out.push(b[i] as char);
            i += 1;
            continue;
        }
        let mut j = i;
        while j < b.len() && (b[j].is_ascii_digit() || b[j] == b'.') {
            j += 1;
        }
        if j + 1 < b.len()
            && (b[j] == b'e' || b[j] == b'E')
            && (b[j + 1].is_ascii_digit()
                || ((b[j + 1] == b'-' || b[j + 1] == b'+') && j + 2 < b.len() && b[j + 2].is_ascii_digit()))
        {
            j += 2;
            while j < b.len() && b[j].is_ascii_digit() {
                j += 1;
            }
        }
        let tok = &s[i..j];
        match tok.parse::<f64>() {
            Ok(v) if tok.contains('.') || tok.contains('e') => {
                let r = if v == 0.0 { "0".to_string() } else { format!("{:.5e}", v) };
                // A "-0" left by rounding a tiny negative number is printed as 0 by the sign logic below.
                out.push_str(&r);
            }
            _ => out.push_str(tok),
        }
        i = j;
    }
    out.replace("-0 ", "0 ")
}

fn report(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_lure"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .output()
        .unwrap();
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    round_numbers(&String::from_utf8_lossy(&out.stdout))
}

#[test]
fn rounding_helper() {
    assert_eq!(round_numbers("A = 2.475414472, w = 1.4142135623 x1 3"), "A = 2.47541e0, w = 1.41421e0 x1 3");
    assert_eq!(round_numbers("-3.7015621e-1 and 0.000000"), "-3.70156e-1 and 0");
}

macro_rules! snap {
    ($name:ident, $($arg:expr),+) => {
        #[test]
        fn $name() {
            insta::assert_snapshot!(stringify!($name), report(&[$($arg),+]));
        }
    };
}

snap!(analyze_example3, "analyze", "examples/example3-saturation.toml");
snap!(analyze_example4, "analyze", "examples/example4-relay-hysteresis.toml");
snap!(analyze_problem7, "analyze", "examples/problem7-relay-deadzone.toml");
snap!(analyze_delay, "analyze", "examples/delay-saturation.toml");
snap!(analyze_servo_backlash, "analyze", "examples/servo-backlash.toml");
snap!(analyze_thermostat, "analyze", "examples/thermostat-relay.toml");
snap!(analyze_valve, "analyze", "examples/valve-deadzone.toml");
snap!(analyze_relay_dead_time, "analyze", "examples/relay-dead-time.toml");
snap!(plant_example3, "plant", "examples/example3-saturation.toml");
snap!(plant_delay, "plant", "examples/delay-saturation.toml");
snap!(df_relay_hysteresis, "df", "relay(output=1, hysteresis=0.2)", "--amplitudes", "0.2,0.5,1,2,5");
snap!(portrait_pendulum, "portrait", "examples/example1-pendulum.toml", "--trajectories", "4");
snap!(portrait_van_der_pol, "portrait", "examples/van-der-pol.toml", "--trajectories", "4");
snap!(portrait_example5, "portrait", "examples/example5-cubic-damping.toml", "--trajectories", "4");
snap!(lyap_example6, "lyap", "--a", "0,1;-2,-3");
snap!(vdot_example5, "vdot", "examples/example5-cubic-damping.toml", "--v", "x1^2 + x2^2");
snap!(roa_vdp, "roa", "examples/vdp-reversed.toml");
snap!(sector_example3, "sector", "examples/example3-saturation.toml", "--sector", "0,0.4");
snap!(simulate_example4, "simulate", "examples/example4-relay-hysteresis.toml", "--t-end", "100");
snap!(design_sliding, "design", "sliding", "examples/design-sliding.toml");
snap!(design_sliding_layer, "design", "sliding", "examples/design-sliding-boundary-layer.toml");
snap!(design_sliding_chattering, "design", "sliding", "examples/design-sliding-chattering.toml");
snap!(design_antiwindup, "design", "antiwindup", "examples/design-antiwindup.toml");
snap!(design_antiwindup_dead_time, "design", "antiwindup", "examples/design-antiwindup-dead-time.toml");
snap!(design_autotune, "design", "autotune", "examples/design-autotune.toml");
snap!(design_compensate, "design", "compensate", "examples/design-compensate.toml");
snap!(portrait_bang_bang, "portrait", "examples/bang-bang-double-integrator.toml", "--trajectories", "4");
snap!(portrait_pendulum_linearised, "portrait", "examples/pendulum-feedback-linearised.toml", "--trajectories", "4");
snap!(portrait_pendulum_undamped, "portrait", "examples/pendulum-undamped.toml", "--trajectories", "4");
snap!(portrait_example2_sliding, "portrait", "examples/example2-sliding.toml", "--trajectories", "4");
snap!(portrait_example2_no_rate_feedback, "portrait", "examples/example2-no-rate-feedback.toml", "--trajectories", "4");
snap!(portrait_vdp_reversed, "portrait", "examples/vdp-reversed.toml", "--trajectories", "4");
