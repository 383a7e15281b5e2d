"""Study: how MuJoCo's contact settings and integrator change agreement with rolling.

Prints, for the paper-a scenario (or the one given), the max slip speed after 1 s,
the max position / attitude gap to the exact rolling model over the whole run, and
wall time, for a range of impratio values and of integrators x timesteps. Used to
choose the package's defaults (see spherebot_mj/model.py and README).

    python scripts/study_contact.py [SCENARIO]
"""

from __future__ import annotations

import sys
import time

import numpy as np

from spherebot_mj import scenario, so3
from spherebot_mj.sim import closed_loop, ideal


def gaps(mj, ro):
    dp = np.linalg.norm(mj.position[:, :2] - ro.position[:, :2], axis=1).max()
    rel = np.swapaxes(mj.rotation, 1, 2) @ ro.rotation
    dR = np.degrees(np.linalg.norm(so3.logm(rel), axis=1)).max()
    return dp, dR


def main() -> None:
    base = scenario.load(sys.argv[1] if len(sys.argv) > 1 else "paper-a")
    ro = ideal.simulate(base, "rolling")
    print(f"{'setting':28s} {'slip>1s mm/s':>12s} {'max dpos mm':>11s} {'max dR deg':>10s} {'wall s':>7s}")
    for imp in (1.0, 10.0, 100.0, 1000.0):
        s = base.replace(**{"contact.impratio": imp})
        t0 = time.perf_counter()
        mj = closed_loop.simulate(s)
        wall = time.perf_counter() - t0
        slip = mj.extras["slip_speed"][mj.t > 1.0].max()
        dp, dR = gaps(mj, ro)
        print(f"impratio={imp:<19g} {slip * 1e3:12.4f} {dp * 1e3:11.3f} {dR:10.4f} {wall:7.2f}")
    for integ in ("euler", "implicitfast", "rk4"):
        for dt in (0.002, 0.001, 0.0005):
            s = base.replace(**{"simulation.integrator": integ, "simulation.timestep": dt})
            t0 = time.perf_counter()
            mj = closed_loop.simulate(s)
            wall = time.perf_counter() - t0
            slip = mj.extras["slip_speed"][mj.t > 1.0].max()
            dp, dR = gaps(mj, ro)
            print(f"{integ + ' dt=' + format(dt, 'g'):28s} {slip * 1e3:12.4f} {dp * 1e3:11.3f} "
                  f"{dR:10.4f} {wall:7.2f}")


if __name__ == "__main__":
    main()
