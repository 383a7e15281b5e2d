"""Friction patches inside ``mj_step``: the friction under the ball set by MuJoCo's contact filter.

MuJoCo copies a contact's friction from ``m->geom_friction`` when the narrow phase makes the
contact, inside ``mj_collision`` (``mj_fwdPosition``, before ``mjcb_control`` and before the
constraints are made), so a friction set in the control callback acts one step late. The
contact filter ``mjcb_contactfilter`` runs earlier, in the same ``mj_collision``: it is asked
about every candidate pair before any pair is collided (``filterCollisionPair``, MuJoCo's
``engine_collision_driver.c``; the narrow phase reads the friction after it). So a compiled
filter (this module's, a numba C function) sets the friction under the ball on the floor and
what stands on it there, and then answers as MuJoCo's own filter does (``contype`` against
``conaffinity``, which the user filter replaces). Every contact of the step is then made with
the friction :meth:`~spherebot_mj.sim.patches.FloorFriction.apply` sets before the step, bit
for bit, and the loops step a whole interval in one ``mj_step(m, d, nstep=k)`` call.

What it reads from each model (:data:`GROUND`, a custom numeric field of the models with
patches, filled by :func:`fill` once the model is compiled, since the geoms' ids are known only
then): a marker, the hold flag, the step count the friction was last set at, the floor's
friction, the ground geoms' ids and the patches (x_min, y_min, x_max, y_max, friction), in the
words of :data:`HEAD` and after. A model without it (any other model: the filter is process-wide
while installed) is only filtered by the bitmask, as MuJoCo does.

When it sets the friction: at the first collision of every ``mj_step``, from ``d->qpos`` then,
which is the state :meth:`FloorFriction.apply` reads before the step. MuJoCo counts completed
steps in ``d->timer[mjTIMER_STEP].number``; the filter sets the friction once per count, so
RK4's three later stages (whose ``qpos`` is a stage's) keep the step's friction, as the Python
path does. Between the loops' stepping calls the table is *held* (the flag): the loops'
forwards at a sample keep the friction the last step left, as they did when it was set in
Python before each step (:class:`Session` clears the flag for each call and sets it after).
"""

from __future__ import annotations

import ctypes
import re
import textwrap
import types as _types
import weakref
from collections.abc import Sequence
from typing import Any

import mujoco
import numpy as np

from ..control import cache, layout
from .hook import shared_hook

GROUND = "spherebot_ground"  # the custom numeric field of a model with patches
MARKER = 7309.0625  # its first word: a table of this module (exact in binary)
MARK, HOLD, LAST, MU, NGEOM = range(5)
HEAD = 5  # then the NGEOM geom ids, the patch count and 5 words a patch


def size(n_geoms: int, n_patches: int) -> int:
    """The words of the table of ``n_geoms`` ground geoms and ``n_patches`` patches."""
    return HEAD + n_geoms + 1 + 5 * n_patches


def table(geoms: Sequence[int], patches: Sequence[Sequence[float]], mu: float) -> list[float]:
    """The table (:data:`HEAD` words, then geoms and patches), held and set at no step yet."""
    out = [MARKER, 1.0, -1.0, float(mu), float(len(geoms)), *map(float, geoms), float(len(patches))]
    for p in patches:
        out += [float(v) for v in p[:5]]
    return out


def fill(model: mujoco.MjModel, geoms: Sequence[int], patches: Sequence[Sequence[float]], mu: float) -> bool:
    """Write the table into ``model``'s :data:`GROUND` field; False where it has none (of that size)."""
    names = [model.numeric(k).name for k in range(model.nnumeric)]
    if GROUND not in names:
        return False
    k = names.index(GROUND)
    words = table(geoms, patches, mu)
    if int(model.numeric_size[k]) != len(words):
        return False
    adr = int(model.numeric_adr[k])
    model.numeric_data[adr:adr + len(words)] = words
    return True


def views(model: mujoco.MjModel) -> np.ndarray | None:
    """The table of ``model`` (a view into its numeric data), or None."""
    names = [model.numeric(k).name for k in range(model.nnumeric)]
    if GROUND not in names:
        return None
    k = names.index(GROUND)
    adr = int(model.numeric_adr[k])
    return model.numeric_data[adr:adr + int(model.numeric_size[k])]


# The friction under the ball from a model's table (the rule of ground.friction_under: the last
# patch that holds (x, y), else the floor's): numba source, spliced into each compiled source
# that sets it (this filter, and sim/shaped_diagnostics.py), where ``t`` is the table and x, y
# the centre; it leaves ``under`` and ``ng``, the number of geoms it applies to.
UNDER = """ng = int(t[NGEOM])
base = HEAD + ng + 1
under = t[MU]
for p in range(int(t[HEAD + ng]) - 1, -1, -1):  # the last that holds it
    o = base + 5 * p
    if x >= t[o] and x < t[o + 2] and y >= t[o + 1] and y < t[o + 3]:
        under = t[o + 4]
        break
"""


def with_under(source: str) -> str:
    """``source`` with each line ``<<UNDER k>>`` replaced by :data:`UNDER` indented by k spaces."""
    return re.sub(r"^<<UNDER (\d+)>>\n", lambda m: textwrap.indent(UNDER, " " * int(m.group(1))), source,
                  flags=re.M)


_FILTER: list[Any] = []  # the compiled filter, once per process (and from the disk cache)


