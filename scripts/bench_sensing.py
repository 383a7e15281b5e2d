"""Benchmark: a sweep of robots whose law reads the estimate against the same sweep on the truth,
both on the compiled batched engine (``spherebot_mj.sim.engine``).

The estimated sweep is ``imu-los-a`` (the line-of-sight law on the built-in estimator: the
ICM-42688-P's noise, a gyro bias, Mahony's filter and odometry, 200 Hz, RK4 at 1 ms) from N
starts; the truth sweep is the same robots with ``[sensing]`` removed (``los-a``'s law on the
exact state). Both run compiled (the callbacks of :mod:`spherebot_mj.control.compiled_sensed`
and :mod:`spherebot_mj.control.compiled`), on the same threads. Rounds interleave the two in
mirrored order (A B B A), so a slow spell of a shared machine weighs on both alike; each round
gives its ratio, the script prints the median and the range over the rounds:

    python scripts/bench_sensing.py [--robots 64] [--seconds 2] [--threads 2] [--rounds 5]

Last line: ``estimated/truth = R (range a-b)``, robot-steps per second of the estimated sweep
over the truth's, stepping only (set-up, which draws the sensors' noise, printed apart); the
line before it, the same from the process's CPU time (every thread, set-up included), which a
loaded machine disturbs less than wall time. The issue's target is at least 0.8.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import time
import warnings

import numpy as np

from spherebot_mj import scenario
from spherebot_mj.errors import SpherebotWarning
from spherebot_mj.sim import engine


def sweeps(n: int, seconds: float) -> tuple[list[scenario.Scenario], list[scenario.Scenario]]:
    base = scenario.load("imu-los-a").replace(**{"simulation.duration": seconds})
    rng = np.random.default_rng(0)
    starts = [rng.uniform(-4, 4, 2).tolist() for _ in range(n)]
    est = [base.replace(**{"initial.position": p, "sensing.seed": j}) for j, p in enumerate(starts)]
    truth = [dataclasses.replace(s, sensing=None) for s in est]
    return est, truth


def timed(scs: list[scenario.Scenario], threads: int) -> tuple[float, float, float]:
    """(stepping s, set-up s, CPU s of the whole call, every thread) of one compiled batch."""
    cpu = time.process_time()
    r = engine.simulate_batch(scs, nthread=threads, use_compiled=True)
    cpu = time.process_time() - cpu
    assert not any(r.diverged), r.diverged
    return r.wall_time_s - r.setup_s, r.setup_s, cpu


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", type=int, default=64)
    ap.add_argument("--seconds", type=float, default=2.0)
    ap.add_argument("--threads", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args()
    warnings.simplefilter("ignore", SpherebotWarning)
    est, truth = sweeps(a.robots, a.seconds)
    steps = a.robots * round(a.seconds / est[0].simulation.timestep)
    timed(est[:2], a.threads), timed(truth[:2], a.threads)  # compile (or load) both callbacks first
    ratios, cpu_ratios = [], []
    for k in range(a.rounds):
        t_e1, s_e1, c_e1 = timed(est, a.threads)
        t_t1, s_t1, c_t1 = timed(truth, a.threads)
        t_t2, s_t2, c_t2 = timed(truth, a.threads)
        t_e2, s_e2, c_e2 = timed(est, a.threads)
        te, tt = t_e1 + t_e2, t_t1 + t_t2
        ratios.append(tt / te)
        cpu_ratios.append((c_t1 + c_t2) / (c_e1 + c_e2))
        print(f"round {k + 1}: estimated {2 * steps / te:,.0f} robot-steps/s "
              f"(set-up {(s_e1 + s_e2) / 2:.2f} s), truth {2 * steps / tt:,.0f} "
              f"(set-up {(s_t1 + s_t2) / 2:.2f} s): ratio {ratios[-1]:.3f}, "
              f"CPU time ratio {cpu_ratios[-1]:.3f}")
    print(f"{a.robots} robots, {a.seconds:g} s, {a.threads} threads, {a.rounds} rounds")
    print(f"CPU time (set-up included), truth/estimated = {statistics.median(cpu_ratios):.3f} "
          f"(range {min(cpu_ratios):.3f}-{max(cpu_ratios):.3f})")
    print(f"estimated/truth = {statistics.median(ratios):.3f} (range {min(ratios):.3f}-{max(ratios):.3f})")


if __name__ == "__main__":
    main()
