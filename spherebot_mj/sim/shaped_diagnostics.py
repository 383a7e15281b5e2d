"""Contact diagnostics, compiled: of robots on shaped ground (obstacles, bumps) for the batch,
and of the single run at every sample (:func:`probe`).

Off the plane the batched engine cannot read the contacts from the accelerations (the contact
normal is not the floor's). It reads them inside the sample's first step, through the sensor
callback of :mod:`.contact_sensor`, which runs this module's arithmetic (:func:`source`); where
that callback cannot be installed, at every sample it forwards each such robot's own model at
the sample's state, in an ``MjData`` of its own, and reads MuJoCo's contacts there
(:func:`.diagnostics.contact_diagnostics`). :func:`diagnose` does that for a block of samples
in one compiled call: it writes the state into the data, sets the friction under the
ball where the model has patches (the logic of :meth:`.patches.FloorFriction.apply`, from the
model's table, :mod:`.ground_step`), calls MuJoCo's C ``mj_forward`` and ``mj_contactForce``
through their addresses in the MuJoCo library, and computes the diagnostics with the very
arithmetic of :func:`.diagnostics.contact_diagnostics` (the same operations in the same order,
IEEE, no fused multiply-add): bit for bit with it (tests/sim/test_shaped_diagnostics.py).
The single run reads the same at the derived fields its step left (no state written, no
forward), a fifth of the Python probe's time a sample.

The struct offsets come from ``mujoco.introspect`` (:mod:`spherebot_mj.control.layout`) and
are checked on the data it runs on; the function addresses are arguments, so the compiled code
is cached on disk (:mod:`spherebot_mj.control.cache`) like the controller's.
"""

from __future__ import annotations

import ctypes
import os
import types as _types
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import mujoco
import numpy as np

from ..control import cache, layout
from . import c_calls, ground_step

NOUT = 6  # as diagnostics.DIAGNOSTICS: normal force (N), |tangential force| (N), friction utilization,
# slip speed (m/s), deepest penetration (m), contact count
_COMPILED: list[Any] = []

_D_POINTERS = ("qpos", "qvel", "xpos", "xmat", "contact")
_M_FIELDS = ("nq", "nv", "ngeom", "geom_bodyid", "geom_friction", "nnumeric", "numeric_adr",
             "numeric_size", "numeric_data")
_C_FIELDS = ("dist", "pos", "frame", "friction", "geom1", "geom2")


def check(model: mujoco.MjModel, data: mujoco.MjData) -> None:
    """Raise RuntimeError unless the derived offsets are where numpy sees this data's arrays."""
    off = layout.offsets("mjData", _D_POINTERS)
    got = layout.words(data._address, off, ctypes.sizeof(layout.structure("mjData")))
    bad = [f for f in _D_POINTERS if f != "contact" and got[f] != getattr(data, f).ctypes.data]
    m_off = layout.offsets("mjModel", ("nq", "nv", "ngeom"))
    m_got = layout.words(model._address, m_off, ctypes.sizeof(layout.structure("mjModel")))
    bad += [f for f in ("nq", "nv", "ngeom") if m_got[f] != getattr(model, f)]
    if bad:
        raise RuntimeError(f"mujoco.introspect's layout does not hold here ({', '.join(bad)})")


def _compiled() -> Any:
    if _COMPILED:
        return _COMPILED[0]
    import numba

    src, scope, constants = source()
    fake = _types.SimpleNamespace(name="shaped_diagnostics", fingerprint="")
    fn, from_file = cache.function(src, scope, "diagnose",
                                   cache_key=cache.key(src, constants, law=fake, plan=("shaped", 0)))
    jitted = numba.njit(error_model="numpy", nogil=True, cache=from_file)(fn)  # robots on threads
    _COMPILED.append(jitted)
    return jitted


