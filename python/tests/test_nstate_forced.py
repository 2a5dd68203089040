"""n-state systems (equilibria, linearise) and the describing-function forced response and gain
branches, against closed forms and independent NumPy computations."""
import math

import numpy as np
import pytest

import lure

LORENZ = ["sigma*(x2 - x1)", "x1*(rho - x3) - x2", "x1*x2 - beta*x3"]


def test_lorenz_equilibria_closed_form():
    sigma, rho, beta = 10.0, 28.0, 8.0 / 3.0
    r = lure.equilibria(LORENZ, [(-30, 30), (-30, 30), (-10, 50)],
                        parameters={"sigma": sigma, "rho": rho, "beta": beta})
    assert r.complete
    assert len(r.equilibria) == 3
    # Closed form: the origin and C+- = (+-sqrt(beta(rho-1)), +-sqrt(beta(rho-1)), rho-1).
    c = math.sqrt(beta * (rho - 1))
    expected = sorted([(0.0, 0.0, 0.0), (c, c, rho - 1), (-c, -c, rho - 1)])
    got = sorted(tuple(e.x) for e in r.equilibria)
    for g, x in zip(got, expected):
        np.testing.assert_allclose(g, x, rtol=1e-12, atol=1e-12)
    origin = next(e for e in r.equilibria if np.allclose(e.x, 0))
    # Eigenvalues at the origin: -beta and the roots of l^2 + (sigma + 1) l - sigma (rho - 1) = 0,
    # (-11 +- sqrt(1201))/2 for sigma = 10, rho = 28.
    ev = np.sort_complex(origin.eigenvalues)
    want = np.sort_complex(np.array([-beta, (-11 - math.sqrt(1201)) / 2, (-11 + math.sqrt(1201)) / 2], dtype=complex))
    np.testing.assert_allclose(ev, want, rtol=1e-10, atol=1e-12)
    assert origin.kind == "saddle" and origin.unstable_dimension == 1
    # C+-: the characteristic polynomial l^3 + (sigma+beta+1) l^2 + beta(sigma+rho) l + 2 sigma beta (rho-1)
    # (Strogatz 9.2) has one real negative root and a complex pair with Re > 0 for rho = 28.
    want_c = np.sort_complex(np.roots([1, sigma + beta + 1, beta * (sigma + rho), 2 * sigma * beta * (rho - 1)]))
    for e in r.equilibria:
        if not np.allclose(e.x, 0):
            np.testing.assert_allclose(np.sort_complex(e.eigenvalues), want_c, rtol=1e-9, atol=1e-9)
            assert e.kind == "saddle" and e.unstable_dimension == 2
    d = r.to_dict()
    assert set(d) >= {"equilibria", "complete"}
    assert set(d["equilibria"][0]) >= {"x", "eigenvalues", "kind", "unstable_dimension"}
    assert "Equilibria(" in repr(r) and "saddle" in repr(r)


def test_equilibria_with_input_shifts_the_point():
    # x1' = -2 x1 + u1, x2' = x1 - x2^3 with u1 = 3: x1 = 1.5, x2 = 1.5^(1/3) (closed form).
    r = lure.equilibria(["-2*x1 + u1", "x1 - x2^3"], [(-5, 5), (-5, 5)], inputs=[3.0])
    assert r.complete and len(r.equilibria) == 1
    np.testing.assert_allclose(r.equilibria[0].x, [1.5, 1.5 ** (1 / 3)], rtol=1e-12)
    # Jacobian [[-2, 0], [1, -3 x2^2]]: eigenvalues -2 and -3 * 1.5^(2/3).
    np.testing.assert_allclose(np.sort(r.equilibria[0].eigenvalues.real), np.sort([-2, -3 * 1.5 ** (2 / 3)]), rtol=1e-10)
    assert r.equilibria[0].kind == "stable"


def test_equilibria_bad_input():
    with pytest.raises(ValueError, match="window"):
        lure.equilibria(LORENZ, [(-1, 1)], parameters={"sigma": 10, "rho": 28, "beta": 1})
    with pytest.raises(ValueError, match="max_boxes"):
        lure.equilibria(["-x1"], [(-1, 1)], max_boxes=0)


def _kalman(a, b):
    n = a.shape[0]
    return np.hstack([np.linalg.matrix_power(a, k) @ b for k in range(n)])


