"""Why rough ground is made of spherical caps, not a height field: the speed a ball keeps.

A ball of the paper's size (r = 0.4 m, 4 kg, I = 0.4 kg m^2) rolls with no torque at 1 m/s for
5 s, RK4 at 1 ms, the package's contact (elliptic cone, impratio 100, solref 0.02 1), on:

* MuJoCo's plane (the reference: rolling without slip keeps its speed);
* a *flat* height field of cells 2, 1, 0.5 and 0.25 m: every cell is two triangles, the sphere
  meets their prisms in the general convex collider, and near every triangle edge it also
  touches the next prism's edge, whose tilted contact takes speed;
* the package's rough floor with its bumps sunk out of reach (amplitude far below the floor:
  the same sphere-sphere collider, nothing touched), to show the caps cost nothing by being there.

    python scripts/study_ground.py

Prints the speed after 5 s and the most contacts at once for each.
"""

from __future__ import annotations

import mujoco

BALL = ('<body name="b" pos="0 0 0.4"><freejoint/>'
        '<inertial pos="0 0 0" mass="4" diaginertia="0.4 0.4 0.4"/>'
        '<geom type="sphere" size="0.4" condim="3" friction="1 0 0" solref="0.02 1" '
        'solimp="0.9 0.95 0.001 0.5 2"/></body>')
OPTION = '<option timestep="0.001" integrator="RK4" cone="elliptic" impratio="100"/>'
FLOOR = 'condim="3" friction="1 0 0" solref="0.02 1" solimp="0.9 0.95 0.001 0.5 2"'


def plane() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(
        f'<mujoco>{OPTION}<worldbody><geom type="plane" size="0 0 1" {FLOOR}/>{BALL}</worldbody></mujoco>')


def flat_hfield(cell: float, half: float = 20.0) -> mujoco.MjModel:
    n = int(round(2 * half / cell)) + 1
    m = mujoco.MjModel.from_xml_string(
        f'<mujoco>{OPTION}<asset><hfield name="h" nrow="{n}" ncol="{n}" size="{half} {half} 1 0.5"/></asset>'
        f'<worldbody><geom type="hfield" hfield="h" {FLOOR}/>{BALL}</worldbody></mujoco>')
    m.hfield_data[:] = 0.0
    return m


def sunk_caps(wavelength: float = 1.0, half: float = 6.0) -> mujoco.MjModel:
    """The plane and a grid of the package's caps (R = 1.57 m, as a 2 cm bump 0.5 m across has)
    sunk 1 cm below the floor: colliders called, nothing touched."""
    R = 1.5725
    caps = "".join(f'<geom type="sphere" size="{R}" pos="{-half + (i + 0.5) * wavelength} '
                   f'{-half + (j + 0.5) * wavelength} {-R - 0.01}" {FLOOR}/>'
                   for i in range(int(2 * half / wavelength)) for j in range(int(2 * half / wavelength)))
    return mujoco.MjModel.from_xml_string(
        f'<mujoco>{OPTION}<worldbody><geom type="plane" size="0 0 1" {FLOOR}/>{caps}{BALL}'
        '</worldbody></mujoco>')


def roll(m: mujoco.MjModel, v: float = 1.0, seconds: float = 5.0, x0: float = -2.3) -> tuple[float, int]:
    """(speed after ``seconds``, most contacts at once) of the ball rolled along +x from rest on it."""
    d = mujoco.MjData(m)
    d.qpos[:3] = [x0, 0.13, 0.4]
    d.qpos[3] = 1.0
    mujoco.mj_step(m, d, nstep=2000)  # settle into the floor
    d.qpos[0] = x0
    mujoco.mj_forward(m, d)
    lever = d.qpos[2] - d.contact[0].pos[2]
    d.qvel[:] = 0.0
    d.qvel[0], d.qvel[4] = v, v / lever
    most = 0
    for _ in range(int(round(seconds / m.opt.timestep))):
        mujoco.mj_step(m, d)
        most = max(most, d.ncon)
    return float(d.qvel[0]), most


def main() -> None:
    print("floor                          speed after 5 s (from 1 m/s)   most contacts")
    for name, model in [("plane", plane()), *[(f"flat height field, {c:g} m cells", flat_hfield(c))
                                               for c in (2.0, 1.0, 0.5, 0.25)],
                        ("plane + sunk caps (1 per m)", sunk_caps())]:
        speed, most = roll(model)
        print(f"{name:31s} {speed:.4f} m/s ({100 * (speed - 1):+.2f} %)          {most}")


if __name__ == "__main__":
    main()
