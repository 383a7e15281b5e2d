"""The line-of-sight law that budgets the momentum the start gave it (``law = "los-momentum"``).

`los-budget` (:mod:`.los_budget`) bounds its rolling rate by what rolling while spinning costs
*from rest*, where the momentum about the contact point M is 0, and spends the whole stall
torque on it. From a spinning or moving start it saturates a motor in every sample and falls
into a limit cycle (wheels-los-a spinning at w = (0, 0, 1): 4.99 m off after 60 s). This law
reads M from the state and the wheels' momentum (it asks for ``wheel_momentum``), and budgets
what holding it costs:

* **The load of rolling while spinning, with momentum.** M is constant on a level floor. Rolling
  at the horizontal spatial rate Omega_h while spinning at s about the vertical, the shell and
  the ball hold (J + m r^2) Omega_h across and J_3 s along the vertical, the wheels the rest of
  M, and the motors must turn that in the body: in the world frame they supply, across,
  i (s M_h - c Omega_h) (complex, c = M_z + m r^2 s). Whichever way it rolls that is at most
  |s| |M_h| + |c| |Omega_h|, and the stall torque derated by the back-EMF of the wheels that
  carry it, at its worst, is T' = T (1 - |(R h)_h| / (I_a W0)) (they hold the horizontal part of
  the wheels' momentum g = (R h)_h; the vertical wheel may hold the spin's, fast, without costing
  this torque): so |Omega_h| <= (load T' - |s| |M_h|) / |c|, ``load`` (0.9) the share of it the
  steady load may take (the rest is the inner loop's). Along a given direction e it is sharper:
  a horizontal wheel sees the torque and g a quarter turn apart as the body spins under them,
  and the motor at the angle phi must give |tau . a_phi| <= load (T - T |g . a_phi| / (I_a W0));
  over a turn that is |i (s M_h - c lam e) + z k g| <= load T for z = +-1 (k = load T / (I_a W0);
  the closed form of :mod:`spherebot_mj.checks.feasibility` at lam = 0), whose largest lam is a
  root of a quadratic for each z (:func:`along`; where none fits, the lam of least load). The
  law takes the largest of three: the bound whichever way; the bound along the plain law's U at
  the fastest pole ``sigma_max`` with P unbounded (far off, its tangential position gain
  i sigma^2 / s P: the way it rolls while its command is bounded hard); and the bound along the
  way it settles into (:func:`settled_direction`: the tilt following the roll, A = i U_c / s,
  and the smooth bound's factor f at its fixed point, Omega_h along sign(s) P_s conj(1 + i f k2 /
  s), about 40 deg from straight home far off), evaluated at the first two and again at the rate
  that gives. The law rolls between those two directions, so the larger is a choice, not a bound
  that holds along both: it is what converged fastest when tried (the smaller, or the command's
  direction now, which turns with the spin while the ball comes upright, left 3 of 16 starts
  that converge before unconverged at 150 s, or saturated into a limit cycle). From rest (M = 0,
  the wheels empty) each is `los-budget`'s m r^2 |U| |s| <= T, less the headroom. This law first
  bounded only along the plain law's direction, with the torque and the back-EMF at their worst
  together: past about 70 % of the |M_h| the wheels hold, that pinned the rate at ``u_min`` and
  the ball crawled home at 1.1-1.4 cm/s (12 of wheel-sizing's 105 feasible starts ended
  0.25-3.8 m off after 300 s). For 4 of those 12 the wheels allow 0.14-0.83 rad/s straight
  home; for the other 8 0-0.08 rad/s (the load of rolling adds to that of holding M_h): 3 of
  those come home within 300 s all the same, rolling 40 deg off straight, and 5 still crawled
  (runs 42, 47, 74, 141, 167: 0.35 N m motors, |M_h| at 79-96 % of what the wheels hold, 1.7-2.4
  m off after 300 s). No route helps those at the target spin: the rolling rates whose steady
  load fits form the disc |s M_h - c Omega_h| <= load T', and straight home its chord is
  0-0.06 rad/s; a path home averages velocities in that disc, so no zigzag does better.
* **The spin it travels at.** Holding M_h costs |s| |M_h| whichever way it rolls, and the spin
  is judged only over the tail of the run. Where holding M_h at s would take more than
  ``spin_share`` (0.5) of the load, it travels at the spin s phi, phi = max(``spin_floor``,
  spin_share load T' / (|s| |M_h|)) (at most 1, at least 0.3 by default), and spins up to s as
  it comes within ``spin_near`` (0.5 m) of the target: s (1 - (1 - phi) (1 - n)), n = 1 / (1 +
  (d / spin_near)^4), d the distance (1 at the target, 1/2 at spin_near). Every bound above is
  taken at that spin; the disc's centre s M_h / c moves in and straight home opens up (run 47:
  0.007 rad/s at s = 1, 0.14 at s / 2). Tried without the steering below, rolling model, 150 s:
  spin_share 0.5 brought 42 and 74 home (95, 137 s; the other three 0.09-0.98 m off, all five
  home within 300 s, in 95-171 s); 0.3, a lower spin, only 42 (the tilt the roll takes, A = U_c /
  s, grows, and so does the settled offset below); 0.7, a higher one, none of 47, 141, 167 (holding
  M_h takes more of the load). Where
  it holds M_h for less (phi = 1), the law is the one before, bit for bit (exact branch-free
  clamps; checked on 3000 random states).
* **Steering.** Far off, the law settles into rolling about 40-55 deg off the line home
  (:func:`settled_direction`; run 47 at the travel spin: 53 deg, measured). Where it travels at a
  reduced spin, the loop sees the target turned by that offset (the position only, not the
  attitude: the outer loop's P and its rate, taken from the true Omega, then differ by the turn,
  which the inner loop absorbs), so that it rolls straight home: a share ``steer`` (1) (1 - n) (1
  - phi) / (1 - spin_floor) of the turn, none within spin_near or where phi = 1. All bounds are
  taken along the turned loop's directions. Both together, rolling model, 150 s: runs 42, 47, 74
  and 141 settle in 64, 141, 101 and 106 s; 167 is 0.21 m off (MuJoCo, 300 s: see docs/laws.md).
* **The momentum of rolling** and **accelerating**: as `los-budget`, u_max <= I_a W0 / (3 (J +
  m r^2)) and sigma <= T' / ((J + m r^2) u_max), at most ``sigma_max``; the position error the
  outer loop sees is bounded at p_max = 2 u_max / sigma.

The bound never falls below ``u_min`` (0.05 rad/s): a start whose end state the wheels cannot
hold (:mod:`spherebot_mj.checks.feasibility`) is refused by no law, it just fails. Measured in
the rolling model, 120 s, the default wheels, from (4, 3): see docs/laws.md. The outer and
inner loops are `los`'s (:func:`.los.line_of_sight`). Plain arithmetic (numba, numpy alike).
"""

