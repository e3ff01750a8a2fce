"""A property test over the public API (issue 15): ``simulate``, ``Scenario`` and
``simulate_batch`` with every argument drawn from a mix of valid and invalid values, and the
stage and model constructors with them. Whatever is drawn:

- the only errors raised are usvcore errors (ValueError subclasses) or TypeError;
- every ``"ok"`` result holds only finite numbers, records and indices alike;
- every saved result loads back equal, array for array and index for index (and every
  scenario a file can hold reads back equal; ``sweep`` gives ``simulate_batch``'s outcome).

At least 500 examples (``settings(max_examples=...)`` here; CI runs it derandomised through the
hypothesis profile that ``CI=true`` selects). Runs stay short: ``t_final`` at most 0.5 s and a
small memory budget.
"""

from __future__ import annotations

import math
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import usvcore
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from usvcore import Scenario, UsvcoreError

RECORDS = ("t", "eta", "nu", "eta_d", "eta_d_dot", "error", "tau", "disturbance")
OPTIONAL = ("disturbance_estimate", "tau_command", "environment_load", "wave_elevation", "waterjet")

junk = st.one_of(
    st.none(),
    st.booleans(),
    st.text(max_size=4),
    st.sampled_from(
        [math.nan, math.inf, -math.inf, -1.0, 0.0, 1e300, 1e-300, 2**63, 2**70, -(2**63), 1.5]
    ),
    st.sampled_from([1j, "١٢", b"1", [1.0, 2.0], [[1.0]], {"a": 1}]),
    st.just(np.ma.masked_array([1.0, 2.0, 3.0], mask=[1, 0, 0])),
    st.just(np.array([1.0, 2.0, 3.0]) + 0j),
)


@st.composite
def _mostly(draw, valid: st.SearchStrategy, bad: st.SearchStrategy) -> object:
    return draw(bad) if draw(st.integers(0, 19)) == 0 else draw(valid)


def mostly(valid: st.SearchStrategy, bad: st.SearchStrategy = junk) -> st.SearchStrategy:
    """``valid`` 19 times in 20, else junk: most calls reach the core."""
    return _mostly(valid, bad)


def _call(fn, *args, **kwargs):
    """``fn(...)``, or None if it raised one of the allowed errors (anything else propagates)."""
    try:
        return fn(*args, **kwargs)
    except (UsvcoreError, TypeError) as exc:
        event(f"{type(exc).__name__} from {getattr(fn, '__name__', fn)}")
        return None


class _NanAfter(usvcore.Trajectory):
    """A user trajectory that turns NaN part-way."""

    name = "nan"
    t_final = 0.3
    eta0 = np.zeros(3)
    nu0 = np.array([1.0, 0.0, 0.0])

    def evaluate(self, t):
        t = np.atleast_1d(np.asarray(t, dtype=float))
        eta = np.column_stack([t, 0 * t, 0 * t])
        eta[t > 0.1, 0] = np.nan
        return eta, np.tile([1.0, 0.0, 0.0], (t.size, 1)), np.zeros((t.size, 3))


class _NoEnd(usvcore.Trajectory):
    name = "no t_final"
    eta0 = np.zeros(3)
    nu0 = np.zeros(3)

    def evaluate(self, t):
        z = np.zeros((np.atleast_1d(t).size, 3))
        return z, z, z


def _line(end: float) -> usvcore.ArrayTrajectory:
    t = np.linspace(0.0, end, 21)
    return usvcore.ArrayTrajectory(t, np.column_stack([2.0 * t, 0.5 * t, 0.0 * t]), name="line")


