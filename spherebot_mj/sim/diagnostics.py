"""Contact diagnostics of the ball at one state: forces, friction utilization, slip.

Read from MuJoCo's own contact (``mj_contactForce``), at the state whose derived
fields ``data`` holds; :mod:`spherebot_mj.sim.closed_loop` records them at every sample.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from .model import BODY

DIAGNOSTICS = (
    "normal_force", "tangential_force", "friction_utilization", "slip_speed", "penetration",
    "contact_count",
)


def contact_diagnostics(
    model: mujoco.MjModel, data: mujoco.MjData, mu: float, qvel: np.ndarray | None = None,
    *, body: int | None = None,
) -> tuple:
    """Contact forces and slip of the ball at the state ``data``'s derived fields describe.

    That is the forwarded state, or, right after ``mj_step``, the state before the step
    (whose velocity ``qvel`` (6,) must then be passed: data.qvel has advanced).
    Returns (normal force N, |tangential force| N, |F_t| / sum(mu_i F_n,i) (the contacts'
    forces together: one contact could slide while the ratio reads below 1), slip speed m/s,
    deepest penetration m, contact count); utilization and slip are NaN off the floor. Each
    contact's friction mu_i is MuJoCo's (``contact.friction[0]``: the floor's, or a patch's
    where the ball stands on one); ``mu`` is the floor's, kept for callers.
    The slip is that of the shell's material point at the contact position MuJoCo
    reports (midway into the overlap), not at the nominal -r e3: the ball rests
    slightly inside the floor.
    """
    if body is None:
        body = model.body(BODY).id
    cx, cy, cz = data.xpos[body].tolist()
    v1, v2, v3, b1, b2, b3 = (data.qvel if qvel is None else qvel).tolist()[:6]
    r = data.xmat[body].tolist()  # row-major body-to-world: spatial w = R w_body
    w1 = r[0] * b1 + r[1] * b2 + r[2] * b3
    w2 = r[3] * b1 + r[4] * b2 + r[5] * b3
    w3 = r[6] * b1 + r[7] * b2 + r[8] * b3
    fn = ftx = fty = ftz = slip = depth = limit = 0.0
    force = np.zeros(6)
    count = 0
    geom_body = model.geom_bodyid
    for i in range(data.ncon):
        c = data.contact[i]
        if body not in (geom_body[c.geom1], geom_body[c.geom2]):
            continue
        count += 1
        mujoco.mj_contactForce(model, data, i, force)
        f0, f1, f2 = force[0:3].tolist()
        n1, n2, n3, s1, s2, s3, t1, t2, t3 = c.frame.tolist()
        fn += f0
        limit += float(c.friction[0]) * f0  # each contact's own friction (a patch's, or the floor's)
        ftx, fty, ftz = ftx + f1 * s1 + f2 * t1, fty + f1 * s2 + f2 * t2, ftz + f1 * s3 + f2 * t3
        px, py, pz = c.pos.tolist()
        dx, dy, dz = px - cx, py - cy, pz - cz
        # velocity of the shell's point at the contact, less its normal part
        u1, u2, u3 = v1 + w2 * dz - w3 * dy, v2 + w3 * dx - w1 * dz, v3 + w1 * dy - w2 * dx
        un = u1 * n1 + u2 * n2 + u3 * n3
        slip = max(slip, math.sqrt((u1 - un * n1) ** 2 + (u2 - un * n2) ** 2 + (u3 - un * n3) ** 2))
        depth = max(depth, -float(c.dist))
    ftn = math.sqrt(ftx * ftx + fty * fty + ftz * ftz)
    util = ftn / limit if fn > 0 and limit > 0 else float("nan")
    if count == 0:
        slip = float("nan")  # off the floor: no contact point, no slip
    return fn, ftn, util, slip, depth, count
