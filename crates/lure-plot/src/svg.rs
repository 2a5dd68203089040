//! A small, deterministic SVG plotting layer: axes with "nice" ticks, grid, polylines,
//! markers, labels and a legend. Numbers are written with fixed precision, so the same data
//! always gives the same bytes.

use std::fmt::Write;

/// A colour as an SVG colour string.
pub type Colour = &'static str;

/// Line styles.
#[derive(Debug, Clone, PartialEq)]
pub struct Style {
    /// Stroke colour.
    pub colour: Colour,
    /// Stroke width in pixels.
    pub width: f64,
    /// Dash pattern (`None`: solid).
    pub dash: Option<&'static str>,
}

/// Marker shapes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// Filled disc.
    Disc,
    /// Open circle.
    Circle,
    /// A cross (×).
    Cross,
    /// A filled square.
    Square,
    /// An open triangle.
    Triangle,
}

/// One element of a figure, in data coordinates.
#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    /// A polyline (broken at non-finite points).
    Line {
        /// Points.
        points: Vec<(f64, f64)>,
        /// Style.
        style: Style,
        /// Legend label.
        label: Option<String>,
    },
    /// A marker with an optional text label beside it.
    Marker {
        /// Position.
        at: (f64, f64),
        /// Shape.
        shape: Shape,
        /// Colour.
        colour: Colour,
        /// Text.
        label: Option<String>,
    },
    /// An arrow head at `at` pointing along `dir` (data units).
    Arrow {
        /// Position.
        at: (f64, f64),
        /// Direction.
        dir: (f64, f64),
        /// Colour.
        colour: Colour,
    },
    /// A circle of radius `r` around `c` (data units; drawn as a polyline).
    Disc {
        /// Centre.
        c: (f64, f64),
        /// Radius.
        r: f64,
        /// Fill colour (translucent).
        colour: Colour,
        /// Legend label.
        label: Option<String>,
    },
}

/// A figure: one set of axes.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Title above the axes.
    pub title: String,
    /// Horizontal axis label (with units).
    pub x_label: String,
    /// Vertical axis label (with units).
    pub y_label: String,
    /// Data range shown horizontally.
    pub x_range: (f64, f64),
    /// Data range shown vertically.
    pub y_range: (f64, f64),
    /// Items drawn in order.
    pub items: Vec<Item>,
    /// Width and height in pixels.
    pub size: (f64, f64),
}

/// "Nice" tick positions covering `[lo, hi]` (1, 2 or 5 times a power of ten apart).
pub fn ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    if !(hi > lo) || !lo.is_finite() || !hi.is_finite() {
        return vec![];
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0].iter().map(|m| m * mag).find(|s| *s >= raw).unwrap_or(10.0 * mag);
    let start = (lo / step).ceil() as i64;
    let end = (hi / step).floor() as i64;
    (start..=end).map(|k| k as f64 * step).map(|v| if v.abs() < step * 1e-9 { 0.0 } else { v }).collect()
}

