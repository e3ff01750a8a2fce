"""Close the loop in Python: the paper's C3 evaluated one control instant at a time, sampled at
2 ms, driving a plant stepped with ``usvcore.Plant.step``, on SET1 under the disturbance (43).

This is what an MPC or RL loop looks like (replace ``ctrl.update`` by your own law); with C3 it
reproduces ``usvcore.simulate("SET1", "dobsmc", sampling=SampledControl(0.002))``: the
controller's states are held as ``SampledControl`` holds them (an Euler step per period) and the
plant is the same RK4. Run it:

    python examples/python_loop_c3.py

It prints the largest differences between the two loops (a test keeps them below 1e-9).
"""

from __future__ import annotations

import math
import time

import numpy as np
import usvcore

PERIOD = 0.002
DT = 1e-3


def python_loop(t_final: float | None = None) -> dict[str, np.ndarray]:
    """The loop in Python: ``t``, states ``(K + 1, 6)`` and held forces ``(K, 3)``."""
    traj = usvcore.get_trajectory("SET1")
    tf = traj.t_final if t_final is None else t_final
    m = round(PERIOD / DT)  # sub-steps per control period
    k_final = math.floor(tf / PERIOD + 1e-9)
    # The control instants as the core computes its step times (step index times dt).
    times = (np.arange(k_final + 1) * m) * DT
    eta_d, eta_d_dot, eta_d_ddot = traj.evaluate(times)
    refs = np.stack([eta_d, eta_d_dot, eta_d_ddot], axis=1)  # (K + 1, 3, 3)

    plant = usvcore.Plant("paper", "paper", dt=DT, seed=0)
    state = plant.reset(traj.eta0, traj.nu0)
    ctrl = usvcore.ControlStepper("dobsmc", PERIOD)
    states = [state]
    forces = []
    for k in range(k_final):
        tau = ctrl.update(times[k], state, refs[k])  # C3 (15)-(21) at t_k
        state = plant.step(tau, PERIOD)  # zero-order hold over [t_k, t_k + T_c]
        states.append(state)
        forces.append(tau)
    return {"t": times, "state": np.array(states), "tau": np.array(forces)}


def compare(t_final: float | None = None) -> dict[str, float]:
    """Largest differences between the Python loop and ``simulate`` with sampled control."""
    ours = python_loop(t_final)
    res = usvcore.simulate(
        "SET1",
        "dobsmc",
        t_final=t_final,
        sampling=usvcore.SampledControl(PERIOD),
    )
    m = round(PERIOD / DT)
    idx = np.arange(ours["t"].size) * m
    theirs = np.concatenate([res.eta[idx], res.nu[idx]], axis=1)
    return {
        "instants": float(ours["t"].size),
        "t_end": float(ours["t"][-1]),
        "state": float(np.max(np.abs(ours["state"] - theirs))),
        "tau": float(np.max(np.abs(ours["tau"] - res.tau[idx[:-1]]))),
        "time": float(np.max(np.abs(ours["t"] - res.t[idx]))),
    }


def main() -> None:
    start = time.perf_counter()
    diff = compare()
    took = time.perf_counter() - start
    print(
        f"{int(diff['instants'])} control instants to t = {diff['t_end']:.3f} s "
        f"({took:.2f} s with the reference run)"
    )
    print(f"max |state difference| = {diff['state']:.3e}")
    print(f"max |tau difference|   = {diff['tau']:.3e}")
    assert diff["state"] < 1e-9 and diff["tau"] < 1e-9


if __name__ == "__main__":
    main()
