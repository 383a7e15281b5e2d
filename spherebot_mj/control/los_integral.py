"""The line-of-sight law with integral action (``law = "los-integral"``): it holds the target on a
slope it does not know, believing level ground.

Why: on a slope of normal n a law without integral action settles where its position feedback
balances what the slope asks of it: at rest no-slip puts the spatial spin along n, so the outer
loop must command a steady U = -i s N / n3 (N = n1 + i n2) that the level law only gives from a
position error, and the inner loop's steady error pays gravity's moment m g r sin(alpha). The
line-of-sight law (:mod:`.los`) therefore stops about 0.14 m off on 5 degrees (kinematics alone:
|P| = |N| sqrt(1 + 4 s^2 / sigma^2) / n3 radii); ``los-slope`` cancels both but must be told the
slope exactly. Integral action needs no belief: any offset that is constant at rest is absorbed.

Outer loop (the line-of-sight law's, :mod:`.los`, in the same complex notation: P = (x + i y) / r,
A the horizontal part of R b, U = Omega_y - i Omega_x) with a third state, the integral I of the
position error:

    P' = U,   A' = U + i s A,   I' = P,   U = -k0 I - k1 P - k2 A.

Its characteristic polynomial is

    lambda^3 + (k1 + k2 - i s) lambda^2 + (k0 - i s k1) lambda - i s k0,

and matching (lambda + sigma)^3 puts a triple pole at -sigma:

    k0 = i sigma^3 / s,   k1 = sigma^3 / s^2 + 3 i sigma^2 / s,
    k2 = 3 sigma - sigma^3 / s^2 + i (s - 3 sigma^2 / s)

(controllable if and only if s != 0, as before). At any rest point I' = 0 forces P = 0: the
target, whatever steady U and inner-loop error the slope needs (the integral holds them: on 5
degrees about |I| ~ 2.4 radii seconds). On level ground the rest point is the line-of-sight
law's (I = 0): position, spin about the vertical and Z_b up together.

Anti-windup, two smooth factors (plain arithmetic, so the law stays a pure function):

* the integrand is the bounded error P_b = P / sqrt(1 + |P|^2 r^2 / e_max^2) (|P_b| r < e_max, equal
  to P to first order): far from the target the integral grows at most e_max a second;
* it is weighted by f^2, f = 1 / sqrt(1 + |U|^2 / u_max^2) the line-of-sight law's bound on U
  (U_c = f U): while the command saturates (a start metres away) the integral all but stops, so
  it does not wind up during the approach (conditional integration, made smooth).

So I' = f^2 P_b; at rest (U below its bound, f ~ 1) still I' = 0 iff P = 0. The state is
(ix, iy) = r I (m s), zero at the start. Omega_d' uses the exact P', A' and I' of the current
state, and the inner loop is the line-of-sight law's computed torque (:func:`.los.track`).

As a law with state (:mod:`.state`) it runs, in MuJoCo, as a held controller (the state advanced
by forward Euler at every update, every physics step by default), in Python: the compiled
callback does not run it. Measured: ``tests/control/test_los_integral.py``, docs/laws.md.
"""

from __future__ import annotations

import numpy as np

from .los import track
from .state import law_state


def outer_gains(s: float, sigma: float) -> tuple[complex, complex, complex]:
    """(k0, k1, k2) of the outer loop (module docstring): a triple pole at -sigma."""
    return (1j * sigma ** 3 / s, sigma ** 3 / s ** 2 + 3j * sigma ** 2 / s,
            3 * sigma - sigma ** 3 / s ** 2 + 1j * (s - 3 * sigma ** 2 / s))


@law_state(("ix", "iy"))
def los_integral(x, y, R, w, state, radius, mass, J1, J2, J3,  # type: ignore[no-untyped-def]
                 s=1.0, sigma=0.5, kw=8.0, u_max=2.0, e_max=0.5, direction=1.0):
    """Body torque (N m) of the line-of-sight law with integral action, and the rate of its
    state (ix, iy) (m s: the integral of the bounded, weighted position error); see the module
    docstring. Parameters as :func:`.los.los_law`'s, plus e_max (m): the bound on the integrand."""
    r11, r12, r13, r21, r22, r23, r31, r32, r33 = R
    w1, w2, w3 = w
    ix, iy = state
    d = direction
    o1 = r11 * w1 + r12 * w2 + r13 * w3
    o2 = r21 * w1 + r22 * w2 + r23 * w3
    o3 = r31 * w1 + r32 * w2 + r33 * w3
    pr, pi = x / radius, y / radius
    dpr, dpi = o2, -o1
    z1, z2, z3 = d * r13, d * r23, d * r33
    ar, ai = z1, z2
    dar, dai = o2 * z3 - o3 * z2, o3 * z1 - o1 * z3
    ir, ii = ix / radius, iy / radius
    # the gains of the triple pole (k0 = i c0, k1 = a + i b, k2 = c + i e)
    c0 = sigma * sigma * sigma / s
    a = c0 / s
    b = 3.0 * sigma * sigma / s
    c = 3.0 * sigma - a
    e = s - b
    # U = -k0 I - k1 P - k2 A
    ur = c0 * ii - (a * pr - b * pi) - (c * ar - e * ai)
    ui = -c0 * ir - (a * pi + b * pr) - (c * ai + e * ar)
    q = 1.0 / (u_max * u_max)
    f = 1.0 / np.sqrt(1.0 + (ur * ur + ui * ui) * q)
    # I' = f^2 P_b, P_b = fb P the bounded error
    qe = radius * radius / (e_max * e_max)
    fb = 1.0 / np.sqrt(1.0 + (pr * pr + pi * pi) * qe)
    dir_, dii = f * f * fb * pr, f * f * fb * pi
    dur = c0 * dii - (a * dpr - b * dpi) - (c * dar - e * dai)
    dui = -c0 * dir_ - (a * dpi + b * dpr) - (c * dai + e * dar)
    df = -f * f * f * (ur * dur + ui * dui) * q
    ucr, uci = f * ur, f * ui
    ducr, duci = f * dur + df * ur, f * dui + df * ui
    t1, t2, t3 = track(R, w, -uci, ucr, s, -duci, ducr, radius, mass, J1, J2, J3, kw)
    return t1, t2, t3, radius * dir_, radius * dii