from __future__ import annotations

import numpy as np

from .los_budget import within


def los_momentum(x, y, R, w, wheel_momentum, radius, mass, J1, J2, J3,  # type: ignore[no-untyped-def]
                 torque_budget, momentum_budget, s=1.0, sigma_max=1.0, kw=8.0, direction=1.0,
                 load=0.9, u_min=0.05, spin_share=0.5, spin_floor=0.3, spin_near=0.5, steer=1.0):
    """Body torque (N m) of the line-of-sight law with its rolling rate bounded by the load of
    holding the momentum about the contact point while spinning; see the module docstring.

    Args: as :func:`.los_budget.los_budget`, with ``wheel_momentum`` h (3, N m s, body frame),
      ``load`` the share of the derated stall torque the steady load may take, ``u_min`` the
      least rolling-rate bound (rad/s), ``spin_share``, ``spin_floor`` (a share of s; 1: s
      throughout), ``spin_near`` (m) the travel spin and ``steer`` (0..1) the share of the settled
      offset it corrects, as the module docstring says."""
    r11, r12, r13, r21, r22, r23, r31, r32, r33 = R
    w1, w2, w3 = w
    h1, h2, h3 = wheel_momentum
    mr2 = mass * radius * radius
    # M = R (J w + h) + m r^2 Omega_h, world frame
    l1, l2, l3 = J1 * w1 + h1, J2 * w2 + h2, J3 * w3 + h3
    o1 = r11 * w1 + r12 * w2 + r13 * w3
    o2 = r21 * w1 + r22 * w2 + r23 * w3
    m1 = r11 * l1 + r12 * l2 + r13 * l3 + mr2 * o1
    m2 = r21 * l1 + r22 * l2 + r23 * l3 + mr2 * o2
    m3 = r31 * l1 + r32 * l2 + r33 * l3
    mh = np.sqrt(m1 * m1 + m2 * m2)
    # the wheels' horizontal momentum g = (R h)_h; the stall torque derated by their back-EMF
    # at its worst, T' = T (1 - |g| / H) (clamped at 0, branch-free)
    g1 = r11 * h1 + r12 * h2 + r13 * h3
    g2 = r21 * h1 + r22 * h2 + r23 * h3
    der = 1.0 - np.sqrt(g1 * g1 + g2 * g2) / momentum_budget
    tq = torque_budget * (der + abs(der)) * 0.5 + 1e-9
    # the spin it travels at: holding M_h costs |s| |M_h|; far off, at most spin_share of the load
    # (s phi far off, phi = min(1, max(spin_floor, spin_share load T' / (|s| |M_h|)))): the cut
    # 1 - phi, through exact branch-free clamps (0 exactly where it holds M_h for less)
    cut = 1.0 - spin_share * load * tq / (abs(s) * mh + 1e-12)
    cut = (cut + abs(cut)) * 0.5
    cap = 1.0 - spin_floor
    cap = (cap + abs(cap)) * 0.5  # a floor of 1 or more: s throughout
    top = cut - cap
    cut = cut - (top + abs(top)) * 0.5  # min(1 - spin_floor, max(0, 1 - ...))
    dd = (x * x + y * y) / (spin_near * spin_near)
    near = 1.0 / (1.0 + dd * dd)  # 1 at the target, 1/2 at spin_near
    s = s * (1.0 - cut * (1.0 - near))
    cs = m3 + mr2 * s  # the load per unit rolling rate (N m s), signed
    c = abs(cs) + 1e-9
    u_w = (load * tq - abs(s) * mh) / c  # whichever way it rolls (the triangle inequality)
    u_w = (u_w + u_min + abs(u_w - u_min)) * 0.5  # max(u_min, u_w)
    kg = load * torque_budget / momentum_budget
    L = load * torque_budget
    # steer: far off, the law settles into rolling off the line home (settled_direction); it
    # sees the target turned by that offset, so that it rolls straight home (steer = 1)
    es1, es2 = settled_direction(x, y, u_w, tq, radius, mass, J1, J2, J3, momentum_budget, s, sigma_max)
    dn = np.sqrt(x * x + y * y) + 1e-12
    eh1, eh2 = y / dn, -x / dn
    # only where it travels at a reduced spin (phi < 1): elsewhere the law is unchanged
    b = steer * (1.0 - near) * cut / (cap + 1e-12)
    rr = 1.0 - b + b * (eh1 * es1 + eh2 * es2)
    ri = b * (eh2 * es1 - eh1 * es2)
    rn = np.sqrt(rr * rr + ri * ri + 1e-300)  # 1 exactly where b = 0: the law unchanged, bit for bit
    rr, ri = rr / rn, ri / rn
    x, y = rr * x - ri * y, ri * x + rr * y
    # along the plain law's U at its fastest pole, with P unbounded (far off: its tangential
    # position gain, the way it rolls while its command is bounded hard)
    k0 = sigma_max * sigma_max / s
    ur = k0 * y / radius - 2.0 * sigma_max * direction * r13 + (s - k0) * direction * r23
    ui = -k0 * x / radius - 2.0 * sigma_max * direction * r23 - (s - k0) * direction * r13
    nd = np.sqrt(ur * ur + ui * ui) + 1e-12
    lam0 = along(-ui / nd, ur / nd, m1, m2, g1, g2, mh, cs, c, s, kg, L)
    u_w = (lam0 + u_w + abs(lam0 - u_w)) * 0.5
    u_t = u_w
    for _ in range(2):  # the way it rolls at the rate u_t, then at the bound that gives
        e1, e2 = settled_direction(x, y, u_t, tq, radius, mass, J1, J2, J3, momentum_budget, s, sigma_max)
        lam = along(e1, e2, m1, m2, g1, g2, mh, cs, c, s, kg, L)
        u_t = (lam + u_w + abs(lam - u_w)) * 0.5  # at least the bound whichever way it rolls
    return within(x, y, R, w, radius, mass, J1, J2, J3, 1.0 / u_t, tq, momentum_budget, s, sigma_max, kw,
                  direction)


