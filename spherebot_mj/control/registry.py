"""The laws by name: the built-in ones, and a user's law loaded from a file or module.

``[controller] law = ...`` takes

* ``"paper"`` (the default): the paper's feedforward PD law (``paper``);
* ``"los"``: the line-of-sight law (``los``);
* ``"path/to/file.py:function"`` or ``"package.module:function"``: a user's law that
  follows the contract of ``law``.

Loading is cached per process, so a sweep resolves a law once.
"""

from __future__ import annotations

import functools
import importlib
import importlib.util
import inspect
import sys
from pathlib import Path

from ..errors import ScenarioError
from .law import Law, Param, from_function
from .los import los_law
from .paper import torque_law

BUILTIN: dict[str, Law] = {
    "paper": Law(
        name="paper", function=torque_law, builtin=True, lyapunov=True,
        summary="the paper's feedforward PD geometric law: position and spin R w -> e3 "
                "(its proof leaves the line of sight free)",
        params=(Param("kp", 5.0, "position gain k_p", positive=True),
                Param("kv", 1.0, "velocity gain k_v", positive=True),
                Param("radius"), Param("J1"), Param("J2"), Param("J3")),
    ),
    "los": Law(
        name="los", function=los_law, builtin=True, spin="s", direction="direction",
        guarantees=("position", "spin", "line_of_sight"),
        summary="position, line of sight and spin together: spin s about Z_b, outer loop "
                "with a double pole at -sigma, computed torque on the rolling inertia",
        params=(Param("radius"), Param("mass"), Param("J1"), Param("J2"), Param("J3"),
                Param("s", 1.0, "rad/s, spin about the vertical at rest (sign: sense)", nonzero=True),
                Param("sigma", 0.5, "1/s, double pole of the outer loop", positive=True),
                Param("kw", 8.0, "1/s, inner-loop gain on w - w_d", positive=True),
                Param("u_max", 2.0, "rad/s, bound on the commanded rolling rate", positive=True),
                Param("direction", 1.0, "+1: Z_b onto +Z_i; -1: onto -Z_i", choices=(1.0, -1.0))),
    ),
}


def fingerprint(spec: str) -> str:
    """A hash of a user's law code (its file, or its module's source), so stored results of
    an edited law are not reused; built-in laws go with the package version."""
    import hashlib

    if spec in BUILTIN or ":" not in spec:
        return "builtin"
    where = spec.rpartition(":")[0]
    try:
        if where.endswith(".py"):
            data = Path(where).read_bytes()
        else:
            found = importlib.util.find_spec(where)
            data = Path(found.origin).read_bytes() if found and found.origin else where.encode()
    except (OSError, ImportError, ValueError):
        data = where.encode()
    return hashlib.sha256(data).hexdigest()[:16]


def names() -> tuple[str, ...]:
    """The built-in laws' names (``"paper"``, ``"los"``); a user law is named by its
    ``"file.py:function"`` or ``"module:function"`` instead."""
    return tuple(BUILTIN)


def resolve(spec: str) -> Law:
    """The ``Law`` named ``spec``: a built-in name, or a
    user law ``"file.py:function"`` / ``"module:function"`` (loaded once, cached). Raises a
    one-line ``ScenarioError`` when it cannot be had."""
    if spec in BUILTIN:
        return BUILTIN[spec]
    return _load_user(spec)


@functools.lru_cache(maxsize=64)
def _load_user(spec: str) -> Law:
    if ":" not in spec:
        raise ScenarioError(
            f"controller.law = '{spec}': no such built-in law (built-ins: {', '.join(BUILTIN)}); "
            "a law of your own is 'path/to/file.py:function' or 'package.module:function'")
    where, _, func = spec.rpartition(":")
    if not func.isidentifier():
        raise ScenarioError(f"controller.law = '{spec}': '{func}' is not a function name")
    if where.endswith(".py"):
        path = Path(where)
        if not path.is_file():
            raise ScenarioError(f"controller.law = '{spec}': no file {path}")
        name = "spherebot_user_law_" + "".join(c if c.isalnum() else "_" for c in str(path.resolve()))
        try:
            loader = importlib.util.spec_from_file_location(name, path)
            assert loader is not None and loader.loader is not None
            module = importlib.util.module_from_spec(loader)
            sys.modules[name] = module  # numba and pickling find the module by name
            loader.loader.exec_module(module)
        except Exception as exc:  # noqa: BLE001 - any failure of the user's file: say it in one line
            sys.modules.pop(name, None)
            raise ScenarioError(
                f"controller.law = '{spec}': importing {path} failed ({type(exc).__name__}: {exc})"
            ) from None
    else:
        try:
            module = importlib.import_module(where)
        except Exception as exc:  # noqa: BLE001
            raise ScenarioError(
                f"controller.law = '{spec}': cannot import module '{where}' ({type(exc).__name__}: {exc})"
            ) from None
    fn = getattr(module, func, None)
    if fn is None or not callable(fn):
        found = sorted(k for k, v in vars(module).items() if inspect.isfunction(v) and not k.startswith("_")
                       and v.__module__ == module.__name__)
        raise ScenarioError(
            f"controller.law = '{spec}': {where} has no function '{func}' "
            f"(functions there: {', '.join(found) or 'none'})")
    return from_function(spec, fn, summary=(fn.__doc__ or "").strip().split("\n")[0], vectorized=False)
