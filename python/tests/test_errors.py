"""Bad input is a ValueError naming the field; numerical failures are LureError; no panic
reaches Python (a deliberate one inside a guarded call becomes LureError)."""
import math

import numpy as np
import pytest

import lure

G = ([12], [1, 3, 2, 0])
SAT = "saturation(breakpoint=1)"


@pytest.mark.parametrize("call,field", [
    (lambda: lure.Element("saturaton", breakpoint=1), "unknown nonlinearity kind"),
    (lambda: lure.Element("saturation", brekpoint=1), "brekpoint"),
    (lambda: lure.Element("saturation", breakpoint=-1), "breakpoint"),
    (lambda: lure.Element("saturation", breakpoint=math.nan), "breakpoint"),
    (lambda: lure.Element("relay", output=1, hysteresis=-0.2), "hysteresis"),
    (lambda: lure.Element("saturation", breakpoint=[1, 2]), "element.breakpoint"),
    (lambda: lure.Element("custom", expr="x +* 2"), "element"),
    (lambda: lure.Element("custom", expr="+".join(["x"] * 3000)), "limit"),
    (lambda: lure.Element.parse("saturation(breakpoint=1"), "element"),
    (lambda: lure.describing_function(SAT, [1.0, -2.0]), "amplitudes[1]"),
    (lambda: lure.describing_function(SAT, [1.0, math.inf]), "amplitudes[1]"),
    (lambda: lure.describing_function(SAT, [0.0]), "amplitudes[0]"),
    (lambda: lure.describing_function(SAT, "abc"), "amplitudes"),
    (lambda: lure.describing_function(SAT, [1.0], method="exact"), "method"),
    (lambda: lure.describing_function("custom(expr=\"x^3\")", [1.0], method="analytic"), "method"),
    (lambda: lure.describing_function(42, [1.0]), "element"),
    (lambda: lure.dual_input("backlash(gap=1)", [1.0], 0.2), "bias"),
    (lambda: lure.dual_input(SAT, [1.0], math.nan), "bias"),
    (lambda: lure.analyze(([1], [0, 0]), SAT), "den"),
    (lambda: lure.analyze(([1, 2, 3], [1, 1]), SAT), "plant"),
    (lambda: lure.analyze(([1], [1, math.nan]), SAT), "den[1]"),
    (lambda: lure.analyze(([1], []), SAT), "den"),
    (lambda: lure.analyze({"num": [1]}, SAT), "plant.den"),
    (lambda: lure.analyze({"poles": [-1 + 1j]}, SAT), "poles[0]"),
    (lambda: lure.analyze({"poles": [-1], "zeros": ["a"]}, SAT), "plant.zeros"),
    (lambda: lure.analyze({"num": [1], "den": [1, 1], "gains": 2}, SAT), "plant.gains"),
    (lambda: lure.analyze(G, SAT, delay=-1), "delay"),
    (lambda: lure.analyze(G, SAT, delay="x"), "plant.delay"),
    (lambda: lure.analyze("12/(s^3)", SAT), "plant"),
    (lambda: lure.analyze({"A": [[0, 1]], "B": [0, 1], "C": [1, 0]}, SAT), "plant.A"),
    (lambda: lure.analyze({"A": [[0, 1], [-1, -1]], "B": [0, 1, 2], "C": [1, 0]}, SAT), "plant.B"),
    (lambda: lure.simulate(G, SAT, t_end=-1), "t_end"),
    (lambda: lure.simulate(G, SAT, t_end=math.inf), "t_end"),
    (lambda: lure.simulate(G, SAT, t_end=10, dt=1e-9), "dt"),
    (lambda: lure.simulate(G, SAT, y0=math.nan), "y0"),
    (lambda: lure.portrait(("x2", "-x1 +"),), "x2"),
    (lambda: lure.portrait(("x2",)), "system"),
    (lambda: lure.portrait(("x2", "-x1"), window=((1, -1), (-1, 1))), "window"),
    (lambda: lure.portrait(("x2", "-x1"), window=(1, 2)), "window"),
    (lambda: lure.portrait(("x2", "-x1"), trajectories=10 ** 6), "trajectories"),
    (lambda: lure.portrait({"x1": "x2", "x3": "0"}), "system.x3"),
    (lambda: lure.lyap([[0, 1], [-2]]), "A"),
    (lambda: lure.lyap([[0, 1, 2], [-2, -3, 0]]), "A"),
    (lambda: lure.lyap([[0, math.nan], [-2, -3]]), "A: entry (1, 2)"),
    (lambda: lure.lyap([[0, 1], [-2, -3]], [[1, 2], [0, 1]]), "symmetric"),
    (lambda: lure.lyap([[0, 1], [-2, -3]], np.eye(3)), "Q"),
    (lambda: lure.lyap(np.eye(201) * -1.0), "limit"),
    (lambda: lure.vdot(("x2", "-x1"), "x1^2 +"), "v"),
    (lambda: lure.vdot(("x2", "-x1"), 3), "v"),
    (lambda: lure.roa(("x2", "-x1 - x2"), p=[[1, 0], [0]]), "p"),
    (lambda: lure.sector(G, 2, 1), "sector"),
    (lambda: lure.sector(G, 0, math.nan), "sector"),
    (lambda: lure.sector(G, 0), "k1 and k2"),
    (lambda: lure.sector(G, element="backlash(gap=1)"), "memory"),
    (lambda: lure.design.sliding(([1], [1, 0, 0]), 1.0), "lam"),
    (lambda: lure.design.sliding(([1], [1, 0, 0]), 1.0, lam=1, form="speed"), "form"),
    (lambda: lure.design.sliding(([1], [1, 0, 0]), 1.0, lam=1, actuator_lag_order=9), "actuator_lag_order"),
    (lambda: lure.design.sliding(([1], [1, 0, 0]), 1.0, lam=1, disturbance="sin(t"), "disturbance"),
    (lambda: lure.design.antiwindup(([1], [1, 1]), 1.0, -1.0, -1, 1), "ti"),
    (lambda: lure.design.autotune(([1], [1, 1]), amplitude=1e-200), "amplitude"),
    (lambda: lure.design.compensate(([1], [1, 1]), SAT), "compensate"),
])
def test_bad_input_is_a_value_error_naming_the_field(call, field):
    with pytest.raises(ValueError) as e:
        call()
    assert field.lower() in str(e.value).lower(), str(e.value)


