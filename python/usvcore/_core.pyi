"""Type stubs of the compiled core (rust/python/src/lib.rs). Checked with mypy.stubtest.

Every function checks its input and raises ConfigurationError / MemoryLimitError (ValueError
subclasses) or TypeError; a panic in the core surfaces as UsvcoreError, never PanicException."""

from collections.abc import Callable, Sequence
from typing import Any, ClassVar, final

import numpy as np
from numpy.typing import NDArray

class UsvcoreError(ValueError):
    kind: str | None
    parameter: str | None
    got: object
    expected: object
    reason: str | None

class ConfigurationError(UsvcoreError): ...
class MemoryLimitError(ConfigurationError): ...
class LawError(UsvcoreError): ...

VESSEL_PARAMS: list[str]
DEFAULT_DIVERGENCE_BOUND: float
ERROR_ATTRIBUTES: list[str]
DEFAULT_MAX_RECORD_BYTES: int
CHUNK_STEPS: int
MAX_LAW_STATES: int
MAX_PLANT_STEPS: int
MAX_CALL_STEPS: int
PLANT_CHUNK_STEPS: int
TIME_RESOLUTION: float

def paper_path(
    name: str, t: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]: ...
def vessel_matrices(
    vessel: dict[str, Any], nu: list[float] | tuple[float, float, float]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]: ...
def waterjet_tau(thrust: float, delta: float, x_delta: float) -> list[float]: ...
def vessel_preset(name: str) -> list[tuple[str, float]]: ...
def check_setting(what: str, settings: Any) -> dict[str, Any]: ...
def controller_defaults(kind: str) -> dict[str, Any]: ...
def controller_output(
    *,
    controller: dict[str, Any],
    model: dict[str, Any] | None,
    t: float,
    eta: list[float] | tuple[float, float, float],
    nu: list[float] | tuple[float, float, float],
    reference: list[float],
    state: list[float] | None = None,
) -> dict[str, list[float]]: ...
def wave_components(
    waves: dict[str, Any], seed: int
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]: ...
def wave_elevation(
    waves: dict[str, Any], seed: int, t: NDArray[np.float64], x: float, y: float
) -> NDArray[np.float64]: ...
def wave_loads(
    waves: dict[str, Any], seed: int, t: NDArray[np.float64], eta: list[float]
) -> NDArray[np.float64]: ...
def jonswap_density(
    hs: float, tp: float, gamma: float, omega: NDArray[np.float64]
) -> NDArray[np.float64]: ...

@final
class Law:
    """A user law for one run (rust/python/src/laws.rs; built by usvcore.laws)."""

    def __new__(
        cls,
        *,
        name: str,
        n_states: int,
        initial_state: list[float],
        function: Callable[..., Any] | None = None,
        address: int = 0,
        params: list[float] = ...,
        owner: object | None = None,
    ) -> Law: ...
    MIN_ADDRESS: ClassVar[int]
    MAX_ADDRESS: ClassVar[int]
    @property
    def name(self) -> str: ...
    @property
    def n_states(self) -> int: ...
    @property
    def compiled(self) -> bool: ...

@final
class TimeGrid:
    """A run's steps from 0 to ``t_final``, laid out once (rust/python/src/run.rs)."""

    def __new__(cls, dt: float, t_final: float) -> TimeGrid: ...
    @property
    def dt(self) -> float: ...
    @property
    def t_final(self) -> float: ...
    @property
    def n_steps(self) -> int: ...
    @property
    def n_stages(self) -> int: ...
    def stage_times(
        self, start: int, stop: int, max_bytes: int | None = None
    ) -> NDArray[np.float64]: ...

@final
class Run:
    """One closed loop fed its reference in chunks (rust/python/src/run.rs), of the settings
    dict ``usvcore._run.PreparedRun.settings`` builds (its keys are the fields of
    ``RunSettings``: ``plant``, ``controller``, ``controller_model``, ``disturbance_bias``,
    ``disturbance_terms``, ``grid`` (a TimeGrid) or ``dt`` and ``t_final``, ``initial_state``,
    ``record_every``, ``max_record_bytes``, ``divergence_bound``, optional ``integrator``,
    ``extras``, ``law`` and ``records``: False keeps only ``t = 0`` and the end)."""

    def __new__(cls, settings: dict[str, Any]) -> Run: ...
    @property
    def n_stages(self) -> int: ...
    @property
    def n_steps(self) -> int: ...
    @property
    def stages_received(self) -> int: ...
    @property
    def steps_taken(self) -> int: ...
    def advance(
        self,
        eta_d: NDArray[np.float64],
        eta_d_dot: NDArray[np.float64],
        eta_d_ddot: NDArray[np.float64],
    ) -> None: ...
    def advance_path(self, path: str, stop: int) -> None: ...
    def finish(self, *, records: bool = True) -> dict[str, Any]: ...

