#!/usr/bin/env python3
"""Times lure and its peers (python-control, SciPy) on the same work, in one run, and prints the
ratios. Run from the project root:  python3 bench/compare.py   (needs: pip install control scipy)

Single-threaded BLAS for SciPy (as in docs/PERFORMANCE.md): OMP/OPENBLAS/MKL threads = 1.
"""
import json, os, subprocess, sys, time

for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[k] = "1"

import numpy as np
import scipy
from scipy.integrate import solve_ivp
from scipy.linalg import solve_continuous_lyapunov
import control as ct


def median(f, reps):
    ts = []
    for _ in range(reps):
        t = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t)
    ts.sort()
    return ts[len(ts) // 2]


def peers():
    out = {}
    amps = np.linspace(1.0, 10.0, 10_000)
    sat = lambda x: max(-1.0, min(1.0, x))
    exact = 2 / np.pi * (np.arcsin(1 / amps) + (1 / amps) * np.sqrt(1 - 1 / amps**2))
    out["df_numeric_10k"] = median(lambda: ct.describing_function(sat, amps), 3)
    out["df_numeric_max_error"] = float(np.max(np.abs(np.real(ct.describing_function(sat, amps)) - exact)))
    satnl = ct.saturation_nonlinearity(1)
    out["df_analytic_10k"] = median(lambda: ct.describing_function(satnl, amps), 11)
    G = ct.tf([12], [1, 3, 2, 0])
    omega = np.logspace(-2, 2, 1000)
    A = np.logspace(0, 1, 200)
    out["predict_example3"] = median(lambda: ct.describing_function_response(G, satnl, A, omega), 5)

    def pend(t, x):
        return [x[1], -x[1] - 10 * np.sin(x[0])]

    starts = [(-6 + 12 * (k % 40) / 39, -5 + 10 * (k // 40) / 24) for k in range(1000)]

    def portrait():
        for s in starts:
            solve_ivp(pend, (0, 20), s, method="DOP853", rtol=1e-8, atol=1e-8)

    out["portrait_1000"] = median(portrait, 1)
    lyap = {}
    rng = np.random.default_rng(1)
    for n in (10, 50, 200, 500):
        M = rng.uniform(-1, 1, (n, n))
        M = M - np.eye(n) * (np.abs(M).sum(axis=1).max() + 1)
        Q = np.eye(n)
        lyap[str(n)] = median(lambda: solve_continuous_lyapunov(M.T, -Q), 3 if n >= 200 else 21)
    out["lyap"] = lyap
    return out


def main():
    r = subprocess.run(["cargo", "run", "--release", "-q", "-p", "xtask", "--", "timings"], capture_output=True, text=True)
    if r.returncode != 0:
        print(r.stderr)
        sys.exit(1)
    lure = json.loads(r.stdout)
    peer = peers()
    print("python-control %s, SciPy %s, numpy %s" % (ct.__version__, scipy.__version__, np.__version__))
    print("%-28s %14s %14s %10s" % ("workload", "lure (s)", "peer (s)", "ratio"))
    for k in ("df_numeric_10k", "df_analytic_10k", "predict_example3", "portrait_1000"):
        print("%-28s %14.3e %14.3e %9.0fx" % (k, lure[k], peer[k], peer[k] / lure[k]))
    for n in ("10", "50", "200", "500"):
        print("%-28s %14.3e %14.3e %9.1fx" % ("lyap n=" + n, lure["lyap"][n], peer["lyap"][n], peer["lyap"][n] / lure["lyap"][n]))
    print("numeric DF max error: lure %.1e, python-control %.1e" % (lure["df_numeric_max_error"], peer["df_numeric_max_error"]))
    print("lure serial numeric DF (10k): %.3e s" % lure["df_numeric_10k_serial"])
    print("Example 4: simulation (60 s) + exact relay orbit %.3e s (simulation alone %.3e s, shooting orbit %.3e s); steady amplitude %.6f"
          % (lure["example4_sim_and_orbit"], lure["example4_sim"], lure["example4_shooting"], lure["example4_sim_amplitude"]))
    print("full sector analysis (circle, Popov with q search, Hurwitz sector) of 1/(s+1)^3: %.3e s" % lure["sector_full"])
    print("threads: %d" % lure["threads"])


if __name__ == "__main__":
    main()