def along(e1, e2, m1, m2, g1, g2, mh, cs, c, s, kg, L):  # type: ignore[no-untyped-def]
    """The largest rolling rate lam (rad/s) along the unit direction e of Omega_h whose steady load
    fits: the motors supply i (s M_h - cs lam e) (complex, world frame; cs = M_z + m r^2 s), and
    a horizontal wheel sees that torque and the wheels' momentum g a quarter turn apart as the
    body spins under them, so it fits where |i (s M_h - cs lam e) + z kg g| <= L for z = +-1
    (kg = load T / H, L = load T): lam = (p + sqrt(p^2 - q)) / |cs| for each z, the smaller.
    Where no lam fits (p^2 < q), the rate of least load, p / |cs|. Branch-free."""
    sgn = cs / c
    pm = s * (m1 * e1 + m2 * e2)
    px = kg * (e1 * g2 - e2 * g1)
    qm = s * s * mh * mh + kg * kg * (g1 * g1 + g2 * g2) - L * L
    qx = 2.0 * s * kg * (m1 * g2 - m2 * g1)
    pa, pb = sgn * (pm + px), sgn * (pm - px)
    da, db = pa * pa - qm - qx, pb * pb - qm + qx
    la = (pa + np.sqrt((da + abs(da)) * 0.5)) / c
    lb = (pb + np.sqrt((db + abs(db)) * 0.5)) / c
    return (la + lb - abs(la - lb)) * 0.5


