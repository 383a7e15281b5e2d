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
    return ContactProbe(model, data, body=body)(data.qvel if qvel is None else qvel)


class ContactProbe:
    """:func:`contact_diagnostics` of one ``data``, its views taken once: a run's sample loop
    calls it at every sample (the same arithmetic, so the same numbers bit for bit)."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, *, body: int | None = None) -> None:
        self.model, self.data = model, data
        self.body = model.body(BODY).id if body is None else body
        self.xpos, self.xmat = data.xpos[self.body], data.xmat[self.body]  # live views of its rows
        self.geom_body = model.geom_bodyid.tolist()
        self.force = np.zeros(6)

    def __call__(self, qvel: np.ndarray) -> tuple:
        """The diagnostics at ``data``'s derived fields, the ball's velocity ``qvel`` (>= 6,)."""
        model, data, body, force, geom_body = self.model, self.data, self.body, self.force, self.geom_body
        cx, cy, cz = self.xpos.tolist()
        v1, v2, v3, b1, b2, b3 = qvel.tolist()[:6]
        r = self.xmat.tolist()  # row-major body-to-world: spatial w = R w_body
        w1 = r[0] * b1 + r[1] * b2 + r[2] * b3
        w2 = r[3] * b1 + r[4] * b2 + r[5] * b3
        w3 = r[6] * b1 + r[7] * b2 + r[8] * b3
        fn = ftx = fty = ftz = slip = depth = limit = 0.0
        count = 0
        for i in range(data.ncon):
            c = data.contact[i]
            if body != geom_body[c.geom1] and body != geom_body[c.geom2]:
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