trajectories = mostly(
    st.one_of(
        st.sampled_from(["SET1", "SET2", "set2"]),
        st.sampled_from([0.2, 1.0]).map(_line),
        st.just(
            usvcore.SegmentTrajectory(
                [0.0, 0.0, 0.0], 2.0, [usvcore.Line(0.4), usvcore.Arc(1.0, 1.0)]
            )
        ),
        st.builds(_NanAfter),
        st.builds(_NoEnd),
    ),
    st.one_of(junk, st.just("SET3")),
)
gains = st.one_of(
    st.floats(-20.0, 200.0), st.lists(st.floats(-20.0, 200.0), min_size=3, max_size=3)
)
controllers = mostly(
    st.one_of(
        st.sampled_from(["dobsmc", "pid", "adsc", "c1", "c2", "c3", "nope"]),
        st.fixed_dictionaries({"k": mostly(gains), "delta": mostly(st.floats(1e-4, 5.0))}).map(
            lambda kw: ("dobsmc", kw)
        ),
        st.fixed_dictionaries({"kp": mostly(gains), "ki": mostly(gains)}).map(
            lambda kw: ("pid", kw)
        ),
        st.fixed_dictionaries({"k_v": mostly(st.floats(0.1, 300.0))}).map(lambda kw: ("adsc", kw)),
        mostly(st.lists(st.floats(-100.0, 100.0), min_size=3, max_size=3)).map(
            lambda tau: ("open_loop", {"tau": tau})
        ),
    )
)
_CLASSES = {
    "dobsmc": usvcore.DobSmc,
    "pid": usvcore.Pid,
    "adsc": usvcore.Adsc,
    "open_loop": usvcore.OpenLoop,
}
vessel_params = st.sampled_from(
    ["m", "iz", "x_u", "y_v", "n_r", "x_udot", "y_vdot", "xg", "x_absu_u", "y_absv_v", "n_absr_r"]
)
# Scale factors up to 1e308 either way (a coefficient near 1e307 made an index overflow under
# "ok"), and negative ones; a coefficient that is 0 in the paper is set to -factor instead.
vessel_factors = st.one_of(
    st.floats(0.1, 10.0),
    st.floats(-300.0, 308.0).map(lambda e: 10.0**e),
    st.sampled_from([-1.0, -1e300, 1e300, 1e-300, 1e307, 1e308]),
)
vessels = mostly(
    st.one_of(
        st.sampled_from(["paper", "cybership2", "PAPER", "nope"]),
        st.tuples(vessel_params, mostly(vessel_factors)).map(lambda pv: ("scale", pv)),
        # Surge damping near the float limit: the control (or its effort's integral) overflows
        # (drawn often: most such runs end before their indices can overflow).
        st.floats(306.0, 308.25).map(lambda e: ("scale", ("x_absu_u", 10.0**e))),
        st.floats(307.0, 307.9).map(lambda e: ("scale", ("x_absu_u", 10.0**e))),
    )
)
# Initial states near the float limit (with a bound of the same size, the state stays valid
# while the error's MIAC integral overflows, or an infinite command is clipped by limits).
initial_states = st.one_of(
    st.lists(st.floats(-100.0, 100.0), min_size=6, max_size=6),
    st.lists(st.sampled_from([0.0, 1.0, 1e154, 1e308, -1.7e308]), min_size=6, max_size=6),
)
disturbances = mostly(
    st.one_of(
        st.sampled_from(["paper", "none", None]),
        mostly(st.lists(st.floats(-100.0, 100.0), min_size=3, max_size=3)).map(
            lambda b: ("bias", b)
        ),
    )
)
actuators = mostly(
    st.one_of(
        st.none(),
        mostly(st.lists(st.floats(1.0, 300.0), min_size=3, max_size=3)).map(
            lambda m: ("forces", m)
        ),
        mostly(st.floats(1.0, 300.0)).map(lambda t: ("waterjet", t)),
    )
)
samplings = mostly(st.one_of(st.none(), st.sampled_from([0.001, 0.002, 0.003, 0.0025])))
environments = mostly(
    st.one_of(
        st.none(),
        mostly(st.floats(0.0, 1.0)).map(lambda v: ("current", v)),
        mostly(st.floats(0.0, 0.2)).map(lambda hs: ("waves", hs)),
        mostly(st.floats(0.0, 10.0)).map(lambda v: ("wind", v)),
    )
)
options = st.fixed_dictionaries(
    {},
    optional={
        "vessel": vessels,
        "disturbance": disturbances,
        "dt": mostly(st.sampled_from([1e-3, 2e-3, 5e-3, 0.02, 0.1])),
        "t_final": mostly(st.sampled_from([0.01, 0.1, 0.25, 0.5])),
        "initial_state": mostly(initial_states),
        "record_every": mostly(st.integers(1, 40)),
        "divergence_bound": mostly(st.sampled_from([1e8, 1e3, 10.0, 1e300, 1.7e308])),
        "actuator": actuators,
        "sampling": samplings,
        "environment": environments,
        "seed": mostly(st.integers(0, 2**64 - 1)),
    },
)


