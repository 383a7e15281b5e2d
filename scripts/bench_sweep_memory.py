"""Measure: a sweep's peak memory does not grow with its number of runs.

Runs sweeps of short runs (0.05 s simulated each, Monte Carlo over the initial state)
of increasing size, each in a fresh process, and prints the peak resident memory.

    python scripts/bench_sweep_memory.py [--sizes 100 1000 10000]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile

CHILD = r"""
import json, resource, sys, time
from pathlib import Path
from spherebot_mj import sweeps as sweep
n, out = int(sys.argv[1]), Path(sys.argv[2])
spec = sweep.spec.from_dict({
    "name": f"mem{n}", "base": "paper-a", "seed": 1,
    "set": {"simulation.duration": 0.05, "simulation.integrator": "implicitfast"},
    "random": {"n": n, "initial.position": {"dist": "uniform", "low": [-4, -4], "high": [4, 4]},
               "initial.rotation": {"dist": "uniform_so3"}},
}, source="bench")
t0 = time.perf_counter()
summary = sweep.run(spec, out)
print(json.dumps({"runs": summary["runs"], "wall_s": time.perf_counter() - t0,
                  "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[100, 1000, 10000])
    args = ap.parse_args()
    results = []
    for n in args.sizes:
        with tempfile.TemporaryDirectory() as tmp:
            res = subprocess.run([sys.executable, "-c", CHILD, str(n), tmp], capture_output=True,
                                 text=True, check=True)
            r = json.loads(res.stdout.strip().splitlines()[-1])
            results.append(r)
            print(f"{r['runs']:6d} runs: peak RSS {r['peak_rss_mb']:7.1f} MB, {r['wall_s']:6.1f} s")
    print(f"peak memory {results[-1]['runs']} runs / {results[0]['runs']} runs = "
          f"{results[-1]['peak_rss_mb'] / results[0]['peak_rss_mb']:.2f}")


if __name__ == "__main__":
    main()
