"""Every output of the closed loop, bit for bit, against digests recorded before the redesign of
the core's loop (issue 12).

``tests/data/bit_for_bit.json`` holds, for each case below, the SHA-256 of the raw bytes of every
array of the result (with its shape and dtype) and every scalar (floats as ``float.hex``, so
exact). The cases: SET1/SET2 x C1/C2/C3 (``adsc``, ``pid``, ``dobsmc``) x both vessels; each
optional stage (force limits, water-jet allocation, sampled control with and without noise and
delay, current, wind, waves, all together); records every k-th step, a diverged run; and
``simulate_batch`` with and without records.

Re-record (only when an output is meant to change, and say why in the commit)::

    python tests/test_bit_for_bit.py --record
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import usvcore

DATA = Path(__file__).resolve().parent / "data" / "bit_for_bit.json"


def _scalar(value: Any) -> Any:
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value).hex()
    if isinstance(value, (tuple, list)):
        return [_scalar(v) for v in value]
    raise TypeError(f"no digest for {type(value).__name__}")


def _array(a: np.ndarray) -> dict[str, Any]:
    a = np.ascontiguousarray(a)
    digest = hashlib.sha256(a.tobytes()).hexdigest()
    out: dict[str, Any] = {"shape": list(a.shape), "dtype": str(a.dtype), "sha256": digest}
    if a.dtype.kind == "f" and a.size:
        out["last"] = float(a.reshape(-1)[-1]).hex()
    return out


_RESULT_SCALARS = (
    "steps",
    "status",
    "status_time",
    "status_reason",
    "last_valid_time",
    "_miac",
    "_peak_error",
    "_control_effort",
    "_observer_error",
    "actuator_updates",
    "limited_updates",
)


def digest_result(res: usvcore.SimulationResult) -> dict[str, Any]:
    """Digests of every array and scalar output of one run."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(res):
        value = getattr(res, f.name)
        if isinstance(value, np.ndarray) and f.name != "initial_state":
            out[f.name] = _array(value)
        elif value is None and f.name in {
            "disturbance_estimate",
            "tau_command",
            "environment_load",
            "wave_elevation",
            "waterjet",
        }:
            out[f.name] = None
    for name in _RESULT_SCALARS:
        out[name] = _scalar(getattr(res, name))
    return out


def digest_batch(b: usvcore.BatchResult) -> dict[str, Any]:
    out: dict[str, Any] = {
        "status": [str(s) for s in b.status],
        "messages": list(b.messages),
    }
    for name in (
        "steps",
        "last_valid_time",
        "miac",
        "peak_error",
        "control_effort",
        "observer_error",
        "limited_fraction",
    ):
        out[name] = _array(np.asarray(getattr(b, name)))
    if b.results is not None:
        out["results"] = [None if r is None else digest_result(r) for r in b.results]
    return out


def _sim(*args: Any, **kwargs: Any) -> Callable[[], dict[str, Any]]:
    return lambda: digest_result(usvcore.simulate(*args, **kwargs))


