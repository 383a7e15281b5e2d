"""Benchmark: sweep engine and single-run path against open-loop mujoco.rollout, per law.

For each built-in law (paper-a under ``paper`` and under ``los``), and for a robot with
reaction wheels (``wheels``: wheels-los-a, the los-budget law and its drive compiled into the
callback), in one run, on the same model, integrator (one controller call per step:
implicitfast; euler for the wheels, which refuse implicitfast) and thread count, it prints
robot-steps per second of

* the sweep engine (``spherebot_mj.sim.engine``: mujoco.batch with the compiled controller
  as mjcb_control), stepping only (set-up printed apart);
* open-loop ``mujoco.rollout`` of the same robots replaying the very torques the engine
  applied (recorded by the engine's numpy controller, whose arithmetic is the same): the
  same physics work without any controller, the physics-only limit. It also reproduces
  the compiled engine's final states bit for bit, which the script checks and prints;
* one robot through the single-run ``mjcb_control`` path (``spherebot_mj.sim.closed_loop.simulate``,
  recording included, set-up excluded), against open-loop rollout of one robot on one
  thread.

Real ground (``patches``, ``bumps``: paper-a on three friction patches, or on 2 cm bumps): the
friction under each ball is set inside ``mj_step`` by the compiled contact filter (also in the
open-loop replay, so it reproduces the engine), and the robots on bumps get their contact
diagnostics from their contact sensor, computed inside the sample's first step
(``spherebot_mj.sim.contact_sensor``); ``bumps-forward`` gets them as before it, from a compiled
forward of each robot at every sample, and ``patches-python`` and ``bumps-python`` through the
Python paths (one step a call; a forward a robot and sample in Python), interleaved with them:
the before and after in one run.

    python scripts/bench_throughput.py [--robots 256] [--seconds 2] [--threads 2] [--laws paper,los,wheels]

The rounds interleave the laws, and within a round each path and its open-loop reference
run twice in mirrored order (A B B A), so a slow spell of the shared machine hits both
sides alike; each round gives its own ratios, and the script prints their median and
range (min-max) over the rounds. Last lines, one per law:
``LAW: sweep/open-loop = S (range a-b), single/open-loop = O (range c-d)``.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import time
from collections.abc import Iterator
from typing import Any

import mujoco
import numpy as np
from mujoco import rollout

from spherebot_mj import scenario
from spherebot_mj.sim import closed_loop, engine
from spherebot_mj.sim.model import compile_model, initial_state
from spherebot_mj.sim.patches import FloorFriction

GROUNDS = {  # real ground on paper-a (implicitfast): friction patches, bumps (obstacles' path)
    "patches": {"ground.patches": [[-5.0, -5.0, 0.0, 0.0, 0.3], [0.0, 0.0, 5.0, 5.0, 0.6],
                                   [-4.0, 1.0, -0.5, 4.0, 0.05]]},
    "bumps": {"ground.roughness_amplitude": 0.02},
}


@contextlib.contextmanager
def python_path(case: str) -> Iterator[None]:
    """``patches-python``, ``bumps-python``: the engine and the single run as before the compiled
    path (the friction set in Python before each step, one step a call; each shaped robot's
    forward and diagnostics in Python at every sample), for the before/after in one run."""
    if not case.endswith(("-python", "-forward")):
        yield
        return
    from spherebot_mj.sim import contact_sensor, patches, shaped_diagnostics

    saved_usable = contact_sensor.usable
    contact_sensor.usable = lambda *_a: False  # type: ignore[assignment]
    if case.endswith("-forward"):  # bumps as before the contact sensor: a compiled forward a robot and sample
        try:
            yield
        finally:
            contact_sensor.usable = saved_usable
        return

    @contextlib.contextmanager
    def per_step(self: Any) -> Iterator[bool]:
        yield False

    def python(*_a: Any, **_k: Any) -> Any:
        raise RuntimeError("the Python path")

    saved = patches.FloorFriction.stepping, shaped_diagnostics.diagnose
    patches.FloorFriction.stepping, shaped_diagnostics.diagnose = per_step, python  # type: ignore[method-assign]
    try:
        yield
    finally:
        patches.FloorFriction.stepping, shaped_diagnostics.diagnose = saved  # type: ignore[method-assign]
        contact_sensor.usable = saved_usable


def scenarios(n: int, seconds: float, law: str) -> list[scenario.Scenario]:
    ground = law.removesuffix("-python").removesuffix("-forward")
    if ground in GROUNDS:
        base = scenario.load("paper-a").replace(**{"simulation.integrator": "implicitfast",
                                                   "simulation.duration": seconds, **GROUNDS[ground]})
        rng = np.random.default_rng(0)
        if ground == "bumps":  # one start (the bumps keep clear of it), headings apart: one batch
            yaw = rng.uniform(-np.pi, np.pi, n)
            turn = [[[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]] for a in yaw]
            return [base.replace(**{"initial.rotation": r}) for r in turn]
        return [base.replace(**{"initial.position": rng.uniform(-4, 4, 2).tolist()}) for _ in range(n)]
    if law == "wheels":  # the wheels' drive in the callback; euler: one controller call a step
        base = scenario.load("wheels-los-a").replace(**{"simulation.integrator": "euler",
                                                        "simulation.duration": seconds})
    else:
        base = scenario.load("paper-a").replace(**{"simulation.integrator": "implicitfast",
                                                   "simulation.duration": seconds, "controller.law": law})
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
    friction = FloorFriction(models, scs)  # patches: the same friction under the ball (the filter)
    with rollout.Rollout(nthread=nthread) as r, friction.stepping():
        t0 = time.perf_counter()
        state, _ = r.rollout(models, datas, np.array(states), control)
        return len(scs) * control.shape[1] / (time.perf_counter() - t0), state


def one_round(scs: list[scenario.Scenario], nstep: int, threads: int) -> dict[str, float]:
    """Robot-steps/s of the four paths on ``scs``; checks the replay reproduces the engine."""
    controls = np.zeros((len(scs), nstep, compile_model(scs[0]).nu))
    # the torques to replay, recorded by the numpy controller (bit-identical arithmetic)
    engine.simulate_batch(scs, nthread=threads, controls=controls, use_compiled=False)
    # A B B A: each pair timed in mirrored order, so a drift of the machine's speed within
    # the round weighs on both sides alike; rates from the summed times
    t_sweep = t_open = t_single = t_open1 = 0.0
    same = True
    for order in ((0, 1), (1, 0)):
        for k in order:
            if k == 0:
                res = engine.simulate_batch(scs, nthread=threads, record=True)  # compiled controller
                assert res.qpos is not None
                t_sweep += res.wall_time_s - res.setup_s
            else:
                rate, state = open_loop(scs, controls, threads)
                t_open += len(scs) * nstep / rate
        nq = res.qpos.shape[2]
        same = same and np.array_equal(state[:, -1, 1:1 + nq], res.qpos[:, -1])  # row: time, qpos, ...
    for order in ((0, 1), (1, 0)):
        for k in order:
            if k == 0:
                tr = closed_loop.simulate(scs[0])
                assert tr.info["controller"]["path"] == "compiled" and len(tr.t) == scs[0].n_samples
                t_single += tr.info["wall_time_s"] - tr.info["setup_wall_time_s"]
            else:
                rate, _ = open_loop(scs[:1], controls[:1], 1)
                t_open1 += nstep / rate
    n = 2 * len(scs) * nstep
    return {"sweep": n / t_sweep, "open": n / t_open, "single": 2 * nstep / t_single,
            "open1": 2 * nstep / t_open1, "same": float(same)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--robots", type=int, default=256)
    ap.add_argument("--seconds", type=float, default=2.0, help="simulated time per robot")
    ap.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--rounds", type=int, default=7)
    ap.add_argument("--laws", default="paper,los,wheels",
                    help="comma-separated: built-in laws, wheels (wheels-los-a, los-budget), and real "
                         "ground on paper-a: patches, bumps (before the contact sensor: bumps-forward; the "
                         "Python paths: patches-python, bumps-python)")
    args = ap.parse_args()
    laws = [x.strip() for x in args.laws.split(",") if x.strip()]
    scs = {law: scenarios(args.robots, args.seconds, law) for law in laws}
    nstep = int(round(args.seconds / scs[laws[0]][0].simulation.timestep))
    ratios: dict[str, dict[str, list[float]]] = {law: {"sweep": [], "single": []} for law in laws}
    for i in range(args.rounds):
        for law in laws if i % 2 == 0 else laws[::-1]:  # interleaved, alternating order
            with python_path(law):
                r = one_round(scs[law], nstep, args.threads)
            ratios[law]["sweep"].append(r["sweep"] / r["open"])
            ratios[law]["single"].append(r["single"] / r["open1"])
            print(f"round {i + 1} {law:6s}: sweep engine {r['sweep']:10.0f}  open-loop {r['open']:10.0f}  "
                  f"robot-steps/s (replay reproduces the engine: {bool(r['same'])});  single-run "
                  f"{r['single']:8.0f}  open-loop x1 {r['open1']:8.0f};  "
                  f"ratios {ratios[law]['sweep'][-1]:.2f}, {ratios[law]['single'][-1]:.2f}", flush=True)
    print(f"{args.robots} robots, {nstep} steps each, implicitfast (wheels: euler), {args.threads} threads, "
          f"{args.rounds} interleaved rounds; per-round ratios, median (range):")
    for law in laws:
        sw, si = np.array(ratios[law]["sweep"]), np.array(ratios[law]["single"])
        print(f"{law}: sweep/open-loop = {np.median(sw):.2f} ({sw.min():.2f}-{sw.max():.2f}), "
              f"single/open-loop = {np.median(si):.2f} ({si.min():.2f}-{si.max():.2f})")


if __name__ == "__main__":
    main()
