"""Names that become parts of file names (a scenario's, a sweep's): what is allowed, the
check that refuses the rest in one line, and :func:`slug` to make a name of any text."""

from __future__ import annotations

from typing import Any

from ..errors import ScenarioError

NAME_CHARS = "letters, digits, '.', '_' and '-'"


def check_name(name: Any, key: str) -> None:
    """A name that becomes part of file names: a safe slug, or a one-line ScenarioError."""
    if not isinstance(name, str) or not name:
        raise ScenarioError(f"{key} = {name!r}: must be a non-empty string")
    if (len(name) > 100 or name.startswith(".") or
            not all(c.isascii() and (c.isalnum() or c in "._-") for c in name)):
        raise ScenarioError(f"{key} = {name!r}: names become file names; use at most 100 {NAME_CHARS}, "
                            "not starting with '.'")


def slug(text: str) -> str:
    """``text`` made into a valid name (for names taken from file names)."""
    out = "".join(c if c.isascii() and (c.isalnum() or c in "._-") else "-" for c in text).lstrip(".")
    return out[:100] or "scenario"
