"""Type stubs of the compiled core (rust/python/src/lib.rs). Checked with mypy.stubtest.

Every function checks its input and raises ConfigurationError / MemoryLimitError (ValueError
subclasses) or TypeError; a panic in the core surfaces as UsvcoreError, never PanicException."""

from collections.abc import Callable, Sequence
from typing import Any, final

import numpy as np
from numpy.typing import NDArray

class UsvcoreError(ValueError): ...
class ConfigurationError(UsvcoreError): ...
class MemoryLimitError(ConfigurationError): ...

VESSEL_PARAMS: list[str]
DEFAULT_MAX_RECORD_BYTES: int
CHUNK_STEPS: int

def stage_times(
    dt: float,
    t_final: float,
    max_bytes: int | None = None,
    start: int | None = None,
    stop: int | None = None,
) -> NDArray[np.float64]: ...
def n_stages(dt: float, t_final: float) -> int: ...
def paper_path(
    name: str, t: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]: ...
def check_record_budget(
    dt: float, t_final: float, record_every: int, max_record_bytes: int
) -> None: ...
def vessel_matrices(
    vessel: dict[str, float], nu: list[float] | tuple[float, float, float]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]: ...
def waterjet_tau(thrust: float, delta: float, x_delta: float) -> list[float]: ...
def controller_output(
    *,
    controller: dict[str, Any],
    model: dict[str, float] | None,
    t: float,
    eta: list[float] | tuple[float, float, float],
    nu: list[float] | tuple[float, float, float],
    reference: list[float],
    state: list[float] | None = None,
) -> dict[str, list[float]]: ...
def simulate(
    *,
    plant: dict[str, float],
    controller: dict[str, Any],
    controller_model: dict[str, float] | None,
    disturbance_bias: list[float],
    disturbance_terms: NDArray[np.float64],
    dt: float,
    t_final: float,
    initial_state: list[float],
    reference: NDArray[np.float64],
    record_every: int,
    max_record_bytes: int,
    divergence_bound: float,
    extras: dict[str, Any] | None = None,
) -> dict[str, Any]: ...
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
class Run:
    """One closed loop fed its reference in chunks (rust/python/src/run.rs)."""

    def __new__(
        cls,
        *,
        plant: dict[str, float],
        controller: dict[str, Any],
        controller_model: dict[str, float] | None,
        disturbance_bias: list[float],
        disturbance_terms: NDArray[np.float64],
        dt: float,
        t_final: float,
        initial_state: list[float],
        record_every: int,
        max_record_bytes: int,
        divergence_bound: float,
        extras: dict[str, Any] | None = None,
    ) -> Run: ...
    @property
    def n_stages(self) -> int: ...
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
) -> list[str | None]: ...

__all__ = [
    "CHUNK_STEPS",
    "ConfigurationError",
    "DEFAULT_MAX_RECORD_BYTES",
    "MemoryLimitError",
    "Run",
    "UsvcoreError",
    "VESSEL_PARAMS",
    "advance_many",
    "check_record_budget",
    "controller_output",
    "jonswap_density",
    "n_stages",
    "paper_path",
    "simulate",
    "stage_times",
    "vessel_matrices",
    "wave_components",
    "wave_elevation",
    "wave_loads",
    "waterjet_tau",
]