def _cases() -> dict[str, Callable[[], dict[str, Any]]]:
    cases: dict[str, Callable[[], dict[str, Any]]] = {}
    for traj in ("SET1", "SET2"):
        for ctrl in ("adsc", "pid", "dobsmc"):
            for vessel in ("paper", "cybership2"):
                cases[f"{traj}-{ctrl}-{vessel}"] = _sim(traj, ctrl, vessel=vessel)
    short = {"t_final": 8.0}
    limits = usvcore.ForceLimits(max=np.array([8.0, 6.0, 3.0]))
    jet = usvcore.WaterJet(thrust_max=60.0)
    cases["limits"] = _sim("SET1", "dobsmc", actuator=limits, **short)
    cases["limits-pid"] = _sim("SET1", "pid", actuator=limits, **short)
    cases["waterjet"] = _sim("SET1", "dobsmc", actuator=jet, **short)
    cases["sampled"] = _sim("SET1", "dobsmc", sampling=0.005, **short)
    cases["sampled-pid"] = _sim("SET1", "pid", sampling=0.002, **short)
    cases["sampled-rate-limits"] = _sim(
        "SET1",
        "dobsmc",
        sampling=0.004,
        actuator=usvcore.ForceLimits(
            max=np.array([40.0, 30.0, 20.0]), rate=np.array([400.0, 300.0, 200.0])
        ),
        **short,
    )
    cases["noise-delay"] = _sim(
        "SET1",
        "dobsmc",
        sampling=usvcore.SampledControl(
            period=0.004,
            delay=0.008,
            noise_eta=np.array([0.01, 0.01, 0.002]),
            noise_nu=np.array([0.02, 0.02, 0.005]),
        ),
        seed=7,
        **short,
    )
    cases["current"] = _sim(
        "SET1",
        "dobsmc",
        environment=usvcore.Current(speed=0.3, direction=1.0, speed_std=0.05, direction_std=0.1),
        seed=3,
        **short,
    )
    cases["wind"] = _sim(
        "SET1",
        "dobsmc",
        vessel="cybership2",
        environment=usvcore.Wind(speed=8.0, direction=2.0, gust_std=1.0),
        seed=5,
        **short,
    )
    cases["waves"] = _sim(
        "SET1",
        "dobsmc",
        vessel="cybership2",
        environment=usvcore.Waves(hs=0.05, tp=1.2, direction=0.5, n_components=16),
        seed=11,
        **short,
    )
    cases["everything"] = _sim(
        "SET2",
        "dobsmc",
        vessel="cybership2",
        actuator=usvcore.WaterJet(thrust_max=20.0),
        sampling=usvcore.SampledControl(period=0.002, noise_eta=np.array([0.005, 0.005, 0.001])),
        environment=(
            usvcore.Current(speed=0.1),
            usvcore.Wind(speed=5.0, gust_std=0.5),
            usvcore.Waves(hs=0.03, tp=1.0, n_components=8),
        ),
        seed=2,
        **short,
    )
    cases["everything-continuous"] = _sim(
        "SET2",
        "pid",
        vessel="cybership2",
        actuator=usvcore.ForceLimits(max=np.array([5.0, 5.0, 1.0])),
        environment=(usvcore.Current(speed=0.1), usvcore.Wind(speed=5.0, gust_std=0.5)),
        seed=2,
        **short,
    )
    cases["record-every"] = _sim("SET2", "dobsmc", record_every=37, dt=5e-4)
    cases["diverged"] = _sim("SET1", "pid", divergence_bound=31.0)
    cases["diverged-extended"] = _sim(
        "SET1", "pid", divergence_bound=31.0, actuator=limits, sampling=0.002
    )
    cases["open-loop"] = _sim("SET1", usvcore.OpenLoop([2.0, 0.5, 0.1]), t_final=5.0)

    def batch(metrics_only: bool) -> Callable[[], dict[str, Any]]:
        def run() -> dict[str, Any]:
            base = usvcore.Scenario("SET1", "dobsmc", t_final=6.0)
            scenarios = [
                base,
                base.replace(controller=usvcore.get_controller("pid")),
                base.replace(vessel=usvcore.get_vessel("cybership2")),
                base.replace(actuator=limits),
                base.replace(sampling=usvcore.SampledControl(period=0.004)),
                base.replace(divergence_bound=31.5),
                base.replace(environment=usvcore.Environment(current=usvcore.Current(speed=0.2))),
            ]
            return digest_batch(
                usvcore.simulate_batch(scenarios, threads=2, metrics_only=metrics_only)
            )

        return run

    cases["batch-metrics"] = batch(True)
    cases["batch-records"] = batch(False)
    return cases


CASES = _cases()


def _recorded() -> dict[str, Any]:
    return json.loads(DATA.read_text())


@pytest.mark.parametrize("name", sorted(CASES))
def test_outputs_are_bit_for_bit_the_recorded_ones(name: str) -> None:
    expected = _recorded()[name]
    got = json.loads(json.dumps(CASES[name]()))
    assert got == expected


def test_every_case_is_recorded_and_covers_the_stages() -> None:
    recorded = _recorded()
    assert sorted(recorded) == sorted(CASES)
    # The digests are of real outputs: the optional records exist where their stage is on.
    assert recorded["waterjet"]["waterjet"] is not None
    assert recorded["waves"]["wave_elevation"] is not None
    assert recorded["current"]["environment_load"] is not None
    assert recorded["limits"]["limited_updates"] > 0
    assert recorded["diverged"]["status"] == "diverged"
    assert recorded["SET1-dobsmc-paper"]["tau_command"] is None
    assert not math.isnan(float.fromhex(recorded["SET1-dobsmc-paper"]["_miac"][0]))


if __name__ == "__main__":
    if sys.argv[1:] != ["--record"]:
        raise SystemExit(__doc__)
    DATA.parent.mkdir(exist_ok=True)
    out = {name: CASES[name]() for name in sorted(CASES)}
    lines = [f"{json.dumps(k)}: {json.dumps(v, sort_keys=True)}" for k, v in out.items()]
    DATA.write_text("{\n" + ",\n".join(lines) + "\n}\n")
    print(f"wrote {len(out)} cases to {DATA}")
