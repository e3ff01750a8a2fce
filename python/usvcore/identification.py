"""Identification of first-order models from simulated step responses of the nonlinear plant,
as C1's source identifies its "identified dynamic model" (Shin, Kwak and Lee 2017).

Experiments (open loop, :class:`usvcore.OpenLoop`, no disturbance), each started at the
equilibrium (8) ``u = u0, v = r = 0`` with the equilibrium thrust ``T0`` and a step applied
from ``t = 0``:

- **surge**: a thrust step ``T0 -> T0 + dT`` (``dT = 5 % T0``), recorded over ``surge_window``;
- **sway**, **yaw**: a side-force step ``d tau_y`` and a yaw-moment step ``d tau_n``, recorded
  over ``lateral_window``.

Each response is fitted by linear least squares to the exact zero-order-hold discretisation
of a linear model, ``x[k+1] = Phi x[k] + Gamma u``, and converted back to continuous time
(matrix logarithm), so a truly linear first-order system is recovered exactly. Surge is
fitted alone (``v = r = 0`` stays exact). Sway and yaw are fitted together: at the paper's
3 m/s the sway-yaw pair is open-loop *unstable* (eigenvalue near +5 s^-1, see
:mod:`usvcore.linear`), so each step response soon follows the unstable mode, and a
single-axis first-order fit would identify that mode, not the axis (its time constant would
depend on the window). With both velocities as regressors, the per-axis time constant and gain
are those of the axis with the other one as measured coupling, which is what C1's model
``nu_i-dot = -a_i nu_i + b_i tau_i + w_i`` calls ``w_i``. The lateral steps are small (1e-3 N,
1e-4 N m) and the window short (1 s) so the responses stay in the linear range.

From the fit, :func:`usvcore.linear.first_order` reads off C1's ``a_i, b_i`` and the
coefficients of (9)-(11), the same way it does from the exact Jacobian, so the two columns of
:meth:`Identification.table` are comparable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ._validate import frozen, real
from .controllers import Adsc, OpenLoop
from .errors import ConfigurationError, UsvcoreError
from .linear import LinearModel, first_order, linearize
from .simulation import SimulationResult, simulate
from .spec import DIVERGENCE_BOUND
from .tables import Table
from .trajectory import Line, SegmentTrajectory
from .vessel import Vessel, get_vessel

FloatArray = NDArray[np.float64]

#: The gains of C1 besides its model (``a``, ``b``).
_ADSC_GAINS = frozenset({"k_v", "k_c1", "k_c2", "d_w", "tau", "gamma"})

#: Thrust step of the surge experiment, as a fraction of T0.
SURGE_STEP = 0.05
#: Side-force step (N) and yaw-moment step (N m) of the lateral experiments.
LATERAL_STEPS = (1e-3, 1e-4)


@dataclass(frozen=True)
class StepResponse:
    """One experiment: the measured response and the identified model's response.

    Built by :func:`identify`; the constructor's parameters are its attributes.

    Parameters
    ----------
    name : str
        ``"surge"``, ``"sway"`` or ``"yaw"``.
    t : (n,)
        Sample times (s).
    measured, fitted : (n, k)
        Deviations from (8) of the fitted states, from the nonlinear plant and from the
        identified model (surge: ``u`` in m/s; lateral: ``v`` in m/s and ``r`` in rad/s).
    step : (3,)
        The force step applied, ``[X (N), Y (N), N (N m)]``.
    """

    name: str
    t: FloatArray
    measured: FloatArray
    fitted: FloatArray
    step: FloatArray

    @property
    def relative_residual(self) -> float:
        """RMS of ``measured - fitted`` over the RMS of ``measured``."""
        num = np.sqrt(np.mean((self.measured - self.fitted) ** 2))
        return float(num / np.sqrt(np.mean(self.measured**2)))


@dataclass(frozen=True)
class Identification:
    """Identified linear models of a vessel at the equilibrium (8).

    Parameters
    ----------
    vessel : Vessel
    u0, T0, x_delta : float
    a, b : (3,)
        C1's per-axis model ``nu_i-dot = -a_i nu_i + b_i tau_i`` (surge, sway, yaw).
    A_nu, B_nu : (3, 3)
        The identified body-frame model ``d nu-dot = A_nu d nu + B_nu d tau`` (surge row and
        column from the surge experiment, the sway-yaw block from the lateral ones; the
        surge-lateral cross terms, zero at (8), are not identified and left 0).
    coefficients : dict
        (9)-(11) and the per-axis values, read off ``A_nu``, ``B_nu`` by
        :func:`usvcore.linear.first_order`.
    linear : LinearModel
        The linearisation at the same point, for comparison.
    responses : tuple of StepResponse
    """

    vessel: Vessel
    u0: float
    T0: float
    x_delta: float
    a: FloatArray
    b: FloatArray
    A_nu: FloatArray
    B_nu: FloatArray
    coefficients: dict[str, float]
    linear: LinearModel
    responses: tuple[StepResponse, ...]

    def adsc(self, **gains: Any) -> Adsc:
        """C1 (:class:`usvcore.Adsc`) on this identified per-axis model ``a``, ``b``.

        Parameters
        ----------
        **gains
            The other parameters of :class:`usvcore.Adsc` (``k_v``, ``k_c1``, ``k_c2``,
            ``d_w``, ``tau``, ``gamma``); the paper's values by default.

        Returns
        -------
        Adsc

        Raises
        ------
        ConfigurationError
            A gain :class:`usvcore.Adsc` refuses.
        TypeError
            An unknown gain, or one of the wrong type.
        """
        unknown = sorted(set(gains) - _ADSC_GAINS)
        if unknown:
            raise TypeError(
                f"adsc: unknown gain {unknown[0]!r}; expected one of {sorted(_ADSC_GAINS)}"
            )
        return Adsc(a=self.a, b=self.b, **gains)

    def table(self) -> Table:
        """The identified coefficients beside the linearisation's: a :class:`usvcore.tables.Table`
        of rows ``(quantity, unit, identified, exact, paper)``.

        "exact" reads the same quantity off the Jacobian of (3) at (8); "paper" is
        :func:`usvcore.linear.linearize`'s closed form of (9)-(11) (None where the paper has
        none). The table is a sequence of those row tuples; it prints aligned, renders as
        markdown in a notebook and converts with ``to_dataframe()``.

        Returns
        -------
        Table
            13 rows, columns ``quantity, unit, identified, exact, paper``.
        """
        lin = self.linear
        exact = first_order(lin.A_nu, lin.B_nu, self.u0, self.T0, self.x_delta)
        ident = dict(self.coefficients)
        paper: dict[str, float | None] = dict(lin.coefficients())
        mass = self.vessel.mass_matrix()
        paper.update(
            {
                "a_1": -lin.a_u,
                "b_1": lin.b_u,
                "a_2": 1.0 / lin.tau_beta,
                "b_2": 1.0 / mass[1, 1],
                "a_3": 1.0 / lin.tau_r,
                "b_3": 1.0 / mass[2, 2],
                "B_r_delta": lin.B[3, 1],
            }
        )
        jet = np.array([0.0, -self.T0, self.x_delta * self.T0])
        ident["B_r_delta"] = float(self.B_nu[2] @ jet)
        exact["B_r_delta"] = float(lin.B_nu[2] @ jet)
        rows = [
            ("a_u", "1/s", "surge (9)"),
            ("b_u", "1/kg", "surge (9)"),
            ("tau_r", "s", "Nomoto (10)"),
            ("b_r", "1/s", "Nomoto (10), gain; paper: T0 x_delta / (I_z - N_r-dot) in 1/s^2"),
            ("B_r_delta", "1/s^2", "B[3, 1] of (14), yaw acceleration per rad of nozzle angle"),
            ("tau_beta", "s", "sideslip (11)"),
            ("K_beta", "s", "sideslip (11)"),
            ("a_1", "1/s", "C1 surge"),
            ("b_1", "1/kg", "C1 surge"),
            ("a_2", "1/s", "C1 sway"),
            ("b_2", "1/kg", "C1 sway"),
            ("a_3", "1/s", "C1 yaw"),
            ("b_3", "1/(kg m^2)", "C1 yaw"),
        ]
        return Table(
            columns=("quantity", "unit", "identified", "exact", "paper"),
            rows=tuple(
                (f"{k} [{what}]", unit, ident[k], exact[k], paper.get(k)) for k, unit, what in rows
            ),
            title=f"Identified vs linearised at u0 = {self.u0:g} m/s ({self.vessel.name} vessel)",
        )


def _straight(u0: float, t_final: float) -> SegmentTrajectory:
    """A straight nominal path at ``u0`` along x, for the open-loop runs' error records."""
    return SegmentTrajectory(np.zeros(3), u0, [Line(u0 * t_final)], name="straight")


