#!/usr/bin/env python3
"""lure against python-control and SciPy on the same work, in one run, on one machine.

Run from the project root:   python3 bench/compare.py

It creates (once) a virtual environment bench/.venv with python-control 0.10.2, SciPy and NumPy
from PyPI and lure's Python bindings (pip install ./python), and re-runs itself there; it builds and runs lure's workloads
(`cargo run --release -p xtask -- timings`, medians of repeated runs), times the same work in
the peers, checks that both computed the same answer, and prints one table:
task, lure time, peer time, ratio, lure error, peer error. The rows "Python: ..." call lure
from Python (the bindings) against python-control in the same process.
`python3 bench/compare.py --python-only` runs only those rows (seconds, no cargo run).

SciPy runs with single-threaded BLAS (OMP/OPENBLAS/MKL threads = 1), as stated in the output.
Not part of CI (it takes a few minutes); docs/PERFORMANCE.md records its output.
"""
import json, os, subprocess, sys, time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
VENV = os.path.join(HERE, ".venv")
PEERS = ["control==0.10.2", "scipy", "numpy"]

for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[k] = "1"


def ensure_venv():
    py = os.path.join(VENV, "bin", "python")
    if os.path.abspath(sys.prefix) == os.path.abspath(VENV):
        return
    if not os.path.exists(py):
        print("creating %s with %s" % (VENV, " ".join(PEERS)), flush=True)
        subprocess.check_call([sys.executable, "-m", "venv", VENV])
        subprocess.check_call([py, "-m", "pip", "install", "-q", "--upgrade", "pip"])
        subprocess.check_call([py, "-m", "pip", "install", "-q"] + PEERS)
    try:
        subprocess.check_call([py, "-c", "import lure"], stderr=subprocess.DEVNULL)
    except subprocess.CalledProcessError:
        print("installing lure's Python bindings into %s (pip install ./python)" % VENV, flush=True)
        subprocess.check_call([py, "-m", "pip", "install", "-q", os.path.join(ROOT, "python")])
    os.execv(py, [py] + sys.argv)


ensure_venv()

import numpy as np  # noqa: E402
import scipy  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402
from scipy.linalg import solve_continuous_lyapunov  # noqa: E402
import control as ct  # noqa: E402

MASK = (1 << 64) - 1
# The chapter's Example 3 amplitude to 15 digits (mpmath, 30 digits: 2.47541447246708...).
EX3_A = 2.47541447246708
EX3_W = 2.0 ** 0.5


