r"""Nonlinear design: sliding mode, anti-windup, relay autotuning, describing-function
compensation (the ``lure design`` commands)."""
from __future__ import annotations

from typing import Any, Optional, Sequence, Union

from . import _lure
from . import Element, Record, _element_spec, _floats, _number, _plant_spec

__all__ = ["sliding", "antiwindup", "autotune", "compensate",
           "SlidingDesign", "AntiWindupComparison", "Autotune", "Compensation"]


class SlidingDesign(Record):
    """A sliding-mode run: ``surface``, ``coefficients``, ``time_constants`` (of the motion on
    s = 0), ``reaching_time``, ``sliding_start``, ``chattering`` (amplitude_s, amplitude_y,
    frequency, predicted), arrays ``t, s, u, y``. A run stopped by Zeno behaviour or the switch
    budget has instead ``zeno`` or ``switch_budget`` and a ``note``."""

    _show = ("surface", "reaching_time", "sliding_start", "chattering")


class AntiWindupComparison(Record):
    """Step responses through the saturated actuator: ``responses``, one per rule (none,
    clamping, back-calculation), each with overshoot_percent, settling_time, iae, ... and arrays
    t, y, u; ``step``, the reference step."""

    _show = ("step", "responses")


class Autotune(Record):
    """Relay-feedback autotuning: the relay ``amplitude`` and ``period`` measured, the ultimate
    gain and frequency ``estimate`` (describing function) and ``exact``, PID ``tunings``."""

    _show = ("amplitude", "period", "estimate", "exact")


class Compensation(Record):
    """The smallest ``gain``, ``lag`` or ``lead`` change that stops the predicted hunting with
    the margin, each verified by simulation."""

    _show = ("critical_gain", "hunting", "gain", "lag", "lead")


def sliding(plant: Any, amplitude: float, *, lam: Optional[float] = None, form: Optional[str] = None,
            coefficients: Optional[Sequence[float]] = None, boundary_layer: Optional[float] = None,
            actuator_delay: float = 0.0, actuator_lag: float = 0.0, actuator_lag_order: int = 1,
            disturbance: Optional[str] = None, x0: Optional[Sequence[float]] = None,
            t_end: float = 10.0) -> SlidingDesign:
    r"""Sliding-mode control :math:`u = -M\,\mathrm{sgn}(s)` (or :math:`-M\,\mathrm{sat}(s/\phi)`
    with ``boundary_layer`` φ) of the plant :math:`b_0/P(s)` in phase variables. The surface is
    ``lam`` λ with ``form`` "rate" (:math:`s = (d/dt + \lambda)^{n-1} x`) or "position", or
    ``coefficients``; ``disturbance`` is an expression in ``t`` matched with the input."""
    if isinstance(actuator_lag_order, bool) or int(actuator_lag_order) != actuator_lag_order:
        raise ValueError("actuator_lag_order must be an integer 1..8 (got %r)" % (actuator_lag_order,))
    return SlidingDesign(_lure.design_sliding(
        _plant_spec(plant), _number(amplitude, "amplitude"),
        None if lam is None else _number(lam, "lam"), form,
        None if coefficients is None else _floats(coefficients, "coefficients"),
        None if boundary_layer is None else _number(boundary_layer, "boundary_layer"),
        _number(actuator_delay, "actuator_delay"), _number(actuator_lag, "actuator_lag"), int(actuator_lag_order),
        disturbance, None if x0 is None else _floats(x0, "x0"), _number(t_end, "t_end")))


def antiwindup(plant: Any, kp: float, ti: float, u_min: float, u_max: float, *, td: float = 0.0, n: float = 10.0,
               step: float = 1.0, t_end: float = 50.0, tracking_time: Optional[float] = None) -> AntiWindupComparison:
    r"""PI(D) control :math:`K_p(1 + 1/(T_i s) + T_d s/(1 + T_d s/N))` through an actuator saturated
    at ``[u_min, u_max]``: the step response without anti-windup, with clamping and with
    back-calculation (tracking time :math:`T_t`, default :math:`\sqrt{T_iT_d}` or :math:`T_i/2`)."""
    return AntiWindupComparison(_lure.design_antiwindup(
        _plant_spec(plant), _number(kp, "kp"), _number(ti, "ti"), _number(u_min, "u_min"), _number(u_max, "u_max"),
        _number(td, "td"), _number(n, "n"), _number(step, "step"), _number(t_end, "t_end"),
        None if tracking_time is None else _number(tracking_time, "tracking_time")))


def autotune(plant: Any, amplitude: float = 1.0, hysteresis: float = 0.0, t_end: Optional[float] = None, *,
             delay: Optional[float] = None) -> Autotune:
    r"""Relay-feedback experiment (Åström–Hägglund): the oscillation of amplitude :math:`a` under a
    relay of output :math:`d` gives :math:`K_u \approx 4d/(\pi a)` and :math:`T_u`; compared with
    the exact ultimate point, and Ziegler–Nichols-type PID settings."""
    return Autotune(_lure.design_autotune(_plant_spec(plant, delay), _number(amplitude, "amplitude"),
                                          _number(hysteresis, "hysteresis"),
                                          None if t_end is None else _number(t_end, "t_end")))


def compensate(plant: Any, element: Union[Element, str], margin: float = 2.0, *,
               delay: Optional[float] = None) -> Compensation:
    r"""The smallest gain reduction, lag or lead compensator :math:`C(s)` such that
    ``margin`` × :math:`C G` does not meet the :math:`-1/N(A)` locus (so the predicted limit
    cycle disappears), each verified by a simulation of the compensated loop."""
    return Compensation(_lure.design_compensate(_plant_spec(plant, delay), _element_spec(element),
                                                _number(margin, "margin")))