fn fmt_tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.0e}")
    } else {
        let s = format!("{v:.4}");
        let s = s.trim_end_matches('0').trim_end_matches('.').to_string();
        if s == "-0" {
            "0".into()
        } else {
            s
        }
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

impl Figure {
    /// An empty figure with the given labels and ranges, 720 × 540 px.
    pub fn new(title: &str, x_label: &str, y_label: &str, x_range: (f64, f64), y_range: (f64, f64)) -> Self {
        Figure {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_range,
            y_range,
            items: vec![],
            size: (720.0, 540.0),
        }
    }

    /// Renders to an SVG document.
    pub fn to_svg(&self) -> String {
        let (w, h) = self.size;
        let (ml, mr, mt, mb) = (72.0, 24.0, 44.0, 56.0);
        let (pw, ph) = (w - ml - mr, h - mt - mb);
        let (x0, x1) = self.x_range;
        let (y0, y1) = self.y_range;
        let sx = |x: f64| ml + (x - x0) / (x1 - x0) * pw;
        let sy = |y: f64| mt + (y1 - y) / (y1 - y0) * ph;
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="DejaVu Sans, Arial, sans-serif">"#
        );
        let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
        let _ = writeln!(
            s,
            r#"<defs><clipPath id="plot"><rect x="{ml}" y="{mt}" width="{pw}" height="{ph}"/></clipPath></defs>"#
        );
        // Grid and ticks.
        for t in ticks(x0, x1, 8) {
            let x = sx(t);
            let _ = writeln!(
                s,
                r##"<line x1="{x:.2}" y1="{mt}" x2="{x:.2}" y2="{:.2}" stroke="#e4e4e4" stroke-width="1"/>"##,
                mt + ph
            );
            let _ = writeln!(
                s,
                r##"<text x="{x:.2}" y="{:.2}" font-size="12" text-anchor="middle" fill="#333">{}</text>"##,
                mt + ph + 16.0,
                fmt_tick(t)
            );
        }
        for t in ticks(y0, y1, 7) {
            let y = sy(t);
            let _ = writeln!(
                s,
                r##"<line x1="{ml}" y1="{y:.2}" x2="{:.2}" y2="{y:.2}" stroke="#e4e4e4" stroke-width="1"/>"##,
                ml + pw
            );
            let _ = writeln!(
                s,
                r##"<text x="{:.2}" y="{:.2}" font-size="12" text-anchor="end" fill="#333">{}</text>"##,
                ml - 6.0,
                y + 4.0,
                fmt_tick(t)
            );
        }
        // Zero axes.
        if x0 < 0.0 && x1 > 0.0 {
            let x = sx(0.0);
            let _ = writeln!(
                s,
                r##"<line x1="{x:.2}" y1="{mt}" x2="{x:.2}" y2="{:.2}" stroke="#999" stroke-width="1"/>"##,
                mt + ph
            );
        }
        if y0 < 0.0 && y1 > 0.0 {
            let y = sy(0.0);
            let _ = writeln!(
                s,
                r##"<line x1="{ml}" y1="{y:.2}" x2="{:.2}" y2="{y:.2}" stroke="#999" stroke-width="1"/>"##,
                ml + pw
            );
        }
        let _ = writeln!(
            s,
            r##"<rect x="{ml}" y="{mt}" width="{pw}" height="{ph}" fill="none" stroke="#333" stroke-width="1"/>"##
        );
        let _ = writeln!(s, r#"<g clip-path="url(#plot)">"#);
        let mut legend: Vec<(String, Colour, Option<&'static str>)> = Vec::new();
        for it in &self.items {
            match it {
                Item::Line { points, style, label } => {
                    let mut d = String::new();
                    let mut pen = false;
                    for &(x, y) in points {
                        if !(x.is_finite() && y.is_finite()) {
                            pen = false;
                            continue;
                        }
                        // Keep the coordinates bounded (far-away points only set direction).
                        let (px, py) = (sx(x).clamp(-1e5, 1e5), sy(y).clamp(-1e5, 1e5));
                        let _ = write!(d, "{}{px:.2},{py:.2} ", if pen { "L" } else { "M" });
                        pen = true;
                    }
                    let dash = style.dash.map(|p| format!(r#" stroke-dasharray="{p}""#)).unwrap_or_default();
                    let _ = writeln!(
                        s,
                        r#"<path d="{}" fill="none" stroke="{}" stroke-width="{}"{dash} stroke-linejoin="round"/>"#,
                        d.trim_end(),
                        style.colour,
                        style.width
                    );
                    if let Some(l) = label {
                        legend.push((l.clone(), style.colour, style.dash));
                    }
                }
                Item::Disc { c, r, colour, label } => {
                    let rx = r / (x1 - x0) * pw;
                    let ry = r / (y1 - y0) * ph;
                    let _ = writeln!(
                        s,
                        r#"<ellipse cx="{:.2}" cy="{:.2}" rx="{rx:.2}" ry="{ry:.2}" fill="{colour}" fill-opacity="0.18" stroke="{colour}" stroke-width="1.5"/>"#,
                        sx(c.0),
                        sy(c.1)
                    );
                    if let Some(l) = label {
                        legend.push((l.clone(), colour, None));
                    }
                }
                Item::Arrow { at, dir, colour } => {
                    let (px, py) = (sx(at.0), sy(at.1));
                    let (dx, dy) = (dir.0 / (x1 - x0) * pw, -dir.1 / (y1 - y0) * ph);
                    let n = dx.hypot(dy);
                    if !(n > 0.0 && px.is_finite() && py.is_finite()) {
                        continue;
                    }
                    let (ux, uy) = (dx / n, dy / n);
                    let (l, wd) = (7.0, 3.5);
                    let (bx, by) = (px - ux * l, py - uy * l);
                    let _ = writeln!(
                        s,
                        r#"<path d="M{px:.2},{py:.2} L{:.2},{:.2} L{:.2},{:.2} Z" fill="{colour}"/>"#,
                        bx - uy * wd,
                        by + ux * wd,
                        bx + uy * wd,
                        by - ux * wd
                    );
                }
                Item::Marker { .. } => {}
            }
        }
        let _ = writeln!(s, "</g>");
        // Markers on top, not clipped (labels may sit near the edge).
        for it in &self.items {
            if let Item::Marker { at, shape, colour, label } = it {
                let (px, py) = (sx(at.0), sy(at.1));
                if !(px >= ml - 1.0 && px <= ml + pw + 1.0 && py >= mt - 1.0 && py <= mt + ph + 1.0) {
                    continue;
                }
                match shape {
                    Shape::Disc => {
                        let _ = writeln!(
                            s,
                            r#"<circle cx="{px:.2}" cy="{py:.2}" r="5" fill="{colour}" stroke="black" stroke-width="0.8"/>"#
                        );
                    }
                    Shape::Circle => {
                        let _ = writeln!(
                            s,
                            r#"<circle cx="{px:.2}" cy="{py:.2}" r="5" fill="white" stroke="{colour}" stroke-width="2"/>"#
                        );
                    }
                    Shape::Cross => {
                        let _ = writeln!(
                            s,
                            r#"<path d="M{:.2},{:.2} L{:.2},{:.2} M{:.2},{:.2} L{:.2},{:.2}" stroke="{colour}" stroke-width="2.5"/>"#,
                            px - 5.0,
                            py - 5.0,
                            px + 5.0,
                            py + 5.0,
                            px - 5.0,
                            py + 5.0,
                            px + 5.0,
                            py - 5.0
                        );
                    }
                    Shape::Square => {
                        let _ = writeln!(
                            s,
                            r#"<rect x="{:.2}" y="{:.2}" width="9" height="9" fill="{colour}" stroke="black" stroke-width="0.8"/>"#,
                            px - 4.5,
                            py - 4.5
                        );
                    }
                    Shape::Triangle => {
                        let _ = writeln!(
                            s,
                            r#"<path d="M{px:.2},{:.2} L{:.2},{:.2} L{:.2},{:.2} Z" fill="white" stroke="{colour}" stroke-width="2"/>"#,
                            py - 6.0,
                            px - 5.5,
                            py + 4.0,
                            px + 5.5,
                            py + 4.0
                        );
                    }
                }
                if let Some(l) = label {
                    // Cycle markers (discs and circles) are labelled below, ticks above.
                    let dy = if matches!(shape, Shape::Disc | Shape::Circle) { 20.0 } else { -8.0 };
                    // A label that would run past the right edge (about 6.5 px a character at
                    // this size) is set to the left of its marker instead.
                    let fits = px + 8.0 + 6.5 * l.chars().count() as f64 <= ml + pw;
                    let (tx, anchor) = if fits { (px + 8.0, "start") } else { (px - 8.0, "end") };
                    let _ = writeln!(
                        s,
                        r##"<text x="{:.2}" y="{:.2}" font-size="12" fill="#111" text-anchor="{anchor}">{}</text>"##,
                        tx,
                        py + dy,
                        esc(l)
                    );
                }
            }
        }
        // Labels.
        let _ = writeln!(
            s,
            r##"<text x="{:.2}" y="26" font-size="16" text-anchor="middle" fill="#111">{}</text>"##,
            ml + pw / 2.0,
            esc(&self.title)
        );
        let _ = writeln!(
            s,
            r##"<text x="{:.2}" y="{:.2}" font-size="13" text-anchor="middle" fill="#111">{}</text>"##,
            ml + pw / 2.0,
            h - 14.0,
            esc(&self.x_label)
        );
        let _ = writeln!(
            s,
            r##"<text x="18" y="{:.2}" font-size="13" text-anchor="middle" fill="#111" transform="rotate(-90 18 {:.2})">{}</text>"##,
            mt + ph / 2.0,
            mt + ph / 2.0,
            esc(&self.y_label)
        );
        // Legend (top right).
        if !legend.is_empty() {
            let lw = 12.0 + 7.2 * legend.iter().map(|l| l.0.chars().count()).max().unwrap_or(0) as f64 + 40.0;
            let lx = ml + pw - lw - 8.0;
            let ly = mt + 8.0;
            let _ = writeln!(
                s,
                r##"<rect x="{lx:.2}" y="{ly:.2}" width="{lw:.2}" height="{:.2}" fill="white" fill-opacity="0.9" stroke="#bbb"/>"##,
                8.0 + 18.0 * legend.len() as f64
            );
            for (i, (l, c, dash)) in legend.iter().enumerate() {
                let y = ly + 16.0 + 18.0 * i as f64;
                let d = dash.map(|p| format!(r#" stroke-dasharray="{p}""#)).unwrap_or_default();
                let _ = writeln!(
                    s,
                    r#"<line x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" stroke="{c}" stroke-width="2.5"{d}/>"#,
                    lx + 8.0,
                    y - 4.0,
                    lx + 36.0,
                    y - 4.0
                );
                let _ = writeln!(
                    s,
                    r##"<text x="{:.2}" y="{y:.2}" font-size="12" fill="#111">{}</text>"##,
                    lx + 42.0,
                    esc(l)
                );
            }
        }
        s.push_str("</svg>\n");
        s
    }
}
