//! `lure portrait`: phase-plane analysis of a planar system.

use crate::error::{Error, Result};
use crate::io::SystemFile;
use crate::report::Figure;
use lure_lti::Complex64;
#[cfg(feature = "serde")]
use lure_phaseplane::Equilibrium;
use lure_phaseplane::{
    forced_portrait, portrait as run_portrait, Equilibria, ForcedOptions, ForcedPortrait, ForcedStability, Kind,
    Nature, Portrait, PortraitOptions, Window,
};
use std::fmt;

/// `v` with 10 significant digits (fixed notation between 1e-4 and 1e7), negative zero as 0.
fn sig(v: f64) -> String {
    let v = v + 0.0;
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if (1e-4..1e7).contains(&a) {
        let d = (9 - a.log10().floor() as i32).max(0) as usize;
        let s = format!("{v:.d$}");
        if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
            "0".into()
        } else {
            s
        }
    } else {
        format!("{v:.9e}")
    }
}

/// A coordinate to 10 significant digits of the window's side `side`.
fn coord(v: f64, side: f64) -> String {
    let d = (9 - side.log10().floor() as i32).clamp(0, 30) as usize;
    let v = if v.abs() < 0.5 * 10f64.powi(-(d as i32)) { 0.0 } else { v + 0.0 };
    format!("{v:.d$}")
}

fn point(x: [f64; 2], w: &Window) -> String {
    let l = w.sides();
    format!("({}, {})", coord(x[0], l[0]), coord(x[1], l[1]))
}

fn eigen(z: Complex64) -> String {
    if z.im == 0.0 {
        sig(z.re)
    } else if z.im > 0.0 {
        format!("{} + {}j", sig(z.re), sig(z.im))
    } else {
        format!("{} - {}j", sig(z.re), sig(-z.im))
    }
}

#[cfg(feature = "serde")]
fn pair(a: f64, b: f64, what: &str) -> Result<serde_json::Value> {
    use crate::report::json::num;
    use serde_json::Value;
    Ok(Value::Array(vec![num(a, what)?, num(b, what)?]))
}

#[cfg(feature = "serde")]
fn eig_list(l: &[Complex64; 2]) -> Result<serde_json::Value> {
    use crate::report::json::complex;
    use serde_json::Value;
    Ok(Value::Array(vec![complex(l[0], "an eigenvalue")?, complex(l[1], "an eigenvalue")?]))
}

/// What the linearisation says at an equilibrium: `decides`, `inconclusive`, `not_applicable`.
#[cfg(feature = "serde")]
fn linearisation(e: &Equilibrium) -> &'static str {
    match (&e.nature, e.kind.is_hyperbolic()) {
        (Nature::Smooth, true) => "decides",
        (Nature::Smooth, false) => "inconclusive",
        _ => "not_applicable",
    }
}

/// Largest number of trajectories: every trajectory is kept (about 40 KB each) for the figure;
/// at this number a portrait takes about 2 s and 200 MB.
pub const MAX_TRAJECTORIES: usize = 4000;

/// Refuses more than [`MAX_TRAJECTORIES`] trajectories (naming `--trajectories`).
///
/// # Errors
/// Too many trajectories.
pub fn check_trajectories(trajectories: usize) -> Result<()> {
    if trajectories > MAX_TRAJECTORIES {
        return Err(Error::input(format!(
            "--trajectories must be at most {MAX_TRAJECTORIES} (got {trajectories}): each trajectory is kept for the figure"
        )));
    }
    Ok(())
}

/// The phase portrait of a system file: equilibria and their kinds, limit cycles, families of
/// closed orbits, trajectories.
#[derive(Debug, Clone)]
pub struct PortraitReport {
    /// $\dot x_1$ as written.
    pub x1: String,
    /// $\dot x_2$ as written.
    pub x2: String,
    /// The window.
    pub window: Window,
    /// The system's switching functions (as text), indexed by the Filippov equilibria.
    pub switching: Vec<String>,
    /// The portrait (for a periodically forced system: empty lists, the window and the forcing
    /// period as the time scale; the analysis is in `forced`).
    pub portrait: Portrait,
    /// For a periodically forced system (a file with `[forcing]`): its periodic orbits of
    /// period $k \cdot 2\pi/\omega$ and the Poincaré section.
    pub forced: Option<ForcedPortrait>,
    /// The options of the forced analysis (with `forced`).
    pub forced_options: ForcedOptions,
}

