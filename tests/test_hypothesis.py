"""Property tests: arbitrary values into ``simulate``, the compiled entry point and the scenario
loader give a result or a usvcore exception (a ValueError) or a TypeError; never a panic, a
crash, another exception, or a result holding NaN.

A few hundred examples in all, under about 20 s: runs are kept short by a small memory budget
(which bounds the steps, since the reference needs 288 bytes per stage) or small ``t_final``.
"""

from __future__ import annotations

import math

import numpy as np
import usvcore
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from usvcore import Scenario, UsvcoreError, _core, _toml

try:
    from .core_run import core_simulate
except ImportError:  # tests/ on sys.path
    from core_run import core_simulate

ARRAYS = ("t", "eta", "nu", "eta_d", "eta_d_dot", "error", "tau", "disturbance")
SETTINGS = settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])

floats = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e-300, 1e300, -1e300, 1e-3, 0.5, 2.0, 1e8, 1e20]),
)
junk = st.one_of(
    st.none(),
    st.booleans(),
    st.text(max_size=5),
    st.lists(floats, max_size=4),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.dictionaries(st.text(max_size=3), floats, max_size=2),
)
value = st.one_of(floats, junk)
vec = st.one_of(st.lists(floats, min_size=0, max_size=7), floats, junk)


def _check_result(res: usvcore.SimulationResult) -> None:
    event(f"result {res.status}")
    assert res.status in ("ok", "diverged")
    for key in ARRAYS:
        arr = getattr(res, key)
        assert np.isfinite(arr).all(), key
        assert arr.shape[0] == res.t.size
    if res.disturbance_estimate is not None:
        assert np.isfinite(res.disturbance_estimate).all()
    if res.status == "ok":
        assert all(math.isfinite(v) for v in res.miac().values())
        assert res.t[-1] == res.t_final
    else:
        assert res.status_time is not None and res.status_reason


def _call(fn, *args, **kwargs):
    try:
        return fn(*args, **kwargs)
    except (UsvcoreError, TypeError) as exc:
        event(f"{type(exc).__name__} from {getattr(fn, '__name__', fn)}")
        return None


@st.composite
def _mostly(draw, valid: st.SearchStrategy, bad: st.SearchStrategy) -> object:
    return draw(bad) if draw(st.integers(0, 11)) == 0 else draw(valid)


def mostly(valid: st.SearchStrategy, bad: st.SearchStrategy = value) -> st.SearchStrategy:
    """``valid`` eleven times in twelve, ``bad`` otherwise, so that most examples reach the
    core while each argument is still tried with junk."""
    return _mostly(valid, bad)


gain = st.floats(min_value=-50.0, max_value=200.0)


@SETTINGS
@given(
    dt=mostly(st.sampled_from([1e-3, 5e-3, 0.01, 0.1])),
    t_final=mostly(st.sampled_from([0.05, 0.2, 1.0, 3.0])),
    initial_state=mostly(
        st.one_of(st.none(), st.lists(st.floats(-1e4, 1e4), min_size=6, max_size=6)), vec
    ),
    record_every=mostly(st.integers(min_value=1, max_value=50)),
    divergence_bound=mostly(st.sampled_from([1e8, 1e3, 10.0, 1e300])),
    controller=st.sampled_from(["dobsmc", "pid", "c2", "nope"]),
    k=mostly(st.one_of(st.none(), gain, st.lists(gain, min_size=3, max_size=3)), vec),
    delta=mostly(st.one_of(st.none(), st.floats(1e-6, 10.0))),
    vessel_m=mostly(st.one_of(st.none(), st.floats(-10.0, 1e6))),
    bias=mostly(st.one_of(st.none(), st.lists(st.floats(-1e6, 1e6), min_size=3, max_size=3)), vec),
)
def test_simulate_with_arbitrary_values(
    dt, t_final, initial_state, record_every, divergence_bound, controller, k, delta, vessel_m, bias
) -> None:
    ctrl = controller
    if controller == "dobsmc" and (k is not None or delta is not None):
        kw = {"k": k} if k is not None else {}
        if delta is not None:
            kw["delta"] = delta
        ctrl = _call(usvcore.DobSmc, **kw)
        if ctrl is None:
            return
    vessel = "paper" if vessel_m is None else _call(usvcore.Vessel.paper().replace, m=vessel_m)
    dist = "paper" if bias is None else _call(usvcore.Disturbance.constant, bias)
    if vessel is None or dist is None:
        return
    res = _call(
        usvcore.simulate,
        "SET1",
        ctrl,
        vessel=vessel,
        disturbance=dist,
        dt=dt,
        t_final=t_final,
        initial_state=initial_state,
        record_every=record_every,
        divergence_bound=divergence_bound,
        max_record_bytes=200_000,
    )
    if res is not None:
        _check_result(res)