def test_linearise_cart_pendulum_by_hand():
    M, m, l, g = 2.0, 0.5, 0.8, 9.81
    states = ["x2",
              "(u1 + m*l*x4^2*sin(x3) - m*g*sin(x3)*cos(x3)) / (M + m*sin(x3)^2)",
              "x4",
              "((M + m)*g*sin(x3) - cos(x3)*(u1 + m*l*x4^2*sin(x3))) / (l*(M + m*sin(x3)^2))"]
    r = lure.linearise(states, [0, 0, 0, 0], inputs=[0.0], outputs=["x1", "x3"],
                       parameters={"M": M, "m": m, "l": l, "g": g})
    # By hand at the upright (sin x3 ~ x3, cos x3 ~ 1, x4^2 terms second order, M + m sin^2 ~ M):
    #   x2' = (u - m g x3)/M,   x4' = ((M + m) g x3 - u)/(l M).
    a = np.array([[0, 1, 0, 0], [0, 0, -m * g / M, 0], [0, 0, 0, 1], [0, 0, (M + m) * g / (l * M), 0]])
    b = np.array([[0], [1 / M], [0], [-1 / (l * M)]])
    c = np.array([[1, 0, 0, 0], [0, 0, 1, 0]])
    np.testing.assert_allclose(r.a, a, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(r.b, b, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(r.c, c, atol=0)
    np.testing.assert_allclose(r.d, np.zeros((2, 1)), atol=0)
    # Eigenvalues 0, 0, +-sqrt((M + m) g/(M l)).
    w = math.sqrt((M + m) * g / (M * l))
    np.testing.assert_allclose(np.sort(r.eigenvalues.real), [-w, 0, 0, w], atol=1e-7)
    assert np.linalg.matrix_rank(_kalman(a, b)) == 4 and r.controllable is True
    assert np.linalg.matrix_rank(_kalman(a.T, c.T)) == 4 and r.observable is True
    assert r.is_equilibrium
    assert "Linearisation(" in repr(r)
    assert set(r.to_dict()) >= {"a", "b", "c", "d", "eigenvalues", "controllable", "observable"}


def test_linearise_hanging_pendulum_uncontrollable_and_no_outputs():
    # Two identical first-order lags driven by one input: A = -I, B = [1, 1]^T; the Kalman matrix
    # [B, AB] = [[1, -1], [1, -1]] has rank 1 (uncontrollable). The pendulum angle x3 with
    # x3' = x4, x4' = -a sin x3 at x3 = pi (by hand: d/dx3 (-a sin x3) = -a cos pi = a).
    a_ = 3.0
    states = ["-x1 + u1", "-x2 + u1", "x4", "-a*sin(x3)"]
    r = lure.linearise(states, {"x1": 0, "x2": 0, "x3": math.pi, "x4": 0}, inputs=[0.0], parameters={"a": a_})
    a = np.array([[-1, 0, 0, 0], [0, -1, 0, 0], [0, 0, 0, 1], [0, 0, a_, 0]])
    b = np.array([[1], [1], [0], [0]])
    np.testing.assert_allclose(r.a, a, atol=1e-14)
    np.testing.assert_allclose(r.b, b, atol=0)
    assert r.c is None and r.d is None and r.observable is None
    assert r.controllable is False
    assert np.linalg.matrix_rank(_kalman(a, b)) < 4


def test_linearise_off_equilibrium_and_bad_point():
    # f = (x2, x1^2 - 1) at (2, 0.5): not an equilibrium; A = [[0, 1], [2 x1, 0]] = [[0, 1], [4, 0]].
    r = lure.linearise(["x2", "x1^2 - 1"], [2.0, 0.5])
    np.testing.assert_allclose(r.a, [[0, 1], [4, 0]], atol=0)
    assert not r.is_equilibrium
    assert r.b is None and r.controllable is None
    with pytest.raises(ValueError, match="at"):
        lure.linearise(["x2", "-x1"], [1.0])
    with pytest.raises(ValueError, match="x2 missing"):
        lure.linearise(["x2", "-x1"], {"x1": 0})


def _n_saturation(e):
    # Textbook describing function of the unit saturation (slope 1, breakpoint 1).
    e = np.asarray(e, dtype=float)
    out = np.ones_like(e)
    big = e > 1
    s = 1 / e[big]
    out[big] = 2 / np.pi * (np.arcsin(s) + s * np.sqrt(1 - s * s))
    return out


# Folds of E|1 + N(E)G(jw)| = 1 (R = 1) for G = 4/(s^2 + 0.2 s + 1), the unit saturation: the
# roots of R(E, w) = 1, dR/dE = 0, solved with mpmath.findroot at 30 digits from (E, w) = (3, 1.48)
# and (1.5, 1.74).
FOLD_LOW, FOLD_HIGH = 1.47788414809840735969, 1.74076123928246652701


def test_forced_saturation_jump_resonance():
    plant = ([4.0], [1.0, 0.2, 1.0])
    r = lure.forced(plant, "saturation(breakpoint=1)", 1.0, (1.0, 2.0, 61))
    assert r.input_amplitude == 1.0
    assert len(r.response) == 61
    np.testing.assert_allclose([p.frequency for p in r.response], np.geomspace(1, 2, 61), rtol=1e-12)
    for p in r.response:
        w = p.frequency
        g = 4 / ((1j * w) ** 2 + 0.2j * w + 1)
        e = np.array([s.error_amplitude for s in p.solutions])
        n = _n_saturation(e)
        np.testing.assert_allclose(e * np.abs(1 + n * g), 1.0, rtol=0, atol=1e-9)
        np.testing.assert_allclose([s.output_amplitude for s in p.solutions], np.abs(n * e * g), rtol=1e-9)
        if FOLD_LOW + 1e-3 < w < FOLD_HIGH - 1e-3:
            assert len(p.solutions) == 3, w
            assert [s.stable for s in p.solutions] == [True, False, True]
        elif w < FOLD_LOW - 1e-3 or w > FOLD_HIGH + 1e-3:
            assert len(p.solutions) == 1, w
            assert p.solutions[0].stable
    freqs = sorted(j.frequency for j in r.jumps)
    np.testing.assert_allclose(freqs, [FOLD_LOW, FOLD_HIGH], rtol=1e-8)
    sweeps = {round(j.frequency, 3): j.sweep for j in r.jumps}
    # The three-solution band is (FOLD_LOW, FOLD_HIGH) (the counts above): the pair that merges
    # at the upper fold exists below it (met by a sweep of increasing frequency), the pair at the
    # lower fold above it (decreasing).
    assert sweeps[round(FOLD_HIGH, 3)] == "increasing" and sweeps[round(FOLD_LOW, 3)] == "decreasing"
    for j in r.jumps:
        # The solution jumped to: the other root of E|1 + N(E)G(jw_f)| = 1 at the fold frequency,
        # by a dense NumPy scan and bisection (the double root at the fold touches 1 without a
        # sign change, so the scan finds the simple root only).
        w = j.frequency
        g = 4 / ((1j * w) ** 2 + 0.2j * w + 1)
        big_r = lambda e: e * np.abs(1 + _n_saturation(e) * g) - 1  # noqa: E731
        es = np.linspace(1e-3, 20, 200001)
        v = big_r(es)
        idx = np.nonzero(np.sign(v[:-1]) * np.sign(v[1:]) < 0)[0]
        roots = []
        for i in idx:
            lo, hi = es[i], es[i + 1]
            for _ in range(80):
                mid = 0.5 * (lo + hi)
                if np.sign(big_r(np.array([mid]))[0]) == np.sign(big_r(np.array([lo]))[0]):
                    lo = mid
                else:
                    hi = mid
            roots.append(0.5 * (lo + hi))
        other = [e for e in roots if abs(e - j.error_amplitude) > 1e-3]
        assert len(other) == 1
        e_to = other[0]
        assert j.to_error_amplitude == pytest.approx(e_to, rel=1e-8)
        assert j.to_output_amplitude == pytest.approx(abs(_n_saturation(np.array([e_to]))[0] * e_to * g), rel=1e-8)
        e_f = j.error_amplitude
        assert j.from_output_amplitude == pytest.approx(abs(_n_saturation(np.array([e_f]))[0] * e_f * g), rel=1e-9)
    d = r.to_dict()
    assert set(d) >= {"input_amplitude", "response", "jumps"}
    assert set(d["response"][0]["solutions"][0]) >= {"error_amplitude", "output_amplitude", "output_phase", "stable"}
    assert set(d["jumps"][0]) >= {"frequency", "sweep", "from_output_amplitude", "to_output_amplitude"}
    assert "ForcedResponse(" in repr(r)


def test_forced_bad_input():
    with pytest.raises(ValueError, match="frequencies"):
        lure.forced(([4.0], [1, 0.2, 1]), "saturation(breakpoint=1)", 1.0, (2.0, 1.0))
    with pytest.raises(ValueError, match="amplitude"):
        lure.forced(([4.0], [1, 0.2, 1]), "saturation(breakpoint=1)", -1.0, (1.0, 2.0))
    with pytest.raises(ValueError, match="frequencies"):
        lure.forced(([4.0], [1, 0.2, 1]), "saturation(breakpoint=1)", 1.0, (1.0,))


@pytest.mark.parametrize("output,deadzone,gain", [(1.0, 0.5, 1.0), (2.0, 0.3, 3.0)])
def test_branch_relay_deadzone_fold(output, deadzone, gain):
    # Problem 7: G = gain/(s(s+2)(s+5)); the phase crossover is w180 = sqrt(10), where
    # |G| = gain/sqrt(10 * 14 * 35) = gain/70. The relay with dead zone has N(A) =
    # 4M/(pi A) sqrt(1 - (delta/A)^2), with the maximum 2M/(pi delta) at A = delta sqrt(2): the
    # fold (and the least gain with a cycle) is K gain/70 * 2M/(pi delta) = 1.
    plant = {"zeros": [], "poles": [0.0, -2.0, -5.0], "gain": gain}
    k_fold = 70 * math.pi * deadzone / (2 * output * gain)
    r = lure.branch(plant, lure.Element("relay", output=output, deadzone=deadzone), (0.5 * k_fold, 2 * k_fold, 41))
    assert len(r.df) == 41
    assert len(r.folds) == 1
    f = r.folds[0]
    assert f.gain == pytest.approx(k_fold, rel=1e-8)
    assert f.amplitude == pytest.approx(deadzone * math.sqrt(2), rel=1e-6)
    assert f.frequency == pytest.approx(math.sqrt(10), rel=1e-8)
    assert r.critical_gain == pytest.approx(k_fold, rel=1e-8)
    for p in r.df:
        # Below the fold: no cycle; above: two, the smaller unstable (amplitudes from
        # K gain/70 * N(A) = 1 solved in closed form: with q = (delta/A)^2,
        # 4 M K gain/(70 pi delta) sqrt(q (1 - q)) = 1).
        c = 70 * math.pi * deadzone / (4 * output * gain * p.gain)
        if p.gain < k_fold * (1 - 1e-9):
            assert len(p.cycles) == 0
        elif p.gain > k_fold * (1 + 1e-9):
            qs = np.array([(1 + math.sqrt(1 - 4 * c * c)) / 2, (1 - math.sqrt(1 - 4 * c * c)) / 2])
            amps = deadzone / np.sqrt(qs)
            assert len(p.cycles) == 2
            np.testing.assert_allclose(sorted(cy.amplitude for cy in p.cycles), amps, rtol=1e-8)
            assert [cy.stable for cy in sorted(p.cycles, key=lambda cy: cy.amplitude)] == [False, True]
    assert set(r.to_dict()) >= {"df", "folds", "critical_gain"}
    assert "GainBranches(" in repr(r)


def test_branch_bad_gains():
    with pytest.raises(ValueError, match="gain"):
        lure.branch(([1.0], [1, 7, 10, 0]), "relay(output=1, deadzone=0.5)", (-1.0, 2.0))


def test_equilibria_degenerate_and_non_isolated_are_not_claimed():
    # x1' = x1^3: a single degenerate zero at 0 (Jacobian 0): no certified isolated point is
    # claimed, the search says it is incomplete. x1' = x1 - x2, x2' = x2 - x1: the whole line
    # x1 = x2 is equilibria (not isolated), reported as an undecided manifold.
    r = lure.equilibria(["x1^3"], [(-1, 2)], max_boxes=200)
    assert not r.complete and r.equilibria == ()
    assert r.undecided.count >= 1
    line = lure.equilibria(["x1 - x2", "x2 - x1"], [(-1, 1), (-1, 1)], max_boxes=500)
    assert not line.complete and line.equilibria == ()
    assert line.undecided.sets[0].shape == "manifold"


def test_nstate_errors_name_the_field():
    with pytest.raises(ValueError, match="system.x1: depends on the time t"):
        lure.equilibria(["-x1 + sin(t)"], [(-1, 1)])
    with pytest.raises(ValueError, match="window.x1"):
        lure.equilibria(["-x1"], [(1, -1)])
    with pytest.raises(ValueError, match="unknown variable `k`"):
        lure.linearise(["-k*x1"], [0.0])
    with pytest.raises(ValueError, match="not finite at the point"):
        lure.linearise(["ln(x1)"], [-1.0])
    with pytest.raises(ValueError, match="Jacobian A is not finite"):
        lure.linearise(["sqrt(x1)"], [0.0])


def test_forced_relay_deadzone_satisfies_the_balance():
    # A discontinuous element: the relay with output M = 1 and dead zone delta = 0.2,
    # N(E) = 4M/(pi E) sqrt(1 - (delta/E)^2) for E > delta, 0 below (textbook formula). Every
    # solution must satisfy the balance E|1 + N(E)G(jw)| = R.
    r = lure.forced(([4.0], [1, 0.2, 1]), "relay(output=1, deadzone=0.2)", 0.5, (0.5, 3.0, 21))
    count = 0
    for p in r.response:
        g = 4 / ((1j * p.frequency) ** 2 + 0.2j * p.frequency + 1)
        for s in p.solutions:
            e = s.error_amplitude
            n = 4 / (np.pi * e) * np.sqrt(1 - (0.2 / e) ** 2) if e > 0.2 else 0.0
            assert e * abs(1 + n * g) == pytest.approx(0.5, abs=1e-9)
            assert s.output_amplitude == pytest.approx(abs(n * e * g), rel=1e-9)
            count += 1
    assert count >= 21