def advance_many(
    runs: Sequence[Run],
    references: Sequence[
        tuple[int, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]
        | tuple[int, int, str]
    ],
    which: Sequence[int],
    *,
    threads: int,
    progress: Callable[[int], object] | None = None,
    lanes: bool = True,
) -> list[str | None]: ...

__all__ = [
    "CHUNK_STEPS",
    "ConfigurationError",
    "ControlStepperCore",
    "DEFAULT_DIVERGENCE_BOUND",
    "DEFAULT_MAX_RECORD_BYTES",
    "ERROR_ATTRIBUTES",
    "Law",
    "LawError",
    "MAX_CALL_STEPS",
    "MAX_LAW_STATES",
    "MAX_PLANT_STEPS",
    "MemoryLimitError",
    "PathBatchCore",
    "PlantBatchCore",
    "PLANT_CHUNK_STEPS",
    "PlantCore",
    "Run",
    "TIME_RESOLUTION",
    "TimeGrid",
    "UsvcoreError",
    "VESSEL_PARAMS",
    "advance_many",
    "check_setting",
    "controller_defaults",
    "controller_output",
    "jonswap_density",
    "paper_path",
    "vessel_matrices",
    "vessel_preset",
    "wave_components",
    "wave_elevation",
    "wave_loads",
    "waterjet_tau",
]

@final
class PlantCore:
    """One plant stepped from Python (rust/python/src/plant.rs)."""

    def __new__(
        cls,
        *,
        vessel: dict[str, Any],
        disturbance_bias: list[float],
        disturbance_terms: NDArray[np.float64],
        dt: float,
        divergence_bound: float,
        extras: dict[str, Any] | None = None,
    ) -> PlantCore: ...
    def reset(self, state: list[float], t: float, seed: int | None = None) -> None: ...
    def check_reset(self, state: list[float], t: float) -> None: ...
    def substeps(self, duration: float) -> int: ...
    def step(self, tau: list[float], n: int) -> None: ...
    def state(self) -> list[float]: ...
    @property
    def t(self) -> float: ...
    @property
    def dt(self) -> float: ...
    @property
    def seed(self) -> int: ...
    def disturbance(self) -> list[float]: ...
    def applied(self) -> list[float]: ...
    def status(self) -> tuple[str, str]: ...

@final
class PlantBatchCore:
    """Many plants stepped in one call across threads (rust/python/src/plant.rs)."""

    def __new__(cls, plants: list[PlantCore]) -> PlantBatchCore: ...
    def __len__(self) -> int: ...
    def reset(self, i: int, state: list[float], t: float, seed: int | None = None) -> None: ...
    def replace(self, i: int, plant: PlantCore) -> None: ...
    def step(
        self,
        tau: NDArray[np.float64],
        substeps: int,
        threads: int,
        active: list[bool] | None = None,
        lanes: bool = True,
    ) -> None: ...
    def states(self) -> NDArray[np.float64]: ...
    def times(self) -> NDArray[np.float64]: ...
    def disturbances(self) -> NDArray[np.float64]: ...
    def diverged(self) -> NDArray[np.bool_]: ...
    def status(self, i: int) -> tuple[str, str]: ...
    def dt(self, i: int) -> float: ...

@final
class PathBatchCore:
    """Paths located for many positions in one call (rust/python/src/guidance.rs)."""

    def __new__(cls, paths: list[dict[str, Any]]) -> PathBatchCore: ...
    def __len__(self) -> int: ...
    def replace(self, i: int, path: dict[str, Any]) -> None: ...
    def legs(self) -> NDArray[np.int64]: ...
    def lengths(self) -> NDArray[np.float64]: ...
    def locate(
        self, positions: NDArray[np.float64], legs: NDArray[np.int64], advance: bool = True
    ) -> dict[str, NDArray[Any]]: ...

@final
class ControlStepperCore:
    """A controller (built-in, or a user's Law) run one control instant at a time
    (rust/python/src/plant.rs)."""

    def __new__(
        cls,
        *,
        controller: dict[str, Any],
        model: dict[str, Any],
        period: float,
        actuator: dict[str, Any] | None = None,
    ) -> ControlStepperCore: ...
    def set_law(self, law: Law) -> None: ...
    def update(
        self, t: float, eta: list[float], nu: list[float], reference: list[float]
    ) -> tuple[list[float], list[float], list[float]]: ...
    def reset(self) -> None: ...
    def states(self) -> list[float]: ...
    @property
    def period(self) -> float: ...
