"""The fields of a core error as attributes of its Python exception (``usvcore.errors``):
``kind``, ``parameter``, ``got``, ``expected`` and ``reason`` on every usvcore exception the core
raises (a ``TypeError`` of a wrong type included), ``None`` on the classes and so on errors the
Python layer raises; and ``renamed``, which names the parameter another way."""

from __future__ import annotations

import numpy as np
import pytest
import usvcore
from usvcore import ConfigurationError, LawError, MemoryLimitError, _core
from usvcore.errors import ATTRIBUTES, DivergenceError, UsvcoreError, renamed


def _fields(err: BaseException) -> tuple[object, ...]:
    return tuple(getattr(err, name) for name in ATTRIBUTES)


def test_the_attributes_are_one_set_named_by_the_core() -> None:
    assert ATTRIBUTES == ("kind", "parameter", "got", "expected", "reason")
    assert tuple(_core.ERROR_ATTRIBUTES) == ATTRIBUTES
    for cls in (UsvcoreError, ConfigurationError, MemoryLimitError, LawError, DivergenceError):
        assert _fields(cls("x")) == (None,) * 5, cls


def test_a_bad_dt_names_dt_and_its_value() -> None:
    with pytest.raises(ConfigurationError) as info:
        _core.TimeGrid(-1.0, 1.0)
    err = info.value
    assert str(err) == "dt must be > 0, got -1"
    assert _fields(err) == ("NotPositive", "dt", -1.0, None, "must be > 0, got -1")


def test_a_period_not_a_multiple_of_dt_gives_both() -> None:
    with pytest.raises(ConfigurationError) as info:
        usvcore.simulate("SET1", "dobsmc", t_final=1.0, sampling=usvcore.SampledControl(0.0025))
    err = info.value
    assert (err.kind, err.parameter, err.got, err.expected) == (
        "NotMultiple",
        "sampling.period",
        0.0025,
        0.001,
    )
    assert str(err) == f"sampling.period: {err.reason}"


def test_a_wrong_type_is_a_type_error_with_the_fields() -> None:
    with pytest.raises(TypeError) as info:
        _core.TimeGrid(1e-3, 1.0).stage_times(1.5, 5, 8)
    err = info.value
    assert not isinstance(err, UsvcoreError)
    assert str(err) == "start: expected an integer, got 1.5"
    assert _fields(err) == (
        "WrongType",
        "start",
        "1.5",
        "an integer",
        "expected an integer, got 1.5",
    )


def test_a_shape_is_a_tuple() -> None:
    plants = usvcore.PlantBatch(2)
    with pytest.raises(ConfigurationError) as info:
        plants._core.step(np.zeros((3, 3)), 1, 1)
    err = info.value
    assert (err.kind, err.parameter, err.got, err.expected) == (
        "WrongShape",
        "tau",
        (3, 3),
        "(2, 3)",
    )


def test_a_records_budget_gives_the_record_every_that_fits() -> None:
    budget = {"t_final": 30.0, "max_record_bytes": 3 * 10**6}
    with pytest.raises(MemoryLimitError) as info:
        usvcore.simulate("SET1", "pid", **budget)
    err = info.value
    assert (err.kind, err.parameter, err.got) == ("TooLarge", "record_every", None)
    assert f"use record_every >= {err.expected}" in err.reason
    # The record_every it names is the smallest that fits.
    res = usvcore.simulate("SET1", "pid", record_every=err.expected, **budget)
    assert res.status == "ok"
    with pytest.raises(MemoryLimitError):
        usvcore.simulate("SET1", "pid", record_every=err.expected - 1, **budget)


def test_a_law_failure_names_the_output_at_fault() -> None:
    def short(t, eta, nu, ref, z):  # noqa: ARG001
        return np.zeros(2)

    with pytest.raises(LawError) as info:
        usvcore.simulate("SET1", usvcore.PythonLaw(short, name="short"), t_final=0.1)
    err = info.value
    assert (err.kind, err.parameter, err.got, err.expected) == ("Law", "tau", 2, 3)
    assert err.reason == str(err) and str(err).startswith('law "short" returned tau')


def test_a_law_that_raises_has_no_parameter() -> None:
    def broken(t, eta, nu, ref, z):  # noqa: ARG001
        raise RuntimeError("no")

    with pytest.raises(LawError) as info:
        usvcore.simulate("SET1", usvcore.PythonLaw(broken, name="broken"), t_final=0.1)
    err = info.value
    assert (err.kind, err.parameter, err.got, err.expected) == ("Law", None, None, None)
    assert isinstance(err.__cause__, RuntimeError)


def test_a_divergence_error_raised_in_python_has_the_attributes_as_none() -> None:
    res = usvcore.simulate(
        "SET1", "dobsmc", t_final=2.0, vessel=usvcore.Vessel.paper().replace(x_absu_u=-1e307)
    )
    assert res.status == "diverged"
    with pytest.raises(DivergenceError) as info:
        res.miac()
    assert _fields(info.value) == (None,) * 5


def test_a_plant_duration_error_and_its_renamed_form() -> None:
    plant = usvcore.Plant()
    with pytest.raises(ConfigurationError) as info:
        plant.step([0.0, 0.0, 0.0], 0.0015)
    err = info.value
    assert _fields(err) == (
        "NotMultiple",
        "duration",
        0.0015,
        0.001,
        "must be a whole multiple of dt = 0.001, got 0.0015 (1.5 dt)",
    )
    new = renamed(err, "control_period")
    assert type(new) is ConfigurationError
    assert str(new) == "control_period: must be a whole multiple of dt = 0.001, got 0.0015 (1.5 dt)"
    assert _fields(new) == ("NotMultiple", "control_period", *_fields(err)[2:])
    # A message with " " after its parameter keeps it; one without the parameter in front is
    # prefixed whole.
    with pytest.raises(ConfigurationError) as info:
        _core.TimeGrid(-1.0, 1.0)
    assert str(renamed(info.value, "step")) == "step must be > 0, got -1"
    assert str(renamed(ConfigurationError("oops"), "x")) == "x: oops"


def test_the_environment_names_its_control_period() -> None:
    from usvcore.envs import PathTrackingEnv

    with pytest.raises(ConfigurationError) as info:
        PathTrackingEnv(control_period=0.0105)
    err = info.value
    assert str(err) == (
        "control_period: must be a whole multiple of dt = 0.001, got 0.0105 (10.5 dt)"
    )
    assert (err.kind, err.parameter, err.got, err.expected) == (
        "NotMultiple",
        "control_period",
        0.0105,
        0.001,
    )
