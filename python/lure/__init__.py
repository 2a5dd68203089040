r"""lure — analysis of nonlinear feedback (Lur'e) loops from Python.

A linear plant :math:`G(s) = N(s)/D(s)\,e^{-sT}` with a static or hysteretic element :math:`f` in
unity negative feedback, :math:`e = r - y`, :math:`u = f(e)`; and planar systems
:math:`\dot x = f(x)`. Every computation is done by the Rust library ``lure`` (the same code as
the ``lure`` command); this package converts inputs and results.

Entry points (each returns a frozen record with ``.to_dict()`` unless stated):

========================  ==================================================================
``Element``               a nonlinearity, ``Element("saturation", breakpoint=1)``
``describing_function``   :math:`N(A)` at an array of amplitudes (complex NumPy array)
``dual_input``            :math:`N_1(A, B)` and the mean :math:`F_0(A, B)` for a bias ``B``
``plant``                 poles, zeros, phase crossovers and real-axis crossings of :math:`G`
``analyze``               predicted limit cycles, their stability, the exact periodic orbits,
                          the critical gain
``simulate``              event-exact closed-loop response (NumPy arrays ``t, e, u, y``)
``portrait``              equilibria, their kinds, limit cycles of a planar system
``lyap``                  :math:`A^TP + PA = -Q` with a certificate (P as a NumPy array)
``vdot``                  :math:`\dot V = \nabla V\cdot f` and its sign on a window
``roa``                   certified region of attraction :math:`\{x^TPx \le c\}`
``sector``                circle and Popov criteria for a sector, the Hurwitz sector
``equilibria``            certified equilibria of an n-state system in a window, their kinds
``linearise``             A, B, C, D of an n-state system at a point, controllability
``forced``                describing-function forced response to R sin ωt, the jumps
``branch``                predicted cycles over a range of loop gains, folds, critical gain
``design``                ``design.sliding``, ``design.antiwindup``, ``design.autotune``,
                          ``design.compensate``
========================  ==================================================================

Plants are accepted as ``(num, den)`` (descending powers of :math:`s`), as a dict with
``num``/``den`` or ``poles``/``zeros``/``gain``, as :func:`tf` / :func:`zpk` objects, or as any
object with ``num``/``den`` attributes (a python-control ``TransferFunction``), ``zeros``/``poles``/``gain``
(SciPy's ``ZerosPolesGain``) or ``A, B, C, D``
(a python-control ``StateSpace``, single input and output). A dead time is ``delay=T``.

Bad input raises :class:`ValueError` naming the field; a numerical failure raises
:class:`LureError` (a :class:`RuntimeError`).
"""
from __future__ import annotations

import math
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _lure
from ._lure import LureError
from ._records import Record

__version__ = _lure.__version__

__all__ = [
    "Element",
    "LureError",
    "Record",
    "Plant",
    "tf",
    "zpk",
    "describing_function",
    "dual_input",
    "plant",
    "frequency_response",
    "analyze",
    "simulate",
    "portrait",
    "lyap",
    "vdot",
    "roa",
    "sector",
    "equilibria",
    "linearise",
    "forced",
    "branch",
    "design",
    "Analysis",
    "Cycle",
    "ExactOrbit",
    "Simulation",
    "Portrait",
    "Lyapunov",
    "VdotCheck",
    "RegionOfAttraction",
    "SectorAnalysis",
    "PlantInfo",
    "Equilibria",
    "Equilibrium",
    "Linearisation",
    "ForcedResponse",
    "ForcedSolution",
    "FrequencyPoint",
    "Jump",
    "SolutionBand",
    "GainBranches",
    "GainPoint",
    "GainFold",
    "BranchCycle",
]

# ---------------------------------------------------------------------------------------------
# Elements


