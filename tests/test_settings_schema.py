"""The controllers' settings are described once, in the core (issue: each setting described
once): the Python classes hold no defaults or checks of their own, the core's messages reach the
user at construction, and the scenario form is the core's settings table."""

from __future__ import annotations

import dataclasses
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
import usvcore
from usvcore import _core
from usvcore.controllers import ADSC_A_PAPER, CONTROLLER_KINDS, H_PAPER

ROOT = Path(__file__).resolve().parents[1]


def test_the_python_classes_are_the_core_s_kinds() -> None:
    for kind, cls in CONTROLLER_KINDS.items():
        defaults = _core.controller_defaults(kind)
        assert defaults["kind"] == kind == cls.kind
        fields = [f.name for f in dataclasses.fields(cls) if f.name != "model"]
        assert fields == [k for k in defaults if k != "kind"], kind
    with pytest.raises(usvcore.ConfigurationError) as info:
        _core.controller_defaults("lqr")
    assert str(info.value) == (
        "controller: unknown kind 'lqr'; expected 'dobsmc', 'pid', 'adsc', 'open_loop' or 'path_following'"
    )


def test_defaults_come_from_the_core() -> None:
    assert H_PAPER == 0.1309
    assert np.array_equal(usvcore.DobSmc().h, np.eye(3) * 0.1309)
    assert ADSC_A_PAPER == (0.028005, -0.43832, 1.5058)
    assert usvcore.Pid().ki.tolist() == [20.0, 20.0, 20.0]
    assert not usvcore.DobSmc().k.flags.writeable


@pytest.mark.parametrize(
    ("cls", "kwargs", "exc", "message"),
    [
        (
            usvcore.DobSmc,
            {"epsilon": [1.0, 2.0, 3.0, 4.0]},
            usvcore.ConfigurationError,
            "controller.epsilon: expected a scalar or 3 values, got 4 values",
        ),
        (
            usvcore.DobSmc,
            {"h": [[1.0, 0.0], [0.0, 1.0]]},
            usvcore.ConfigurationError,
            "controller.h[0]: expected a row of 3 values, got 2 values",
        ),
        (
            usvcore.DobSmc,
            {"d_hat0": np.array([1.0, np.inf, 0.0])},
            usvcore.ConfigurationError,
            "controller.d_hat0[1]: expected a finite number, got inf",
        ),
        (
            usvcore.DobSmc,
            {"delta": "0.1"},
            TypeError,
            "controller.delta: expected a float, got '0.1'",
        ),
        (
            usvcore.DobSmc,
            {"k": np.array([1 + 1j, 0, 0])},
            TypeError,
            "controller.k[0]: expected a float, got (1+1j)",
        ),
        (
            usvcore.Pid,
            {"kd": None},
            TypeError,
            "controller.kd: expected a scalar or 3 values, got None",
        ),
        (
            usvcore.Adsc,
            {"k_c2": 0},
            usvcore.ConfigurationError,
            "controller.k_c2 must be > 0, got 0",
        ),
        (
            usvcore.OpenLoop,
            {"tau": [1.0, "x", 0.0]},
            TypeError,
            "controller.tau[1]: expected a float, got 'x'",
        ),
    ],
)
def test_the_core_s_message_reaches_the_user(cls, kwargs, exc, message) -> None:
    with pytest.raises(exc) as info:
        cls(**kwargs)
    assert str(info.value) == message


def test_normalised_values_round_trip_bit_for_bit() -> None:
    c = usvcore.DobSmc(k=np.float32(0.1), h=[0.3, 0.2, 0.1], delta=np.int64(2))
    assert c.k.tolist() == [float(np.float32(0.1))] * 3
    assert np.array_equal(c.h, np.diag([0.3, 0.2, 0.1]))
    assert c.delta == 2.0 and isinstance(c.delta, float)
    again = usvcore.DobSmc(**{k: v for k, v in c.to_core().items() if k != "kind"})
    assert again.to_core() == c.to_core()
    text = usvcore.Scenario("SET1", c).to_toml()
    back = usvcore.Scenario.from_toml(text).controller
    assert back.to_core() == c.to_core()


def test_scenario_tables_are_checked_by_the_core() -> None:
    text = 'usvcore_scenario = 1\ntrajectory = "SET1"\n[controller]\nkind = "dobsmc"\nkk = 1.0\n'
    with pytest.raises(usvcore.ConfigurationError) as info:
        usvcore.Scenario.from_toml(text)
    assert "controller: unknown parameter 'kk'; expected k, epsilon, h, delta, d_hat0, form" in (
        str(info.value)
    )


