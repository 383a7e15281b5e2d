"""Friction patches: the floor's friction set under the ball before every physics step.

MuJoCo takes a contact's friction from its geoms when it finds the contact, and its plane has
one friction. Tiling the floor into boxes of their own friction leaves seams: within
sqrt(2 r p) of one (p the ball's penetration, 17 mm for the paper's robot) the ball also
touches the next box's edge, whose tilted contact pushes it back (a slow ball bounced off a
seam). So the floor stays one plane, its geom has priority (its friction decides the contact),
and before every step each robot's model gets the friction under its centre (on a level floor
the contact point lies below it): :func:`spherebot_mj.ground.friction_under`. So do the
obstacles, bumps and height field standing on it (with priority too): a wet patch has wet bumps. Within a step
(RK4's four stages too) the friction holds, so a patch's edge is resolved to one step's travel
(1 mm at 1 m/s and 1 ms).

Where it is set: with the compiled controller, inside ``mj_step`` by MuJoCo's contact filter
(:mod:`.ground_step`: the same friction, from the same state, at the step's first collision,
bit for bit), so the single run and the batched engine step a whole sample interval in one
call (:meth:`FloorFriction.stepping`); on the Python paths (a held or estimated controller,
the numpy controller, the viewer) and where another contact filter is installed,
:meth:`FloorFriction.apply` before each ``mj_step``, one step per call.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from .. import ground
from . import ground_step


class FloorFriction:
    """The floors of the robots of ``scenarios`` that have patches, each in its own model, and
    whatever stands on them (obstacles, bumps, a height field: :func:`.model.ground_geoms`),
    which take the friction under the ball too (a wet patch has wet bumps; the contact point
    on a bump lies within r sin(theta) of the point below the centre, as on the floor)."""

    def __init__(self, models: Sequence[Any], scenarios: Sequence[Any]) -> None:
        from .model import ground_geoms

        self.rows = [(j, [m.geom_friction[i] for i in ground_geoms(m)], s.ground.patches, s.contact.friction)
                     for j, (m, s) in enumerate(zip(models, scenarios)) if s.ground.patches]
        # each model's table for the compiled filter (.ground_step), held until a stepping call
        filled = [ground_step.fill(m, ground_geoms(m), s.ground.patches, s.contact.friction)
                  for m, s in zip(models, scenarios) if s.ground.patches]
        self.tables = ([t for m, s in zip(models, scenarios) if s.ground.patches
                        if (t := ground_step.views(m)) is not None] if all(filled) else [])
        self._session: ground_step.Session | None = None
        if self.tables:  # compiled (or loaded from the disk cache) now, in the run's set-up
            try:
                ground_step.compiled_filter()
            except Exception:  # noqa: BLE001 - no numba, another layout: the Python path, same results
                self.tables = []

    def __bool__(self) -> bool:
        return bool(self.rows)

    def apply(self, qpos: np.ndarray) -> None:
        """Set each floor's sliding friction to the one under its robot's centre; ``qpos`` is
        (N, nq) over the robots of ``scenarios`` (or (nq,) for one)."""
        q = np.atleast_2d(qpos)
        for j, frictions, patches, mu in self.rows:
            under = ground.friction_under(float(q[j, 0]), float(q[j, 1]), patches, mu)
            for friction in frictions:
                friction[0] = under

    def stepping(self) -> Any:
        """A context for one stepping call of many steps, entered as True where the compiled
        contact filter sets each step's friction inside ``mj_step`` (:mod:`.ground_step`), as
        False where the caller must :meth:`apply` before each step (no patches, a model built
        without the table, another contact filter installed)."""
        if not self.rows or not self.tables:
            return _NOT_INSIDE
        if self._session is None:  # the filter installed once for the run, not once a call
            self._session = ground_step.Session(self.tables)
        return self._session


class _NotInside:
    def __enter__(self) -> bool:
        return False

    def __exit__(self, *exc: object) -> None:
        return None


_NOT_INSIDE = _NotInside()