class Element:
    r"""A nonlinearity of lure's catalogue.

    ``Element(kind, **parameters)`` or ``Element.parse("kind(name=value, ...)")``; a string
    of that form is accepted wherever an element is. Kinds and parameters:

    ============  ====================================================  ==========================
    kind          parameters (defaults)                                 :math:`f(x)`
    ============  ====================================================  ==========================
    saturation    ``slope`` K (1); ``breakpoint`` S or ``output_limit``  :math:`K x` for
                                                                        :math:`|x| \le S`, else
                                                                        :math:`\pm KS`
    deadzone      ``slope`` K (1), ``half_width`` δ                     0 for :math:`|x|\le\delta`,
                                                                        :math:`K(x-\delta\,\mathrm{sgn}\,x)`
    relay         ``output`` M (1), ``deadzone`` δ (0), ``hysteresis``   :math:`\{-M, 0, M\}`,
                  h (0)                                                 switching at
                                                                        :math:`\pm(\delta \pm h)`
    backlash      ``slope`` K (1), ``gap`` b                            play :math:`\pm b/2`
    coulomb       ``force`` F (1), ``viscous`` c (0)                    :math:`F\,\mathrm{sgn}\,x + cx`
    quantizer     ``step`` q                                            :math:`q\,\mathrm{round}(x/q)`
    square_law    ``gain`` c (1)                                        :math:`c x|x|`
    cubic         ``gain`` c (1)                                        :math:`c x^3`
    custom        ``expr``, an expression in ``x``                      e.g. ``"x - x^3/3"``
    ============  ====================================================  ==========================

    Raises :class:`ValueError` (naming the parameter) for an unknown kind or parameter or an
    invalid value.
    """

    __slots__ = ("_kind", "_params", "_text", "_info")

    def __init__(self, kind: str, /, **params: Union[float, str]):
        if not isinstance(kind, str):
            raise ValueError("element: the kind must be a string (got %r)" % (kind,))
        clean: Dict[str, Union[float, str]] = {}
        for k, v in params.items():
            if isinstance(v, bool) or not isinstance(v, (int, float, str, np.floating, np.integer)):
                raise ValueError("element.%s must be a number or a string (got %r)" % (k, v))
            clean[k] = v if isinstance(v, str) else float(v)
        object.__setattr__(self, "_kind", kind)
        object.__setattr__(self, "_params", clean)
        object.__setattr__(self, "_text", None)
        object.__setattr__(self, "_info", _lure.element_info(self._spec()))

    @classmethod
    def parse(cls, text: str) -> "Element":
        """An element from its inline form, e.g. ``"relay(output=1, hysteresis=0.2)"``."""
        if not isinstance(text, str):
            raise ValueError("element must be a string like 'saturation(breakpoint=1)' (got %r)" % (text,))
        self = cls.__new__(cls)
        object.__setattr__(self, "_text", text)
        object.__setattr__(self, "_params", {})
        info = _lure.element_info(text)
        object.__setattr__(self, "_kind", info["kind"])
        object.__setattr__(self, "_info", info)
        return self

    def _spec(self) -> Any:
        if self._text is not None:
            return self._text
        return (self._kind, list(self._params.items()))

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("Element is frozen")

    @property
    def kind(self) -> str:
        """The kind's name."""
        return self._kind

    @property
    def params(self) -> Dict[str, Union[float, str]]:
        """The parameters as given (empty for a parsed element: see ``repr``)."""
        return dict(self._params)

    @property
    def has_memory(self) -> bool:
        """True for a hysteretic element (relay with hysteresis, backlash)."""
        return bool(self._info["has_memory"])

    @property
    def odd(self) -> bool:
        """True when :math:`f(-x) = -f(x)`."""
        return bool(self._info["odd"])

    @property
    def sector(self) -> Optional[Tuple[float, float]]:
        r"""The sector :math:`(k_1, k_2)` with :math:`k_1x^2 \le xf(x) \le k_2x^2` (``math.inf`` when
        unbounded), None for an element with memory."""
        s = self._info["sector"]
        return None if s is None else (s["k1"], s["k2"])

    def __call__(self, x: Any) -> np.ndarray:
        """The static characteristic :math:`f(x)` (NaN where memory makes it multivalued)."""
        a = np.asarray(x, dtype=float)
        out = np.array(_lure.element_eval(self._spec(), a.ravel().tolist()), dtype=float)
        return out.reshape(a.shape)

    def __repr__(self) -> str:
        if self._text is not None:
            return "Element.parse(%r)" % self._text
        args = "".join(", %s=%r" % (k, v) for k, v in self._params.items())
        return "Element(%r%s)" % (self._kind, args)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Element) and other._spec() == self._spec()

    def __hash__(self) -> int:
        return hash(repr(self))


def _element_spec(element: Any) -> Any:
    if isinstance(element, Element):
        return element._spec()
    if isinstance(element, str):
        return element
    raise ValueError("element must be a lure.Element or a string like 'saturation(breakpoint=1)' (got %r)" % (element,))


# ---------------------------------------------------------------------------------------------
# Plants


def _floats(v: Any, field: str) -> List[float]:
    try:
        a = np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("%s must be a sequence of numbers (got %r)" % (field, v)) from None
    a = np.squeeze(a) if a.ndim > 1 else a
    if a.ndim == 0:
        a = a.reshape(1)
    if a.ndim != 1:
        raise ValueError("%s must be one-dimensional (got shape %s)" % (field, a.shape))
    return a.tolist()


def _roots(v: Any, field: str) -> List[Tuple[float, float]]:
    try:
        a = np.atleast_1d(np.asarray(v, dtype=complex))
    except (TypeError, ValueError):
        raise ValueError("%s must be a sequence of (complex) numbers (got %r)" % (field, v)) from None
    if a.ndim != 1:
        raise ValueError("%s must be one-dimensional (got shape %s)" % (field, a.shape))
    return [(float(z.real), float(z.imag)) for z in a]


def _number(v: Any, field: str) -> float:
    if isinstance(v, bool):
        raise ValueError("%s must be a number (got %r)" % (field, v))
    try:
        return float(v)
    except (TypeError, ValueError):
        raise ValueError("%s must be a number (got %r)" % (field, v)) from None


class Plant:
    r"""A plant :math:`G(s)`, as :func:`tf` or :func:`zpk` make it: a frozen value that every
    function taking a plant accepts."""

    __slots__ = ("_spec",)

    def __init__(self, spec: Dict[str, Any]):
        object.__setattr__(self, "_spec", spec)
        # Validates now (ValueError naming the field), as the analyses would.
        _lure.frequency_response(spec, [])

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("Plant is frozen")

    @property
    def delay(self) -> float:
        """The dead time :math:`T` in :math:`e^{-sT}`."""
        return float(self._spec.get("delay") or 0.0)

    def __call__(self, s: Any) -> Any:
        r""":math:`G(s)` on the imaginary axis: ``G(1j*w)``; ``s`` must be purely imaginary."""
        z = np.asarray(s, dtype=complex)
        if np.any(z.real != 0):
            raise ValueError("s: only points s = jw on the imaginary axis are evaluated (use G(1j*w))")
        re, im = _lure.frequency_response(self._spec, z.imag.ravel().tolist())
        out = (np.array(re) + 1j * np.array(im)).reshape(z.shape)
        return out[()] if out.ndim == 0 else out

    def __repr__(self) -> str:
        s = self._spec
        d = ", delay=%r" % s["delay"] if s.get("delay") else ""
        if s["form"] == "tf":
            return "tf(%r, %r%s)" % (s["num"], s["den"], d)
        if s["form"] == "zpk":
            z = [complex(*p) if p[1] else p[0] for p in s["zeros"]]
            p = [complex(*q) if q[1] else q[0] for q in s["poles"]]
            return "zpk(%r, %r, %r%s)" % (z, p, s["gain"], d)
        return "Plant(state space, order %d%s)" % (len(s["a"]), d)