def _step(
    vessel: Vessel, u0: float, tau: FloatArray, t_final: float, dt: float, every: int, what: str
) -> SimulationResult:
    res = simulate(
        _straight(u0, t_final),
        OpenLoop(tau),
        vessel=vessel,
        disturbance="none",
        dt=dt,
        t_final=t_final,
        initial_state=[0.0, 0.0, 0.0, u0, 0.0, 0.0],
        record_every=every,
    )
    if not res.ok:
        raise ConfigurationError(
            f"{what}: the open-loop step response diverged at t = {res.status_time:g} s "
            f"({res.status_reason}); use a shorter window"
        )
    return res


def fit_zoh(
    x: FloatArray | list[FloatArray], u: FloatArray | list[FloatArray], h: float
) -> tuple[FloatArray, FloatArray]:
    """Least-squares fit of ``x[k+1] = Phi x[k] + Gamma u[k]`` on uniformly sampled data
    (step ``h``), returned as the continuous-time ``(A, B)`` whose zero-order-hold
    discretisation is ``(Phi, Gamma)``.

    ``x`` is ``(n, nx)``, ``u`` is ``(n, nu)``; rows from several experiments may be stacked
    as long as each experiment's transitions are consecutive (pass ``x`` and ``u`` lists of
    arrays to keep their boundaries).

    Parameters
    ----------
    x : (n, nx) ndarray or list of them
        The sampled states, one array per experiment.
    u : (n, nu) ndarray or list of them
        The inputs held over each sample interval, matching ``x`` row for row.
    h : float
        The sample step (s).

    Returns
    -------
    A : (nx, nx) ndarray
        Continuous-time state matrix, ``Phi = expm(A h)``.
    B : (nx, nu) ndarray
        Continuous-time input matrix (the zero-order-hold ``Gamma``'s source).

    Raises
    ------
    UsvcoreError
        The fitted transition matrix has no real matrix logarithm (e.g. a negative real
        eigenvalue: the data are not a sampled continuous-time linear system).
    ValueError
        ``x`` and ``u`` are lists of different lengths.
    """
    xs = x if isinstance(x, list) else [x]
    us = u if isinstance(u, list) else [u]
    reg = np.vstack([np.hstack([xi[:-1], ui[:-1]]) for xi, ui in zip(xs, us, strict=True)])
    nxt = np.vstack([xi[1:] for xi in xs])
    nx, nu = xs[0].shape[1], us[0].shape[1]
    theta, *_ = np.linalg.lstsq(reg, nxt, rcond=None)
    phi, gamma = theta[:nx].T, theta[nx:].T
    aug = np.zeros((nx + nu, nx + nu))
    aug[:nx, :nx] = phi
    aug[:nx, nx:] = gamma
    aug[nx:, nx:] = np.eye(nu)
    from scipy.linalg import logm  # scipy loads on first use, not with `import usvcore`

    log = logm(aug) / h
    log = np.real_if_close(log, tol=1e6)
    if np.iscomplexobj(log):
        raise UsvcoreError("fit_zoh: the fitted transition matrix has no real logarithm")
    return np.asarray(log[:nx, :nx], dtype=float), np.asarray(log[:nx, nx:], dtype=float)


