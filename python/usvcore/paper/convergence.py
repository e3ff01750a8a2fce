"""Sampled-data control against continuous time: how MIAC converges as the control period
shrinks (a study over :func:`usvcore.simulate` runs with :class:`usvcore.SampledControl`)."""

from __future__ import annotations

from ..simulation import simulate


def convergence_table(
    trajectory: str = "SET1",
    controllers: tuple[str, ...] = ("dobsmc", "pid"),
    periods: tuple[float, ...] = (0.00025, 0.0005, 0.001, 0.002, 0.003, 0.004, 0.005, 0.01, 0.02),
    dt: float = 2.5e-4,
) -> str:
    """MIAC of sampled-data control against the control period, beside continuous time.

    Every run uses the RK4 step ``min(dt, T_c)`` (so ``T_c`` is a whole multiple) and the
    paper's vessel and disturbance (43); the continuous-time row uses ``dt``.

    Parameters
    ----------
    trajectory : str
        ``"SET1"`` or ``"SET2"``.
    controllers : tuple of str
        Controller names (as :func:`usvcore.simulate` takes them).
    periods : tuple of float
        Control periods ``T_c`` (s).
    dt : float
        RK4 step of the continuous-time runs (s).

    Returns
    -------
    str
        A markdown table with MIAC x, y, psi and the largest relative deviation from continuous
        time.

    Raises
    ------
    ConfigurationError, TypeError
        As :func:`usvcore.simulate` for a bad argument.
    """
    lines = [
        "| controller | T_c (ms) | MIAC x | MIAC y | MIAC psi | max rel. deviation |",
        "|---|---|---|---|---|---|",
    ]
    for c in controllers:
        base = simulate(trajectory, c, dt=dt)
        bm = base.miac()
        lines.append(f"| {c} | continuous | {bm['x']:.4g} | {bm['y']:.4g} | {bm['psi']:.4g} | 0 |")
        for tc in periods:
            res = simulate(trajectory, c, dt=min(dt, tc), sampling=tc)
            if not res.ok:
                lines.append(f"| {c} | {1e3 * tc:g} | diverged at {res.status_time:.3g} s | | | |")
                continue
            m = res.miac()
            dev = max(abs(m[k] - bm[k]) / bm[k] for k in bm)
            lines.append(
                f"| {c} | {1e3 * tc:g} | {m['x']:.4g} | {m['y']:.4g} | {m['psi']:.4g} | {dev:.3g} |"
            )
    return "\n".join(lines)


__all__ = ["convergence_table"]