def tf(num: Sequence[float], den: Sequence[float], delay: float = 0.0) -> Plant:
    r""":math:`G(s) = \dfrac{b_m s^m + \dots + b_0}{a_n s^n + \dots + a_0} e^{-sT}`, coefficients in
    descending powers of :math:`s` (as ``control.tf``)."""
    return Plant(_plant_spec((num, den), delay))


def zpk(zeros: Sequence[complex], poles: Sequence[complex], gain: float, delay: float = 0.0) -> Plant:
    r""":math:`G(s) = k\,\dfrac{\prod (s - z_i)}{\prod (s - p_i)} e^{-sT}`; complex roots come with
    their conjugates. The factored form is kept (the sector criteria use it)."""
    return Plant(_plant_spec({"zeros": zeros, "poles": poles, "gain": gain}, delay))


_EMPTY = {"num": None, "den": None, "zeros": None, "poles": None, "gain": None,
          "a": None, "b": None, "c": None, "d": None, "delay": None}


def _plant_spec(plant: Any, delay: Optional[float] = None) -> Dict[str, Any]:
    """The native module's plant dict from any accepted form."""
    if isinstance(plant, Plant):
        spec = dict(plant._spec)
        if delay is not None:
            spec["delay"] = _number(delay, "plant.delay")
        return spec
    spec = dict(_EMPTY)
    if isinstance(plant, Mapping):
        keys = set(plant)
        allowed = {"num", "den", "zeros", "poles", "gain", "delay", "A", "B", "C", "D", "a", "b", "c", "d"}
        for k in keys - allowed:
            raise ValueError("plant.%s: unknown field (allowed: num, den, zeros, poles, gain, delay, A, B, C, D)" % k)
        if "delay" in plant:
            spec["delay"] = _number(plant["delay"], "plant.delay")
        if "num" in keys or "den" in keys:
            if {"zeros", "poles", "gain"} & keys:
                raise ValueError("plant: give either num/den or zeros/poles/gain, not both")
            if "den" not in keys:
                raise ValueError("plant.den: missing (num needs den)")
            if "num" not in keys:
                raise ValueError("plant.num: missing (den needs num)")
            spec.update(form="tf", num=_floats(plant["num"], "plant.num"), den=_floats(plant["den"], "plant.den"))
        elif "poles" in keys:
            spec.update(form="zpk", poles=_roots(plant["poles"], "plant.poles"),
                        zeros=_roots(plant.get("zeros", []), "plant.zeros") if len(plant.get("zeros", [])) else [],
                        gain=_number(plant.get("gain", 1.0), "plant.gain"))
        elif {"A", "a"} & keys:
            get = lambda n: plant.get(n, plant.get(n.lower()))  # noqa: E731
            spec.update(_ss_spec(get("A"), get("B"), get("C"), get("D") if get("D") is not None else 0.0))
        else:
            raise ValueError("plant: give num and den, or poles (with optional zeros and gain), or A, B, C, D")
    elif isinstance(plant, tuple) and len(plant) == 2:
        spec.update(form="tf", num=_floats(plant[0], "plant.num"), den=_floats(plant[1], "plant.den"))
    elif hasattr(plant, "num") and hasattr(plant, "den"):
        # python-control TransferFunction (num[0][0], den[0][0] for one input and output), or
        # SciPy's TransferFunction (1-D num, den).
        _check_continuous_siso(plant)
        num, den = plant.num, plant.den
        if isinstance(num, (list, tuple)) and num and isinstance(num[0], (list, tuple)):
            num, den = num[0][0], den[0][0]
        spec.update(form="tf", num=_floats(num, "plant.num"), den=_floats(den, "plant.den"))
    elif all(hasattr(plant, n) and not callable(getattr(plant, n)) for n in ("zeros", "poles", "gain")):
        # An object with zeros/poles/gain attributes (SciPy's ZerosPolesGain, ...).
        _check_continuous_siso(plant)
        spec.update(form="zpk", zeros=_roots(plant.zeros, "plant.zeros") if len(plant.zeros) else [],
                    poles=_roots(plant.poles, "plant.poles"), gain=_number(plant.gain, "plant.gain"))
    elif all(hasattr(plant, n) for n in ("A", "B", "C", "D")):
        _check_continuous_siso(plant)
        spec.update(_ss_spec(plant.A, plant.B, plant.C, plant.D))
    else:
        raise ValueError(
            "plant must be (num, den), a dict with num/den or poles/zeros/gain, lure.tf/zpk, or an object with "
            "num/den, zeros/poles/gain or A, B, C, D (python-control TransferFunction or StateSpace); got %r" % (plant,))
    if delay is not None:
        spec["delay"] = _number(delay, "plant.delay")
    return spec


def _check_continuous_siso(sys: Any) -> None:
    dt = getattr(sys, "dt", 0)
    if dt not in (0, None, False):
        raise ValueError("plant.dt: a discrete-time system (dt = %r) is not supported; lure's plants are continuous" % (dt,))
    for attr in ("ninputs", "noutputs"):
        n = getattr(sys, attr, 1)
        if n != 1:
            raise ValueError("plant.%s: lure's loops are single-input single-output (got %r)" % (attr, n))


