"""``SimulationResult``: the records and indices of one closed-loop run.

Array convention (kept everywhere in usvcore): ``A[i, j]`` is sample ``i`` (time ``t[i]``) of
channel ``j``; a 3-vector signal is an array of shape ``(samples, 3)``, one row per recorded time,
including ``t = 0`` and ``t_final``.

Assembled from a finished core run by ``usvcore._run.result``, read back by
:func:`usvcore.load_result`; ``from usvcore.simulation import SimulationResult`` still works.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from ._resultformat import write_result
from .actuators import Actuator
from .controllers import Controller
from .disturbance import Disturbance
from .environment import Environment
from .errors import DivergenceError
from .sampling import SampledControl
from .spec import RunSpec
from .trajectory import Trajectory
from .vessel import Vessel

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.figure import Figure

_CHANNELS = ("x", "y", "psi")


@dataclass(frozen=True)
class SimulationResult:
    """The records of one run (arrays are read-only; see the module docstring for shapes).

    Built by :func:`simulate`, :meth:`Run.result` and :func:`usvcore.load_result`, not by hand.

    Parameters
    ----------
    t : (n,)
        Time (s).
    eta : (n, 3)
        Pose [x (m), y (m), psi (rad)], earth frame.
    nu : (n, 3)
        Velocity [u (m/s), v (m/s), r (rad/s)], body frame.
    eta_d, eta_d_dot : (n, 3)
        Reference and its derivative.
    error : (n, 3)
        ``eta - eta_d``, heading wrapped to (-pi, pi].
    tau : (n, 3)
        Control [X (N), Y (N), N (N m)], body frame.
    disturbance : (n, 3)
        True d(t), body frame.
    disturbance_estimate : (n, 3) or None
        Observer estimate d-hat, or None without an observer.
    spec : RunSpec
        The run's settings (:class:`usvcore.spec.RunSpec`, the keyword set of
        :func:`simulate`); ``trajectory``, ``controller``, ``vessel``, ``disturbance_model``,
        ``dt``, ``t_final`` (resolved), ``initial_state`` (resolved), ``record_every``,
        ``divergence_bound``, ``actuator``, ``sampling``, ``environment`` and ``seed`` are
        read from it. ``Scenario.of(result.spec)`` runs it again.
    steps : int
        RK4 steps taken.
    status : str
        ``"ok"`` or ``"diverged"``; ``status_time`` and ``status_reason`` say when and why.
    status_time : float or None
        When the run diverged (s), None for an ok run.
    status_reason : str
        Why it diverged (which state was not finite or beyond the bound), ``""`` if ok.
    last_valid_time : float or None
        The end of the valid part: ``t_final`` for an ok run; for a diverged run the last step
        start at which the state was still valid (None if even the initial state was not).
        Every array ends at or before it and holds only finite numbers.
    _miac, _peak_error, _control_effort : (float, float, float)
        The core's per-channel MIAC (44), peak error and control effort over every RK4 step,
        read through :meth:`miac`, :meth:`peak_error` and :meth:`control_effort`.
    _observer_error : (float, float, float) or None
        ``d - d-hat`` at the last valid time (:attr:`final_observer_error`).
    tau_command : (n, 3) or None
        The controller's command (``tau`` is what the actuators delivered), or None on the
        paper's path (ideal actuators, continuous time), where it equals ``tau``.
    environment_load : (n, 3) or None
        Wind + waves + the current's equivalent load on the hull, or None.
    wave_elevation : (n,) or None
        Wave elevation at the body origin (m), or None.
    waterjet : (n, 2) or None
        Water-jet ``[thrust (N), nozzle angle (rad)]``, or None.
    path : (n, 4) or None
        A path follower's ``[e, s, leg, psi_d]`` (:class:`usvcore.PathFollowing`): the signed
        cross-track error (m, > 0 to starboard of the path), the along-track distance from the
        path's start (m), the leg index (the number of legs once the path is finished) and the
        guidance's desired heading (rad); None for other controllers.
    actuator_updates, limited_updates : int
        Actuator updates, and those with a limit active.

    Notes
    -----
    A diverged run keeps its valid part: the arrays are truncated there (never padded with NaN),
    and :meth:`miac` raises :class:`DivergenceError` unless asked for the valid part explicitly.

    :meth:`miac`, :meth:`peak_error`, :meth:`control_effort` and :attr:`final_observer_error`
    are computed by the core over every RK4 step, whatever ``record_every``.
    Actuator limits (``actuator=``) do not change the status: a run whose actuators sat at a
    limit still reaches ``t_final`` with status ``"ok"``, and ``limited_fraction`` says for how
    much of it (the robustness study counts ``limited_fraction >= 0.95`` as saturated
    throughout).
    """

    t: NDArray[np.float64]
    eta: NDArray[np.float64]
    nu: NDArray[np.float64]
    eta_d: NDArray[np.float64]
    eta_d_dot: NDArray[np.float64]
    error: NDArray[np.float64]
    tau: NDArray[np.float64]
    disturbance: NDArray[np.float64]
    disturbance_estimate: NDArray[np.float64] | None
    spec: RunSpec
    steps: int
    status: str
    status_time: float | None
    status_reason: str
    last_valid_time: float | None
    _miac: tuple[float, float, float]
    _peak_error: tuple[float, float, float] = (math.nan, math.nan, math.nan)
    _control_effort: tuple[float, float, float] = (math.nan, math.nan, math.nan)
    _observer_error: tuple[float, float, float] | None = None
    tau_command: NDArray[np.float64] | None = None
    environment_load: NDArray[np.float64] | None = None
    wave_elevation: NDArray[np.float64] | None = None
    waterjet: NDArray[np.float64] | None = None
    path: NDArray[np.float64] | None = None
    actuator_updates: int = 0
    limited_updates: int = 0

    def __post_init__(self) -> None:
        for name in _ARRAY_FIELDS:
            value = getattr(self, name)
            if value is not None:
                value.setflags(write=False)

    def __reduce__(self) -> tuple[Any, ...]:
        # Rebuild through __init__, so that unpickled arrays are read-only again.
        return (type(self), tuple(getattr(self, f.name) for f in dataclasses.fields(self)))

    def path_metrics(self, *, transient: float = 20.0, allow_diverged: bool = False) -> Any:
        """The cross-track figures of a path-following run (:func:`usvcore.path_metrics`):
        RMS and largest ``|e|`` after ``transient`` seconds, the integral of ``|e|``, the time
        the path was finished and the control effort.

        Parameters
        ----------
        transient : float
            Seconds left out of the RMS and largest cross-track errors (the approach).
        allow_diverged : bool
            For a diverged run, the figures of its valid part.

        Returns
        -------
        usvcore.path_metrics.PathMetrics
        """
        from .path_metrics import path_metrics

        return path_metrics(self, transient=transient, allow_diverged=allow_diverged)

    def miac(self, *, allow_diverged: bool = False) -> dict[str, float]:
        """MIAC (44) of x, y and psi: ``1/(t_f - t_0) * integral |e| dt``, by the trapezoidal
        rule over every RK4 step (not only the recorded samples).

        Parameters
        ----------
        allow_diverged : bool
            For a diverged run, return the index of the valid part, ``[0, last_valid_time]``
            (the mean of ``|e|`` before the blow-up, not comparable with a full run's).

        Returns
        -------
        dict of str to float
            ``{"x": ..., "y": ..., "psi": ...}``: MIAC of x (m), y (m) and psi (rad).

        Raises
        ------
        DivergenceError
            The run diverged and ``allow_diverged`` is false, or nothing of it was valid.
        """
        self._check_valid("miac", allow_diverged)
        return dict(zip(_CHANNELS, self._miac, strict=True))

    def peak_error(self, *, allow_diverged: bool = False) -> dict[str, float]:
        """``max |e_j|`` over every RK4 step (heading wrapped), per channel; the valid part of a
        diverged run only with ``allow_diverged`` (as :meth:`miac`).

        Parameters
        ----------
        allow_diverged : bool
            For a diverged run, return the peak over the valid part ``[0, last_valid_time]``.

        Returns
        -------
        dict of str to float
            ``{"x": ..., "y": ..., "psi": ...}``: peak ``|e|`` of x (m), y (m) and psi (rad).

        Raises
        ------
        DivergenceError
            The run diverged and ``allow_diverged`` is false, or nothing of it was valid.
        """
        self._check_valid("peak_error", allow_diverged)
        return dict(zip(_CHANNELS, self._peak_error, strict=True))

    def control_effort(self, *, allow_diverged: bool = False) -> dict[str, float]:
        """Mean absolute control ``1/(t_f - t_0) * integral |tau_j| dt`` (trapezoid over every
        step) of ``X`` (N), ``Y`` (N), ``N`` (N m); the valid part of a diverged run only with
        ``allow_diverged`` (as :meth:`miac`).

        Parameters
        ----------
        allow_diverged : bool
            For a diverged run, return the mean over the valid part ``[0, last_valid_time]``.

        Returns
        -------
        dict of str to float
            ``{"X": ..., "Y": ..., "N": ...}``: mean ``|tau_j|`` in N, N and N m.

        Raises
        ------
        DivergenceError
            The run diverged and ``allow_diverged`` is false, or nothing of it was valid.
        """
        self._check_valid("control_effort", allow_diverged)
        return dict(zip(("X", "Y", "N"), self._control_effort, strict=True))

    @property
    def final_observer_error(self) -> NDArray[np.float64] | None:
        """``d - d-hat`` at the last valid time, or None without an observer."""
        if self._observer_error is None:
            return None
        return np.array(self._observer_error)

    def _check_valid(self, what: str, allow_diverged: bool) -> None:
        if self.status != "ok":
            if not allow_diverged:
                index = "MIAC" if what == "miac" else what
                raise DivergenceError(
                    f"{what}: the run {self.status} at t = {self.status_time!r} "
                    f"({self.status_reason}); {index} over [0, t_final] does not exist. "
                    f"Use {what}(allow_diverged=True) for the valid part "
                    f"[0, {self.last_valid_time!r}]"
                )
            if not self.last_valid_time:
                raise DivergenceError(
                    f"{what}: the run {self.status} at t = {self.status_time!r} "
                    f"({self.status_reason}) before it had a valid step"
                )

    # The run's settings, from its spec (the keyword set of :func:`simulate`, defined once).

    @property
    def trajectory(self) -> Trajectory:
        """The reference tracked."""
        return self.spec.trajectory

    @property
    def controller(self) -> Controller:
        """The controller."""
        return self.spec.controller

    @property
    def vessel(self) -> Vessel:
        """The simulated plant."""
        return self.spec.vessel

    @property
    def disturbance_model(self) -> Disturbance:
        """The disturbance model d(t) (``disturbance`` is its record)."""
        return self.spec.disturbance

    @property
    def dt(self) -> float:
        """The RK4 step (s)."""
        return self.spec.dt

    @property
    def t_final(self) -> float:
        """The end time asked for (s): the spec's, or the trajectory's own."""
        return self.spec.end_time

    @property
    def initial_state(self) -> NDArray[np.float64]:
        """``[x, y, psi, u, v, r]`` at ``t = 0``, ``(6,)``, read-only."""
        return self.spec.start_state

    @property
    def record_every(self) -> int:
        """Every how many steps a sample was recorded."""
        return self.spec.record_every

    @property
    def divergence_bound(self) -> float:
        """The state bound beyond which the run counts as diverged."""
        return self.spec.divergence_bound

    @property
    def actuator(self) -> Actuator | None:
        """The actuator stage, or None (ideal actuators)."""
        return self.spec.actuator

    @property
    def sampling(self) -> SampledControl | None:
        """The sampled-data control stage, or None (continuous time)."""
        return self.spec.sampling

    @property
    def environment(self) -> Environment | None:
        """The environment stage, or None."""
        return self.spec.environment

    @property
    def seed(self) -> int:
        """The seed of the run's random sources."""
        return self.spec.seed

    def save(self, path: str | os.PathLike[str]) -> None:
        """Write the result to an NPZ file with its spec embedded as a scenario (see
        :func:`usvcore.save_result`).

        Parameters
        ----------
        path : str or os.PathLike
            The file to write.

        Raises
        ------
        ConfigurationError
            The run's trajectory cannot be written to a scenario (a user Trajectory subclass),
            or the file cannot be written.
        TypeError
            ``path`` is not a str or os.PathLike.
        """
        write_result(self, path)

    @property
    def ok(self) -> bool:
        """Whether the run reached ``t_final``."""
        return self.status == "ok"

    @property
    def allocation_residual(self) -> NDArray[np.float64]:
        """``tau_command - tau``: what the actuators could not deliver, ``(n, 3)``."""
        cmd = self.tau if self.tau_command is None else self.tau_command
        return cmd - self.tau

    @property
    def limited_fraction(self) -> float:
        """Share of actuator updates in which a magnitude or rate limit was active."""
        return self.limited_updates / self.actuator_updates if self.actuator_updates else 0.0

    @property
    def disturbance_error(self) -> NDArray[np.float64] | None:
        """``d - d-hat``, or None without an observer."""
        if self.disturbance_estimate is None:
            return None
        return self.disturbance - self.disturbance_estimate

    def plot(self, ax: Any = None, kind: str = "all") -> Figure:
        """A matplotlib figure of the run (:func:`usvcore.plots.plot_result`).

        Parameters
        ----------
        ax : matplotlib Axes or sequence of three Axes, optional
            Where to draw; default a new pyplot figure.
        kind : {"all", "path", "errors", "tau", "disturbance"}
            The path against the reference in the plane, the errors, the control, ``d``
            against ``d-hat``, or all of them (``d-hat`` only with an observer). For a
            :class:`usvcore.PathFollowing` run, ``"path"`` draws the path, its waypoints and
            the track (:func:`usvcore.plots.plot_path_following`).

        Returns
        -------
        matplotlib.figure.Figure

        Raises
        ------
        ValueError
            An unknown ``kind``, or ``kind="all"`` with ``ax`` given.
        TypeError
            ``ax`` is neither an Axes nor a sequence of them.
        """
        from .plots import plot_result

        return plot_result(self, ax=ax, kind=kind)

    def animate(
        self,
        path: str | os.PathLike[str] | None = None,
        *,
        fps: float = 10.0,
        speed: float | None = None,
        every: int | None = None,
        frames: int | None = None,
        dpi: float = 80.0,
        figsize: tuple[float, float] = (6.0, 5.0),
        hull_length: float | None = None,
    ) -> Any:
        """An animation of the run: the hull moving along the reference (or a path-following
        run's path and waypoints), the track so far, the force arrow and the time
        (:func:`usvcore.animation.animate`).

        Parameters
        ----------
        path : str or os.PathLike, optional
            The file to write: ``.gif`` (Pillow) or ``.mp4`` (ffmpeg, where matplotlib finds
            it). None: the :class:`matplotlib.animation.FuncAnimation` is returned instead
            (to show in a notebook or a window).
        fps : float
            Frames per second of the file.
        speed : float, optional
            Simulated seconds per second of the file.
        every : int, optional
            A frame every ``every`` recorded samples.
        frames : int, optional
            The number of frames, evenly spaced in time. At most one of ``speed``, ``every``
            and ``frames``; with none, 60 frames (:data:`usvcore.animation.DEFAULT_FRAMES`).
        dpi : float
            Pixels per inch of the frames.
        figsize : (float, float)
            Width and height (inches).
        hull_length : float, optional
            The drawn hull length (m); default 4 % of the plane shown (plus 2 m).

        Returns
        -------
        pathlib.Path or matplotlib.animation.FuncAnimation
            The file written, or the animation when ``path`` is None.

        Raises
        ------
        ConfigurationError
            An unknown suffix, a writer that is not available, an option out of range, or
            more than one of ``speed``, ``every`` and ``frames``.
        TypeError
            An option of the wrong type.
        """
        from .animation import animate

        return animate(
            self,
            path,
            fps=fps,
            speed=speed,
            every=every,
            frames=frames,
            dpi=dpi,
            figsize=figsize,
            hull_length=hull_length,
        )

    def to_dict(self) -> dict[str, NDArray[Any]]:
        """The records as named columns, one entry per sample
        (:func:`usvcore.frames.result_columns`).

        Returns
        -------
        dict of str to (n,) ndarray
            ``t``, ``x, y, psi``, ``u, v, r``, the reference ``x_d, ...`` and ``x_d_dot, ...``,
            the errors ``x_e, ...``, the control ``X, Y, N``, the disturbance ``d_X, ...``, and
            the optional records the run has (``d_hat_X, ...`` with an observer, ...).
        """
        from .frames import result_columns

        return result_columns(self)

    def to_dataframe(self) -> pd.DataFrame:
        """The records as a :class:`pandas.DataFrame`, one row per sample (columns of
        :meth:`to_dict`).

        Returns
        -------
        pandas.DataFrame

        Raises
        ------
        ImportError
            pandas is not installed (``pip install pandas``).
        """
        from .frames import result_frame

        return result_frame(self)

    def __repr__(self) -> str:
        if self.status == "ok":
            m = "MIAC: " + ", ".join(
                f"{k}={v:.4g}" for k, v in zip(_CHANNELS, self._miac, strict=True)
            )
        else:
            m = f"{self.status} at t = {self.status_time:.6g}: {self.status_reason}"
        return (
            f"SimulationResult({self.trajectory.name}, {self.controller.kind}, "
            f"t_final={self.t_final:.6g}, samples={self.t.size}, status={self.status!r}, {m})"
        )


_ARRAY_FIELDS = (
    "t",
    "eta",
    "nu",
    "eta_d",
    "eta_d_dot",
    "error",
    "tau",
    "disturbance",
    "disturbance_estimate",
    "tau_command",
    "environment_load",
    "wave_elevation",
    "waterjet",
    "path",
)


__all__ = ["SimulationResult"]
