"""The control effort of a run whose actuators saturate is that of the *delivered* force.

``rust/core/src/metrics.rs`` defines the effort as ``1/(t_f - t_0) * integral |tau_j| dt`` by
the trapezoidal rule over every RK4 step, with ``tau`` the force the plant received
(``Sample::act``; ``result.tau`` records it, ``result.tau_command`` the controller's command).
Under force limits the two differ by far: here the effort is pinned against the trapezoid of
the delivered force of the independent numpy loop (``reference_loop.simulate(...,
force_limit=)``, which clips the command), of the core's own records, of a run recording
every tenth step, and of ``simulate_batch``; the command's trapezoid is shown to be another
number.
"""

from __future__ import annotations

import numpy as np
import pytest
import usvcore

try:  # tests/ as a package
    from . import reference_loop as ref
except ImportError:  # tests/ on sys.path
    import reference_loop as ref

DT = 4e-3
T_FINAL = 12.0
#: id -> (controller, magnitude limits): PID (42) saturates in yaw in 91 % of the steps (its
#: command's effort in N is 11 times the delivered), C3 in every channel in all but the first
#: step (the boundary layer chatters against the limits).
CASES = {
    "pid": ("pid", (60.0, 60.0, 25.0)),
    "dobsmc": ("dobsmc", (30.0, 30.0, 15.0)),
}


def trapezoid_mean_abs(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``1/(t_f - t_0) * integral |x_j| dt`` by the trapezoid over the samples ``(t, x)``."""
    a = np.abs(x)
    return ((a[1:] + a[:-1]) / 2 * np.diff(t)[:, None]).sum(axis=0) / (t[-1] - t[0])


def _effort(res) -> np.ndarray:
    return np.array(list(res.control_effort().values()))


@pytest.mark.parametrize("case", list(CASES))
def test_effort_under_force_limits_is_that_of_the_delivered_force(case: str) -> None:
    """Tolerances: the core's tau agrees with the numpy loop's to 7e-10 N (measured; round-off
    of the same RK4 steps), so their means of |tau| agree to that; 1e-6 N is the tolerance of
    ``test_reference.py`` for tau. The core's effort and the trapezoid of its own records are
    the same sums in another order (rtol 1e-12)."""
    ctrl, limits = CASES[case]
    reference = ref.ReferencePid() if ctrl == "pid" else ref.ReferenceDobSmc()
    rr = ref.simulate("SET1", reference, t_final=T_FINAL, dt=DT, force_limit=limits)
    res = usvcore.simulate(
        "SET1", ctrl, dt=DT, t_final=T_FINAL, actuator=usvcore.ForceLimits(max=list(limits))
    )
    assert res.status == "ok"
    # result.tau is the delivered force: the command clipped to the limits
    np.testing.assert_array_equal(res.tau, np.clip(res.tau_command, -np.array(limits), limits))
    np.testing.assert_allclose(res.tau, rr.tau, rtol=0, atol=1e-6)
    bites = np.abs(rr.tau_command) > np.array(limits)
    assert bites.any(axis=1).mean() > 0.9, f"the limits bite in {bites.any(axis=1).mean():.0%}"

    delivered = trapezoid_mean_abs(rr.t, rr.tau)
    commanded = trapezoid_mean_abs(rr.t, rr.tau_command)
    effort = _effort(res)
    np.testing.assert_allclose(effort, delivered, rtol=0, atol=1e-6)
    np.testing.assert_allclose(effort, trapezoid_mean_abs(res.t, res.tau), rtol=1e-12)
    # ... and not the command's: in the saturated channels it is several times larger
    assert np.all(effort <= np.array(limits))
    assert np.max(commanded / effort) > 5.0, (commanded, effort)

    # Over every RK4 step, not the recorded samples: recording every tenth step changes nothing
    sparse = usvcore.simulate(
        "SET1",
        ctrl,
        dt=DT,
        t_final=T_FINAL,
        actuator=usvcore.ForceLimits(max=list(limits)),
        record_every=10,
    )
    np.testing.assert_array_equal(_effort(sparse), effort)
    batch = usvcore.simulate_batch(
        [
            usvcore.Scenario(
                "SET1",
                ctrl,
                dt=DT,
                t_final=T_FINAL,
                actuator=usvcore.ForceLimits(max=list(limits)),
            )
        ],
        threads=1,
    )
    np.testing.assert_array_equal(batch.control_effort[0], effort)


def test_sampled_effort_is_that_of_the_held_delivered_force() -> None:
    """Sampled-data control with magnitude and rate limits: the held delivered force is what the
    effort integrates over every RK4 step, not the command (the limits of
    ``docs/beyond_the_paper.md``, "Rate limits are not [benign]": active in every update)."""
    limits, rates = (60.0, 60.0, 40.0), (1000.0, 1000.0, 500.0)
    res = usvcore.simulate(
        "SET1",
        "dobsmc",
        t_final=6.0,
        sampling=usvcore.SampledControl(0.002),
        actuator=usvcore.ForceLimits(max=list(limits), rate=list(rates)),
    )
    assert res.status == "ok" and res.limited_fraction > 0.9
    assert np.all(np.abs(res.tau) <= limits)
    effort = _effort(res)
    np.testing.assert_allclose(effort, trapezoid_mean_abs(res.t, res.tau), rtol=1e-12)
    commanded = trapezoid_mean_abs(res.t, res.tau_command)
    assert np.max(commanded / effort) > 2.0, (commanded, effort)
