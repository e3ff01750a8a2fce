"""Step the plant yourself: :class:`Plant` and :class:`PlantBatch` for MPC and reinforcement
learning, and :class:`ControlStepper`, a built-in controller run one control instant at a time
(defined in :mod:`usvcore.control_step`, named here too).

A plant holds a body-frame force ``tau = [X, Y, N]`` over a duration (zero-order hold) and
integrates the vessel (1)-(6) under it and the disturbance ``d(t)`` of (3) with RK4 sub-steps
of ``dt``. It is the core's closed loop with the controller replaced by the held force, so a
sequence of forces gives the states :func:`usvcore.simulate` gives with an ``OpenLoop`` over
that sequence (the same code, bit for bit). :class:`PlantBatch` steps many plants, each with its
own parameters and disturbance, in one call across threads with the interpreter released.

States are ``(6,)`` arrays ``[x, y, psi, u, v, r]`` (``(n, 6)`` for a batch: row ``i`` is plant
``i``); every array returned is a new copy, never a view into the core.

Every state a call hands back is checked: a state that is not finite or has an entry beyond
``divergence_bound`` ends the plant as ``"diverged"`` (with the time and the reason), never
``"ok"``. One call takes at most :data:`MAX_CALL_STEPS` sub-steps; Ctrl-C stops it within a
fraction of a second (``KeyboardInterrupt``), the plant left at the last chunk of
:data:`CHUNK_STEPS` sub-steps it completed, at that chunk's time (:attr:`Plant.t`). A time
where doubles are more than :data:`TIME_RESOLUTION` ``dt`` apart is refused (the time would no
longer advance by ``dt``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from ._validate import _describe, positive_int, real, real_array, refuse_lossy
from .actuators import Actuator, check_actuator
from .control_step import ControlStepper
from .disturbance import Disturbance, get_disturbance
from .environment import Environment, Source, _seed, get_environment
from .errors import ConfigurationError
from .laws import LawError as LawError  # ControlStepper.update raises it (control_step)
from .simulation import DIVERGENCE_BOUND
from .vessel import Vessel, get_vessel

VesselSpec = str | Vessel
DisturbanceSpec = str | Disturbance | None
EnvironmentSpec = Environment | Source | tuple[Source, ...] | None

#: Sub-steps one :meth:`Plant.step` / :meth:`PlantBatch.step` call may take (the core's bound:
#: 10 to 100 s of work at 0.1 to 1 us a sub-step; hold a force longer over several calls).
MAX_CALL_STEPS: int = _core.MAX_CALL_STEPS

#: Sub-steps between two looks for Ctrl-C during a step (the core's chunk).
CHUNK_STEPS: int = _core.PLANT_CHUNK_STEPS

#: The coarsest spacing of doubles a plant's time may have, as a fraction of ``dt``.
TIME_RESOLUTION: float = _core.TIME_RESOLUTION

#: The most vessels a :class:`PlantBatch` may hold.
MAX_BATCH = 2**20


def _fresh_seed() -> int:
    """A seed from the operating system's entropy (``seed=None``)."""
    return int(np.random.SeedSequence().generate_state(1, dtype=np.uint64)[0])


def _core_plant(
    vessel: VesselSpec,
    disturbance: DisturbanceSpec,
    dt: float,
    environment: EnvironmentSpec,
    actuator: Actuator | None,
    seed: int,
    divergence_bound: float,
) -> tuple[_core.PlantCore, Vessel, Disturbance, Environment | None, Actuator | None]:
    plant = get_vessel(vessel)
    dist = get_disturbance(disturbance)
    env = get_environment(environment)
    act = check_actuator(actuator)
    extras: dict[str, Any] = {
        "seed": seed,
        "actuator": None if act is None else act.to_core(plant.x_delta),
        **(env.to_core() if env is not None else {}),
    }
    # dt and the bound are the run settings' (the core's schema checks and names them).
    run = _core.check_setting("run", {"dt": dt, "divergence_bound": divergence_bound})
    core = _core.PlantCore(
        vessel=plant.to_dict(),
        disturbance_bias=dist.bias.tolist(),
        disturbance_terms=np.ascontiguousarray(dist.terms),
        dt=run["dt"],
        divergence_bound=run["divergence_bound"],
        extras=extras,
    )
    return core, plant, dist, env, act


