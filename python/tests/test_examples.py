"""The chapter's examples through the bindings, against values computed independently here with
SciPy (closed forms solved by brentq; the loop integrated by solve_ivp with event location), and
the API's plant forms, shapes and records."""
import math

import numpy as np
import pytest

import lure

scipy = pytest.importorskip("scipy")
from scipy.integrate import solve_ivp  # noqa: E402
from scipy.optimize import brentq  # noqa: E402


def sat_df(a):
    return 2 / np.pi * (np.arcsin(1 / a) + np.sqrt(1 - 1 / a**2) / a)


def test_example3_against_the_closed_form():
    # G(j sqrt 2) = -2, so the cycle is at N(A) = 1/2.
    a = brentq(lambda x: sat_df(x) - 0.5, 1.0001, 100, xtol=1e-15)
    r = lure.analyze(([12], [1, 3, 2, 0]), "saturation(breakpoint=1)")
    assert len(r.cycles) == 1
    c = r.cycles[0]
    assert c.amplitude == pytest.approx(a, rel=1e-10)
    assert c.frequency == pytest.approx(math.sqrt(2), rel=1e-12)
    assert c.stable and r.critical_gain == pytest.approx(0.5, rel=1e-12)


def relay_loop_amplitude(k, m, h, t_end=200.0):
    """Half peak-to-peak of e on the settled oscillation of k/(s(s+1)(s+2)) with a relay of output
    m and hysteresis h (switch up at e = h, down at e = -h), by solve_ivp with switching events."""
    # Controllable canonical form of k/(s^3 + 3 s^2 + 2 s): y = k x1.
    def f(t, x, u):
        return [x[1], x[2], -2 * x[1] - 3 * x[2] + u]

    x = np.array([0.1 / k, 0.0, 0.0])
    u, t, es, ts = m, 0.0, [], []  # e = -y = -0.1 < h: the relay starts at +m after its history
    u = -m
    while t < t_end:
        thr = -h if u > 0 else h

        def ev(t, x, u=u, thr=thr):
            return -k * x[0] - thr
        ev.terminal = True
        sol = solve_ivp(f, (t, t_end), x, args=(u,), events=ev, rtol=1e-11, atol=1e-13, dense_output=True, max_step=0.05)
        es.extend(-k * sol.y[0])
        ts.extend(sol.t)
        t, x = sol.t[-1], sol.y[:, -1]
        if sol.status == 1:
            u = -u
    ts, es = np.array(ts), np.array(es)
    tail = es[ts > 0.75 * t_end]
    return (tail.max() - tail.min()) / 2


def test_example4_prediction_and_exact_orbit_against_independent_values():
    m, h = 1.0, 0.2
    g = lambda w: 6 / (1j * w * (1j * w + 1) * (1j * w + 2))  # noqa: E731
    # -1/N(A) has imaginary part -pi h / (4 M): the crossing frequency solves Im G = -pi h/4.
    w = brentq(lambda w: g(w).imag + np.pi * h / (4 * m), 0.5, 3.0, xtol=1e-15)
    a = math.hypot(-g(w).real * 4 * m / np.pi, h)  # Re -1/N = -(pi/4M) sqrt(A^2 - h^2)
    r = lure.analyze(([6], [1, 3, 2, 0]), lure.Element("relay", output=m, hysteresis=h))
    c = r.cycles[0]
    assert c.frequency == pytest.approx(w, rel=1e-10)
    assert c.amplitude == pytest.approx(a, rel=1e-10)
    exact = relay_loop_amplitude(6.0, m, h)
    assert c.exact.amplitude == pytest.approx(exact, rel=2e-4)
    assert c.exact.stable
    s = lure.simulate(([6], [1, 3, 2, 0]), "relay(output=1, hysteresis=0.2)", t_end=100)
    assert s.oscillation.amplitude == pytest.approx(exact, rel=2e-4)


def test_rescaled_example3_scales_the_amplitude():
    # Saturation at S = 1e-3 and gain 12: the cycle is at A = 1e-3 x Example 3's.
    a = brentq(lambda x: sat_df(x) - 0.5, 1.0001, 100, xtol=1e-15) * 1e-3
    c = lure.analyze(([12], [1, 3, 2, 0]), "saturation(breakpoint=1e-3)").cycles[0]
    assert c.amplitude == pytest.approx(a, rel=1e-9)


def test_plant_forms_agree():
    e = "saturation(breakpoint=1)"
    forms = [
        ([12], [1, 3, 2, 0]),
        (np.array([12.0]), np.array([1.0, 3.0, 2.0, 0.0])),
        {"num": [12], "den": [1, 3, 2, 0]},
        {"poles": [0, -1, -2], "gain": 12},
        lure.tf([12], [1, 3, 2, 0]),
        lure.zpk([], [0, -1, -2], 12),
        # Controllable canonical form of 12/(s^3 + 3 s^2 + 2 s).
        {"A": [[0, 1, 0], [0, 0, 1], [0, -2, -3]], "B": [0, 0, 1], "C": [12, 0, 0], "D": 0},
    ]
    amps = [lure.analyze(p, e).cycles[0].amplitude for p in forms]
    np.testing.assert_allclose(amps, amps[0], rtol=1e-9)


def test_state_space_with_feedthrough_and_zero():
    # G = (s + 3)/(s^2 + 3 s + 2) + 0.5 = (0.5 s^2 + 2.5 s + 4)/(s^2 + 3 s + 2).
    ss = {"A": [[0, 1], [-2, -3]], "B": [0, 1], "C": [3, 1], "D": 0.5}
    w = np.geomspace(0.01, 100, 30)
    s = 1j * w
    np.testing.assert_allclose(lure.frequency_response(ss, w), (0.5 * s**2 + 2.5 * s + 4) / (s**2 + 3 * s + 2), rtol=1e-12)


