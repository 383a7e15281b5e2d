"""The line-of-sight law on a slope it knows (``law = "los-slope"``).

On a slope of unit normal n no law can come to rest spinning about the vertical (at rest
no-slip puts the spatial spin along n), and a law without integral action settles where its
position torque meets gravity's moment m g r sin(alpha) about the contact point (the paper's
law 0.68 m downhill on 5 degrees; ``docs/results.md``). This variant believes the slope and
does two things:

* it runs the line-of-sight law (:func:`.los.line_of_sight`) in the plane's frame: the frame
  Q (world) whose third axis is n, Q the rotation about the horizontal axis e3 x n,

      Q = [[1 - n1^2 / (1 + n3), -n1 n2 / (1 + n3), n1],
           [-n1 n2 / (1 + n3), 1 - n2^2 / (1 + n3), n2],
           [-n1, -n2, n3]]

  (exactly the identity on a level floor), with the attitude Q^T R and the centre's
  displacement within the plane in Q's first two axes. There rolling is the level kinematics
  (x' = r Omega'_y, y' = -r Omega'_x) and the rolling model's inertia M(R^T n), so the law
  puts Z_b, and the spin s, along the normal;
* it pays gravity's moment in advance: tau_ff = m g r R^T (n x e3), with the believed m, r
  and g, so that with it the ball on the incline obeys the level model the inner loop's
  computed torque assumes. No integral action is needed for that: the offset is fed forward.

What it can reach, then (measured: ``tests/control/test_los_slope.py``): the target, with Z_b
and the spin along the normal; what it cannot: the claims as the paper states them, about the
vertical. It misses the line of sight by alpha, and the spin by |s n - s e3| = 2 |s|
sin(alpha / 2) (the least any law at rest can is |s| sin(alpha), spinning at s cos(alpha)
about n). A wrong belief leaves the feedforward's error as an offset.

The normal is a belief like the robot's mass: ``n1``, ``n2`` (its horizontal components) by
default the floor's, and ``gravity`` the scenario's (m/s^2). Plain arithmetic with np.sqrt, as
the line-of-sight law is.
"""

from __future__ import annotations

import numpy as np

from .los import line_of_sight


def los_slope(x, y, R, w, radius, mass, J1, J2, J3, n1, n2, gravity,  # type: ignore[no-untyped-def]
              s=1.0, sigma=0.5, kw=8.0, u_max=2.0, direction=1.0):
    """Body torque (N m) of the line-of-sight law in the frame of the believed slope of normal
    (n1, n2, n3), plus gravity's moment fed forward; see the module docstring."""
    r11, r12, r13, r21, r22, r23, r31, r32, r33 = R
    n3 = np.sqrt(1.0 - n1 * n1 - n2 * n2)
    c = 1.0 / (1.0 + n3)
    q11, q12, q13 = 1.0 - n1 * n1 * c, -n1 * n2 * c, n1
    q21, q22, q23 = q12, 1.0 - n2 * n2 * c, n2
    q31, q32, q33 = -n1, -n2, n3
    # the attitude in the plane's frame, Q^T R, row-major
    s11 = q11 * r11 + q21 * r21 + q31 * r31
    s12 = q11 * r12 + q21 * r22 + q31 * r32
    s13 = q11 * r13 + q21 * r23 + q31 * r33
    s21 = q12 * r11 + q22 * r21 + q32 * r31
    s22 = q12 * r12 + q22 * r22 + q32 * r32
    s23 = q12 * r13 + q22 * r23 + q32 * r33
    s31 = q13 * r11 + q23 * r21 + q33 * r31
    s32 = q13 * r12 + q23 * r22 + q33 * r32
    s33 = q13 * r13 + q23 * r23 + q33 * r33
    # the centre's displacement within the plane, (x, y, -(n1 x + n2 y) / n3), in Q's axes
    z = -(n1 * x + n2 * y) / n3
    xp = q11 * x + q21 * y + q31 * z
    yp = q12 * x + q22 * y + q32 * z
    t1, t2, t3 = line_of_sight(xp, yp, (s11, s12, s13, s21, s22, s23, s31, s32, s33), w, radius, mass,
                               J1, J2, J3, s, sigma, kw, u_max, direction, 0.0)
    # gravity's moment about the contact point, -m g r R^T (n x e3), paid in advance
    mgr = mass * gravity * radius
    return (t1 + mgr * (r11 * n2 - r21 * n1), t2 + mgr * (r12 * n2 - r22 * n1),
            t3 + mgr * (r13 * n2 - r23 * n1))
