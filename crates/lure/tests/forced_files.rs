//! Reading periodically forced planar files: `[forcing]`, `[parameters]` and their refusals.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

fn err(text: &str) -> String {
    lure::io::system_text(text, "s.toml").unwrap_err().to_string()
}

#[test]
fn forced_files_and_their_refusals() {
    let ok = lure::io::system_text(
        "[system]\nx1 = \"x2\"\nx2 = \"-d*x2 - x1 + B*cos(w*t)\"\n[parameters]\nd = 0.2\nB = 1\nw = 1.5\n[forcing]\nfrequency = 1.5\n",
        "s.toml",
    )
    .unwrap();
    let f = ok.forcing.unwrap();
    assert_eq!((f.frequency, f.periods), (1.5, 3));
    assert_eq!(ok.parameters.len(), 3);
    // t without the frequency.
    let e = err("[system]\nx1 = \"x2\"\nx2 = \"-x1 + cos(t)\"\n");
    assert!(e.contains("forcing.frequency"), "{e}");
    let e = err("[system]\nx1 = \"x2\"\nx2 = \"-x1 + cos(t)\"\n[forcing]\nperiods = 2\n");
    assert!(e.contains("forcing.frequency: missing"), "{e}");
    // [forcing] on an autonomous system.
    let e = err("[system]\nx1 = \"x2\"\nx2 = \"-x1\"\n[forcing]\nfrequency = 1\n");
    assert!(e.contains("[forcing]") && e.contains("does not use t"), "{e}");
    // Bad frequency and k bounds.
    for (v, field) in [("frequency = 0", "forcing.frequency"), ("frequency = -2", "forcing.frequency")] {
        let e = err(&format!("[system]\nx1 = \"x2\"\nx2 = \"cos(t)\"\n[forcing]\n{v}\n"));
        assert!(e.contains(field), "{e}");
    }
    for k in ["0", "6", "2.5"] {
        let e = err(&format!("[system]\nx1 = \"x2\"\nx2 = \"cos(t)\"\n[forcing]\nfrequency = 1\nperiods = {k}\n"));
        assert!(e.contains("forcing.periods"), "{e}");
    }
    let e = err("[system]\nx1 = \"x2\"\nx2 = \"cos(t)\"\n[forcing]\nfrequency = 1\nphase = 2\n");
    assert!(e.contains("forcing.phase"), "{e}");
    // Parameters: reserved names, non-finite values, and only with [forcing].
    for (name, value) in [("t", "1"), ("sin", "1"), ("x1", "2")] {
        let e = err(&format!(
            "[system]\nx1 = \"x2\"\nx2 = \"cos(t)\"\n[parameters]\n{name} = {value}\n[forcing]\nfrequency = 1\n"
        ));
        assert!(e.contains(&format!("parameters.{name}")), "{e}");
    }
    let e = err("[system]\nx1 = \"x2\"\nx2 = \"a*cos(t)\"\n[parameters]\na = nan\n[forcing]\nfrequency = 1\n");
    assert!(e.contains("parameters.a"), "{e}");
    let e = err("[system]\nx1 = \"x2\"\nx2 = \"-a*x1\"\n[parameters]\na = 1\n");
    assert!(e.contains("[parameters]"), "{e}");
}

#[test]
fn forced_portrait_report_and_wrong_period() {
    let dir = std::env::temp_dir().join(format!("lure-forced-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("f.toml");
    // cos(2 t) with omega = 1.5 is not 2 pi/1.5-periodic: refused naming the field.
    std::fs::write(&file, "[system]\nx1 = \"x2\"\nx2 = \"-x2 - x1 + cos(2*t)\"\n[forcing]\nfrequency = 1.5\n").unwrap();
    let sf = lure::io::read_planar(&file, "portrait").unwrap();
    let e = lure::portrait(&sf, 64).unwrap_err();
    assert!(e.is_input() && e.to_string().contains("forcing.frequency"), "{e}");
    // roa and vdot analyse autonomous systems only.
    std::fs::write(&file, "[system]\nx1 = \"x2\"\nx2 = \"-x2 - x1 + cos(2*t)\"\n[forcing]\nfrequency = 2\n").unwrap();
    let e = lure::io::read_planar(&file, "roa").unwrap_err().to_string();
    assert!(e.contains("[forcing]") && e.contains("roa"), "{e}");
    let e = lure::io::read_any_system(&file).unwrap_err().to_string();
    assert!(e.contains("[forcing]") && e.contains("vdot"), "{e}");
    // The damped linear oscillator x'' + x' + x = cos 2t: one stable period-T orbit of
    // amplitude 1/sqrt((1 - 4)^2 + 2^2) = 1/sqrt(13) (closed form).
    let sf = lure::io::read_planar(&file, "portrait").unwrap();
    let r = lure::portrait(&sf, 64).unwrap();
    let fp = r.forced.as_ref().unwrap();
    assert_eq!(fp.orbits.len(), 1);
    approx::assert_relative_eq!(fp.orbits[0].amplitude[0], 1.0 / 13f64.sqrt(), max_relative = 1e-8);
    assert!(r.portrait.equilibria.points.is_empty() && r.portrait.limit_cycles.is_empty());
    let text = r.to_string();
    assert!(text.contains("periodic orbit of period T") && text.contains("stable"), "{text}");
    #[cfg(feature = "serde")]
    {
        let j = r.to_json().unwrap();
        assert_eq!(j["forced_orbits"].as_array().unwrap().len(), 1);
        assert_eq!(j["forced_orbits"][0]["stability"], "stable");
        assert!(j["equilibria"].as_array().unwrap().is_empty());
        assert!(j["limit_cycles"].as_array().unwrap().is_empty());
        assert!(!j["notes"].as_array().unwrap().is_empty());
    }
    assert!(r.figure().svg.contains("Poincaré section"));
    std::fs::remove_dir_all(&dir).unwrap();
}
