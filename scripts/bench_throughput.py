"""Benchmark: sweep engine and single-run path against open-loop mujoco.rollout.

In one run, on the same model (paper-a), integrator (implicitfast: one controller
call per step) and thread count, it prints robot-steps per second of

* the sweep engine (``spherebot_mj.sim.engine``: mujoco.batch with the compiled controller
  as mjcb_control), stepping only (set-up printed apart);
* open-loop ``mujoco.rollout`` of the same robots replaying the very torques the engine
  applied (recorded by the engine's numpy controller, whose arithmetic is the same): the
  same physics work without any controller, the physics-only limit. It also reproduces
  the compiled engine's final states bit for bit, which the script checks and prints;
* one robot through the single-run ``mjcb_control`` path (``spherebot_mj.sim.closed_loop.simulate``,
  recording included, set-up excluded), against open-loop rollout of one robot on one
  thread.

    python scripts/bench_throughput.py [--robots 256] [--seconds 2] [--threads 2]

Last line: ``sweep/open-loop = S, single/open-loop = O``.
"""

from __future__ import annotations

import argparse
import os
import time

import mujoco
import numpy as np
from mujoco import rollout

from spherebot_mj import scenario
from spherebot_mj.sim import closed_loop, engine
from spherebot_mj.sim.model import compile_model, initial_state


def scenarios(n: int, seconds: float) -> list[scenario.Scenario]:
    base = scenario.load("paper-a").replace(**{"simulation.integrator": "implicitfast",
                                               "simulation.duration": seconds})
    rng = np.random.default_rng(0)
    return [base.replace(**{"initial.position": rng.uniform(-4, 4, 2).tolist()}) for _ in range(n)]


def open_loop(scs: list[scenario.Scenario], control: np.ndarray, nthread: int) -> tuple[float, np.ndarray]:
    """Robot-steps per second of rollout replaying ``control`` (N, nstep, 3); and its states."""
    models = [compile_model(s) for s in scs]
    datas = [mujoco.MjData(models[0]) for _ in range(nthread)]
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    states = []
    for s, m in zip(scs, models):
        d = mujoco.MjData(m)
        d.qpos[:], d.qvel[:] = initial_state(s, m)
        st = np.empty(mujoco.mj_stateSize(m, spec))
        mujoco.mj_getState(m, d, st, spec)
        states.append(st)
    with rollout.Rollout(nthread=nthread) as r:
        t0 = time.perf_counter()
        state, _ = r.rollout(models, datas, np.array(states), control)
        return len(scs) * control.shape[1] / (time.perf_counter() - t0), state


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robots", type=int, default=256)
    ap.add_argument("--seconds", type=float, default=2.0, help="simulated time per robot")
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    scs = scenarios(args.robots, args.seconds)
    nstep = int(round(args.seconds / scs[0].simulation.timestep))
    best = {"sweep": 0.0, "open": 0.0, "single": 0.0, "open1": 0.0}
    for i in range(args.rounds):
        controls = np.zeros((args.robots, nstep, 3))
        # the torques to replay, recorded by the numpy controller (bit-identical arithmetic)
        engine.simulate_batch(scs, nthread=args.threads, controls=controls, use_compiled=False)
        res = engine.simulate_batch(scs, nthread=args.threads, record=True)  # compiled controller
        sweep = args.robots * res.steps / (res.wall_time_s - res.setup_s)
        ol, state = open_loop(scs, controls, args.threads)
        same = np.array_equal(state[:, -1, 1:8], res.qpos[:, -1])  # state row: time, qpos, ...
        tr = closed_loop.simulate(scs[0])
        single = nstep / (tr.info["wall_time_s"] - tr.info["setup_wall_time_s"])
        ol1, _ = open_loop(scs[:1], controls[:1], 1)
        for k, v in zip(best, (sweep, ol, single, ol1)):
            best[k] = max(best[k], v)
        print(f"round {i + 1}: sweep engine {sweep:10.0f}  open-loop {ol:10.0f}  robot-steps/s "
              f"(set-up {res.setup_s:.1f} s; replay reproduces the engine: {same});  "
              f"single-run {single:8.0f}  open-loop x1 {ol1:8.0f}")
        assert len(tr.t) == scs[0].n_samples
    print(f"{args.robots} robots, {nstep} steps each, implicitfast, {args.threads} threads; best of "
          f"{args.rounds}: sweep {best['sweep']:.0f}, open-loop {best['open']:.0f}, single "
          f"{best['single']:.0f}, open-loop x1 {best['open1']:.0f} robot-steps/s")
    print(f"sweep/open-loop = {best['sweep'] / best['open']:.2f}, "
          f"single/open-loop = {best['single'] / best['open1']:.2f}")


if __name__ == "__main__":
    main()
