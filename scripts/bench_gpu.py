"""Benchmark: the two sweep engines' throughput against the number of robots.

For each size N (default 10^2, 10^3, 10^4, 10^5) it steps N copies of paper-a (the
robots differ in their start, so MJX shares one model; implicitfast, 1 ms) for
``--seconds`` of simulated time on

* the C engine (``spherebot_mj.sim.engine``: ``mujoco.batch`` on this machine's CPU threads,
  the compiled controller in ``mjcb_control``), and
* the MJX engine (``spherebot_mj.sim.mjx_engine``: MuJoCo XLA on JAX's default device, a
  GPU where one is present, ``JAX_PLATFORMS`` to choose), in ``--precision``,

and prints robot-steps per second of stepping (set-up excluded: building the models, and
for MJX the first call, which compiles; both printed apart), the ratio MJX / C at each
size, and the ratio at the largest size both measured. The two engines run side by side
in one process, the C engine first at each size, so both meet the same machine.

    python scripts/bench_gpu.py [--sizes 100,1000,10000,100000] [--seconds 0.2]
                                [--precision float32] [--cpu-max 10000] [--budget 300]

With ``--compare`` it instead measures how far the engines' per-sample errors part:
six robots of 2 to 7 kg (los-a, from different starts, 8 s) on both engines, for each
integrator given and both precisions, printing the largest difference in position error
(m), spin error (rad/s), tilt (deg), slip speed (m/s) and friction utilization; the
figures quoted in docs/sweeps.md come from it.

    python scripts/bench_gpu.py --compare [--integrators implicitfast,rk4] [--seconds 8]

``--cpu-max`` caps the sizes the C engine runs (building 10^5 MuJoCo models takes minutes
on its own); a size whose last measurement took more than ``--budget`` seconds ends
that engine's series. Needs the mjx extra: pip install 'spherebot-mj[mjx]'.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from spherebot_mj import scenario
from spherebot_mj.sim import engine, mjx_engine


def robots(n: int, seconds: float) -> list[scenario.Scenario]:
    base = scenario.load("paper-a").replace(**{
        "simulation.duration": seconds, "simulation.integrator": "implicitfast",
        "simulation.sample_rate": 100.0})
    rng = np.random.default_rng(0)
    xy = rng.uniform(-5.0, 5.0, size=(n, 2))
    return [base.replace(**{"name": f"bench-{i}", "initial.position": xy[i].tolist()}) for i in range(n)]


def compare(integrators: list[str], seconds: float) -> None:
    import warnings

    base = scenario.load("los-a").replace(**{"simulation.duration": seconds})
    print(f"MJX device: {mjx_engine.device()}; los-a, 6 robots of 2-7 kg, {seconds:g} s")
    names = ("position_error", "spin_error", "los_tilt_deg", "slip_speed", "friction_utilization")
    print(f"{'integrator':>12} {'precision':>9} " + " ".join(f"{x:>20}" for x in names))
    for integrator in integrators:
        with warnings.catch_warnings():  # the light robots are below the realizability bound
            warnings.simplefilter("ignore")
            robots_ = [base.replace(**{"simulation.integrator": integrator, "robot.mass": 2.0 + i,
                                       "initial.position": [float(i) - 3.0, 1.0]}) for i in range(6)]
        c = engine.simulate_batch(robots_)
        for precision in mjx_engine.PRECISIONS:
            m = mjx_engine.simulate_batch(robots_, precision=precision)
            diffs = [float(np.nanmax(np.abs(getattr(c, x) - getattr(m, x)))) for x in names]
            print(f"{integrator:>12} {precision:>9} " + " ".join(f"{d:>20.2e}" for d in diffs), flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", default="100,1000,10000,100000")
    ap.add_argument("--seconds", type=float, default=0.2, help="simulated s per measurement")
    ap.add_argument("--precision", choices=mjx_engine.PRECISIONS, default="float32")
    ap.add_argument("--cpu-max", type=int, default=10000, help="largest N for the C engine")
    ap.add_argument("--budget", type=float, default=300.0, help="s: a slower measurement ends a series")
    ap.add_argument("--compare", action="store_true", help="measure the engines' agreement instead")
    ap.add_argument("--integrators", default="implicitfast,rk4", help="for --compare")
    args = ap.parse_args()
    if args.compare:
        compare(args.integrators.split(","), args.seconds if args.seconds != 0.2 else 8.0)
        return
    sizes = [int(x) for x in args.sizes.split(",")]
    print(f"MJX device: {mjx_engine.device()}, precision {args.precision}; C engine: "
          f"{os.cpu_count()} CPU threads; {args.seconds:g} s simulated at 1 ms per measurement")
    print(f"{'robots':>8} {'C robot-steps/s':>16} {'MJX robot-steps/s':>18} {'MJX/C':>7}   set-up")
    results: dict[int, tuple[float | None, float | None]] = {}
    c_on, mjx_on = True, True
    for n in sizes:
        t0 = time.perf_counter()
        scenarios = robots(n, args.seconds)
        build = time.perf_counter() - t0
        steps = (scenarios[0].n_samples - 1) * scenarios[0].simulation.steps_per_sample
        c_rate = m_rate = None
        notes = [f"scenarios {build:.1f} s"]
        if c_on and n <= args.cpu_max:
            r = engine.simulate_batch(scenarios)
            c_rate = n * steps / (r.wall_time_s - r.setup_s)
            notes.append(f"C {r.setup_s:.1f} s")
            c_on = r.wall_time_s < args.budget
        if mjx_on:
            t1 = time.perf_counter()
            mjx_engine.simulate_batch(scenarios, precision=args.precision)  # compiles
            first = time.perf_counter() - t1
            r = mjx_engine.simulate_batch(scenarios, precision=args.precision)
            m_rate = n * steps / (r.wall_time_s - r.setup_s)
            notes.append(f"MJX first call {first:.1f} s")
            mjx_on = r.wall_time_s < args.budget
        results[n] = (c_rate, m_rate)
        fmt = lambda v: "-" if v is None else f"{v:,.0f}"  # noqa: E731
        ratio = "-" if c_rate is None or m_rate is None else f"{m_rate / c_rate:.2f}"
        print(f"{n:>8} {fmt(c_rate):>16} {fmt(m_rate):>18} {ratio:>7}   {', '.join(notes)}", flush=True)
    both = [n for n, (c, m) in results.items() if c is not None and m is not None]
    if both:
        n = max(both)
        c, m = results[n]
        assert c is not None and m is not None
        print(f"largest size measured on both: {n} robots, MJX/C = {m / c:.2f}")


if __name__ == "__main__":
    main()