/// What the list of forced orbits is, and is not.
const FORCED_COMPLETENESS: &str = "the periodic orbits listed are those Newton's method reached from the seeds (a grid of the window and the attractors of the long simulations), each checked; other orbits, unstable ones especially, may exist";

/// Why the autonomous part of a forced file's report is empty.
const FORCED_NOTE: &str = "a periodically forced system has no equilibria or limit cycles of an autonomous field: its periodic orbits are the fixed points of the stroboscopic map P(x) = x(T) from t = 0 and of its powers P^k";

/// The portrait of a system file with `trajectories` trajectories.
///
/// # Errors
/// Too many trajectories, a field that is not finite on the window, or a failed computation.
pub fn portrait(file: &SystemFile, trajectories: usize) -> Result<PortraitReport> {
    check_trajectories(trajectories)?;
    let switching: Vec<String> = file.system.switching_functions().iter().map(|f| f.to_string()).collect();
    if let Some(forcing) = file.forcing {
        let fo = ForcedOptions { max_k: forcing.periods, ..Default::default() };
        let fp = forced_portrait(&file.system, forcing.frequency, &file.window, &fo).map_err(|e| match e {
            lure_phaseplane::PhaseError::NotFinite { .. } | lure_phaseplane::PhaseError::Invalid { .. } => {
                Error::input(e)
            }
            other => Error::internal(other),
        })?;
        let empty = Portrait {
            window: file.window,
            equilibria: Equilibria::default(),
            time_scale: fp.period,
            separatrices: Vec::new(),
            trajectories: Vec::new(),
            nullclines: [Vec::new(), Vec::new()],
            limit_cycles: Vec::new(),
            families: Vec::new(),
            unverified_orbits: Vec::new(),
        };
        return Ok(PortraitReport {
            x1: file.x1.clone(),
            x2: file.x2.clone(),
            window: file.window,
            switching,
            portrait: empty,
            forced: Some(fp),
            forced_options: fo,
        });
    }
    let opts = PortraitOptions { trajectories, ..Default::default() };
    let p = run_portrait(&file.system, &file.window, &opts).map_err(|e| match e {
        lure_phaseplane::PhaseError::NotFinite { .. } => Error::input(e),
        other => Error::internal(other),
    })?;
    Ok(PortraitReport {
        x1: file.x1.clone(),
        x2: file.x2.clone(),
        window: file.window,
        switching,
        portrait: p,
        forced: None,
        forced_options: ForcedOptions::default(),
    })
}

impl PortraitReport {
    /// The portrait figure.
    pub fn figure(&self) -> Figure {
        match &self.forced {
            Some(fp) => Figure::new("portrait.svg", &lure_plot::poincare_section(fp)),
            None => Figure::new("portrait.svg", &lure_plot::phase_portrait(&self.portrait)),
        }
    }