def _state(eta: ArrayLike | None, nu: ArrayLike | None) -> list[float]:
    e = np.zeros(3) if eta is None else real_array("eta", eta, shape=(3,))
    n = np.zeros(3) if nu is None else real_array("nu", nu, shape=(3,))
    return [*e.tolist(), *n.tolist()]


def _no_booleans(tau: Any) -> None:
    """Booleans (read as 1.0 and 0.0) and complex arrays (their imaginary part dropped) are
    refused, as :func:`real_array` refuses them."""
    if isinstance(tau, np.ndarray):
        refuse_lossy("tau", tau)
        bad = tau.dtype.kind == "b"
    elif isinstance(tau, (bool, np.bool_)):
        bad = True
    elif isinstance(tau, (list, tuple)) and not any(
        isinstance(v, (list, tuple, np.ndarray)) for v in tau
    ):  # the common flat list, without numpy
        bad = any(isinstance(v, (bool, np.bool_)) for v in tau)
    else:
        try:
            flat = np.asarray(tau, dtype=object).reshape(-1).tolist()
        except (TypeError, ValueError):
            return  # ragged: the conversion below says what is wrong
        bad = any(isinstance(v, (bool, np.bool_)) for v in flat)
    if bad:
        raise TypeError(f"tau: expected numbers, got {_describe(tau)} (a boolean in it)")


def _force_array(tau: ArrayLike, expected: str) -> NDArray[np.float64]:
    """``tau`` as a contiguous float64 array (any shape), or the ``TypeError`` ``tau: expected
    {expected}, got ...`` (strings, booleans, complex or masked values, non-numbers), or the
    ``ConfigurationError`` of an integer too large for a float."""
    if isinstance(tau, (str, bytes)) or tau is None:
        raise TypeError(f"tau: expected {expected}, got {tau!r}")
    _no_booleans(tau)
    try:
        return np.ascontiguousarray(tau, dtype=np.float64)
    except OverflowError:
        raise ConfigurationError("tau: a value is too large for a float (over 1.8e308)") from None
    except (TypeError, ValueError) as exc:
        raise TypeError(f"tau: expected {expected}, got {_describe(tau)}") from exc


