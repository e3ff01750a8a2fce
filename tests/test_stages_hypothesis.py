"""Property tests of the optional stages at the compiled entry point: arbitrary values in the
``extras`` dict (actuators, sampled-data control, current, wind, waves, seed) give a result or a
usvcore exception or a TypeError; never a panic, another exception, or a result holding NaN.

The dicts go straight to ``usvcore._core.Run`` (``core_run.core_simulate``), past the Python dataclasses' checks, so the
core's own validation is what is tested. Runs are short (0.1 s at dt = 0.01).
"""

from __future__ import annotations

import numpy as np
import usvcore
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from usvcore import UsvcoreError, _core

try:
    from .core_run import core_simulate
except ImportError:  # tests/ on sys.path
    from core_run import core_simulate

SETTINGS = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])

weird = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, -1.0, 1e-300, 1e300, -1e300, 1e20]),
)
junk = st.one_of(st.none(), st.text(max_size=3), st.lists(weird, max_size=4), st.booleans())


@st.composite
def num(draw, lo: float, hi: float) -> object:
    """Mostly a sensible number in [lo, hi], sometimes a weird one or junk (about one value in
    60, so that a good share of the examples, with some 30 values each, reach the loop)."""
    # Hypothesis favours the ends of an integer range, so the rare cases sit in the middle.
    k = draw(st.integers(0, 59))
    if k == 29:
        return draw(junk)
    if k == 30:
        return draw(weird)
    return draw(st.floats(lo, hi))


@st.composite
def vec3(draw, lo: float, hi: float) -> object:
    if draw(st.integers(0, 59)) == 29:
        return draw(st.one_of(junk, st.lists(weird, max_size=5)))
    return [draw(num(lo, hi)) for _ in range(3)]


def maybe(strategy: st.SearchStrategy) -> st.SearchStrategy:
    return st.one_of(st.none(), strategy)


@st.composite
def _mostly(draw, valid: st.SearchStrategy, bad: st.SearchStrategy) -> object:
    return draw(bad) if draw(st.integers(0, 9)) == 5 else draw(valid)


def mostly(valid: st.SearchStrategy, bad: st.SearchStrategy) -> st.SearchStrategy:
    """``valid`` nine times in ten."""
    return _mostly(valid, bad)


forces = st.fixed_dictionaries(
    {
        "kind": st.just("forces"),
        "max": vec3(0.1, 200.0),
        "rate": vec3(1.0, 1e4),
        "initial": vec3(-50.0, 50.0),
    }
)
waterjet = st.fixed_dictionaries(
    {
        "kind": st.just("waterjet"),
        "x_delta": num(-1.0, 1.0),
        "thrust_min": num(-50.0, 10.0),
        "thrust_max": mostly(num(10.0, 200.0), num(-10.0, 10.0)),
        "delta_max": mostly(num(0.01, 1.5), num(0.0, 2.0)),
        "thrust_rate": num(0.1, 1e4),
        "delta_rate": num(0.01, 100.0),
        "weights": vec3(0.0, 10.0),
        "initial_thrust": num(-10.0, 50.0),
        "initial_delta": num(-1.0, 1.0),
    }
)
sampling = st.fixed_dictionaries(
    {
        "period": mostly(st.sampled_from([0.01, 0.02, 0.05]), num(0.0, 0.2)),
        "delay": mostly(st.sampled_from([0.0, 0.01, 0.02]), num(0.0, 0.1)),
        "noise_eta": vec3(0.0, 0.5),
        "noise_nu": vec3(0.0, 0.5),
    }
)
current = st.fixed_dictionaries(
    {
        "speed": num(0.0, 2.0),
        "direction": num(-10.0, 10.0),
        "speed_std": num(0.0, 1.0),
        "speed_time_constant": num(0.0, 100.0),
        "direction_std": num(0.0, 1.0),
        "direction_time_constant": num(0.0, 100.0),
    }
)
coefficients = st.one_of(
    st.fixed_dictionaries(
        {"kind": st.just("uniform"), "cx": num(0, 1), "cy": num(0, 1), "cn": num(0, 1)}
    ),
    st.fixed_dictionaries(
        {
            "kind": st.just("table"),
            "gamma": mostly(st.just([-np.pi, 0.0, np.pi]), st.lists(weird, min_size=0, max_size=4)),
            "cx": mostly(st.lists(st.floats(-2, 2), min_size=3, max_size=3), st.lists(weird)),
            "cy": st.just([0.0, 1.0, 0.0]),
            "cn": st.just([0.0, 0.0, 0.0]),
        }
    ),
)
wind = st.fixed_dictionaries(
    {
        "speed": num(0.0, 30.0),
        "direction": num(-10.0, 10.0),
        "gust_std": num(0.0, 5.0),
        "gust_time_constant": num(0.0, 10.0),
        "air_density": num(0.0, 2.0),
        "frontal_area": num(0.0, 1.0),
        "lateral_area": num(0.0, 1.0),
        "length": num(0.0, 5.0),
        "coefficients": coefficients,
    }
)
waves = st.fixed_dictionaries(
    {
        "hs": num(0.0, 0.2),
        "tp": num(0.0, 3.0),
        "gamma": num(0.0, 7.0),
        "direction": num(-10.0, 10.0),
        "n_components": mostly(st.integers(1, 40), st.one_of(st.integers(-2, 0), st.just(10**9))),
        "omega_min": num(0.0, 5.0),
        "omega_max": mostly(num(5.0, 30.0), num(0.0, 30.0)),
        "hull_length": num(0.0, 2.0),
        "hull_beam": num(0.0, 1.0),
        "hull_draft": num(0.0, 0.5),
    }
)
extras = st.fixed_dictionaries(
    {
        "seed": st.integers(0, 2**64 - 1),  # out-of-range seeds: test_bad_seed_at_the_core
        "actuator": maybe(st.one_of(forces, waterjet)),
        "sampling": maybe(sampling),
        "current": maybe(current),
        "wind": maybe(wind),
        "waves": maybe(waves),
    }
)