def _build(opts: dict) -> dict | None:
    """The objects the drawn descriptions stand for (None if a constructor refused)."""
    out = dict(opts)
    v = out.get("vessel")
    if isinstance(v, tuple) and v[0] == "scale":
        name, factor = v[1]
        paper = usvcore.Vessel.paper()
        base = getattr(paper, name)
        value = _call(lambda: base * factor if base != 0.0 else -factor)
        out["vessel"] = _call(paper.replace, **{name: value})
    d = out.get("disturbance")
    if isinstance(d, tuple) and d[0] == "bias":
        out["disturbance"] = _call(usvcore.Disturbance.constant, d[1])
    a = out.get("actuator")
    if isinstance(a, tuple) and a[0] == "forces":
        out["actuator"] = _call(usvcore.ForceLimits, max=a[1])
    elif isinstance(a, tuple) and a[0] == "waterjet":
        out["actuator"] = _call(usvcore.WaterJet, thrust_max=a[1])
    e = out.get("environment")
    if isinstance(e, tuple):
        kind, x = e
        make = {
            "current": lambda: usvcore.Current(x, 0.5),
            "waves": lambda: usvcore.Waves(x, 1.2),
            "wind": lambda: usvcore.Wind(x, 1.0),
        }[kind]
        out["environment"] = _call(make)
    for key in ("vessel", "disturbance", "actuator", "environment"):
        if key in opts and out[key] is None and opts[key] is not None:
            return None
    return out


def _controller(spec):
    if isinstance(spec, tuple) and len(spec) == 2 and spec[0] in _CLASSES:
        return _call(_CLASSES[spec[0]], **spec[1])
    return spec


def _check_ok_is_finite(res: usvcore.SimulationResult) -> None:
    event(f"result {res.status}")
    if "overflowed" in res.status_reason or "tau_command" in res.status_reason:
        # What was "ok" with an infinite index, or an internal error, before the core checked
        # every sample and index (issue 15).
        event("diverged on a non-finite sample or index")
    assert res.status in ("ok", "diverged")
    for key in RECORDS + OPTIONAL:
        arr = getattr(res, key)
        if arr is not None:
            assert np.isfinite(arr).all(), key
            assert arr.shape[0] == res.t.size, key
    if res.ok:
        for metric in (res.miac(), res.peak_error(), res.control_effort()):
            assert all(math.isfinite(v) for v in metric.values()), metric
        if res.final_observer_error is not None:
            assert np.isfinite(res.final_observer_error).all()
        assert res.t[-1] == res.t_final


def _assert_equal(a: usvcore.SimulationResult, b: usvcore.SimulationResult) -> None:
    for key in RECORDS + OPTIONAL:
        x, y = getattr(a, key), getattr(b, key)
        assert (x is None and y is None) or np.array_equal(x, y), key
    for key in ("_miac", "_peak_error", "_control_effort", "_observer_error"):
        x, y = getattr(a, key), getattr(b, key)
        assert (x is None and y is None) or np.array_equal(x, y, equal_nan=True), key
    for key in ("status", "status_time", "status_reason", "last_valid_time", "steps"):
        assert getattr(a, key) == getattr(b, key), key
    assert (a.actuator_updates, a.limited_updates) == (b.actuator_updates, b.limited_updates)
    assert a.spec == b.spec


