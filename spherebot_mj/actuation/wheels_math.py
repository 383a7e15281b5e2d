"""The reaction wheels' arithmetic, written once for every path: the compiled callback
(numba), MuJoCo's Python callback (floats), the batched numpy engine (arrays (N,)) and the
idealized models. Plain arithmetic and loops over the wheels, no numpy calls, so each path
computes the same numbers.

Symbols (shell's body frame): w the shell's angular velocity, a_i the unit axis of wheel i,
W_i its speed relative to the shell (its hinge velocity), I_a its axial inertia, b its
bearing friction (N m s), h = sum_i I_a (a_i . w + W_i) a_i the wheels' axial momentum.

Wheel data ``p`` (the model's numeric field after the law's values; :func:`pack`):
``p[0]`` 1 if the drive compensates the wheels' gyroscopic torque and friction, else 0;
then per wheel ``WHEEL`` numbers: a (3), row i of the pseudo-inverse A^+ of A = [a_1 ...
a_k] (3), I_a, b, 1/gain, 1/W0 (see :func:`command`).
"""

from __future__ import annotations

WHEEL = 10  # numbers per wheel in the packed data


def momentum(w1, w2, w3, W, p, k):  # type: ignore[no-untyped-def]
    """h (3), N m s, body frame: the wheels' axial momentum sum_i I_a (a_i . w + W_i) a_i."""
    h1 = 0.0 * w1
    h2 = 0.0 * w1
    h3 = 0.0 * w1
    for i in range(k):
        o = 1 + WHEEL * i
        a1, a2, a3 = p[o], p[o + 1], p[o + 2]
        hi = p[o + 6] * (a1 * w1 + a2 * w2 + a3 * w3 + W[i])
        h1 = h1 + hi * a1
        h2 = h2 + hi * a2
        h3 = h3 + hi * a3
    return h1, h2, h3


def command(t1, t2, t3, w1, w2, w3, W, p, k, c):  # type: ignore[no-untyped-def]
    """Motor commands ``c`` (k) that give the shell the body torque (t1, t2, t3) (N m).

    The rotors act on the shell with -sum_i (u_i - b W_i) a_i and, through their momentum,
    with -w x h; a law that asks for tau on a shell of inertia I_c = I - A is therefore
    realized exactly (until a limit is hit) by u = -A^+ (tau + w x h - sum_i b W_i a_i),
    with ``p[0]`` = 1 (the compensation), or by u = -A^+ tau with ``p[0]`` = 0 (a zero law
    then turns the motors off: the free gyrostat). The motor's input is its normalized
    voltage, c_i = u_i / gain + W_i / W0, for which the DC motor (:func:`motor`) delivers
    u_i while it can; ideal motors have gain 1 and 1 / W0 = 0 (c_i = u_i).
    """
    h1, h2, h3 = momentum(w1, w2, w3, W, p, k)
    command_at(t1, t2, t3, w1, w2, w3, W, h1, h2, h3, p, k, c)


def command_at(t1, t2, t3, w1, w2, w3, W, h1, h2, h3, p, k, c):  # type: ignore[no-untyped-def]
    """:func:`command` given the wheels' momentum h = (h1, h2, h3) (:func:`momentum`), for a
    caller that has it already."""
    comp = p[0]
    f1 = 0.0 * w1
    f2 = 0.0 * w1
    f3 = 0.0 * w1
    for i in range(k):
        o = 1 + WHEEL * i
        fi = p[o + 7] * W[i]
        f1 = f1 + fi * p[o]
        f2 = f2 + fi * p[o + 1]
        f3 = f3 + fi * p[o + 2]
    b1 = t1 + comp * ((w2 * h3 - w3 * h2) - f1)
    b2 = t2 + comp * ((w3 * h1 - w1 * h3) - f2)
    b3 = t3 + comp * ((w1 * h2 - w2 * h1) - f3)
    for i in range(k):
        o = 1 + WHEEL * i
        u = -(p[o + 3] * b1 + p[o + 4] * b2 + p[o + 5] * b3)
        c[i] = u * p[o + 8] + W[i] * p[o + 9]


def motor(c, W, gain, bias, limit):  # type: ignore[no-untyped-def]
    """The torque (N m) a DC motor delivers to its wheel for the command ``c`` at wheel speed
    ``W`` (rad/s), as MuJoCo's affine actuator computes it: gain clip(c, -1, 1) + bias W
    (bias = -gain / W0, the back-EMF), within the current limit +-``limit`` (the stall
    torque). ``limit`` 0: an ideal motor, gain c (no clip, no back-EMF)."""
    if limit > 0:
        v = min(max(c, -1.0), 1.0)
        return min(max(gain * v + bias * W, -limit), limit)
    return gain * c


def shell_torque(q, w1, w2, w3, W, p, k):  # type: ignore[no-untyped-def]
    """The body torque (3) the wheels give the shell, beyond its own rigid-body terms, for
    motor torques ``q`` (k): -sum_i (q_i - b W_i) a_i - w x h. Equal to the law's torque
    while the motors deliver what was asked and the drive compensates."""
    h1, h2, h3 = momentum(w1, w2, w3, W, p, k)
    return shell_torque_at(q, w1, w2, w3, W, h1, h2, h3, p, k)


def shell_torque_at(q, w1, w2, w3, W, h1, h2, h3, p, k):  # type: ignore[no-untyped-def]
    """:func:`shell_torque` given the wheels' momentum h = (h1, h2, h3) (:func:`momentum`)."""
    s1 = -(w2 * h3 - w3 * h2)
    s2 = -(w3 * h1 - w1 * h3)
    s3 = -(w1 * h2 - w2 * h1)
    for i in range(k):
        o = 1 + WHEEL * i
        n = q[i] - p[o + 7] * W[i]
        s1 = s1 - n * p[o]
        s2 = s2 - n * p[o + 1]
        s3 = s3 - n * p[o + 2]
    return s1, s2, s3