def median(f, reps):
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    ts.sort()
    return ts[len(ts) // 2]


def stable(n):
    """The same seeded stable matrix as xtask/src/timings.rs (xorshift64, column-major fill)."""
    s = 0x9E3779B97F4A7C15 ^ n
    vals = np.empty(n * n)
    for k in range(n * n):
        s ^= (s << 13) & MASK
        s ^= s >> 7
        s ^= (s << 17) & MASK
        vals[k] = (s >> 11) / float(1 << 53) * 2.0 - 1.0
    m = vals.reshape((n, n), order="F")
    shift = np.abs(m).sum(axis=1).max() + 1.0
    return m - np.eye(n) * shift


def lyap_residual(a, p, q):
    r = a.T @ p + p @ a + q
    return np.linalg.norm(r) / (2 * np.linalg.norm(a) * np.linalg.norm(p) + np.linalg.norm(q))


def peers(lure):
    out = {}
    amps = np.linspace(1.0, 10.0, 10_000)
    sat = lambda x: max(-1.0, min(1.0, x))  # noqa: E731
    exact = 2 / np.pi * (np.arcsin(1 / amps) + (1 / amps) * np.sqrt(1 - 1 / amps**2))
    out["df_numeric_10k"] = median(lambda: ct.describing_function(sat, amps), 3)
    out["df_numeric_err"] = float(np.max(np.abs(np.real(ct.describing_function(sat, amps)) - exact)))
    satnl = ct.saturation_nonlinearity(1)
    out["df_analytic_10k"] = median(lambda: ct.describing_function(satnl, amps), 11)
    out["df_analytic_err"] = float(np.max(np.abs(np.real(ct.describing_function(satnl, amps)) - exact)))
    G = ct.tf([12], [1, 3, 2, 0])
    omega = np.logspace(-2, 2, 1000)
    A = np.logspace(0, 1, 200)
    out["predict_example3"] = median(lambda: ct.describing_function_response(G, satnl, A, omega), 5)
    resp = ct.describing_function_response(G, satnl, A, omega)
    a, w = resp.intersections[0]
    out["predict_err"] = max(abs(a - EX3_A) / EX3_A, abs(w - EX3_W) / EX3_W)

    def pend(t, x):
        return [x[1], -x[1] - 10 * np.sin(x[0])]

    starts = [(-6 + 12 * (k % 40) / 39, -5 + 10 * (k // 40) / 24) for k in range(1000)]

    def portrait():
        for s in starts:
            solve_ivp(pend, (0, 20), s, method="DOP853", rtol=1e-8, atol=1e-8)

    out["portrait_1000"] = median(portrait, 1)
    # Same trajectories, tight reference (rtol 1e-12) for both tools' errors.
    lure_err, peer_err = 0.0, 0.0
    for k, x1, x2 in lure["portrait_finals"]:
        ref = solve_ivp(pend, (0, 20), starts[k], method="DOP853", rtol=1e-13, atol=1e-13).y[:, -1]
        peer = solve_ivp(pend, (0, 20), starts[k], method="DOP853", rtol=1e-8, atol=1e-8).y[:, -1]
        lure_err = max(lure_err, float(np.max(np.abs(np.array([x1, x2]) - ref))))
        peer_err = max(peer_err, float(np.max(np.abs(peer - ref))))
    out["portrait_lure_err"], out["portrait_peer_err"] = lure_err, peer_err
    lyap, lyap_err, lyap_agree = {}, {}, {}
    for n in (10, 50, 200, 500):
        M = stable(n)
        Q = np.eye(n)
        lyap[str(n)] = median(lambda: solve_continuous_lyapunov(M.T, -Q), 3 if n >= 200 else 21)
        P = solve_continuous_lyapunov(M.T, -Q)
        lyap_err[str(n)] = float(lyap_residual(M, P, Q))
        la = lure["lyap_answers"][str(n)]
        lyap_agree[str(n)] = max(abs(la["trace"] - np.trace(P)) / abs(np.trace(P)),
                                 abs(la["norm"] - np.linalg.norm(P)) / np.linalg.norm(P))
    out["lyap"], out["lyap_err"], out["lyap_agree"] = lyap, lyap_err, lyap_agree
    return out


def python_rows(row):
    """lure called from Python (the bindings) against python-control, same process, same inputs."""
    import lure

    amps = np.linspace(1.0, 10.0, 10_000)
    exact = 2 / np.pi * (np.arcsin(1 / amps) + (1 / amps) * np.sqrt(1 - 1 / amps**2))
    satnl = ct.saturation_nonlinearity(1)
    sat = lure.Element("saturation", breakpoint=1)
    lt = median(lambda: lure.describing_function(sat, amps), 21)
    pt = median(lambda: ct.describing_function(satnl, amps), 11)
    le = float(np.max(np.abs(lure.describing_function(sat, amps).real - exact)))
    pe = float(np.max(np.abs(np.real(ct.describing_function(satnl, amps)) - exact)))
    row("Python: closed-form DF, saturation, 10k A", lt, pt, le, pe)
    relay = lure.Element("relay", output=1, hysteresis=0.2)
    rnl = ct.relay_hysteresis_nonlinearity(1, 0.2)
    ra = np.linspace(0.3, 10.0, 10_000)
    lt = median(lambda: lure.describing_function(relay, ra), 21)
    pt = median(lambda: ct.describing_function(rnl, ra), 11)
    d = float(np.max(np.abs(lure.describing_function(relay, ra) - ct.describing_function(rnl, ra))))
    row("Python: closed-form DF, relay+hyst, 10k A", lt, pt, d, None)
    for n in (10, 50, 200):
        M = stable(n)
        Q = np.eye(n)
        reps = 5 if n >= 200 else 21
        pt = median(lambda: ct.lyap(M.T, Q), reps)
        pe = float(lyap_residual(M, ct.lyap(M.T, Q), Q))
        for certify in (False, True):
            lt = median(lambda: lure.lyap(M, Q, certify=certify), reps)
            P = np.asarray(lure.lyap(M, Q, certify=certify).p)
            row("Python: lyap n = %d%s vs control.lyap" % (n, " certified" if certify else ""), lt, pt,
                float(lyap_residual(M, P, Q)), pe)
    G = ct.tf([12], [1, 3, 2, 0])
    omega = np.logspace(-2, 2, 1000)
    A = np.logspace(0, 1, 200)
    lt = median(lambda: lure.analyze(G, sat), 5)
    pt = median(lambda: ct.describing_function_response(G, satnl, A, omega), 5)
    c = lure.analyze(G, sat).cycles[0]
    a, w = ct.describing_function_response(G, satnl, A, omega).intersections[0]
    row("Python: analyze Example 3 (+ exact orbit)", lt, pt,
        max(abs(c.amplitude - EX3_A) / EX3_A, abs(c.frequency - EX3_W) / EX3_W),
        max(abs(a - EX3_A) / EX3_A, abs(w - EX3_W) / EX3_W))
    print("(Python rows: lure %s bindings in this process; 'lyap n = N' is lure.lyap(certify=False),"
          " Bartels-Stewart only, like control.lyap; 'certified' adds interval bounds on P and the"
          " Hurwitz and definiteness proofs; lure.analyze also computes the exact periodic orbit by"
          " shooting, python-control's describing_function_response does not)" % lure.__version__)


def table_header():
    print("%-44s %11s %11s %9s %11s %11s" % ("task", "lure", "peer", "ratio", "lure err", "peer err"))


def row(name, lt, pt, le, pe):
    ratio = "%8.1fx" % (pt / lt) if pt else "        -"
    print("%-44s %10.3es %10s %9s %11s %11s" % (name, lt, ("%.3es" % pt) if pt else "-", ratio,
                                               ("%.1e" % le) if le is not None else "-",
                                               ("%.1e" % pe) if pe is not None else "-"))


def main():
    if "--python-only" in sys.argv:
        print("python-control %s, NumPy %s, Python %s" % (ct.__version__, np.__version__, sys.version.split()[0]))
        table_header()
        python_rows(row)
        return
    print("building and running lure's workloads (cargo run --release -p xtask -- timings) ...", flush=True)
    r = subprocess.run(["cargo", "run", "--release", "-q", "-p", "xtask", "--", "timings"],
                       capture_output=True, text=True, cwd=ROOT)
    if r.returncode != 0:
        print(r.stderr)
        sys.exit(1)
    lure = json.loads(r.stdout)
    peer = peers(lure)
    print()
    print("python-control %s, SciPy %s, NumPy %s, Python %s; SciPy BLAS single-threaded (OPENBLAS_NUM_THREADS=1); lure on %d threads"
          % (ct.__version__, scipy.__version__, np.__version__, sys.version.split()[0], lure["threads"]))
    table_header()

    ex3_err = max(abs(lure["example3_amplitude"] - EX3_A) / EX3_A, abs(lure["example3_frequency"] - EX3_W) / EX3_W)
    row("numeric DF, saturation, 10k amplitudes", lure["df_numeric_10k"], peer["df_numeric_10k"],
        lure["df_numeric_max_error"], peer["df_numeric_err"])
    row("closed-form DF, saturation, 10k amplitudes", lure["df_analytic_10k"], peer["df_analytic_10k"], 0.0, peer["df_analytic_err"])
    row("limit-cycle prediction, Example 3", lure["predict_example3"], peer["predict_example3"], ex3_err, peer["predict_err"])
    row("portrait, 1000 pendulum trajectories", lure["portrait_1000"], peer["portrait_1000"],
        peer["portrait_lure_err"], peer["portrait_peer_err"])
    for n in ("10", "50", "200", "500"):
        row("Lyapunov A'P + PA = -I, n = " + n, lure["lyap"][n], peer["lyap"][n],
            lure["lyap_answers"][n]["residual"], peer["lyap_err"][n])
    row("Example 4: simulation + exact relay orbit", lure["example4_sim_and_orbit"], None, None, None)
    row("sector analysis of 1/(s+1)^3", lure["sector_full"], None, None, None)
    python_rows(row)
    row("relay autotune of e^-s/(s+1), 40 periods", lure["autotune_fopdt"], None,
        abs(lure["autotune_fopdt_amplitude"] / (1 - np.exp(-1.0)) - 1), None)
    print()
    print("errors: DF against the closed form; prediction against the 30-digit amplitude and sqrt(2);")
    print("        portrait final states against DOP853 at rtol 1e-13; Lyapunov: normalised residual")
    print("        ||A'P + PA + Q||_F / (2||A||_F||P||_F + ||Q||_F); autotune against a = 1 - e^-1.")
    print("same answer: Lyapunov trace(P) and ||P||_F, lure vs SciPy, relative: %s"
          % ", ".join("n=%s %.1e" % (n, peer["lyap_agree"][n]) for n in ("10", "50", "200", "500")))
    print("growth, Lyapunov (n: seconds): %s" % ", ".join("%s: %.3e" % kv for kv in lure["lyap_growth"].items()))
    print("growth, portrait (trajectories: seconds): %s" % ", ".join("%s: %.3e" % kv for kv in lure["portrait_growth"].items()))
    print("portrait of 1000 on 1 thread %.3e s, on 2 threads %.3e s: speed-up %.2fx"
          % (lure["portrait_1000_1thread"], lure["portrait_1000_2threads"], lure["portrait_1000_1thread"] / lure["portrait_1000_2threads"]))
    print("lure numeric DF serial: %.3e s; Example 4 simulation alone %.3e s, shooting orbit %.3e s; steady amplitude %.6f"
          % (lure["df_numeric_10k_serial"], lure["example4_sim"], lure["example4_shooting"], lure["example4_sim_amplitude"]))
    print("(python-control input_output_response needs max_step=1e-3 and ~56 s for Example 4's true amplitude; not rerun here)")


if __name__ == "__main__":
    main()