def _force(tau: ArrayLike) -> list[float]:
    # The common cases without numpy: 3 Python floats or ints, or a float64 array of 3, finite
    # (a step of an RL loop pays this on every call; the general path below costs 10 us).
    if type(tau) is list or type(tau) is tuple:
        if len(tau) == 3 and all(type(v) is float or type(v) is int for v in tau):
            try:
                vals = [float(v) for v in tau]
            except OverflowError:
                vals = []
            if vals and all(map(math.isfinite, vals)):
                return vals
    elif type(tau) is np.ndarray and tau.dtype == np.float64 and tau.shape == (3,):
        vals = tau.tolist()
        if all(map(math.isfinite, vals)):
            return vals
    arr = _force_array(tau, "3 numbers [X, Y, N]")
    if arr.shape != (3,):
        raise ConfigurationError(f"tau: expected shape (3,) [X, Y, N], got {arr.shape}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise ConfigurationError(f"tau[{bad[0]}] must be finite, got {arr[bad[0]]}")
    return [float(v) for v in arr]


class Plant:
    """One vessel stepped from outside.

    Parameters
    ----------
    vessel : "paper", "cybership2" or Vessel
    disturbance : "paper" (43), "none", None or Disturbance
        The true lumped disturbance ``d(t)`` of (3).
    dt : float
        RK4 sub-step (s).
    environment : Environment, Current, Wind, Waves or a tuple of them, optional
    actuator : ForceLimits or WaterJet, optional
        Limits between the force asked for and the force delivered (rate limits act over each
        held duration).
    seed : int, optional
        Seed of the environment's random processes (``None``: fresh entropy, kept in
        :attr:`seed` so the run can be repeated).
    divergence_bound : float
        A state entry beyond this magnitude (or a non-finite one) stops the plant:
        :attr:`status` becomes ``"diverged"`` and stepping again before :meth:`reset` raises.
        Every state a step returns is checked, the last included.

    Raises
    ------
    ConfigurationError
        An unknown preset name, ``dt`` or ``divergence_bound`` not finite and > 0, ``dt`` so
        long that the sub-steps a plant may take between resets overflow, a seed outside
        ``[0, 2^64)``, or a stage that refuses its values; the message names it.
    TypeError
        A value of the wrong type (a vessel that is neither a name nor a Vessel, a seed that
        is not an integer, ...).

    Examples
    --------
    >>> p = Plant()
    >>> p.reset(eta=[0, 0, 0], nu=[1, 0, 0]).shape
    (6,)
    >>> p.step([20.0, 0.0, 0.0], duration=0.1).shape
    (6,)
    """

    def __init__(
        self,
        vessel: VesselSpec = "paper",
        disturbance: DisturbanceSpec = "paper",
        dt: float = 1e-3,
        environment: EnvironmentSpec = None,
        actuator: Actuator | None = None,
        seed: int | None = None,
        *,
        divergence_bound: float = DIVERGENCE_BOUND,
    ) -> None:
        seed = _fresh_seed() if seed is None else _seed(seed)
        self._core, self.vessel, self.disturbance_model, self.environment, self.actuator = (
            _core_plant(vessel, disturbance, dt, environment, actuator, seed, divergence_bound)
        )

    def reset(
        self,
        eta: ArrayLike | None = None,
        nu: ArrayLike | None = None,
        t: float = 0.0,
        *,
        seed: int | None = None,
    ) -> NDArray[np.float64]:
        """Start again at ``eta``, ``nu`` (default zeros) at time ``t``; returns the state (6,).

        ``d(t)`` continues from ``t``; the actuator returns to its initial output; the
        environment restarts from ``seed`` (default: the plant's seed). A diverged plant is ok
        again.

        Parameters
        ----------
        eta : (3,), optional
            Pose ``[x (m), y (m), psi (rad)]``; default zeros.
        nu : (3,), optional
            Body-frame velocity ``[u (m/s), v (m/s), r (rad/s)]``; default zeros.
        t : float
            Time (s) the plant restarts at.
        seed : int, optional
            New seed of the environment's random processes; default the plant's.

        Returns
        -------
        ndarray, shape (6,)
            The state ``[x, y, psi, u, v, r]`` (a copy).

        Raises
        ------
        ConfigurationError
            ``eta`` or ``nu`` not 3 finite values or an entry beyond ``divergence_bound``,
            ``t`` not finite or so large that doubles near it are more than
            :data:`TIME_RESOLUTION` ``dt`` apart (the time would not advance by ``dt``), or a
            seed outside ``[0, 2^64)``. The plant is unchanged then.
        TypeError
            ``eta``, ``nu`` or ``t`` not numbers, or a seed that is not an integer.
        """
        self._core.reset(_state(eta, nu), real("t", t), None if seed is None else _seed(seed))
        return self.state

    def step(self, tau: ArrayLike, duration: float | None = None) -> NDArray[np.float64]:
        """Hold ``tau = [X, Y, N]`` for ``duration`` (default ``dt``; a positive multiple of
        ``dt``) with RK4 sub-steps of ``dt``; returns the state (6,).

        Parameters
        ----------
        tau : (3,)
            The body-frame force asked for, ``[X (N), Y (N), N (N m)]`` (the actuator, if any,
            delivers :attr:`applied`).
        duration : float, optional
            How long to hold it (s); default ``dt``.

        Returns
        -------
        ndarray, shape (6,)
            The state ``[x, y, psi, u, v, r]`` at the end (a copy). If the plant diverged
            during the step, or the state at the end is not finite or beyond
            ``divergence_bound``, :attr:`status` is ``"diverged"`` (:attr:`t` and
            :attr:`status_reason` say when and why) and this is the state that broke it.

        Raises
        ------
        ConfigurationError
            ``tau`` of the wrong shape or not finite; ``duration`` zero, negative, not a
            multiple of ``dt`` or of more than :data:`MAX_CALL_STEPS` sub-steps; a step that
            would take the time where doubles are more than :data:`TIME_RESOLUTION` ``dt``
            apart; the plant diverged and was not reset.
        TypeError
            ``tau`` or ``duration`` not numbers.
        KeyboardInterrupt
            Ctrl-C during the step: the plant stays at the end of the last chunk of
            :data:`CHUNK_STEPS` sub-steps it completed (state checked, time :attr:`t`); a
            next step holds its force from there.
        """
        force = _force(tau)
        n = 1 if duration is None else self._core.substeps(real("duration", duration))
        self._core.step(force, n)
        return self.state

    @property
    def state(self) -> NDArray[np.float64]:
        """``[x, y, psi, u, v, r]`` now (a copy)."""
        return np.array(self._core.state(), dtype=np.float64)

    @property
    def t(self) -> float:
        """Time now (s)."""
        return float(self._core.t)

    @property
    def dt(self) -> float:
        """RK4 sub-step (s)."""
        return float(self._core.dt)

    @property
    def seed(self) -> int:
        """Seed of the environment's random processes."""
        return int(self._core.seed)

    @property
    def eta(self) -> NDArray[np.float64]:
        """Pose ``[x, y, psi]`` (a copy)."""
        return self.state[:3]

    @property
    def nu(self) -> NDArray[np.float64]:
        """Body-frame velocity ``[u, v, r]`` (a copy)."""
        return self.state[3:]

    @property
    def disturbance(self) -> NDArray[np.float64]:
        """The true ``d`` of (3) at :attr:`t` (for analysis; a copy)."""
        return np.array(self._core.disturbance(), dtype=np.float64)

    @property
    def applied(self) -> NDArray[np.float64]:
        """The force the actuator delivers now (a copy)."""
        return np.array(self._core.applied(), dtype=np.float64)

    @property
    def status(self) -> str:
        """``"ok"`` or ``"diverged"``."""
        return str(self._core.status()[0])

    @property
    def status_reason(self) -> str:
        """Why the plant diverged (empty while it is ok)."""
        return str(self._core.status()[1])

    def __repr__(self) -> str:
        return f"Plant(vessel={self.vessel.name!r}, t={self.t:.6g}, status={self.status!r})"


def _per_vessel(
    name: str, spec: Any, n: int, single: tuple[type, ...], what: str, none: bool
) -> list[Any]:
    """``spec`` for each of ``n`` vessels: one of ``single`` (or a name, or ``None`` if
    ``none``) for all, or a sequence of ``n`` of them; ``what`` words the TypeError."""

    def ok(v: Any) -> bool:
        return (none and v is None) or isinstance(v, (str, *single))

    if ok(spec):
        return [spec] * n
    if not isinstance(spec, Sequence):
        raise TypeError(
            f"{name}: expected {what}, or a sequence of {n} of them, got {type(spec).__name__}"
        )
    if len(spec) != n:
        raise ConfigurationError(f"{name}: expected one per vessel ({n}), got {len(spec)}")
    for i, v in enumerate(spec):
        if not ok(v):
            raise TypeError(f"{name}[{i}]: expected {what}, got {type(v).__name__}")
    return list(spec)


def _batch_size(n: Any) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise TypeError(f"n: expected an integer, got {n!r}")
    if n < 1:
        raise ConfigurationError(f"n: must be >= 1, got {n}")
    if n > MAX_BATCH:
        raise ConfigurationError(
            f"n: must be <= {MAX_BATCH} (the vessels a batch may hold), got {n}"
        )
    return int(n)


def _indices(indices: Any, n: int) -> list[int]:
    """Vessel indices: integers (not booleans) in ``0..n``, each once."""
    if isinstance(indices, (str, bytes)):
        raise TypeError(f"indices: expected integers, got {_describe(indices)}")
    arr = np.asarray(indices, dtype=object)
    if arr.ndim > 1:
        raise ConfigurationError(f"indices: expected a 1-D sequence, got shape {arr.shape}")
    first: dict[int, int] = {}
    for j, v in enumerate(arr.reshape(-1).tolist()):
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, (int, np.integer)):
            raise TypeError(f"indices[{j}]: expected an integer, got {_describe(v)}")
        if not 0 <= v < n:
            raise ConfigurationError(f"indices[{j}]: {v} is not a vessel of the batch (0..{n})")
        if int(v) in first:
            raise ConfigurationError(
                f"indices[{j}]: vessel {v} is already reset by indices[{first[int(v)]}]"
            )
        first[int(v)] = j
    return list(first)