def _round_trip(res: usvcore.SimulationResult, cut: float) -> None:
    if isinstance(res.trajectory, (_NanAfter, _NoEnd)):
        return  # a user Trajectory subclass cannot be written to a scenario file
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "r.npz"
        res.save(path)
        _assert_equal(usvcore.load_result(path), res)
        # A truncated copy is refused with a usvcore error naming the file, nothing else.
        data = path.read_bytes()
        short = Path(tmp) / "short.npz"
        short.write_bytes(data[: int(cut * len(data))])
        try:
            usvcore.load_result(short)
        except UsvcoreError as exc:
            assert str(exc).startswith(f"{short}: ")
        else:
            raise AssertionError("a truncated result file was accepted")


def _scenario_round_trip(scenario: Scenario) -> None:
    """A scenario that a file can hold reads back equal."""
    text = _call(scenario.to_toml)
    if text is not None:
        assert Scenario.from_toml(text) == scenario
    else:  # only a user Trajectory subclass has no file form
        assert isinstance(scenario.trajectory, (_NanAfter, _NoEnd))


@settings(max_examples=500, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    how=st.sampled_from(["simulate", "scenario", "batch"]),
    runs=st.lists(st.tuples(trajectories, controllers, options), min_size=1, max_size=3),
    cut=st.floats(0.0, 0.99),
)
def test_the_public_api_raises_only_usvcore_errors_and_keeps_every_result(how, runs, cut) -> None:
    built = []
    for traj, ctrl_spec, opts in runs:
        ctrl = _controller(ctrl_spec)
        kw = _build(opts)
        if ctrl is None or kw is None:
            continue
        kw["max_record_bytes"] = 2_000_000  # bounds the steps a run may take
        built.append((traj, ctrl, kw))
    if not built:
        return
    if how == "simulate":
        traj, ctrl, kw = built[0]
        res = _call(usvcore.simulate, traj, ctrl, **kw)
        results = [] if res is None else [res]
    else:
        scenarios = [
            s for s in (_call(Scenario, t, c, **kw) for t, c, kw in built) if s is not None
        ]
        if not scenarios:
            return
        if how == "scenario":
            _scenario_round_trip(scenarios[0])
            res = _call(scenarios[0].run)
            results = [] if res is None else [res]
        else:
            batch = usvcore.simulate_batch(scenarios, metrics_only=False, threads=2)
            assert batch.results is not None
            for i, (status, message) in enumerate(zip(batch.status, batch.messages, strict=True)):
                event(f"batch {status}")
                if status == "failed":
                    assert message.startswith(f"scenarios[{i}]: "), message
                    assert batch.results[i] is None
                else:
                    assert batch.results[i] is not None and batch.results[i].status == status
            ok = batch.ok
            assert np.isfinite(batch.miac[ok]).all() and np.isfinite(batch.peak_error[ok]).all()
            assert np.isfinite(batch.control_effort[ok]).all()
            results = [r for r in batch.results if r is not None]
            with ThreadPoolExecutor(2) as pool:  # sweep: the same runs, chunk by chunk
                swept = usvcore.sweep(scenarios, executor=pool, chunk_size=1, progress=False)
            assert swept.status.tolist() == batch.status.tolist()
            assert swept.messages == batch.messages
            assert np.array_equal(swept.miac, batch.miac, equal_nan=True)
    for res in results:
        _check_ok_is_finite(res)
        _round_trip(res, cut)
        cert = _call(usvcore.certify, res)  # a C3 run: the Theorem's check runs on it
        if cert is not None:
            event(f"certificate {'passed' if cert.passed else 'failed'}")