def _ss_spec(a: Any, b: Any, c: Any, d: Any) -> Dict[str, Any]:
    try:
        A = np.atleast_2d(np.asarray(a, dtype=float))
        B = np.asarray(b, dtype=float).reshape(-1)
        C = np.asarray(c, dtype=float).reshape(-1)
        D = np.asarray(d, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ValueError("plant: A, B, C, D must be numeric arrays") from None
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError("plant.A must be square (got shape %s)" % (A.shape,))
    if D.size > 1:
        raise ValueError("plant.D must be 1x1 (one input, one output; got %d entries)" % D.size)
    return {"form": "ss", "a": A.tolist(), "b": B.tolist(), "c": C.tolist(), "d": float(D[0]) if D.size else 0.0}


# ---------------------------------------------------------------------------------------------
# Records


class ExactOrbit(Record):
    r"""The true periodic orbit that continues a predicted cycle: ``amplitude`` (half the
    peak-to-peak of :math:`e`), ``fundamental_amplitude`` (first Fourier harmonic),
    ``frequency``, ``period``, ``stable``, ``floquet`` (the nontrivial multipliers), ``errors``
    (error estimates, or None), ``method``."""

    _show = ("amplitude", "frequency", "stable", "floquet")


class Cycle(Record):
    r"""A predicted limit cycle, a solution of :math:`1 + N(A)G(j\omega) = 0`: ``amplitude`` A
    (of the sinusoid at the element's input), ``frequency`` ω (rad/s), ``stable`` (Loeb's
    criterion), ``n`` = :math:`N(A)`, ``harmonic_ratio`` (max over n = 3, 5 of
    :math:`|G(jn\omega)|/|G(j\omega)|`), ``exact`` (:class:`ExactOrbit`, or None) and
    ``exact_missing_reason`` (why there is no exact orbit, or None)."""

    _show = ("amplitude", "frequency", "stable", "exact", "exact_missing_reason")
    _children = {"exact": ExactOrbit}


class Analysis(Record):
    r"""Describing-function analysis of a loop: ``cycles`` (alias of ``limit_cycles``, ascending
    amplitude), ``critical_gain`` (:math:`\inf\{\kappa > 0: \kappa G` meets the :math:`-1/N`
    locus\}, None when no κ does), ``hunting_range``, ``sector`` of the element, ``warnings``."""

    _show = ("kind", "cycles", "critical_gain")
    _children = {"limit_cycles": Cycle}
    _aliases = {"cycles": "limit_cycles"}


class Simulation(Record):
    """Closed-loop response: arrays ``t, e, u, y``, ``switches``, ``tail`` (constant, monotone,
    short, steady, changing) and ``oscillation`` (amplitude, frequency, mean of the steady
    oscillation over the last quarter, or None)."""

    _show = ("switches", "tail", "oscillation")


class Portrait(Record):
    """Phase portrait: ``equilibria`` (x, eigenvalues, kind), ``limit_cycles`` (period, stable,
    amplitude), ``closed_orbit_families``, ``trajectories`` (t, x1, x2 arrays)."""

    _show = ("equilibria", "limit_cycles", "closed_orbit_families")


class Lyapunov(Record):
    r"""Solution of :math:`A^TP + PA = -Q`: ``p`` (NumPy array, None without a unique solution),
    ``positive_definite``, ``asymptotically_stable``, ``residual``, ``error_bound``, ``note``."""

    _show = ("p", "positive_definite", "asymptotically_stable", "residual")
    _aliases = {"P": "p"}


class VdotCheck(Record):
    r""":math:`\dot V`: ``vdot`` (the expression), ``negative_definite``, ``counterexample``,
    ``certified``, ``method``."""

    _show = ("vdot", "negative_definite", "counterexample", "certified")


class RegionOfAttraction(Record):
    r"""Region of attraction :math:`\{x^TPx \le c\}`: ``p``, ``c``, ``limited_by``, ``certified``."""

    _show = ("p", "c", "limited_by", "certified")


class SectorAnalysis(Record):
    """Absolute stability: ``circle`` and ``popov`` (applicable, proved, max_k2, q),
    ``hurwitz_k``, ``hurwitz_sector``."""

    _show = ("sector", "circle", "popov", "hurwitz_k")


class PlantInfo(Record):
    """Poles, zeros, phase crossovers and real-axis crossings of a plant."""

    _show = ("poles", "zeros", "phase_crossovers")


class Equilibrium(Record):
    r"""One certified equilibrium :math:`f(x^*) = 0` of an :math:`n`-state system: ``x`` (NumPy
    array), ``eigenvalues`` of the Jacobian :math:`\partial f/\partial x` there (complex array),
    ``kind`` (``"stable"``, ``"unstable"``, ``"saddle"`` or ``"non_hyperbolic"``),
    ``unstable_dimension`` (the count of eigenvalues with :math:`\mathrm{Re}\,\lambda > 0`),
    ``enclosure`` (an :math:`n\times 2` array: the box proved to hold exactly one zero),
    ``on_boundary``, ``hyperbolicity_margin``, ``reason`` (why a non-hyperbolic one is undecided)."""

    _show = ("x", "kind", "unstable_dimension", "eigenvalues")


class Equilibria(Record):
    r"""Every equilibrium of :math:`\dot x = f(x, u^0)` in a window: ``equilibria`` (a tuple of
    :class:`Equilibrium`, each proved to exist and be unique in its enclosure by the Krawczyk
    operator in interval arithmetic), ``complete`` (every part of the window was excluded or holds
    a listed equilibrium, within the budget), ``undecided`` (boxes left), ``boxes``,
    ``max_boxes``, ``notes``."""

    _show = ("equilibria", "complete")
    _children = {"equilibria": Equilibrium}


class Linearisation(Record):
    r"""The linearisation :math:`\dot{\delta x} = A\,\delta x + B\,\delta u`,
    :math:`\delta y = C\,\delta x + D\,\delta u` at :math:`(x, u)`, with
    :math:`A = \partial f/\partial x`, :math:`B = \partial f/\partial u`,
    :math:`C = \partial h/\partial x`, :math:`D = \partial h/\partial u` (NumPy arrays; B and D
    None without inputs, C and D None without outputs); ``eigenvalues`` of A; ``controllable``
    (rank of :math:`[B, AB, \dots, A^{n-1}B]` is n; None without inputs), ``observable`` (the
    dual, None without outputs), ``is_equilibrium`` (:math:`f(x, u) = 0` to rounding),
    ``residual`` (:math:`\lVert f(x, u)\rVert`)."""

    _show = ("a", "b", "c", "d", "eigenvalues", "controllable", "observable")
    _aliases = {"A": "a", "B": "b", "C": "c", "D": "d"}


class ForcedSolution(Record):
    r"""One describing-function solution at a frequency: ``error_amplitude`` E (a root of
    :math:`E\,|1 + N(E)G(j\omega)| = R`), ``output_amplitude`` :math:`Y = |N(E)\,E\,G(j\omega)|`,
    ``output_phase`` (of y relative to r, radians), ``stable``, ``slope``
    (:math:`d\mathcal R/dE`; negative on the unstable middle branch)."""

    _show = ("error_amplitude", "output_amplitude", "output_phase", "stable")


class FrequencyPoint(Record):
    """The solutions at one frequency: ``frequency``, ``solutions`` (ascending E), ``complete``."""

    _show = ("frequency", "solutions")
    _children = {"solutions": ForcedSolution}


class Jump(Record):
    """A jump (a fold of the describing-function response, located exactly): ``frequency``,
    ``sweep`` (``"increasing"`` or ``"decreasing"``), ``error_amplitude`` at the fold,
    ``from_output_amplitude``, ``to_output_amplitude`` (None when there is no stable solution to
    jump to), ``to_error_amplitude``."""

    _show = ("frequency", "sweep", "from_output_amplitude", "to_output_amplitude")


class SolutionBand(Record):
    """A band of frequencies with three or more solutions: ``from``, ``to`` (fold frequencies,
    or the grid's ends), ``from_is_fold``, ``to_is_fold``, ``solutions``."""

    _show = ("from", "to", "solutions")


class ForcedResponse(Record):
    r"""Describing-function forced response to :math:`r = R\sin\omega t`: ``input_amplitude``,
    ``response`` (a :class:`FrequencyPoint` per frequency), ``jumps`` (:class:`Jump`),
    ``three_solution_bands`` (frequency bands with three or more solutions), ``exhaustive``,
    ``warnings``."""

    _show = ("input_amplitude", "response", "jumps", "three_solution_bands")
    _children = {"response": FrequencyPoint, "jumps": Jump, "three_solution_bands": SolutionBand}


class BranchCycle(Record):
    """A predicted cycle at one gain: ``amplitude``, ``frequency``, ``stable``."""

    _show = ("amplitude", "frequency", "stable")


class GainPoint(Record):
    """The predicted cycles at one gain: ``gain``, ``cycles``."""

    _show = ("gain", "cycles")
    _children = {"cycles": BranchCycle}


class GainFold(Record):
    """A fold of the cycle branch in the gain: ``gain``, ``amplitude``, ``frequency``, ``source``."""

    _show = ("gain", "amplitude", "frequency")


class GainBranches(Record):
    r"""Cycles of :math:`1 + K\,N(A)\,G(j\omega) = 0` over a grid of gains K: ``df`` (a
    :class:`GainPoint` per gain), ``folds`` (:class:`GainFold`: where two cycles are born or
    die), ``critical_gain`` (the least K at which a cycle exists, None when none does),
    ``warnings``."""

    _show = ("folds", "critical_gain")
    _children = {"df": GainPoint, "folds": GainFold}


# ---------------------------------------------------------------------------------------------
# Functions


def _amplitudes(v: Any) -> np.ndarray:
    try:
        return np.asarray(v, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("amplitudes must be a number or an array of numbers (got %r)" % (v,)) from None


def describing_function(element: Union[Element, str], amplitudes: Any, method: Optional[str] = None) -> Any:
    r"""The describing function :math:`N(A) = \dfrac{b_1 + j a_1}{A}` of ``element`` at every
    amplitude: the complex gain of the first harmonic of :math:`f(A\sin\omega t)`,

    .. math:: N(A) = \frac{j}{\pi A}\int_0^{2\pi} f(A\sin\theta)\,e^{-j\theta}\,d\theta .

    ``amplitudes``: a number or an array of numbers > 0; the result has its shape (complex).
    ``method``: ``"analytic"`` (closed form, the default where one exists) or ``"numeric"``.
    Below an element's threshold (a relay below δ + h, a dead zone), N = 0.
    """
    a = _amplitudes(amplitudes)
    if method is not None and not isinstance(method, str):
        raise ValueError("method must be 'analytic' or 'numeric' (got %r)" % (method,))
    raw = _lure.describing_function_bytes(_element_spec(element), np.ascontiguousarray(a, dtype=np.float64).tobytes(), method)
    out = np.frombuffer(raw, dtype=np.complex128).reshape(a.shape).copy()
    return out[()] if out.ndim == 0 else out


def dual_input(element: Union[Element, str], amplitudes: Any, bias: float) -> Tuple[np.ndarray, np.ndarray]:
    r"""The dual-input describing function of a memoryless element for the input
    :math:`B + A\sin\omega t`: the fundamental gain :math:`N_1(A, B)` and the mean output
    :math:`F_0(A, B)`, as two arrays of the amplitudes' shape."""
    a = _amplitudes(amplitudes)
    re, _, mean = _lure.describing_function(_element_spec(element), a.ravel().tolist(), None, _number(bias, "bias"))
    return np.array(re).reshape(a.shape), np.array(mean).reshape(a.shape)


def plant(plant: Any, *, delay: Optional[float] = None, max_frequency: Optional[float] = None) -> PlantInfo:
    r"""Poles, zeros, phase crossovers (ω > 0 with :math:`G(j\omega)` real and negative) and every
    real-axis crossing of :math:`G(j\omega)` up to ``max_frequency``."""
    return PlantInfo(_lure.plant_info(_plant_spec(plant, delay), max_frequency))


def frequency_response(plant: Any, omega: Any, *, delay: Optional[float] = None) -> np.ndarray:
    r""":math:`G(j\omega)` at every frequency (complex array of ``omega``'s shape)."""
    w = np.asarray(omega, dtype=float)
    re, im = _lure.frequency_response(_plant_spec(plant, delay), w.ravel().tolist())
    return (np.array(re) + 1j * np.array(im)).reshape(w.shape)


def analyze(plant: Any, element: Union[Element, str], *, delay: Optional[float] = None) -> Analysis:
    r"""Describing-function analysis of the loop: every solution :math:`(A, \omega)` of
    :math:`1 + N(A)G(j\omega) = 0`, its stability (Loeb's criterion), and for each the exact
    periodic orbit of the loop that continues it (shooting with Floquet multipliers; exact
    switching conditions for relays), or the reason there is none; the critical gain.

    Example (the chapter's Example 3)::

        >>> r = lure.analyze(([12], [1, 3, 2, 0]), "saturation(breakpoint=1)")
        >>> c = r.cycles[0]; round(c.amplitude, 4), round(c.frequency, 4), c.stable
        (2.4754, 1.4142, True)
    """
    return Analysis(_lure.analyze(_plant_spec(plant, delay), _element_spec(element)))


def simulate(plant: Any, element: Union[Element, str], t_end: float = 50.0, y0: float = 0.1,
             dt: Optional[float] = None, *, delay: Optional[float] = None) -> Simulation:
    r"""Time response of the closed loop with :math:`r = 0` from :math:`y(0) = y_0` (derivatives 0),
    integrated by Dormand–Prince with every switching instant located exactly; samples every
    ``dt`` (default ``t_end/2000``) and at every switch."""
    return Simulation(_lure.simulate(_plant_spec(plant, delay), _element_spec(element),
                                     _number(t_end, "t_end"), _number(y0, "y0"),
                                     None if dt is None else _number(dt, "dt")))


def _system(system: Any) -> Tuple[str, str]:
    if isinstance(system, Mapping):
        if set(system) - {"x1", "x2"}:
            raise ValueError("system.%s: unknown field (allowed: x1, x2)" % sorted(set(system) - {"x1", "x2"})[0])
        system = (system.get("x1"), system.get("x2"))
    if not (isinstance(system, (tuple, list)) and len(system) == 2):
        raise ValueError("system must be a pair of expressions (x1', x2') in x1, x2, e.g. ('x2', '-x1') (got %r)" % (system,))
    for name, s in zip(("x1", "x2"), system):
        if not isinstance(s, str):
            raise ValueError("system.%s must be a string expression (got %r)" % (name, s))
    return system[0], system[1]


def _window(window: Any) -> Optional[Tuple[Tuple[float, float], Tuple[float, float]]]:
    if window is None:
        return None
    try:
        (a, b), (c, d) = window
    except (TypeError, ValueError):
        raise ValueError("window must be ((x1_min, x1_max), (x2_min, x2_max)) (got %r)" % (window,)) from None
    return ((_number(a, "window.x1[0]"), _number(b, "window.x1[1]")),
            (_number(c, "window.x2[0]"), _number(d, "window.x2[1]")))


def portrait(system: Any, window: Any = None, trajectories: int = 64) -> Portrait:
    r"""Phase-plane analysis of :math:`\dot x_1 = f_1(x)`, :math:`\dot x_2 = f_2(x)` in the window
    (default :math:`[-5, 5]^2`): every isolated equilibrium with its eigenvalues and kind, limit
    cycles (with the Floquet multiplier), families of closed orbits, trajectories.
    ``system`` is a pair of expressions, e.g. ``("x2", "(1 - x1^2)*x2 - x1")``."""
    if isinstance(trajectories, bool) or not isinstance(trajectories, (int, np.integer)) or trajectories < 0:
        raise ValueError("trajectories must be an integer >= 0 (got %r)" % (trajectories,))
    x1, x2 = _system(system)
    return Portrait(_lure.portrait(x1, x2, _window(window), int(trajectories)))


def _matrix(m: Any, field: str) -> List[List[float]]:
    try:
        a = np.asarray(m, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("%s must be a numeric matrix" % field) from None
    if a.ndim == 0:
        a = a.reshape(1, 1)
    if a.ndim != 2:
        raise ValueError("%s must be a 2-D array (got shape %s)" % (field, a.shape))
    if a.shape[0] != a.shape[1]:
        raise ValueError("%s: the matrix must be square (got %dx%d)" % (field, a.shape[0], a.shape[1]))
    return a.tolist()


def lyap(A: Any, Q: Any = None, *, certify: bool = True) -> Lyapunov:
    r"""Solves the Lyapunov equation :math:`A^TP + PA = -Q` (Q symmetric, default I) by the
    Bartels–Stewart method on lure's real Schur form, with a certificate: ``P`` is proved
    positive definite or not, and :math:`A` Hurwitz or not, within a rigorous error bound.

    Note the convention: ``control.lyap(A, Q)`` solves :math:`AX + XA^T + Q = 0`, so
    ``lure.lyap(A, Q).p`` equals ``control.lyap(A.T, Q)``.

    ``certify=False`` skips the certificate (interval bounds on P, the Hurwitz and definiteness
    proofs): P with its residual and a first-order error estimate only; ``asymptotically_stable``
    is then None (not decided).
    """
    if not isinstance(certify, bool):
        raise ValueError("certify must be True or False (got %r)" % (certify,))
    return Lyapunov(_lure.lyap(_matrix(A, "A"), None if Q is None else _matrix(Q, "Q"), certify))


def vdot(system: Any, v: str, window: Any = None) -> VdotCheck:
    r""":math:`\dot V = \nabla V \cdot f` for a candidate :math:`V(x_1, x_2)` and whether it is
    negative at every :math:`x \ne 0` of the window (interval arithmetic proves the sign, or a
    counterexample is given)."""
    if not isinstance(v, str):
        raise ValueError("v must be a string expression in x1, x2 (got %r)" % (v,))
    x1, x2 = _system(system)
    return VdotCheck(_lure.vdot(x1, x2, v, _window(window)))


def roa(system: Any, window: Any = None, p: Any = None) -> RegionOfAttraction:
    r"""Region-of-attraction estimate :math:`\{x^TPx \le c\}` of the origin: :math:`P` from the
    Lyapunov equation of the linearisation with :math:`Q = I` (or given), :math:`c` the largest
    level set inside the window and inside :math:`\{\dot V < 0\}`, verified."""
    x1, x2 = _system(system)
    pm = None
    if p is not None:
        a = np.asarray(_matrix(p, "p"))
        if a.shape != (2, 2):
            raise ValueError("p must be 2x2 (got %dx%d)" % a.shape)
        pm = a.tolist()
    return RegionOfAttraction(_lure.roa(x1, x2, _window(window), pm))


def sector(plant: Any, k1: Optional[float] = None, k2: Optional[float] = None, *,
           element: Union[Element, str, None] = None, delay: Optional[float] = None) -> SectorAnalysis:
    r"""Absolute stability of the loop for every memoryless nonlinearity in the sector
    :math:`k_1x^2 \le xf(x) \le k_2x^2` (``k2`` may be ``math.inf``): the circle criterion, the
    Popov criterion (with its multiplier q) and the Hurwitz sector. Without ``k1, k2`` the sector
    is ``element``'s own."""
    if k1 is None and k2 is None:
        if element is None:
            raise ValueError("sector: give k1 and k2, or an element whose sector is used")
        e = element if isinstance(element, Element) else Element.parse(_element_spec(element))
        if e.sector is None:
            raise ValueError("element: it has memory, so it has no sector; give k1 and k2")
        k1, k2 = e.sector
    elif k1 is None or k2 is None:
        raise ValueError("sector: give both k1 and k2")
    return SectorAnalysis(_lure.sector(_plant_spec(plant, delay), _number(k1, "k1"), _number(k2, "k2")))


def _expressions(v: Any, field: str) -> List[str]:
    if isinstance(v, str) or not isinstance(v, (list, tuple)):
        raise ValueError("%s must be a list of expression strings (got %r)" % (field, v))
    for i, e in enumerate(v):
        if not isinstance(e, str):
            raise ValueError("%s[%d] must be an expression string (got %r)" % (field, i, e))
    return list(v)


def _parameters(parameters: Any) -> Optional[List[Tuple[str, float]]]:
    if parameters is None:
        return None
    if not isinstance(parameters, Mapping):
        raise ValueError("parameters must be a dict of name: number (got %r)" % (parameters,))
    return [(str(k), _number(v, "parameters.%s" % k)) for k, v in parameters.items()]


def _inputs(inputs: Any) -> Optional[List[float]]:
    return None if inputs is None else _floats(inputs, "inputs")


def equilibria(states: Sequence[str], window: Any = None, inputs: Any = None, parameters: Optional[Mapping[str, float]] = None,
               max_boxes: Optional[int] = None) -> Equilibria:
    r"""Every equilibrium of :math:`\dot x = f(x, u^0)` in a box window, certified.

    ``states`` are the expressions of :math:`\dot x_1, \dots, \dot x_n` in ``x1 ... xn``,
    ``u1 ... um`` (the inputs, held at their nominal values ``inputs``) and the names of
    ``parameters``; ``window`` is one ``(lo, hi)`` per state (None: the default window of a
    system file without ``[window]``). The search (interval branch and
    bound) excludes the boxes where some :math:`f_k` has no zero and proves each zero it keeps
    isolated and unique by the Krawczyk operator; each equilibrium's kind follows from the
    eigenvalues of :math:`\partial f/\partial x` (proved off the imaginary axis). ``max_boxes``
    bounds the work (default 50 000); ``complete`` says whether the whole window was decided.
    """
    st = _expressions(states, "states")
    if window is None:
        w = None
    else:
        try:
            w = np.asarray(window, dtype=float)
        except (TypeError, ValueError):
            raise ValueError("window must be one (lo, hi) per state (got %r)" % (window,)) from None
        if w.ndim != 2 or w.shape[1] != 2:
            raise ValueError("window must be one (lo, hi) per state (got shape %s)" % (w.shape,))
    if max_boxes is not None and (isinstance(max_boxes, bool) or int(max_boxes) != max_boxes or max_boxes < 1):
        raise ValueError("max_boxes must be a positive integer (got %r)" % (max_boxes,))
    return Equilibria(_lure.equilibria(st, None if w is None else [tuple(r) for r in w.tolist()], _inputs(inputs), _parameters(parameters),
                                       None if max_boxes is None else int(max_boxes)))


def linearise(states: Sequence[str], at: Any, inputs: Any = None, outputs: Optional[Sequence[str]] = None,
              parameters: Optional[Mapping[str, float]] = None) -> Linearisation:
    r"""The linearisation of :math:`\dot x = f(x, u)`, :math:`y = h(x, u)` at a point.

    ``states`` as for :func:`equilibria`; ``outputs`` the expressions of :math:`y_1, \dots, y_p`;
    ``inputs`` the nominal inputs :math:`u^0` (their count is m). ``at`` is the point: a sequence
    of the n state values, or a dict ``{"x1": .., ..., "u1": ..}`` (every state given; inputs not
    given take their nominal values). Returns :math:`A = \partial f/\partial x`,
    :math:`B = \partial f/\partial u`, :math:`C = \partial h/\partial x`,
    :math:`D = \partial h/\partial u` (exact derivatives of the expressions), the eigenvalues of
    A and the Kalman rank tests of :math:`(A, B)` and :math:`(A, C)`.
    """
    st = _expressions(states, "states")
    out = None if outputs is None else _expressions(outputs, "outputs")
    u0 = _inputs(inputs)
    m = 0 if u0 is None else len(u0)
    if isinstance(at, Mapping):
        unknown = [k for k in at if not (isinstance(k, str) and k[:1] in "xu" and k[1:].isdigit()
                                         and 1 <= int(k[1:]) <= (len(st) if k[0] == "x" else m))]
        if unknown:
            raise ValueError("at: unknown name %r (give x1 ... x%d%s)" % (unknown[0], len(st), ", u1 ... u%d" % m if m else ""))
        missing = [k for k in ("x%d" % (i + 1) for i in range(len(st))) if k not in at]
        if missing:
            raise ValueError("at: %s missing (give every state)" % missing[0])
        x = [_number(at["x%d" % (i + 1)], "at.x%d" % (i + 1)) for i in range(len(st))]
        u = [_number(at.get("u%d" % (k + 1), u0[k]), "at.u%d" % (k + 1)) for k in range(m)] if u0 is not None else None
    else:
        x = _floats(at, "at")
        u = None
    return Linearisation(_lure.linearise(st, x, u, u0, out, _parameters(parameters)))


def _frequencies(frequencies: Any) -> Tuple[float, float, int]:
    if not isinstance(frequencies, (tuple, list)) or len(frequencies) not in (2, 3):
        raise ValueError("frequencies must be (W1, W2) or (W1, W2, N) (got %r)" % (frequencies,))
    n = 200 if len(frequencies) == 2 else frequencies[2]
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
        raise ValueError("frequencies: N must be an integer >= 2 (got %r)" % (n,))
    return _number(frequencies[0], "frequencies[0]"), _number(frequencies[1], "frequencies[1]"), int(n)


def forced(plant: Any, element: Union[Element, str], amplitude: float, frequencies: Any, *,
           delay: Optional[float] = None) -> ForcedResponse:
    r"""Describing-function forced response of the loop to :math:`r(t) = R\sin\omega t` at the
    summing junction (:math:`e = r - y`), at ``N`` frequencies geometrically spaced from ``W1``
    to ``W2`` (``frequencies = (W1, W2[, N])``, N = 200 by default).

    At each :math:`\omega` the error amplitudes are every root :math:`E > 0` of
    :math:`E\,|1 + N(E)\,G(j\omega)| = R`, found by a scan of
    :math:`\mathcal R(E) = E\,|1 + N(E)G(j\omega)|` with its extrema located; the output
    amplitude is :math:`Y = |N(E)\,E\,G(j\omega)|`. A solution on a falling part of
    :math:`\mathcal R` is unstable; the jumps are the folds :math:`\mathcal R = R`,
    :math:`\mathcal R_E = 0`, located exactly.
    """
    w1, w2, n = _frequencies(frequencies)
    return ForcedResponse(_lure.forced(_plant_spec(plant, delay), _element_spec(element),
                                       _number(amplitude, "amplitude"), w1, w2, n))


def branch(plant: Any, element: Union[Element, str], gains: Any, *, delay: Optional[float] = None) -> GainBranches:
    r"""The predicted limit cycles of the autonomous loop (:math:`r = 0`) with the plant scaled by
    K, the solutions of :math:`1 + K\,N(A)\,G(j\omega) = 0`, for ``N`` gains geometrically
    spaced from ``K1`` to ``K2`` (``gains = (K1, K2[, N])``, N = 200 by default); the folds in K
    (located by pseudo-arclength continuation) and the critical gain.
    """
    if not isinstance(gains, (tuple, list)) or len(gains) not in (2, 3):
        raise ValueError("gains must be (K1, K2) or (K1, K2, N) (got %r)" % (gains,))
    n = 200 if len(gains) == 2 else gains[2]
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
        raise ValueError("gains: N must be an integer >= 2 (got %r)" % (n,))
    return GainBranches(_lure.branch(_plant_spec(plant, delay), _element_spec(element),
                                     _number(gains[0], "gains[0]"), _number(gains[1], "gains[1]"), int(n)))


from . import design  # noqa: E402  (needs the names above)
