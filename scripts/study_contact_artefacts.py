"""Where MuJoCo's soft contact stops being a rigid ball's: the figures behind the limits of
``spherebot_mj/checks/artefacts.py``.

For the built-in ground (the plain floor, the sills, the bumps, the patches, a slope) and a
5 cm sill and a 5 cm ridge of height field, the MuJoCo run's deepest penetration (as a fraction
of the radius), its largest normal force (in m g) and how far the centre rose; then a constant
20 N m (``tests/laws.py:push``) into a box 0.5 m tall, taller than the 0.4 m radius, at friction
1 and 0.5 from several starts, where a rigid ball stays on the floor.

    python scripts/study_contact_artefacts.py

Prints one line per run, with the artefact verdict.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

import spherebot_mj as sb
from spherebot_mj.checks import artefacts

PUSH = str(Path(__file__).resolve().parent.parent / "tests" / "laws.py") + ":push"


def line(name: str, s: sb.Scenario) -> None:
    tr = sb.simulate(s, model="mujoco")
    a = artefacts.assess(tr)
    rose = tr.position[:, 2].max() - tr.position[0, 2]
    print(f"{name:28s} penetration {a['max_penetration_over_radius']:.2e} r  push "
          f"{a['max_normal_force_over_weight']:6.3g} m g  rose {rose:6.3f} m"
          f"  {'ARTEFACT' if a['artefact'] else 'physical'}", flush=True)


def main() -> None:
    for name in ("paper-a", "sill-paper-a", "sill-los-a", "sill-wheels-los-a", "rough-paper-a",
                 "rough-los-a", "rough-wheels-los-a", "patch-paper-a", "patch-los-a", "slope-paper-a"):
        line(name, sb.load_scenario(name))
    sill = [[2.0, 0.0, 0.1, 8.0, 0.05, 0.0]]
    line("5 cm sill, los", sb.load_scenario("paper-a", **{"controller.law": "los", "ground.obstacles": sill}))
    with tempfile.TemporaryDirectory() as tmp:
        x = np.linspace(-6, 6, 25)
        X, _ = np.meshgrid(x, x)
        np.save(Path(tmp) / "ridge.npy", np.exp(-((X - 2.0) / 0.6) ** 2))
        line("5 cm ridge (height field)", sb.load_scenario("paper-a", **{
            "controller.law": "los", "ground.heightfield": str(Path(tmp) / "ridge.npy"),
            "ground.heightfield_size": [6, 6, 0.05]}))
    for mu in (1.0, 0.5):
        for start in (0.5, 1.0, 1.4, 2.0):
            line(f"wall, mu {mu:g}, from x = {start:g}", sb.load_scenario("paper-a", **{
                "controller.law": PUSH, "initial.position": [start, 0.0], "contact.friction": mu,
                "ground.obstacles": [[2.7, 0.0, 0.2, 4.0, 0.5, 0.0]], "simulation.duration": 4.0}))


if __name__ == "__main__":
    main()
