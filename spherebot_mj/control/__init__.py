"""The control layer: what the controller believes (:mod:`.gains`), the paper's law
(:mod:`.paper`), what it measures and when (:mod:`.sensing`: rate, noise), and the
same law compiled into MuJoCo's ``mjcb_control`` (:mod:`.compiled`).

A control law is plain arithmetic and never imports MuJoCo; only the compiled bridge
does.

Importing any module of this package imports :mod:`.registry`, which registers how a
:class:`~.law.Law` pickles (by name and code), so a law pickles alike whichever module
came first.
"""

from . import registry as _registry  # noqa: F401 - registers how a Law pickles
