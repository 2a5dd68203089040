"""Type stubs of the native module (python/src/lib.rs). Reports are dicts with the field names of
the `lure` command's JSON output; the package `lure` wraps them in records."""
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

ElementSpec = Union[str, Tuple[str, List[Tuple[str, Union[float, str]]]]]
PlantSpec = Dict[str, Any]
Window = Optional[Tuple[Tuple[float, float], Tuple[float, float]]]
Report = Dict[str, Any]

__version__: str

class LureError(RuntimeError): ...

def element_info(spec: ElementSpec) -> Report: ...
def element_eval(spec: ElementSpec, x: Sequence[float]) -> List[float]: ...
def describing_function(
    spec: ElementSpec, amplitudes: Sequence[float], method: Optional[str] = None, bias: Optional[float] = None
) -> Tuple[List[float], List[float], Optional[List[float]]]: ...
def plant_info(spec: PlantSpec, max_frequency: Optional[float] = None) -> Report: ...
def frequency_response(spec: PlantSpec, omega: Sequence[float]) -> Tuple[List[float], List[float]]: ...
def analyze(plant_spec: PlantSpec, element_spec: ElementSpec) -> Report: ...
def simulate(
    plant_spec: PlantSpec, element_spec: ElementSpec, t_end: float = 50.0, y0: float = 0.1, dt: Optional[float] = None
) -> Report: ...
def portrait(x1: str, x2: str, window: Window = None, trajectories: int = 64) -> Report: ...
def vdot(x1: str, x2: str, v: str, window: Window = None) -> Report: ...
def roa(x1: str, x2: str, window: Window = None, p: Optional[List[List[float]]] = None) -> Report: ...
def lyap(a: List[List[float]], q: Optional[List[List[float]]] = None) -> Report: ...
def sector(plant_spec: PlantSpec, k1: float, k2: float) -> Report: ...
def design_sliding(
    plant_spec: PlantSpec,
    amplitude: float,
    lam: Optional[float] = None,
    form: Optional[str] = None,
    coefficients: Optional[Sequence[float]] = None,
    boundary_layer: Optional[float] = None,
    actuator_delay: float = 0.0,
    actuator_lag: float = 0.0,
    actuator_lag_order: int = 1,
    disturbance: Optional[str] = None,
    x0: Optional[Sequence[float]] = None,
    t_end: float = 10.0,
) -> Report: ...
def design_antiwindup(
    plant_spec: PlantSpec,
    kp: float,
    ti: float,
    u_min: float,
    u_max: float,
    td: float = 0.0,
    n: float = 10.0,
    step: float = 1.0,
    t_end: float = 50.0,
    tracking_time: Optional[float] = None,
) -> Report: ...
def design_autotune(
    plant_spec: PlantSpec, amplitude: float = 1.0, hysteresis: float = 0.0, t_end: Optional[float] = None
) -> Report: ...
def design_compensate(plant_spec: PlantSpec, element_spec: ElementSpec, margin: float = 2.0) -> Report: ...
def equilibria(
    states: List[str],
    window: Optional[List[Tuple[float, float]]],
    inputs: Optional[List[float]] = None,
    parameters: Optional[List[Tuple[str, float]]] = None,
    max_boxes: Optional[int] = None,
) -> Report: ...
def linearise(
    states: List[str],
    x: List[float],
    u: Optional[List[float]] = None,
    inputs: Optional[List[float]] = None,
    outputs: Optional[List[str]] = None,
    parameters: Optional[List[Tuple[str, float]]] = None,
) -> Report: ...
def forced(
    plant_spec: PlantSpec, element_spec: ElementSpec, amplitude: float, w1: float, w2: float, n: int
) -> Report: ...
def branch(plant_spec: PlantSpec, element_spec: ElementSpec, k1: float, k2: float, n: int) -> Report: ...
def _panic_for_test() -> None: ...
