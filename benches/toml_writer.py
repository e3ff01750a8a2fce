"""The scenario writer (tomli-w, :mod:`usvcore._toml`) against the hand-written one it replaced.

``git show 0620bcf:python/usvcore/_toml.py > /tmp/old_toml.py`` then
``python benches/toml_writer.py /tmp/old_toml.py``: for four scenario documents (the presets,
every optional stage, a 200-sample ArrayTrajectory with awkward floats, segments with a name
that needs escaping and a seed beyond 64 bits), it checks that both texts load back to the same
document bit for bit (floats compared by their bits) and that the scenario reloads equal, and
prints the size of each text and the time of each writer (best of 25 repeats of 20 calls,
interleaved), with the ratio new / old.
"""

from __future__ import annotations

import importlib.util
import math
import sys
import timeit

import numpy as np
import usvcore
from usvcore import _toml
from usvcore.scenario import _canonical

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def scenarios() -> dict[str, usvcore.Scenario]:
    t = np.linspace(0, 10, 200)
    eta = np.column_stack([t, np.sin(t), 0.1 * t])
    return {
        "presets": usvcore.Scenario("SET1", "dobsmc"),
        "all stages": usvcore.Scenario(
            "SET2",
            usvcore.DobSmc(k=5.0),
            sampling=usvcore.SampledControl(0.002, noise_eta=0.01),
            environment=(usvcore.Current(0.1, 1.0), usvcore.Waves(0.03, 1.2)),
            seed=3,
            actuator=usvcore.ForceLimits(max=[150, 150, 100]),
        ),
        "arrays (200 samples)": usvcore.Scenario(
            usvcore.ArrayTrajectory.from_arrays(t, eta),
            "pid",
            t_final=9.0,
            initial_state=[0.1, 1 / 3, math.pi, 1e-300, -0.0, 5e-324],
        ),
        "segments": usvcore.Scenario(
            usvcore.SegmentTrajectory(
                (30.0, 0.0, math.pi / 2),
                3.0,
                [usvcore.Line(3), usvcore.Arc(12, 1.0)],
                name='a "quoted"\tname\\',
            ),
            "pid",
            seed=2**64 - 1,
        ),
    }


def main() -> None:
    spec = importlib.util.spec_from_file_location("usvcore._old_toml", sys.argv[1])
    assert spec is not None and spec.loader is not None
    old = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(old)
    print("| document | old bytes | tomli-w bytes | old time | tomli-w time | new / old |")
    print("|---|---|---|---|---|---|")
    for name, s in scenarios().items():
        doc = s.to_dict()
        a, b = old.dumps(doc), _toml.dumps(doc)
        assert _canonical(tomllib.loads(a)) == _canonical(tomllib.loads(b)) == _canonical(doc)
        assert usvcore.Scenario.from_toml(b) == s
        ta, tb = [], []
        for _ in range(25):
            ta.append(timeit.timeit(lambda d=doc: old.dumps(d), number=20) / 20)
            tb.append(timeit.timeit(lambda d=doc: _toml.dumps(d), number=20) / 20)
        print(
            f"| {name} | {len(a)} | {len(b)} | {min(ta) * 1e6:.1f} us | {min(tb) * 1e6:.1f} us "
            f"| {min(tb) / min(ta):.2f} |"
        )
    print("\nevery text loads back bit for bit equal to the document, with both writers")


if __name__ == "__main__":
    main()