    /// The JSON of the forced analysis: `forcing`, `forced_orbits`, `poincare_section`, `notes`.
    #[cfg(feature = "serde")]
    fn forced_json(&self, fp: &ForcedPortrait) -> Result<Vec<(&'static str, serde_json::Value)>> {
        use crate::report::json::{complex, num, obj};
        use serde_json::Value;
        let orbits = fp
            .orbits
            .iter()
            .map(|o| {
                Ok(obj(vec![
                    ("k", Value::from(o.k)),
                    ("period", num(o.period, "a period")?),
                    (
                        "points",
                        Value::Array(
                            o.points.iter().map(|q| pair(q[0], q[1], "a section point")).collect::<Result<_>>()?,
                        ),
                    ),
                    (
                        "multipliers",
                        Value::Array(vec![
                            complex(o.multipliers[0], "a multiplier")?,
                            complex(o.multipliers[1], "a multiplier")?,
                        ]),
                    ),
                    ("multiplier_moduli", pair(o.multipliers[0].norm(), o.multipliers[1].norm(), "a multiplier")?),
                    ("multiplier_error", num(o.multiplier_error, "a multiplier error")?),
                    ("stability", Value::from(o.stability.name())),
                    ("stable", Value::Bool(o.stability == ForcedStability::Stable)),
                    ("amplitude", pair(o.amplitude[0], o.amplitude[1], "an amplitude")?),
                    ("residual", num(o.residual, "a residual")?),
                    ("det_m_minus_i", num(o.det_m_minus_i, "a determinant")?),
                    ("isolated", Value::Bool(o.isolated)),
                ]))
            })
            .collect::<Result<Vec<_>>>()?;
        let fo = &self.forced_options;
        Ok(vec![
            (
                "forcing",
                obj(vec![
                    ("frequency", num(fp.omega, "a frequency")?),
                    ("period", num(fp.period, "a period")?),
                    ("periods", Value::from(fo.max_k)),
                ]),
            ),
            ("forced_orbits", Value::Array(orbits)),
            (
                "poincare_section",
                obj(vec![
                    ("simulations", Value::from(fo.simulation_grid * fo.simulation_grid)),
                    ("transient_periods", Value::from(fo.transient_periods)),
                    ("points_per_simulation", Value::from(fo.section_periods)),
                    ("escaped", Value::from(fp.escaped)),
                    ("seeds", Value::from(fp.seeds)),
                    ("refused", Value::from(fp.refused)),
                ]),
            ),
            ("notes", Value::Array(vec![Value::from(FORCED_NOTE), Value::from(FORCED_COMPLETENESS)])),
        ])
    }

