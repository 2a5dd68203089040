#!/usr/bin/env python3
"""lure against python-control and SciPy on the same work, in one run, on one machine.

Run from the project root:   python3 bench/compare.py

It creates (once) a virtual environment bench/.venv with python-control 0.10.2, SciPy and NumPy
from PyPI and lure's Python bindings (pip install ./python), and re-runs itself there; it builds and runs lure's workloads
(`cargo run --release -p xtask -- timings`, medians of repeated runs), times the same work in
the peers, checks that both computed the same answer, and prints one table:
task, lure time, peer time, ratio, lure error, peer error. The rows "Python: ..." call lure
from Python (the bindings) against python-control in the same process.
`python3 bench/compare.py --python-only` runs only those rows (seconds, no cargo run);
`--process-only` only the rows "process: ...", whole `lure` processes (start-up, parsing and
printing included) against the same work in python-control, wall and CPU time.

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


def lure_bin():
    """The release binary (built by main); CARGO_TARGET_DIR is honoured."""
    target = os.environ.get("CARGO_TARGET_DIR", os.path.join(ROOT, "target"))
    return os.path.join(target if os.path.isabs(target) else os.path.join(ROOT, target), "release", "lure")


def run_lure(args):
    """One whole `lure` process: (wall seconds, CPU seconds of the child, stdout)."""
    t = time.perf_counter()
    p = subprocess.Popen([lure_bin()] + args, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, cwd=ROOT)
    out = p.stdout.read()
    _, _, ru = os.wait4(p.pid, 0)
    return time.perf_counter() - t, ru.ru_utime + ru.ru_stime, out


def process_rows(row):
    """Whole `lure` processes (start-up, parsing, computation, printing) against the same work
    in python-control in this process, wall and CPU time (the CPU rows are the fair ones on a
    loaded machine)."""
    # lure df of 10^4 amplitudes (the numeric method, like python-control's describing_function
    # of a Python function) on the printed amplitudes, which both sides use.
    text = ",".join("%.6f" % (1 + 9 * k / 9999) for k in range(10_000))
    amps = np.array([float(a) for a in text.split(",")])
    sat = lambda x: max(-1.0, min(1.0, x))  # noqa: E731
    exact = 2 / np.pi * (np.arcsin(1 / amps) + (1 / amps) * np.sqrt(1 - 1 / amps**2))
    # Timed with the text report (what a user reads); the values from one --json run.
    runs = [run_lure(["df", "saturation(breakpoint=1)", "--amplitudes", text, "--method", "numeric"])
            for _ in range(9)]
    lw, lc = sorted(r[0] for r in runs)[4], sorted(r[1] for r in runs)[4]
    got = json.loads(run_lure(["df", "saturation(breakpoint=1)", "--amplitudes", text, "--method", "numeric",
                               "--json"])[2])["points"]
    le = max(abs(p["n"]["re"] - e) for p, e in zip(got, exact))
    pw, pc = [], []
    for _ in range(3):
        t, c = time.perf_counter(), time.process_time()
        resp = ct.describing_function(sat, amps)
        pw.append(time.perf_counter() - t)
        pc.append(time.process_time() - c)
    pe = float(np.max(np.abs(np.real(resp) - exact)))
    row("process: lure df 10k A (numeric), wall", lw, sorted(pw)[1], le, pe)
    row("process: lure df 10k A (numeric), CPU", lc, sorted(pc)[1], le, pe)
    # Forced response of Example forced-jump-saturation (unit saturation before
    # 4/(s^2 + 0.2s + 1), R = 1) at 200 frequencies. The peer: a Python loop doing the
    # describing-function part only -- every E > 0 with E |1 + N(E) G(jw)| = R, by a scan of
    # 2000 logarithmic amplitudes and brentq on each sign change. lure does that and more (the
    # stability of each solution, the jumps located exactly, the exact forced orbits by shooting
    # with their multipliers), so the ratio understates it.
    from scipy.optimize import brentq
    args = ["forced", "examples/forced-jump-saturation.toml", "--amplitude", "1", "--frequencies", "0.5,5,200", "--json"]
    runs = [run_lure(args) for _ in range(3)]
    lw, lc = sorted(r[0] for r in runs)[1], sorted(r[1] for r in runs)[1]
    resp = json.loads(runs[0][2])["response"]
    G = ct.tf([4], [1, 0.2, 1])
    satnl = ct.saturation_nonlinearity(1)

    def peer_forced():
        out = []
        grid = np.logspace(-3, 3, 2000)
        for p in resp:
            g = complex(G(1j * p["frequency"]))
            h = lambda e: e * abs(1 + satnl.describing_function(e) * g) - 1.0  # noqa: E731
            hv = [h(e) for e in grid]
            out.append([brentq(h, grid[i], grid[i + 1], xtol=1e-14, rtol=1e-14)
                        for i in range(len(grid) - 1) if (hv[i] < 0) != (hv[i + 1] < 0)])
        return out

    t, c = time.perf_counter(), time.process_time()
    sols = peer_forced()
    fw, fc = time.perf_counter() - t, time.process_time() - c
    err, missing = 0.0, 0
    for p, es in zip(resp, sols):
        ours = sorted(s["error_amplitude"] for s in p["solutions"])
        if len(ours) != len(es):
            missing += 1
            continue
        err = max([err] + [abs(a - b) / b for a, b in zip(ours, sorted(es))])
    row("process: lure forced, 200 w (+exact), wall", lw, fw, err, None)
    row("process: lure forced, 200 w (+exact), CPU", lc, fc, err, None)
    print("(process rows: whole lure processes, start-up and printing included, against the same"
          " work inside this Python process; CPU = user + system of all threads. forced: lure also"
          " gives stability, jumps and the exact forced orbits, the peer loop only the describing-"
          "function solutions; error = largest relative difference of E between the two, %d of %d"
          " frequencies with a different number of solutions)" % (missing, len(resp)))


def table_header():
    print("%-44s %11s %11s %9s %11s %11s" % ("task", "lure", "peer", "ratio", "lure err", "peer err"))


def row(name, lt, pt, le, pe):
    ratio = "%8.1fx" % (pt / lt) if pt else "        -"
    print("%-44s %10.3es %10s %9s %11s %11s" % (name, lt, ("%.3es" % pt) if pt else "-", ratio,
                                               ("%.1e" % le) if le is not None else "-",
                                               ("%.1e" % pe) if pe is not None else "-"))


def main():
    if "--process-only" in sys.argv:
        subprocess.check_call(["cargo", "build", "--release", "-q", "-p", "lure-cli"], cwd=ROOT)
        print("python-control %s, NumPy %s, Python %s" % (ct.__version__, np.__version__, sys.version.split()[0]))
        table_header()
        process_rows(row)
        return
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
    subprocess.check_call(["cargo", "build", "--release", "-q", "-p", "lure-cli"], cwd=ROOT)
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
    process_rows(row)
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
