"""The line-of-sight law within the actuators' budget (``law = "los-budget"``).

The line-of-sight law (:mod:`.los`) asks for 9-10 N m and, through reaction wheels of
0.5 N m, loses control from both paper starts (34 m away after 120 s). Three things cost
torque, and this variant budgets each from what the actuators have: their torque
``torque_budget`` (N m: the wheels' stall torque, or the smallest body-torque limit) and
the momentum one wheel holds at its no-load speed, ``momentum_budget`` (N m s, I_a W0):

* **The gyroscopic load of rolling while spinning.** The momentum about the contact point
  is 0 from rest, so the wheels hold h = -(I_c + m r^2 (E - n n^T)) w; rolling at U rad/s
  while spinning at s about the line of sight then costs the motors about m r^2 |U| |s| of
  torque in steady state. So the rolling rate is bounded by u_max = torque_budget / (m r^2 |s|).
* **The momentum of rolling.** Rolling at U the wheels hold (J + m r^2) U: at most a third of
  one wheel's capacity, u_max <= momentum_budget / (3 (J + m r^2)) (J the largest moment), so
  that a wheel keeps two thirds of its speed range, and of its torque, for the rest.
* **Accelerating.** The outer loop changes the rolling rate at about sigma u_max, which takes
  (J + m r^2) sigma u_max: sigma <= torque_budget / ((J + m r^2) u_max), and at most
  ``sigma_max`` (the los law's inner loop is kept, kw = 8).

And far from the target the outer loop must stay linear: at the bound of U the plain law
circles (its position gain is tangential, i sigma^2 / s) and crawls home at a few cm/s. The
position error it sees is bounded instead (:func:`.los.line_of_sight`, p_max = 2 u_max /
sigma, so that it rolls home at about u_max without reaching the bound), and its poles stay
real. Without limits (torque_budget and momentum_budget inf) it is the line-of-sight law with
u_max = 2 and sigma = sigma_max, its position error bounded at p_max = 2 u_max / sigma.

Measured (MuJoCo, RK4, 1 kHz; the paper's robot with the default wheels: 0.5 N m, 600 rad/s,
I_a = 0.005 kg m^2): u_max = 0.78 rad/s, sigma = 0.56 /s, p_max = 2.8; see docs/laws.md.
"""

from __future__ import annotations

from .los import line_of_sight


def los_budget(x, y, R, w, radius, mass, J1, J2, J3,  # type: ignore[no-untyped-def]
               torque_budget, momentum_budget, s=1.0, sigma_max=1.0, kw=8.0, direction=1.0):
    """Body torque (N m) of the line-of-sight law with its rolling rate, outer pole and
    position bound chosen from the actuators' torque (N m) and momentum (N m s) budgets;
    see the module docstring. Plain arithmetic (numba, numpy and JAX alike)."""
    # the bounds as reciprocals (0 for an unlimited budget), combined by a branch-free max
    i_t = mass * radius * radius * abs(s) / torque_budget
    return within(x, y, R, w, radius, mass, J1, J2, J3, i_t, torque_budget, momentum_budget, s, sigma_max, kw,
                  direction)


def within(x, y, R, w, radius, mass, J1, J2, J3, i_t, torque, momentum_budget,  # type: ignore[no-untyped-def]
           s, sigma_max, kw, direction):
    """The line-of-sight law with its rolling rate at most min(2, 1 / i_t, the momentum bound)
    and its outer pole at most min(sigma_max, torque / (roll u_max)): the loop both budgeted
    laws share (``los-budget``'s i_t from the spin's load, ``los-momentum``'s from the start's
    momentum). Branch-free, for numba, numpy and JAX alike."""
    mr2 = mass * radius * radius
    a, b = (J1 + J2 + abs(J1 - J2)) * 0.5, J3
    roll = (a + b + abs(a - b)) * 0.5 + mr2  # the largest moment, without a branch, plus m r^2
    i_h = 3.0 * roll / momentum_budget
    iu = (0.5 + i_t + abs(0.5 - i_t)) * 0.5  # 1 / min(2, u_t)
    iu = (iu + i_h + abs(iu - i_h)) * 0.5  # 1 / min(2, u_t, u_h)
    u_max = 1.0 / iu
    i_s = roll * u_max / torque
    i_m = 1.0 / sigma_max
    isig = (i_m + i_s + abs(i_m - i_s)) * 0.5  # 1 / min(sigma_max, torque / (roll u_max))
    sigma = 1.0 / isig
    p_max = 2.0 * u_max * isig
    return line_of_sight(x, y, R, w, radius, mass, J1, J2, J3, s, sigma, kw, u_max, direction,
                         1.0 / (p_max * p_max))


def budget(radius: float, mass: float, inertia: tuple[float, float, float], torque_budget: float,
           momentum_budget: float, s: float = 1.0, sigma_max: float = 1.0) -> dict[str, float]:
    """(u_max, sigma, p_max) the law chooses, for the docs, the report and the tests."""
    mr2 = mass * radius * radius
    roll = max(inertia) + mr2
    u_max = min(2.0, torque_budget / (mr2 * abs(s)), momentum_budget / (3.0 * roll))
    sigma = min(sigma_max, torque_budget / (roll * u_max))
    return {"u_max": u_max, "sigma": sigma, "p_max": 2.0 * u_max / sigma}
