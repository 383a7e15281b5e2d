"""The wheeled idealized models' right-hand side: the wheels' momentum computed once a call and
the cross product written out give, bit for bit, what the plain formulas give (np.cross, and
the drive's arithmetic computing the momentum itself), on random states, level and sloped."""

import warnings

import numpy as np
import pytest

from spherebot_mj import scenario, so3
from spherebot_mj.actuation import wheels_math as wm
from spherebot_mj.errors import SpherebotWarning
from spherebot_mj.sim import ideal_wheels


def plain_accelerations(plant, R, w, W, q):
    """w' as written before the speed change: shell_torque computing h, np.cross, numpy."""
    from spherebot_mj import ground

    s1, s2, s3 = wm.shell_torque(q, w[0], w[1], w[2], W, plant.p, plant.k)
    wv = np.array(w)
    b = np.array([s1, s2, s3]) - np.cross(wv, plant.Ic @ wv)
    if plant.slope is None:
        n = np.array(R[6:9])
    else:
        _, nb, g = ground.rolling_terms(R, w, plant.slope, plant.r, plant.mgr)
        n, b = np.array(nb), b + np.array(g)
    Db, Dn = plant.Dinv @ b, plant.Dinv @ n
    return Db + plant.mr2 * Dn * (n @ Db) / (n @ plant.G @ n)


@pytest.mark.parametrize("slope", [0.0, 4.0])
@pytest.mark.parametrize("mass", [0.0, 4.0])
def test_the_fast_right_hand_side_is_the_plain_formulas_bit_for_bit(slope, mass):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpherebotWarning)
        s = scenario.load("wheels-los-a").replace(**{"ground.slope_deg": slope})
    plant = ideal_wheels.Plant(s, mass)
    rng = np.random.default_rng(7)
    for _ in range(300):
        R = tuple(so3.expm(rng.normal(size=3)).ravel().tolist())
        w = tuple(rng.normal(scale=2.0, size=3).tolist())
        W = rng.normal(scale=50.0, size=plant.k).tolist()
        tau = tuple(rng.normal(scale=0.5, size=3).tolist())
        h = plant.momentum(w, W)
        c = [0.0] * plant.k
        wm.command(tau[0], tau[1], tau[2], w[0], w[1], w[2], W, plant.p, plant.k, c)
        q_plain = [wm.motor(c[i], W[i], plant.gain, plant.bias, plant.limit) for i in range(plant.k)]
        q = plant.motors(tau, w, W, h)
        assert q == q_plain
        wdot, hdot = plant.accelerations(R, w, W, q, h)
        assert np.array_equal(wdot, plain_accelerations(plant, R, w, W, q))
        assert hdot == [q[i] - plant.b * W[i] for i in range(plant.k)]
