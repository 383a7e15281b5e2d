"""How many worker processes validate starts, and whether it may start any.

Workers are spawned (not forked: MuJoCo's and numba's threads do not survive a fork), and
spawning re-runs the main script in each worker (as ``__mp_main__``). A script that calls
``validate`` at its top level without ``if __name__ == "__main__":`` would call it again in
every worker, which multiprocessing refuses there (``freeze_support``, ``BrokenProcessPool``):
:func:`unguarded_call` finds such a call, and validate then runs in its own process.
"""

from __future__ import annotations

import ast
import multiprocessing
import os
import sys
from pathlib import Path
from types import FrameType

NOTE = ("note: {where} calls validate outside `if __name__ == \"__main__\":`, so its runs are made "
        "one after another in this process (worker processes re-run the script); put the call under "
        "that guard to run {jobs} at a time")


def cpus() -> int:
    """The CPUs this process may run on."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # not Linux
        return max(1, os.cpu_count() or 1)


def capped(jobs: int, tasks: int) -> int:
    """Workers for ``tasks`` things to do at ``jobs`` at a time: never more than the tasks
    nor the CPUs (a worker beyond them only costs memory and start-up time), at least 1."""
    return max(1, min(int(jobs), int(tasks), cpus()))


def unguarded_call() -> str | None:
    """``"script.py:line"`` where the main script's own top-level code, outside an ``if
    __name__ == "__main__":`` block, is (directly or through functions) the caller, else None.

    None too inside a worker, and where spawning re-runs nothing of the caller (an interactive
    session, a notebook, ``python -c``, a package's ``__main__``: the rules of
    ``multiprocessing.spawn``). Where the script's source cannot be read, the call
    counts as unguarded (running in this process is always safe).
    """
    if multiprocessing.parent_process() is not None:
        return None
    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    if main is None or not path:
        return None
    name = getattr(getattr(main, "__spec__", None), "name", None)
    if name is not None and (name == "__main__" or name.endswith(".__main__")):
        return None  # a package's __main__ (python -m spherebot_mj.cli): spawn does not re-run it
    if name is None and Path(path).stem == "ipython":
        return None  # nor IPython's
    frame: FrameType | None = sys._getframe(1)
    while frame is not None:
        if frame.f_globals is main.__dict__ and frame.f_code.co_name == "<module>":
            break
        frame = frame.f_back
    if frame is None:  # the script's top level is done (a callback, a thread, atexit)
        return None
    line = frame.f_lineno
    where = f"{Path(path).name}:{line}"
    try:
        tree = ast.parse(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, SyntaxError, ValueError):
        return where
    return None if _guarded(tree.body, line) else where


def _guarded(body: list[ast.stmt], line: int) -> bool:
    """Whether ``line`` lies in an ``if __name__ == "__main__":`` block of ``body``."""
    for node in body:
        end = getattr(node, "end_lineno", None) or node.lineno
        if not node.lineno <= line <= end:
            continue
        if isinstance(node, ast.If) and _is_main_test(node.test):
            return any(s.lineno <= line <= (s.end_lineno or s.lineno) for s in node.body)
        children = [x for f in ("body", "orelse", "finalbody", "handlers")
                    for x in getattr(node, f, []) if isinstance(x, (ast.stmt, ast.excepthandler))]
        return _guarded(children, line)  # type: ignore[arg-type]
    return False


def _is_main_test(test: ast.expr) -> bool:
    """``__name__ == "__main__"`` (either way round)."""
    if not (isinstance(test, ast.Compare) and len(test.ops) == 1 and isinstance(test.ops[0], ast.Eq)):
        return False
    sides = [test.left, test.comparators[0]]
    name = any(isinstance(x, ast.Name) and x.id == "__name__" for x in sides)
    const = any(isinstance(x, ast.Constant) and x.value == "__main__" for x in sides)
    return name and const