@pytest.mark.skipif(
    not (ROOT / "rust").is_dir(), reason="reads the source tree (not there beside a wheel)"
)
def test_the_paper_s_numbers_are_written_once() -> None:
    """0.1309 and the vessel presets are defined in the core alone (tests aside)."""
    out = subprocess.run(
        ["grep", "-rn", "0\\.1309", "python", "rust", "--include=*.py", "--include=*.rs"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    ).stdout.splitlines()
    code = [line for line in out if "/tests" not in line and "tests.rs" not in line]
    assignment = re.compile(r"^[^:]+:\d+:\s*(pub const )?[A-Za-z_]\w*(: \w+)? = [^=]*0\.1309")
    definitions = [line for line in code if assignment.search(line)]
    assert len(definitions) == 1 and "dobsmc.rs" in definitions[0], definitions
    presets = subprocess.run(
        ["grep", "-rln", "-e", "-0.88965", "-e", "-36.47287", "python", "rust"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    ).stdout.split()
    assert [p for p in presets if "test" not in p] == ["rust/core/src/vessel.rs"], presets


def test_a_schema_error_carries_its_fields() -> None:
    with pytest.raises(usvcore.ConfigurationError) as info:
        usvcore.DobSmc(k=[1.0, float("nan"), 1.0])
    err = info.value
    assert (err.parameter, err.expected, err.got) == ("controller.k[1]", "a finite number", "nan")
    assert err.kind == "BadSetting"
    with pytest.raises(TypeError) as type_info:
        usvcore.SampledControl(period="fast")
    assert type_info.value.parameter == "sampling.period"
    assert type_info.value.got == "'fast'"


def test_the_environment_is_checked_and_filled_in_by_the_core() -> None:
    waves = usvcore.Waves(0.05, 1.2)
    wp = 2 * np.pi / 1.2
    assert waves.omega_range == (0.5 * wp, 3.0 * wp)
    draft = 23.8 / (1025.0 * 1.255 * 0.29)
    assert waves.to_core()["hull"] == {"length": 1.255, "beam": 0.29, "draft": draft}
    table = usvcore.WindCoefficients.table([-np.pi, 0.0, np.pi], [1, 2, 3], [0, 1, 0], [0, 0, 0])
    assert table.cx.tolist() == [1.0, 2.0, 3.0] and not table.cx.flags.writeable
    wind = usvcore.Wind(2.0, coefficients=table)
    assert wind.to_core()["coefficients"] == table.to_core()
    cases = [
        (
            lambda: usvcore.Waves(0.05, 1.2, n_components=True),
            TypeError,
            "waves.n_components: expected an integer, got True",
        ),
        (
            lambda: usvcore.Waves(0.05, 1.2, hull=usvcore.Hull(draft=-1.0)),
            usvcore.ConfigurationError,
            "waves.hull.draft must be > 0, got -1",
        ),
        (
            lambda: usvcore.WindCoefficients("uniform", cx=[1.0, 2.0]),
            usvcore.ConfigurationError,
            "wind.coefficients.cx: expected a number, got 2 values",
        ),
        (
            lambda: usvcore.Current(0.1, direction_std=-0.5),
            usvcore.ConfigurationError,
            "current.direction_std: must be finite and >= 0, got -0.5",
        ),
    ]
    for make, exc, message in cases:
        with pytest.raises(exc) as info:
            make()
        assert str(info.value) == message


def test_the_run_s_own_scalars_are_the_core_s() -> None:
    from usvcore.spec import RunSpec

    spec = RunSpec("SET1", "pid", dt=1, t_final=2, record_every=np.int64(3), seed=np.uint64(7))
    assert (spec.dt, spec.t_final, spec.record_every, spec.seed) == (1.0, 2.0, 3, 7)
    assert type(spec.dt) is float and type(spec.record_every) is int and type(spec.seed) is int
    assert spec.max_record_bytes == _core.DEFAULT_MAX_RECORD_BYTES
    cases = [
        ({"dt": 0.0}, usvcore.ConfigurationError, "dt must be > 0, got 0"),
        (
            {"seed": 2**64},
            usvcore.ConfigurationError,
            "seed: must be an integer >= 0 (and < 2**64), got 18446744073709551616",
        ),
        (
            {"max_record_bytes": 2**63},
            usvcore.ConfigurationError,
            "max_record_bytes: expected at most 2**63 - 1 (a scenario file's largest integer), got "
            "9223372036854775808",
        ),
        (
            {"integrator": "rk45"},
            usvcore.ConfigurationError,
            "integrator: expected 'rk4' or 'euler', got 'rk45'",
        ),
        (
            {"initial_state": [0.0] * 7},
            usvcore.ConfigurationError,
            "initial_state: expected 6 values [x, y, psi, u, v, r], got 7",
        ),
    ]
    for kwargs, exc, message in cases:
        with pytest.raises(exc) as info:
            RunSpec("SET1", "pid", **kwargs)
        assert str(info.value) == message
        # the scenario file's key is read by the same schema: the same message
        with pytest.raises(exc) as info:
            usvcore.Scenario.from_dict(
                {"usvcore_scenario": 1, "trajectory": "SET1", "controller": "pid", **kwargs}
            )
        assert str(info.value) == f"scenario: {message}"


def test_a_deeply_nested_value_is_refused_not_a_crash() -> None:
    deep: list = []
    for _ in range(100_000):
        deep = [deep]
    with pytest.raises(TypeError) as info:
        usvcore.DobSmc(k=deep)
    inner = "[" * 15 + "a value nested more than 16 deep" + "]" * 15
    assert str(info.value) == f"controller.k[0]: expected a float, got {inner}"


def test_a_fixed_length_list_of_the_wrong_length_is_refused() -> None:
    # before: a 3-value omega_range was cut to its first 2 values without a word
    with pytest.raises(usvcore.ConfigurationError) as info:
        usvcore.Waves(0.05, 1.2, omega_range=(0.5, 2.0, 3.0))
    assert str(info.value) == "waves.omega_range: expected 2 values, got 3 values"
    assert usvcore.Waves(0.05, 1.2, omega_range=(0.5, 2.0)).omega_range == (0.5, 2.0)


def test_a_plant_s_step_is_the_run_setting_s() -> None:
    for kwargs, exc, message in [
        ({"dt": 0.0}, usvcore.ConfigurationError, "dt must be > 0, got 0"),
        ({"dt": "1"}, TypeError, "dt: expected a float, got '1'"),
        (
            {"divergence_bound": -1.0},
            usvcore.ConfigurationError,
            "divergence_bound must be > 0, got -1",
        ),
    ]:
        with pytest.raises(exc) as info:
            usvcore.Plant(**kwargs)
        assert str(info.value) == message