def settled_direction(x, y, u, tq, radius, mass, J1, J2, J3, momentum_budget, s, sigma_max):  # type: ignore[no-untyped-def]
    """The unit direction (e1, e2) of Omega_h the law settles into rolling at the bound u: with
    the pole sigma and the position bound p_max `within` takes for u, and the tilt following the
    roll (A = i U_c / s), U_c = f U = -f k1 P_s / D(f), D(f) = 1 + i f k2 / s, f the smooth
    bound's factor 1 / sqrt(1 + |U|^2 / u^2) (a fixed point, iterated from f = 1), so
    Omega_h = i U_c runs along sign(s) P_s conj(D(f)). Far from the target |U| / u does not
    depend on u. Branch-free."""
    mr2 = mass * radius * radius
    a, b = (J1 + J2 + abs(J1 - J2)) * 0.5, J3
    roll = (a + b + abs(a - b)) * 0.5 + mr2
    i_u = (0.5 + 1.0 / u + abs(0.5 - 1.0 / u)) * 0.5
    i_h = 3.0 * roll / momentum_budget
    i_u = (i_u + i_h + abs(i_u - i_h)) * 0.5  # 1 / min(2, u, the momentum bound)
    i_s = roll / (i_u * tq)
    isg = (1.0 / sigma_max + i_s + abs(1.0 / sigma_max - i_s)) * 0.5
    sg = 1.0 / isg  # sigma
    qp = (0.5 * i_u * sg) * (0.5 * i_u * sg)  # 1 / p_max^2
    pr, pi = x / radius, y / radius
    fp = 1.0 / np.sqrt(1.0 + (pr * pr + pi * pi) * qp)
    pr, pi = fp * pr, fp * pi
    k1 = sg * sg / abs(s)
    dre0, dim0 = 1.0 - sg * sg / (s * s), 2.0 * sg / s  # D(f) = 1 - f dre0 + i f dim0
    f = 1.0 + 0.0 * pr
    for _ in range(6):
        dre, dim = 1.0 - f * dre0, f * dim0
        uu = k1 * k1 * (pr * pr + pi * pi) / (dre * dre + dim * dim) * (i_u * i_u)  # |U|^2 / u^2
        f = 1.0 / np.sqrt(1.0 + uu)
    dre, dim = 1.0 - f * dre0, f * dim0
    sn = s / abs(s)
    e1, e2 = sn * (pr * dre + pi * dim), sn * (pi * dre - pr * dim)  # sign(s) P_s conj(D)
    n = np.sqrt(e1 * e1 + e2 * e2) + 1e-12
    return e1 / n, e2 / n