def test_a_panic_inside_the_library_becomes_lure_error():
    with pytest.raises(lure.LureError, match="internal error"):
        lure._lure._panic_for_test()
    # The module keeps working afterwards.
    assert lure.describing_function(SAT, 0.5) == 1.0


def test_lure_error_is_a_runtime_error():
    assert issubclass(lure.LureError, RuntimeError)
    assert not issubclass(lure.LureError, ValueError)


@pytest.mark.parametrize("x", [1e-300, 1e-30, 1e30, 1e300])
def test_extreme_amplitudes_give_finite_answers(x):
    for e in ("saturation(breakpoint=1)", "relay(output=1, hysteresis=0.2)", "backlash(gap=0.4)", "cubic(gain=1)",
              "deadzone(half_width=0.5)", "quantizer(step=0.5)"):
        try:
            n = lure.describing_function(e, [x])
        except lure.LureError:
            continue  # a numerical failure is reported, never a panic
        assert np.all(np.isfinite(n)), (e, x, n)


@pytest.mark.parametrize("plant,element", [
    (([1], [1, 0, 0]), "relay(output=1)"),           # double integrator with an ideal relay
    (([1], [1, -1]), "saturation(breakpoint=1)"),    # unstable first-order plant
    (([1e12], [1, 3, 2, 0]), "saturation(breakpoint=1e-12)"),  # rescaled Example 3
    (([1], [1, 0]), "deadzone(half_width=1e-300)"),
    (([-12], [1, 3, 2, 0]), "saturation(breakpoint=1)"),  # negative gain
    (([1], [1, 1]), "custom(expr=\"x - x^3/3\")"),
])
def test_degenerate_loops_answer_or_raise_but_never_panic(plant, element):
    try:
        r = lure.analyze(plant, element)
    except (ValueError, lure.LureError):
        return
    for c in r.cycles:
        assert math.isfinite(c.amplitude) and math.isfinite(c.frequency)
        assert (c.exact is None) == (c.exact_missing_reason is not None)


def test_results_are_frozen():
    r = lure.analyze(G, SAT)
    with pytest.raises(AttributeError):
        r.critical_gain = 1.0
    with pytest.raises(ValueError):
        r.cycles[0].exact.floquet[0] = 0.0
    with pytest.raises(AttributeError):
        lure.Element("saturation", breakpoint=1).kind = "relay"