    /// The JSON object of `lure portrait --json`.
    ///
    /// # Errors
    /// A non-finite number (an internal failure).
    #[cfg(feature = "serde")]
    pub fn to_json(&self) -> Result<serde_json::Value> {
        use crate::report::json::{num, obj};
        use serde_json::Value;
        let (p, switching) = (&self.portrait, &self.switching);
        let eq = p
            .equilibria
            .points
            .iter()
            .map(|e| {
                let mut pairs = vec![
                    ("x", pair(e.x[0], e.x[1], "an equilibrium")?),
                    (
                        "eigenvalues",
                        if e.nature == Nature::Smooth { eig_list(&e.eigenvalues)? } else { Value::Array(vec![]) },
                    ),
                    ("kind", Value::from(e.kind.name())),
                    ("residual", num(e.residual, "a residual")?),
                    ("nature", Value::from(e.nature.name())),
                    ("linearisation", Value::from(linearisation(e))),
                    ("filippov", Value::Bool(matches!(e.nature, Nature::Filippov { .. }))),
                ];
                match &e.nature {
                    Nature::Smooth => {
                        pairs.push((
                            "eigenvalue_tolerance",
                            pair(e.eigenvalue_tolerance[0], e.eigenvalue_tolerance[1], "a tolerance")?,
                        ));
                        pairs.push(("zero_tolerance", pair(e.zero_tolerance[0], e.zero_tolerance[1], "a tolerance")?));
                    }
                    Nature::Nonsmooth { one_sided } => {
                        pairs.push((
                            "one_sided_eigenvalues",
                            Value::Array(one_sided.iter().map(eig_list).collect::<Result<Vec<_>>>()?),
                        ));
                    }
                    Nature::Filippov { switching: k, sliding } => {
                        pairs.push((
                            "switching",
                            Value::Array(
                                k.iter().map(|&i| Value::from(switching.get(i).cloned().unwrap_or_default())).collect(),
                            ),
                        ));
                        pairs.push(("sliding", Value::from(sliding.name())));
                    }
                }
                Ok(obj(pairs))
            })
            .collect::<Result<Vec<_>>>()?;
        let polyline = |c: &Vec<[f64; 2]>| -> Result<Value> {
            c.iter().map(|q| pair(q[0], q[1], "a curve point")).collect::<Result<Vec<_>>>().map(Value::Array)
        };
        let mut curves = Vec::new();
        let mut natures = Vec::new();
        for c in &p.equilibria.curves {
            curves.push(polyline(c)?);
            natures.push(Value::from("smooth"));
        }
        for c in &p.equilibria.filippov_curves {
            curves.push(polyline(c)?);
            natures.push(Value::from("filippov"));
        }
        let cycles = p
            .limit_cycles
            .iter()
            .map(|c| {
                Ok(obj(vec![
                    ("period", num(c.period, "a period")?),
                    ("stable", Value::Bool(c.stable)),
                    ("amplitude", pair(c.amplitude[0], c.amplitude[1], "an amplitude")?),
                    ("multiplier", num(c.multiplier, "a multiplier")?),
                    ("log_multiplier", num(c.log_multiplier, "a multiplier")?),
                    ("log_multiplier_error", num(c.log_multiplier_error, "a multiplier error")?),
                ]))
            })
            .collect::<Result<Vec<_>>>()?;
        let families = p
            .families
            .iter()
            .map(|f| {
                Ok(obj(vec![
                    (
                        "centre",
                        match f.centre {
                            Some(c) => pair(c[0], c[1], "a centre")?,
                            None => Value::Null,
                        },
                    ),
                    ("period_range", pair(f.period_range[0], f.period_range[1], "a period")?),
                    (
                        "amplitude_range",
                        Value::Array(vec![
                            pair(f.amplitude_range[0][0], f.amplitude_range[0][1], "an amplitude")?,
                            pair(f.amplitude_range[1][0], f.amplitude_range[1][1], "an amplitude")?,
                        ]),
                    ),
                    ("orbits", Value::from(f.orbits.len())),
                    (
                        "encloses",
                        Value::Array(
                            f.encloses.iter().map(|q| pair(q[0], q[1], "an equilibrium")).collect::<Result<_>>()?,
                        ),
                    ),
                ]))
            })
            .collect::<Result<Vec<_>>>()?;
        let unverified = p
            .unverified_orbits
            .iter()
            .map(|u| {
                Ok(obj(vec![
                    ("period", num(u.period, "a period")?),
                    ("amplitude", pair(u.amplitude[0], u.amplitude[1], "an amplitude")?),
                    ("log_multiplier", num(u.log_multiplier[0], "a multiplier")?),
                    ("log_multiplier_error", num(u.log_multiplier[1], "a multiplier error")?),
                    ("reason", Value::from(u.reason)),
                ]))
            })
            .collect::<Result<Vec<_>>>()?;
        let mut pairs = vec![
            ("equilibria", Value::Array(eq)),
            ("equilibrium_curves", Value::Array(curves)),
            ("equilibrium_curve_natures", Value::Array(natures)),
            ("limit_cycles", Value::Array(cycles)),
            ("closed_orbit_families", Value::Array(families)),
            ("unverified_orbits", Value::Array(unverified)),
            ("field_vanishes", Value::Bool(p.equilibria.field_vanishes)),
            ("time_scale", num(p.time_scale, "the time scale")?),
        ];
        if let Some(fp) = &self.forced {
            pairs.extend(self.forced_json(fp)?);
        }
        Ok(obj(pairs))
    }
}