def test_delay_is_applied():
    w = np.array([0.3, 1.0, 4.0])
    g0 = lure.frequency_response(([1], [1, 1]), w)
    g1 = lure.frequency_response(([1], [1, 1]), w, delay=0.5)
    np.testing.assert_allclose(g1, g0 * np.exp(-0.5j * w), rtol=1e-13)
    assert lure.tf([1], [1, 1], delay=0.5).delay == 0.5


def test_describing_function_keeps_the_shape():
    a = np.linspace(0.5, 5, 12).reshape(3, 4)
    n = lure.describing_function("saturation(breakpoint=1)", a)
    assert n.shape == (3, 4) and n.dtype == complex
    np.testing.assert_allclose(n.real[a > 1], sat_df(a[a > 1]), rtol=1e-13)
    assert lure.describing_function("saturation(breakpoint=1)", 0.5) == 1.0
    assert isinstance(lure.describing_function("saturation(breakpoint=1)", 2.0), complex)


def test_element_forms_and_characteristic():
    a = lure.Element("saturation", slope=2, breakpoint=0.5)
    b = lure.Element.parse("saturation(slope=2, breakpoint=0.5)")
    x = np.array([-2.0, -0.25, 0.0, 0.3, 5.0])
    np.testing.assert_array_equal(a(x), [-1.0, -0.5, 0.0, 0.6, 1.0])
    np.testing.assert_array_equal(a(x), b(x))
    assert a.sector == (0.0, 2.0) and b.kind == "saturation" and a.odd and not a.has_memory
    assert lure.Element("backlash", gap=1).sector is None
    assert lure.Element("cubic").sector == (0.0, math.inf)
    assert repr(a) == "Element('saturation', slope=2.0, breakpoint=0.5)"


def test_records_repr_and_to_dict():
    r = lure.analyze(([12], [1, 3, 2, 0]), "saturation(breakpoint=1)")
    text = repr(r)
    assert text.startswith("Analysis(") and "amplitude=2.47541" in text and "frequency=1.41421" in text
    d = r.to_dict()
    assert d["limit_cycles"][0]["n"] == {"re": 0.5, "im": 0.0}
    d["critical_gain"] = 7.0  # a copy
    assert r.critical_gain == 0.5
    assert r.cycles[0].n == 0.5 + 0j
    assert isinstance(r.cycles[0].exact.floquet, np.ndarray) and r.cycles[0].exact.floquet.dtype == complex


def test_portrait_vdot_roa_of_the_damped_pendulum():
    sys = ("x2", "-x2 - 10*sin(x1)")
    p = lure.portrait(sys, window=((-7, 7), (-6, 6)))
    # Equilibria at k pi: foci at even k (eigenvalues -1/2 ± j sqrt(39)/2), saddles at odd k.
    assert [e.kind for e in p.equilibria] == ["stable_focus", "saddle", "stable_focus", "saddle", "stable_focus"]
    np.testing.assert_allclose([e.x[0] for e in p.equilibria], np.arange(-2, 3) * math.pi, atol=1e-12)
    np.testing.assert_allclose([e.x[1] for e in p.equilibria], 0.0, atol=1e-12)
    np.testing.assert_allclose(sorted(p.equilibria[2].eigenvalues.imag), [-math.sqrt(39) / 2, math.sqrt(39) / 2], rtol=1e-9)
    # V = x1^2 + x2^2: dV/dt = 2 x1 x2 - 2 x2^2 - 20 x2 sin x1 is not negative definite.
    v = lure.vdot(sys, "x1^2 + x2^2", window=((-7, 7), (-6, 6)))
    assert not v.negative_definite
    x1, x2 = v.counterexample
    assert 2 * x1 * x2 - 2 * x2**2 - 20 * x2 * math.sin(x1) >= 0
    roa = lure.roa(sys, window=((-7, 7), (-6, 6)))
    assert roa.c > 0 and roa.p.shape == (2, 2)


def test_system_text_reaches_the_expression_parser_verbatim():
    # A system reaches the analysis as the text of a system file: quotes, backslashes and
    # control characters in an expression must reach the expression parser unchanged.
    # x1' = x2, x2' = -x1 - x2 (written over two lines): eigenvalues (-1 ± j sqrt(3))/2 (the
    # roots of s^2 + s + 1), a stable focus at the origin.
    p = lure.portrait(("x2", "-x1\n\t- x2"), trajectories=0)
    assert [e.kind for e in p.equilibria] == ["stable_focus"]
    np.testing.assert_allclose(sorted(p.equilibria[0].eigenvalues.imag), [-math.sqrt(3) / 2, math.sqrt(3) / 2],
                               rtol=1e-12)
    np.testing.assert_allclose(p.equilibria[0].eigenvalues.real, -0.5, rtol=1e-12)
    for bad in ('-x1 + "x2"', "-x1 + \\x2", 'x1"\n[window]\nx1 = [0, 1]\n"'):
        with pytest.raises(ValueError, match="system.x2: cannot parse"):
            lure.portrait(("x2", bad))


def test_design_autotune_of_a_first_order_plant_with_dead_time():
    # Relay output 1 before e^{-s}/(s + 1): the exact oscillation amplitude is 1 - e^{-1}
    # (the output rises for one dead time after each switch).
    r = lure.design.autotune(lure.tf([1], [1, 1], delay=1.0))
    assert r.amplitude == pytest.approx(1 - math.exp(-1), rel=1e-6)
    assert r.exact is not None and r.estimate.gain > 0