def _seeds(seeds: Any, m: int) -> list[int]:
    """``m`` seeds, integers (not booleans) in ``[0, 2^64)``."""
    if isinstance(seeds, (str, bytes)):
        raise TypeError(f"seeds: expected integers, got {_describe(seeds)}")
    values = np.asarray(seeds, dtype=object).reshape(-1).tolist()
    if len(values) != m:
        raise ConfigurationError(f"seeds: expected {m} values, got {len(values)}")
    return [_seed(v, f"seeds[{j}]") for j, v in enumerate(values)]


class PlantBatch:
    """``n`` vessels stepped in one call, across threads, with the interpreter released.

    Parameters are those of :class:`Plant`; ``vessel`` and ``disturbance`` may also be
    sequences of ``n`` (for example ``[random_plant(Vessel.paper(), i) for i in range(n)]``).
    ``seed`` seeds vessel ``i``'s environment with the ``i``-th value of
    ``numpy.random.SeedSequence(seed)``. ``threads`` defaults to the CPUs available. Forces are
    ``(n, 3)``, states ``(n, 6)`` (row ``i``: vessel ``i``); the results do not depend on
    ``threads``.

    Parameters
    ----------
    n : int
        Number of vessels, >= 1.
    vessel : "paper", "cybership2", Vessel or a sequence of ``n`` of them
    disturbance : "paper" (43), "none", None, Disturbance or a sequence of ``n`` of them
        The true lumped disturbance ``d(t)`` of (3) of each vessel.
    dt : float
        RK4 sub-step (s), shared by all.
    environment : Environment, Current, Wind, Waves or a tuple of them, optional
        The same environment model for all (each vessel with its own random draw).
    actuator : ForceLimits or WaterJet, optional
        The same actuator model for all.
    seed : int, optional
        Root seed (``None``: fresh entropy, kept in ``self.seed``).
    threads : int, optional
        Threads of :meth:`step`; default ``os.cpu_count()``.
    divergence_bound : float
        A state entry beyond this magnitude (or a non-finite one) stops that vessel.

    Raises
    ------
    ConfigurationError
        ``n`` < 1 or > :data:`MAX_BATCH`, a sequence of the wrong length, ``threads`` < 1 or
        > 2**63 - 1, or what :class:`Plant` refuses; the message names it.
    TypeError
        ``n`` or ``threads`` not an integer, ``vessel`` or ``disturbance`` neither one value
        nor a sequence of ``n`` (the message names the entry), or a value of the wrong type
        (as :class:`Plant`).
    """

    def __init__(
        self,
        n: int,
        vessel: VesselSpec | Sequence[VesselSpec] = "paper",
        disturbance: DisturbanceSpec | Sequence[DisturbanceSpec] = "paper",
        dt: float = 1e-3,
        environment: EnvironmentSpec = None,
        actuator: Actuator | None = None,
        seed: int | None = None,
        *,
        threads: int | None = None,
        divergence_bound: float = DIVERGENCE_BOUND,
    ) -> None:
        n = _batch_size(n)
        threads = (os.cpu_count() or 1) if threads is None else positive_int("threads", threads)
        vessels = _per_vessel("vessel", vessel, n, (Vessel,), "a Vessel or a preset name", False)
        dists = _per_vessel(
            "disturbance",
            disturbance,
            n,
            (Disturbance,),
            "a Disturbance, a preset name or None",
            True,
        )
        root = _fresh_seed() if seed is None else _seed(seed)
        seeds = np.random.SeedSequence(root).generate_state(n, dtype=np.uint64)
        plants = [
            _core_plant(v, d, dt, environment, actuator, int(s), divergence_bound)
            for v, d, s in zip(vessels, dists, seeds, strict=True)
        ]
        self.n = n
        self.seed = root
        self.vessels = [p[1] for p in plants]
        self.disturbance_models = [p[2] for p in plants]
        self.environment = plants[0][3]
        self.actuator = plants[0][4]
        self._probe = plants[0][0]
        self._core = _core.PlantBatchCore([p[0] for p in plants])
        self.threads = threads

    def __len__(self) -> int:
        return self.n

    def reset(
        self,
        eta: ArrayLike | None = None,
        nu: ArrayLike | None = None,
        t: float | ArrayLike = 0.0,
        *,
        indices: ArrayLike | None = None,
        seeds: ArrayLike | None = None,
    ) -> NDArray[np.float64]:
        """Reset the vessels ``indices`` (default all, ``m`` of them) to ``eta``, ``nu``
        (``(m, 3)``, or ``(3,)`` for all alike; default zeros) at times ``t`` (scalar or
        ``(m,)``); ``seeds`` (``(m,)``) restart their environments. Returns all states
        ``(n, 6)``.

        Parameters
        ----------
        eta, nu : (m, 3) or (3,), optional
            Pose ``[x, y, psi]`` and body-frame velocity ``[u, v, r]``; default zeros.
        t : float or (m,)
            Restart times (s).
        indices : (m,) int, optional
            The vessels to reset, each at most once; default all.
        seeds : (m,) int, optional
            New environment seeds of those vessels; default each vessel's own.

        Returns
        -------
        ndarray, shape (n, 6)
            The states of every vessel (a copy).

        Raises
        ------
        ConfigurationError
            ``eta``, ``nu`` or ``t`` of the wrong shape or not finite, a state or time
            :meth:`Plant.reset` refuses (``plant i: ...``), ``seeds`` not ``m`` values in
            ``[0, 2^64)``, or an index that is not a vessel of the batch or appears twice.
            Everything is checked first: no vessel is reset then.
        TypeError
            Values that are not numbers, or indices or seeds that are not integers (booleans
            and floats are refused, not converted).
        """
        idx = list(range(self.n)) if indices is None else _indices(indices, self.n)
        m = len(idx)
        e = _rows("eta", eta, m)
        v = _rows("nu", nu, m)
        ts = (
            np.broadcast_to(real_array("t", t), (m,))
            if np.ndim(t) == 0
            else real_array("t", t, shape=(m,))
        )
        sd = None if seeds is None else _seeds(seeds, m)
        rows = [[*e[j].tolist(), *v[j].tolist()] for j in range(m)]
        for j, i in enumerate(idx):
            try:
                self._probe.check_reset(rows[j], float(ts[j]))
            except ConfigurationError as exc:
                raise ConfigurationError(f"plant {i}: {exc}") from None
        for j, i in enumerate(idx):
            self._core.reset(i, rows[j], float(ts[j]), None if sd is None else sd[j])
        return self.state

    def step(self, tau: ArrayLike, duration: float | None = None) -> NDArray[np.float64]:
        """Hold row ``i`` of ``tau`` (``(n, 3)``) on vessel ``i`` for ``duration`` (default
        ``dt``); returns the states ``(n, 6)``.

        Parameters
        ----------
        tau : (n, 3)
            Row ``i``: the force ``[X (N), Y (N), N (N m)]`` asked of vessel ``i``.
        duration : float, optional
            How long to hold it (s), a positive multiple of ``dt``; default ``dt``.

        Returns
        -------
        ndarray, shape (n, 6)
            The states at the end (a copy); :attr:`diverged` says which vessels diverged.

        Raises
        ------
        ConfigurationError
            ``tau`` not ``(n, 3)`` or not finite (the message names the entry); a bad
            ``duration`` (as :meth:`Plant.step`); a vessel that diverged and was not reset
            (named). Nothing is stepped then.
        TypeError
            ``tau`` holds something that is not a real number.
        KeyboardInterrupt
            Ctrl-C during the step: each vessel stays at the end of the last chunk of
            :data:`CHUNK_STEPS` sub-steps it completed (its own :attr:`t`; a vessel not
            started yet is not stepped).

        Notes
        -----
        The state each vessel ends on is checked as in :meth:`Plant.step`: one that is not
        finite or beyond ``divergence_bound`` marks that vessel diverged (:attr:`diverged`).
        """
        arr = _force_array(tau, f"an ({self.n}, 3) array of numbers")
        if arr.shape != (self.n, 3):
            raise ConfigurationError(f"tau: expected shape ({self.n}, 3), got {arr.shape}")
        n = 1 if duration is None else self._probe.substeps(real("duration", duration))
        self._core.step(arr, n, self.threads)
        return self.state

    @property
    def state(self) -> NDArray[np.float64]:
        """``(n, 6)`` states (a copy)."""
        return self._core.states()

    @property
    def eta(self) -> NDArray[np.float64]:
        """``(n, 3)`` poses ``[x, y, psi]`` (a copy)."""
        return self.state[:, :3].copy()

    @property
    def nu(self) -> NDArray[np.float64]:
        """``(n, 3)`` body-frame velocities ``[u, v, r]`` (a copy)."""
        return self.state[:, 3:].copy()

    @property
    def t(self) -> NDArray[np.float64]:
        """``(n,)`` times."""
        return self._core.times()

    @property
    def dt(self) -> float:
        """RK4 sub-step (s)."""
        return float(self._probe.dt)

    @property
    def disturbance(self) -> NDArray[np.float64]:
        """``(n, 3)`` true ``d`` of each vessel now."""
        return self._core.disturbances()

    @property
    def diverged(self) -> NDArray[np.bool_]:
        """``(n,)`` whether each vessel diverged."""
        return self._core.diverged()

    def status_reason(self, i: int) -> str:
        """Why vessel ``i`` diverged (empty if it did not).

        Parameters
        ----------
        i : int
            The vessel's index.

        Returns
        -------
        str

        Raises
        ------
        ConfigurationError
            ``i`` is not a vessel of the batch.
        TypeError
            ``i`` is not an integer (a boolean or a float is refused, not converted).
        """
        if isinstance(i, (bool, np.bool_)) or not isinstance(i, (int, np.integer)):
            raise TypeError(f"i: expected an integer, got {_describe(i)}")
        if not 0 <= i < self.n:
            raise ConfigurationError(f"i: {i} is not a vessel of the batch (0..{self.n})")
        return str(self._core.status(int(i))[1])


def _rows(name: str, value: ArrayLike | None, m: int) -> NDArray[np.float64]:
    if value is None:
        return np.zeros((m, 3))
    arr = real_array(name, value)
    if arr.shape == (3,):
        return np.broadcast_to(arr, (m, 3))
    if arr.shape != (m, 3):
        raise ConfigurationError(f"{name}: expected shape ({m}, 3) or (3,), got {arr.shape}")
    return arr


__all__ = ["ControlStepper", "Plant", "PlantBatch"]
