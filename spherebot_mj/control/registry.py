"""The laws by name: the built-in ones, and a user's law loaded from a file or module.

``[controller] law = ...`` takes

* ``"paper"`` (the default): the paper's feedforward PD law (``paper``);
* ``"los"``: the line-of-sight law (``los``);
* ``"los-budget"``: the line-of-sight law within the actuators' torque and momentum
  (``los_budget``);
* ``"los-momentum"``: the same, budgeting the momentum a spinning or moving start holds
  (``los_momentum``);
* ``"los-slope"``: the line-of-sight law on the slope it believes (``los_slope``);
* ``"los-integral"``: the line-of-sight law with integral action, a law with state
  (``los_integral``, :mod:`.state`), that holds the target on a slope it does not know;
* ``"path/to/file.py:function"`` or ``"package.module:function"``: a user's law that
  follows the contract of ``law``.

One rule for relative paths: a law file named *in a file* (a scenario or a sweep spec) is
found relative to that file's folder; named anywhere else (the command line, Python) it is
found relative to the working directory. Either way the name is made absolute when the
scenario is built, so a scenario means the same law whatever the working directory later.

A user's law is identified by its code, not its name: :func:`resolve` reads the file each
time and keys its cache on the SHA-256 of the source (``Law.fingerprint``), so an edited
file is run as edited, in the same process too, and every stored digest that includes the
fingerprint is the code that ran. The source travels with stored runs (``Law.source``):
:func:`pinned` makes a stored run's law resolve to the code that produced it, even after
the file has been edited or moved.
"""

from __future__ import annotations

import contextlib
import contextvars
import copyreg
import hashlib
import importlib
import importlib.util
import inspect
import os
import sys
import types
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from ..errors import ScenarioError
from .builtin import BUILTIN
from .law import Law, from_function

# (kind, where, function, sha256 of the source) -> Law: one Law (and one compiled callback)
# per version of a law's code in this process
_CACHE: dict[tuple[str, str, str, str, bool], Law] = {}
# stored sources that take precedence over the files (see :func:`pinned`)
_PINNED: contextvars.ContextVar[Mapping[str, str] | None] = contextvars.ContextVar("spherebot_pinned",
                                                                                 default=None)


def names() -> tuple[str, ...]:
    """The built-in laws' names (``"paper"``, ``"los"``); a user law is named by its
    ``"file.py:function"`` or ``"module:function"`` instead."""
    return tuple(BUILTIN)


def canonical(spec: str, *, base: str | os.PathLike[str] | None = None) -> str:
    """``spec`` with a relative law file made absolute: relative to ``base`` (the folder of
    the file that names it) or, without one, the working directory. Other specs unchanged."""
    if not isinstance(spec, str) or spec in BUILTIN or ":" not in spec:
        return spec
    where, _, func = spec.rpartition(":")
    if not where.endswith(".py"):
        return spec
    path = Path(where).expanduser()
    if not path.is_absolute():
        path = Path(base if base is not None else os.getcwd()) / path
    return f"{os.path.normpath(path.absolute())}:{func}"


def resolve(spec: Any, *, base: str | os.PathLike[str] | None = None, contract: bool = True) -> Law:
    """The ``Law`` named ``spec``: a built-in name, or a user law ``"file.py:function"`` /
    ``"module:function"`` (a relative file from ``base``, else the working directory).

    ``contract=False`` (:func:`resolve_function`) loads a user's function without holding it to
    the law's contract. Raises a one-line ``ScenarioError`` when it cannot be had."""
    if not isinstance(spec, str):
        raise ScenarioError(f"controller.law = {spec!r}: must be a string naming a law: "
                            f"{', '.join(BUILTIN)}, 'path/to/file.py:function' or 'module:function'")
    if spec in BUILTIN:
        return BUILTIN[spec]
    if ":" not in spec:
        raise ScenarioError(
            f"controller.law = '{spec}': no such built-in law (built-ins: {', '.join(BUILTIN)}); "
            "a law of your own is 'path/to/file.py:function' or 'package.module:function'")
    full = canonical(spec, base=base)
    where, _, func = full.rpartition(":")
    if not func.isidentifier():
        raise ScenarioError(f"controller.law = '{spec}': '{func}' is not a function name")
    stored = (_PINNED.get() or {}).get(full)
    if stored is not None:
        return from_source(full, stored, contract=contract)
    if where.endswith(".py"):
        path = Path(where)
        try:
            data = path.read_bytes()
        except OSError:
            rel = "" if Path(spec.rpartition(":")[0]).is_absolute() else (
                f", resolved from {base}" if base is not None else
                f", resolved from the working directory {os.getcwd()}")
            raise ScenarioError(f"controller.law = '{spec}': no file {path}{rel}") from None
        return _from_bytes(full, data, "file", contract=contract)
    return _from_module(full, where, func, contract=contract)


def from_source(spec: str, source: str, *, contract: bool = True) -> Law:
    """The law ``spec`` (``"…/file.py:function"`` or ``"module:function"``) built from its
    stored ``source`` text, as it ran when the run was stored (a module law keeps its package
    for its relative imports)."""
    return _from_bytes(spec, source.encode("utf-8"), "stored", contract=contract)


def fingerprint(spec: str) -> str:
    """The SHA-256 (16 hex digits) of a user law's code as it is now; ``"builtin"`` for the
    built-in laws (they go with the package's own source digest)."""
    return resolve(spec).fingerprint


