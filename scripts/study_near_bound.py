"""Feasible starts that a wheel-sizing sweep left unconverged: do they converge given longer?

The closed-form bound (:mod:`spherebot_mj.checks.feasibility`) is necessary: a start beyond it
is reachable by no law. It is not sufficient: a law must also spend torque on getting home. This
reads a finished sweep's ``results.csv`` (the built-in ``wheel-sizing`` by default), takes every
run the bound calls feasible that did not meet the claims, and runs it again through the same
batched engine and the same law with a longer horizon (``--duration``, default 300 s; the claims
judged over the same tail fraction), printing per run its margin (|M_h| over the wheels' limit),
its settling time and its verdict, then how many converged.

    python scripts/study_near_bound.py results/sweep-wheel-sizing [--duration 300]
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

from spherebot_mj.sim import engine
from spherebot_mj.sweeps import rows as sweep_rows
from spherebot_mj.sweeps import spec as spec_mod


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folder", type=Path, help="a finished sweep's folder (with results.csv)")
    ap.add_argument("--spec", default="wheel-sizing", help="the sweep it ran (built-in name or .toml)")
    ap.add_argument("--duration", type=float, default=300.0, help="s, the longer horizon")
    args = ap.parse_args()
    spec = spec_mod.load(args.spec)
    with open(args.folder / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    todo = [r for r in rows if r.get("feasible") == "True" and r.get("converged") != "True"]
    feasible = sum(r.get("feasible") == "True" for r in rows)
    print(f"{len(rows)} runs, {feasible} feasible, {len(todo)} of them unconverged at "
          f"{spec.scenario(0).simulation.duration:g} s; again over {args.duration:g} s:")
    order = [int(r["run"]) for r in todo]
    scenarios = [spec.scenario(i).replace(**{"simulation.duration": args.duration}) for i in order]
    start = time.perf_counter()
    done = []
    for i, s in zip(order, scenarios):  # one at a time: a robot per batch, the rows as the sweep's
        done += sweep_rows.rows_for(spec, engine.simulate_batch([s], nthread=1), [i], [s])
    for r, old in zip(done, todo):
        margin = float(old["momentum_horizontal"]) / float(old["horizontal_limit"])
        settle = "-" if r["settling_time"] is None else f"{r['settling_time']:.0f} s"
        print(f"  run {r['run']:4d}  |M_h| {margin:5.0%} of the limit  I_a {old['wheels.inertia[0]']} "
              f"{old['wheels.max_torque']} N m  converged {r['converged']!s:5}  settling {settle:>6}  "
              f"end {r['final_position_error']:.3g} m, tilt {r['final_los_tilt_deg']:.2g} deg, "
              f"saturated {r['saturated_fraction']:.0%}")
    n = sum(bool(r["converged"]) for r in done)
    print(f"{n} of {len(done)} converged within {args.duration:g} s ({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