def _predict(a: FloatArray, b: FloatArray, u: FloatArray, n: int, h: float) -> FloatArray:
    """Response of ``x-dot = a x + b u`` (constant ``u``) from ``x = 0`` at ``k h``."""
    nx = a.shape[0]
    aug = np.zeros((nx + 1, nx + 1))
    aug[:nx, :nx] = a
    aug[:nx, nx] = b @ u
    from scipy.linalg import expm

    e = expm(aug * h)
    phi, gam = e[:nx, :nx], e[:nx, nx]
    out = np.zeros((n, nx))
    for k in range(1, n):
        out[k] = phi @ out[k - 1] + gam
    return out


def identify(
    vessel: str | Vessel = "paper",
    u0: float = 3.0,
    *,
    x_delta: float | None = None,
    dt: float = 1e-3,
    surge_window: float = 60.0,
    lateral_window: float = 1.0,
) -> Identification:
    """Identify C1's per-axis models and the coefficients of (9)-(11) from step responses of
    the nonlinear plant at the equilibrium (8) (see the module docstring for the experiments).

    Parameters
    ----------
    vessel : "paper", "cybership2" or Vessel
    u0 : float
        Equilibrium speed (m/s).
    x_delta : float, optional
        Nozzle-to-CG distance for (10); default the vessel's.
    dt : float
        RK4 step of the experiments (s); the lateral responses are sampled every step, the
        surge one every 10.
    surge_window, lateral_window : float
        Length of the recorded responses (s).

    Returns
    -------
    Identification

    Raises
    ------
    ConfigurationError
        An unknown vessel preset; ``u0``, ``dt`` or a window not finite and > 0; ``u0`` at or
        above the divergence bound; a window shorter than 10 samples; ``u0 * window`` not
        finite; an open-loop step response that diverged (use a shorter window); or what
        :func:`usvcore.linear.linearize` refuses (``x_delta`` not finite).
    TypeError
        A vessel that is neither a name nor a Vessel, or a value that is not a number.
    UsvcoreError
        The fitted transition matrix has no real logarithm (:func:`fit_zoh`).
    """
    v = get_vessel(vessel)
    u0 = real("u0", u0, positive=True)
    if u0 >= DIVERGENCE_BOUND:
        raise ConfigurationError(
            f"u0: the experiments start at u = u0, which must be below their divergence bound "
            f"{DIVERGENCE_BOUND:g} m/s, got {u0:.6g}"
        )
    lin = linearize(v, u0, None, x_delta)
    u0, t0, xd = lin.u0, lin.T0, lin.x_delta
    dt = real("dt", dt, positive=True)
    surge_window = real("surge_window", surge_window, positive=True)
    lateral_window = real("lateral_window", lateral_window, positive=True)
    every = 10
    for name, window, h in (
        ("surge_window", surge_window, every * dt),
        ("lateral_window", lateral_window, dt),
    ):
        if window < 10 * h:
            raise ConfigurationError(
                f"{name}: the fit needs at least 10 samples ({10 * h:g} s at dt = {dt:g}), "
                f"got {window:g} s"
            )
    if not math.isfinite(u0 * max(surge_window, lateral_window)):
        raise ConfigurationError(
            f"u0: the experiments' straight path u0 * window = {u0:.6g} m/s * "
            f"{max(surge_window, lateral_window):.6g} s is not finite; use a smaller u0 or window"
        )
    base = np.array([t0, 0.0, 0.0])

    # Surge: thrust step, u alone.
    d_t = SURGE_STEP * t0
    step = np.array([d_t, 0.0, 0.0])
    res = _step(v, u0, base + step, surge_window, dt, every, "surge_window")
    h = dt * every
    du = (res.nu[:, 0] - u0)[:, None]
    n = du.shape[0] - 1 if res.t[-1] - res.t[-2] < h * (1 - 1e-9) else du.shape[0]
    du = du[:n]
    a_s, b_s = fit_zoh(du, np.full((n, 1), d_t), h)
    surge = StepResponse(
        "surge",
        frozen(res.t[:n]),
        frozen(du),
        frozen(_predict(a_s, b_s, np.array([d_t]), n, h)),
        frozen(step),
    )

    # Sway and yaw: side-force and yaw-moment steps, (v, r) together.
    xs, us, runs = [], [], []
    for axis, size in ((1, LATERAL_STEPS[0]), (2, LATERAL_STEPS[1])):
        step = np.zeros(3)
        step[axis] = size
        res = _step(v, u0, base + step, lateral_window, dt, 1, "lateral_window")
        x = np.array(res.nu[:, 1:3])
        u = np.tile(step[1:3], (x.shape[0], 1))
        xs.append(x)
        us.append(u)
        runs.append((res.t, x, step))
    a_l, b_l = fit_zoh(xs, us, dt)
    lateral = tuple(
        StepResponse(
            name,
            frozen(t),
            frozen(x),
            frozen(_predict(a_l, b_l, stp[1:3], x.shape[0], dt)),
            frozen(stp),
        )
        for name, (t, x, stp) in zip(("sway", "yaw"), runs, strict=True)
    )

    a_nu = np.zeros((3, 3))
    b_nu = np.zeros((3, 3))
    a_nu[0, 0], b_nu[0, 0] = a_s[0, 0], b_s[0, 0]
    a_nu[1:, 1:], b_nu[1:, 1:] = a_l, b_l
    coeffs = first_order(a_nu, b_nu, u0, t0, xd)
    a = np.array([coeffs["a_1"], coeffs["a_2"], coeffs["a_3"]])
    b = np.array([coeffs["b_1"], coeffs["b_2"], coeffs["b_3"]])
    return Identification(
        vessel=v,
        u0=u0,
        T0=t0,
        x_delta=xd,
        a=frozen(a),
        b=frozen(b),
        A_nu=frozen(a_nu),
        B_nu=frozen(b_nu),
        coefficients=coeffs,
        linear=lin,
        responses=(surge, *lateral),
    )


__all__ = ["Identification", "StepResponse", "fit_zoh", "identify"]