def compiled_filter() -> Any:
    """The contact filter, a ctypes pointer to ``int(const mjModel*, mjData*, int, int)``."""
    if _FILTER:
        return _FILTER[0].ctypes
    import numba
    from numba import types

    pointer_of = layout.pointer_of

    m_fields = ("ngeom", "geom_contype", "geom_conaffinity", "geom_friction", "nnumeric", "numeric_adr",
                "numeric_size", "numeric_data")
    mw = {f: off // 8 for f, off in layout.offsets("mjModel", m_fields).items()}
    dw = {f: off // 8 for f, off in layout.offsets("mjData", ("qpos",)).items()}
    timer = layout.structure("mjData").timer.offset  # mjTimerStat timer[]: {mjtNum duration; int number}
    stat = layout.structure("mjTimerStat")
    step_at = timer + int(mujoco.mjtTimer.mjTIMER_STEP) * ctypes.sizeof(stat) + stat.number.offset
    if step_at % 4:
        raise RuntimeError("mjData.timer's step count is not where the filter can read it")
    constants = {"MLAST": max(mw.values()), "DLAST": max(max(dw.values()), step_at // 8 + 1),
                 "STEPS": step_at // 4, "QPOS": dw["qpos"], "MARKER": MARKER, "HOLD": HOLD, "LAST": LAST,
                 "MU": MU, "NGEOM": NGEOM, "HEAD": HEAD,
                 **{f.upper(): w for f, w in mw.items()}}
    source = '''
def ground_filter(m, d, g1, g2):
    mw = numba.carray(m, (MLAST + 1,), dtype=np.uint64)
    ngeom = int(mw[NGEOM_])
    ct = numba.carray(as_ints(mw[GEOM_CONTYPE]), (ngeom,))
    ca = numba.carray(as_ints(mw[GEOM_CONAFFINITY]), (ngeom,))
    nnum = int(mw[NNUMERIC])
    if nnum > 1:
        adr = numba.carray(as_ints(mw[NUMERIC_ADR]), (nnum,))
        size = numba.carray(as_ints(mw[NUMERIC_SIZE]), (nnum,))
        for k in range(1, nnum):
            if size[k] > HEAD:
                t = numba.carray(as_doubles(mw[NUMERIC_DATA] + np.uint64(8 * adr[k])), (size[k],))
                if t[0] == MARKER:
                    if t[HOLD] == 0.0:
                        di = numba.carray(d, (2 * DLAST + 2,), dtype=np.int32)
                        steps = float(di[STEPS])
                        if t[LAST] != steps:  # the step's first collision: its start state
                            dq = numba.carray(d, (DLAST + 1,), dtype=np.uint64)
                            q = numba.carray(as_doubles(dq[QPOS]), (2,))
                            x = q[0]
                            y = q[1]
<<UNDER 28>>
                            fr = numba.carray(as_doubles(mw[GEOM_FRICTION]), (3 * ngeom,))
                            for i in range(ng):
                                fr[3 * int(t[HEAD + i])] = under
                            t[LAST] = steps
                    break
    if (ct[g1] & ca[g2]) == 0 and (ct[g2] & ca[g1]) == 0:
        return 1  # MuJoCo's own filter: neither contype meets the other's conaffinity
    return 0
'''
    source = with_under(source)
    constants["NGEOM_"] = constants.pop("NGEOM")  # mjModel.ngeom's word
    constants["NGEOM"] = NGEOM  # the table's word
    scope = {"numba": numba, "np": np, "as_doubles": pointer_of(types.float64),
             "as_ints": pointer_of(types.int32), **constants}
    fake = _types.SimpleNamespace(name="ground_filter", fingerprint="")
    fn, from_file = cache.function(source, scope, "ground_filter",
                                   cache_key=cache.key(source, constants, law=fake, plan=("ground", 0)))
    cf = numba.cfunc(types.int32(types.voidptr, types.voidptr, types.int32, types.int32),
                     error_model="numpy", cache=from_file)(fn)
    _FILTER.append(cf)
    return cf.ctypes


def installed() -> shared_hook:
    """The filter as ``mjcb_contactfilter`` for a ``with`` block (:class:`.hook.shared_hook`),
    entered as False, installing nothing, where another contact filter is set (the loops then
    set the friction in Python before each step)."""
    return shared_hook("mjcb_contactfilter", compiled_filter)


class Session:
    """The stepping calls of one run (:meth:`.patches.FloorFriction.stepping`): the filter is
    installed at the first (:class:`installed`) and stays until the session is collected (the
    run's end; a held table makes it change nothing meanwhile), since installing it costs
    microseconds, twice a sample. Each ``with`` block releases ``tables`` for its call and
    holds them after; it is entered as whether the filter is in place."""

    def __init__(self, tables: Sequence[np.ndarray]) -> None:
        self.tables = tables
        hook = installed()
        self.ours = hook.__enter__()
        weakref.finalize(self, hook.__exit__)

    def __enter__(self) -> bool:
        # ours, and still the one installed (other code may have set its own since: then the
        # caller sets the friction in Python, and that filter is left alone)
        inside = self.ours and mujoco.get_mjcb_contactfilter() is compiled_filter()
        if inside:
            for t in self.tables:
                t[HOLD] = 0.0
        return inside

    def __exit__(self, *exc: object) -> None:
        for t in self.tables:
            t[HOLD] = 1.0