impl fmt::Display for PortraitReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        macro_rules! writeln {
            ($($t:tt)*) => { std::writeln!($($t)*)? };
        }
        let (p, switching, w) = (&self.portrait, &self.switching, self.window);
        let sf = self;
        if let Some(fp) = &self.forced {
            return self.fmt_forced(f, fp);
        }
        writeln!(
            f,
            "Phase portrait of x1' = {}, x2' = {} on [{}, {}] x [{}, {}]",
            sf.x1, sf.x2, w.x1[0], w.x1[1], w.x2[0], w.x2[1]
        );
        let eqs = &p.equilibria;
        if eqs.field_vanishes {
            writeln!(f, "  the field vanishes on the whole window: every point is an equilibrium");
        } else if eqs.points.is_empty() && eqs.curves.is_empty() && eqs.filippov_curves.is_empty() {
            writeln!(f, "  no equilibrium in the window");
        }
        for e in &eqs.points {
            let around = p.families.iter().any(|f| f.centre == Some(e.x));
            let family = if around { "; surrounded by a family of closed orbits" } else { "" };
            match &e.nature {
                Nature::Smooth => {
                    let note = match e.kind {
                        Kind::Centre => format!(" (linearisation inconclusive{family})"),
                        Kind::Degenerate => format!(
                            " (zero eigenvalue to within {}: linearisation inconclusive{family})",
                            sig(e.zero_tolerance[0].max(e.zero_tolerance[1]))
                        ),
                        _ => String::new(),
                    };
                    writeln!(
                        f,
                        "  equilibrium {}: {}{note}, eigenvalues {}, {}",
                        point(e.x, &w),
                        e.kind.name().replace('_', " "),
                        eigen(e.eigenvalues[0]),
                        eigen(e.eigenvalues[1])
                    );
                }
                Nature::Nonsmooth { one_sided } => {
                    let sides: Vec<String> =
                        one_sided.iter().map(|l| format!("{}, {}", eigen(l[0]), eigen(l[1]))).collect();
                    writeln!(f,
                    "  equilibrium {}: degenerate (on a kink: the field is not differentiable there, linearisation does not apply{family}), one-sided eigenvalues {}",
                    point(e.x, &w),
                    sides.join(" | ")
                );
                }
                Nature::Filippov { switching: k, sliding } => {
                    let curves: Vec<String> =
                        k.iter().map(|&i| format!("{} = 0", switching.get(i).cloned().unwrap_or_default())).collect();
                    let how = match sliding {
                        lure_phaseplane::Sliding::Attracting => "a pseudo-equilibrium of attracting sliding motion",
                        lure_phaseplane::Sliding::Repelling => "a pseudo-equilibrium of repelling sliding motion",
                        lure_phaseplane::Sliding::Tangent => "both one-sided fields tangent to the curve and opposite",
                        lure_phaseplane::Sliding::Boundary => "a one-sided field vanishes there",
                        lure_phaseplane::Sliding::Intersection => "switching curves meet there",
                    };
                    writeln!(f,
                    "  equilibrium {}: Filippov equilibrium on {} ({how}); the field is discontinuous there, linearisation does not apply{family}",
                    point(e.x, &w),
                    curves.join(" and ")
                );
                }
            }
        }
        for (c, what) in eqs
            .curves
            .iter()
            .map(|c| (c, "a curve of equilibria"))
            .chain(eqs.filippov_curves.iter().map(|c| (c, "a curve of Filippov equilibria (on a switching curve)")))
        {
            writeln!(
                f,
                "  {what} through {} points from {} to {}",
                c.len(),
                point(c[0], &w),
                point(c[c.len() - 1], &w)
            );
        }
        for c in &p.limit_cycles {
            let l = w.sides();
            writeln!(
                f,
                "  limit cycle: period {} s, {} (Floquet multiplier {}), half-ranges x1 {}, x2 {}",
                sig(c.period),
                if c.stable { "stable" } else { "unstable" },
                sig(c.multiplier),
                coord(c.amplitude[0], l[0]),
                coord(c.amplitude[1], l[1])
            );
        }
        for fam in &p.families {
            let l = w.sides();
            let around = match fam.centre {
                Some(c) => format!("around {}", point(c, &w)),
                None => format!("around {} equilibria", fam.encloses.len()),
            };
            writeln!(f,
            "  closed orbits {around}: a family (a continuum of closed orbits, Floquet multiplier 1: not limit cycles), {} verified, periods {} to {} s, half-ranges x1 {} to {}, x2 {} to {}",
            fam.orbits.len(),
            sig(fam.period_range[0]),
            sig(fam.period_range[1]),
            coord(fam.amplitude_range[0][0], l[0]),
            coord(fam.amplitude_range[1][0], l[0]),
            coord(fam.amplitude_range[0][1], l[1]),
            coord(fam.amplitude_range[1][1], l[1])
        );
        }
        for u in &p.unverified_orbits {
            let l = w.sides();
            writeln!(
                f,
                "  closed orbit with period {} s, half-ranges x1 {}, x2 {}: no verdict ({})",
                sig(u.period),
                coord(u.amplitude[0], l[0]),
                coord(u.amplitude[1], l[1]),
                u.reason
            );
        }
        writeln!(f, "  {} trajectories, {} separatrix branches", p.trajectories.len(), p.separatrices.len());
        Ok(())
    }
}

