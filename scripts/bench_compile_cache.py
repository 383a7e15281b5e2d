"""How much of a run's start is compiling its law, with and without the disk cache.

Each case is a fresh interpreter (a process keeps its callbacks in memory): ``off`` compiles
in memory every time (SPHEREBOT_CACHE_DIR=off, what every process did before the cache),
``cold`` compiles into an empty cache, ``warm`` loads what ``cold`` wrote. Cases are
interleaved, ``--repeat`` rounds; printed: the median wall time of importing numba, getting
the callback, and a whole 0.5 s MuJoCo run (``closed_loop.simulate``), and warm / off.

    python scripts/bench_compile_cache.py [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

CHILD = r"""
import json, sys, time, warnings
warnings.simplefilter("ignore")
t0 = time.perf_counter()
import numba  # noqa: F401
t1 = time.perf_counter()
from spherebot_mj import actuation, scenario
from spherebot_mj.control import compiled
from spherebot_mj.sim import closed_loop
s = scenario.load(sys.argv[1]).replace(**{"simulation.duration": 0.5})
t2 = time.perf_counter()
compiled.callback(s.law, actuation.of(s).plan(s))
t3 = time.perf_counter()
closed_loop.simulate(s)
t4 = time.perf_counter()
print(json.dumps({"numba": t1 - t0, "callback": t3 - t2, "run": t4 - t2,
                  "origin": compiled.origin(s.law, actuation.of(s).plan(s))}))
"""


def once(name: str, cache: str) -> dict:
    env = {**os.environ, "SPHEREBOT_CACHE_DIR": cache}
    out = subprocess.run([sys.executable, "-c", CHILD, name], env=env, capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--scenarios", nargs="*", default=["paper-a", "wheels-los-a"])
    args = ap.parse_args()
    for name in args.scenarios:
        got: dict[str, list[dict]] = {"off": [], "cold": [], "warm": []}
        for _ in range(args.repeat):
            with tempfile.TemporaryDirectory() as d:
                got["off"].append(once(name, "off"))
                got["cold"].append(once(name, d))
                got["warm"].append(once(name, d))
        med = {k: {f: statistics.median(r[f] for r in v) for f in ("numba", "callback", "run")}
               for k, v in got.items()}
        print(f"{name} (median of {args.repeat}; s):")
        for k in ("off", "cold", "warm"):
            m = med[k]
            print(f"  {k:4s}  import numba {m['numba']:.2f}  callback {m['callback']:.2f}  "
                  f"0.5 s run, set-up included {m['run']:.2f}  ({got[k][-1]['origin']})")
        print(f"  warm / off: callback {med['warm']['callback'] / med['off']['callback']:.2f}, "
              f"run {med['warm']['run'] / med['off']['run']:.2f}")


if __name__ == "__main__":
    main()
