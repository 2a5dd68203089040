"""Agreement with python-control where both compute the same thing.

python-control's three built-in describing functions are closed forms written independently of
lure (control/descfcn.py); `control.lyap` solves A X + X A^T + Q = 0 with SLICOT/SciPy, so
lure.lyap(A, Q).p (A^T P + P A = -Q) must equal control.lyap(A.T, Q).
"""
import numpy as np
import pytest

import lure

ct = pytest.importorskip("control")

AMPS = np.concatenate([np.linspace(0.05, 5.0, 400), np.geomspace(5.0, 1e4, 100)])


@pytest.mark.parametrize("ub", [1.0, 0.3, 7.5])
def test_saturation_matches_python_control(ub):
    want = ct.describing_function(ct.saturation_nonlinearity(ub), AMPS)
    got = lure.describing_function(lure.Element("saturation", breakpoint=ub), AMPS)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)


@pytest.mark.parametrize("gap", [0.4, 1.0, 3.0])
def test_backlash_matches_python_control(gap):
    # python-control's friction_backlash_nonlinearity(b): total gap b, slope 1 (play ±b/2).
    amps = AMPS[AMPS > gap / 2 * 1.0001]
    want = ct.describing_function(ct.friction_backlash_nonlinearity(gap), amps)
    got = lure.describing_function(f"backlash(gap={gap})", amps)
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-13)


@pytest.mark.parametrize("b,c", [(1.0, 0.2), (2.5, 1.0), (0.1, 0.01)])
def test_relay_hysteresis_matches_python_control(b, c):
    # relay_hysteresis_nonlinearity(b, c): output ±b, switching at ±c; lure's relay(output, hysteresis).
    amps = AMPS[AMPS > c]
    want = ct.describing_function(ct.relay_hysteresis_nonlinearity(b, c), amps)
    got = lure.describing_function(lure.Element("relay", output=b, hysteresis=c), amps)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)


def test_numeric_method_matches_python_control_closed_form():
    amps = np.linspace(0.3, 6.0, 50)
    want = ct.describing_function(ct.relay_hysteresis_nonlinearity(1.0, 0.2), amps)
    got = lure.describing_function("relay(output=1, hysteresis=0.2)", amps, method="numeric")
    np.testing.assert_allclose(got, want, rtol=1e-8, atol=1e-10)


def _stable(n, seed):
    rng = np.random.default_rng(seed)
    m = rng.uniform(-1, 1, (n, n))
    return m - np.eye(n) * (np.abs(m).sum(axis=1).max() + 1.0)


@pytest.mark.parametrize("n,seed", [(2, 1), (5, 2), (20, 3), (60, 4)])
def test_lyap_matches_python_control(n, seed):
    a = _stable(n, seed)
    rng = np.random.default_rng(seed + 100)
    r = rng.uniform(-1, 1, (n, n))
    q = r @ r.T + np.eye(n)
    want = ct.lyap(a.T, q)
    got = lure.lyap(a, q)
    np.testing.assert_allclose(got.p, want, rtol=1e-9, atol=1e-12 * np.abs(want).max())
    assert got.positive_definite and got.asymptotically_stable


def test_lyap_of_an_unstable_matrix_is_not_a_lyapunov_function():
    a = np.array([[1.0, 0.0], [0.0, -2.0]])
    got = lure.lyap(a)
    np.testing.assert_allclose(got.p, ct.lyap(a.T, np.eye(2)), rtol=1e-12)
    assert not got.asymptotically_stable and not got.positive_definite


def test_transfer_function_and_state_space_objects_are_plants():
    g = ct.tf([12], [1, 3, 2, 0])
    for plant in (g, ct.ss(g), ([12], [1, 3, 2, 0])):
        c = lure.analyze(plant, "saturation(breakpoint=1)").cycles[0]
        # Example 3: N(A) = 1/2 at w = sqrt(2), A from 2/pi (asin(1/A) + sqrt(1 - 1/A^2)/A) = 1/2
        # (mpmath, 30 digits: 2.47541447246708...).
        assert c.amplitude == pytest.approx(2.47541447246708, rel=1e-9)
        assert c.frequency == pytest.approx(2 ** 0.5, rel=1e-9)


def test_frequency_response_matches_python_control():
    g = ct.tf([1, 2], [1, 3, 3, 1])
    w = np.geomspace(1e-2, 1e2, 50)
    want = g(1j * w)
    np.testing.assert_allclose(lure.frequency_response(g, w), want, rtol=1e-12)
    np.testing.assert_allclose(lure.tf([1, 2], [1, 3, 3, 1])(1j * w), want, rtol=1e-12)


def test_discrete_time_systems_are_refused():
    with pytest.raises(ValueError, match="dt"):
        lure.analyze(ct.tf([1], [1, -0.5], 0.1), "saturation(breakpoint=1)")


def test_mimo_systems_are_refused():
    sys = ct.ss(np.diag([-1.0, -2.0]), np.eye(2), np.eye(2), np.zeros((2, 2)))
    with pytest.raises(ValueError, match="ninputs|single-input"):
        lure.analyze(sys, "saturation(breakpoint=1)")


def test_uncertified_lyap_matches_python_control():
    a = _stable(30, 7)
    got = lure.lyap(a, certify=False)
    want = ct.lyap(a.T, np.eye(30))
    np.testing.assert_allclose(got.p, want, rtol=1e-9, atol=1e-12 * np.abs(want).max())
    assert got.positive_definite and got.asymptotically_stable is None and not got.stability_decided


def test_scipy_lti_objects_are_plants():
    from scipy import signal

    for plant in (signal.TransferFunction([12], [1, 3, 2, 0]), signal.ZerosPolesGain([], [0, -1, -2], 12)):
        c = lure.analyze(plant, "saturation(breakpoint=1)").cycles[0]
        assert c.amplitude == pytest.approx(2.47541447246708, rel=1e-9)
