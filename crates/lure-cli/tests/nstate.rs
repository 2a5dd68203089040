//! `lure equilibria` and `lure linearise` through the binary, against closed forms, hand
//! linearisations and mpmath values; every refusal is exit 2 with one line naming the field.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use approx::assert_relative_eq;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn lure(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lure")).args(args).current_dir(root()).output().unwrap()
}

fn json(args: &[&str]) -> Value {
    let mut a = args.to_vec();
    a.push("--json");
    let out = lure(&a);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// A temporary system file with `text`, unique per test.
fn file(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("lure-nstate-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

fn f64s(v: &Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

fn matrix(v: &Value) -> Vec<Vec<f64>> {
    v.as_array().unwrap().iter().map(f64s).collect()
}

/// Eigenvalues as (re, im), sorted by real part then imaginary part.
fn eigs(v: &Value) -> Vec<(f64, f64)> {
    let mut e: Vec<(f64, f64)> =
        v.as_array().unwrap().iter().map(|z| (z["re"].as_f64().unwrap(), z["im"].as_f64().unwrap())).collect();
    e.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.total_cmp(&q.1)));
    e
}

fn assert_eigs(got: &Value, want: &[(f64, f64)], tol: f64) {
    let g = eigs(got);
    assert_eq!(g.len(), want.len(), "{g:?}");
    for (a, b) in g.iter().zip(want) {
        let scale = 1.0 + b.0.hypot(b.1);
        assert!((a.0 - b.0).hypot(a.1 - b.1) <= tol * scale, "{g:?} vs {want:?}");
    }
}

/// Lorenz, sigma = 10, rho = 28, beta = 8/3 (examples/lorenz.toml). References: the
/// equilibria in closed form, (0, 0, 0) and (±sqrt(beta(rho-1)), ±sqrt(beta(rho-1)), rho-1);
/// at the origin the Jacobian is block diagonal, [[-sigma, sigma], [rho, -1]] and -beta, so the
/// eigenvalues are -beta and the roots of l^2 + 11 l - 270 = 0, (-11 ± sqrt(1201))/2; at C±
/// the roots of l^3 + (sigma+beta+1) l^2 + beta(sigma+rho) l + 2 sigma beta (rho-1) = 0 from
/// mpmath.polyroots at 30 digits: -13.8545779145960377, 0.0939556239646855146 ± 10.1945052209278496 i.
#[test]
fn lorenz_equilibria_match_the_closed_form() {
    let r = json(&["equilibria", "examples/lorenz.toml"]);
    assert_eq!(r["complete"], Value::Bool(true));
    let eq = r["equilibria"].as_array().unwrap();
    assert_eq!(eq.len(), 3);
    let beta = 8.0f64 / 3.0;
    let q = (beta * 27.0).sqrt();
    let want = [[-q, -q, 27.0], [0.0, 0.0, 0.0], [q, q, 27.0]];
    for (e, w) in eq.iter().zip(&want) {
        let x = f64s(&e["x"]);
        for i in 0..3 {
            assert!(approx::abs_diff_eq!(x[i], w[i], epsilon = 1e-12 * (1.0 + w[i].abs())), "{x:?} vs {w:?}");
        }
    }
    let d = 1201f64.sqrt();
    assert_eigs(&eq[1]["eigenvalues"], &[((-11.0 - d) / 2.0, 0.0), (-beta, 0.0), ((-11.0 + d) / 2.0, 0.0)], 1e-12);
    assert_eq!(eq[1]["kind"], "saddle");
    assert_eq!(eq[1]["unstable_dimension"], 1);
    let cubic = [
        (-13.854_577_914_596_038, 0.0),
        (0.093_955_623_964_685_51, -10.194_505_220_927_85),
        (0.093_955_623_964_685_51, 10.194_505_220_927_85),
    ];
    for e in [&eq[0], &eq[2]] {
        assert_eigs(&e["eigenvalues"], &cubic, 1e-12);
        assert_eq!(e["kind"], "saddle");
        assert_eq!(e["unstable_dimension"], 2);
    }
}

/// Lorenz below the pitchfork, rho = 0.5, sigma = 3 (time rescaled: sigma is no longer 10):
/// only the origin, stable, with eigenvalues -beta and the roots of
/// l^2 + (sigma + 1) l - sigma (rho - 1) = l^2 + 4 l + 1.5, i.e. -2 ± sqrt(2.5).
#[test]
fn lorenz_below_the_pitchfork_has_one_stable_equilibrium() {
    let p = file(
        "lorenz-low",
        "[system]\nx1 = \"sigma*(x2 - x1)\"\nx2 = \"x1*(rho - x3) - x2\"\nx3 = \"x1*x2 - beta*x3\"\n\
         [parameters]\nsigma = 3\nrho = 0.5\nbeta = 0.25\n[window]\nx1 = [-7, 9]\nx2 = [-7, 9]\nx3 = [-5, 11]\n",
    );
    let r = json(&["equilibria", p.to_str().unwrap()]);
    assert_eq!(r["complete"], Value::Bool(true));
    let eq = r["equilibria"].as_array().unwrap();
    assert_eq!(eq.len(), 1);
    assert!(f64s(&eq[0]["x"]).iter().all(|v| v.abs() < 1e-12));
    let s = 2.5f64.sqrt();
    assert_eigs(&eq[0]["eigenvalues"], &[(-2.0 - s, 0.0), (-2.0 + s, 0.0), (-0.25, 0.0)], 1e-12);
    assert_eq!(eq[0]["kind"], "stable");
    assert_eq!(eq[0]["unstable_dimension"], 0);
}

/// The planar damped pendulum (examples/example1-pendulum.toml, x2' = -x2 - 10 sin x1) read as
/// an n-state file: equilibria (k pi, 0), k = -2..2; at even k the roots of l^2 + l + 10
/// (-1/2 ± i sqrt(39)/2, stable), at odd k of l^2 + l - 10 ((-1 ± sqrt(41))/2, saddles).
#[test]
fn planar_file_equilibria_are_the_pendulum_closed_form() {
    let r = json(&["equilibria", "examples/example1-pendulum.toml"]);
    assert_eq!(r["complete"], Value::Bool(true));
    let eq = r["equilibria"].as_array().unwrap();
    assert_eq!(eq.len(), 5);
    for (k, e) in (-2i32..=2).zip(eq) {
        let x = f64s(&e["x"]);
        assert!((x[0] - f64::from(k) * std::f64::consts::PI).abs() < 1e-13 && x[1].abs() < 1e-13, "{x:?}");
        if k % 2 == 0 {
            let w = 39f64.sqrt() / 2.0;
            assert_eigs(&e["eigenvalues"], &[(-0.5, -w), (-0.5, w)], 1e-12);
            assert_eq!(e["kind"], "stable");
        } else {
            let s = 41f64.sqrt();
            assert_eigs(&e["eigenvalues"], &[((-1.0 - s) / 2.0, 0.0), ((-1.0 + s) / 2.0, 0.0)], 1e-12);
            assert_eq!((e["kind"].as_str(), e["unstable_dimension"].as_u64()), (Some("saddle"), Some(1)));
        }
    }
}

/// The cart-pendulum of examples/cart-pendulum.toml (M = 1, m = 0.1, l = 0.5, g = 9.81).
/// Derivation by hand. Lagrange's equations for cart position x, pole angle theta from upright:
///   (M + m) x'' + m l theta'' cos(theta) - m l theta'^2 sin(theta) = u
///   x'' cos(theta) + l theta'' - g sin(theta) = 0.
/// At theta = 0, theta' = 0, u = 0, to first order (sin theta = theta, cos theta = 1, the
/// squares dropped): (M + m) x'' + m l theta'' = u and x'' + l theta'' = g theta. Subtracting,
/// M x'' = u - m g theta, so x'' = (u - m g theta)/M, and l theta'' = g theta - x'' gives
/// theta'' = ((M + m) g theta - u)/(M l). Hence with x = (x, x', theta, theta'):
///   A = [[0, 1, 0, 0], [0, 0, -m g/M, 0], [0, 0, 0, 1], [0, 0, (M + m) g/(M l), 0]]
///   B = [0, 1/M, 0, -1/(M l)]^T,
/// C = [[1, 0, 0, 0], [0, 0, 1, 0]] for y = (x, theta), D = 0; eigenvalues 0, 0,
/// ±sqrt((M + m) g/(M l)). Controllable: det[B, AB, A^2B, A^3B] = g^2/(M^4 l^4)·... != 0
/// (computed below from the hand matrices, independently of lure).
/// At the hanging position theta = pi (cos = -1, sin theta = -(theta - pi)):
///   A[1][2] = -m g/M, A[3][2] = -(M + m) g/(M l), B = [0, 1/M, 0, 1/(M l)]^T.
#[test]
fn cart_pendulum_linearisation_matches_the_hand_derivation() {
    let (mc, mp, l, g) = (1.0f64, 0.1f64, 0.5f64, 9.81f64);
    let r = json(&["linearise", "examples/cart-pendulum.toml", "--at", "x1=0,x2=0,x3=0,x4=0"]);
    let a = matrix(&r["a"]);
    let want_a = [
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, -mp * g / mc, 0.0],
        [0.0, 0.0, 0.0, 1.0],
        [0.0, 0.0, (mc + mp) * g / (mc * l), 0.0],
    ];
    for i in 0..4 {
        for j in 0..4 {
            assert!(
                approx::abs_diff_eq!(a[i][j], want_a[i][j], epsilon = 1e-14 * (1.0 + want_a[i][j].abs())),
                "A = {a:?}"
            );
        }
    }
    let b = matrix(&r["b"]);
    let want_b = [0.0, 1.0 / mc, 0.0, -1.0 / (mc * l)];
    for i in 0..4 {
        assert_eq!(b[i].len(), 1);
        assert!(approx::abs_diff_eq!(b[i][0], want_b[i], epsilon = 1e-15), "B = {b:?}");
    }
    assert_eq!(matrix(&r["c"]), vec![vec![1.0, 0.0, 0.0, 0.0], vec![0.0, 0.0, 1.0, 0.0]]);
    assert_eq!(matrix(&r["d"]), vec![vec![0.0], vec![0.0]]);
    let w = ((mc + mp) * g / (mc * l)).sqrt();
    let e = eigs(&r["eigenvalues"]);
    assert_relative_eq!(e[0].0, -w, max_relative = 1e-12);
    assert_relative_eq!(e[3].0, w, max_relative = 1e-12);
    assert!(e[1].0.hypot(e[1].1) < 1e-7 && e[2].0.hypot(e[2].1) < 1e-7, "{e:?}");
    // The controllability matrix of the hand (A, B): [B, AB, A^2B, A^3B] with
    // b2 = 1/M, b4 = -1/(M l), a23 = -m g/M, a43 = (M + m) g/(M l):
    // columns (0, b2, 0, b4), (b2, 0, b4, 0), (0, a23 b4, 0, a43 b4), (a23 b4, 0, a43 b4, 0);
    // its determinant is (b2 a43 b4 - b4 a23 b4)^2 = b4^2 (b2 a43 - a23 b4)^2, nonzero.
    let (b2, b4, a23, a43) = (1.0 / mc, -1.0 / (mc * l), -mp * g / mc, (mc + mp) * g / (mc * l));
    assert!((b4 * b4 * (b2 * a43 - a23 * b4).powi(2)).abs() > 1.0);
    assert_eq!(r["controllable"], Value::Bool(true));
    assert_eq!(r["observable"], Value::Bool(true));
    assert_eq!(r["is_equilibrium"], Value::Bool(true));
    assert_eq!(r["transfer_function"], Value::Null, "two outputs: no SISO transfer function");

    let pi = std::f64::consts::PI.to_string();
    let down = json(&["linearise", "examples/cart-pendulum.toml", "--at", &format!("x1=0.5,x2=0,x3={pi},x4=0")]);
    let a = matrix(&down["a"]);
    assert_relative_eq!(a[1][2], -mp * g / mc, max_relative = 1e-12);
    assert_relative_eq!(a[3][2], -(mc + mp) * g / (mc * l), max_relative = 1e-12);
    assert_relative_eq!(matrix(&down["b"])[3][0], 1.0 / (mc * l), max_relative = 1e-12);
    // Hanging: eigenvalues 0, 0, ±i sqrt((M + m) g/(M l)).
    let e = eigs(&down["eigenvalues"]);
    assert!(e.iter().all(|z| z.0.abs() < 1e-7), "{e:?}");
    assert_relative_eq!(e[3].1.abs().max(e[0].1.abs()), w, max_relative = 1e-12);
}

/// The tank a h' = u - k sqrt(h) (examples/tank-level.toml, a = 2, k = 0.5). By hand:
/// A = -k/(2 a sqrt(h)), B = 1/a; the equilibrium level for inflow u is (u/k)^2. At h = 4
/// with u1 = 1 (an input away from the nominal 0.5): A = -0.0625, B = 0.5, an equilibrium,
/// G(s) = 0.5/(s + 0.0625). At h = 4 with the nominal inflow: not an equilibrium (h' = -0.25).
#[test]
fn tank_level_linearisation_and_equilibrium() {
    let r = json(&["equilibria", "examples/tank-level.toml"]);
    assert_eq!(r["complete"], Value::Bool(true));
    let eq = r["equilibria"].as_array().unwrap();
    assert_eq!(eq.len(), 1);
    assert_relative_eq!(f64s(&eq[0]["x"])[0], 1.0, max_relative = 1e-14);
    assert_eigs(&eq[0]["eigenvalues"], &[(-0.125, 0.0)], 1e-14);
    assert_eq!(eq[0]["kind"], "stable");

    let l = json(&["linearise", "examples/tank-level.toml", "--at", "x1=4,u1=1"]);
    assert_relative_eq!(matrix(&l["a"])[0][0], -0.0625, max_relative = 1e-15);
    assert_relative_eq!(matrix(&l["b"])[0][0], 0.5, max_relative = 1e-15);
    assert_eq!(l["is_equilibrium"], Value::Bool(true));
    assert_eq!(f64s(&l["u"]), vec![1.0]);
    let tf = &l["transfer_function"];
    let (num, den) = (f64s(&tf["num"]), f64s(&tf["den"]));
    assert_eq!(den.len(), 2);
    assert_relative_eq!(num[num.len() - 1] / den[0], 0.5, max_relative = 1e-14);
    assert_relative_eq!(den[1] / den[0], 0.0625, max_relative = 1e-14);

    let off = json(&["linearise", "examples/tank-level.toml", "--at", "x1=4"]);
    assert_eq!(f64s(&off["u"]), vec![0.5], "the input defaults to its nominal value");
    assert_eq!(off["is_equilibrium"], Value::Bool(false));
    assert_relative_eq!(off["residual"].as_f64().unwrap(), 0.25, max_relative = 1e-15);
}

/// No inputs and no outputs: b, c, d, controllable and observable are null (CLI.md).
#[test]
fn absent_inputs_and_outputs_are_null() {
    let r = json(&["linearise", "examples/van-der-pol.toml", "--at", "x1=0,x2=0"]);
    for k in ["b", "c", "d", "controllable", "observable"] {
        assert_eq!(r[k], Value::Null, "{k}");
    }
    // x2' = (1 - x1^2) x2 - x1 at the origin: A = [[0, 1], [-1, 1]], eigenvalues 1/2 ± i sqrt(3)/2.
    assert_eq!(matrix(&r["a"]), vec![vec![0.0, 1.0], vec![-1.0, 1.0]]);
    let h = 3f64.sqrt() / 2.0;
    assert_eigs(&r["eigenvalues"], &[(0.5, -h), (0.5, h)], 1e-14);
}

/// Every refusal: exit 2, one line on stderr naming the field or flag.
#[test]
fn bad_inputs_exit_2_with_one_line_naming_the_field() {
    let lorenz = "examples/lorenz.toml";
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["equilibria".into(), file("gap", "[system]\nx1 = \"x3\"\nx3 = \"-x1\"\n").display().to_string()],
            "system.x2",
        ),
        (
            vec!["equilibria".into(), file("key", "[system]\nx1 = \"-x1\"\nz1 = \"1\"\n").display().to_string()],
            "system.z1",
        ),
        (
            vec!["equilibria".into(), file("zero", "[system]\nx0 = \"-x1\"\nx1 = \"1\"\n").display().to_string()],
            "system.x0",
        ),
        (
            vec!["equilibria".into(), file("table", "[system]\nx1 = \"-x1\"\n[foo]\na = 1\n").display().to_string()],
            "foo",
        ),
        (vec!["equilibria".into(), file("nostring", "[system]\nx1 = 3\n").display().to_string()], "system.x1"),
        (vec!["equilibria".into(), file("var", "[system]\nx1 = \"-q*x1\"\n").display().to_string()], "system.x1"),
        (
            vec![
                "equilibria".into(),
                file("win", "[system]\nx1 = \"-x1\"\n[window]\nx2 = [0, 1]\n").display().to_string(),
            ],
            "window.x2",
        ),
        (
            vec![
                "equilibria".into(),
                file("empty", "[system]\nx1 = \"-x1\"\n[window]\nx1 = [1, 1]\n").display().to_string(),
            ],
            "window.x1",
        ),
        (
            vec![
                "equilibria".into(),
                file("par", "[system]\nx1 = \"-k*x1\"\n[parameters]\nk = \"two\"\n").display().to_string(),
            ],
            "parameters.k",
        ),
        (
            vec![
                "equilibria".into(),
                file("parname", "[system]\nx1 = \"-x1\"\n[parameters]\nsin = 2\n").display().to_string(),
            ],
            "parameters.sin",
        ),
        (
            vec![
                "equilibria".into(),
                file("u", "[system]\nx1 = \"-x1 + u2\"\n[inputs]\nu2 = 1\n").display().to_string(),
            ],
            "inputs.u1",
        ),
        (
            vec!["equilibria".into(), file("y", "[system]\nx1 = \"-x1\"\n[outputs]\ny1 = 1\n").display().to_string()],
            "outputs.y1",
        ),
        (
            vec![
                "equilibria".into(),
                file("yvar", "[system]\nx1 = \"-x1\"\n[outputs]\ny1 = \"x2\"\n").display().to_string(),
            ],
            "outputs.y1",
        ),
        (
            vec![
                "equilibria".into(),
                file("budget", "[system]\nx1 = \"-x1\"\n[equilibria]\nmax_boxes = 0\n").display().to_string(),
            ],
            "equilibria.max_boxes",
        ),
        (
            vec![
                "equilibria".into(),
                file("budgetkey", "[system]\nx1 = \"-x1\"\n[equilibria]\nboxes = 10\n").display().to_string(),
            ],
            "equilibria.boxes",
        ),
        (
            vec!["equilibria".into(), file("time", "[system]\nx1 = \"-x1 + sin(t)\"\n").display().to_string()],
            "system.x1",
        ),
        (vec!["equilibria".into(), lorenz.into(), "--max-boxes".into(), "0".into()], "--max-boxes"),
        (vec!["equilibria".into(), lorenz.into(), "--max-boxes".into(), "300000".into()], "--max-boxes"),
        (vec!["linearise".into(), lorenz.into(), "--at".into(), "x1=0,x3=0".into()], "x2 missing"),
        (vec!["linearise".into(), lorenz.into(), "--at".into(), "x1=0,x2=0,x3=0,x4=1".into()], "unknown name `x4`"),
        (vec!["linearise".into(), lorenz.into(), "--at".into(), "x1=0,x2=0,x3=0,u2=1".into()], "unknown name `u2`"),
        (vec!["linearise".into(), lorenz.into(), "--at".into(), "x1=0,x2=zero,x3=0".into()], "x2"),
        (vec!["linearise".into(), lorenz.into(), "--at".into(), "x1=0,x2=0,x3=0,x1=1".into()], "x1 is given twice"),
        (vec!["linearise".into(), lorenz.into(), "--at".into(), "x1=0,x2=0,x3=inf".into()], "x3"),
        (vec!["linearise".into(), lorenz.into(), "--at".into(), "x1".into()], "--at"),
        (vec!["linearise".into(), "examples/tank-level.toml".into(), "--at".into(), "x1=-1".into()], "--at"),
        (vec!["portrait".into(), lorenz.into()], "portrait needs a planar system (2 states), this file has 3"),
        // roa takes up to 4 states: the cart-pendulum's origin (upright, with the cart
        // position's zero eigenvalue) is refused for its linearisation, 5 states for the limit.
        (vec!["roa".into(), "examples/cart-pendulum.toml".into()], "the origin is not asymptotically stable"),
        (
            vec![
                "roa".into(),
                file("five", "[system]\nx1 = \"-x1\"\nx2 = \"-x2\"\nx3 = \"-x3\"\nx4 = \"-x4\"\nx5 = \"-x5\"\n")
                    .display()
                    .to_string(),
            ],
            "roa takes at most 4 states (this file has 5)",
        ),
        (
            vec![
                "roa".into(),
                file(
                    "p2",
                    "[system]\nx1 = \"-x1\"\nx2 = \"-x2\"\nx3 = \"-x3\"\n[lyapunov]\np = [[1.0, 0.0], [0.0, 1.0]]\n",
                )
                .display()
                .to_string(),
            ],
            "lyapunov.p",
        ),
        (
            vec!["portrait".into(), "examples/tank-level.toml".into()],
            "portrait needs a planar system (2 states), this file has 1",
        ),
    ];
    for (args, needle) in cases {
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = lure(&refs);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: `{err}` does not name `{needle}`");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}

/// `lure vdot` on n-state files. References by hand:
/// * x1' = -x1 + 2 x2 - x3 x4, x2' = -2 x1 - x2 + x3^3, x3' = -x3 - x2 x3^2 + x1 x4,
///   x4' = -3 x4 with V = |x|^2: every cross term cancels, dV/dt = -2(x1^2 + x2^2 + x3^2) - 6 x4^2,
///   negative definite (proved);
/// * Lorenz below the pitchfork (sigma = 10, rho = 1/2, beta = 8/3) with V = x1^2/sigma + x2^2 + x3^2
///   (Strogatz, *Nonlinear Dynamics and Chaos*, §9.2):
///   dV/dt/2 = -(x1 - (1+rho)/2 x2)^2 - (1 - ((1+rho)/2)^2) x2^2 - beta x3^2 < 0 for x != 0
///   (proved), the cubic terms cancelling only algebraically; with V = |x|^2 instead,
///   dV/dt = -2 sigma x1^2 + 2 (sigma + rho) x1 x2 - 2 x2^2 - 2 beta x3^2, whose quadratic form
///   has determinant sigma - (sigma + rho)^2/4 < 0: indefinite, so a certified counterexample
///   must be found (checked against this closed form);
/// * x' = -x^3 componentwise with V = |x|^2: dV/dt = -2 sum x_k^4 is negative definite, but its
///   Hessian vanishes at 0, so the interval proof cannot decide near the origin: the answer
///   must be "undecided", never a verdict.
#[test]
fn vdot_on_n_state_files() {
    let q4 = file(
        "q4",
        "[system]\nx1 = \"-x1 + 2*x2 - x4*x3\"\nx2 = \"-2*x1 - x2 + x3^3\"\nx3 = \"-x3 - x2*x3^2 + x1*x4\"\nx4 = \"-3*x4\"\n\
         [window]\nx1 = [-1, 2]\nx2 = [-1, 1]\nx3 = [-2, 1]\nx4 = [-1, 1]\n",
    );
    let r = json(&["vdot", q4.to_str().unwrap(), "--v", "x1^2 + x2^2 + x3^2 + x4^2"]);
    assert_eq!((r["negative_definite"].as_bool(), r["certified"].as_bool()), (Some(true), Some(true)), "{r}");
    assert!(r["counterexample"].is_null());

    let low = "[system]\nx1 = \"sigma*(x2 - x1)\"\nx2 = \"x1*(rho - x3) - x2\"\nx3 = \"x1*x2 - beta*x3\"\n\
               [parameters]\nsigma = 10\nrho = 0.5\nbeta = 2.6666666666666665\n[window]\nx1 = [-1, 1]\nx2 = [-1, 1]\nx3 = [-1, 1]\n";
    let lz = file("lorenz-vdot", low);
    let r = json(&["vdot", lz.to_str().unwrap(), "--v", "x1^2/10 + x2^2 + x3^2"]);
    assert_eq!((r["negative_definite"].as_bool(), r["certified"].as_bool()), (Some(true), Some(true)), "{r}");
    let r = json(&["vdot", lz.to_str().unwrap(), "--v", "x1^2 + x2^2 + x3^2"]);
    assert_eq!((r["negative_definite"].as_bool(), r["certified"].as_bool()), (Some(false), Some(true)), "{r}");
    let p = f64s(&r["counterexample"]);
    assert_eq!(p.len(), 3);
    assert!(p.iter().all(|v| (-1.0..=1.0).contains(v)) && p.iter().any(|v| *v != 0.0));
    let (s, rho, beta) = (10.0, 0.5, 8.0 / 3.0);
    let closed = -2.0 * s * p[0] * p[0] + 2.0 * (s + rho) * p[0] * p[1] - 2.0 * p[1] * p[1] - 2.0 * beta * p[2] * p[2];
    assert!(closed >= 0.0, "dV/dt = {closed} at {p:?}");

    let cubic = file(
        "cubic3",
        "[system]\nx1 = \"-x1^3\"\nx2 = \"-x2^3\"\nx3 = \"-x3^3\"\n[window]\nx1 = [-1, 1]\nx2 = [-1, 1]\nx3 = [-1, 1]\n",
    );
    let r = json(&["vdot", cubic.to_str().unwrap(), "--v", "x1^2 + x2^2 + x3^2"]);
    assert_eq!((r["negative_definite"].as_bool(), r["certified"].as_bool()), (Some(false), Some(false)), "{r}");
    assert!(r["counterexample"].is_null());
    assert!(r["method"].as_str().unwrap().starts_with("undecided"));
}

/// The planar commands other than vdot still refuse n-state files; vdot refuses a candidate
/// in a variable the file does not have.
#[test]
fn vdot_on_an_n_state_file_names_a_bad_candidate() {
    let out = lure(&["vdot", "examples/tank-level.toml", "--v", "x1^2 + x2^2"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(err.lines().count(), 1);
    assert!(err.contains("--v") && err.contains("x2"), "{err}");
}