PLANT = usvcore.Vessel.paper().to_dict()
T_FINAL, DT = 0.1, 0.01
GRID = _core.TimeGrid(DT, T_FINAL)
REFERENCE = np.ascontiguousarray(
    np.hstack(usvcore.get_trajectory("SET2").evaluate(GRID.stage_times(0, GRID.n_stages)))
)


@SETTINGS
@given(extras=extras, kind=st.sampled_from(["dobsmc", "pid", "adsc"]))
def test_core_takes_arbitrary_stage_settings(extras, kind) -> None:
    ctrl = usvcore.get_controller(kind).to_core()
    try:
        out = core_simulate(
            plant=PLANT,
            controller=ctrl,
            controller_model=None,
            disturbance_bias=[15.0, 17.0, 19.0],
            disturbance_terms=np.zeros((0, 5)),
            dt=DT,
            t_final=T_FINAL,
            initial_state=[0.0, 0.0, 0.0, 3.0, 0.0, 0.0],
            reference=REFERENCE,
            record_every=1,
            max_record_bytes=1 << 22,
            divergence_bound=1e300,
            extras=extras,
        )
    except (UsvcoreError, TypeError, OverflowError) as exc:
        event(f"{type(exc).__name__}: {str(exc).split(':')[0][:30]}")
        return
    event(f"core {out['status']}")
    assert out["status"] in ("ok", "diverged")
    for key in (
        "t",
        "eta",
        "nu",
        "tau",
        "disturbance",
        "tau_command",
        "environment_load",
        "wave_elevation",
        "waterjet",
        "disturbance_estimate",
    ):
        arr = out.get(key)
        if arr is not None:
            assert np.isfinite(arr).all(), key


def test_bad_seed_at_the_core() -> None:
    import pytest

    for seed in (-1, 2**64, "7", 1.5):
        with pytest.raises((UsvcoreError, TypeError), match=r"^seed"):
            core_simulate(
                plant=PLANT,
                controller=usvcore.Pid().to_core(),
                controller_model=None,
                disturbance_bias=[0.0, 0.0, 0.0],
                disturbance_terms=np.zeros((0, 5)),
                dt=DT,
                t_final=T_FINAL,
                initial_state=[0.0, 0.0, 0.0, 3.0, 0.0, 0.0],
                reference=REFERENCE,
                record_every=1,
                max_record_bytes=1 << 22,
                divergence_bound=1e300,
                extras={"seed": seed, "current": None},
            )