def source() -> tuple[str, dict[str, Any], dict[str, Any]]:
    """The source of ``diagnose`` (numba), the globals it runs with and the constants compiled
    into it (the struct offsets): also the per-state arithmetic of :mod:`.contact_sensor`."""
    import numba
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    pointer_of = layout.pointer_of

    @intrinsic
    def power(typingctx, fn, x, y):  # type: ignore[no-untyped-def]
        """libm's pow(x, y) through its address ``fn``: what Python's ``x ** 2`` calls (LLVM would
        turn its own pow(x, 2.0) into x * x, which may round otherwise)."""
        sig = types.float64(types.uint64, types.float64, types.float64)

        def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
            fnty = ir.FunctionType(ir.DoubleType(), [ir.DoubleType(), ir.DoubleType()])
            f = builder.inttoptr(args[0], fnty.as_pointer())
            return builder.call(f, [args[1], args[2]])

        return sig, codegen

    @intrinsic
    def contact_force(typingctx, fn, m, d, i, out):  # type: ignore[no-untyped-def]
        """mj_contactForce(m, d, i, out) through its address ``fn``; ``out`` the address of 6 doubles."""
        sig = types.void(types.uint64, types.uint64, types.uint64, types.int32, types.uint64)

        def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
            ptr = ir.IntType(8).as_pointer()
            fnty = ir.FunctionType(ir.VoidType(), [ptr, ptr, ir.IntType(32), ir.DoubleType().as_pointer()])
            f = builder.inttoptr(args[0], fnty.as_pointer())
            builder.call(f, [builder.inttoptr(args[1], ptr), builder.inttoptr(args[2], ptr), args[3],
                             builder.inttoptr(args[4], ir.DoubleType().as_pointer())])
            return context.get_dummy_value()

        return sig, codegen

    dw = {f: off // 8 for f, off in layout.offsets("mjData", _D_POINTERS).items()}
    ncon = layout.structure("mjData").ncon.offset
    mw = {f: off // 8 for f, off in layout.offsets("mjModel", _M_FIELDS).items()}
    con = layout.structure("mjContact")
    csize = ctypes.sizeof(con)
    cw = {f: getattr(con, f).offset for f in _C_FIELDS}
    if csize % 8 or ncon % 4 or any(cw[f] % 8 for f in _C_FIELDS[:4]) or cw["geom1"] % 4 or cw["geom2"] % 4:
        raise RuntimeError("mjContact or mjData.ncon is not where the diagnostics can read it")
    constants = {"DLAST": max(max(dw.values()), ncon // 8 + 1), "NCON": ncon // 4, "MLAST": max(mw.values()),
                 "CSIZE": csize, "CDIST": cw["dist"] // 8, "CPOS": cw["pos"] // 8, "CFRAME": cw["frame"] // 8,
                 "CFRIC": cw["friction"] // 8, "CG1": cw["geom1"] // 4, "CG2": cw["geom2"] // 4,
                 "MARKER": ground_step.MARKER, "MU": ground_step.MU, "NGEOM": ground_step.NGEOM,
                 "HEAD": ground_step.HEAD,
                 **{"D_" + f.upper(): w for f, w in dw.items()},
                 **{"M_" + f.upper(): w for f, w in mw.items()}}
    source = ground_step.with_under(SOURCE)
    scope = {"numba": numba, "np": np, "as_f64": pointer_of(types.float64), "as_i32": pointer_of(types.int32),
             "as_u64": pointer_of(types.uint64), "forward": c_calls.model_data_call(),
             "contact_force": contact_force, "power": power, "NAN": float("nan"), **constants}
    return source, scope, constants


SOURCE = '''
def diagnose(m, d, fns, qs, vs, body, out, force, forwarded, at):
    mw = numba.carray(as_u64(m), (MLAST + 1,))
    dw = numba.carray(as_u64(d), (DLAST + 1,))
    di = numba.carray(as_i32(d), (2 * DLAST + 2,))
    nq = int(mw[M_NQ])
    nv = int(mw[M_NV])
    ngeom = int(mw[M_NGEOM])
    q = numba.carray(as_f64(dw[D_QPOS]), (nq,))
    v = numba.carray(as_f64(dw[D_QVEL]), (nv,))
    gb = numba.carray(as_i32(mw[M_GEOM_BODYID]), (ngeom,))
    fr = numba.carray(as_f64(mw[M_GEOM_FRICTION]), (3 * ngeom,))
    t = numba.carray(as_f64(mw[M_GEOM_FRICTION]), (1,))  # replaced by the ground's table, if any
    has = False
    nnum = int(mw[M_NNUMERIC])
    if nnum > 1:
        adr = numba.carray(as_i32(mw[M_NUMERIC_ADR]), (nnum,))
        size = numba.carray(as_i32(mw[M_NUMERIC_SIZE]), (nnum,))
        for k in range(1, nnum):
            if size[k] > HEAD:
                tk = numba.carray(as_f64(mw[M_NUMERIC_DATA] + np.uint64(8 * adr[k])), (size[k],))
                if tk[0] == MARKER:
                    t = tk
                    has = True
                    break
    fptr = force.ctypes.data
    for b in range(vs.shape[0]):
        if forwarded:  # the state written, the friction under the ball set, then forwarded
            for i in range(nq):
                q[i] = qs[b, i]
            for i in range(nv):
                v[i] = vs[b, i]
        if forwarded and has:  # FloorFriction.apply: the friction under the centre (the last patch's)
            x = q[0]
            y = q[1]
<<UNDER 12>>
            for i in range(ng):
                fr[3 * int(t[HEAD + i])] = under
        if forwarded:
            forward(fns[0], m, d)
        xp = numba.carray(as_f64(dw[D_XPOS] + np.uint64(24 * body)), (3,))
        r = numba.carray(as_f64(dw[D_XMAT] + np.uint64(72 * body)), (9,))
        cx = xp[0]
        cy = xp[1]
        cz = xp[2]
        v1 = vs[b, 0]
        v2 = vs[b, 1]
        v3 = vs[b, 2]
        b1 = vs[b, 3]
        b2 = vs[b, 4]
        b3 = vs[b, 5]
        w1 = r[0] * b1 + r[1] * b2 + r[2] * b3
        w2 = r[3] * b1 + r[4] * b2 + r[5] * b3
        w3 = r[6] * b1 + r[7] * b2 + r[8] * b3
        fn = 0.0
        ftx = 0.0
        fty = 0.0
        ftz = 0.0
        slip = 0.0
        depth = 0.0
        limit = 0.0
        count = 0
        for i in range(di[NCON]):
            c = dw[D_CONTACT] + np.uint64(CSIZE * i)
            ci = numba.carray(as_i32(c), (CSIZE // 4,))
            cf = numba.carray(as_f64(c), (CSIZE // 8,))
            if body != gb[ci[CG1]] and body != gb[ci[CG2]]:
                continue
            count += 1
            contact_force(fns[1], m, d, i, fptr)
            f0 = force[0]
            f1 = force[1]
            f2 = force[2]
            n1 = cf[CFRAME]
            n2 = cf[CFRAME + 1]
            n3 = cf[CFRAME + 2]
            s1 = cf[CFRAME + 3]
            s2 = cf[CFRAME + 4]
            s3 = cf[CFRAME + 5]
            t1 = cf[CFRAME + 6]
            t2 = cf[CFRAME + 7]
            t3 = cf[CFRAME + 8]
            fn += f0
            limit += cf[CFRIC] * f0
            ftx, fty, ftz = ftx + f1 * s1 + f2 * t1, fty + f1 * s2 + f2 * t2, ftz + f1 * s3 + f2 * t3
            dx = cf[CPOS] - cx
            dy = cf[CPOS + 1] - cy
            dz = cf[CPOS + 2] - cz
            u1 = v1 + w2 * dz - w3 * dy
            u2 = v2 + w3 * dx - w1 * dz
            u3 = v3 + w1 * dy - w2 * dx
            un = u1 * n1 + u2 * n2 + u3 * n3
            e = np.sqrt(power(fns[2], u1 - un * n1, 2.0) + power(fns[2], u2 - un * n2, 2.0)
                        + power(fns[2], u3 - un * n3, 2.0))
            if e > slip:  # Python's max(slip, e)
                slip = e
            if -cf[CDIST] > depth:
                depth = -cf[CDIST]
        ftn = np.sqrt(ftx * ftx + fty * fty + ftz * ftz)
        out[at + b, 0] = fn
        out[at + b, 1] = ftn
        out[at + b, 2] = ftn / limit if fn > 0 and limit > 0 else NAN
        out[at + b, 3] = NAN if count == 0 else slip
        out[at + b, 4] = depth
        out[at + b, 5] = count
'''


def diagnose(model: mujoco.MjModel, data: mujoco.MjData, qpos: np.ndarray, qvel: np.ndarray, *,
             body: int) -> np.ndarray:
    """(B, :data:`NOUT`): :func:`.diagnostics.contact_diagnostics`, its six in its order, at
    each of the B states ``qpos`` (B, nq), ``qvel`` (B, nv), each forwarded in ``data`` (which
    is left at the last) with the friction under the ball set first where ``model`` has
    patches. Raises RuntimeError where the layout does not hold (the caller then does it in Python)."""
    fn, fns = _ready(model, data)
    out = np.empty((len(qpos), NOUT))
    fn(np.uint64(model._address), np.uint64(data._address), fns,
       np.ascontiguousarray(qpos, dtype=float), np.ascontiguousarray(qvel, dtype=float), int(body), out,
       np.zeros(6), True, 0)
    return out


def probe(model: mujoco.MjModel, data: mujoco.MjData, out: np.ndarray, *, body: int) -> Any:
    """The single run's :class:`.diagnostics.ContactProbe`, compiled: ``at(qvel, i)`` writes
    the diagnostics at the derived fields ``data`` holds, the ball's velocity ``qvel`` (nv,),
    into row i of ``out`` (n, :data:`NOUT`), bit for bit those of the probe
    (tests/sim/test_shaped_diagnostics.py); None where it cannot run (the layout, numba)."""
    try:
        fn, fns = _ready(model, data)
    except (RuntimeError, ImportError):
        return None
    if out.dtype != np.float64 or not out.flags.c_contiguous or out.shape[1:] != (NOUT,):
        raise ValueError(f"out must be a C-contiguous float64 array (n, {NOUT})")
    m, d = np.uint64(model._address), np.uint64(data._address)
    none, force = np.empty((1, 0)), np.zeros(6)  # no states to write; mj_contactForce's six

    def at(qvel: np.ndarray, i: int) -> None:
        fn(m, d, fns, none, qvel.reshape(1, -1), body, out, force, False, i)

    return at


def _ready(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[Any, np.ndarray]:
    """The compiled function and the C functions it calls (mj_forward, mj_contactForce, pow),
    once the layout holds on ``data``; RuntimeError or ImportError where it cannot run."""
    check(model, data)
    return _compiled(), functions()


def functions() -> np.ndarray:
    """(3,) uint64: the addresses of ``mj_forward``, ``mj_contactForce`` and libm's ``pow`` in
    this process, as the compiled diagnostics take them (looked up once a process)."""
    if not _FNS:
        found = (*c_calls.addresses("mj_forward", "mj_contactForce"), c_calls.pow_address())
        _FNS.append(np.array(found, dtype=np.uint64))
    return _FNS[0]


_FNS: list[np.ndarray] = []


def blocks(shaped: Sequence[tuple[int, Any, Any, Any]], qpos: np.ndarray, qvel: np.ndarray, *,
           nthread: int = 0) -> list[np.ndarray]:
    """:func:`block` of each robot (j, model, data, friction) of ``shaped`` at its states
    ``qpos[:, j]`` (B, nq), ``qvel[:, j]`` (B, nv), on up to ``nthread`` threads (0: the CPUs;
    the compiled code releases the GIL, and each robot has its own model and data, so the
    results do not depend on them)."""
    jobs = [(m, d, f, qpos[:, j], qvel[:, j]) for j, m, d, f in shaped]
    n = min(len(jobs), nthread or os.cpu_count() or 1)
    if n <= 1:
        return [block(*job) for job in jobs]
    try:
        _compiled()  # once, before the threads
    except (RuntimeError, ImportError):
        return [block(*job) for job in jobs]
    if n not in _POOLS:
        _POOLS[n] = ThreadPoolExecutor(max_workers=n, thread_name_prefix="spherebot-shaped")
    return list(_POOLS[n].map(lambda job: block(*job), jobs))


_POOLS: dict[int, ThreadPoolExecutor] = {}


def block(model: mujoco.MjModel, data: mujoco.MjData, friction: Any, qpos: np.ndarray,
          qvel: np.ndarray) -> np.ndarray:
    """:func:`diagnose` of the robot of ``model``, ``data`` and its ``friction``
    (:class:`.patches.FloorFriction`) at the B states ``qpos`` (B, nq), ``qvel`` (B, nv); where
    it cannot run (a MuJoCo whose layout differs, no numba), the same in Python, one
    ``mj_forward`` and :func:`.diagnostics.contact_diagnostics` a state."""
    from .diagnostics import ContactProbe
    from .model import BODY

    body = model.body(BODY).id
    try:
        return diagnose(model, data, qpos, qvel, body=body)
    except (RuntimeError, ImportError):
        pass
    out = np.empty((len(qpos), NOUT))
    probe = ContactProbe(model, data, body=body)
    for b in range(len(qpos)):
        data.qpos[:], data.qvel[:] = qpos[b], qvel[b]
        friction.apply(data.qpos)
        mujoco.mj_forward(model, data)
        out[b] = probe(data.qvel)
    return out