def edited(law: Law) -> str | None:
    """The file of a user's ``law`` when it now holds other code than the law was built from
    (edited since: a scenario built before keeps running the code it was built with), else
    None (a built-in law, a pinned or stored one, or a file gone or unchanged)."""
    if law.builtin or law.source is None or ":" not in law.name:
        return None
    where = law.name.rpartition(":")[0]
    if where.endswith(".py"):
        path: str | None = where
    else:
        try:
            found = importlib.util.find_spec(where)
        except (ImportError, ValueError):
            return None
        path = found.origin if found is not None and found.has_location else None
    try:
        data = Path(path).read_bytes() if path else None
    except OSError:
        return None
    return path if data is not None and _sha(data) != law.fingerprint else None


@contextlib.contextmanager
def pinned(sources: Mapping[str, str] | None) -> Iterator[None]:
    """Within the block, the laws named in ``sources`` (spec -> source text, as stored with a
    run) resolve to that code, whatever the files hold now (edited, moved or gone)."""
    token = _PINNED.set({**(_PINNED.get() or {}), **(sources or {})})
    try:
        yield
    finally:
        _PINNED.reset(token)


def sources_of(laws: Any) -> dict[str, str]:
    """``{spec: source}`` of the user laws among ``laws`` (Law objects), for storing."""
    return {law.name: law.source for law in laws if law.source is not None}


def rebuild(name: str, source: str | None) -> Law:
    """The law a pickled Law names: the built-in one, or a user's from its stored source."""
    return BUILTIN[name] if source is None else from_source(name, source)


def _reduce(law: Law) -> tuple[Any, tuple[str, str | None]]:
    return rebuild, (law.name, None if law.builtin else law.source)


copyreg.pickle(Law, _reduce)  # a Law pickles as its name and code (see Law)


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:16]


def resolve_function(spec: str, *, base: str | os.PathLike[str] | None = None) -> Law:
    """A user's function ``spec`` loaded, fingerprinted and pinned as :func:`resolve` loads a law,
    but not held to the law's contract (a plug-in of another kind, an estimator, checks its own
    signature): the ``Law`` it gives carries the function, its fingerprint and source, and no
    parameters."""
    return resolve(spec, base=base, contract=False)


def _from_bytes(spec: str, data: bytes, kind: str, *, file: str | None = None, contract: bool = True) -> Law:
    """The law ``spec`` from source bytes, run in a fresh module named after their SHA-256 (so
    every version of a law's code is its own module, never reloaded in place). A module law
    (``pkg.mod:fn``) keeps its package, so its relative imports resolve."""
    where, _, func = spec.rpartition(":")
    sha = _sha(data)
    key = ("code", where, func, sha, contract)
    if key in _CACHE:
        return _CACHE[key]
    try:
        source = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError(f"controller.law = '{spec}': {where} is not UTF-8 text ({exc})") from None
    slug = "".join(c if c.isalnum() else "_" for c in where)[-80:]
    name = f"spherebot_user_law_{sha}_{slug}"
    module = types.ModuleType(name)
    module.__file__ = file or (where if where.endswith(".py") else f"<module {where}>")
    if not where.endswith(".py"):
        module.__package__ = where.rpartition(".")[0]  # `from . import helpers` finds its package
    sys.modules[name] = module  # numba and pickling find the module by name
    try:
        exec(compile(source, module.__file__, "exec"), module.__dict__)
    except Exception as exc:  # noqa: BLE001 - any failure of the user's file: say it in one line
        sys.modules.pop(name, None)
        what = "importing" if kind == "file" else "loading the stored source of"
        msg = " ".join(str(exc).split())[:300]
        raise ScenarioError(
            f"controller.law = '{spec}': {what} {where} failed ({type(exc).__name__}: {msg})") from None
    law = _law(spec, module, func, where, source, sha, contract=contract)
    _CACHE[key] = law
    return law


def _from_module(spec: str, where: str, func: str, *, contract: bool = True) -> Law:
    try:
        found = importlib.util.find_spec(where)
    except (ImportError, ValueError):
        found = None
    here = Path.cwd() / (where.replace(".", os.sep) + ".py")
    if found is None and here.is_file():
        # A console script does not put the working directory on sys.path (python -m does):
        # a module beside the user is what they mean
        sys.path.insert(0, str(Path.cwd()))
        importlib.invalidate_caches()
        found = importlib.util.find_spec(where)
    if found is None:
        raise ScenarioError(
            f"controller.law = '{spec}': cannot import module '{where}' (not on sys.path, and no "
            f"{here.name} in the working directory): give the file instead, "
            f"'path/to/{where.rsplit('.', 1)[-1]}.py:{func}', or add its folder to PYTHONPATH")
    origin = found.origin if found.has_location else None
    if not origin or not origin.endswith(".py"):
        raise ScenarioError(
            f"controller.law = '{spec}': module '{where}' has no Python source ({origin or 'built in'}): "
            "a law is identified by its source, which stored runs keep; give a .py module or file")
    try:
        data = Path(origin).read_bytes()
    except OSError as exc:
        raise ScenarioError(f"controller.law = '{spec}': cannot read {origin} ({exc.strerror})") from None
    return _from_bytes(spec, data, "file", file=origin, contract=contract)


def _law(spec: str, module: Any, func: str, where: str, source: str, sha: str, *,
         contract: bool = True) -> Law:
    fn = getattr(module, func, None)
    if fn is None or not callable(fn):
        found = sorted(k for k, v in vars(module).items() if inspect.isfunction(v) and not k.startswith("_")
                       and v.__module__ == module.__name__)
        raise ScenarioError(
            f"controller.law = '{spec}': {where} has no function '{func}' "
            f"(functions there: {', '.join(found) or 'none'})")
    summary = (fn.__doc__ or "").strip().split("\n")[0]
    if not contract:  # another kind of plug-in, with a contract of its own (resolve_function)
        return Law(name=spec, function=fn, params=(), summary=summary, vectorized=False,
                   fingerprint=sha, source=source)
    return from_function(spec, fn, summary=summary, vectorized=False, fingerprint=sha, source=source)