@SETTINGS
@given(
    state=st.lists(mostly(st.floats(-1e6, 1e6), floats), min_size=6, max_size=6),
    gains=st.lists(mostly(gain, floats), min_size=3, max_size=3),
    h=st.one_of(
        st.lists(mostly(st.floats(-1.0, 1.0), floats), min_size=9, max_size=9),
        st.just([0.13, 0.0, 0.0, 0.0, 0.13, 0.0, 0.0, 0.0, 0.13]),
    ),
    params=st.lists(
        mostly(st.floats(-50.0, 1.0), st.sampled_from([1e-300, 1e300, -1e300, 0.0]) | floats),
        min_size=3,
        max_size=3,
    ),
    terms=st.lists(
        st.tuples(
            mostly(st.sampled_from([0.0, 1.0, 2.0]), floats),
            mostly(st.sampled_from([0.0, 1.0]), floats),
            mostly(st.floats(-1e3, 1e3), floats),
            mostly(st.floats(-10.0, 10.0), floats),
            mostly(st.floats(-4.0, 4.0), floats),
        ).map(list),
        max_size=3,
    ),
    kind=st.sampled_from(["dobsmc", "pid"]),
)
def test_core_entry_point_with_arbitrary_numbers(state, gains, h, params, terms, kind) -> None:
    plant = usvcore.Vessel.paper().to_dict()
    plant.update(m=23.8 - params[0], x_udot=params[1], n_rdot=params[2])
    base = usvcore.DobSmc().to_core() if kind == "dobsmc" else usvcore.Pid().to_core()
    ctrl = {**base, **({"k": gains, "h": h} if kind == "dobsmc" else {"kp": gains})}
    out = _call(
        core_simulate,
        plant=plant,
        controller=ctrl,
        controller_model=None,
        disturbance_bias=[0.0, 0.0, 0.0],
        disturbance_terms=np.array(terms, dtype=np.float64).reshape(-1, 5),
        dt=0.01,
        t_final=0.1,
        initial_state=state,
        reference=np.zeros((21, 9)),
        record_every=1,
        max_record_bytes=1 << 20,
        divergence_bound=1e300,
    )
    if out is not None:
        event(f"core {out['status']}")
        for key in ARRAYS:
            assert np.isfinite(out[key]).all(), key
        assert out["status"] in ("ok", "diverged")


_TOP_KEYS = [
    "dt",
    "t_final",
    "record_every",
    "divergence_bound",
    "max_record_bytes",
    "initial_state",
    "vessel",
    "controller",
    "disturbance",
    "trajectory",
    "usvcore_scenario",
    "unknown",
]


def _base_doc() -> dict:
    return Scenario(
        usvcore.SegmentTrajectory(
            start=(0.0, 0.0, 0.0), speed=3.0, segments=[usvcore.Line(3.0), usvcore.Arc(5.0, 1.0)]
        ),
        usvcore.DobSmc(k=[10.0, 9.0, 8.0]),
        vessel=usvcore.Vessel.paper().replace(name="v"),
        disturbance=usvcore.Disturbance.constant([1.0, 2.0, 3.0]),
        dt=0.01,
        t_final=0.3,
    ).to_dict()


def _paths(doc, prefix=()):
    for k, v in doc.items():
        yield (*prefix, k)
        if isinstance(v, dict):
            yield from _paths(v, (*prefix, k))


_PATHS = list(_paths(_base_doc())) + [(k,) for k in _TOP_KEYS]
toml_value = st.one_of(
    floats,
    st.booleans(),
    st.text(max_size=6),
    st.integers(min_value=-(2**63), max_value=2**63 - 1),
    st.lists(floats, max_size=10),
    st.lists(st.lists(floats, max_size=6), max_size=4),
    st.dictionaries(
        st.sampled_from(["kind", "m", "x", "type", "preset"]),
        st.one_of(floats, st.text(max_size=4)),
        max_size=3,
    ),
    st.sampled_from(["SET1", "paper", "pid", "dobsmc", "none", "arrays", "segments"]),
)


@SETTINGS
@given(
    changes=st.lists(
        st.tuples(st.sampled_from(_PATHS), st.one_of(st.none(), toml_value)), min_size=1, max_size=3
    )
)
def test_scenario_loader_with_arbitrary_documents(changes) -> None:
    doc = _base_doc()
    for path, new in changes:
        table = doc
        for key in path[:-1]:
            if not isinstance(table.get(key), dict):
                break
            table = table[key]
        else:
            if new is None:
                table.pop(path[-1], None)
            else:
                table[path[-1]] = new
    try:
        text = _toml.dumps(doc)
    except UsvcoreError:
        return
    scenario = _call(Scenario.from_toml, text)
    if scenario is None:
        return
    assert Scenario.from_toml(scenario.to_toml()) == scenario
    grid = _call(_core.TimeGrid, scenario.dt, scenario.t_final or scenario.trajectory.t_final)
    steps = None if grid is None else grid.n_stages
    if steps is not None and steps < 20_000:
        res = _call(scenario.replace(max_record_bytes=1 << 22).run)
        if res is not None:
            _check_result(res)


@SETTINGS
@given(text=st.text(max_size=200))
def test_scenario_loader_with_arbitrary_text(text) -> None:
    _call(Scenario.from_toml, text)
