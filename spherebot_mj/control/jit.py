"""numba for the compiled callbacks: whether it is installed, ``njit`` of a law with the plain
Python helpers it calls (a helper need not be decorated), and numba's error in one line."""

from __future__ import annotations

import functools
from typing import Any

_ALIVE: list[Any] = []


def keep(cfunc: Any) -> None:
    """Keep a compiled callback for the process: its machine code lives as long as the CFunc,
    and MuJoCo may call the pointer until the process ends."""
    _ALIVE.append(cfunc)


@functools.lru_cache(maxsize=1)
def have_numba() -> bool:
    import importlib.util

    return importlib.util.find_spec("numba") is not None


def jitted(fn: Any, numba: Any, seen: dict[Any, Any], within: tuple[str, ...] = ()) -> Any:
    """``numba.njit`` of ``fn``, with the plain Python functions of its own module that it
    calls (its helpers) compiled too, recursively (and those of the modules named by
    ``within``, prefixes of module names)."""
    import inspect
    import types as pytypes

    if fn in seen:
        return seen[fn]
    glob = dict(fn.__globals__)
    new = pytypes.FunctionType(fn.__code__, glob, fn.__name__, fn.__defaults__, fn.__closure__)
    jit = numba.njit(new, error_model="numpy")
    seen[fn] = jit
    for name in fn.__code__.co_names:
        v = glob.get(name)
        if inspect.isfunction(v) and (v.__module__ == fn.__module__
                                      or v.__module__.startswith((_LAWS, *within))):
            glob[name] = jitted(v, numba, seen, within)
    return jit


_LAWS = "spherebot_mj.control."  # the built-in laws' helpers (los_budget calls los.line_of_sight)


def numba_reason(exc: BaseException) -> str:
    """numba's error in one line: what failed, and where (its first line is only the stage)."""
    import re

    lines = [re.sub(r"\x1b\[[0-9;]*m", "", ln).strip() for ln in str(exc).splitlines()]
    lines = [ln for ln in lines if ln]
    what = next((ln for ln in lines if not ln.startswith(("Failed in", "During:", "File ", "^"))
                 and "<source elided>" not in ln), lines[0] if lines else type(exc).__name__)
    where = next((ln for ln in lines if ln.startswith("File ")), "")
    m = re.match(r'File "(.*)", line (\d+)', where)
    at = f" ({m.group(1).rsplit('/', 1)[-1]}, line {m.group(2)})" if m else ""
    return f"numba cannot compile it: {what}{at}"


__all__ = ["have_numba", "jitted", "keep", "numba_reason"]
