"""The paper's C2, the PID law (42), written as a plain Python function and run as a
``usvcore.PythonLaw``; compared with the built-in ``pid``.

    python examples/c2_python_law.py

(42), with the heading error wrapped to (-pi, pi] and the integral ``xi`` the law's state:

    tau = R(psi)^T ( Kp (eta_d - eta) + Kd (eta_d-dot - R(psi) nu) + Ki xi ),  xi-dot = eta_d - eta
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import usvcore


def wrap(a: float) -> float:
    """An angle in (-pi, pi]."""
    if -math.pi < a <= math.pi:
        return a
    return math.pi - (math.pi - a) % (2.0 * math.pi)


@dataclass(frozen=True)
class Pid42:
    """(42) with diagonal gains (the paper's: Kp = Kd = 100, Ki = 20)."""

    kp: np.ndarray = field(default_factory=lambda: np.full(3, 100.0))
    kd: np.ndarray = field(default_factory=lambda: np.full(3, 100.0))
    ki: np.ndarray = field(default_factory=lambda: np.full(3, 20.0))

    def __call__(self, t, eta, nu, ref, z):
        c, s = math.cos(eta[2]), math.sin(eta[2])
        rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        err = ref[0] - eta
        err[2] = -wrap(eta[2] - ref[0, 2])
        err_dot = ref[1] - rot @ nu
        tau = rot.T @ (self.kp * err + self.kd * err_dot + self.ki * z)
        return tau, err


def c2_law(**gains: np.ndarray) -> usvcore.PythonLaw:
    """C2 as a PythonLaw: three states (the integral of the error), starting at zero."""
    return usvcore.PythonLaw(Pid42(**gains), n_states=3, name="c2_python")


def main() -> None:
    for path in ("SET1", "SET2"):
        builtin = usvcore.simulate(path, "pid")
        mine = usvcore.simulate(path, c2_law())
        rel = max(abs(mine.miac()[k] / builtin.miac()[k] - 1.0) for k in ("x", "y", "psi"))
        diff = max(
            float(np.max(np.abs(getattr(mine, a) - getattr(builtin, a))))
            for a in ("eta", "nu", "tau")
        )
        print(
            f"{path}: MIAC built-in {builtin.miac()}, PythonLaw {mine.miac()}; "
            f"largest relative MIAC difference {rel:.1e}, largest record difference {diff:.1e}"
        )


if __name__ == "__main__":
    main()
