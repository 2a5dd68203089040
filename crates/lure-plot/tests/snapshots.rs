//! Snapshots of the figures' underlying data (ranges, item counts, marker positions rounded to 6
//! significant digits), not of SVG bytes.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use lure_descfn::predict;
use lure_lti::Tf;
use lure_nonlinearities::Element;
use lure_plot::{Figure, Item};

fn r(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else {
        format!("{x:.5e}")
    }
}

fn summary(f: &Figure) -> String {
    let mut s = format!(
        "title: {}\nx: {} [{}, {}]\ny: {} [{}, {}]\n",
        f.title,
        f.x_label,
        r(f.x_range.0),
        r(f.x_range.1),
        f.y_label,
        r(f.y_range.0),
        r(f.y_range.1)
    );
    for it in &f.items {
        match it {
            Item::Line { points, label, .. } => {
                s += &format!(
                    "line {} points{}\n",
                    points.len(),
                    label.as_ref().map(|l| format!(" '{l}'")).unwrap_or_default()
                )
            }
            Item::Marker { at, shape, label, .. } => {
                s += &format!(
                    "marker {:?} at ({}, {}){}\n",
                    shape,
                    r(at.0),
                    r(at.1),
                    label.as_ref().map(|l| format!(" '{l}'")).unwrap_or_default()
                )
            }
            Item::Arrow { .. } => s += "arrow\n",
            Item::Disc { c, r: rad, .. } => s += &format!("disc at ({}, {}) radius {}\n", r(c.0), r(c.1), r(*rad)),
        }
    }
    s
}

#[test]
fn nyquist_example3() {
    let g = Tf::new(&[12.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
    let e = Element::saturation(1.0, 1.0).unwrap();
    insta::assert_snapshot!(
        "nyquist_example3",
        summary(&lure_plot::nyquist_with_locus(&g, &e, &predict(&g, &e).unwrap()))
    );
}

#[test]
fn nyquist_example4() {
    let g = Tf::new(&[6.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
    let e = Element::relay(1.0, 0.0, 0.2).unwrap();
    insta::assert_snapshot!(
        "nyquist_example4",
        summary(&lure_plot::nyquist_with_locus(&g, &e, &predict(&g, &e).unwrap()))
    );
}

#[test]
fn portrait_pendulum() {
    let sys = lure_phaseplane::ExprSystem::parse("x2", "-x2 - 10*sin(x1)").unwrap();
    let w = lure_phaseplane::Window::new([-7.0, 7.0], [-6.0, 6.0]).unwrap();
    let p = lure_phaseplane::portrait(
        &sys,
        &w,
        &lure_phaseplane::PortraitOptions { trajectories: 4, duration: Some(5.0), cycles: false },
    )
    .unwrap();
    // Trajectory and nullcline point counts depend on step sizes; keep markers and counts of kinds.
    let f = lure_plot::phase_portrait(&p);
    let markers: String = summary(&f)
        .lines()
        .filter(|l| l.starts_with("marker") || l.starts_with("title") || l.starts_with('x') || l.starts_with('y'))
        .map(|l| format!("{l}\n"))
        .collect();
    insta::assert_snapshot!("portrait_pendulum", markers);
}

#[test]
fn circle_and_popov_third_order_lag() {
    let g = Tf::new(&[1.0], &[1.0, 3.0, 3.0, 1.0]).unwrap();
    let c = lure_plot::circle_plot(&g, 0.5, 4.0).unwrap();
    let p = lure_plot::popov_plot(&g, 1.0, 7.0).unwrap();
    let keep = |s: String| s.lines().filter(|l| !l.starts_with("line")).map(|l| format!("{l}\n")).collect::<String>();
    insta::assert_snapshot!("circle_third_order", keep(summary(&c)));
    insta::assert_snapshot!("popov_third_order", keep(summary(&p)));
}

#[test]
fn time_response_example4() {
    let g = Tf::new(&[6.0], &[1.0, 3.0, 2.0, 0.0]).unwrap();
    let e = Element::relay(1.0, 0.0, 0.2).unwrap();
    let tr =
        lure_sim::simulate(&g, &e, &lure_sim::SimOptions { t_end: 20.0, dt: Some(0.1), ..Default::default() }).unwrap();
    insta::assert_snapshot!("response_example4", summary(&lure_plot::time_response(&tr)));
}