/// `k` times the forcing period, as `T`, `2T`, ...
fn k_t(k: usize) -> String {
    if k == 1 {
        "T".into()
    } else {
        format!("{k}T")
    }
}

impl PortraitReport {
    fn fmt_forced(&self, f: &mut fmt::Formatter<'_>, fp: &ForcedPortrait) -> fmt::Result {
        let w = self.window;
        let l = w.sides();
        let fo = &self.forced_options;
        writeln!(
            f,
            "Periodically forced system x1' = {}, x2' = {} on [{}, {}] x [{}, {}]",
            self.x1, self.x2, w.x1[0], w.x1[1], w.x2[0], w.x2[1]
        )?;
        writeln!(
            f,
            "  forcing: omega = {} rad/s, period T = 2*pi/omega = {} s (taken as stated; f(t + T, x) = f(t, x) checked on samples)",
            sig(fp.omega),
            sig(fp.period)
        )?;
        writeln!(f, "  {FORCED_NOTE}")?;
        let ks: Vec<String> = (1..=fo.max_k).map(k_t).collect();
        if fp.orbits.is_empty() {
            writeln!(f, "  no periodic orbit of period {} found in the window", ks.join(", "))?;
        }
        for o in &fp.orbits {
            let verdict = match o.stability {
                ForcedStability::Undecided => format!(
                    "no stability verdict (a multiplier on the unit circle to within {})",
                    sig(o.multiplier_error * 10.0)
                ),
                s => s.name().to_string(),
            };
            let pts: Vec<String> = o.points.iter().map(|q| point(*q, &w)).collect();
            writeln!(
                f,
                "  periodic orbit of period {} = {} s: {verdict}, Floquet multipliers {}, {} (moduli {}, {}; error {}), half-ranges x1 {}, x2 {}",
                k_t(o.k),
                sig(o.period),
                eigen(o.multipliers[0]),
                eigen(o.multipliers[1]),
                sig(o.multipliers[0].norm()),
                sig(o.multipliers[1].norm()),
                sig(o.multiplier_error),
                coord(o.amplitude[0], l[0]),
                coord(o.amplitude[1], l[1])
            )?;
            let iso = if o.isolated {
                format!("det(M - I) = {}", sig(o.det_m_minus_i))
            } else {
                format!("not isolated: det(M - I) = {} (a multiplier at +1)", sig(o.det_m_minus_i))
            };
            writeln!(
                f,
                "    on the section t = 0 mod T: {}; residual |P^{}(x) - x| = {}, {iso}",
                pts.join(", "),
                o.k,
                sig(o.residual)
            )?;
        }
        writeln!(
            f,
            "  Poincaré section: {} long simulations ({} transient periods, then {} points each), {} left the window; {} shots (seeds x k), {} refused or unconverged",
            fo.simulation_grid * fo.simulation_grid,
            fo.transient_periods,
            fo.section_periods,
            fp.escaped,
            fp.seeds,
            fp.refused
        )?;
        writeln!(f, "  {FORCED_COMPLETENESS}")?;
        Ok(())
    }
}
