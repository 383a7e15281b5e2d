"""control/jit.py: a law compiled with its undecorated helpers; numba's errors in one line."""

from __future__ import annotations

import importlib.util
import sys

import pytest

from spherebot_mj.control import jit

pytest.importorskip("numba")


def _module(tmp_path, monkeypatch, source: str):
    path = tmp_path / "jit_helpers_law.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location("jit_helpers_law", path)
    mod = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, "jit_helpers_law", mod)  # gone after the test
    spec.loader.exec_module(mod)
    return mod


def test_the_helpers_of_the_laws_module_are_compiled_with_it(tmp_path, monkeypatch):
    """``f`` calls ``g``, which calls ``h``, none decorated: f compiles in nopython mode and gives
    what Python gives, each compiled once; the module's own functions are left as they were
    (the compiled copies call one another)."""
    import numba

    mod = _module(tmp_path, monkeypatch, "import math\n\ndef h(a):\n    return a * a\n\n"
                            "def g(a):\n    return h(a) + math.sqrt(a)\n\n"
                            "def f(x, y):\n    return g(x) - y\n")
    seen: dict = {}
    fn = jit.jitted(mod.f, numba, seen)
    assert fn(4.0, 1.0) == mod.f(4.0, 1.0) == 17.0
    assert set(seen) == {mod.f, mod.g, mod.h}  # each compiled once, the helpers of its module only
    assert mod.g.__module__ == "jit_helpers_law" and not hasattr(mod.g, "signatures")  # untouched


def test_numbas_error_is_one_line_naming_what_and_where():
    text = ("\x1b[1m\x1b[1mFailed in nopython mode pipeline (step: nopython frontend)\n"
            "\x1b[1mUnknown attribute 'fast' of type module\n\n"
            '\x1b[1mFile "/home/me/laws/my_law.py", line 7:\x1b[0m\n'
            "\x1b[1mdef my_law(x, y, R, w):\n    <source elided>\n\x1b[0m")
    assert jit.numba_reason(Exception(text)) == (
        "numba cannot compile it: Unknown attribute 'fast' of type module (my_law.py, line 7)")
    assert jit.numba_reason(Exception("")) == "numba cannot compile it: Exception"
